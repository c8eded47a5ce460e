//! Stage "advection": the advective rate of each velocity component in the non-conservative
//! flux form, `-(1/(kappa V eps_c)) sum_f F_f (u_f - u_c)`, with the face fluxes of the previous
//! step and the face value `u_f` from the scheme ([`crate::solver::Advection`]): upwind, or
//! upwind plus the limited MUSCL increment where the three-cell stencil holds whole fluid cells.
//!
//! Fast path: interior cells whose two-cell stencil lies inside the grid (no wrap, no domain
//! side), visited face by face: each face between two such cells (and each face on the edge of
//! that block) has its limited face value evaluated once, and its term goes to both cells. The
//! terms are the general path's, the same IEEE operations in the same order, and each cell adds
//! its six face terms in the general path's order (x low, x high, y low, ..., z high), so the
//! two paths agree bit for bit; neighbour and face indices come from strides, reads unchecked.
//! The grid is split into blocks of z planes, one task each; inside a block the terms of the
//! faces above a row (y) and above a plane (z) are kept for the next row and plane, so a face
//! is evaluated twice only on a block's lowest plane. The blocks do not change any value, so the
//! rate does not depend on the thread count.

use super::Path;
use crate::solver::{Advection, FaceBc, Limiter, Solver};
use crate::workspace::Field3;
use rayon::prelude::*;

impl Solver {
    /// Advective rate of each component of `u` (m/s^2), all cells (0 in covered cells):
    /// `-(1/(kappa V eps_c)) sum_f F_f (u_f - u_c)` with the outward face fluxes
    /// `F_f = eps_f a_f A U_f` of the current face field (`eps_f` from the state's eps, `eps_c`
    /// from `eps_new`), inflow faces and wall inflows at their boundary values. Face value
    /// `u_f`: the upwind cell's value (upwind), or that plus the limited increment
    /// `0.5 psi(r) (u_D - u_C)` (TVD) where the upwind cell C, the downwind cell D and the far-upwind
    /// cell U behind C along the face normal are all whole fluid cells (kappa = 1); a face whose
    /// stencil holds a cut or covered cell or reaches the domain side takes the upwind value.
    ///
    /// Written into `out` (cell-sized); `path` as in [`Path`].
    pub(crate) fn advection_rate(&self, u: &Field3, eps_new: &[f64], out: &mut Field3, path: Path) {
        let g = &self.geom;
        let [nx, ny, nz] = g.counts;
        let n = g.n_cells();
        let vol = g.dx * g.dx * g.dx;
        let eps_old = &self.state.eps;
        let uf = &self.state.uf;
        // the lengths the unchecked reads of the interior path rely on
        assert!(u.iter().all(|v| v.len() == n) && eps_old.len() == n && g.kappa.len() == n);
        for a in 0..3 {
            let mut fc = g.counts;
            fc[a] += 1;
            let nf: usize = fc.iter().product();
            assert!(g.aperture[a].len() == nf && uf[a].len() == nf);
        }
        assert!(out.iter().all(|v| v.len() == n));
        let fast = path == Path::Fast && nx > 4 && ny > 4 && nz > 4;
        let plane = nx * ny;
        // planes per task: a few tasks per thread; the split changes no value
        let bk = nz.div_ceil(3 * rayon::current_num_threads()).max(1);
        let [o0, o1, o2] = out;
        o0.par_chunks_mut(plane * bk)
            .zip(o1.par_chunks_mut(plane * bk))
            .zip(o2.par_chunks_mut(plane * bk))
            .enumerate()
            .for_each(|(b, ((o0, o1), o2))| {
                let k0 = b * bk;
                // terms of the high cells of the faces below the current row / plane
                let mut ylo = vec![[0.0; 3]; nx];
                let mut zlo = vec![[0.0; 3]; if fast { plane } else { 0 }];
                for k in k0..k0 + o0.len() / plane {
                    let kin = fast && k >= 2 && k + 2 < nz;
                    if kin && (k == k0 || k == 2) {
                        for j in 2..ny - 2 {
                            for i in 2..nx - 2 {
                                let c = i + nx * (j + ny * k);
                                // SAFETY: the face below the interior cell c: its lower cell's
                                // stencil (c - 2 plane, c + plane) lies in the grid, lengths
                                // asserted above.
                                zlo[i + nx * j] = unsafe { self.face_terms(u, 2, c, c - plane) }[1];
                            }
                        }
                    }
                    for j in 0..ny {
                        let jin = kin && j >= 2 && j + 2 < ny;
                        let fy = nx * (j + (ny + 1) * k);
                        if jin && j == 2 {
                            for (i, t) in ylo.iter_mut().enumerate().take(nx - 2).skip(2) {
                                let c = i + nx * (j + ny * k);
                                // SAFETY: as for the z faces above, along y
                                *t = unsafe { self.face_terms(u, 1, i + fy, c - nx) }[1];
                            }
                        }
                        let fx = (nx + 1) * (j + ny * k);
                        let base = nx * (j + ny * k);
                        let r = base - plane * k0;
                        let (o0, o1, o2) =
                            (&mut o0[r..r + nx], &mut o1[r..r + nx], &mut o2[r..r + nx]);
                        // SAFETY: as for the z faces above, along x
                        let mut xlo = if jin {
                            let t = unsafe { self.face_terms(u, 0, fx + 2, base + 1) };
                            t[1]
                        } else {
                            [0.0; 3]
                        };
                        for i in 0..nx {
                            let c = i + base;
                            let interior = jin && i >= 2 && i + 2 < nx;
                            let kap = g.kappa[c];
                            let uc = [u[0][c], u[1][c], u[2][c]];
                            let mut adv = if interior {
                                // SAFETY: c is interior (2 <= i, j, k and i + 2 < nx etc.):
                                // the stencils of its three high faces lie in the grid.
                                let [xl, xh] = unsafe { self.face_terms(u, 0, fx + i + 1, c) };
                                let [yl, yh] = unsafe { self.face_terms(u, 1, fy + i + nx, c) };
                                let [zl, zh] = unsafe { self.face_terms(u, 2, c + plane, c) };
                                let terms = [xlo, xl, ylo[i], yl, zlo[i + nx * j], zl];
                                (xlo, ylo[i], zlo[i + nx * j]) = (xh, yh, zh);
                                let mut adv = [0.0; 3];
                                for t in terms {
                                    for m in 0..3 {
                                        adv[m] += t[m];
                                    }
                                }
                                adv
                            } else if kap != 0.0 {
                                self.advection_general(u, c, [i, j, k], eps_new[c], uc)
                            } else {
                                [0.0; 3]
                            };
                            if kap == 0.0 {
                                (o0[i], o1[i], o2[i]) = (0.0, 0.0, 0.0);
                                continue;
                            }
                            let q = self.wall_in_slot[c];
                            if q != u32::MAX {
                                let w = &self.boundaries.wall_inflows[q as usize];
                                for m in 0..3 {
                                    adv[m] += -w.flow * (w.velocity[m] - uc[m]);
                                }
                            }
                            let s = -1.0 / (eps_new[c] * kap * vol);
                            o0[i] = s * adv[0];
                            o1[i] = s * adv[1];
                            o2[i] = s * adv[2];
                        }
                    }
                }
            });
    }

