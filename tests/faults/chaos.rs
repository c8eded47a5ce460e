//! Faults during a coupled run, under the launcher (`jetbed couple`, through
//! scripts/run_coupled.sh): over 12 trials with the native fluid side and 4 with OpenFOAM's
//! (jetbedFoam under its Allrun script), one side (DEM or fluid, alternating) is killed
//! (SIGKILL) or hung (SIGSTOP) at a pseudo-random fluid step between 7 and 31 of a 40-step run
//! with checkpoints every 5 steps. Every trial must end within 5 s of the fault (the
//! protocol's liveness window is 5 s: the survivor notices a dead or silent peer within it,
//! and the launcher takes a side with a process stopped for 1 s as hung and kills it), with
//! a failure report that names the side and the cause (the signal, or "was stopped"), and the
//! same command run again must resume from a checkpoint and end in the same particle state as
//! an uninterrupted run on the same fluid side, bit for bit.

use crate::support::resume::{
    final_state_difference, root, run_dir, run_script, signal_and_wait, spawn_script,
};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Fluid steps of the chaos scene (end_time 0.008 s / dt 2e-4 s).
const STEPS: usize = 40;

/// scenes/fluidized_column.toml with 500 beads, 40 fluid steps, checkpoints every 5 steps,
/// named NAME, edited through the toml crate; written to target/chaos_tests/NAME.toml.
fn scene(name: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join("scenes/fluidized_column.toml")).unwrap();
    let mut doc: toml::Table = text.parse().unwrap();
    let set = |doc: &mut toml::Table, path: &[&str], v: toml::Value| {
        let (last, parents) = path.split_last().unwrap();
        let mut t = doc;
        for p in parents {
            t = t.get_mut(*p).and_then(|x| x.as_table_mut()).unwrap();
        }
        assert!(t.contains_key(*last), "{path:?} not in the scene");
        t.insert(last.to_string(), v);
    };
    set(&mut doc, &["name"], name.into());
    set(&mut doc, &["simulation", "duration"], 0.008.into());
    set(&mut doc, &["fluid", "end_time"], 0.008.into());
    set(&mut doc, &["fluid", "write_interval"], 0.004.into());
    set(&mut doc, &["output", "vtk_interval"], 0.004.into());
    set(&mut doc, &["coupling", "checkpoint_every"], 5.into());
    let insert = doc
        .get_mut("insert")
        .and_then(|v| v.as_array_mut())
        .unwrap();
    insert[0]
        .as_table_mut()
        .unwrap()
        .insert("count".into(), 500.into());
    let dir = root().join("target/chaos_tests");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, toml::to_string(&doc).unwrap()).unwrap();
    p
}

fn rows(csv: &Path) -> usize {
    std::fs::read_to_string(csv)
        .map(|s| s.lines().count().saturating_sub(1))
        .unwrap_or(0)
}

/// A descendant of `root` whose command line contains `what` (jetbedFoam runs under Allrun
/// and scripts/openfoam_run.sh, the other sides are the launcher's children).
fn descendant_with(root: u32, what: &str) -> Option<u32> {
    // (pid, ppid, command line) of every process
    let procs: Vec<(u32, u32, String)> = std::fs::read_dir("/proc")
        .ok()?
        .flatten()
        .filter_map(|e| {
            let pid = e.file_name().to_string_lossy().parse::<u32>().ok()?;
            let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
            let ppid = stat
                .rsplit_once(')')
                .and_then(|(_, r)| r.split_whitespace().nth(1))
                .and_then(|p| p.parse::<u32>().ok())?;
            let cmd = std::fs::read(format!("/proc/{pid}/cmdline"))
                .map(|b| String::from_utf8_lossy(&b).replace('\0', " "))
                .unwrap_or_default();
            Some((pid, ppid, cmd))
        })
        .collect();
    let mut family = vec![root];
    let mut k = 0;
    while k < family.len() {
        for (pid, ppid, cmd) in &procs {
            if *ppid == family[k] {
                if cmd.contains(what) {
                    return Some(*pid);
                }
                family.push(*pid);
            }
        }
        k += 1;
    }
    None
}

/// The fluid side of a trial.
#[derive(Clone, Copy, Debug)]
enum Side {
    Native,
    Openfoam,
}

impl Side {
    /// The launcher's arguments selecting it.
    fn args(self) -> &'static [&'static str] {
        match self {
            Side::Native => &[],
            Side::Openfoam => &["--fluid", "openfoam"],
        }
    }

    /// What the fluid process's command line contains.
    fn process(self) -> &'static str {
        match self {
            Side::Native => "fluid_native",
            Side::Openfoam => "jetbedFoam",
        }
    }
}

#[derive(Clone, Copy, Debug)]
enum Victim {
    Dem,
    Fluid,
}

