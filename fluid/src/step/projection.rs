//! The projection: stage "pressure_setup" (right-hand side `-(sum_f eps_f a_f A U_f* +
//! kappa V d(eps)/dt - Q)` and the multigrid hierarchy, rebuilt only when the face
//! coefficients changed), stage "pressure_solve" (MGPCG, [`crate::poisson`]) and stage
//! "correction" (`U_f = U_f* - d_f dphi/dn`, `u = u* - d grad phi`, `p += phi`).

use super::Path;
use crate::error::Result;
use crate::geometry::face_index;
use crate::poisson::Poisson;
use crate::solver::{tangential, Solver};
use crate::workspace::Field3;
use rayon::prelude::*;

impl Solver {
    /// Stage "pressure_setup": the right-hand side into `b` from the predicted face velocities
    /// `uhat`, the pressure operator for the face coefficients `w` (the `cached` one where its
    /// coefficients are the same; otherwise a new hierarchy takes `w`'s storage), and `phi` =
    /// the last step's increment (the solve's initial guess).
    ///
    /// # Errors
    /// A bad Poisson operator ([`Poisson::new`]).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn pressure_setup(
        &self,
        cached: Option<Poisson>,
        uhat: &Field3,
        w: &mut Field3,
        eps_new: &[f64],
        dt: f64,
        b: &mut [f64],
        phi: &mut [f64],
    ) -> Result<Poisson> {
        let g = &self.geom;
        self.mass_balance(uhat, eps_new, &self.state.eps, dt, b, Path::Fast);
        b.par_iter_mut().for_each(|v| *v = -*v);
        let mut poisson = match cached {
            Some(p) if p.has_coefficients(w) => p,
            old => {
                // the new hierarchy takes `w`; the old one's coefficients become the buffer
                let spare = old.map(Poisson::into_coefficients).unwrap_or_default();
                Poisson::new(g.counts, self.periodic, std::mem::replace(w, spare))?
            }
        };
        poisson.tolerance = self.params.pressure_tolerance;
        phi.copy_from_slice(&self.state.dp);
        Ok(poisson)
    }

    /// Stage "correction", faces: `U_f = U_f* - d_f dphi/dn` from the predicted face velocities
    /// `uhat` and coefficients `dface` (boundary faces: `phi` = 0 on the face; periodic axes'
    /// alias faces kept equal to their face 0).
    pub(crate) fn correct_faces(&mut self, uhat: &Field3, dface: &Field3, phi: &[f64]) {
        let g = &self.geom;
        let [nx, ny, _] = g.counts;
        let dx = g.dx;
        for a in 0..3 {
            let mut fc = g.counts;
            fc[a] += 1;
            let (fx, fy) = (fc[0], fc[1]);
            let nfa = g.counts[a];
            let periodic = self.periodic[a];
            let uh = &uhat[a];
            let dfa = &dface[a];
            let phi: &[f64] = phi;
            let correct = |f: usize, q: [usize; 3], uf: &mut f64| {
                let idx = |v: [usize; 3]| v[0] + nx * (v[1] + ny * v[2]);
                if dfa[f] == 0.0 {
                    *uf = uh[f];
                    return;
                }
                let grad = if q[a] == 0 && !periodic {
                    (phi[idx(q)] - 0.0) / (0.5 * dx)
                } else if q[a] == nfa && !periodic {
                    let mut l = q;
                    l[a] -= 1;
                    (0.0 - phi[idx(l)]) / (0.5 * dx)
                } else {
                    let mut l = q;
                    if q[a] == 0 {
                        l[a] = nfa - 1;
                    } else {
                        l[a] -= 1;
                    }
                    (phi[idx(q)] - phi[idx(l)]) / dx
                };
                *uf = uh[f] - dfa[f] * grad;
            };
            self.state.uf[a]
                .par_chunks_mut(fx)
                .enumerate()
                .for_each(|(r, ufr)| {
                    let (q1, q2) = (r % fy, r / fy);
                    for (i, uf) in ufr.iter_mut().enumerate() {
                        correct(fx * r + i, [i, q1, q2], uf);
                    }
                });
            if periodic && nfa > 1 {
                // keep the alias face n equal to face 0
                let (t1, t2) = tangential(a);
                for v in 0..g.counts[t2] {
                    for u in 0..g.counts[t1] {
                        let mut q0 = [0usize; 3];
                        q0[t1] = u;
                        q0[t2] = v;
                        let mut q1 = q0;
                        q1[a] = nfa;
                        let f0 = face_index(g.counts, a, q0[0], q0[1], q0[2]);
                        let f1 = face_index(g.counts, a, q1[0], q1[1], q1[2]);
                        self.state.uf[a][f1] = self.state.uf[a][f0];
                    }
                }
            }
        }
    }

    /// Stage "correction", cells: `u = u* - d grad phi` (0 in covered cells) from the predicted
    /// velocities `us` and coefficients `dcoef`, and `p += phi`.
    pub(crate) fn correct_cells(&mut self, us: &Field3, dcoef: &Field3, phi: &[f64]) {
        let mut u_new = std::mem::take(&mut self.state.u);
        {
            let [u0, u1, u2] = &mut u_new;
            self.for_gradient3(phi, Path::Fast, [u0, u1, u2], |_, c, gphi, o| {
                for (m, v) in o.into_iter().enumerate() {
                    *v = match gphi {
                        Some(gp) => us[m][c] - dcoef[m][c] * gp[m],
                        None => 0.0,
                    };
                }
            });
        }
        self.state.u = u_new;
        self.state
            .p
            .par_iter_mut()
            .zip(phi.par_iter())
            .for_each(|(p, f)| *p += f);
    }
}
