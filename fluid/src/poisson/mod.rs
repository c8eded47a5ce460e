//! Pressure solver: conjugate gradients preconditioned by one geometric multigrid V-cycle
//! (MGPCG), for the symmetric positive (semi-)definite cell-centred system
//!
//! `diag_c x_c - sum_nb w_f x_nb = b_c`, `diag_c = sum of the cell's face coefficients`,
//!
//! where a face coefficient on the domain boundary is a Dirichlet coupling to a zero ghost value
//! (0 for a Neumann face). Cost per iteration is linear in the number of cells, the iteration
//! count grows slowly with the grid (about 10-20 at 1e-8 for the grids measured in the tests).
//!
//! Multigrid (after the cell-centred aggregation multigrid of e.g. Trottenberg, Oosterlee and
//! Schueller, "Multigrid", 2001, sec. 5.3, read as reference): coarse cells aggregate 2 (or 1) fine
//! cells per axis; restriction sums the residual over the aggregate (the transpose of piecewise
//! constant prolongation); the coarse face coefficient is the sum of the fine face coefficients
//! across the coarse face divided by the coarsening factor along its normal (the rediscretised
//! operator, which for cut cells carries the apertures down); smoother red-black Gauss-Seidel,
//! two red-black pairs before (red, black, red, black) and two after (black, red, black, red) so
//! the V-cycle is a symmetric
//! preconditioner as CG requires. Parallel with rayon over grid rows inside each colour. The
//! finer levels keep their V-cycle vectors split by colour (`poisson/split.rs`), so that a sweep
//! over one colour runs unit-stride and vectorises; the values are bitwise those of the natural
//! order.
//!
//! Mixed precision: the V-cycle runs in single precision (`poisson/real.rs`) on the fine
//! level's coefficients rounded and on levels coarsened from them in single precision, since
//! its sweeps stream every level's coefficients and unknowns and are bound by memory traffic.
//! The CG iteration (operator, residual, solution, dot products, convergence test) stays in
//! double precision, so the tolerance is that of the double-precision residual. The
//! coefficients are scaled by one factor (the inverse of the largest) before rounding, which
//! keeps them far from single precision's range limits; CG does not depend on a constant
//! factor of its preconditioner.

use crate::error::{FluidError, Result};
use rayon::prelude::*;

mod kernels;
mod level;
mod real;
mod split;
mod transfer;
use level::Level;

/// Work vectors of [`Poisson::solve_with`], kept by the caller between solves so that a solve
/// allocates nothing once they are sized; they carry no state from one solve to the next.
#[derive(Default)]
pub struct SolveWork {
    /// Right-hand side (copied, masked and mean-free).
    b: Vec<f64>,
    /// CG residual.
    r: Vec<f64>,
    /// Preconditioned residual.
    z: Vec<f64>,
    /// Search direction.
    p: Vec<f64>,
    /// Operator times the search direction.
    q: Vec<f64>,
    /// Right-hand side and correction of each level below the finest (single precision).
    scratch: Vec<(Vec<f32>, Vec<f32>)>,
    /// The finest level's V-cycle right-hand side and correction in single precision, in
    /// colour-split order where that level is split.
    split: (Vec<f32>, Vec<f32>),
}

/// Outcome of a solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveStats {
    /// CG iterations done.
    pub iterations: usize,
    /// Final residual norm divided by the right-hand side norm.
    pub relative_residual: f64,
}

/// MGPCG solver for one operator (rebuild when the coefficients change).
#[derive(Debug, Clone)]
pub struct Poisson {
    /// The fine operator in double precision (what CG applies).
    fine: Level<f64>,
    /// The V-cycle's levels in single precision, the finest first.
    levels: Vec<Level<f32>>,
    factors: Vec<[usize; 3]>,
    singular: bool,
    /// Relative residual tolerance (dimensionless), default 1e-9.
    pub tolerance: f64,
    /// Iteration limit, default 200.
    pub max_iterations: usize,
}