#[derive(Clone, Copy, Debug)]
enum Fault {
    Kill,
    Stop,
}

/// One trial: fault `fault` on `victim` at fluid step `at`; returns the seconds from the fault
/// to the launcher's exit.
fn trial(i: usize, side: Side, victim: Victim, fault: Fault, at: usize, reference: &Path) -> f64 {
    let name = format!("chaos_{i}");
    let sc = scene(&name);
    let dir = run_dir(&name);
    let _ = std::fs::remove_dir_all(&dir);
    let log = root().join(format!("target/chaos_tests/{name}.out"));
    let args: Vec<&str> = ["--force"].iter().chain(side.args()).copied().collect();
    let mut launcher = spawn_script(&sc, &args, &log);
    let csv = dir.join("dem/coupling.csv");
    let t0 = Instant::now();
    while rows(&csv) < at {
        assert!(
            launcher.try_wait().unwrap().is_none(),
            "trial {i}: the run ended before step {at}"
        );
        assert!(
            t0.elapsed() < Duration::from_secs(300),
            "trial {i}: no step {at} in 300 s"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    let what = match victim {
        Victim::Dem => "--couple",
        Victim::Fluid => side.process(),
    };
    let pid = descendant_with(launcher.id(), what).expect("victim process");
    let sig = match fault {
        Fault::Kill => "-KILL",
        Fault::Stop => "-STOP",
    };
    let (st, ended, text) = signal_and_wait(sig, pid, &mut launcher, &log);
    eprintln!(
        "trial {i} ({side:?}): {fault:?} {victim:?} at step {at}: launcher ended {ended:.2} s later ({st})"
    );
    assert_eq!(st.code(), Some(1), "trial {i}: launcher exit {st}:\n{text}");
    assert!(
        text.contains("FAILED"),
        "trial {i}: no failure report:\n{text}"
    );
    let victim_name = match victim {
        Victim::Dem => "dem",
        Victim::Fluid => "fluid",
    };
    // The launcher's own children report their signal; jetbedFoam's is reported by its Allrun
    // script (exit status 128 + 9).
    let signal_named = match (side, victim) {
        (Side::Openfoam, Victim::Fluid) => text.contains("jetbedFoam exited with status 137"),
        _ => text.contains(&format!("{victim_name}: killed by signal 9 (SIGKILL)")),
    };
    let named = match fault {
        Fault::Kill => {
            text.contains(&format!("the {victim_name} side stopped first")) && signal_named
        }
        Fault::Stop => text.contains(&format!("the {victim_name} side was stopped")),
    };
    assert!(
        named,
        "trial {i}: the report does not name the {fault:?} of the {victim_name} side:\n{text}"
    );
    assert!(
        ended < 5.0,
        "trial {i}: the launcher took {ended:.2} s after the fault (limit 5 s)"
    );
    let resumed = run_script(&sc, side.args());
    assert!(
        resumed.status.success(),
        "trial {i}: the resumed run failed"
    );
    let said = String::from_utf8_lossy(&resumed.stdout);
    assert!(
        said.contains("resuming run") || at <= 5,
        "trial {i}: the second run did not resume:\n{said}"
    );
    let (dx, dv, bitwise) = final_state_difference(&dir, reference);
    assert!(
        bitwise,
        "trial {i}: resumed state differs: |dx| {dx:e} m, |dv| {dv:e} m/s"
    );
    ended
}

#[test]
fn killed_or_hung_sides_end_within_5_s_and_resume_bitwise() {
    let _serial = crate::serial();
    let t0 = Instant::now();
    for (name, side) in [
        ("chaos_ref", Side::Native),
        ("chaos_ref_of", Side::Openfoam),
    ] {
        let args: Vec<&str> = ["--force"].iter().chain(side.args()).copied().collect();
        let r = run_script(&scene(name), &args);
        assert!(r.status.success(), "reference run {name} failed");
    }
    let mut worst = 0.0f64;
    // A small LCG for the fault steps: reproducible, spread over 7..=31.
    let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
    for i in 0..16 {
        // 12 trials with the native side, then 4 with OpenFOAM's
        let (side, reference) = if i < 12 {
            (Side::Native, "chaos_ref")
        } else {
            (Side::Openfoam, "chaos_ref_of")
        };
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let at = 7 + ((state >> 33) as usize) % (STEPS - 15);
        let victim = if i % 2 == 0 {
            Victim::Dem
        } else {
            Victim::Fluid
        };
        let fault = if (i / 2) % 2 == 0 {
            Fault::Kill
        } else {
            Fault::Stop
        };
        worst = worst.max(trial(i, side, victim, fault, at, &run_dir(reference)));
    }
    eprintln!(
        "16 trials: worst end {worst:.2} s after the fault; total {:.1} s",
        t0.elapsed().as_secs_f64()
    );
}
