//! Faults during coupled runs: killed or stopped sides and ranks, a full disk, a vanished peer.
//! Their limits are wall-clock times (a fault must end the run within 5 s), so the suite's tests
//! run one at a time (`serial`): a heavy neighbour on the same cores would eat the margin.

#[path = "../support/mod.rs"]
mod support;

/// Held by every test of the suite, so that they run one at a time.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Takes the suite's lock (a test that panicked while holding it does not block the rest).
pub fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

mod chaos;
mod dem_ranks;
mod disk_full;
mod front_ranks;
mod openfoam_liveness;
mod overfull_ranks;
mod stage_ranks;
mod stall;
