//! Bad input stops every rank with a message naming the quantity, its value and the allowed
//! range, and writes no final state.

use crate::common::*;

const SCENE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../scenes/mpi/colliding_blocks.toml"
);

fn fails_with(np: usize, args: &[&str], needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("state.bin");
    let mut all = args.to_vec();
    all.extend_from_slice(&["--steps", "10", "--state", out.to_str().unwrap()]);
    let o = mpirun(np, &all);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{args:?} should fail");
    for n in needles {
        assert!(err.contains(n), "{args:?}: {n:?} missing from:\n{err}");
    }
    assert!(!out.exists(), "no final state on error");
}

#[test]
fn more_ranks_than_particles_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("one.toml");
    let text = std::fs::read_to_string(SCENE).unwrap();
    // One particle: keep the walls and contact law, replace the insertion.
    let head = &text[..text.find("[[insert]]").unwrap()];
    std::fs::write(
        &path,
        format!(
            "{head}[[insert]]\ntype = \"particle\"\nposition = [1e-2, 1e-3, 3e-3]\n\
             diameter = 1.231e-3\ndensity = 2615.0\n"
        ),
    )
    .unwrap();
    fails_with(
        2,
        &[path.to_str().unwrap()],
        &["ranks = 2", "1 particles", "allowed: 1 <= ranks <= 1"],
    );
}

#[test]
fn slabs_thinner_than_the_neighbour_cutoff_are_refused() {
    // Three slabs along x with a middle one 0.5 mm thick; the cutoff is 2 r + skin = 1.354 mm.
    fails_with(
        3,
        &[SCENE, "--cuts", "1.0e-2,1.05e-2", "--no-rebalance"],
        &[
            "slab thickness of rank 1",
            "5.0",
            "allowed: >= the neighbour cutoff",
            "1.354",
        ],
    );
}

#[test]
fn a_wrong_number_of_cuts_and_an_unknown_axis_are_refused() {
    fails_with(
        2,
        &[SCENE, "--cuts", "1e-2,2e-2"],
        &["--cuts has 2 values", "exactly ranks - 1 = 1"],
    );
    fails_with(
        2,
        &[SCENE, "--axis", "w"],
        &["--axis is 'w'", "allowed: x, y or z"],
    );
}

#[test]
fn a_bad_grid_of_ranks_is_refused_naming_what_is_allowed() {
    fails_with(
        4,
        &[SCENE, "--grid", "2x2"],
        &["--grid is \"2x2\"", "PxxPyxPz"],
    );
    fails_with(
        4,
        &[SCENE, "--grid", "2x1x1"],
        &["has 2 ranks but the run has 4", "product is the rank count"],
    );
    fails_with(
        4,
        &[SCENE, "--grid", "2x2x1", "--axis", "x"],
        &["--grid with --axis"],
    );
    fails_with(
        4,
        &[SCENE, "--grid", "2x2x1", "--cuts", "1e-2"],
        &["--cuts has 1 values", "(Px - 1) + (Py - 1) + (Pz - 1) = 2"],
    );
    // three layers along y of a 7.386 mm box, the middle one 0.5 mm thick
    fails_with(
        6,
        &[
            SCENE,
            "--grid",
            "2x3x1",
            "--cuts",
            "1.2e-2,3e-3,3.5e-3",
            "--no-rebalance",
        ],
        &[
            "thickness of layer 1 of the rank grid",
            "axis y",
            "allowed: >= the neighbour cutoff",
        ],
    );
}
