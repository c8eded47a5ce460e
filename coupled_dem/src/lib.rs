//! The DEM side of a coupled CFD-DEM run, as a library.
//!
//! - [`side::DemSide`]: the answer to one fluid step: the gas interpolated to the particles,
//!   drag and pressure forces, ceil(dt_f / dt_p) DEM substeps, deposition of eps_g, beta and
//!   beta u_p into the message that sends them. No transport in it.
//! - [`run::run`]: the run over any [`coupling::Link`] (the shared-memory channel between two
//!   processes, or the in-process link between two threads): handshake, step order, resume,
//!   `coupling.csv`, the front-face record, checkpoints by the policy every side follows
//!   ([`coupling::checkpoints`]).
//! - [`front`] and [`bed`]: the front-face particle record and the bed geometry it uses.
//!
//! The DEM engine knows no gas; this crate joins it to the coupling. Progress and Ctrl-C are
//! the program's: they reach [`run::run`] as a callback and a flag.

pub mod bed;
pub mod checkpoint;
pub mod front;
pub mod memory;
pub mod record;
pub mod run;
pub mod side;

pub use checkpoint::{read_resume_point, ResumePoint};
pub use run::{
    check_first_step, connect_shared_memory, run, CoupledScene, CoupledSceneSpec, CoupledSummary,
    Progress, RunOptions,
};
pub use side::{
    allocate_fluid_forces, set_fluid_forces, substeps, Advanced, Coupler, DemSide, Exchange, Gas,
    Parcel, StepError, StepOutcome, SubstepTally,
};
