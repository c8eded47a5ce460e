//! Fault injection for the launcher's tests (tests/faults/stall.rs): a fluid side that stays
//! alive but stops stepping, as a deadlock would. Off unless the environment asks for it.

/// The environment variable that makes the fluid side stall before fluid step K: it keeps
/// its process and its coupling heartbeats (a separate thread) alive and never steps again.
pub const STALL_AT_STEP: &str = "JETBED_FAULT_STALL_AT_STEP";

/// The step [`STALL_AT_STEP`] names, if it is set to a whole number.
pub fn stall_step() -> Option<u64> {
    std::env::var(STALL_AT_STEP).ok()?.trim().parse().ok()
}

/// Stalls forever (sleeping) if `step` is the step [`STALL_AT_STEP`] names.
pub fn stall_if_asked(stall_at: Option<u64>, step: u64) {
    if stall_at == Some(step) {
        eprintln!("fluid: {STALL_AT_STEP}={step}: stalling here on purpose (fault injection)");
        loop {
            std::thread::sleep(std::time::Duration::from_secs(3600));
        }
    }
}
