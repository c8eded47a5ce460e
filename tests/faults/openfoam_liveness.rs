//! Liveness of a coupled run with the OpenFOAM fluid side (jetbedFoam + the coupling library's
//! C ABI), started by scripts/run_coupled.sh --fluid openfoam exactly as a user would.
//!
//! The scene is scenes/fluidized_column.toml (3,000 beads, 10 x 40 x 5 coupling grid) under
//! another run name. After 20 exchanged fluid steps one side is killed with SIGKILL (no
//! chance to say goodbye) and the test measures, from the kill, how long the survivor takes to
//! exit (the process gone or a zombie); the protocol's bound is peer_timeout (5 s) plus one
//! wait slice (0.25 s), and the issue asks for 5 s: tolerance 5.0 s as stated there.
//!
//! * fluid killed: the DEM side must exit by itself within 5 s, its log must name the dead
//!   peer ("dead or not answering") and the checkpoint, and target/runs/NAME/dem/checkpoint.bin
//!   must load with dem::checkpoint::load with all 3,000 particles at finite positions inside
//!   the column.
//! * DEM killed: jetbedFoam must exit within 5 s, non-zero, its log showing the library's
//!   message ("dead or not answering").
//!
//! In both cases run_coupled.sh must exit non-zero and say the run FAILED.
//!
//! Run: `CARGO_TARGET_DIR=target/openfoam-helper cargo test --release --test faults openfoam_liveness::`
//! (~1 min each after the builds; they run one after the other, see LOCK).

use crate::support::{record, root};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// The two tests share builds and 2 cores: run them one at a time.
static LOCK: Mutex<()> = Mutex::new(());

/// A copy of the default coupled scene under run name `name`.
fn scene_copy(name: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join("scenes/fluidized_column.toml")).unwrap();
    let text = crate::support::renamed(&text, "fluidized_column", name);
    let dir = root().join("target/openfoam-helper/scenes");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

fn start(scene: &Path, name: &str) -> (Child, PathBuf) {
    let log = root().join(format!("target/openfoam-helper/{name}.run_coupled.log"));
    let f = std::fs::File::create(&log).unwrap();
    let child = Command::new(root().join("scripts/run_coupled.sh"))
        .arg(scene)
        .args(["--fluid", "openfoam", "--force"])
        .current_dir(root())
        .stdout(f.try_clone().unwrap())
        .stderr(f)
        .stdin(Stdio::null())
        .spawn()
        .expect("starting scripts/run_coupled.sh");
    (child, log)
}

/// Process state letter from /proc/PID/stat ('Z' zombie), None when gone.
fn state(pid: u32) -> Option<char> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    let after = s.rsplit_once(')')?.1;
    after.trim_start().chars().next()
}

fn alive(pid: u32) -> bool {
    matches!(state(pid), Some(c) if c != 'Z' && c != 'X')
}

fn ppid(pid: u32) -> Option<u32> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    s.rsplit_once(')')?
        .1
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()
}

fn cmdline(pid: u32) -> String {
    std::fs::read(format!("/proc/{pid}/cmdline"))
        .map(|b| String::from_utf8_lossy(&b).replace('\0', " "))
        .unwrap_or_default()
}

/// The DEM process: the child of run_coupled.sh (pid `parent`) running `jetbed run ... --couple`.
fn dem_pid(parent: u32) -> Option<u32> {
    for e in std::fs::read_dir("/proc").ok()?.flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        if ppid(pid) == Some(parent) {
            let c = cmdline(pid);
            if c.contains("target/release/jetbed run") && c.contains("--couple") {
                return Some(pid);
            }
        }
    }
    None
}

fn data_rows(p: &Path) -> usize {
    std::fs::read_to_string(p)
        .map(|s| s.lines().count().saturating_sub(1))
        .unwrap_or(0)
}

enum Victim {
    Fluid,
    Dem,
}

