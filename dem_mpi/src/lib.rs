//! The DEM engine over MPI ranks (the `mpi` crate on OpenMPI).
//!
//! Each rank owns the particles of one slab of the domain along its longest axis ([`decomp`]),
//! holds ghost copies of the particles of its neighbour slabs within the neighbour cutoff of its
//! faces, and steps its particles with the `dem` crate's kernels (rayon inside the rank). At
//! every neighbour-list rebuild (decided over all ranks) the cuts are rebalanced to equal
//! particle counts, particles that left their slab migrate with their tangential histories
//! (carried by particle id, [`history`]), and the ghost layers are rebuilt ([`rank`]). One rank
//! is not handled here: the program then runs the `dem` engine itself. [`coupled`] is the DEM
//! side of a coupled run on ranks (program `dem_mpi_coupled`): rank 0 talks to the fluid side;
//! [`coupled_checkpoint`] its step checkpoints and resume; [`gather`] the whole bed on rank 0
//! at the end.
#![warn(missing_docs)]

pub mod checkpoint;
pub mod comm;
pub mod coupled;
pub mod coupled_checkpoint;
pub mod decomp;
pub mod gather;
pub mod history;
pub mod rank;
pub mod series;
pub mod state;
pub mod wire;
