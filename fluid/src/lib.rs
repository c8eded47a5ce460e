//! Rust-native fluid solver: volume-averaged incompressible gas (Model A of DESIGN.md section 3)
//! on the coupling grid with embedded-boundary cut cells, a projection method with an MGPCG
//! pressure solver, and the coupling protocol's fluid side.
//!
//! Map of the modules:
//! * [`geometry`] - level sets and cut-cell moments (volume and area fractions, wall patches).
//! * [`poisson`] - multigrid-preconditioned CG for the pressure equation.
#![warn(missing_docs)]

pub mod error;
pub mod geometry;
pub mod poisson;

pub use error::{FluidError, Result};
