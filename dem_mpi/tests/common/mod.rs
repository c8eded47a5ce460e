//! Shared helpers of the dem_mpi tests: launching the built binary under mpirun, reading its
//! summary and final state, and running the one-rank `dem` engine in-process.

#![allow(dead_code)]

use dem_mpi::state::{self, Row};
use std::collections::HashMap;
use std::path::Path;
use std::process::{Command, Output};

/// Runs `mpirun -np NP dem_mpi ARGS` (one rayon thread per rank: the 2-core test machine).
pub fn mpirun(np: usize, args: &[&str]) -> Output {
    Command::new("mpirun")
        .args([
            "--oversubscribe",
            "--allow-run-as-root",
            "-np",
            &np.to_string(),
        ])
        .arg(env!("CARGO_BIN_EXE_dem_mpi"))
        .args(args)
        .env("RAYON_NUM_THREADS", "1")
        .output()
        .expect("mpirun (scripts/setup_mpi.sh installs OpenMPI)")
}

/// Like [`mpirun`], but panics with the output unless the run succeeded; returns the summary.
pub fn mpirun_ok(np: usize, args: &[&str]) -> HashMap<String, String> {
    let out = mpirun(np, args);
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        out.status.success(),
        "mpirun -np {np} dem_mpi {args:?} failed:\n{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    text.lines()
        .filter_map(|l| l.split_once(" = "))
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

/// The final state written by a run.
pub fn read_state(path: &Path) -> Vec<Row> {
    state::read(path).expect("final state")
}

/// Runs a scene text for `steps` steps with today's one-rank engine; returns its final state.
pub fn one_rank(text: &str, steps: u64) -> (dem::Simulation, Vec<Row>) {
    let scene = dem::Scene::from_str(text, "test scene").expect("scene");
    let mut sim = scene.build().expect("build");
    sim.run_steps(steps).expect("run");
    let rows = state::rows(&sim.particles, &[]);
    (sim, rows)
}
