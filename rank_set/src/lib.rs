//! What a run on MPI ranks writes and reads that needs no MPI: the boxes of the ranks
//! ([`decomp`]), the particle records and messages that travel between them ([`wire`]), the
//! tangential histories keyed by particle ids ([`history`]), and the checkpoint sets with the
//! reader that joins a set into the whole run ([`set`]). The MPI engine (`dem_mpi`) builds on
//! it; a process without ranks (the one-process coupled DEM side) reads a set with it.
#![warn(missing_docs)]

pub mod decomp;
pub mod history;
pub mod set;
pub mod wire;
