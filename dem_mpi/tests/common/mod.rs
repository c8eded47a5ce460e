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

/// The largest position (m) and velocity (m/s) differences between two final states of the
/// same particles (asserted: the same ids in the same order).
pub fn largest_differences(a: &[Row], b: &[Row]) -> (f64, f64) {
    assert_eq!(a.len(), b.len(), "every particle arrives");
    let (mut dx, mut dv) = (0.0f64, 0.0f64);
    for (a, b) in a.iter().zip(b) {
        assert_eq!(a.id, b.id);
        for k in 0..3 {
            dx = dx.max((a.position[k] - b.position[k]).abs());
            dv = dv.max((a.velocity[k] - b.velocity[k]).abs());
        }
    }
    (dx, dv)
}

/// The reassociation bounds (velocity m/s, position m) of `steps` steps of `sim`'s beads:
/// reassociating a sum of n terms changes it by at most (n - 1) eps sum |F_c| (Higham,
/// Accuracy and Stability of Numerical Algorithms, 2002, eq. 4.4); with at most 12 contacts
/// (kissing number) each below the guard's largest force k_n 0.1 r, a step's velocity
/// differs by at most dt / m 11 eps 12 k_n 0.1 r, N steps add N times that, and a factor 10
/// allows for collisional amplification; positions differ by at most N dt times that.
pub fn reassociation_bounds(sim: &dem::Simulation, steps: u64) -> (f64, f64) {
    let p = &sim.particles;
    let (m, r, kn) = (p.mass[0], p.radius[0], sim.coefficients.pp.kn);
    let per_step = sim.dt / m * 11.0 * f64::EPSILON * 12.0 * kn * 0.1 * r;
    let dv = 10.0 * steps as f64 * per_step;
    (dv, steps as f64 * sim.dt * dv)
}

/// Runs a scene text for `steps` steps with today's one-rank engine; returns its final state.
pub fn one_rank(text: &str, steps: u64) -> (dem::Simulation, Vec<Row>) {
    let scene = dem::Scene::from_str(text, "test scene").expect("scene");
    let mut sim = scene.build().expect("build");
    sim.run_steps(steps).expect("run");
    let rows = state::rows(&sim.particles, &[]);
    (sim, rows)
}
