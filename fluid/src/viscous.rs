//! Implicit (backward-Euler) viscous term of the predictor, for flows at low cell Reynolds
//! number where the explicit viscous limit `dt <= cfl dx^2 / (6 nu)` would set the time step.
//!
//! The compact part of the viscous flux through each face, `nu eps_f a_f A (u_nb - u_c) /
//! |delta|` (`delta` the distance between the two value points along the face normal, the
//! same coefficient the explicit rate uses), is taken at the new velocity; the cut cells'
//! transverse-offset corrections stay explicit. Multiplied by `eps_c kappa_c V`, the predictor
//! of each velocity component becomes the symmetric, strictly diagonally dominant system
//!
//!   (eps_c kappa_c V a_c + sum_f W_f) u_c - sum_f W_f u_nb = eps_c kappa_c V a_c u_c^explicit,
//!
//! with `W_f = dt nu eps_f a_f A / |delta|` (m^3) and `a_c` the predictor's diagonal without
//! the viscous part (drag, wall terms). It is solved by conjugate gradients with the diagonal
//! as preconditioner; the condition number is about `1 + 12 nu dt / dx^2`, so a few tens of
//! iterations at most. The steady state is the explicit scheme's (the same face fluxes).

use crate::error::{FluidError, Result};
use crate::poisson::{add_scaled, dot, set_direction};
use rayon::prelude::*;

/// How the predictor treats the viscous term.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ViscousMode {
    /// Explicit (with the point-implicit diagonal in cut cells); the time step includes the
    /// viscous limit `6 nu / dx^2`.
    Explicit,
    /// Implicit compact part every step; the time step is the advective limit alone.
    Implicit,
    /// Implicit where the viscous limit would shorten the step by more than
    /// [`AUTO_VISCOUS_SHARE`] (low cell Reynolds number), explicit otherwise (the default).
    #[default]
    Auto,
}

/// In [`ViscousMode::Auto`], the implicit term is used when `dt 6 nu / dx^2` exceeds this
/// fraction of the CFL number, i.e. when the explicit viscous term would take more than about
/// 10 % of the explicit step limit.
pub const AUTO_VISCOUS_SHARE: f64 = 0.1;

/// Relative residual (L2, against the right-hand side) the solve reaches.
pub const TOLERANCE: f64 = 1e-9;

/// Most iterations before giving up.
const MAX_ITERATIONS: usize = 500;

impl ViscousMode {
    /// Whether a step of `dt` (s) with viscous number `visc = 6 nu / dx^2` (1/s) and CFL
    /// number `cfl` takes the viscous term implicitly.
    pub fn implicit(self, dt: f64, visc: f64, cfl: f64) -> bool {
        match self {
            ViscousMode::Explicit => false,
            ViscousMode::Implicit => true,
            ViscousMode::Auto => dt * visc > AUTO_VISCOUS_SHARE * cfl,
        }
    }
}

/// The operator of one step: face weights and cell diagonal (see the module documentation).
pub(crate) struct Operator<'a> {
    /// Grid counts.
    pub counts: [usize; 3],
    /// `W_f` per axis, face-indexed as the face velocities (m^3); 0 on closed and boundary
    /// faces. On a periodic axis the faces at 0 and n (its alias) both carry the weight of the
    /// face joining the last cell to the first.
    pub weights: &'a [Vec<f64>; 3],
    /// `eps_c kappa_c V a_c + sum_f W_f` per cell (m^3); 1 in covered cells.
    pub diag: &'a [f64],
}

/// Conjugate-gradient vectors, kept between solves.
#[derive(Default)]
pub(crate) struct CgWork {
    r: Vec<f64>,
    z: Vec<f64>,
    p: Vec<f64>,
    q: Vec<f64>,
}

