//! CFD-DEM coupling: the grid both sides agree on, deposition of particles onto it,
//! interpolation of gas fields back to particles, drag laws, the exchange protocol
//! (PROTOCOL.md) and its iceoryx2 shared-memory transport. The C ABI for the OpenFOAM side is
//! the `coupling_c` package (c_abi/), over [`session`].
//!
//! Map of the modules (one job each):
//! * [`grid`] - Cartesian coupling grid with per-cell fluid fractions.
//! * [`kernel`] - wall-aware weight stencils (trilinear, centroid, cube).
//! * [`deposit`] - volume-conserving deposition of eps_g, beta, beta*u_p.
//! * [`redistribute`] - the excess of overfull cells moved to their neighbours (whole grid or a region of owned cells).
//! * [`interpolate`] - u_g and grad p from cells to particles.
//! * [`drag`] - drag laws (one file each) and the per-particle fluid force.
//! * [`fields`] - the field blocks in protocol layout.
//! * [`protocol`] - message layout and handshake checks (PROTOCOL.md).
//! * [`copy`] - copy into shared memory with a fused finiteness check.
//! * [`transport`] - iceoryx2 channel: loans, wake-ups, heartbeats, /dev/shm check.
//! * [`session`] - the two sides' handshake / step / shutdown API.
//! * [`window`] - the layers of the grid a part of the bed needs (a DEM rank's window).
//! * [`mod@bench`] - the `exchange` benchmark (exchange_ms against memcpy_ms).
//!
//! This crate depends on neither `dem` nor any fluid solver.
#![warn(missing_docs)]

pub mod bench;
pub mod checkpoints;
pub mod copy;
pub mod deposit;
pub mod drag;
pub mod error;
pub mod fields;
pub mod grid;
pub mod interpolate;
pub mod kernel;
pub mod link;
pub mod local;
pub mod message;
pub mod protocol;
pub mod redistribute;
pub mod selftest;
pub mod session;
pub mod transport;
pub mod window;

pub use deposit::{DepositOptions, DepositionReport, Depositor, DragWeights, Particles};
pub use drag::{
    beta, fluid_force, parcel_fluid_force, DragInput, DragLaw, FluidForce, FluidForceInput,
};
pub use error::{CouplingError, Result};
pub use fields::{DemFields, FluidFieldsView, DEM_COMPONENTS, FLUID_COMPONENTS};
pub use grid::CouplingGrid;
pub use interpolate::{GasAtParticle, GasSampler, Interpolator, SAMPLE_CHUNK};
pub use kernel::Kernel;
pub use link::Link;
pub use local::LocalLink;
pub use session::{GridSpec, Incoming, Session, SessionConfig, StepMessage};
pub use transport::Side;
