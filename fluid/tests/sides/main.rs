//! The native fluid side as a process on the protocol, and its own time step against
//! OpenFOAM's.

mod bench_own_dt;
mod process_coupled;
