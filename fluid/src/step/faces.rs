//! Stage "faces": the predicted face velocities by momentum interpolation (Rhie-Chow) and the
//! Poisson face coefficients. Interior faces: the mean of the neighbours'
//! `u* + (dt/(rho a)) grad p^n` minus `d_f` times the face-normal gradient of `p^n`,
//! `d_f = dt/(rho a)` averaged; boundary faces take their condition (inflow value, outlet with
//! `p = 0` on the face, walls 0).

use crate::solver::{FaceBc, Solver};
use crate::workspace::Field3;
use rayon::prelude::*;

/// The cell fields the face stage reads.
pub(crate) struct FaceInputs<'a> {
    /// Predicted cell velocities (m/s).
    pub us: &'a Field3,
    /// Predictor coefficients `dt / (rho a)` (s m^3/kg).
    pub dcoef: &'a Field3,
    /// Cell pressure gradient of `p^n` (Pa/m).
    pub gp: &'a Field3,
    /// Gas volume fraction at the end of the step.
    pub eps_new: &'a [f64],
}

impl Solver {
    /// Writes the predicted face velocities `uhat` (m/s), the Poisson face coefficients `w`
    /// (m^4 s/kg) and the face predictor coefficients `dface` (s m^3/kg), face-indexed per axis
    /// (0 on faces that carry no flow).
    pub(crate) fn predicted_faces(
        &self,
        inp: &FaceInputs<'_>,
        uhat: &mut Field3,
        w: &mut Field3,
        dface: &mut Field3,
    ) {
        let g = &self.geom;
        let [nx, ny, _] = g.counts;
        let dx = g.dx;
        let area = dx * dx;
        let (us, dcoef, gp, eps_new) = (inp.us, inp.dcoef, inp.gp, inp.eps_new);
        for a in 0..3 {
            let mut fc = g.counts;
            fc[a] += 1;
            let (fx, fy) = (fc[0], fc[1]);
            let p = &self.state.p;
            let face = |f: usize, q: [usize; 3], uh: &mut f64, wf: &mut f64, df: &mut f64| {
                let ap = g.aperture[a][f];
                if ap == 0.0 {
                    return;
                }
                let nfa = g.counts[a];
                if self.is_degenerate_periodic(a) {
                    return;
                }
                // cells on either side
                let hi_cell = if q[a] < nfa {
                    Some(q)
                } else if self.periodic[a] {
                    return; // face n is an alias of face 0 on a periodic axis
                } else {
                    None
                };
                let lo_cell = if q[a] > 0 {
                    let mut l = q;
                    l[a] -= 1;
                    Some(l)
                } else if self.periodic[a] {
                    let mut l = q;
                    l[a] = nfa - 1;
                    Some(l)
                } else {
                    None
                };
                let idx = |v: [usize; 3]| v[0] + nx * (v[1] + ny * v[2]);
                match (lo_cell, hi_cell) {
                    (Some(l), Some(r)) => {
                        let (cl, cr) = (idx(l), idx(r));
                        let ul = us[a][cl] + dcoef[a][cl] * gp[a][cl];
                        let ur = us[a][cr] + dcoef[a][cr] * gp[a][cr];
                        let d = 0.5 * (dcoef[a][cl] + dcoef[a][cr]);
                        *uh = 0.5 * (ul + ur) - d * (p[cr] - p[cl]) / dx;
                        *df = d;
                        *wf = 0.5 * (eps_new[cl] + eps_new[cr]) * ap * area * d / dx;
                    }
                    (Some(l), None) | (None, Some(l)) => {
                        let side = if hi_cell.is_none() { 1 } else { 0 };
                        let c = idx(l);
                        let sign = if side == 1 { 1.0 } else { -1.0 };
                        match self.bc(a, side, l) {
                            FaceBc::Inflow(v) => *uh = -sign * v / eps_new[c],
                            FaceBc::Outlet => {
                                let d = dcoef[a][c];
                                let grad = sign * (0.0 - p[c]) / (0.5 * dx);
                                *uh = us[a][c] + d * gp[a][c] - d * grad;
                                *df = d;
                                *wf = eps_new[c] * ap * area * d / (0.5 * dx);
                            }
                            _ => *uh = 0.0,
                        }
                    }
                    (None, None) => {}
                }
            };
            // one task per row of faces along x (face indices from the row, no divisions)
            uhat[a]
                .par_chunks_mut(fx)
                .zip(w[a].par_chunks_mut(fx))
                .zip(dface[a].par_chunks_mut(fx))
                .enumerate()
                .for_each(|(r, ((uh, wf), df))| {
                    let (q1, q2) = (r % fy, r / fy);
                    for i in 0..fx {
                        // faces that `face` leaves alone are 0
                        (uh[i], wf[i], df[i]) = (0.0, 0.0, 0.0);
                        face(fx * r + i, [i, q1, q2], &mut uh[i], &mut wf[i], &mut df[i]);
                    }
                });
        }
    }
}
