//! Stage "viscous": the wall and boundary conditions of the momentum equation and the viscous
//! rates. Per fluid cell and component: the point-implicit coefficient `lambda` (1/s) of the
//! wall friction (embedded walls at the distance from the cut cell's centroid, domain walls at
//! dx/2), of the Dirichlet inflow values and, in cut cells with the explicit viscous term, of
//! the viscous diagonal; and the explicit rate `lambda u_wall + nu vis / eps` (m/s^2) with `vis`
//! the viscous face fluxes `eps_f a_f A du/dn`. Where the viscous term is implicit
//! ([`crate::viscous`]) the compact part of the fluxes goes to the solve (its operator is
//! built here too) and only the cut cells' transverse-offset corrections stay explicit.
//!
//! Fast path: interior cells away from the walls (not in the near-wall band, not on the domain
//! sides) have no centroid offsets and no boundary faces; their face terms are the general
//! path's with the neighbour and face indices from strides.

use super::Path;
use crate::solver::{FaceBc, ParticleFields, Solver};
use crate::workspace::{fit, Field3};
use rayon::prelude::*;

/// One fluid cell's sums over its faces and walls.
#[derive(Default)]
struct CellTerms {
    /// Viscous face fluxes per component (m^4/s^2 / (m^2/s) = m^3 (m/s) / s per unit nu).
    vis: [f64; 3],
    /// Implicit wall and inflow coefficients per component (m^3/s).
    la: [f64; 3],
    /// The same times the wall or inflow velocity (m^4/s^2).
    lu: [f64; 3],
    /// Sum of the viscous face coefficients (m), for the point-implicit diagonal.
    vdiag: f64,
    /// The compact part of `vis` (the implicit mode's operator): without the cut cells'
    /// transverse-offset corrections (implicit mode, general path).
    compact: [f64; 3],
    /// Whether the fast path computed the face terms (no offset corrections).
    plain: bool,
}

/// The fluid cell a kernel works on.
struct CellAt {
    /// Linear index.
    c: usize,
    /// Grid position.
    ijk: [usize; 3],
    /// Its eps (end of step).
    ec: f64,
    /// Its velocity `u^n` (m/s).
    uc: [f64; 3],
}

/// Inputs of the stage shared by all cells.
struct Inputs<'a> {
    eps_new: &'a [f64],
    implicit: bool,
    band_grad: &'a [[[f64; 3]; 3]],
}

impl Inputs<'_> {
    /// eps of cell `c` for the face means (1 in covered cells).
    #[inline]
    fn eps_c(&self, s: &Solver, c: usize) -> f64 {
        if s.geom.kappa[c] > 0.0 {
            self.eps_new[c]
        } else {
            1.0
        }
    }
}

impl Solver {
    /// Writes the stage's coefficients `lam` (1/s) and explicit rates `lamu` (m/s^2) per
    /// component for every cell (0 in covered cells), from the state's velocity, with
    /// `band_grad` the near-wall band's velocity gradients; `path` as in [`Path`].
    pub(crate) fn viscous_terms(
        &self,
        eps_new: &[f64],
        implicit: bool,
        band_grad: &[[[f64; 3]; 3]],
        lam: &mut Field3,
        lamu: &mut Field3,
        path: Path,
    ) {
        let g = &self.geom;
        let [nx, ny, nz] = g.counts;
        let vol = g.dx * g.dx * g.dx;
        let nu = self.params.viscosity / self.params.density;
        let inp = Inputs {
            eps_new,
            implicit,
            band_grad,
        };
        let st = &self.state;
        let [l0, l1, l2] = lam;
        let [m0, m1, m2] = lamu;
        l0.par_chunks_mut(nx)
            .zip(l1.par_chunks_mut(nx))
            .zip(l2.par_chunks_mut(nx))
            .zip(m0.par_chunks_mut(nx))
            .zip(m1.par_chunks_mut(nx))
            .zip(m2.par_chunks_mut(nx))
            .enumerate()
            .for_each(|(row, (((((l0, l1), l2), m0), m1), m2))| {
                let (j, k) = (row % ny, row / ny);
                for i in 0..nx {
                    let c = i + nx * row;
                    let kap = g.kappa[c];
                    if kap == 0.0 {
                        for l in [&mut *l0, &mut *l1, &mut *l2, &mut *m0, &mut *m1, &mut *m2] {
                            l[i] = 0.0;
                        }
                        continue;
                    }
                    let ec = inp.eps_c(self, c);
                    let uc = [st.u[0][c], st.u[1][c], st.u[2][c]];
                    let interior = path == Path::Fast
                        && i > 0
                        && i + 1 < nx
                        && j > 0
                        && j + 1 < ny
                        && k > 0
                        && k + 1 < nz
                        && self.band_slot[c] == u32::MAX;
                    let at = CellAt {
                        c,
                        ijk: [i, j, k],
                        ec,
                        uc,
                    };
                    let mut t = if interior {
                        self.viscous_interior(&inp, &at)
                    } else {
                        self.viscous_general(&inp, &at)
                    };
                    self.wall_terms(c, &mut t);
                    let kv = kap * vol;
                    let out = [
                        (&mut *l0, &mut *m0),
                        (&mut *l1, &mut *m1),
                        (&mut *l2, &mut *m2),
                    ];
                    // Cut cells: the cell's own share of the viscous fluxes is taken implicitly
                    // (point-implicit diagonal; the steady discretisation is unchanged), so small
                    // cells need no viscous step limit.
                    // Implicit mode: the compact part goes to the solve, the corrections stay
                    // explicit.
                    let vd = if kap < 1.0 && !implicit {
                        nu * t.vdiag / ec
                    } else {
                        0.0
                    };
                    for (m, (l, mu)) in out.into_iter().enumerate() {
                        // what stays explicit: everything, or (implicit) the offset corrections,
                        // none away from cut cells
                        let explicit = match (implicit, t.plain) {
                            (false, _) => t.vis[m],
                            (true, true) => 0.0,
                            (true, false) => t.vis[m] - t.compact[m],
                        };
                        l[i] = (t.la[m] + vd) / kv;
                        mu[i] = (t.lu[m] + nu * explicit / ec + vd * uc[m]) / kv;
                    }
                }
            });
    }

