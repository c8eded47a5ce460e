//! The solver's time step ([`crate::Solver::step`]) as a sequence of named stages, each in its
//! own file and each timed into [`crate::profile::PhaseTimes`] (the field of the same name), as
//! the DEM's step is into its stage times. In step order:
//!
//! 1. `checks` ([`mod@checks`]): the particle fields.
//! 2. `gradients` ([`mod@gradients`]): cell pressure gradient of `p^n`, near-wall band velocity
//!    gradients.
//! 3. `viscous` ([`mod@viscous_terms`]): the wall and boundary conditions of the momentum
//!    equation (point-implicit wall friction, inflow values) and the viscous rates; the implicit
//!    viscous operator where the viscous term is implicit.
//! 4. `advection` ([`mod@advection`]): the advective rate (upwind or TVD face values).
//! 5. `redistribution` ([`mod@redistribution`]): flux redistribution of the advective rate in
//!    the small cut cells; Heun's mean of the two rates (TVD).
//! 6. `predictor` ([`mod@predictor`]): predicted cell velocities (drag and walls
//!    point-implicit), the implicit viscous solves. With TVD, stages 4-6 run twice (Heun).
//! 7. `faces` ([`mod@faces`]): Rhie-Chow face velocities and the Poisson coefficients.
//! 8. `pressure_setup`, `pressure_solve`, `correction` ([`mod@projection`], with the continuity
//!    balance of [`mod@continuity`]): the projection.
//! 9. `diagnostics` ([`mod@diagnostics`]): continuity residual, state update, finiteness.
//!
//! The stages with an interior fast path (gradients, viscous, advection, the continuity
//! balance) take a [`Path`]; the step always asks for [`Path::Fast`], and the general path alone
//! ([`Path::General`]) is there to check the fast one against (see [`mod@paths`]).

mod advection;
mod checks;
mod continuity;
mod diagnostics;
mod faces;
mod gradients;
pub mod paths;
mod predictor;
mod projection;
mod redistribution;
mod viscous_terms;

use crate::error::{out_of_range, Result};
use crate::profile::Lap;
use crate::solver::{Advection, ParticleFields, Solver, StepStats};
use crate::workspace::Workspace;
use faces::FaceInputs;
use predictor::Predictor;
use rayon::prelude::*;

/// Which kernel a stage with an interior fast path uses on the cells where that path applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Path {
    /// The fast path where it applies, the general path elsewhere (what the step uses).
    Fast,
    /// The general path on every cell.
    General,
}

impl Solver {
    /// One step of `dt` (s) with the particle fields `pf`, the stages in order, each timed;
    /// `ws` holds the work arrays.
    pub(crate) fn step_with(
        &mut self,
        dt: f64,
        pf: &ParticleFields<'_>,
        ws: &mut Workspace,
    ) -> Result<StepStats> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(out_of_range("dt (s)", dt, "finite and > 0"));
        }
        let mut lap = Lap::start(self.phase_times.cpu_clock);
        let mut pt = self.phase_times;
        let cached_poisson = self.poisson.take();
        self.check_particles(pf)?;
        pt.checks += lap.lap();
        let g = &self.geom;
        ws.fit(g.n_cells(), [0, 1, 2].map(|a| self.state.uf[a].len()));
        let eps_new = pf.eps_g;
        let nu = self.params.viscosity / self.params.density;
        let implicit = self
            .viscous
            .implicit(dt, 6.0 * nu / (g.dx * g.dx), self.params.cfl);
        self.gradient3(&self.state.p, &mut ws.gp, Path::Fast);
        self.band
            .par_iter()
            .map(|&c| self.ls_gradient(c))
            .collect_into_vec(&mut ws.band_grad);
        pt.gradients += lap.lap();
        let (lam, lamu) = (&mut ws.lam, &mut ws.lamu);
        self.viscous_terms(eps_new, implicit, &ws.band_grad, lam, lamu, Path::Fast);
        if implicit {
            self.implicit_viscous_operator(dt, pf, &ws.lam, &mut ws.vis_weights, &mut ws.vis_diag);
        }
        pt.viscous += lap.lap();
        let mut predictor = Predictor {
            solver: self,
            dt,
            pf,
            gp: &ws.gp,
            lam: &ws.lam,
            lamu: &ws.lamu,
            implicit,
            vis_weights: &ws.vis_weights,
            vis_diag: &ws.vis_diag,
            vis_rhs: &mut ws.vis_rhs,
            vis_corr: &mut ws.vis_corr,
            cg: &mut ws.cg,
            stage: 0,
            iterations: 0,
            solves: 0,
        };
        // The advective rate, redistributed in the cut cells (the viscous and wall terms are
        // not: redistribution would change their steady state, which measured first order
        // instead of second in the tilted-channel test; their stiffness in small cells is taken
        // by the point-implicit diagonal instead). TVD: Heun's method on the advective rate,
        // the second evaluation at the first predictor (face fluxes frozen).
        let (rate, rate2, updates) = (&mut ws.rate, &mut ws.rate2, &mut ws.updates);
        let (us, dcoef) = (&mut ws.us, &mut ws.dcoef);
        self.advection_rate(&self.state.u, eps_new, rate, Path::Fast);
        pt.advection += lap.lap();
        self.redistribute(rate, updates);
        pt.redistribution += lap.lap();
        match self.advection {
            Advection::Upwind => predictor.predict(rate, us, dcoef)?,
            Advection::Tvd(_) => {
                // first predictor u1 in `us`, then the final one over it
                predictor.predict(rate, us, dcoef)?;
                pt.predictor += lap.lap();
                self.advection_rate(us, eps_new, rate2, Path::Fast);
                pt.advection += lap.lap();
                self.redistribute(rate2, updates);
                redistribution::heun_mean(rate, rate2);
                pt.redistribution += lap.lap();
                predictor.predict(rate2, us, dcoef)?;
            }
        }
        pt.viscous_iterations += predictor.iterations;
        pt.viscous_solves += predictor.solves;
        pt.implicit_viscous_steps += implicit as u64;
        pt.predictor += lap.lap();
        let (uhat, w, dface) = (&mut ws.uhat, &mut ws.w, &mut ws.dface);
        let inputs = FaceInputs {
            us: &ws.us,
            dcoef: &ws.dcoef,
            gp: &ws.gp,
            eps_new,
        };
        self.predicted_faces(&inputs, uhat, w, dface);
        pt.faces += lap.lap();
        let (b, phi) = (&mut ws.b, &mut ws.phi);
        let poisson = self.pressure_setup(cached_poisson, uhat, w, eps_new, dt, b, phi)?;
        pt.pressure_setup += lap.lap();
        let stats = poisson.solve_with(b, phi, &mut ws.solve)?;
        pt.pressure_solve += lap.lap();
        pt.pressure_iterations += stats.iterations as u64;
        self.state.dp.copy_from_slice(phi);
        self.correct_faces(uhat, dface, phi);
        self.correct_cells(&ws.us, &ws.dcoef, phi);
        pt.correction += lap.lap();
        let cont = self.finish_step(eps_new, dt, &mut ws.b)?;
        pt.diagnostics += lap.lap();
        pt.steps += 1;
        self.phase_times = pt;
        self.poisson = Some(poisson);
        Ok(StepStats {
            dt,
            pressure: stats,
            continuity_residual: cont,
        })
    }
}
