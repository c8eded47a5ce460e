//! Grid transfers of the V-cycle between a level and the next coarser one: the restriction
//! (the fine residual summed over each aggregate, without storing it) and the prolongation
//! (piecewise constant, added to the fine unknowns). Each level's vectors are in its own order
//! (colour-split or natural, [`super::split`]); the split levels are the finest ones (a
//! natural level's coarser level is natural), and a split level is coarsened by 2 along x.

use super::level::Level;
use super::real::Real;
use super::split::{by_first_colour, split_index};
use rayon::prelude::*;

/// `bc` = the residual `b - A x` of `lv` summed over each aggregate of `f` cells (the cells
/// added in z, y, x order from 0), in `cl`'s order.
pub(super) fn restrict<T: Real>(
    lv: &Level<T>,
    x: &[T],
    b: &[T],
    cl: &Level<T>,
    f: [usize; 3],
    bc: &mut [T],
) {
    lv.assert_len(&[x, b]);
    cl.assert_len(&[bc]);
    let [cx, cy, _] = cl.counts;
    let [nx, ny, _] = lv.counts;
    let mr = cl.min_rows();
    let Some(sp) = &lv.split else {
        assert!(
            cl.split.is_none(),
            "a natural level's coarser level is natural"
        );
        bc.par_chunks_mut(cx)
            .with_min_len(mr)
            .enumerate()
            .for_each(|(row, br)| {
                let (jj, kk) = (row % cy, row / cy);
                for (ii, v) in br.iter_mut().enumerate() {
                    let mut s = T::ZERO;
                    for dk in 0..f[2] {
                        for dj in 0..f[1] {
                            for di in 0..f[0] {
                                let (i, j, k) = (ii * f[0] + di, jj * f[1] + dj, kk * f[2] + dk);
                                let c = i + nx * (j + ny * k);
                                s += b[c] - (lv.diag[c] * x[c] - lv.offdiag(x, i, j, k));
                            }
                        }
                    }
                    *v = s;
                }
            });
        return;
    };
    assert!(
        f[0] == 2 && cx == nx / 2,
        "a split level is coarsened by 2 along x"
    );
    // One coarse row (natural order) into acc: the fine rows' residuals of both colours, the
    // colour of i = 2 ii (di = 0) first; cell (2 ii + di) of colour q is split cell ii.
    let coarse_row = |row: usize, buf: &mut [T]| {
        let (acc, rest) = buf.split_at_mut(cx);
        let (sums, res) = rest.split_at_mut(cx);
        let (jj, kk) = (row % cy, row / cy);
        acc.iter_mut().for_each(|v| *v = T::ZERO);
        for dk in 0..f[2] {
            for dj in 0..f[1] {
                let (j, k) = (jj * f[1] + dj, kk * f[2] + dk);
                for di in 0..2 {
                    sp.residual_row(lv, x, b, (j + k + di) % 2, (j, k), sums, res);
                    for (a, r) in acc.iter_mut().zip(res.iter()) {
                        *a += *r;
                    }
                }
            }
        }
    };
    match &cl.split {
        None => bc
            .par_chunks_mut(cx)
            .with_min_len(mr)
            .enumerate()
            .for_each_init(
                || vec![T::ZERO; 3 * cx],
                |buf, (row, out)| {
                    coarse_row(row, buf);
                    out.copy_from_slice(&buf[..cx]);
                },
            ),
        Some(_) => {
            let (b0, b1) = bc.split_at_mut(cl.n() / 2);
            b0.par_chunks_mut(cx / 2)
                .zip(b1.par_chunks_mut(cx / 2))
                .with_min_len(mr)
                .enumerate()
                .for_each_init(
                    || vec![T::ZERO; 3 * cx],
                    |buf, (row, (o0, o1))| {
                        coarse_row(row, buf);
                        // colour of ii = 0 is (jj + kk) % 2
                        let (even, odd) = by_first_colour(row, cy, o0, o1);
                        for (m, (e, o)) in even.iter_mut().zip(odd.iter_mut()).enumerate() {
                            *e = buf[2 * m];
                            *o = buf[2 * m + 1];
                        }
                    },
                )
        }
    }
}

/// `x += P xc`: each fine cell of `lv` gets the value of its aggregate's coarse cell of `cl`
/// (aggregates of `f` cells), `x` and `xc` in their levels' orders.
pub(super) fn prolong<T: Real>(lv: &Level<T>, x: &mut [T], cl: &Level<T>, f: [usize; 3], xc: &[T]) {
    lv.assert_len(&[x]);
    cl.assert_len(&[xc]);
    let [cx, cy, _] = cl.counts;
    let [nx, ny, _] = lv.counts;
    let mr = lv.min_rows();
    let Some(_) = &lv.split else {
        assert!(
            cl.split.is_none(),
            "a natural level's coarser level is natural"
        );
        x.par_chunks_mut(nx)
            .with_min_len(mr)
            .enumerate()
            .for_each(|(row, xr)| {
                let (j, k) = (row % ny, row / ny);
                let base = cx * (j / f[1] + cy * (k / f[2]));
                if f[0] == 2 {
                    for (i, v) in xr.iter_mut().enumerate() {
                        *v += xc[(i >> 1) + base];
                    }
                } else {
                    for (i, v) in xr.iter_mut().enumerate() {
                        *v += xc[i / f[0] + base];
                    }
                }
            });
        return;
    };
    assert!(
        f[0] == 2 && cx == nx / 2,
        "a split level is coarsened by 2 along x"
    );
    // split cell m of either colour is i = 2 m or 2 m + 1: coarse cell ii = m
    let h = nx / 2;
    let (x0, x1) = x.split_at_mut(lv.n() / 2);
    x0.par_chunks_mut(h)
        .zip(x1.par_chunks_mut(h))
        .with_min_len(mr)
        .enumerate()
        .for_each_init(
            || vec![T::ZERO; cx],
            |cb, (row, (r0, r1))| {
                let (j, k) = (row % ny, row / ny);
                let (jj, kk) = (j / f[1], k / f[2]);
                let base = cx * (jj + cy * kk);
                match &cl.split {
                    None => cb.copy_from_slice(&xc[base..base + cx]),
                    Some(_) => {
                        for (ii, v) in cb.iter_mut().enumerate() {
                            *v = xc[split_index(cl.n(), base + ii, ii, jj, kk)];
                        }
                    }
                }
                for (v, c) in r0.iter_mut().zip(cb.iter()) {
                    *v += *c;
                }
                for (v, c) in r1.iter_mut().zip(cb.iter()) {
                    *v += *c;
                }
            },
        );
}
