//! Validation 2 with the Rust-native fluid side: tests/support/ergun.rs.

#[test]
fn packed_bed_pressure_drop_follows_ergun_at_three_velocities() {
    crate::support::ergun::check(crate::support::Fluid::Native);
}
