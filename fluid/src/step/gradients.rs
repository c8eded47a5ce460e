//! Stage "gradients": the cell gradient of a cell field (aperture-weighted mean of the face
//! differences; the pressure gradient of the predictor and the correction's `grad phi`) and
//! the least-squares velocity gradients of the near-wall band (the viscous fluxes' transverse
//! corrections). The cell gradient has an interior fast path (faces from strides) with the same
//! terms in the same order as the general path.

use super::Path;
use crate::solver::{offset_cell, par_rows3, FaceBc, Solver};
use crate::workspace::Field3;
use rayon::prelude::*;

impl Solver {
    /// Cell gradient of `x` (component `axis`) at cell `c`: aperture-weighted mean of the
    /// face-normal differences over the faces that carry pressure (interior open faces and
    /// outlet faces with x = 0 there).
    pub(crate) fn cell_gradient(&self, x: &[f64], c: usize, ijk: [usize; 3], axis: usize) -> f64 {
        let dx = self.geom.dx;
        let (mut s, mut w) = (0.0, 0.0);
        for side in 0..2 {
            if self.is_degenerate_periodic(axis) {
                break;
            }
            let f = self.face_of(ijk, axis, side);
            let ap = self.geom.aperture[axis][f];
            if ap == 0.0 {
                continue;
            }
            let g = match self.neighbour(ijk, axis, side) {
                Some(nb) => {
                    if side == 1 {
                        (x[nb] - x[c]) / dx
                    } else {
                        (x[c] - x[nb]) / dx
                    }
                }
                None => match self.bc(axis, side, ijk) {
                    FaceBc::Outlet => {
                        if side == 1 {
                            -x[c] / (0.5 * dx)
                        } else {
                            x[c] / (0.5 * dx)
                        }
                    }
                    _ => continue,
                },
            };
            s += ap * g;
            w += ap;
        }
        if w > 0.0 {
            s / w
        } else {
            0.0
        }
    }

    /// Cell gradient of the pressure (Pa/m), component `axis`, all cells (0 in covered cells).
    /// `(i, j, k)`; `row_inside`: `0 < j < ny - 1` and `0 < k < nz - 1` and the fast path asked
    /// for, where the interior cells take the same face terms from strides.
    #[inline(always)]
    fn cell_gradient3(&self, x: &[f64], c: usize, ijk: [usize; 3], row_inside: bool) -> [f64; 3] {
        let g = &self.geom;
        let [nx, ny, _] = g.counts;
        let [i, j, k] = ijk;
        let dx = g.dx;
        let mut out = [0.0; 3];
        if row_inside && i > 0 && i + 1 < nx {
            let st = [1, nx, nx * ny];
            let fl = [i + (nx + 1) * (j + ny * k), i + nx * (j + (ny + 1) * k), c];
            for (a, o) in out.iter_mut().enumerate() {
                let f = fl[a];
                let (apl, aph) = (g.aperture[a][f], g.aperture[a][f + st[a]]);
                let (mut s, mut w) = (0.0, 0.0);
                if apl != 0.0 {
                    s += apl * ((x[c] - x[c - st[a]]) / dx);
                    w += apl;
                }
                if aph != 0.0 {
                    s += aph * ((x[c + st[a]] - x[c]) / dx);
                    w += aph;
                }
                *o = if w > 0.0 { s / w } else { 0.0 };
            }
        } else {
            for (a, o) in out.iter_mut().enumerate() {
                *o = self.cell_gradient(x, c, ijk, a);
            }
        }
        out
    }

    /// For each cell `c` (position `i` in its row), calls `sink(i, c, grad x, out)` with the
    /// three components of [`Solver::cell_gradient`] (`None` in covered cells) and the cell's
    /// entries of the three vectors `o`, the rows in parallel.
    pub(crate) fn for_gradient3(
        &self,
        x: &[f64],
        path: Path,
        o: [&mut [f64]; 3],
        sink: impl Fn(usize, usize, Option<[f64; 3]>, [&mut f64; 3]) + Sync,
    ) {
        let g = &self.geom;
        let [nx, ny, nz] = g.counts;
        par_rows3(g.counts, o, |row, j, k, [o0, o1, o2]| {
            let row_inside = path == Path::Fast && j > 0 && j + 1 < ny && k > 0 && k + 1 < nz;
            for i in 0..nx {
                let c = i + nx * row;
                let gr = if g.kappa[c] == 0.0 {
                    None
                } else {
                    Some(self.cell_gradient3(x, c, [i, j, k], row_inside))
                };
                sink(i, c, gr, [&mut o0[i], &mut o1[i], &mut o2[i]]);
            }
        });
    }

