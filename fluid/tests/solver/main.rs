//! The native gas solver: TVD advection, fast paths against the general path, the jet-bed
//! geometry, fixed-bed and tilted Poiseuille physics, workspace reuse.

mod advection_tvd;
mod fast_path_equals_general;
mod geometry_jetbed;
mod physics_fixed_bed;
mod physics_poiseuille_tilted;
mod workspace_reuse;
