//! Shared part of the coupled resume tests (tests/resume/): a shortened
//! fluidized_column scene (3,000 beads, 60 fluid steps of 0.2 ms, checkpoints every 10 steps),
//! an uninterrupted reference run, a run interrupted with SIGTERM to run_coupled.sh's process
//! group after its step-30 checkpoints, the resumed run, and the checks on the outputs.

#![allow(dead_code)]

use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Fluid steps of the test scene (end_time 0.012 s / dt 2e-4 s).
pub const STEPS: u64 = 60;
/// `[coupling] checkpoint_every` of the test scene.
pub const EVERY: u64 = 10;
/// The fluid step dt of the scene (s).
pub const DT: f64 = 2.0e-4;

pub use super::root;

/// Writes target/resume_tests/NAME.toml: scenes/fluidized_column.toml shortened to 60 fluid
/// steps with checkpoints every 10 steps, named NAME.
pub fn scene(name: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join("scenes/fluidized_column.toml")).unwrap();
    let mut t: toml::Table = text.parse().expect("scene TOML");
    t.insert("name".into(), toml::Value::String(name.into()));
    let mut set = |section: &str, key: &str, v: toml::Value| {
        let table = t[section]
            .as_table_mut()
            .unwrap_or_else(|| panic!("[{section}] is not a table"));
        assert!(table.contains_key(key), "[{section}] has no {key}");
        table.insert(key.into(), v);
    };
    set("simulation", "duration", toml::Value::Float(0.012));
    set("fluid", "end_time", toml::Value::Float(0.012));
    set("fluid", "write_interval", toml::Value::Float(0.006));
    set("output", "vtk_interval", toml::Value::Float(0.006));
    set(
        "coupling",
        "checkpoint_every",
        toml::Value::Integer(EVERY as i64),
    );
    let out = toml::to_string(&t).expect("TOML text");
    let dir = root().join("target/resume_tests");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, out).unwrap();
    p
}

/// target/runs/NAME.
pub fn run_dir(name: &str) -> PathBuf {
    root().join("target/runs").join(name)
}

