//! The two gas solvers on their own: accuracy against run time (duct, Taylor-Green), the
//! OpenFOAM meshes of the jet bed, jetbedFoam on a fixed bed.

#[path = "../support/mod.rs"]
mod support;

mod duct_accuracy;
mod openfoam_blocks;
mod openfoam_fixed_bed;
mod openfoam_mesh;
mod taylor_green;
