//! Validation 4 with the OpenFOAM fluid side: tests/support/umf.rs.

#[test]
fn minimum_fluidization_velocity_from_a_ramp_lies_in_the_wen_yu_cell_network_bracket() {
    crate::support::umf::check(crate::support::Fluid::OpenFoam);
}
