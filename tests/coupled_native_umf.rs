//! Validation 4 with the Rust-native fluid side: tests/coupled_common/umf.rs.

mod coupled_common;

#[test]
fn minimum_fluidization_velocity_from_a_ramp_lies_in_the_wen_yu_cell_network_bracket() {
    coupled_common::umf::check(coupled_common::Fluid::Native);
}
