//! Interrupted, chunked and extended coupled runs resume bitwise: native, OpenFOAM, MPI ranks.

#[path = "../support/mod.rs"]
mod support;

use std::sync::{RwLock, RwLockReadGuard, RwLockWriteGuard};

/// Held shared by every test of the suite, and alone by the heaviest: the OpenFOAM move to 4
/// DEM ranks with 4 processors puts 8 busy-polling MPI processes on the 2 cores, and beside
/// another coupled test its DEM side went silent past the fluid side's 3 s liveness window
/// (2026-12-25: 1 failure in 3 suite runs, at e8bde57 and after; 3 passes in 3 alone).
static LOAD: RwLock<()> = RwLock::new(());

/// A test's share of the machine (any number run side by side).
pub fn shared() -> RwLockReadGuard<'static, ()> {
    LOAD.read().unwrap_or_else(|e| e.into_inner())
}

/// The whole machine for one test (a test that panicked does not block the rest).
pub fn alone() -> RwLockWriteGuard<'static, ()> {
    LOAD.write().unwrap_or_else(|e| e.into_inner())
}

mod native;
mod openfoam;
mod ranks;
