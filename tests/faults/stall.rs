//! A pair that stays alive but stops stepping (a deadlock: both sides up, the coupling
//! heartbeats flowing, no fluid step completed), on the fluidized column of the validations
//! (scenes/validation/fluidized.toml) with the native fluid side, on 1 DEM process and on 2
//! DEM ranks. The fluid side is made to stall before fluid step 30 with the fault injection
//! `JETBED_FAULT_STALL_AT_STEP` (fluid::fault: it sleeps, its heartbeat thread goes on, so the
//! DEM side waits on a live peer and the protocol's liveness never fires). With
//! `--stall-timeout 2` the launcher must take the pair as stalled 2 s after the last step,
//! describe both sides' processes and stop them: exit 1 within 2 s + 1 s of sampling + the
//! 5 s grace after SIGTERM + 2 s to SIGKILL (asserted: 15 s from the last step, with room for
//! a loaded machine), and a report naming the stall, the last step and each side's processes.

use crate::support::resume::spawn_script_with;
use crate::support::{renamed_scene, root};
use std::time::Instant;

/// Runs the stalling column on `ranks` DEM ranks; returns the launcher's output.
fn stalled_run(ranks: u32) -> String {
    let name = format!("stall_r{ranks}_fluidized");
    let path = renamed_scene("fluidized", &name);
    let log = root().join(format!("target/runs/{name}.out"));
    let t0 = Instant::now();
    let r = ranks.to_string();
    let args = [
        "--force",
        "--steps",
        "5000",
        "--stall-timeout",
        "2",
        "--ranks",
        &r,
    ];
    let stall = [("JETBED_FAULT_STALL_AT_STEP", "30")];
    let st = spawn_script_with(&path, &args, &stall, &log)
        .wait()
        .expect("run_coupled.sh runs");
    let wall = t0.elapsed().as_secs_f64();
    let text = std::fs::read_to_string(&log).unwrap();
    println!("--ranks {ranks}: launcher exit {st} after {wall:.1} s\n{text}");
    assert_eq!(st.code(), Some(1), "launcher exit {st}:\n{text}");
    let dir = root().join(format!("target/runs/{name}_steps5000"));
    let rows = std::fs::read_to_string(dir.join("dem/coupling.csv")).unwrap();
    let last: u64 = rows
        .lines()
        .last()
        .and_then(|l| l.split(',').next())
        .and_then(|k| k.parse().ok())
        .expect("a row");
    // the fluid side answers steps 0..29, then stalls before step 30
    assert_eq!(last, 29, "last completed step");
    let end = std::fs::metadata(dir.join("dem/coupling.csv"))
        .and_then(|m| m.modified())
        .unwrap()
        .elapsed()
        .unwrap()
        .as_secs_f64();
    assert!(
        end < 15.0,
        "the launcher ended {end:.1} s after the last step (limit 15 s)"
    );
    for want in [
        "FAILED",
        "no fluid step completed for",
        "after fluid step 29",
        "(limit 2.0 s: --stall-timeout)",
        "the dem side: process",
        "the fluid side: process",
        "(fluid_native)",
    ] {
        assert!(text.contains(want), "the report lacks '{want}':\n{text}");
    }
    text
}

#[test]
fn a_stalled_pair_is_stopped_and_described() {
    let _serial = crate::serial();
    stalled_run(1);
    let two = stalled_run(2);
    assert!(
        two.contains(", rank 1 (dem_mpi_coupled)"),
        "the report does not describe DEM rank 1:\n{two}"
    );
}
