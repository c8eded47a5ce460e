//! The exchange between the sides: the in-process link, the transport's checks, two processes
//! over shared memory. Liveness limits are wall-clock times, so the suite's tests run one at a
//! time (`serial`).

/// Held by every test of the suite, so that they run one at a time.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Takes the suite's lock (a test that panicked while holding it does not block the rest).
pub fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

mod local_link;
mod transport_checks;
mod two_process;
