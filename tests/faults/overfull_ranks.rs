//! Overfull cells on DEM ranks: the excess of a cell above the coupling's max_solid_fraction
//! is redistributed across the owners' boxes of cells as on the whole grid
//! (dem_mpi::overfull), so a packed bed gives the one-process run on slabs and on a grid of
//! boxes. The scene: the small jet bed of the extreme cases (scenes/validation/jet_extreme.toml,
//! the paper's beads, jets and 1.71 mm grid) with its touching hcp lattice (solid fraction
//! 0.74 against the limit 0.7): cells are overfull in the bulk on both sides of every cut
//! from the first step. K = 20 fluid steps of the native side, on one process, 2 slabs
//! (cut across x at cell 8 of 16) and a 2 x 1 x 2 grid (and across z at 6 of 13).
//!
//! Reference: the one-process run. The runs are one realisation whose states differ only by
//! reassociated force sums within a rank (~1e-15 m, docs/mpi.md), so the bounds are rounding
//! grown through 20 fluid steps, not physics: every step's redistributed volume within 1e-12
//! relative (sums of ~2000 beads' weights), every pressure-drop sample within 1e-9 of the
//! mean drop, final positions within 1e-12 m. Measured 2026-12-25: redistributed volumes and
//! dp samples identical, positions 1.7e-18 m apart, on both cuts. Before the redistribution
//! crossed the cuts (each owner placed its cells' excess among its own cells; restored for the
//! measurement), the slabs' run differed by 3.0e-7 in a step's redistributed volume, 96 Pa in
//! a dp sample (of a mean 26,422 Pa) and 5.1e-8 m in a position, and this test failed; the
//! launcher's mean drops were 9599.96 (slabs) and 9519.28 Pa (grid) against 9578.77 Pa.

use crate::support::resume::run_script;
use crate::support::{bed_pressure_drop, renamed_scene, root, series_xy};

const K: u64 = 20;

/// One run's record.
struct Run {
    /// The redistributed volume of every step (s, m^3).
    redistributed: Vec<(f64, f64)>,
    /// Inlet minus outlet pressure at every monitor sample (s, Pa).
    dp: Vec<(f64, f64)>,
    /// Final positions by particle id, m.
    positions: Vec<[f64; 3]>,
}

/// Runs scene `name` for K steps with the DEM options `ranks`.
fn run(name: &str, ranks: &[&str]) -> Run {
    let k = K.to_string();
    let mut args = vec!["--force", "--steps", &k];
    args.extend(ranks);
    let out = run_script(&renamed_scene("jet_extreme", name), &args);
    assert!(out.status.success(), "{name} {args:?} failed");
    let dir = root().join(format!("target/runs/{name}_steps{K}"));
    let csv = dir.join("dem/coupling.csv");
    let cp = dem::checkpoint::load(&dir.join("dem/checkpoint.bin")).expect("final DEM state");
    let p = &cp.sim.particles;
    let mut by_id: Vec<(u32, [f64; 3])> = p.id.iter().copied().zip(p.position.clone()).collect();
    by_id.sort_by_key(|r| r.0);
    Run {
        redistributed: series_xy(&csv, Some("t"), "redistributed_volume"),
        dp: bed_pressure_drop(&dir),
        positions: by_id.into_iter().map(|r| r.1).collect(),
    }
}

#[test]
fn overfull_cells_across_the_cuts_give_the_one_process_bed() {
    let _serial = crate::serial();
    let one = run("overfull_ranks_one", &[]);
    assert_eq!(one.redistributed.len() as u64, K);
    assert!(
        one.redistributed.iter().all(|r| r.1 > 0.0),
        "the packed bed has overfull cells every step"
    );
    let mean = one.dp.iter().map(|s| s.1).sum::<f64>() / one.dp.len() as f64;
    for (name, ranks) in [
        ("overfull_ranks_slabs", &["--ranks", "2"][..]),
        (
            "overfull_ranks_grid",
            &["--ranks", "4", "--grid", "2x1x2"][..],
        ),
    ] {
        let many = run(name, ranks);
        let moved = one
            .redistributed
            .iter()
            .zip(&many.redistributed)
            .map(|(a, b)| (a.1 - b.1).abs() / a.1)
            .fold(0.0, f64::max);
        assert_eq!(many.dp.len(), one.dp.len(), "{name}: monitor samples");
        let dp = one
            .dp
            .iter()
            .zip(&many.dp)
            .map(|(a, b)| (a.1 - b.1).abs())
            .fold(0.0, f64::max);
        let dx = one
            .positions
            .iter()
            .zip(&many.positions)
            .flat_map(|(a, b)| (0..3).map(move |c| (a[c] - b[c]).abs()))
            .fold(0.0, f64::max);
        println!(
            "{name}: redistributed volume off by {moved:.3e} (relative), dp samples by {dp:.3e} Pa \
             of a mean {mean:.2} Pa, positions by {dx:.3e} m"
        );
        assert!(
            moved <= 1e-12,
            "{name}: redistributed volume off by {moved:e}"
        );
        assert!(dp <= 1e-9 * mean, "{name}: dp off by {dp:e} Pa");
        assert!(dx <= 1e-12, "{name}: positions off by {dx:e} m");
    }
}
