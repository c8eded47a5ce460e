//! Stage "predictor": the predicted cell velocities for a given (redistributed) advective rate,
//! from `u^n`, drag and the wall terms point-implicit:
//! `u* = [u^n + dt (D + g + beta u_p/(eps rho) + lambda u_w - grad p^n / rho)] / a`,
//! `a = 1 + dt beta/(eps rho) + dt lambda`, and the coefficients `d = dt / (rho a)`; where the
//! viscous term is implicit, each component's compact viscous system is then solved
//! ([`crate::viscous`]), the explicit value its right-hand side.

use crate::error::Result;
use crate::solver::{ParticleFields, Solver};
use crate::viscous::{CgWork, Operator};
use crate::workspace::{fit, Field3};
use rayon::prelude::*;

/// The predictor of one step: its inputs and the implicit viscous solves' work and counts.
pub(crate) struct Predictor<'a> {
    /// The solver (state `u^n`, geometry, parameters).
    pub solver: &'a Solver,
    /// Step (s).
    pub dt: f64,
    /// Particle fields of the step.
    pub pf: &'a ParticleFields<'a>,
    /// Cell pressure gradient of `p^n` (Pa/m).
    pub gp: &'a Field3,
    /// Implicit wall/viscous coefficients (1/s), stage "viscous".
    pub lam: &'a Field3,
    /// Explicit wall/viscous rates (m/s^2), stage "viscous".
    pub lamu: &'a Field3,
    /// Whether the viscous term is implicit this step.
    pub implicit: bool,
    /// Implicit viscous face weights (m^3).
    pub vis_weights: &'a Field3,
    /// Implicit viscous diagonal per component (m^3).
    pub vis_diag: &'a Field3,
    /// Right-hand side of one component's viscous solve.
    pub vis_rhs: &'a mut Vec<f64>,
    /// The previous predictor stage's implicit correction per component.
    pub vis_corr: &'a mut Field3,
    /// CG work vectors.
    pub cg: &'a mut CgWork,
    /// Predictor calls so far this step.
    pub stage: usize,
    /// CG iterations of the viscous solves so far.
    pub iterations: u64,
    /// Viscous solves so far.
    pub solves: u64,
}

impl Predictor<'_> {
    /// Writes the predicted velocities for the advective rate `rate` into `us` and the
    /// coefficients `dt / (rho a)` into `dcoef`.
    ///
    /// # Errors
    /// A viscous solve that does not converge.
    pub fn predict(&mut self, rate: &Field3, us: &mut Field3, dcoef: &mut Field3) -> Result<()> {
        let s = self.solver;
        let g = &s.geom;
        let (dt, pf, rho) = (self.dt, self.pf, s.params.density);
        let eps_new = pf.eps_g;
        for m in 0..3 {
            let gm = s.params.gravity[m];
            let (u0, r, l, lu, gpm, bu) = (
                &s.state.u[m],
                &rate[m],
                &self.lam[m],
                &self.lamu[m],
                &self.gp[m],
                pf.beta_up[m],
            );
            us[m]
                .par_iter_mut()
                .zip(dcoef[m].par_iter_mut())
                .enumerate()
                .for_each(|(c, (u, d))| {
                    if g.kappa[c] == 0.0 {
                        (*u, *d) = (0.0, 0.0);
                        return;
                    }
                    let e = eps_new[c];
                    let a = 1.0 + dt * pf.beta[c] / (e * rho) + dt * l[c];
                    *u = (u0[c] + dt * (r[c] + gm + bu[c] / (e * rho) + lu[c] - gpm[c] / rho)) / a;
                    *d = dt / (rho * a);
                });
            if self.implicit {
                self.viscous_solve(m, &mut us[m])?;
            }
        }
        self.stage += 1;
        Ok(())
    }

    /// The implicit viscous solve of component `m` over the explicit prediction `u`: right-hand
    /// side `eps_c kappa_c V a_c u_c^explicit`; the initial guess is the explicit value plus,
    /// after the first stage, that stage's implicit correction (the stages' right-hand sides
    /// differ by dt times half the change of the advective rate).
    fn viscous_solve(&mut self, m: usize, u: &mut Vec<f64>) -> Result<()> {
        let s = self.solver;
        let g = &s.geom;
        let (dt, pf, rho) = (self.dt, self.pf, s.params.density);
        let vol = g.dx * g.dx * g.dx;
        let eps_new = pf.eps_g;
        let l = &self.lam[m];
        let n = u.len();
        fit(self.vis_rhs, n);
        fit(&mut self.vis_corr[m], n);
        let first = self.stage == 0;
        self.vis_rhs
            .par_iter_mut()
            .zip(u.par_iter_mut().zip(self.vis_corr[m].par_iter()))
            .enumerate()
            .for_each(|(c, (b, (u, corr)))| {
                let e = eps_new[c];
                let a = 1.0 + dt * pf.beta[c] / (e * rho) + dt * l[c];
                *b = e * g.kappa[c] * vol * a * *u;
                if !first {
                    *u += corr;
                }
            });
        let operator = Operator {
            counts: g.counts,
            weights: self.vis_weights,
            diag: &self.vis_diag[m],
        };
        let it = operator.solve(m, self.vis_rhs, u, self.cg)?;
        self.iterations += it as u64;
        self.solves += 1;
        let b = &*self.vis_rhs;
        self.vis_corr[m]
            .par_iter_mut()
            .zip(u.par_iter().zip(b.par_iter()))
            .enumerate()
            .for_each(|(c, (corr, (u, b)))| {
                let e = eps_new[c];
                let a = 1.0 + dt * pf.beta[c] / (e * rho) + dt * l[c];
                let kv = g.kappa[c] * vol;
                *corr = if kv > 0.0 { u - b / (e * kv * a) } else { 0.0 };
            });
        Ok(())
    }
}