impl Poisson {
    /// Builds the hierarchy from face coefficients `w` (per axis, face-indexed as in
    /// [`crate::geometry`]; units of the caller's choice, e.g. m^3 s/kg for the projection),
    /// with `periodic` axes (face 0 couples the first and last cells; face n is ignored).
    ///
    /// # Errors
    /// [`FluidError::OutOfRange`] if a periodic axis has an odd count above 1 (red-black ordering
    /// needs an even count) or the lengths do not match `counts`.
    pub fn new(counts: [usize; 3], periodic: [bool; 3], w: [Vec<f64>; 3]) -> Result<Self> {
        for a in 0..3 {
            if periodic[a] && counts[a] > 1 && counts[a] % 2 == 1 {
                return Err(crate::error::out_of_range(
                    format!("cells along periodic axis {a}"),
                    counts[a] as f64,
                    "even, or 1",
                ));
            }
            let mut fc = counts;
            fc[a] += 1;
            let want: usize = fc.iter().product();
            if w[a].len() != want {
                return Err(crate::error::out_of_range(
                    format!("face coefficient count along axis {a}"),
                    w[a].len() as f64,
                    format!("{want}"),
                ));
            }
        }
        let mut w = w;
        for a in 0..3 {
            if periodic[a] && counts[a] == 1 {
                // A single periodic cell couples only with itself: no coupling at all.
                w[a].iter_mut().for_each(|v| *v = 0.0);
            }
        }
        let mut fine = Level {
            counts,
            periodic,
            w,
            diag: vec![],
            split: None,
        };
        fine.build_diag();
        // Singular if no boundary face carries a Dirichlet coupling.
        let mut dirichlet = 0.0;
        for a in 0..3 {
            if periodic[a] {
                continue;
            }
            let (b1, b2) = ((a + 1) % 3, (a + 2) % 3);
            for u in 0..counts[b1] {
                for v in 0..counts[b2] {
                    for side in [0, counts[a]] {
                        let mut fi = [0usize; 3];
                        fi[a] = side;
                        fi[b1] = u;
                        fi[b2] = v;
                        dirichlet += fine.w[a][fine.fidx(a, fi[0], fi[1], fi[2])];
                    }
                }
            }
        }
        // the V-cycle's hierarchy: the fine level rounded to single precision (scaled by the
        // inverse of its largest coefficient), coarsened in single precision
        let scale = 1.0 / fine.w.iter().flatten().fold(0.0f64, |m, &v| m.max(v.abs()));
        let scale = if scale.is_finite() { scale } else { 1.0 };
        let mut levels = vec![fine.to_single(scale)];
        let mut factors = vec![];
        while let Some((c, f)) = levels.last().unwrap().coarsen() {
            levels.push(c);
            factors.push(f);
        }
        // Colour-split order on each level with an even nx of at least 8 that is coarsened by 2
        // along x (the coarsest level stays natural): these are the finest levels, a prefix.
        for (l, f) in factors.iter().enumerate() {
            let nx = levels[l].counts[0];
            if nx.is_multiple_of(2)
                && nx >= 8
                && f[0] == 2
                && (l == 0 || levels[l - 1].split.is_some())
            {
                levels[l].split = Some(split::Split::new(&levels[l]));
            }
        }
        Ok(Self {
            fine,
            levels,
            factors,
            singular: dirichlet == 0.0,
            tolerance: 1e-9,
            max_iterations: 200,
        })
    }

    /// Whether `w` equals (bitwise, as f64 values) the face coefficients this hierarchy was
    /// built from, so that it can be reused for a new right-hand side.
    pub fn has_coefficients(&self, w: &[Vec<f64>; 3]) -> bool {
        let lv = &self.fine;
        (0..3).all(|a| {
            // a single periodic cell's coefficients are zeroed by `new` whatever they are
            (lv.w[a].len() == w[a].len() && lv.periodic[a] && lv.counts[a] == 1)
                || (lv.w[a].len() == w[a].len()
                    && lv.w[a]
                        .par_chunks(4096)
                        .zip(w[a].par_chunks(4096))
                        .all(|(p, q)| p.iter().zip(q).all(|(u, v)| u.to_bits() == v.to_bits())))
        })
    }

