//! Colour-split storage of a multigrid level for the red-black smoother.
//!
//! On a level with an even `nx` the unknown of cell `c = i + nx (j + ny k)`, of colour
//! `q = (i + j + k) % 2`, is stored at `q n/2 + c/2`: each row holds `nx/2` cells of each
//! colour, numbered in order by `c/2`, and every neighbour of a cell (all of the other colour)
//! lies at the same or the next position of the other colour's row (x), of the rows beside it
//! (y) or of the planes beside it (z). The six face coefficients of each cell
//! are stored the same way, so the smoother's inner loop over one colour of an interior row is
//! unit-stride in every array and vectorises. (The diagonal is not stored: it is the sum of the
//! six face coefficients in `Level::build_diag`'s order, bitwise the natural level's.)
//!
//! Every cell gets the same IEEE operations in the same order as in the natural layout
//! ([`Level::offdiag`], [`Level::sweep`], the restriction's residual): the interior sum with its
//! six terms in the same order, the other cells the general path, `(b + s) / d`. A red-black
//! half-sweep updates each cell of one colour from the other colour only, so the order in which
//! the cells are visited does not matter and the values are bitwise those of the natural
//! layout. No fused multiply-add is formed (Rust does not contract `a * b + c`), also with AVX.

use super::kernels::{add_products, interior_sums, residual, update, update_from_zero};
use super::level::Level;
use super::real::Real;
use rayon::prelude::*;

/// A level's face coefficients in colour-split order.
#[derive(Debug, Clone)]
pub(super) struct Split<T: Real> {
    /// Face coefficients per split cell: x low, x high, y low, y high, z low, z high (a high
    /// face on a periodic axis's last cell is the wrap's face 0).
    w: [Vec<T>; 6],
}

/// Position of natural cell `c` at `(i, j, k)` in the colour-split order.
#[inline(always)]
pub(super) fn split_index(n: usize, c: usize, i: usize, j: usize, k: usize) -> usize {
    ((i + j + k) % 2) * (n / 2) + c / 2
}

/// The split rows `(colour, row)` of one colour-split vector of `lv`, as `(q, j, k)`.
fn split_row<T: Real>(lv: &Level<T>, srow: usize) -> (usize, usize, usize) {
    let [_, ny, nz] = lv.counts;
    let (q, row) = (srow / (ny * nz), srow % (ny * nz));
    (q, row % ny, row / ny)
}

/// Whether row `(j, k)` is interior (its cells 0 < i < nx - 1 take the interior stencil).
fn interior_row<T: Real>(lv: &Level<T>, j: usize, k: usize) -> bool {
    let [_, ny, nz] = lv.counts;
    j > 0 && j + 1 < ny && k > 0 && k + 1 < nz
}

impl<T: Real> Split<T> {
    /// The colour-split coefficients of `lv` (whose `nx` must be even).
    pub(super) fn new(lv: &Level<T>) -> Split<T> {
        let [nx, _, _] = lv.counts;
        assert!(
            nx.is_multiple_of(2) && nx > 0,
            "colour split needs an even nx"
        );
        // one coefficient array: the low (or high) face along axis `a` of every split cell; a
        // row's cells of one colour take every other face from the first one's
        let face = |a: usize, hi: bool| -> Vec<T> {
            let (h, counts, w) = (nx / 2, lv.counts, &lv.w[a]);
            let mut v = vec![T::ZERO; lv.n()];
            v.par_chunks_mut(h).enumerate().for_each(|(srow, out)| {
                let (q, j, k) = split_row(lv, srow);
                let s = (q + j + k) % 2;
                let mut f = [s, j, k];
                if hi {
                    f[a] += 1;
                    // the high face of the last cell along a periodic y or z axis: face 0
                    if a > 0 && lv.periodic[a] && f[a] == counts[a] {
                        f[a] = 0;
                    }
                }
                let f0 = lv.fidx(a, f[0], f[1], f[2]);
                for (m, o) in out.iter_mut().enumerate() {
                    *o = w[f0 + 2 * m];
                }
                if hi && a == 0 && s == 1 && lv.periodic[0] {
                    // the last cell's high x face on a periodic x axis: the row's face 0
                    out[h - 1] = w[lv.fidx(0, 0, j, k)];
                }
            });
            v
        };
        Split {
            w: [
                face(0, false),
                face(0, true),
                face(1, false),
                face(1, true),
                face(2, false),
                face(2, true),
            ],
        }
    }

