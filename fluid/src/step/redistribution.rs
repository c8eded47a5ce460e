//! Stage "redistribution": flux redistribution of the advective rate in the small cut cells
//! (Chern & Colella 1987; Pember et al. 1995; see [`crate::solver`]) and, with the TVD scheme,
//! Heun's mean of the two redistributed rates.

use crate::solver::Solver;
use crate::workspace::{Field3, RedistUpdate};
use rayon::prelude::*;

impl Solver {
    /// Flux redistribution of the three rate components `r` (see the module documentation):
    /// the same arithmetic per component as one pass per component, with the 3x3x3
    /// neighbourhood of each cut cell visited once for all three.
    /// `updates` is work storage.
    pub(crate) fn redistribute(&self, r: &mut Field3, updates: &mut Vec<RedistUpdate>) {
        let g = &self.geom;
        let [nx, ny, nz] = g.counts;
        if self.small.is_empty() {
            return;
        }
        // The in-grid neighbourhood of cell c: linear indices in increasing order.
        let hood = |c: usize, f: &mut dyn FnMut(usize)| {
            let (i, j, k) = (c % nx, (c / nx) % ny, c / (nx * ny));
            for kk in k.saturating_sub(1)..(k + 2).min(nz) {
                for jj in j.saturating_sub(1)..(j + 2).min(ny) {
                    for ii in i.saturating_sub(1)..(i + 2).min(nx) {
                        f(ii + nx * (jj + ny * kk));
                    }
                }
            }
        };
        // D_nc from the rates before any redistribution (r is only changed in the second pass).
        let rr: &[Vec<f64>; 3] = r;
        self.small
            .par_iter()
            .with_min_len(256)
            .map(|&c| {
                let (mut s, mut wsum, mut wnb) = ([0.0; 3], 0.0, 0.0);
                hood(c, &mut |m| {
                    let km = g.kappa[m];
                    if km == 0.0 {
                        return;
                    }
                    for q in 0..3 {
                        s[q] += km * rr[q][m];
                    }
                    wsum += km;
                    if m != c {
                        wnb += km;
                    }
                });
                let kap = g.kappa[c];
                let mut excess = [0.0; 3];
                for q in 0..3 {
                    let dnc = s[q] / wsum;
                    excess[q] = kap * (1.0 - kap) * (rr[q][c] - dnc);
                }
                (c, excess, wnb)
            })
            .collect_into_vec(updates);
        // apply: own cell keeps kappa D + (1 - kappa) D_nc; neighbours receive excess / wnb
        let [r0, r1, r2] = r;
        for &(c, excess, wnb) in updates.iter() {
            let kap = g.kappa[c];
            let rs: [&mut Vec<f64>; 3] = [&mut *r0, &mut *r1, &mut *r2];
            for (q, rq) in rs.into_iter().enumerate() {
                rq[c] -= excess[q] / kap;
                if wnb == 0.0 {
                    rq[c] += excess[q] / kap;
                }
            }
            if wnb == 0.0 {
                continue;
            }
            hood(c, &mut |m| {
                if m == c || g.kappa[m] == 0.0 {
                    return;
                }
                r0[m] += excess[0] / wnb;
                r1[m] += excess[1] / wnb;
                r2[m] += excess[2] / wnb;
            });
        }
    }
}

/// Heun's method on the advective rate: `second = (first + second) / 2`, per component.
pub(crate) fn heun_mean(first: &Field3, second: &mut Field3) {
    for (r2, r1) in second.iter_mut().zip(first.iter()) {
        r2.par_iter_mut()
            .zip(r1.par_iter())
            .for_each(|(b, a)| *b = 0.5 * (*a + *b));
    }
}
