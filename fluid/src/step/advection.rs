//! Stage "advection": the advective rate of each velocity component in the non-conservative
//! flux form, `-(1/(kappa V eps_c)) sum_f F_f (u_f - u_c)`, with the face fluxes of the previous
//! step and the face value `u_f` from the scheme ([`crate::solver::Advection`]): upwind, or
//! upwind plus the limited MUSCL increment where the three-cell stencil holds whole fluid cells.
//!
//! Fast path: interior cells whose two-cell stencil lies inside the grid (no wrap, no domain
//! side); the same face terms as the general path, in the same order, with the neighbour and
//! face indices from strides and unchecked reads.

use super::Path;
use crate::solver::{par_rows3, Advection, FaceBc, Limiter, Solver};
use crate::workspace::Field3;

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
        let [o0, o1, o2] = out;
        let rows = [o0.as_mut_slice(), o1.as_mut_slice(), o2.as_mut_slice()];
        par_rows3(g.counts, rows, |row, j, k, [o0, o1, o2]| {
            for i in 0..nx {
                let c = i + nx * row;
                let kap = g.kappa[c];
                if kap == 0.0 {
                    (o0[i], o1[i], o2[i]) = (0.0, 0.0, 0.0);
                    continue;
                }
                let ijk = [i, j, k];
                let ec = eps_new[c];
                let uc = [u[0][c], u[1][c], u[2][c]];
                let interior = path == Path::Fast
                    && i >= 2
                    && i + 2 < nx
                    && j >= 2
                    && j + 2 < ny
                    && k >= 2
                    && k + 2 < nz;
                let mut adv = if interior {
                    // SAFETY: 2 <= i, j, k and i + 2 < nx etc. (`interior`); the lengths of
                    // u, eps, kappa, apertures and face velocities are asserted above.
                    unsafe { self.advection_interior(u, c, ijk, uc) }
                } else {
                    self.advection_general(u, c, ijk, ec, uc)
                };
                let q = self.wall_in_slot[c];
                if q != u32::MAX {
                    let w = &self.boundaries.wall_inflows[q as usize];
                    for m in 0..3 {
                        adv[m] += -w.flow * (w.velocity[m] - uc[m]);
                    }
                }
                let s = -1.0 / (ec * kap * vol);
                o0[i] = s * adv[0];
                o1[i] = s * adv[1];
                o2[i] = s * adv[2];
            }
        });
    }

    /// Fast path of [`Solver::advection_rate`]: the face sum `sum_f F_f (u_f - u_c)` of the
    /// fluid cell `c` = `ijk` (m^4/s^2 per component).
    ///
    /// # Safety
    /// `2 <= i, j, k` and `i + 2 < nx` etc. (the two-cell stencil inside the grid), the cell
    /// vectors `u`, eps and kappa of the grid's cell count, the apertures and face velocities
    /// of their axis's face count: then the cells `c +- st`, `c +- 2 st` and the faces read lie
    /// in range.
    #[inline(always)]
    unsafe fn advection_interior(
        &self,
        u: &Field3,
        c: usize,
        ijk: [usize; 3],
        uc: [f64; 3],
    ) -> [f64; 3] {
        let g = &self.geom;
        let [nx, ny, _] = g.counts;
        let [i, j, k] = ijk;
        let area = g.dx * g.dx;
        let (eps_old, uf) = (&self.state.eps, &self.state.uf);
        let lim = self.limiter();
        let st = [1, nx, nx * ny];
        let fl = [i + (nx + 1) * (j + ny * k), i + nx * (j + (ny + 1) * k), c];
        let fh = [fl[0] + 1, fl[1] + nx, fl[2] + nx * ny];
        let tvd_c = lim.is_some() && g.kappa[c] == 1.0;
        let uq = |m: usize, q: usize| unsafe { *u[m].get_unchecked(q) };
        let fullq = |q: usize| unsafe { *g.kappa.get_unchecked(q) } == 1.0;
        let mut adv = [0.0; 3];
        for a in 0..3 {
            for side in 0..2 {
                let f = if side == 1 { fh[a] } else { fl[a] };
                let ap = unsafe { *g.aperture[a].get_unchecked(f) };
                if ap == 0.0 {
                    continue;
                }
                let (sign, nb) = if side == 1 {
                    (1.0, c + st[a])
                } else {
                    (-1.0, c - st[a])
                };
                let ef = 0.5 * unsafe { eps_old.get_unchecked(c) + eps_old.get_unchecked(nb) };
                let fout = sign * ef * ap * area * unsafe { uf[a].get_unchecked(f) };
                let far = if tvd_c && fullq(nb) {
                    if fout > 0.0 {
                        // behind c, away from the face
                        Some(if side == 1 { c - st[a] } else { c + st[a] })
                    } else if fout < 0.0 {
                        // behind nb, away from the face
                        Some(if side == 1 { nb + st[a] } else { nb - st[a] })
                    } else {
                        None
                    }
                } else {
                    None
                }
                .filter(|&m| fullq(m));
                face_advection(lim, fout, far, uq, &uc, nb, &mut adv);
            }
        }
        adv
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
