//! The DEM engine: contact physics against analytic answers, walls, settling, determinism
//! across thread counts, the pair kernels, tangential histories, the stability guard.

#[path = "../common/mod.rs"]
mod common;

mod determinism;
mod history_lifetime;
mod pair_kernel;
mod pair_kernel_f32;
mod physics_friction;
mod physics_frozen;
mod physics_linear_drag;
mod physics_restitution;
mod physics_settling;
mod physics_walls;
mod stability_guard;
