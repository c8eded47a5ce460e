//! Interrupted, chunked and extended coupled runs resume bitwise: native, OpenFOAM, MPI ranks.

#[path = "../support/mod.rs"]
mod support;

mod native;
mod openfoam;
mod ranks;
