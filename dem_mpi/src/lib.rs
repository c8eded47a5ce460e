//! The DEM engine over MPI ranks (the `mpi` crate on OpenMPI).
//!
//! Each rank owns the particles of one box of a grid of boxes ([`decomp`]; slabs along the
//! longest axis by default), holds ghost copies of the particles of its neighbour boxes within
//! the neighbour cutoff of its faces (exchanged one axis after the other, so that edges and
//! corners get theirs too), and steps its particles with the `dem` crate's kernels (rayon
//! inside the rank). At every neighbour-list rebuild (decided over all ranks) the cuts are
//! rebalanced to equal work, particles that left their box migrate with their tangential histories
//! (carried by particle id, [`history`]), and the ghost layers are rebuilt ([`rank`]). One rank
//! is not handled here: the program then runs the `dem` engine itself. [`coupled`] is the DEM
//! side of a coupled run on ranks (program `dem_mpi_coupled`): rank 0 talks to the fluid side;
//! [`coupled_checkpoint`] its step checkpoints and resume; [`front`] its front-face record;
//! [`geometry`] the grid's geometry on the ranks (the whole grid on rank 0 alone); [`links`]
//! a rank's sessions with the fluid side; [`overfull`] the finish of the owners'
//! cells with the redistribution across their boxes;
//! [`gather`] the whole bed on rank 0 at the end; [`snapshot`] VTK snapshots of a run.
#![warn(missing_docs)]

pub mod checkpoint;
pub mod comm;
pub mod coupled;
pub mod coupled_checkpoint;
pub mod decomp;
pub mod front;
pub mod gather;
pub mod geometry;
pub mod links;
pub mod overfull;
pub mod rank;
pub mod series;
pub mod snapshot;
pub mod start;
pub mod state;
pub use rank_set::{history, wire};