    /// Neighbour sums ([`Level::offdiag`]) of the colour-`q` cells of row `(j, k)` into `out`
    /// (`nx/2` values), reading the other colour's unknowns `other` (`n/2` values).
    #[inline(always)]
    fn row_sums(&self, lv: &Level<T>, other: &[T], q: usize, j: usize, k: usize, out: &mut [T]) {
        let [nx, ny, _] = lv.counts;
        let (h, half, row) = (nx / 2, lv.n() / 2, j + ny * k);
        let s = (q + j + k) % 2;
        if !interior_row(lv, j, k) {
            return self.zero_start_sums(lv, other, q, j, k, 0..h, out);
        }
        // interior cells: m in lo..lo + l (i = s + 2m in 1..nx - 1); the end cell as the rest
        let (lo, l) = (1 - s, h - 1);
        let (base, ob, hz) = (q * half + row * h + lo, row * h, h * ny);
        let w = |a: usize| &self.w[a][base..base + l];
        let x = |start: usize| &other[start..start + l];
        let wx = [w(0), w(1), w(2), w(3), w(4), w(5)];
        let xs = [
            x(ob),
            x(ob + 1),
            x(ob - h + lo),
            x(ob + h + lo),
            x(ob - hz + lo),
            x(ob + hz + lo),
        ];
        interior_sums(wx, xs, &mut out[lo..lo + l]);
        let end = if s == 0 { 0 } else { h - 1 };
        self.zero_start_sums(lv, other, q, j, k, end..end + 1, out);
    }