impl Operator<'_> {
    /// `y = A x`.
    fn apply(&self, x: &[f64], y: &mut [f64]) {
        let [nx, ny, nz] = self.counts;
        let strides = [1, nx, nx * ny];
        let w = self.weights;
        y.par_chunks_mut(nx).enumerate().for_each(|(row, yr)| {
            let (j, k) = (row % ny, row / ny);
            for (i, yv) in yr.iter_mut().enumerate() {
                let c = i + nx * row;
                let ijk = [i, j, k];
                let lo = [i + (nx + 1) * row, i + nx * (j + (ny + 1) * k), c];
                let mut s = self.diag[c] * x[c];
                for a in 0..3 {
                    let n = [nx, ny, nz][a];
                    let (wl, wh) = (w[a][lo[a]], w[a][lo[a] + strides[a]]);
                    if wl != 0.0 {
                        let nb = if ijk[a] > 0 {
                            c - strides[a]
                        } else {
                            c + (n - 1) * strides[a]
                        };
                        s -= wl * x[nb];
                    }
                    if wh != 0.0 {
                        let nb = if ijk[a] + 1 < n {
                            c + strides[a]
                        } else {
                            c - (n - 1) * strides[a]
                        };
                        s -= wh * x[nb];
                    }
                }
                *yv = s;
            }
        });
    }

    /// Solves `A x = b` from the initial guess in `x`, to [`TOLERANCE`]; returns the
    /// iterations.
    ///
    /// # Errors
    /// [`FluidError::ViscousNotConverged`] after `MAX_ITERATIONS` or on a breakdown.
    pub fn solve(
        &self,
        component: usize,
        b: &[f64],
        x: &mut [f64],
        work: &mut CgWork,
    ) -> Result<usize> {
        let n = b.len();
        for v in [&mut work.r, &mut work.z, &mut work.p, &mut work.q] {
            crate::workspace::fit(v, n);
        }
        let CgWork { r, z, p, q } = work;
        self.apply(x, q);
        r.par_iter_mut()
            .zip(b.par_iter().zip(q.par_iter()))
            .for_each(|(r, (b, q))| *r = b - q);
        let bnorm = dot(b, b).sqrt();
        if bnorm == 0.0 {
            x.par_iter_mut().for_each(|v| *v = 0.0);
            return Ok(0);
        }
        let precondition = |r: &[f64], z: &mut [f64]| {
            z.par_iter_mut()
                .zip(r.par_iter().zip(self.diag.par_iter()))
                .for_each(|(z, (r, d))| *z = r / d);
        };
        precondition(r, z);
        p.copy_from_slice(z);
        let mut rz = dot(r, z);
        for it in 0..MAX_ITERATIONS {
            let res = dot(r, r).sqrt() / bnorm;
            if res <= TOLERANCE {
                return Ok(it);
            }
            self.apply(p, q);
            let pq = dot(p, q);
            if !(pq > 0.0 && pq.is_finite()) {
                return Err(FluidError::ViscousNotConverged {
                    component,
                    iterations: it,
                    residual: res,
                });
            }
            let alpha = rz / pq;
            add_scaled(x, alpha, p);
            add_scaled(r, -alpha, q);
            precondition(r, z);
            let rz_new = dot(r, z);
            let beta = rz_new / rz;
            rz = rz_new;
            set_direction(p, z, beta);
        }
        Err(FluidError::ViscousNotConverged {
            component,
            iterations: MAX_ITERATIONS,
            residual: dot(r, r).sqrt() / bnorm,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1D diffusion system on a periodic ring of 8 cells and a closed 3D box: CG reaches the
    /// tolerance and the solution satisfies the system; on the box, a uniform field with no
    /// drag (a = 1) is a fixed point (the weights cancel against the diagonal).
    #[test]
    fn cg_solves_the_backward_euler_system() {
        // periodic along x, 8 x 1 x 1 cells, W = 2 on every x face
        let counts = [8, 1, 1];
        let weights = [vec![2.0; 9], vec![0.0; 16], vec![0.0; 16]];
        let diag: Vec<f64> = vec![1.0 + 4.0; 8];
        let op = Operator {
            counts,
            weights: &weights,
            diag: &diag,
        };
        let b: Vec<f64> = (0..8).map(|i| (i as f64 * 0.7).sin()).collect();
        let mut x = vec![0.0; 8];
        let mut work = CgWork::default();
        let it = op.solve(0, &b, &mut x, &mut work).unwrap();
        assert!(it > 0 && it <= 8, "{it} iterations");
        let mut y = vec![0.0; 8];
        op.apply(&x, &mut y);
        for (y, b) in y.iter().zip(&b) {
            assert!(approx::abs_diff_eq!(y, b, epsilon = 1e-11), "{y} vs {b}");
        }
        // closed box 3 x 2 x 2, weights 1 on interior faces only
        let counts = [3, 2, 2];
        let mut weights = [vec![0.0; 4 * 4], vec![0.0; 3 * 3 * 2], vec![0.0; 3 * 2 * 3]];
        for k in 0..2 {
            for j in 0..2 {
                for i in 1..3 {
                    weights[0][i + 4 * (j + 2 * k)] = 1.0;
                }
            }
            for i in 0..3 {
                weights[1][i + 3 * (1 + 3 * k)] = 1.0;
            }
        }
        for j in 0..2 {
            for i in 0..3 {
                weights[2][i + 3 * (j + 2)] = 1.0;
            }
        }
        let mut diag = vec![1.0; 12];
        for (c, d) in diag.iter_mut().enumerate() {
            let (i, j, k) = (c % 3, (c / 3) % 2, c / 6);
            let fx = i + 4 * (j + 2 * k);
            let fy = i + 3 * (j + 3 * k);
            let fz = c;
            *d += weights[0][fx] + weights[0][fx + 1];
            *d += weights[1][fy] + weights[1][fy + 3];
            *d += weights[2][fz] + weights[2][fz + 6];
        }
        let op = Operator {
            counts,
            weights: &weights,
            diag: &diag,
        };
        let b = vec![1.5; 12];
        let mut x = vec![0.3; 12];
        op.solve(1, &b, &mut x, &mut work).unwrap();
        for v in &x {
            assert!(
                approx::abs_diff_eq!(*v, 1.5, epsilon = 1e-11),
                "uniform field moved: {v}"
            );
        }
    }
}