/// Runs scripts/run_coupled.sh SCENE ARGS to its end.
pub fn run_script(scene: &Path, args: &[&str]) -> Output {
    let out = Command::new(root().join("scripts/run_coupled.sh"))
        .arg(scene)
        .args(args)
        .current_dir(root())
        .env_remove("CARGO_TARGET_DIR") // the script builds into and runs from target/release
        .stdin(Stdio::null())
        .output()
        .expect("run_coupled.sh starts");
    eprintln!(
        "run_coupled.sh {} {args:?}: {}\n{}{}",
        scene.display(),
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Starts run_coupled.sh SCENE ARGS in its own process group with its output in `log`, and
/// returns at once.
pub fn spawn_script(scene: &Path, args: &[&str], log: &Path) -> std::process::Child {
    spawn_script_with(scene, args, &[], log)
}

/// [`spawn_script`] with the variables `env` (name, value) set for the run.
pub fn spawn_script_with(
    scene: &Path,
    args: &[&str],
    env: &[(&str, &str)],
    log: &Path,
) -> std::process::Child {
    let out = std::fs::File::create(log).unwrap();
    Command::new(root().join("scripts/run_coupled.sh"))
        .arg(scene)
        .args(args)
        .envs(env.iter().copied())
        .current_dir(root())
        .env_remove("CARGO_TARGET_DIR")
        .stdin(Stdio::null())
        .stdout(out.try_clone().unwrap())
        .stderr(out)
        .process_group(0)
        .spawn()
        .expect("run_coupled.sh starts")
}

/// Sends signal `sig` (e.g. `-KILL`) to process `pid`, then waits for `launcher` (the
/// run_coupled.sh that runs it) to end; returns its status, the seconds from the signal to its
/// end and its output in `log`.
pub fn signal_and_wait(
    sig: &str,
    pid: u32,
    launcher: &mut std::process::Child,
    log: &Path,
) -> (std::process::ExitStatus, f64, String) {
    let tf = Instant::now();
    assert!(Command::new("kill")
        .args([sig, &pid.to_string()])
        .status()
        .unwrap()
        .success());
    let st = launcher.wait().unwrap();
    let ended = tf.elapsed().as_secs_f64();
    (st, ended, std::fs::read_to_string(log).unwrap())
}

/// Starts run_coupled.sh SCENE ARGS in its own process group, waits until `ready(run_dir)`
/// holds (at most `limit`), then sends SIGTERM to the whole group and waits for the script.
/// Returns the script's output.
pub fn run_and_interrupt(
    scene: &Path,
    name: &str,
    args: &[&str],
    ready: impl Fn(&Path) -> bool,
    limit: Duration,
) -> Output {
    let child = Command::new(root().join("scripts/run_coupled.sh"))
        .arg(scene)
        .args(args)
        .current_dir(root())
        .env_remove("CARGO_TARGET_DIR")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .process_group(0)
        .spawn()
        .expect("run_coupled.sh starts");
    let pgid = child.id();
    let dir = run_dir(name);
    let t0 = Instant::now();
    while !ready(&dir) {
        assert!(
            t0.elapsed() < limit,
            "the run did not reach its interruption point within {limit:?}"
        );
        std::thread::sleep(Duration::from_millis(200));
    }
    let st = Command::new("kill")
        .args(["-TERM", "--", &format!("-{pgid}")])
        .status()
        .unwrap();
    assert!(st.success(), "kill -TERM -{pgid} failed");
    let out = child.wait_with_output().unwrap();
    eprintln!(
        "interrupted run_coupled.sh: {}\n{}{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Runs SCENE ARGS again to its end after a stop: it must succeed, having resumed from a fluid
/// step K > 0 that is a checkpoint step (a multiple of [`EVERY`]) below `below`; returns K.
pub fn resume_to_end(scene: &Path, args: &[&str], name: &str, below: u64) -> u64 {
    let resumed = run_script(scene, args);
    assert!(resumed.status.success(), "resumed run failed");
    let k = resumed_step(&resumed, name);
    assert!(
        k > 0 && k.is_multiple_of(EVERY) && k < below,
        "resumed from step {k}"
    );
    k
}

/// The step K of "resuming run NAME from fluid step K" in the script's output.
pub fn resumed_step(out: &Output, name: &str) -> u64 {
    let text = String::from_utf8_lossy(&out.stdout);
    let pat = format!("resuming run {name} from fluid step ");
    let i = text
        .find(&pat)
        .unwrap_or_else(|| panic!("no '{pat}' in the output:\n{text}"));
    text[i + pat.len()..]
        .split(|c: char| !c.is_ascii_digit())
        .next()
        .unwrap()
        .parse()
        .unwrap()
}

/// Whether the DEM side has its step-K checkpoint (the .txt is written last).
pub fn dem_has(dir: &Path, k: u64) -> bool {
    dir.join(format!("dem/checkpoints/step_{k:09}.txt"))
        .is_file()
}

/// Checks dem/coupling.csv: one row per step 0..STEPS-1 in order, times strictly increasing
/// and each dt_f apart.
pub fn check_coupling_csv(dir: &Path) {
    let text = std::fs::read_to_string(dir.join("dem/coupling.csv")).unwrap();
    let mut lines = text.lines();
    assert!(lines.next().unwrap().starts_with("step,t,dt_f"));
    let mut last_t = 0.0;
    let mut n = 0u64;
    for (i, line) in lines.enumerate() {
        let c: Vec<&str> = line.split(',').collect();
        let (k, t, dt): (u64, f64, f64) = (
            c[0].parse().unwrap(),
            c[1].parse().unwrap(),
            c[2].parse().unwrap(),
        );
        assert_eq!(k, i as u64, "coupling.csv row {i} is of step {k}");
        assert!(
            t > last_t && ((t - last_t) - dt).abs() < 1e-6 * dt,
            "coupling.csv step {k}: t = {t} after {last_t} with dt_f = {dt}"
        );
        last_t = t;
        n += 1;
    }
    assert_eq!(n, STEPS, "coupling.csv has {n} rows, expected {STEPS}");
}

/// Times of every fluid/monitors/*.csv: strictly increasing, no step missing (gaps <= 1.5 dt),
/// and the same number of rows as the reference run's file.
pub fn check_monitors(dir: &Path, reference: &Path) {
    let mdir = dir.join("fluid/monitors");
    let mut n_files = 0;
    for e in std::fs::read_dir(&mdir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().and_then(|x| x.to_str()) != Some("csv") {
            continue;
        }
        n_files += 1;
        let times = |p: &Path| -> Vec<f64> {
            std::fs::read_to_string(p)
                .unwrap()
                .lines()
                .skip(1)
                .map(|l| l.split(',').next().unwrap().parse::<f64>().unwrap())
                .collect()
        };
        let t = times(&p);
        for w in t.windows(2) {
            assert!(
                w[1] > w[0] && w[1] - w[0] < 1.5 * DT,
                "{}: time {} follows {} (repeated or gap)",
                p.display(),
                w[1],
                w[0]
            );
        }
        let r = times(
            &reference
                .join("fluid/monitors")
                .join(p.file_name().unwrap()),
        );
        assert_eq!(
            t.len(),
            r.len(),
            "{}: {} rows, the uninterrupted run has {}",
            p.display(),
            t.len(),
            r.len()
        );
        assert!(
            approx::abs_diff_eq!(t.last().unwrap(), r.last().unwrap(), epsilon = 1e-9),
            "{}: last time {} vs {}",
            p.display(),
            t.last().unwrap(),
            r.last().unwrap()
        );
    }
    assert!(
        n_files >= 4,
        "{} holds {n_files} monitor files",
        mdir.display()
    );
}

/// Largest differences (position m, velocity m/s) between the final DEM states
/// (dem/checkpoint.bin) of two runs, after matching particles by id; and whether they are
/// bitwise equal.
pub fn final_state_difference(a: &Path, b: &Path) -> (f64, f64, bool) {
    let load = |d: &Path| {
        dem::checkpoint::load(&d.join("dem/checkpoint.bin"))
            .unwrap()
            .sim
    };
    let (sa, sb) = (load(a), load(b));
    assert_eq!(sa.particles.len(), sb.particles.len());
    let index = |s: &dem::Simulation| {
        let mut v: Vec<usize> = (0..s.particles.len()).collect();
        v.sort_by_key(|&i| s.particles.id[i]);
        v
    };
    let (ia, ib) = (index(&sa), index(&sb));
    let (mut dx, mut dv, mut bitwise) = (0.0f64, 0.0f64, sa.time.to_bits() == sb.time.to_bits());
    for (&i, &j) in ia.iter().zip(&ib) {
        assert_eq!(sa.particles.id[i], sb.particles.id[j]);
        for d in 0..3 {
            let (pa, pb) = (sa.particles.position[i][d], sb.particles.position[j][d]);
            let (va, vb) = (sa.particles.velocity[i][d], sb.particles.velocity[j][d]);
            dx = dx.max((pa - pb).abs());
            dv = dv.max((va - vb).abs());
            bitwise &= pa.to_bits() == pb.to_bits() && va.to_bits() == vb.to_bits();
        }
    }
    (dx, dv, bitwise)
}