    /// The three components of [`Solver::cell_gradient`] of `x` in one pass over the grid
    /// (0 in covered cells).
    /// Written into `out` (each of `x`'s length).
    pub(crate) fn gradient3(&self, x: &[f64], out: &mut Field3, path: Path) {
        let [o0, o1, o2] = out;
        self.for_gradient3(x, path, [o0, o1, o2], |_, _, gr, o| {
            let gr = gr.unwrap_or([0.0; 3]);
            for (v, gv) in o.into_iter().zip(gr) {
                *v = gv;
            }
        });
    }

    /// Component `axis` of [`Solver::cell_gradient`] of `x`, all cells (0 in covered cells).
    pub(crate) fn gradient_of(&self, x: &[f64], axis: usize) -> Vec<f64> {
        let [nx, ny, _] = self.geom.counts;
        let mut g = vec![0.0; x.len()];
        g.par_chunks_mut(nx).enumerate().for_each(|(row, gr)| {
            let (j, k) = (row % ny, row / ny);
            for (i, v) in gr.iter_mut().enumerate() {
                let c = i + nx * row;
                if self.geom.kappa[c] > 0.0 {
                    *v = self.cell_gradient(x, c, [i, j, k], axis);
                }
            }
        });
        g
    }

    /// Least-squares gradient of each velocity component at cell `c` (1/s): fit of
    /// `u_m - u_c = grad u . (x_m - x_c)` over the active cells of the 3x3x3 neighbourhood (values at
    /// the cut cells' centroids) and, in a cut cell, the wall point with the wall velocity; weights
    /// 1/|x_m - x_c|^2. First-order accurate, which keeps the viscous face fluxes of the cut cells
    /// accurate to O(dx) and the solution to O(dx^2).
    pub(crate) fn ls_gradient(&self, c: usize) -> [[f64; 3]; 3] {
        let g = &self.geom;
        let [nx, ny, _] = g.counts;
        let ijk = [c % nx, (c / nx) % ny, c / (nx * ny)];
        let off = |m: usize| self.value_offset(m);
        let oc = off(c);
        let mut mm = [[0.0; 3]; 3];
        let mut rr = [[0.0; 3]; 3];
        let mut add = |d: [f64; 3], du: [f64; 3]| {
            let w = 1.0 / (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            for p in 0..3 {
                for q in 0..3 {
                    mm[p][q] += w * d[p] * d[q];
                }
                for comp in 0..3 {
                    rr[comp][p] += w * d[p] * du[comp];
                }
            }
        };
        let uc = [self.state.u[0][c], self.state.u[1][c], self.state.u[2][c]];
        for dk in -1i64..=1 {
            for dj in -1i64..=1 {
                for di in -1i64..=1 {
                    if di == 0 && dj == 0 && dk == 0 {
                        continue;
                    }
                    let dd = [di, dj, dk];
                    let Some(m) = offset_cell(g.counts, self.periodic, ijk, dd) else {
                        continue;
                    };
                    if g.kappa[m] == 0.0 || m == c {
                        continue;
                    }
                    let om = off(m);
                    let d = [
                        di as f64 * g.dx + om[0] - oc[0],
                        dj as f64 * g.dx + om[1] - oc[1],
                        dk as f64 * g.dx + om[2] - oc[2],
                    ];
                    add(
                        d,
                        [
                            self.state.u[0][m] - uc[0],
                            self.state.u[1][m] - uc[1],
                            self.state.u[2][m] - uc[2],
                        ],
                    );
                }
            }
        }
        let sl = g.cut_slot[c];
        if sl != u32::MAX {
            let cc = &g.cut[sl as usize];
            let q = self.wall_in_slot[c];
            let uw = if q != u32::MAX {
                self.boundaries.wall_inflows[q as usize].velocity
            } else {
                [0.0; 3]
            };
            // foot of the normal from the centroid on the wall plane
            let d = [
                -cc.normal[0] * cc.wall_distance,
                -cc.normal[1] * cc.wall_distance,
                -cc.normal[2] * cc.wall_distance,
            ];
            add(d, [uw[0] - uc[0], uw[1] - uc[1], uw[2] - uc[2]]);
        }
        let tr = mm[0][0] + mm[1][1] + mm[2][2];
        for (p, row) in mm.iter_mut().enumerate() {
            row[p] += 1e-12 * tr;
        }
        let mut out = [[0.0; 3]; 3];
        for comp in 0..3 {
            out[comp] = solve3(mm, rr[comp]);
        }
        out
    }
}

/// Solves the 3x3 system `m x = r` by Cramer's rule (m symmetric positive definite here).
fn solve3(m: [[f64; 3]; 3], r: [f64; 3]) -> [f64; 3] {
    let det = |a: [[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let d = det(m);
    if d == 0.0 {
        return [0.0; 3];
    }
    let mut x = [0.0; 3];
    for (col, xv) in x.iter_mut().enumerate() {
        let mut a = m;
        for row in 0..3 {
            a[row][col] = r[row];
        }
        *xv = det(a) / d;
    }
    x
}
