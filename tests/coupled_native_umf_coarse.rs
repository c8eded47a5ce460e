//! Validation 4 coarse-grained, native fluid side (docs/fidelity.md): the U_mf ramp of
//! scenes/validation/umf_coarse.toml (3,000 beads as 375 parcels of alpha = 2) against the
//! Wen-Yu cell-network bracket of its own packed bed at 99 % of the real beads' weight, within
//! 5 % as the resolved column (tests/coupled_common/umf.rs).

mod coupled_common;

#[test]
fn coarse_grained_minimum_fluidization_velocity_lies_in_the_wen_yu_bracket() {
    let (u, lo, hi) = coupled_common::umf::check_scene("umf_coarse", coupled_common::Fluid::Native);
    println!("coarse U_mf {u:.4} m/s, bracket [{lo:.4}, {hi:.4}] m/s");
}
