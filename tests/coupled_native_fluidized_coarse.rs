//! The fluidized column coarse-grained, native fluid side (docs/fidelity.md): 2,000 beads as
//! 250 parcels of alpha = 2 (scenes/validation/fluidized_coarse.toml, 2 s) held to the resolved
//! column's checks (tests/coupled_common/fluidized.rs): the momentum balance dp A = real
//! buoyant weight + wall force within 1 % of the weight, and fluidized (walls < 8 %). The
//! resolved column is run beside it for the wall-time ratio and the difference of the mean dp,
//! which must lie within 3 combined standard errors (the tolerance of the two fluid sides'
//! cross-check: two runs of a slugging bed are two realisations of a chaotic flow) or 2 %.

mod coupled_common;
use coupled_common::fluidized::{check_bed, COARSE, COLUMN};
use coupled_common::{record, Fluid};

/// Simulated time of a bed's run (it ends at its window's end), s.
fn sim_s(bed: &coupled_common::fluidized::Bed) -> f64 {
    bed.window.1
}

#[test]
fn coarse_grained_fluidized_column_carries_the_real_weight() {
    let coarse = check_bed(&COARSE, Fluid::Native, &[]);
    let resolved = check_bed(&COLUMN, Fluid::Native, &[]);
    let rel = (coarse.dp - resolved.dp) / resolved.dp;
    let se = (coarse.se.powi(2) + resolved.se.powi(2)).sqrt() / resolved.dp;
    let tol = 0.02f64.max(3.0 * se);
    println!(
        "coarse (alpha 2) against resolved: dp {:.3} against {:.3} Pa ({:+.2} %, tolerance {:.2} %), wall per simulated second {:.1} s against {:.1} s (ratio {:.3}); bubbling peak {:.2} against {:.2} Hz",
        coarse.dp,
        resolved.dp,
        100.0 * rel,
        100.0 * tol,
        coarse.wall / sim_s(&COARSE),
        resolved.wall / sim_s(&COLUMN),
        (coarse.wall / sim_s(&COARSE)) / (resolved.wall / sim_s(&COLUMN)),
        coarse.frequency,
        resolved.frequency
    );
    record(
        "native_fluidized_coarse_vs_resolved",
        "bed_pressure_drop_Pa",
        resolved.dp,
        coarse.dp,
        coarse.wall,
    );
    record(
        "native_fluidized_coarse_vs_resolved",
        "wall_s_per_simulated_s_coarse_over_resolved",
        1.0,
        (coarse.wall / sim_s(&COARSE)) / (resolved.wall / sim_s(&COLUMN)),
        coarse.wall + resolved.wall,
    );
    assert!(
        rel.abs() < tol,
        "coarse-grained dp {} Pa against the resolved {} Pa: {:+.2} %, tolerance {:.2} %",
        coarse.dp,
        resolved.dp,
        100.0 * rel,
        100.0 * tol
    );
}
