//! Time of the stages of [`crate::solver::Solver::step`] ([`crate::step`], one field per
//! stage, in step order), accumulated over steps, as the DEM step's stage times are: printed
//! per step by `fluid_native`, `fluid_bench`, `jetbed bench fluid` and `fluid_profile`. The clock is the wall clock, or the
//! process's CPU time (all threads; Linux `CLOCK_PROCESS_CPUTIME_ID`) where
//! [`PhaseTimes::cpu_clock`] is set: on a machine shared with other jobs the CPU time of a
//! single-threaded run is the steadier measure. Reading either clock costs well under a
//! microsecond per phase, far below a step of a grid of any useful size.

use std::time::Instant;

/// Accumulated wall seconds per phase of the step (s) and the pressure iterations.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PhaseTimes {
    /// Measure process CPU time instead of wall time (Linux only; elsewhere wall time).
    pub cpu_clock: bool,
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
    /// CG iterations of the implicit viscous solves (sum over steps, stages and components;
    /// 0 where the viscous term was explicit). Their time is in `predictor`.
    pub viscous_iterations: u64,
    /// Implicit viscous solves (one per component and predictor stage).
    pub viscous_solves: u64,
    /// Steps that took the viscous term implicitly.
    pub implicit_viscous_steps: u64,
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

    /// One line per stage, `"{prefix} {name:>15}: {ms:8.2} ms/step {share:5.1} %"`, the
    /// times divided by `steps` (the steps they were accumulated over; at least 1).
    pub fn lines(&self, prefix: &str, steps: u64) -> Vec<String> {
        let (tot, k) = (self.total(), steps.max(1) as f64);
        self.rows()
            .iter()
            .map(|(name, t)| {
                let share = if tot > 0.0 { 100.0 * t / tot } else { 0.0 };
                format!(
                    "{prefix} {name:>15}: {:8.2} ms/step {share:5.1} %",
                    1e3 * t / k
                )
            })
            .collect()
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
pub(crate) struct Lap {
    wall: Instant,
    cpu: Option<f64>,
}

#[cfg(target_os = "linux")]
fn process_cpu_time() -> Option<f64> {
    #[repr(C)]
    struct Timespec {
        tv_sec: i64,
        tv_nsec: i64,
    }
    extern "C" {
        fn clock_gettime(clock: i32, tp: *mut Timespec) -> i32;
    }
    const CLOCK_PROCESS_CPUTIME_ID: i32 = 2;
    let mut t = Timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec (two 64-bit fields on 64-bit Linux) to `t`.
    let rc = unsafe { clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &mut t) };
    (rc == 0).then_some(t.tv_sec as f64 + 1e-9 * t.tv_nsec as f64)
}

#[cfg(not(target_os = "linux"))]
fn process_cpu_time() -> Option<f64> {
    None
}

impl Lap {
    pub(crate) fn start(cpu_clock: bool) -> Self {
        Lap {
            wall: Instant::now(),
            cpu: if cpu_clock { process_cpu_time() } else { None },
        }
    }

    pub(crate) fn lap(&mut self) -> f64 {
        if let Some(c0) = self.cpu {
            if let Some(c) = process_cpu_time() {
                self.cpu = Some(c);
                return c - c0;
            }
        }
        let now = Instant::now();
        let d = now.duration_since(self.wall).as_secs_f64();
        self.wall = now;
        d
    }
}
