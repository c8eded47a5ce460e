//! Wall time of the phases of [`crate::solver::Solver::step`], accumulated over steps, for
//! profiling the native gas step (`fluid_bench --phases`). Reading the clock costs ~20 ns per
//! phase, far below a step of a grid of any useful size.

use std::time::Instant;

/// Accumulated wall seconds per phase of the step (s) and the pressure iterations.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PhaseTimes {
    /// Steps accumulated.
    pub steps: u64,
    /// Particle-field checks (s).
    pub checks: f64,
    /// Cell pressure gradient and the near-wall least-squares velocity gradients (s).
    pub gradients: f64,
    /// Viscous rates and implicit wall coefficients (s).
    pub viscous: f64,
    /// Advective rate evaluations, TVD reconstruction included (s).
    pub advection: f64,
    /// Flux redistribution of the advective rates and the Heun average (s).
    pub redistribution: f64,
    /// Predictor velocities (s).
    pub predictor: f64,
    /// Rhie-Chow face velocities and Poisson coefficients (s).
    pub faces: f64,
    /// Right-hand side of the projection and the multigrid hierarchy build (s).
    pub pressure_setup: f64,
    /// MGPCG solve (s).
    pub pressure_solve: f64,
    /// Pressure CG iterations (sum over the steps).
    pub pressure_iterations: u64,
    /// Corrections of face and cell velocities and of the pressure (s).
    pub correction: f64,
    /// Continuity residual, finiteness check and state update (s).
    pub diagnostics: f64,
}

impl PhaseTimes {
    /// Sum of the phase times (s).
    pub fn total(&self) -> f64 {
        self.rows().iter().map(|r| r.1).sum()
    }

    /// `(name, seconds)` per phase, in step order.
    pub fn rows(&self) -> [(&'static str, f64); 11] {
        [
            ("checks", self.checks),
            ("gradients", self.gradients),
            ("viscous", self.viscous),
            ("advection", self.advection),
            ("redistribution", self.redistribution),
            ("predictor", self.predictor),
            ("faces", self.faces),
            ("pressure_setup", self.pressure_setup),
            ("pressure_solve", self.pressure_solve),
            ("correction", self.correction),
            ("diagnostics", self.diagnostics),
        ]
    }
}

/// A lap clock: [`Lap::lap`] returns the seconds since the previous lap (or the start).
#[derive(Debug)]
pub(crate) struct Lap(Instant);

impl Lap {
    pub(crate) fn start() -> Self {
        Lap(Instant::now())
    }

    pub(crate) fn lap(&mut self) -> f64 {
        let now = Instant::now();
        let d = now.duration_since(self.0).as_secs_f64();
        self.0 = now;
        d
    }
}