    /// The general path of [`Level::offdiag`] for the colour-`q` cells `ms` of row `(j, k)`
    /// (any cell: boundary faces, periodic wraps): `out[m] = 0`, then each existing neighbour's
    /// term added in the order x low, x high, y low, y high, z low, z high, one term at a time
    /// over the cells (unit-stride).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn zero_start_sums(
        &self,
        lv: &Level<T>,
        other: &[T],
        q: usize,
        j: usize,
        k: usize,
        ms: std::ops::Range<usize>,
        out: &mut [T],
    ) {
        let [nx, ny, nz] = lv.counts;
        let (h, half, row) = (nx / 2, lv.n() / 2, j + ny * k);
        let (s, ob, base) = ((q + j + k) % 2, row * h, q * half + row * h);
        let p = lv.periodic;
        out[ms.clone()].iter_mut().for_each(|v| *v = T::ZERO);
        // one term over cells a..e: coefficient array `wa`, neighbours from split index `nb`
        let mut term = |wa: usize, a: usize, e: usize, nb: usize| {
            if a < e {
                let w = &self.w[wa][base + a..base + e];
                add_products(&mut out[a..e], w, &other[nb..nb + (e - a)]);
            }
        };
        // x low: cell i = s + 2m has i > 0 unless s = 0, m = 0 (its wrap: cell nx - 1)
        term(
            0,
            ms.start.max(1 - s),
            ms.end,
            ob + ms.start.max(1 - s) + s - 1,
        );
        if s == 0 && ms.start == 0 && p[0] && nx > 1 {
            term(0, 0, 1, ob + h - 1);
        }
        // x high: i + 1 < nx unless s = 1, m = h - 1 (its wrap: cell 0)
        term(1, ms.start, ms.end.min(h - s), ob + ms.start + s);
        if s == 1 && ms.end == h && p[0] && nx > 1 {
            term(1, h - 1, h, ob);
        }
        // y and z: the neighbour row (or its periodic wrap), the same m
        let rows = [
            (j > 0, p[1] && ny > 1, row.wrapping_sub(1), row + ny - 1),
            (
                j + 1 < ny,
                p[1] && ny > 1,
                row + 1,
                row.wrapping_sub(ny - 1),
            ),
            (
                k > 0,
                p[2] && nz > 1,
                row.wrapping_sub(ny),
                row + ny * (nz - 1),
            ),
            (
                k + 1 < nz,
                p[2] && nz > 1,
                row + ny,
                row.wrapping_sub(ny * (nz - 1)),
            ),
        ];
        for (t, (inside, wrap, next, wrapped)) in rows.into_iter().enumerate() {
            let nrow = if inside {
                next
            } else if wrap {
                wrapped
            } else {
                continue;
            };
            term(2 + t, ms.start, ms.end, nrow * h + ms.start);
        }
    }

    /// The six face coefficients of the `l` split cells from `at`.
    fn faces(&self, at: usize, l: usize) -> [&[T]; 6] {
        std::array::from_fn(|a| &self.w[a][at..at + l])
    }

    /// One Gauss-Seidel pass over the cells of colour `q`, `x` and `b` in split order.
    pub(super) fn sweep(&self, lv: &Level<T>, x: &mut [T], b: &[T], q: usize) {
        lv.assert_len(&[x, b]);
        let [nx, ny, _] = lv.counts;
        let (h, half) = (nx / 2, lv.n() / 2);
        let (x0, x1) = x.split_at_mut(half);
        let (own, other): (&mut [T], &[T]) = if q == 0 { (x0, x1) } else { (x1, x0) };
        let bq = &b[q * half..][..half];
        own.par_chunks_mut(h)
            .with_min_len(lv.min_rows())
            .enumerate()
            .for_each_init(
                || vec![T::ZERO; h],
                |sums, (row, xr)| {
                    self.row_sums(lv, other, q, row % ny, row / ny, sums);
                    let r = row * h..row * h + h;
                    update(xr, &bq[r], self.faces(q * half + row * h, h), sums);
                },
            );
    }

    /// [`Level::first_sweep`] in split order: colour 0 gets `(b + 0) / d` (0 where `d` is
    /// not > 0), colour 1 gets 0.
    pub(super) fn first_sweep(&self, lv: &Level<T>, x: &mut [T], b: &[T]) {
        lv.assert_len(&[x, b]);
        let half = lv.n() / 2;
        let (x0, x1) = x.split_at_mut(half);
        let h = lv.counts[0] / 2;
        x0.par_chunks_mut(h)
            .zip(b[..half].par_chunks(h))
            .with_min_len(lv.min_rows())
            .enumerate()
            .for_each(|(row, (xr, br))| update_from_zero(xr, br, self.faces(row * h, h)));
        x1.par_iter_mut().for_each(|v| *v = T::ZERO);
    }

    /// The residual `b - A x` of the colour-`q` cells of row `(j, k)` into `out` (`nx/2`
    /// values; `sums` is scratch of the same length), `x` and `b` in split order.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn residual_row(
        &self,
        lv: &Level<T>,
        x: &[T],
        b: &[T],
        q: usize,
        (j, k): (usize, usize),
        sums: &mut [T],
        out: &mut [T],
    ) {
        let [nx, ny, _] = lv.counts;
        let (h, half) = (nx / 2, lv.n() / 2);
        self.row_sums(lv, &x[(1 - q) * half..][..half], q, j, k, sums);
        let at = q * half + (j + ny * k) * h;
        residual(
            &mut out[..h],
            &x[at..at + h],
            &b[at..at + h],
            self.faces(at, h),
            &sums[..h],
        );
    }
}

/// `(a, b)` where the first cell (i = 0) of row `row` (`j + ny k`) has colour 0, else
/// `(b, a)`: the parts of a row's cells at even and odd i.
pub(super) fn by_first_colour<T>(row: usize, ny: usize, a: T, b: T) -> (T, T) {
    if (row % ny + row / ny).is_multiple_of(2) {
        (a, b)
    } else {
        (b, a)
    }
}

