//! Validation 2 with the OpenFOAM fluid side: tests/coupled_common/ergun.rs.

mod coupled_common;

#[test]
fn packed_bed_pressure_drop_follows_ergun_at_three_velocities() {
    coupled_common::ergun::check(coupled_common::Fluid::OpenFoam);
}
