//! Validation 1 with the OpenFOAM fluid side: tests/support/settling.rs.

#[test]
fn single_bead_settles_at_the_wen_yu_terminal_velocity() {
    crate::support::settling::check(crate::support::Fluid::OpenFoam);
}