/// Copies the natural-order `src` of `lv` into split order `dst` (rounded to `dst`'s type).
pub(super) fn to_split<S: Real, T: Real>(lv: &Level<T>, src: &[S], dst: &mut [T]) {
    assert!(src.len() == lv.n());
    lv.assert_len(&[dst]);
    let [nx, ny, _] = lv.counts;
    let (h, half) = (nx / 2, lv.n() / 2);
    let (d0, d1) = dst.split_at_mut(half);
    d0.par_chunks_mut(h)
        .zip(d1.par_chunks_mut(h))
        .zip(src.par_chunks(nx))
        .with_min_len(lv.min_rows())
        .enumerate()
        .for_each(|(row, ((a, b), s))| {
            // colour of i = 0 is (j + k) % 2
            let (even, odd) = by_first_colour(row, ny, a, b);
            for m in 0..h {
                even[m] = T::from_f64(s[2 * m].to_f64());
                odd[m] = T::from_f64(s[2 * m + 1].to_f64());
            }
        });
}

/// Copies the split-order `src` of `lv` into natural order `dst` (as `dst`'s type).
pub(super) fn from_split<T: Real, D: Real>(lv: &Level<T>, src: &[T], dst: &mut [D]) {
    assert!(dst.len() == lv.n());
    lv.assert_len(&[src]);
    let [nx, ny, _] = lv.counts;
    let (h, half) = (nx / 2, lv.n() / 2);
    let (s0, s1) = src.split_at(half);
    dst.par_chunks_mut(nx)
        .zip(s0.par_chunks(h).zip(s1.par_chunks(h)))
        .with_min_len(lv.min_rows())
        .enumerate()
        .for_each(|(row, (d, (a, b)))| {
            let (even, odd) = by_first_colour(row, ny, a, b);
            for m in 0..h {
                d[2 * m] = D::from_f64(even[m].to_f64());
                d[2 * m + 1] = D::from_f64(odd[m].to_f64());
            }
        });
}

#[cfg(test)]
mod tests {
    use super::super::Poisson;

    /// A solve through the colour-split levels gives bitwise the solution of the same
    /// hierarchy in natural order (the same IEEE operations per cell), on grids whose split
    /// levels have periodic x and y axes (the wrap terms), Dirichlet or periodic z, covered
    /// cells (diagonal 0) and uneven coefficients.
    #[test]
    fn split_solve_equals_natural_bitwise() {
        for (counts, periodic) in [
            ([16, 12, 6], [true, true, false]),
            ([16, 8, 8], [false, false, true]),
            ([10, 7, 5], [false, false, false]),
        ] {
            let face = |a: usize| {
                let mut fc = counts;
                fc[a] += 1;
                let n: usize = fc.iter().product();
                (0..n)
                    .map(|f| {
                        // uneven coefficients, a few zero faces (cut or covered cells)
                        let v = 1.0 + 0.37 * ((f * 7 + a * 3) % 11) as f64;
                        if (f * 13 + a).is_multiple_of(29) {
                            0.0
                        } else {
                            v
                        }
                    })
                    .collect::<Vec<f64>>()
            };
            let mut w = [face(0), face(1), face(2)];
            // one cell covered whole: all six faces zero
            let (i, j, k) = (5, 3, 2);
            for (a, d) in [(0, [1, 0, 0]), (1, [0, 1, 0]), (2, [0, 0, 1])] {
                for s in 0..2 {
                    let f = [i + s * d[0], j + s * d[1], k + s * d[2]];
                    w[a][crate::geometry::face_index(counts, a, f[0], f[1], f[2])] = 0.0;
                }
            }
            let split = Poisson::new(counts, periodic, w).unwrap();
            assert!(split.levels[0].split.is_some() == counts[0].is_multiple_of(2));
            let mut natural = split.clone();
            natural.levels.iter_mut().for_each(|lv| lv.split = None);
            let n: usize = counts.iter().product();
            let b: Vec<f64> = (0..n).map(|c| ((c * 31) % 17) as f64 - 8.0).collect();
            let (mut xs, mut xn) = (vec![0.0; n], vec![0.0; n]);
            let ss = split.solve(&b, &mut xs).unwrap();
            let sn = natural.solve(&b, &mut xn).unwrap();
            assert_eq!(ss, sn, "{counts:?}");
            assert!(ss.iterations > 2, "{counts:?}: {ss:?}");
            let same = xs.iter().zip(&xn).all(|(u, v)| u.to_bits() == v.to_bits());
            assert!(same, "{counts:?}: split and natural solutions differ");
        }
    }
}
