//! The OpenFOAM decomposition of a case whose processors each exchange their own box of
//! coupling-grid cells with a DEM rank (`generate_case.py --blocks`, `jetbedDecompose`,
//! docs/mpi.md "Pairing"), on the fluidized column (scenes/validation/fluidized.toml: a
//! blockMesh box of 8 x 40 x 4 cells of 2.5 mm).
//!
//! Reference: blockMesh numbers the cells of one block x fastest, then y, then z, so cell
//! i = ix + 8 (iy + 40 iz) has its centroid in grid cell (ix, iy, iz); with the slabs x:0,3,8
//! processor 0 must get exactly the cells with ix < 3 (480 cells) and processor 1 the rest
//! (800); with the grid of boxes x:0,3,8;z:0,1,4 processor (ix >= 3) + 2 (iz >= 1), the
//! numbering of the DEM ranks' boxes (rank = bx + Px (by + Py bz)). Exact: a centroid lies
//! half a cell from every layer boundary. The refusals name `--blocks` and what is allowed.

use super::openfoam_mesh::{run, setup, SERIAL};
use crate::support::root;
use std::process::Command;

/// `generate_case.py` on the column with `args`, as the fluid side of a coupled run.
fn generate(case: &std::path::Path, args: &[&str]) -> std::process::Output {
    Command::new("python3")
        .arg(root().join("openfoam_case/generate_case.py"))
        .arg(root().join("scenes/validation/fluidized.toml"))
        .arg(case)
        .args(["--coupled", "blocks_test"])
        .args(args)
        .output()
        .expect("python3 runs")
}

/// The labels of a `labelList` file written by OpenFOAM in ASCII (count, then one per line).
fn labels(text: &str) -> Vec<i64> {
    let body = &text[text.find("\n(").expect("a list") + 2..];
    let body = &body[..body.find(')').expect("the list's end")];
    body.split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect()
}

/// The column's case in `case` generated for `np` processors with `--blocks blocks`, meshed
/// and decomposed by jetbedDecompose: its log and the processor of each cell.
fn decompose(case: &std::path::Path, np: &str, blocks: &str) -> (String, Vec<i64>) {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    setup();
    let out = generate(case, &["--np", np, "--blocks", blocks]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    run(
        Command::new(root().join("scripts/openfoam_mesh.sh")).arg(case),
        "scripts/openfoam_mesh.sh",
    );
    let log = run(
        Command::new(root().join("scripts/openfoam_run.sh"))
            .args(["jetbedDecompose", "-case"])
            .arg(case),
        "jetbedDecompose",
    );
    let text = std::fs::read_to_string(case.join("constant/cellDecomposition")).unwrap();
    (log, labels(&text))
}

#[test]
fn blocks_decompose_the_column_by_its_grid_layers() {
    let case = root().join("target/openfoam/cases/test_blocks_column");
    let (log, got) = decompose(&case, "2", "x:0,3,8");
    let grid = std::fs::read_to_string(case.join("system/couplingGrid")).unwrap();
    assert!(grid.contains("x       (0 3 8);"), "{grid}");
    assert!(grid.contains("y       (0 40);"), "{grid}");
    assert!(
        log.contains("block 0: cells (0 0 0)..(3 40 4), 480 mesh cells"),
        "{log}"
    );
    let want: Vec<i64> = (0..1280).map(|i| i64::from(i % 8 >= 3)).collect();
    assert_eq!(got, want, "processor of each cell (x fastest)");
}

#[test]
fn a_grid_of_boxes_decomposes_the_column_in_rank_order() {
    let case = root().join("target/openfoam/cases/test_boxes_column");
    let (log, got) = decompose(&case, "4", "x:0,3,8;z:0,1,4");
    // box 3: x layers 3..8, all of y, z layers 1..4: 5 x 40 x 3 cells
    assert!(
        log.contains("block 3: cells (3 0 1)..(8 40 4), 600 mesh cells"),
        "{log}"
    );
    let want: Vec<i64> = (0..1280)
        .map(|i| i64::from(i % 8 >= 3) + 2 * i64::from(i / 320 >= 1))
        .collect();
    assert_eq!(got, want, "processor of each cell (x fastest)");
}

#[test]
fn blocks_that_do_not_cut_the_grid_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    for (i, (args, says)) in [
        (
            &["--np", "2", "--blocks", "x:0,4,9"][..],
            "rising from 0 to the grid's cell count",
        ),
        (&["--np", "2", "--blocks", "w:0,4,8"][..], "AXIS x, y or z"),
        (
            &["--np", "3", "--blocks", "x:0,4,8"][..],
            "2 blocks for 3 processors",
        ),
        (&["--np", "2", "--blocks", "x:0,4,4,8"][..], "rising"),
        (
            &["--np", "4", "--blocks", "x:0,4,8;x:0,2,8"][..],
            "at most once",
        ),
        (
            &["--np", "2", "--blocks", "x:0,4,8;z:0,2,4"][..],
            "4 blocks for 2 processors",
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let out = generate(&dir.path().join(format!("case_{i}")), args);
        let msg = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?} accepted: {msg}");
        assert!(
            msg.contains("--blocks") && msg.contains(says),
            "{args:?}: {msg}"
        );
    }
}