    /// Fast path of [`Solver::advection_rate`]: the terms `F (u_f - u_c)` (m^4/s^2 per
    /// component) of the face `f` along axis `a` between the cells `lo` and `hi = lo + st`
    /// (`st` the axis's stride), for `lo` (outward flux `F`) and for `hi` (outward flux `-F`),
    /// each as the general path computes it; 0 on a closed face. The limited increment, the
    /// same for both cells, is evaluated once.
    ///
    /// # Safety
    /// The cells `lo - st` and `hi + st` and the face `f` lie in range (the cell vectors `u`,
    /// eps and kappa of the grid's cell count, the apertures and face velocities of their
    /// axis's face count), `lo` and `hi` on the same grid line.
    #[inline(always)]
    unsafe fn face_terms(&self, u: &Field3, a: usize, f: usize, lo: usize) -> [[f64; 3]; 2] {
        let g = &self.geom;
        let st = [1, g.counts[0], g.counts[0] * g.counts[1]][a];
        let hi = lo + st;
        let ap = unsafe { *g.aperture[a].get_unchecked(f) };
        if ap == 0.0 {
            // the general path skips the face: adding 0 to the sum, which starts at +0 and
            // so is never -0, leaves it unchanged
            return [[0.0; 3]; 2];
        }
        let area = g.dx * g.dx;
        let eps = &self.state.eps;
        let uq = |m: usize, q: usize| unsafe { *u[m].get_unchecked(q) };
        let fullq = |q: usize| unsafe { *g.kappa.get_unchecked(q) } == 1.0;
        let ef = 0.5 * unsafe { eps.get_unchecked(lo) + eps.get_unchecked(hi) };
        // lo's outward flux (sign +1, and 1 * ef = ef); hi's is its exact negative
        let fout = ef * ap * area * unsafe { self.state.uf[a].get_unchecked(f) };
        let lim = self.limiter();
        let far = if lim.is_some() && fullq(lo) && fullq(hi) {
            if fout > 0.0 {
                Some(lo - st)
            } else if fout < 0.0 {
                Some(hi + st)
            } else {
                None
            }
        } else {
            None
        }
        .filter(|&m| fullq(m));
        let mut t = [[0.0; 3]; 2];
        for m in 0..3 {
            let (ul, uh) = (uq(m, lo), uq(m, hi));
            // u_f - u_c of each cell, upwind part
            let (dl, dh) = (uh - ul, ul - uh);
            let mut d = [
                if fout < 0.0 { dl } else { 0.0 },
                if -fout < 0.0 { dh } else { 0.0 },
            ];
            if let (Some(l), Some(fu)) = (lim, far) {
                // the general path's increment for lo; for hi it passes `-dh` where lo passes
                // `dl` (and `dh` for `-dl`), the same numbers up to the sign of a zero
                // difference, which `limited` maps to 0 either way
                let inc = if fout > 0.0 {
                    limited(l, ul - uq(m, fu), dl)
                } else {
                    limited(l, uh - uq(m, fu), -dl)
                };
                d[0] += inc;
                d[1] += inc;
            }
            t[0][m] = fout * d[0];
            t[1][m] = -fout * d[1];
        }
        t
    }

