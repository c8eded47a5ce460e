//! Validation 1 with the OpenFOAM fluid side: tests/coupled_common/settling.rs.

mod coupled_common;

#[test]
fn single_bead_settles_at_the_wen_yu_terminal_velocity() {
    coupled_common::settling::check(coupled_common::Fluid::OpenFoam);
}
