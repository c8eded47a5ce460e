//! The discrete continuity residual per cell, `sum_f eps_f a_f A U_f + kappa V d(eps)/dt - Q`:
//! the right-hand side of the projection (stage "pressure_setup", for the predicted face
//! velocities) and the residual after it (stage "diagnostics"). Fast path: interior cells (not
//! on a domain side), the same face terms as the general path from strides.

use super::Path;
use crate::geometry::face_index;
use crate::solver::Solver;
use crate::workspace::Field3;
use rayon::prelude::*;

impl Solver {
    /// Per cell: `sum_f eps_f a_f A U_f (outward) + kappa V (eps_new - eps_old)/dt - Q_wall`
    /// (m^3/s), the discrete continuity residual for face velocities `uf`, into `b` (0 in
    /// covered cells); `path` as in [`Path`].
    pub(crate) fn mass_balance(
        &self,
        uf: &Field3,
        eps_new: &[f64],
        eps_old: &[f64],
        dt: f64,
        b: &mut [f64],
        path: Path,
    ) {
        let g = &self.geom;
        let [nx, ny, nz] = g.counts;
        let area = g.dx * g.dx;
        let vol = area * g.dx;
        assert_eq!(b.len(), g.n_cells());
        b.par_chunks_mut(nx).enumerate().for_each(|(row, br)| {
            let (j, k) = (row % ny, row / ny);
            for (i, bv) in br.iter_mut().enumerate() {
                let c = i + nx * row;
                if g.kappa[c] == 0.0 {
                    *bv = 0.0;
                    continue;
                }
                let ijk = [i, j, k];
                let mut div = 0.0;
                let interior = i > 0 && i + 1 < nx && j > 0 && j + 1 < ny && k > 0 && k + 1 < nz;
                if path == Path::Fast && interior {
                    // interior cell: the same terms from strides
                    let st = [1, nx, nx * ny];
                    let fl = [i + (nx + 1) * row, i + nx * (j + (ny + 1) * k), c];
                    for a in 0..3 {
                        for side in 0..2 {
                            let (f, nb, sign) = if side == 1 {
                                (fl[a] + st[a], c + st[a], 1.0)
                            } else {
                                (fl[a], c - st[a], -1.0)
                            };
                            let ap = g.aperture[a][f];
                            if ap == 0.0 {
                                continue;
                            }
                            let ef = 0.5 * (eps_new[c] + eps_new[nb]);
                            div += sign * ef * ap * area * uf[a][f];
                        }
                    }
                } else {
                    for a in 0..3 {
                        if self.is_degenerate_periodic(a) {
                            continue;
                        }
                        for side in 0..2 {
                            let mut f = self.face_of(ijk, a, side);
                            if side == 1 && self.periodic[a] && ijk[a] + 1 == g.counts[a] {
                                let mut q = ijk;
                                q[a] = 0;
                                f = face_index(g.counts, a, q[0], q[1], q[2]);
                            }
                            let ap = g.aperture[a][f];
                            if ap == 0.0 {
                                continue;
                            }
                            let sign = if side == 1 { 1.0 } else { -1.0 };
                            let ef = match self.neighbour(ijk, a, side) {
                                Some(nb) => 0.5 * (eps_new[c] + eps_new[nb]),
                                None => eps_new[c],
                            };
                            div += sign * ef * ap * area * uf[a][f];
                        }
                    }
                }
                let q = self.wall_in_slot[c];
                let qin = if q != u32::MAX {
                    self.boundaries.wall_inflows[q as usize].flow
                } else {
                    0.0
                };
                *bv = div + g.kappa[c] * vol * (eps_new[c] - eps_old[c]) / dt - qin;
            }
        });
    }
}
