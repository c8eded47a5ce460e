//! The coupled validations against independent references (settling, Ergun, U_mf, the fluidized
//! plateau, the drag calibration), each with both fluid sides where both apply.

#[path = "../support/mod.rs"]
mod support;

mod fluid_sides_cross_check;
mod fluidized_deep_study;
mod native_calibrate;
mod native_ergun;
mod native_settling;
mod native_umf;
mod native_umf_coarse;
mod openfoam_ergun;
mod openfoam_settling;
mod openfoam_umf;
