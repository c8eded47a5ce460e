//! One level of the multigrid hierarchy of the pressure solver: its face coefficients and
//! diagonal, the operator and residual, the red-black Gauss-Seidel sweeps, and the coarsening
//! to the next level (the method is described in the parent module).

use super::kernels::apply_interior;
use super::real::Real;
use super::split::Split;
use super::DOT_CHUNK;
use rayon::prelude::*;

/// One level of the hierarchy.
#[derive(Debug, Clone)]
pub(super) struct Level<T: Real> {
    pub(super) counts: [usize; 3],
    pub(super) periodic: [bool; 3],
    /// Face coefficients per axis, face-indexed as in [`crate::geometry`] (boundary faces hold
    /// the Dirichlet coupling; on a periodic axis face 0 couples cell 0 with cell n-1 and face n
    /// is unused).
    pub(super) w: [Vec<T>; 3],
    pub(super) diag: Vec<T>,
    /// The colour-split coefficients where this level's V-cycle vectors are stored split by
    /// colour ([`super::split`]); `None`: natural order.
    pub(super) split: Option<Split<T>>,
}

#[derive(Clone, Copy)]
struct SyncPtr<T>(*mut T);
// SAFETY: used only for red-black sweeps in which concurrently written cells (one colour) are
// never read or written by another thread in the same sweep.
unsafe impl<T> Sync for SyncPtr<T> {}
unsafe impl<T> Send for SyncPtr<T> {}

impl<T> SyncPtr<T> {
    // A method (not the field) so closures capture the whole Sync wrapper.
    fn ptr(&self) -> *mut T {
        self.0
    }
}

impl<T: Real> Level<T> {
    pub(super) fn n(&self) -> usize {
        self.counts.iter().product()
    }

    pub(super) fn fidx(&self, a: usize, i: usize, j: usize, k: usize) -> usize {
        crate::geometry::face_index(self.counts, a, i, j, k)
    }

    /// Rows per parallel task: at least ~8k cells, so that coarse levels run on one thread.
    pub(super) fn min_rows(&self) -> usize {
        8192usize.div_ceil(self.counts[0].max(1))
    }