    /// General path of [`Solver::advection_rate`]: the face sum of any fluid cell, periodic
    /// wrap and inflow faces included.
    fn advection_general(
        &self,
        u: &Field3,
        c: usize,
        ijk: [usize; 3],
        ec: f64,
        uc: [f64; 3],
    ) -> [f64; 3] {
        let g = &self.geom;
        let [nx, ny, _] = g.counts;
        let area = g.dx * g.dx;
        let (eps_old, uf) = (&self.state.eps, &self.state.uf);
        let lim = self.limiter();
        let full = |c: usize| g.kappa[c] == 1.0;
        let mut adv = [0.0; 3];
        self.for_open_faces(ijk, |a, side, f, ap, sign, nb| match nb {
            Some(nb) => {
                let ef = 0.5 * (eps_old[c] + eps_old[nb]);
                let fout = sign * ef * ap * area * uf[a][f];
                let far = match lim {
                    Some(_) if full(c) && full(nb) => {
                        if fout > 0.0 {
                            self.neighbour(ijk, a, 1 - side)
                        } else if fout < 0.0 {
                            let q = [nb % nx, (nb / nx) % ny, nb / (nx * ny)];
                            self.neighbour(q, a, side)
                        } else {
                            None
                        }
                    }
                    _ => None,
                }
                .filter(|&m| full(m));
                face_advection(lim, fout, far, |m, q| u[m][q], &uc, nb, &mut adv);
            }
            None => {
                if let FaceBc::Inflow(us) = self.bc(a, side, ijk) {
                    let ub = -sign * us / ec;
                    let fout = -us * ap * area;
                    for m in 0..3 {
                        let uw = if m == a { ub } else { 0.0 };
                        adv[m] += fout * (uw - uc[m]);
                    }
                }
            }
        });
        adv
    }

    /// The limiter of the TVD scheme, `None` for upwind.
    #[inline]
    fn limiter(&self) -> Option<Limiter> {
        match self.advection {
            Advection::Upwind => None,
            Advection::Tvd(l) => Some(l),
        }
    }
}

/// `0.5 psi(a/b) b`: the limited increment from the upwind cell's value to its face value, with
/// `a` the difference upwind of the cell (`u_C - u_U`) and `b` the downwind one (`u_D - u_C`);
/// 0 at extrema (`a b <= 0`).
#[inline]
fn limited(l: Limiter, a: f64, b: f64) -> f64 {
    if a * b <= 0.0 {
        return 0.0;
    }
    match l {
        Limiter::VanLeer => a * b / (a + b),
        Limiter::Minmod => 0.5 * if a.abs() < b.abs() { a } else { b },
        Limiter::Koren => {
            let (aa, bb) = (a.abs(), b.abs());
            0.5 * b.signum() * (2.0 * aa).min((aa + 2.0 * bb) / 3.0).min(2.0 * bb)
        }
    }
}

/// Adds the advective term of one face to `adv` (m^4/s^2 per component): `fout (u_f - u_c)`
/// with `fout` the outward face flux (m^3/s), `u_f` the upwind value plus, where `far` (the
/// cell behind the upwind cell) is given, the limited increment; `nb` is the neighbour across
/// the face.
#[inline(always)]
fn face_advection(
    lim: Option<Limiter>,
    fout: f64,
    far: Option<usize>,
    u: impl Fn(usize, usize) -> f64,
    uc: &[f64; 3],
    nb: usize,
    adv: &mut [f64; 3],
) {
    for m in 0..3 {
        let du = u(m, nb) - uc[m];
        // face value minus u_c
        let mut d = if fout < 0.0 { du } else { 0.0 };
        if let (Some(l), Some(fu)) = (lim, far) {
            d += if fout > 0.0 {
                limited(l, uc[m] - u(m, fu), du)
            } else {
                limited(l, u(m, nb) - u(m, fu), -du)
            };
        }
        adv[m] += fout * d;
    }
}
