//! The stages with an interior fast path, callable on the solver's current state with either
//! [`Path`], so that a test can run the fast and the general path on the same state and compare
//! them (`fluid/tests/solver/fast_path_equals_general.rs`). Each allocates its outputs; the step
//! itself uses the work arrays instead.

use super::Path;
use crate::solver::Solver;
use rayon::prelude::*;

/// Outputs of the "viscous" stage per component, cell-indexed (0 in covered cells).
#[derive(Debug, Clone, PartialEq)]
pub struct ViscousTerms {
    /// Point-implicit wall/inflow/viscous-diagonal coefficient (1/s).
    pub lambda: [Vec<f64>; 3],
    /// Explicit wall, inflow and viscous rate (m/s^2).
    pub rate: [Vec<f64>; 3],
}

impl Solver {
    /// Stage "gradients": [`Solver::cell_gradient`]'s three components of the cell field `x`
    /// (units of `x` per m), cell-indexed, by `path`.
    pub fn cell_gradients_by(&self, x: &[f64], path: Path) -> [Vec<f64>; 3] {
        let n = self.geom.n_cells();
        let mut out = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        self.gradient3(x, &mut out, path);
        out
    }

    /// Stage "viscous" on the state's velocity with the end-of-step eps `eps_new`, the viscous
    /// term implicit or not, by `path`.
    pub fn viscous_terms_by(&self, eps_new: &[f64], implicit: bool, path: Path) -> ViscousTerms {
        let n = self.geom.n_cells();
        let band_grad: Vec<[[f64; 3]; 3]> =
            self.band.par_iter().map(|&c| self.ls_gradient(c)).collect();
        let mut lambda = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        let mut rate = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        self.viscous_terms(eps_new, implicit, &band_grad, &mut lambda, &mut rate, path);
        ViscousTerms { lambda, rate }
    }

    /// Stage "advection": the advective rate (m/s^2) of the cell velocity `u` with the state's
    /// face velocities and eps, `eps_new` the end-of-step eps, by `path`.
    pub fn advection_rate_by(
        &self,
        u: &[Vec<f64>; 3],
        eps_new: &[f64],
        path: Path,
    ) -> [Vec<f64>; 3] {
        let n = self.geom.n_cells();
        let mut out = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        self.advection_rate(u, eps_new, &mut out, path);
        out
    }

    /// The continuity balance of the projection (m^3/s per cell) for the state's face
    /// velocities, from the state's eps to `eps_new` over `dt` (s), by `path`.
    pub fn continuity_residual_by(&self, eps_new: &[f64], dt: f64, path: Path) -> Vec<f64> {
        let mut out = vec![0.0; self.geom.n_cells()];
        let st = &self.state;
        self.mass_balance(&st.uf, eps_new, &st.eps, dt, &mut out, path);
        out
    }
}
