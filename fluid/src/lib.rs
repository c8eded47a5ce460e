//! Rust-native fluid solver: volume-averaged incompressible gas (Model A of docs/design.md, "Gas")
//! on the coupling grid with embedded-boundary cut cells, a projection method with an MGPCG
//! pressure solver, and the coupling protocol's fluid side.
//!
//! Map of the modules:
//! * [`mod@bench`] - the `fluid` benchmark (single-phase jet into the bed, cell_steps_per_s).
//! * [`free_jet`] - the paper's jet into still gas against the turbulent round free jet.
//! * [`case`] - the scene's `[fluid]` table (same keys as the OpenFOAM side) and the jet layout.
//! * [`geometry`] - level sets and cut-cell moments (volume and area fractions, wall patches).
//! * [`initial`] - initial velocity fields other than rest (the Taylor-Green vortex).
//! * [`monitors`] - pressure tap, inlet/outlet pressure and flows as CSV.
//! * [`output`] - VTK field files and checkpoints.
//! * [`poisson`] - multigrid-preconditioned CG for the pressure equation.
//! * [`profile`] - time per stage of the solver step ([`mod@step`]).
//! * [`run`] - the fluid process (coupled via the `coupling` Session, or standalone).
//! * [`solver`] - Model A gas equations, boundary conditions, the solver state and time step.
//! * [`mod@step`] - the time step as named, timed stages (one file each).
//! * [`viscous`] - the implicit viscous term of the predictor (low cell Reynolds numbers).
//! * `workspace` - the step's work arrays, kept between steps (not part of checkpoints).
#![warn(missing_docs)]
// Grid code indexes several arrays by the same axis or cell index; index loops say that more
// plainly than zipped iterators.
#![allow(clippy::needless_range_loop)]

pub mod bench;
pub mod case;
pub mod error;
pub mod fault;
pub mod free_jet;
pub mod geometry;
pub mod initial;
pub mod monitors;
pub mod output;
pub mod poisson;
pub mod profile;
pub mod run;
pub mod solver;
pub mod step;
pub mod viscous;
mod workspace;

pub use error::{FluidError, Result};
pub use geometry::{Geometry, LevelSet};
pub use solver::{
    Boundaries, FaceBc, FluidParams, InflowPatch, ParticleFields, Solver, State, WallInflow,
};
