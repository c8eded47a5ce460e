//! The colliding-blocks scene (scenes/mpi/colliding_blocks.toml: contacts, migrations and the
//! rebalanced cut all at the middle of the long axis) on 2 ranks (slabs), and on grids of 2 x 2
//! and 2 x 2 x 2 ranks (contacts across the edges and corners of the boxes, ghosts passed on
//! from one axis's exchange to the next), against today's one-rank engine in this process.
//!
//! Not bitwise: a particle's contact forces are summed in the order of its rank's neighbour
//! list (cell order, chunking), which differs from the one-rank order for the particles near
//! the cut, so their force sums differ by reassociation. The bound: reassociating a sum of n
//! terms changes it by at most (n - 1) eps sum |F_c| (Higham, Accuracy and Stability of
//! Numerical Algorithms, 2002, eq. 4.4); with at most n = 12 contacts (kissing number of equal
//! spheres) each below the guard's largest force k_n 0.1 r, a step's velocity differs by at
//! most dt / m 11 eps 12 k_n 0.1 r, and N steps add at most N times that (velocity Verlet is
//! linear in the force). Collisions can amplify a difference; over this run (each block moves
//! 1.6 d into the other) we allow a factor 10 for that. Positions differ by at most the run's
//! duration times the velocity bound.

use crate::common::*;
use std::path::Path;

const SCENE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../scenes/mpi/colliding_blocks.toml"
);
const STEPS: u64 = 4000;

/// The rows of a time series written by `dem_mpi --csv`.
fn series(path: &Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect()
}

fn check(extra: &[&str]) {
    check_on(2, extra);
}

fn check_on(np: usize, extra: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("state.bin");
    let steps = STEPS.to_string();
    let (csv1, csv2) = (dir.path().join("one.csv"), dir.path().join("two.csv"));
    let mut args = vec![SCENE, "--steps", &steps, "--state", out.to_str().unwrap()];
    args.extend_from_slice(&["--csv", csv2.to_str().unwrap()]);
    args.extend_from_slice(extra);
    let s = mpirun_ok(np, &args);
    let one_rank_csv = std::process::Command::new(env!("CARGO_BIN_EXE_dem_mpi"))
        .args([SCENE, "--steps", &steps, "--csv", csv1.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(one_rank_csv.status.success());
    let text = std::fs::read_to_string(Path::new(SCENE)).unwrap();
    let (sim, one) = one_rank(&text, STEPS);
    let two = read_state(&out);
    assert_eq!(two.len(), one.len(), "every particle arrives");
    // The decomposition was exercised: ghosts every step, particles crossing the cut.
    match extra.iter().position(|a| *a == "--grid") {
        Some(k) => {
            assert_eq!(s["grid"], extra[k + 1], "{s:?}");
            // every cut axis moved its cuts to the work's middle: inside the box
            for axis in ["x", "y", "z"] {
                if let Some(c) = s.get(&format!("cuts_{axis}")) {
                    assert!(!c.contains("0.0]") && c != "[]", "{axis}: {c}");
                }
            }
        }
        None => assert_eq!(s["axis"], "x", "{s:?}"),
    }
    assert!(s["migrants"].parse::<u64>().unwrap() > 0, "{s:?}");
    assert!(
        s["ghost_bytes_per_step"].parse::<f64>().unwrap() > 0.0,
        "{s:?}"
    );
    let p = &sim.particles;
    let (dv_bound, dx_bound) = reassociation_bounds(&sim, STEPS);
    let (dx, dv) = largest_differences(&one, &two);
    println!("{extra:?}: max |dx| = {dx:.3e} m (bound {dx_bound:.3e}), max |dv| = {dv:.3e} m/s (bound {dv_bound:.3e})");
    assert!(dv <= dv_bound, "velocity: {dv:e} > {dv_bound:e}");
    assert!(dx <= dx_bound, "position: {dx:e} > {dx_bound:e}");
    let total_mass: f64 = p.mass.iter().sum();
    let (a, b) = (series(&csv1), series(&csv2));
    assert_eq!(a.len(), b.len(), "same rows");
    // Columns: time, step, ke_translational, ..., pair_contacts (7), wall_contacts (8).
    for (ra, rb) in a.iter().zip(&b) {
        assert_eq!(ra[..2], rb[..2], "same time and step");
        let ke = ra[2];
        let tol = (2.0 * total_mass * ke).sqrt() * dv_bound + 1e-9 * ke;
        assert!(
            approx::abs_diff_eq!(ra[2], rb[2], epsilon = tol),
            "step {}: KE {} vs {}",
            ra[1],
            ra[2],
            rb[2]
        );
        for c in [7, 8] {
            assert!(
                approx::abs_diff_eq!(ra[c], rb[c], epsilon = 1.0),
                "step {}: column {c}: {} vs {}",
                ra[1],
                ra[c],
                rb[c]
            );
        }
    }
}

#[test]
fn two_ranks_with_rebalancing_match_one_rank_within_the_reassociation_bound() {
    check(&[]);
}

#[test]
fn two_ranks_with_a_fixed_middle_cut_match_one_rank_within_the_reassociation_bound() {
    check(&["--cuts", "1.231e-2", "--no-rebalance"]);
}

#[test]
fn a_two_by_two_grid_matches_one_rank_within_the_reassociation_bound() {
    check_on(4, &["--grid", "2x2x1"]);
}

#[test]
fn a_two_by_two_by_two_grid_matches_one_rank_within_the_reassociation_bound() {
    check_on(8, &["--grid", "2x2x2"]);
}