    /// Fast path of [`Solver::viscous_terms`]: an interior cell away from the walls, no cut
    /// cell on either side of any face, so no centroid offsets and no boundary faces; the same
    /// terms as the general path.
    #[inline(always)]
    fn viscous_interior(&self, inp: &Inputs<'_>, at: &CellAt) -> CellTerms {
        let (c, ijk, ec, uc) = (at.c, at.ijk, at.ec, at.uc);
        let g = &self.geom;
        let [nx, ny, _] = g.counts;
        let [i, j, k] = ijk;
        let dx = g.dx;
        let area = dx * dx;
        let st = &self.state;
        let mut t = CellTerms {
            plain: true,
            ..CellTerms::default()
        };
        let strides = [1, nx, nx * ny];
        let fl = [i + (nx + 1) * (j + ny * k), i + nx * (j + (ny + 1) * k), c];
        for a in 0..3 {
            for side in 0..2 {
                let (f, nb) = if side == 1 {
                    (fl[a] + strides[a], c + strides[a])
                } else {
                    (fl[a], c - strides[a])
                };
                let ap = g.aperture[a][f];
                if ap == 0.0 {
                    continue;
                }
                let efn = 0.5 * (ec + inp.eps_c(self, nb));
                for m in 0..3 {
                    let du = st.u[m][nb] - uc[m];
                    t.vis[m] += efn * ap * area * (du / dx);
                }
                t.vdiag += efn * ap * area / dx;
            }
        }
        t
    }

    /// General path of [`Solver::viscous_terms`]: any fluid cell; viscous fluxes between the
    /// value points (centroids of cut cells), domain walls and inflows as implicit terms.
    fn viscous_general(&self, inp: &Inputs<'_>, at: &CellAt) -> CellTerms {
        let (ijk, ec) = (at.ijk, at.ec);
        let g = &self.geom;
        let dx = g.dx;
        let area = dx * dx;
        let nu = self.params.viscosity / self.params.density;
        let mut t = CellTerms::default();
        self.for_open_faces(ijk, |a, side, _, ap, sign, nb| match nb {
            Some(nb) => self.viscous_face(inp, &mut t, at, nb, a, sign, ap),
            None => match self.bc(a, side, ijk) {
                FaceBc::Wall => {
                    for m in 0..3 {
                        if m != a {
                            t.la[m] += nu * ap * area / (0.5 * dx);
                        }
                    }
                }
                FaceBc::Inflow(us) => {
                    let ub = -sign * us / ec;
                    for m in 0..3 {
                        let uw = if m == a { ub } else { 0.0 };
                        let l = nu * ap * area / (0.5 * dx);
                        t.la[m] += l;
                        t.lu[m] += l * uw;
                    }
                }
                FaceBc::Slip | FaceBc::Outlet | FaceBc::Periodic => {}
            },
        });
        t
    }

