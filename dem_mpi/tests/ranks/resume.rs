//! A run on 2 ranks stopped at a checkpoint and resumed on 2 ranks ends in the state of the
//! uninterrupted 2-rank run, bit for bit (each rank takes back its particles, ghosts, lists,
//! histories, cuts and exchange plan, so every later force is summed in the same order). The
//! scene is scenes/mpi/colliding_blocks.toml (400 beads, two blocks at +-2 m/s meeting at the
//! cut: contacts across the face, migrations and rebuilds on both sides of the resume). A set
//! is refused with another text of the scene, naming what to change.
//!
//! The same set resumed on 3 ranks (every rank reads the whole set, the run is cut anew:
//! `RankSim::redistributed`) ends within the reassociation bound of `two_ranks_vs_one` of the
//! uninterrupted 2-rank run: the states are equal at step 2000 and differ afterwards only by
//! the order of force sums (Higham's bound on 12 contact forces at the guard's largest force,
//! over the 2000 steps after the resume, a factor 10 for collisional amplification).

use crate::common::*;

const STEPS: &str = "4000";

#[test]
fn two_rank_run_resumes_bitwise_and_on_three_ranks_within_the_reassociation_bound() {
    let t0 = std::time::Instant::now();
    let dir = tempfile::tempdir().unwrap();
    let scene = format!(
        "{}/../scenes/mpi/colliding_blocks.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let straight = mpirun_ok(
        2,
        &[&scene, "--steps", STEPS, "--state", &path("straight.bin")],
    );
    let cp = path("cp");
    let first = mpirun_ok(
        2,
        &[
            &scene,
            "--steps",
            "2000",
            "--checkpoint-dir",
            &cp,
            "--checkpoint-every",
            "500",
        ],
    );
    let marker = std::fs::read_to_string(dir.path().join("cp/checkpoint.txt")).unwrap();
    assert!(
        marker.contains("ranks 2") && marker.contains("step 2000"),
        "{marker}"
    );
    // the set resumed on `np` ranks to the end, its final state written to `out`
    let resume_on = |np: usize, out: &str| {
        mpirun_ok(
            np,
            &[
                &scene,
                "--resume",
                &cp,
                "--steps",
                STEPS,
                "--state",
                &path(out),
            ],
        )
    };
    let rest = resume_on(2, "resumed.bin");
    assert_eq!(rest["steps"], "2000", "{rest:?}");
    assert!(
        straight["redistributions"] != "0" && first["migrants"] != "0",
        "the scene must migrate and rebuild: {straight:?} {first:?}"
    );
    assert_eq!(
        read_state(&dir.path().join("resumed.bin")),
        read_state(&dir.path().join("straight.bin")),
        "2 ranks resumed at step 2000 vs 2 ranks straight, bitwise"
    );
    let three = resume_on(3, "three.bin");
    assert_eq!(three["steps"], "2000", "{three:?}");
    let (sim, _) = one_rank(&std::fs::read_to_string(&scene).unwrap(), 1);
    let (dv_bound, dx_bound) = reassociation_bounds(&sim, 2000);
    let (dx, dv) = largest_differences(
        &read_state(&dir.path().join("straight.bin")),
        &read_state(&dir.path().join("three.bin")),
    );
    println!(
        "resumed on 3 ranks: max |dx| = {dx:.3e} m (bound {dx_bound:.3e}), max |dv| = {dv:.3e} m/s (bound {dv_bound:.3e})"
    );
    assert!(dv <= dv_bound, "velocity: {dv:e} > {dv_bound:e}");
    assert!(dx <= dx_bound, "position: {dx:e} > {dx_bound:e}");
    let changed = path("changed.toml");
    let mut t: toml::Table = std::fs::read_to_string(&scene).unwrap().parse().unwrap();
    let contact = t["contact"].as_table_mut().unwrap();
    contact.insert("friction".into(), toml::Value::Float(0.3));
    std::fs::write(&changed, toml::to_string(&t).unwrap()).unwrap();
    let other = mpirun(2, &[&changed, "--resume", &cp, "--steps", STEPS]);
    let err = String::from_utf8_lossy(&other.stderr);
    assert!(
        !other.status.success() && err.contains("another text of the scene"),
        "{err}"
    );
    eprintln!(
        "two_rank_run_resumes_bitwise: {:.1} s",
        t0.elapsed().as_secs_f64()
    );
}

/// A run on a 2 x 2 x 1 grid of ranks stopped at step 2000 and resumed: on the same 4 ranks
/// (the set's own boxes and exchange plans, whatever the options say) bitwise the straight
/// grid run; on 2 ranks as slabs (the run cut anew) within the reassociation bound of the
/// test above.
#[test]
fn a_grid_run_resumes_bitwise_and_as_slabs_on_another_count() {
    let dir = tempfile::tempdir().unwrap();
    let scene = format!(
        "{}/../scenes/mpi/colliding_blocks.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let grid = ["--grid", "2x2x1"];
    let run = |np: usize, args: &[&str], extra: &[&str]| {
        let mut all = vec![scene.as_str()];
        all.extend_from_slice(args);
        all.extend_from_slice(extra);
        mpirun_ok(np, &all)
    };
    let straight = run(
        4,
        &["--steps", STEPS, "--state", &path("straight.bin")],
        &grid,
    );
    assert_eq!(straight["grid"], "2x2x1", "{straight:?}");
    let cp = path("cp");
    run(4, &["--steps", "2000", "--checkpoint-dir", &cp], &grid);
    let rest = run(
        4,
        &[
            "--resume",
            &cp,
            "--steps",
            STEPS,
            "--state",
            &path("resumed.bin"),
        ],
        &[],
    );
    assert_eq!(rest["grid"], "2x2x1", "the set's own boxes: {rest:?}");
    assert_eq!(
        read_state(&dir.path().join("resumed.bin")),
        read_state(&dir.path().join("straight.bin")),
        "2 x 2 grid resumed at step 2000 vs straight, bitwise"
    );
    let slabs = run(
        2,
        &[
            "--resume",
            &cp,
            "--steps",
            STEPS,
            "--state",
            &path("slabs.bin"),
        ],
        &[],
    );
    assert_eq!(slabs["axis"], "x", "{slabs:?}");
    let (sim, _) = one_rank(&std::fs::read_to_string(&scene).unwrap(), 1);
    let (dv_bound, dx_bound) = reassociation_bounds(&sim, 2000);
    let (dx, dv) = largest_differences(
        &read_state(&dir.path().join("straight.bin")),
        &read_state(&dir.path().join("slabs.bin")),
    );
    println!("grid set resumed on 2 slabs: max |dx| = {dx:.3e} m (bound {dx_bound:.3e}), max |dv| = {dv:.3e} m/s (bound {dv_bound:.3e})");
    assert!(dv <= dv_bound, "velocity: {dv:e} > {dv_bound:e}");
    assert!(dx <= dx_bound, "position: {dx:e} > {dx_bound:e}");
}
