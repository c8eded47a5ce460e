//! Stage "diagnostics": the continuity residual after the projection, the state's time, step
//! and eps, and the finiteness check of the new velocity and pressure.

use super::Path;
use crate::error::{FluidError, Result};
use crate::solver::Solver;
use rayon::prelude::*;

impl Solver {
    /// Advances the state's time, step and eps (to `eps_new`) after the corrections and
    /// returns the largest |continuity residual| per cell relative to the largest face flux
    /// (dimensionless); `res` is work storage (cell-sized).
    ///
    /// # Errors
    /// [`FluidError::NonFinite`] if the new velocity or pressure is not finite.
    pub(crate) fn finish_step(&mut self, eps_new: &[f64], dt: f64, res: &mut [f64]) -> Result<f64> {
        let g = &self.geom;
        let [nx, ny, _] = g.counts;
        let n = g.n_cells();
        let area = g.dx * g.dx;
        self.mass_balance(
            &self.state.uf,
            eps_new,
            &self.state.eps,
            dt,
            res,
            Path::Fast,
        );
        let res_max = res.par_iter().map(|v| v.abs()).reduce(|| 0.0, f64::max);
        let flux_max = (0..3)
            .map(|a| {
                self.state.uf[a]
                    .par_iter()
                    .map(|v| v.abs())
                    .reduce(|| 0.0, f64::max)
            })
            .fold(0.0, f64::max)
            * area;
        let cont = if flux_max > 0.0 {
            res_max / flux_max
        } else {
            res_max
        };
        self.state.eps.copy_from_slice(eps_new);
        self.state.t += dt;
        self.state.step += 1;
        // finiteness and continuity check
        let bad = (0..n).into_par_iter().find_first(|&c| {
            !(self.state.p[c].is_finite()
                && self.state.u[0][c].is_finite()
                && self.state.u[1][c].is_finite()
                && self.state.u[2][c].is_finite())
        });
        if let Some(c) = bad {
            return Err(FluidError::NonFinite {
                field: if self.state.p[c].is_finite() {
                    "u_g"
                } else {
                    "p"
                },
                cell: c,
                ijk: [c % nx, (c / nx) % ny, c / (nx * ny)],
                step: self.state.step,
                t: self.state.t,
            });
        }
        Ok(cont)
    }
}