    /// The viscous flux through the face of `c` towards its neighbour `nb` along axis `a`
    /// (outward `sign`, aperture `ap`) into `t`: the difference between the value points along
    /// the axis, corrected for the transverse offset with the mean band gradient.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn viscous_face(
        &self,
        inp: &Inputs<'_>,
        t: &mut CellTerms,
        at: &CellAt,
        nb: usize,
        a: usize,
        sign: f64,
        ap: f64,
    ) {
        let (c, ec, uc) = (at.c, at.ec, at.uc);
        let dx = self.geom.dx;
        let area = dx * dx;
        let offset = |c: usize| self.value_offset(c);
        let efn = 0.5 * (ec + inp.eps_c(self, nb));
        let (oc, on) = (offset(c), offset(nb));
        let shifted = oc != [0.0; 3] || on != [0.0; 3];
        let mut delta = [on[0] - oc[0], on[1] - oc[1], on[2] - oc[2]];
        delta[a] += sign * dx;
        delta[a] = sign * delta[a].abs().max(0.5 * dx);
        for m in 0..3 {
            let du = self.state.u[m][nb] - uc[m];
            let dn = if shifted {
                let gc = &inp.band_grad[self.band_slot[c] as usize][m];
                let gn = &inp.band_grad[self.band_slot[nb] as usize][m];
                let mut corr = 0.0;
                for b in 0..3 {
                    if b != a {
                        corr += delta[b] * 0.5 * (gc[b] + gn[b]);
                    }
                }
                sign * (du - corr) / delta[a]
            } else {
                du / dx
            };
            t.vis[m] += efn * ap * area * dn;
            if inp.implicit {
                t.compact[m] += efn * ap * area * du / delta[a].abs();
            }
        }
        t.vdiag += efn * ap * area / delta[a].abs();
    }

    /// The embedded wall of a cut cell: friction at the centroid's wall distance, towards the
    /// wall inflow's velocity where the cell has one.
    #[inline(always)]
    fn wall_terms(&self, c: usize, t: &mut CellTerms) {
        let g = &self.geom;
        let slot = g.cut_slot[c];
        if slot == u32::MAX {
            return;
        }
        let nu = self.params.viscosity / self.params.density;
        let cc = &g.cut[slot as usize];
        let l = nu * cc.wall_area / cc.wall_distance;
        let q = self.wall_in_slot[c];
        let uw = if q != u32::MAX {
            self.boundaries.wall_inflows[q as usize].velocity
        } else {
            [0.0; 3]
        };
        for m in 0..3 {
            t.la[m] += l;
            t.lu[m] += l * uw[m];
        }
    }

    /// The implicit viscous operator of a step of `dt` (s) (see [`crate::viscous`]): the face
    /// weights `W_f = dt nu eps_f a_f A / |delta|` (m^3) into `weights` and, per component, the
    /// diagonal `eps_c kappa_c V a_c + sum_f W_f` into `diag` (1 in covered cells), with
    /// `a_c = 1 + dt beta / (eps rho) + dt lam_c` the predictor's diagonal without viscosity.
    pub(crate) fn implicit_viscous_operator(
        &self,
        dt: f64,
        pf: &ParticleFields<'_>,
        lam: &Field3,
        weights: &mut Field3,
        diag: &mut Field3,
    ) {
        let g = &self.geom;
        let [nx, ny, _] = g.counts;
        let dx = g.dx;
        let (area, vol) = (dx * dx, dx * dx * dx);
        let rho = self.params.density;
        let nu = self.params.viscosity / rho;
        let eps = pf.eps_g;
        let eps_c = |c: usize| if g.kappa[c] > 0.0 { eps[c] } else { 1.0 };
        let offset = |c: usize, a: usize| self.value_offset(c)[a];
        for a in 0..3 {
            let mut fc = g.counts;
            fc[a] += 1;
            let (fx, fy) = (fc[0], fc[1]);
            fit(&mut weights[a], fc.iter().product());
            let n_a = g.counts[a];
            let periodic = self.periodic[a];
            let degenerate = self.is_degenerate_periodic(a);
            weights[a]
                .par_chunks_mut(fx)
                .enumerate()
                .for_each(|(r, wr)| {
                    let (q1, q2) = (r % fy, r / fy);
                    for (i, w) in wr.iter_mut().enumerate() {
                        *w = 0.0;
                        let q = [i, q1, q2];
                        let f = fx * r + i;
                        let ap = g.aperture[a][f];
                        if ap == 0.0 || degenerate || (!periodic && (q[a] == 0 || q[a] == n_a)) {
                            continue;
                        }
                        // the cells on either side (a periodic axis' end faces join n-1 and 0)
                        let (mut l, mut h) = (q, q);
                        l[a] = if q[a] == 0 { n_a - 1 } else { q[a] - 1 };
                        if q[a] == n_a {
                            h[a] = 0;
                        }
                        let (cl, ch) = (
                            l[0] + nx * (l[1] + ny * l[2]),
                            h[0] + nx * (h[1] + ny * h[2]),
                        );
                        if g.kappa[cl] == 0.0 || g.kappa[ch] == 0.0 {
                            continue;
                        }
                        let efn = 0.5 * (eps_c(cl) + eps_c(ch));
                        let delta = (dx + offset(ch, a) - offset(cl, a)).abs().max(0.5 * dx);
                        *w = dt * nu * efn * ap * area / delta;
                    }
                });
        }
        let strides = [1, nx, nx * ny];
        let weights = &*weights;
        for m in 0..3 {
            fit(&mut diag[m], g.n_cells());
            let l = &lam[m];
            diag[m].par_iter_mut().enumerate().for_each(|(c, d)| {
                if g.kappa[c] == 0.0 {
                    *d = 1.0;
                    return;
                }
                let (i, row) = (c % nx, c / nx);
                let fl = [
                    i + (nx + 1) * row,
                    i + nx * (row % ny + (ny + 1) * (row / ny)),
                    c,
                ];
                let e = eps[c];
                let a_c = 1.0 + dt * pf.beta[c] / (e * rho) + dt * l[c];
                let mut s = e * g.kappa[c] * vol * a_c;
                for a in 0..3 {
                    s += weights[a][fl[a]] + weights[a][fl[a] + strides[a]];
                }
                *d = s;
            });
        }
    }
}
