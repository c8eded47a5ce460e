//! Work arrays of [`crate::Solver::step`], kept between steps.
//!
//! At production grid sizes each field array is tens of MB, above the allocator's mmap
//! threshold, so arrays allocated inside every step were mapped and page-faulted afresh each
//! step. The step borrows these buffers instead; they are sized on first use (or when the grid
//! changes) and otherwise only overwritten. They hold no state: every entry the step reads is
//! written earlier in the same step, so results do not depend on what a buffer held before.
//! They are not part of checkpoints, and a cloned solver starts with empty buffers.

use crate::poisson::SolveWork;
use crate::viscous::CgWork;

/// The three components of a cell or face field.
pub(crate) type Field3 = [Vec<f64>; 3];

/// One redistribution update: cell, excess per component, neighbour weight sum.
pub(crate) type RedistUpdate = (usize, [f64; 3], f64);

/// Work arrays of one solver's step (see the module documentation).
#[derive(Default)]
pub(crate) struct Workspace {
    /// Cell pressure gradient of u^n's pressure.
    pub gp: Field3,
    /// Velocity gradients in the near-wall band.
    pub band_grad: Vec<[[f64; 3]; 3]>,
    /// Implicit viscous/wall coefficients per cell.
    pub lam: Field3,
    /// Explicit viscous/wall rates per cell.
    pub lamu: Field3,
    /// Advective rate (redistributed).
    pub rate: Field3,
    /// Second advective rate of the TVD scheme.
    pub rate2: Field3,
    /// Predicted cell velocities.
    pub us: Field3,
    /// Predictor coefficients `dt / (rho a)`.
    pub dcoef: Field3,
    /// Predicted face velocities.
    pub uhat: Field3,
    /// Poisson face coefficients.
    pub w: Field3,
    /// Face predictor coefficients.
    pub dface: Field3,
    /// Right-hand side of the pressure equation, then the continuity residual.
    pub b: Vec<f64>,
    /// Pressure correction.
    pub phi: Vec<f64>,
    /// Redistribution updates.
    pub updates: Vec<RedistUpdate>,
    /// Work vectors of the pressure solve.
    pub solve: SolveWork,
    /// Implicit viscous term: face weights `W_f` (m^3), sized on the first implicit step.
    pub vis_weights: Field3,
    /// Implicit viscous term: the diagonal per component (m^3).
    pub vis_diag: Field3,
    /// Implicit viscous term: right-hand side of one component's solve.
    pub vis_rhs: Vec<f64>,
    /// Implicit viscous term: the first predictor stage's correction (implicit minus
    /// explicit value), the second stage's initial guess.
    pub vis_corr: Field3,
    /// Implicit viscous term: CG vectors.
    pub cg: CgWork,
}

impl Clone for Workspace {
    /// An empty workspace: the buffers carry no state worth copying.
    fn clone(&self) -> Self {
        Self::default()
    }
}

impl std::fmt::Debug for Workspace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Workspace")
            .field("cells", &self.b.len())
            .finish_non_exhaustive()
    }
}

impl Workspace {
    /// Sizes every buffer for `n` cells and `nf[a]` faces along each axis (no-op when sized).
    pub fn fit(&mut self, n: usize, nf: [usize; 3]) {
        for f in [
            &mut self.gp,
            &mut self.lam,
            &mut self.lamu,
            &mut self.rate,
            &mut self.rate2,
            &mut self.us,
            &mut self.dcoef,
        ] {
            for v in f.iter_mut() {
                fit(v, n);
            }
        }
        for f in [&mut self.uhat, &mut self.w, &mut self.dface] {
            for (v, &m) in f.iter_mut().zip(nf.iter()) {
                fit(v, m);
            }
        }
        fit(&mut self.b, n);
        fit(&mut self.phi, n);
    }
}

/// Makes `v` hold `n` values: untouched if it does, else a fresh zeroed vector.
pub(crate) fn fit<T: Copy + Default>(v: &mut Vec<T>, n: usize) {
    if v.len() != n {
        *v = vec![T::default(); n];
    }
}