fn kill_and_watch(name: &str, victim: Victim) -> (f64, PathBuf) {
    let _g = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let t0 = Instant::now();
    let scene = scene_copy(name);
    let run = root().join("target/runs").join(name);
    // This test's own run folder: a previous run's coupling.csv and solver.pid must not be
    // mistaken for this run's.
    let _ = std::fs::remove_dir_all(&run);
    let (mut child, log) = start(&scene, name);
    let csv = run.join("dem/coupling.csv");
    // Setup, builds and meshing may take minutes on a fresh machine.
    let deadline = Instant::now() + Duration::from_secs(900);
    while data_rows(&csv) < 20 {
        if let Ok(Some(st)) = child.try_wait() {
            panic!(
                "run_coupled.sh ended ({st}) before 20 fluid steps:\n{}",
                std::fs::read_to_string(&log).unwrap_or_default()
            );
        }
        assert!(Instant::now() < deadline, "no 20 fluid steps within 900 s");
        std::thread::sleep(Duration::from_millis(100));
    }
    let solver: u32 = std::fs::read_to_string(run.join("fluid/solver.pid"))
        .expect("fluid/solver.pid")
        .trim()
        .parse()
        .unwrap();
    assert_eq!(
        std::fs::read_to_string(format!("/proc/{solver}/comm"))
            .unwrap()
            .trim(),
        "jetbedFoam",
        "solver.pid does not name the jetbedFoam process"
    );
    let dem = dem_pid(child.id()).expect("DEM process (jetbed run --couple) not found");
    let (kill, survivor, who) = match victim {
        Victim::Fluid => (solver, dem, "DEM side"),
        Victim::Dem => (dem, solver, "fluid side (jetbedFoam)"),
    };
    let st = Command::new("kill")
        .args(["-9", &kill.to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    let tk = Instant::now();
    while alive(survivor) && tk.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(20));
    }
    let exit_s = tk.elapsed().as_secs_f64();
    let st = child.wait().unwrap();
    let out = std::fs::read_to_string(&log).unwrap_or_default();
    println!("{out}");
    println!(
        "{name}: {who} exited {exit_s:.2} s after the kill (total test {:.1} s)",
        t0.elapsed().as_secs_f64()
    );
    record(
        name,
        "survivor_exit_after_kill_s",
        5.0,
        exit_s,
        t0.elapsed().as_secs_f64(),
    );
    assert!(
        exit_s < 5.0,
        "{who} took {exit_s:.2} s (limit 5 s) to exit after the peer was killed"
    );
    assert!(
        !st.success(),
        "run_coupled.sh exited 0 after a side was killed"
    );
    assert!(
        out.contains("FAILED"),
        "run_coupled.sh did not report the failure:\n{out}"
    );
    (exit_s, run)
}

#[test]
fn dem_side_exits_with_checkpoint_when_fluid_is_killed() {
    let _serial = crate::serial();
    let (_, run) = kill_and_watch("of_live_kill_fluid", Victim::Fluid);
    let dem_log = std::fs::read_to_string(run.join("dem.log")).unwrap();
    assert!(
        dem_log.contains("dead or not answering") && dem_log.contains("checkpoint"),
        "DEM log does not name the dead peer and the checkpoint:\n{dem_log}"
    );
    let cp = dem::checkpoint::load(&run.join("dem/checkpoint.bin")).expect("checkpoint loads");
    let pos = &cp.sim.particles.position;
    assert_eq!(pos.len(), 3000);
    for p in pos {
        assert!(p.iter().all(|v| v.is_finite()));
        assert!(
            p[0] > -1e-3
                && p[0] < 0.026
                && p[1] > -1e-3
                && p[1] < 0.101
                && p[2] > -1e-3
                && p[2] < 0.0135,
            "{p:?}"
        );
    }
    let step: u64 = std::fs::read_to_string(run.join("dem/checkpoint_fluid_step.txt"))
        .unwrap()
        .trim()
        .parse()
        .unwrap();
    assert!(
        step >= 20,
        "checkpoint at fluid step {step}, expected >= 20"
    );
}

#[test]
fn fluid_side_exits_when_dem_is_killed() {
    let _serial = crate::serial();
    let (_, run) = kill_and_watch("of_live_kill_dem", Victim::Dem);
    let fl = std::fs::read_to_string(run.join("fluid.log")).unwrap();
    assert!(
        fl.contains("dead or not answering"),
        "fluid log does not show the library's message about the dead DEM side:\n{fl}"
    );
    assert!(
        fl.contains("jetbedFoam exited with status"),
        "Allrun did not report the solver's non-zero exit:\n{fl}"
    );
}