    pub(super) fn build_diag(&mut self) {
        let [nx, ny, nz] = self.counts;
        // the face-array lengths that the unchecked interior stencil relies on
        assert!(
            self.w[0].len() == (nx + 1) * ny * nz
                && self.w[1].len() == nx * (ny + 1) * nz
                && self.w[2].len() == nx * ny * (nz + 1)
        );
        let mut d = vec![T::ZERO; nx * ny * nz];
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let c = i + nx * (j + ny * k);
                    let hi = |a: usize, n: usize, idx: usize| {
                        if self.periodic[a] && idx == n {
                            0
                        } else {
                            idx
                        }
                    };
                    d[c] = self.w[0][self.fidx(0, i, j, k)]
                        + self.w[0][self.fidx(0, hi(0, nx, i + 1), j, k)]
                        + self.w[1][self.fidx(1, i, j, k)]
                        + self.w[1][self.fidx(1, i, hi(1, ny, j + 1), k)]
                        + self.w[2][self.fidx(2, i, j, k)]
                        + self.w[2][self.fidx(2, i, j, hi(2, nz, k + 1))];
                }
            }
        }
        self.diag = d;
    }

    /// `sum_nb w x_nb` for cell (i, j, k).
    #[inline(always)]
    pub(super) fn offdiag(&self, x: &[T], i: usize, j: usize, k: usize) -> T {
        let [nx, ny, nz] = self.counts;
        let c = i + nx * (j + ny * k);
        if i > 0 && i + 1 < nx && j > 0 && j + 1 < ny && k > 0 && k + 1 < nz {
            // Interior cell: all six neighbours exist, no wrap; same terms in the same order as
            // the general path below (bitwise the same sum).
            let sz = nx * ny;
            let fx = i + (nx + 1) * (j + ny * k);
            let fy = i + nx * (j + (ny + 1) * k);
            let (w0, w1, w2) = (&self.w[0], &self.w[1], &self.w[2]);
            debug_assert!(x.len() == nx * ny * nz);
            // SAFETY: 0 < i < nx - 1, 0 < j < ny - 1, 0 < k < nz - 1, so every cell index below
            // lies in 0..nx ny nz (the length of x: every caller asserts it, see
            // `assert_len`) and every face index in its axis's face range ((nx + 1) ny nz,
            // nx (ny + 1) nz, nx ny (nz + 1): the lengths of w0, w1, w2, asserted in
            // `build_diag`, which every level goes through).
            unsafe {
                return *w0.get_unchecked(fx) * *x.get_unchecked(c - 1)
                    + *w0.get_unchecked(fx + 1) * *x.get_unchecked(c + 1)
                    + *w1.get_unchecked(fy) * *x.get_unchecked(c - nx)
                    + *w1.get_unchecked(fy + nx) * *x.get_unchecked(c + nx)
                    + *w2.get_unchecked(c) * *x.get_unchecked(c - sz)
                    + *w2.get_unchecked(c + sz) * *x.get_unchecked(c + sz);
            }
        }
        let mut s = T::ZERO;
        // x
        if i > 0 {
            s += self.w[0][self.fidx(0, i, j, k)] * x[c - 1];
        } else if self.periodic[0] && nx > 1 {
            s += self.w[0][self.fidx(0, 0, j, k)] * x[c + nx - 1];
        }
        if i + 1 < nx {
            s += self.w[0][self.fidx(0, i + 1, j, k)] * x[c + 1];
        } else if self.periodic[0] && nx > 1 {
            s += self.w[0][self.fidx(0, 0, j, k)] * x[c + 1 - nx];
        }
        // y
        let sy = nx;
        if j > 0 {
            s += self.w[1][self.fidx(1, i, j, k)] * x[c - sy];
        } else if self.periodic[1] && ny > 1 {
            s += self.w[1][self.fidx(1, i, 0, k)] * x[c + sy * (ny - 1)];
        }
        if j + 1 < ny {
            s += self.w[1][self.fidx(1, i, j + 1, k)] * x[c + sy];
        } else if self.periodic[1] && ny > 1 {
            s += self.w[1][self.fidx(1, i, 0, k)] * x[c - sy * (ny - 1)];
        }
        // z
        let sz = nx * ny;
        if k > 0 {
            s += self.w[2][self.fidx(2, i, j, k)] * x[c - sz];
        } else if self.periodic[2] && nz > 1 {
            s += self.w[2][self.fidx(2, i, j, 0)] * x[c + sz * (nz - 1)];
        }
        if k + 1 < nz {
            s += self.w[2][self.fidx(2, i, j, k + 1)] * x[c + sz];
        } else if self.periodic[2] && nz > 1 {
            s += self.w[2][self.fidx(2, i, j, 0)] * x[c - sz * (nz - 1)];
        }
        s
    }

    /// Panics unless every vector has this level's cell count (the unchecked interior
    /// stencil of [`Level::offdiag`] relies on it).
    pub(super) fn assert_len(&self, v: &[&[T]]) {
        let n = self.diag.len();
        assert!(v.iter().all(|x| x.len() == n), "level vector length");
    }

    /// `y[t] = (A x)` at cell `c0 + t` for the cells `c0..c0 + y.len()` (any span of the
    /// natural order): `diag x - offdiag`, the interior cells of each interior row through
    /// the vector kernel (the same terms in the same order as [`Level::offdiag`]).
    fn apply_span(&self, x: &[T], y: &mut [T], c0: usize) {
        let [nx, ny, nz] = self.counts;
        let (sz, end) = (nx * ny, c0 + y.len());
        let mut c = c0;
        while c < end {
            let row = c / nx;
            let (j, k) = (row % ny, row / ny);
            let (i0, i1) = (c - row * nx, (end - row * nx).min(nx));
            let general = |y: &mut [T], i: usize| {
                let cc = i + row * nx;
                y[cc - c0] = self.diag[cc] * x[cc] - self.offdiag(x, i, j, k);
            };
            if j > 0 && j + 1 < ny && k > 0 && k + 1 < nz && nx > 2 {
                let (a, b) = (i0.max(1), i1.min(nx - 1));
                (i0..a.min(i1)).for_each(|i| general(y, i));
                if a < b {
                    let (cc, l) = (row * nx + a, b - a);
                    let (fx, fy) = (a + (nx + 1) * row, a + nx * (j + (ny + 1) * k));
                    let (w0, w1, w2) = (&self.w[0], &self.w[1], &self.w[2]);
                    apply_interior(
                        &mut y[cc - c0..cc - c0 + l],
                        &self.diag[cc..cc + l],
                        &x[cc..cc + l],
                        [
                            &w0[fx..],
                            &w0[fx + 1..],
                            &w1[fy..],
                            &w1[fy + nx..],
                            &w2[cc..],
                            &w2[cc + sz..],
                        ],
                        [
                            &x[cc - 1..],
                            &x[cc + 1..],
                            &x[cc - nx..],
                            &x[cc + nx..],
                            &x[cc - sz..],
                            &x[cc + sz..],
                        ],
                    );
                }
                (b.max(i0)..i1).for_each(|i| general(y, i));
            } else {
                (i0..i1).for_each(|i| general(y, i));
            }
            c = row * nx + i1;
        }
    }

    pub(super) fn apply(&self, x: &[T], y: &mut [T]) {
        self.assert_len(&[x, y]);
        let nx = self.counts[0];
        y.par_chunks_mut(nx)
            .with_min_len(self.min_rows())
            .enumerate()
            .for_each(|(row, yr)| self.apply_span(x, yr, row * nx));
    }

    /// `y = A x` as [`Level::apply`] and then `x . y` as [`dot`] sums it, in one pass.
    pub(super) fn apply_dot(&self, x: &[T], y: &mut [T]) -> T {
        self.assert_len(&[x, y]);
        let parts: Vec<T> = y
            .par_chunks_mut(DOT_CHUNK)
            .enumerate()
            .map(|(ci, yc)| {
                let c0 = ci * DOT_CHUNK;
                self.apply_span(x, yc, c0);
                let xc = &x[c0..c0 + yc.len()];
                xc.iter().zip(yc.iter()).map(|(u, v)| *u * *v).sum::<T>()
            })
            .collect();
        parts.into_iter().sum()
    }

    /// `r = b - A x` (each entry `b - (diag x - offdiag)`, as [`Level::apply`] gives the
    /// parenthesis).
    pub(super) fn residual(&self, x: &[T], b: &[T], r: &mut [T]) {
        self.assert_len(&[x, b, r]);
        let nx = self.counts[0];
        r.par_chunks_mut(nx)
            .with_min_len(self.min_rows())
            .enumerate()
            .for_each(|(row, rr)| {
                self.apply_span(x, rr, row * nx);
                for (v, b) in rr.iter_mut().zip(&b[row * nx..]) {
                    *v = *b - *v;
                }
            });
    }

    /// Gauss-Seidel update of the cells of `colour` in row `(j, k)`.
    ///
    /// # Safety
    /// `xs` points to this level's `n` unknowns and `b` has `n` values; no other thread may
    /// write the cells this row reads or writes, or read the cells it writes, during the call.
    #[inline(always)]
    unsafe fn sweep_row(&self, xs: *mut T, b: &[T], colour: usize, j: usize, k: usize) {
        let [nx, ny, nz] = self.counts;
        let n = self.diag.len();
        // SAFETY: see the function's contract.
        let xs = unsafe { std::slice::from_raw_parts_mut(xs, n) };
        let row = j + ny * k;
        let mut i = (colour + j + k) % 2;
        if j > 0 && j + 1 < ny && k > 0 && k + 1 < nz {
            // an interior row: the cells 0 < i < nx - 1 take the interior stencil directly
            // (the same sum as `offdiag` gives them), the two end cells `offdiag`
            let sz = nx * ny;
            let (w0, w1, w2) = (&self.w[0], &self.w[1], &self.w[2]);
            let (fx0, fy0, c0) = ((nx + 1) * row, nx * (j + (ny + 1) * k), nx * row);
            while i < nx {
                let c = i + c0;
                // SAFETY: c < n (the contract); for 0 < i < nx - 1 the neighbour and face
                // indices lie in range as in `offdiag`'s interior branch.
                unsafe {
                    let d = *self.diag.get_unchecked(c);
                    let s = if i > 0 && i + 1 < nx {
                        let (fx, fy) = (fx0 + i, fy0 + i);
                        *w0.get_unchecked(fx) * *xs.get_unchecked(c - 1)
                            + *w0.get_unchecked(fx + 1) * *xs.get_unchecked(c + 1)
                            + *w1.get_unchecked(fy) * *xs.get_unchecked(c - nx)
                            + *w1.get_unchecked(fy + nx) * *xs.get_unchecked(c + nx)
                            + *w2.get_unchecked(c) * *xs.get_unchecked(c - sz)
                            + *w2.get_unchecked(c + sz) * *xs.get_unchecked(c + sz)
                    } else {
                        self.offdiag(xs, i, j, k)
                    };
                    *xs.get_unchecked_mut(c) = if d > T::ZERO {
                        (*b.get_unchecked(c) + s) / d
                    } else {
                        T::ZERO
                    };
                }
                i += 2;
            }
            return;
        }
        while i < nx {
            let c = i + nx * row;
            // SAFETY: c < nx ny nz = n, the length of diag, xs and b (the contract).
            unsafe {
                let d = *self.diag.get_unchecked(c);
                *xs.get_unchecked_mut(c) = if d > T::ZERO {
                    (*b.get_unchecked(c) + self.offdiag(xs, i, j, k)) / d
                } else {
                    T::ZERO
                };
            }
            i += 2;
        }
    }

    /// One Gauss-Seidel pass over the cells of `colour` ((i + j + k) % 2), `x` and `b` in this
    /// level's order (colour-split where [`Level::split`] is set).
    pub(super) fn sweep(&self, x: &mut [T], b: &[T], colour: usize) {
        if let Some(sp) = &self.split {
            return sp.sweep(self, x, b, colour);
        }
        self.assert_len(&[x, b]);
        let [_, ny, nz] = self.counts;
        let p = SyncPtr(x.as_mut_ptr());
        (0..ny * nz)
            .into_par_iter()
            .with_min_len(self.min_rows())
            .for_each(|row| {
                // SAFETY: this thread writes only cells of `colour` in its row; every value it reads
                // (neighbours) has the other colour (periodic axes have even counts, checked at build),
                // so no location is written by one thread while another reads or writes it.
                unsafe { self.sweep_row(p.ptr(), b, colour, row % ny, row / ny) };
            });
    }

    /// Sets `x` to the result of the first Gauss-Seidel pass over colour 0 from `x = 0`:
    /// `(b + 0) / d` on colour 0 (0 where `d` is not > 0), 0 on colour 1. With every
    /// neighbour +0 the pass's neighbour sum is +0 (each term a coefficient, >= 0, times +0; it
    /// could be -0 only if all six coefficients were -0, and then `d`, their sum, is not > 0),
    /// so this is bitwise what zeroing `x` and then [`Level::sweep`] give (`b + 0` turns a -0
    /// `b` into +0 as that sum does), in one memory pass without the neighbour reads.
    /// `x` and `b` are in this level's order, as for [`Level::sweep`].
    pub(super) fn first_sweep(&self, x: &mut [T], b: &[T]) {
        if let Some(sp) = &self.split {
            return sp.first_sweep(self, x, b);
        }
        self.assert_len(&[x, b]);
        let [nx, ny, _] = self.counts;
        let d = &self.diag;
        x.par_chunks_mut(nx)
            .with_min_len(self.min_rows())
            .enumerate()
            .for_each(|(row, xr)| {
                let (j, k) = (row % ny, row / ny);
                let c0 = nx * row;
                let (br, dr) = (&b[c0..c0 + nx], &d[c0..c0 + nx]);
                let red = (j + k) % 2;
                for (i, v) in xr.iter_mut().enumerate() {
                    *v = if i % 2 == red && dr[i] > T::ZERO {
                        (br[i] + T::ZERO) / dr[i]
                    } else {
                        T::ZERO
                    };
                }
            });
    }

    pub(super) fn coarsen(&self) -> Option<(Level<T>, [usize; 3])> {
        let mut f = [1usize; 3];
        for a in 0..3 {
            let n = self.counts[a];
            if n.is_multiple_of(2)
                && n >= 4
                && (!self.periodic[a] || (n / 2).is_multiple_of(2) || n / 2 == 1)
            {
                f[a] = 2;
            }
        }
        if f == [1, 1, 1] || self.n() <= 64 {
            return None;
        }
        let cc = [
            self.counts[0] / f[0],
            self.counts[1] / f[1],
            self.counts[2] / f[2],
        ];
        let mut lv = Level {
            counts: cc,
            periodic: self.periodic,
            w: [
                vec![T::ZERO; (cc[0] + 1) * cc[1] * cc[2]],
                vec![T::ZERO; cc[0] * (cc[1] + 1) * cc[2]],
                vec![T::ZERO; cc[0] * cc[1] * (cc[2] + 1)],
            ],
            diag: vec![],
            split: None,
        };
        for a in 0..3 {
            let (b1, b2) = ((a + 1) % 3, (a + 2) % 3);
            let mut fc = cc;
            fc[a] += 1;
            for kk in 0..fc[2] {
                for jj in 0..fc[1] {
                    for ii in 0..fc[0] {
                        let cidx = [ii, jj, kk];
                        let mut s = T::ZERO;
                        for u in 0..f[b1] {
                            for v in 0..f[b2] {
                                let mut fi = [0usize; 3];
                                fi[a] = cidx[a] * f[a];
                                fi[b1] = cidx[b1] * f[b1] + u;
                                fi[b2] = cidx[b2] * f[b2] + v;
                                s += self.w[a][self.fidx(a, fi[0], fi[1], fi[2])];
                            }
                        }
                        let ci = lv.fidx(a, ii, jj, kk);
                        lv.w[a][ci] = s / T::from_f64(f[a] as f64);
                    }
                }
            }
        }
        lv.build_diag();
        Some((lv, f))
    }
}

impl Level<f64> {
    /// This level in single precision for the V-cycle: the face coefficients times `scale`,
    /// rounded, and the diagonal summed anew from them as [`Level::build_diag`] sums it; in
    /// natural order.
    pub(super) fn to_single(&self, scale: f64) -> Level<f32> {
        let round = |w: &Vec<f64>| w.par_iter().map(|v| (v * scale) as f32).collect();
        let mut lv = Level {
            counts: self.counts,
            periodic: self.periodic,
            w: [round(&self.w[0]), round(&self.w[1]), round(&self.w[2])],
            diag: vec![],
            split: None,
        };
        lv.build_diag();
        lv
    }
}