    /// Number of multigrid levels.
    pub fn n_levels(&self) -> usize {
        self.levels.len()
    }

    /// `y = A x` with the fine operator.
    pub fn apply(&self, x: &[f64], y: &mut [f64]) {
        self.fine.apply(x, y);
    }

    /// Sizes the work vectors of a solve for this hierarchy: the fine-level vectors and, per
    /// level below the finest, the right-hand side and correction of its V-cycles (no-op when
    /// already sized).
    fn fit_work(&self, work: &mut SolveWork) {
        let n = self.fine.n();
        for v in [
            &mut work.b,
            &mut work.r,
            &mut work.z,
            &mut work.p,
            &mut work.q,
        ] {
            crate::workspace::fit(v, n);
        }
        let coarse = &self.levels[1..];
        if work.scratch.len() != coarse.len() {
            work.scratch.resize_with(coarse.len(), Default::default);
        }
        for (lv, (b, x)) in coarse.iter().zip(work.scratch.iter_mut()) {
            crate::workspace::fit(b, lv.n());
            crate::workspace::fit(x, lv.n());
        }
        crate::workspace::fit(&mut work.split.0, n);
        crate::workspace::fit(&mut work.split.1, n);
    }

    /// The fine-level face coefficients this hierarchy was built from (as stored: zeroed along
    /// a single periodic cell), giving their storage back for reuse.
    pub fn into_coefficients(self) -> [Vec<f64>; 3] {
        self.fine.w
    }

    /// `z` = one V-cycle from zero for the fine residual `r` (both in natural order, double
    /// precision), run in single precision on the vectors `fine` (colour-split where the
    /// finest level is split).
    fn precondition(
        &self,
        z: &mut [f64],
        r: &[f64],
        fine: &mut (Vec<f32>, Vec<f32>),
        scratch: &mut [(Vec<f32>, Vec<f32>)],
    ) {
        let lv = &self.levels[0];
        let (bs, xs) = fine;
        if lv.split.is_none() {
            bs.par_iter_mut()
                .zip(r.par_iter())
                .for_each(|(b, r)| *b = *r as f32);
            self.vcycle(0, xs, bs, scratch);
            z.par_iter_mut()
                .zip(xs.par_iter())
                .for_each(|(z, x)| *z = *x as f64);
            return;
        }
        split::to_split(lv, r, bs);
        self.vcycle(0, xs, bs, scratch);
        split::from_split(lv, xs, z);
    }

    /// One V-cycle from zero on level `l`: `x` approximates `A_l^-1 b`. `scratch[l']` holds the
    /// right-hand side and correction of level `l' + 1`.
    fn vcycle(&self, l: usize, x: &mut [f32], b: &[f32], scratch: &mut [(Vec<f32>, Vec<f32>)]) {
        let lv = &self.levels[l];
        // x = 0, then the first red half-sweep, in one pass
        lv.first_sweep(x, b);
        if l + 1 == self.levels.len() {
            lv.sweep(x, b, 1);
            for _ in 1..30 {
                lv.sweep(x, b, 0);
                lv.sweep(x, b, 1);
            }
            for _ in 0..30 {
                lv.sweep(x, b, 1);
                lv.sweep(x, b, 0);
            }
            return;
        }
        lv.sweep(x, b, 1);
        lv.sweep(x, b, 0);
        lv.sweep(x, b, 1);
        let (here, below) = scratch.split_at_mut(1);
        let (bc, xc) = &mut here[0];
        let (cl, f) = (&self.levels[l + 1], self.factors[l]);
        transfer::restrict(lv, x, b, cl, f, bc);
        self.vcycle(l + 1, xc, bc, below);
        transfer::prolong(lv, x, cl, f, xc);
        lv.sweep(x, b, 1);
        lv.sweep(x, b, 0);
        lv.sweep(x, b, 1);
        lv.sweep(x, b, 0);
    }

