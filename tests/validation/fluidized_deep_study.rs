//! Study, on demand (`cargo test --release --test validation fluidized_deep_study:: -- --ignored
//! --nocapture`; ~12 min native, ~13 min OpenFOAM on 2 cores, so not in the CI suite): the
//! issue's plain fluidized plateau, time-averaged dp within 3 % of the buoyant weight per area,
//! on scenes/validation/fluidized_deep.toml (4,000 beads, a 50 mm bed, 5 s window), with the
//! same momentum-balance and fluidization checks as the CI column (tests/support/
//! fluidized.rs). Results rows `coupled_*_fluidized_deep` in target/validation/results.csv.

use crate::support::fluidized::{check_bed, DEEP};
use crate::support::Fluid;

#[test]
#[ignore = "study: ~12 min on 2 cores; run with --ignored"]
fn deep_bed_plateau_native() {
    check_bed(&DEEP, Fluid::Native, &[]);
}

#[test]
#[ignore = "study: ~13 min on 2 cores; run with --ignored"]
fn deep_bed_plateau_openfoam() {
    check_bed(&DEEP, Fluid::OpenFoam, &["--np", "2"]);
}
