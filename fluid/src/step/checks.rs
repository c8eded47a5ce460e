//! Stage "checks": the particle fields of a step (lengths, eps_g in (0, 1] and beta >= 0 in
//! fluid cells, all finite), before anything is computed.

use crate::error::{out_of_range, FluidError, Result};
use crate::solver::{ParticleFields, Solver};
use rayon::prelude::*;

impl Solver {
    /// Checks the particle fields: lengths, eps_g in (0, 1] and beta >= 0 in fluid cells, all
    /// finite.
    pub(crate) fn check_particles(&self, pf: &ParticleFields<'_>) -> Result<()> {
        let n = self.geom.n_cells();
        for (name, len) in [
            ("eps_g", pf.eps_g.len()),
            ("beta", pf.beta.len()),
            ("beta_up x", pf.beta_up[0].len()),
            ("beta_up y", pf.beta_up[1].len()),
            ("beta_up z", pf.beta_up[2].len()),
        ] {
            if len != n {
                return Err(out_of_range(
                    format!("length of {name}"),
                    len as f64,
                    format!("{n} (cells)"),
                ));
            }
        }
        let bad = (0..n).into_par_iter().find_first(|&c| {
            self.geom.kappa[c] > 0.0
                && !(pf.eps_g[c] > 0.0
                    && pf.eps_g[c] <= 1.0
                    && pf.beta[c] >= 0.0
                    && pf.beta[c].is_finite()
                    && pf.beta_up.iter().all(|b| b[c].is_finite()))
        });
        if let Some(c) = bad {
            let (field, value, allowed) = if !(pf.eps_g[c] > 0.0 && pf.eps_g[c] <= 1.0) {
                ("eps_g", pf.eps_g[c], "(0, 1]")
            } else if !(pf.beta[c] >= 0.0 && pf.beta[c].is_finite()) {
                ("beta", pf.beta[c], ">= 0 and finite")
            } else {
                ("beta_up", f64::NAN, "finite")
            };
            let [nx, ny, _] = self.geom.counts;
            return Err(FluidError::BadParticleField {
                field,
                cell: c,
                ijk: [c % nx, (c / nx) % ny, c / (nx * ny)],
                step: self.state.step,
                value,
                allowed,
            });
        }
        Ok(())
    }
}
