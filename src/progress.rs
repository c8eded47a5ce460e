//! What the user sees while a run goes and how they stop it: the terminal's progress bars and
//! the Ctrl-C handler, owned by the program (the libraries take a callback and a flag).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

/// Installs (once per process) a Ctrl-C handler that raises the returned flag; runs given the
/// flag write a checkpoint and stop cleanly when it is raised.
pub fn ctrl_c_flag() -> Arc<AtomicBool> {
    static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
    FLAG.get_or_init(|| {
        let f = Arc::new(AtomicBool::new(false));
        let g = f.clone();
        let _ = ctrlc::set_handler(move || g.store(true, Ordering::SeqCst));
        f
    })
    .clone()
}

/// A DEM run's progress bar on stderr: steps, simulated time, steps/s and ETA.
pub struct StepBar(indicatif::ProgressBar);

impl StepBar {
    /// A bar with no length yet (the run sets it at its first update).
    pub fn new() -> Self {
        let b = indicatif::ProgressBar::new(0);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:30} {pos}/{len} steps  {msg}  {per_sec}  ETA {eta}",
            )
            .expect("a valid progress template"),
        );
        StepBar(b)
    }
}

impl dem::run::Progress for StepBar {
    fn update(&self, step: u64, total: u64, time: f64) {
        self.0.set_length(total);
        self.0.set_position(step);
        self.0.set_message(format!("t = {time:.4e} s"));
    }

    fn finish(&self, cleanly: bool) {
        if cleanly {
            self.0.finish();
        } else {
            self.0.abandon();
        }
    }
}

/// A spinner with a message, for preparations of unknown length (benchmark states); the
/// returned closure updates it, and dropping the spinner clears it.
pub struct Spinner(indicatif::ProgressBar);

impl Spinner {
    /// A new spinner on stderr.
    pub fn new() -> Self {
        Spinner(indicatif::ProgressBar::new_spinner())
    }

    /// Shows `message` and advances the spinner.
    pub fn say(&self, message: &str) {
        self.0.set_message(message.to_string());
        self.0.tick();
    }
}

impl Drop for Spinner {
    fn drop(&mut self) {
        self.0.finish_and_clear();
    }
}