    fn project_mean(&self, v: &mut [f64]) {
        if !self.singular {
            return;
        }
        let d = &self.fine.diag;
        let (s, m) = v
            .par_iter()
            .zip(d.par_iter())
            .filter(|(_, &d)| d > 0.0)
            .map(|(x, _)| (*x, 1.0))
            .reduce(|| (0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
        if m > 0.0 {
            let mean = s / m;
            v.par_iter_mut()
                .zip(d.par_iter())
                .filter(|(_, &d)| d > 0.0)
                .for_each(|(x, _)| *x -= mean);
        }
    }

    /// Solves `A x = b`, starting from `x` (a good initial guess saves iterations). Cells whose
    /// diagonal is 0 (covered, or isolated) get `x = 0`. For a singular operator (no Dirichlet
    /// face) the mean of `b` over the active cells is removed first and the solution returned
    /// with zero mean.
    ///
    /// # Errors
    /// [`FluidError::PressureNotConverged`] if the tolerance is not reached within
    /// `max_iterations`.
    pub fn solve(&self, b: &[f64], x: &mut [f64]) -> Result<SolveStats> {
        self.solve_with(b, x, &mut SolveWork::default())
    }

    /// [`Poisson::solve`] with the work vectors in `work` (sized here on first use), so that
    /// repeated solves allocate nothing; the result does not depend on what `work` held.
    ///
    /// # Errors
    /// As [`Poisson::solve`].
    pub fn solve_with(&self, b: &[f64], x: &mut [f64], work: &mut SolveWork) -> Result<SolveStats> {
        let lv = &self.fine;
        self.fit_work(work);
        let SolveWork {
            b: bw,
            r,
            z,
            p,
            q,
            scratch,
            split,
        } = work;
        bw.copy_from_slice(b);
        let b = bw;
        b.par_iter_mut()
            .zip(lv.diag.par_iter())
            .for_each(|(v, &d)| {
                if d <= 0.0 {
                    *v = 0.0
                }
            });
        self.project_mean(b);
        let bnorm = dot(b, b).sqrt();
        if bnorm == 0.0 {
            x.iter_mut().for_each(|v| *v = 0.0);
            return Ok(SolveStats {
                iterations: 0,
                relative_residual: 0.0,
            });
        }
        x.par_iter_mut()
            .zip(lv.diag.par_iter())
            .for_each(|(v, &d)| {
                if d <= 0.0 {
                    *v = 0.0
                }
            });
        // r is written whole by residual, z by the V-cycle, p by the copy and q by apply.
        lv.residual(x, b, r);
        self.project_mean(r);
        self.precondition(z, r, split, scratch);
        self.project_mean(z);
        p.copy_from_slice(z);
        let mut rz = dot(r, z);
        let mut res = dot(r, r).sqrt() / bnorm;
        let mut it = 0;
        while res > self.tolerance && it < self.max_iterations {
            let pq = lv.apply_dot(p, q);
            if pq <= 0.0 {
                break;
            }
            let alpha = rz / pq;
            res = update_and_norm(x, r, p, q, alpha).sqrt() / bnorm;
            it += 1;
            if res <= self.tolerance {
                break;
            }
            self.precondition(z, r, split, scratch);
            self.project_mean(z);
            let rz_new = dot(r, z);
            let beta = rz_new / rz;
            rz = rz_new;
            set_direction(p, z, beta);
        }
        self.project_mean(x);
        if res > self.tolerance {
            return Err(FluidError::PressureNotConverged {
                residual: res,
                iterations: it,
                tolerance: self.tolerance,
            });
        }
        Ok(SolveStats {
            iterations: it,
            relative_residual: res,
        })
    }
}

/// `y += alpha x` (the CG solution and residual updates).
pub(crate) fn add_scaled(y: &mut [f64], alpha: f64, x: &[f64]) {
    y.par_iter_mut()
        .zip(x.par_iter())
        .for_each(|(y, x)| *y += alpha * x);
}

/// The CG updates `x += alpha p`, `r -= alpha q` and then `r . r`, in one pass: the same
/// values as [`add_scaled`] twice and [`dot`] (`r += (-alpha) q` per entry, `r . r` summed in
/// [`dot`]'s chunks and order).
fn update_and_norm(x: &mut [f64], r: &mut [f64], p: &[f64], q: &[f64], alpha: f64) -> f64 {
    assert!(r.len() == x.len() && p.len() == x.len() && q.len() == x.len());
    let parts: Vec<f64> = x
        .par_chunks_mut(DOT_CHUNK)
        .zip(r.par_chunks_mut(DOT_CHUNK))
        .zip(p.par_chunks(DOT_CHUNK))
        .zip(q.par_chunks(DOT_CHUNK))
        .map(|(((x, r), p), q)| {
            for (x, p) in x.iter_mut().zip(p) {
                *x += alpha * p;
            }
            for (r, q) in r.iter_mut().zip(q) {
                *r += -alpha * q;
            }
            r.iter().map(|v| v * v).sum::<f64>()
        })
        .collect();
    parts.iter().sum()
}

/// `p = z + beta p` (the CG search-direction update).
pub(crate) fn set_direction(p: &mut [f64], z: &[f64], beta: f64) {
    p.par_iter_mut()
        .zip(z.par_iter())
        .for_each(|(p, z)| *p = z + beta * *p);
}

/// Entries per partial sum of the CG dot products (fixed, so that the sums do not depend on
/// the thread count).
const DOT_CHUNK: usize = 4096;

/// `a . b`, summed in a fixed order (partial sums of 4096-element chunks, added in chunk
/// order), so the result does not depend on the thread count or on work stealing.
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let parts: Vec<f64> = a
        .par_chunks(DOT_CHUNK)
        .zip(b.par_chunks(DOT_CHUNK))
        .map(|(x, y)| x.iter().zip(y).map(|(u, v)| u * v).sum::<f64>())
        .collect();
    parts.iter().sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Poisson problem -u'' = f on the unit cube with Dirichlet u = 0 on all sides, solved
    /// against a manufactured solution: the discrete solution must match the discrete operator
    /// applied back (residual check) and iterations must stay low as the grid doubles.
    #[test]
    fn dirichlet_cube_converges_in_few_iterations() {
        for &m in &[16usize, 32] {
            let counts = [m, m, m];
            let h = 1.0 / m as f64;
            let mut w: [Vec<f64>; 3] = [
                vec![1.0; (m + 1) * m * m],
                vec![1.0; (m + 1) * m * m],
                vec![1.0; (m + 1) * m * m],
            ];
            // Dirichlet at half a cell: coefficient 2 on boundary faces.
            for a in 0..3 {
                for u in 0..m {
                    for v in 0..m {
                        for side in [0, m] {
                            let mut fi = [0; 3];
                            fi[a] = side;
                            fi[(a + 1) % 3] = u;
                            fi[(a + 2) % 3] = v;
                            let id = crate::geometry::face_index(counts, a, fi[0], fi[1], fi[2]);
                            w[a][id] = 2.0;
                        }
                    }
                }
            }
            let p = Poisson::new(counts, [false; 3], w).unwrap();
            let b: Vec<f64> = (0..m * m * m)
                .map(|c| {
                    let (i, j, k) = (c % m, (c / m) % m, c / (m * m));
                    let x = [
                        (i as f64 + 0.5) * h,
                        (j as f64 + 0.5) * h,
                        (k as f64 + 0.5) * h,
                    ];
                    (x[0] * 7.0).sin() * (x[1] * 3.0).cos() + x[2]
                })
                .collect();
            let mut x = vec![0.0; b.len()];
            let st = p.solve(&b, &mut x).unwrap();
            assert!(st.iterations <= 25, "{m}: {st:?}");
            let mut ax = vec![0.0; b.len()];
            p.apply(&x, &mut ax);
            let err: f64 = ax
                .iter()
                .zip(&b)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt();
            let bn: f64 = b.iter().map(|v| v * v).sum::<f64>().sqrt();
            assert!(err / bn < 1e-8);
        }
    }
}
