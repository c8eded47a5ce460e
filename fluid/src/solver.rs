//! The gas solver: volume-averaged incompressible Navier-Stokes (Model A, docs/design.md, "Gas")
//! on the cut-cell grid of [`crate::geometry`], advanced by a projection method.
//!
//! Equations (u interstitial gas velocity, p pressure in Pa including the hydrostatic part,
//! eps = eps_g, nu = mu/rho):
//!
//! `eps rho (du/dt + u.grad u) = -eps grad p + div(eps mu grad u) + eps rho g + beta (u_p - u)`,
//! `d(eps)/dt + div(eps u) = 0`.
//!
//! (The momentum equation is the conservative form of Model A with continuity subtracted; the
//! viscous stress keeps `div(eps mu grad u)` and drops the transpose part, whose divergence
//! vanishes where eps is uniform.) Unknowns: cell-centred velocity `u` (3 components), cell
//! pressure `p`, and the face-normal velocity `U_f` that carries the fluxes.
//!
//! One step `t -> t + dt` (eps^n -> eps^{n+1} given, beta, beta u_p given):
//! 1. Explicit rate `D` of each velocity component: advection in the non-conservative flux form
//!    `-(1/(kappa V eps)) sum_f F_f (u_f - u_c)` with the face fluxes `F_f = eps_f a_f A U_f` of
//!    the previous step (free-stream preserving for any eps; it equals the conservative form
//!    `div(F u)` minus `u` times the discrete continuity). Face value `u_f` ([`Advection`]):
//!    `upwind` takes the upwind cell's value; `tvd` (default) adds the limited MUSCL increment
//!    `0.5 psi(r) (u_D - u_C)`, `r = (u_C - u_U)/(u_D - u_C)` (C upwind, D downwind, U the cell
//!    behind C along the face normal; [`Limiter`], van Leer by default), second order on smooth
//!    data and without new extrema. Near embedded walls the reconstruction falls back to the
//!    upwind value on every face whose three-cell stencil holds a cut or covered cell or
//!    reaches a non-periodic domain side, so the cut-cell layer and its neighbours are first
//!    order there (the fluxes themselves always carry the face apertures). Viscous fluxes
//!    `nu eps_f a_f A (u_nb - u_c)/dx`; wall friction (embedded walls at the distance from
//!    the cut cell's centroid, domain walls at dx/2) and Dirichlet inflow values enter as a
//!    point-implicit relaxation `-lambda (u - u_wall)`.
//! 2. Small cut cells: `D` is stabilised by flux redistribution (Chern & Colella 1987,
//!    "A conservative front tracking method for hyperbolic conservation laws", LLNL UCRL-97200;
//!    Pember et al. 1995, J. Comput. Phys. 120:278; as in AMReX/MFIX-Exa's "FluxRedistribution",
//!    read as reference): a cut cell keeps `kappa D + (1 - kappa) D_nc` where `D_nc` is the
//!    volume-weighted mean of `D` over its 3x3x3 neighbourhood, and the remainder
//!    `kappa (1 - kappa)(D - D_nc)` (per cell volume) is given to the neighbours in proportion to
//!    their volume, so the kappa-weighted sum is unchanged. With the wall friction and drag
//!    implicit and the pressure solved implicitly, the step is limited only by the full-cell CFL.
//!    With `tvd` the advective rate is integrated by Heun's method (SSP-RK2, TVD under the same
//!    Courant limit as forward Euler): a first predictor (step 3 with the rate `A(u^n)`) gives
//!    `u^(1)`, and the step uses `(A(u^n) + A(u^(1)))/2`, each redistributed, with the face
//!    fluxes frozen at the previous step's (second order in time for the advection of a field
//!    by a given flux; the projection step itself stays first order in time). The first
//!    predictor includes the pressure gradient, gravity, drag and viscous terms so that a steady
//!    state of the scheme is that of its spatial operator.
//! 3. Predictor, drag implicit in u (protocol: source `beta (u_p - u^{n+1})`):
//!    `u* = [u^n + dt (D + g + beta u_p/(eps rho) + lambda u_w - grad p^n / rho)] / a`,
//!    `a = 1 + dt beta/(eps rho) + dt lambda`.
//! 4. Face velocity by momentum interpolation (Rhie-Chow): the mean of the neighbours'
//!    `u* + (dt/(rho a)) grad p^n` minus `d_f` times the face-normal gradient of `p^n`,
//!    `d_f = dt/(rho a)` averaged; boundary faces take their condition.
//! 5. Projection: `sum_f eps_f a_f A U_f^{n+1} + kappa V (eps^{n+1} - eps^n)/dt = Q_in` with
//!    `U_f^{n+1} = U_f* - d_f dphi/dn`, a symmetric positive system for the pressure increment
//!    `phi` (MGPCG, [`crate::poisson`]); then `p += phi`, `U_f` corrected, `u = u* - d grad phi`.
//!
//! Time step: `dt = cfl / (f sum_a max|u_a| / dx + 6 nu / dx^2)`, `f` = 1 (upwind) or 2 (tvd:
//! the limited increments can double the upwind coefficient, `psi/r <= 2`), the positivity
//! bound of the explicit advection + diffusion update, capped by the caller's largest step. With
//! the default `cfl` 0.5 the TVD scheme runs at Courant number <= 0.25, half the upwind step.
//!
//! Incompressible gas: the paper's MFIX-Exa runs are low-Mach (variable density); the jets at
//! ~200 m/s are Mach ~0.6, where the gas density in the jet core differs by up to ~15 % from
//! the ambient value. Here rho is constant; the jets carry the right volume flow, not the right
//! momentum density at the nozzle.

use crate::error::{out_of_range, FluidError, Result};
use crate::geometry::{face_index, Geometry};
use crate::poisson::{Poisson, SolveStats};
use crate::profile::{Lap, PhaseTimes};
use crate::viscous::{Operator, ViscousMode};
use crate::workspace::{fit, Field3, RedistUpdate, Workspace};
use rayon::prelude::*;

/// Kind of a domain side (or of one boundary face).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FaceBc {
    /// No-slip wall.
    Wall,
    /// Free-slip wall (no normal flow, no tangential stress).
    Slip,
    /// Velocity inlet with the given superficial velocity into the domain (m/s, >= 0), normal
    /// to the side; the interstitial face velocity is this divided by the adjacent eps_g.
    Inflow(f64),
    /// Pressure outlet, p = 0 Pa on the face, zero-gradient velocity.
    Outlet,
    /// Periodic (both sides of the axis must be periodic).
    Periodic,
}

/// A rectangular inflow window on a domain side, overriding the side's condition for the faces
/// whose centres lie inside it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InflowPatch {
    /// Axis normal to the side (0 x, 1 y, 2 z).
    pub axis: usize,
    /// Side: 0 the low side (origin), 1 the high side.
    pub side: usize,
    /// Lower corner of the window in the two tangential coordinates, in increasing axis order
    /// (x side: y, z; y side: x, z; z side: x, y) (m).
    pub lo: [f64; 2],
    /// Upper corner of the window (m).
    pub hi: [f64; 2],
    /// Superficial inflow velocity into the domain (m/s).
    pub velocity: f64,
}

/// Inflow through the embedded wall of one cut cell (the paper's `flow` jet model).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallInflow {
    /// Linear cell index.
    pub cell: usize,
    /// Volume flow into the cell (m^3/s).
    pub flow: f64,
    /// Gas velocity of the inflow (m/s), the wall value of the viscous term.
    pub velocity: [f64; 3],
}

/// Slope limiter of the [`Advection::Tvd`] scheme: `psi(r)` with `r` the ratio of the upwind
/// to the downwind difference at the upwind cell; all three lie in Sweby's second-order TVD
/// region (`0 <= psi <= 2`, `psi <= 2 r`, `psi(1) = 1`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Limiter {
    /// van Leer (1974): `psi = (r + |r|)/(1 + |r|)`, smooth.
    VanLeer,
    /// Koren (1993): `psi = max(0, min(2r, (2 + r)/3, 2))` in this `r` convention (Koren writes
    /// `(1 + 2r)/3` with the inverse ratio), i.e. the kappa = 1/3 face value
    /// `u_C + (u_C - u_U)/6 + (u_D - u_C)/3`, third order on smooth monotone data.
    Koren,
    /// minmod: `psi = max(0, min(r, 1))`, the most diffusive.
    Minmod,
}

/// Advection scheme of the explicit momentum rate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Advection {
    /// First-order upwind face values, forward Euler in time (Courant limit
    /// `sum_a |u_a| dt/dx <= cfl`).
    Upwind,
    /// Second-order MUSCL face values limited by the given limiter (TVD), upwinded on the face
    /// flux, with Heun's method (SSP-RK2) for the advective rate; Courant limit
    /// `sum_a |u_a| dt/dx <= cfl / 2` (the positivity bound of a limiter with `psi/r <= 2`).
    Tvd(Limiter),
}

impl Default for Advection {
    /// The second-order scheme with the van Leer limiter.
    fn default() -> Self {
        Advection::Tvd(Limiter::VanLeer)
    }
}

impl Advection {
    /// Factor on the advective speed in the time-step limit: 1 for upwind, 2 for TVD
    /// (`1 + max(psi/r)/2`).
    pub fn courant_factor(&self) -> f64 {
        match self {
            Advection::Upwind => 1.0,
            Advection::Tvd(_) => 2.0,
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

/// Gas properties and numerical parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FluidParams {
    /// Gas density (kg/m^3), > 0.
    pub density: f64,
    /// Dynamic viscosity (Pa s), > 0.
    pub viscosity: f64,
    /// Gravity (m/s^2).
    pub gravity: [f64; 3],
    /// CFL number of the explicit part, in (0, 1].
    pub cfl: f64,
    /// Largest time step (s), > 0.
    pub dt_max: f64,
    /// Relative residual tolerance of the pressure solve (dimensionless), in (0, 1e-2].
    pub pressure_tolerance: f64,
}

impl FluidParams {
    /// Air at room conditions (1.2 kg/m^3, 1.8e-5 Pa s), g = -9.81 m/s^2 along y, CFL 0.5,
    /// dt_max 1e-3 s, pressure tolerance 1e-9.
    pub fn air() -> Self {
        Self {
            density: 1.2,
            viscosity: 1.8e-5,
            gravity: [0.0, -9.81, 0.0],
            cfl: 0.5,
            dt_max: 1e-3,
            pressure_tolerance: 1e-9,
        }
    }

    fn check(&self) -> Result<()> {
        let pos = |f: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(out_of_range(f, v, "finite and > 0"))
            }
        };
        pos("density (kg/m^3)", self.density)?;
        pos("viscosity (Pa s)", self.viscosity)?;
        pos("dt_max (s)", self.dt_max)?;
        if !(self.cfl > 0.0 && self.cfl <= 1.0) {
            return Err(out_of_range("cfl", self.cfl, "(0, 1]"));
        }
        if !(self.pressure_tolerance > 0.0 && self.pressure_tolerance <= 1e-2) {
            return Err(out_of_range(
                "pressure_tolerance",
                self.pressure_tolerance,
                "(0, 1e-2]",
            ));
        }
        for (a, g) in self.gravity.iter().enumerate() {
            if !g.is_finite() {
                return Err(out_of_range(format!("gravity[{a}] (m/s^2)"), *g, "finite"));
            }
        }
        Ok(())
    }
}

/// Boundary conditions of the six domain sides plus windows and wall inflows.
#[derive(Debug, Clone, PartialEq)]
pub struct Boundaries {
    /// Condition of the low and high side of each axis: `sides[axis][side]`.
    pub sides: [[FaceBc; 2]; 3],
    /// Inflow windows on the sides.
    pub patches: Vec<InflowPatch>,
    /// Inflows through embedded walls.
    pub wall_inflows: Vec<WallInflow>,
}

/// Particle-phase fields for one step, per cell (protocol layout of [`coupling::DemFields`]).
#[derive(Debug, Clone, Copy)]
pub struct ParticleFields<'a> {
    /// Gas volume fraction at the end of the step (dimensionless, (0, 1]).
    pub eps_g: &'a [f64],
    /// Drag coefficient sum (kg/(m^3 s)), >= 0.
    pub beta: &'a [f64],
    /// beta * u_p per component (kg/(m^2 s^2)).
    pub beta_up: [&'a [f64]; 3],
}

/// The evolving gas state.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Time (s).
    pub t: f64,
    /// Completed steps.
    pub step: u64,
    /// Cell-centred interstitial gas velocity per component (m/s); 0 in covered cells.
    pub u: [Vec<f64>; 3],
    /// Cell pressure (Pa); 0 in covered cells.
    pub p: Vec<f64>,
    /// Face-normal interstitial velocity per axis (m/s), face-indexed.
    pub uf: [Vec<f64>; 3],
    /// Gas volume fraction of the last step (dimensionless).
    pub eps: Vec<f64>,
}

/// Per-step diagnostics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepStats {
    /// Step taken (s).
    pub dt: f64,
    /// Pressure solve statistics.
    pub pressure: SolveStats,
    /// Largest |continuity residual| per cell after the projection, relative to the largest
    /// face flux of the step (dimensionless).
    pub continuity_residual: f64,
}

/// The solver: geometry, boundary conditions, parameters and state.
#[derive(Debug, Clone)]
pub struct Solver {
    /// Cut-cell geometry (the coupling grid).
    pub geom: Geometry,
    /// Boundary conditions as given.
    pub boundaries: Boundaries,
    /// Gas properties and numerics.
    pub params: FluidParams,
    /// Current state.
    pub state: State,
    /// Advection scheme (default [`Advection::default`], the TVD scheme).
    pub advection: Advection,
    /// Treatment of the viscous term (default [`ViscousMode::Auto`]: implicit at low cell
    /// Reynolds number).
    pub viscous: ViscousMode,
    /// Condition of each boundary face: `face_bc[axis][side][u + n_t1 * v]` with `(u, v)` the
    /// tangential indices in increasing axis order.
    face_bc: [[Vec<FaceBc>; 2]; 3],
    /// Wall inflow per cell: index into `boundaries.wall_inflows` or u32::MAX.
    wall_in_slot: Vec<u32>,
    /// Cells that are cut (0 < kappa < 1), for the redistribution.
    small: Vec<usize>,
    /// Cells that are cut or touch a cut cell through a face: where the velocity gradient is
    /// reconstructed (least squares) for the viscous fluxes; `band_slot[c]` indexes it.
    band: Vec<usize>,
    band_slot: Vec<u32>,
    periodic: [bool; 3],
    /// Time per phase of [`Solver::step`] (s; wall clock, or CPU time where its `cpu_clock` is
    /// set), accumulated since the solver was built or the caller reset it, for profiling.
    pub phase_times: PhaseTimes,
    /// The pressure operator of the last step, reused while its face coefficients are unchanged
    /// (fixed dt, no drag change).
    poisson: Option<Poisson>,
    /// Work arrays of the step, kept between steps (not part of the state or checkpoints).
    work: Workspace,
}

#[inline]
fn tangential(a: usize) -> (usize, usize) {
    match a {
        0 => (1, 2),
        1 => (0, 2),
        _ => (0, 1),
    }
}

impl Solver {
    /// Builds a solver at rest (u = 0, p = 0, eps = 1) on `geom`.
    ///
    /// # Errors
    /// [`FluidError::OutOfRange`] for bad parameters, a periodic side paired with a non-periodic
    /// one, a negative inflow velocity, or a wall inflow on a covered cell.
    pub fn new(geom: Geometry, boundaries: Boundaries, params: FluidParams) -> Result<Self> {
        params.check()?;
        let counts = geom.counts;
        let mut periodic = [false; 3];
        for a in 0..3 {
            let p0 = boundaries.sides[a][0] == FaceBc::Periodic;
            let p1 = boundaries.sides[a][1] == FaceBc::Periodic;
            if p0 != p1 {
                return Err(out_of_range(
                    format!("boundary of axis {a}: periodic sides"),
                    (p0 as u8 + p1 as u8) as f64,
                    "0 or 2 (both sides periodic or neither)",
                ));
            }
            periodic[a] = p0;
            for s in 0..2 {
                if let FaceBc::Inflow(v) = boundaries.sides[a][s] {
                    if !(v.is_finite() && v >= 0.0) {
                        return Err(out_of_range(
                            format!("inflow velocity of side {a}/{s} (m/s)"),
                            v,
                            "finite and >= 0",
                        ));
                    }
                }
            }
        }
        let mut face_bc: [[Vec<FaceBc>; 2]; 3] = Default::default();
        for a in 0..3 {
            let (t1, t2) = tangential(a);
            for s in 0..2 {
                let mut v = vec![boundaries.sides[a][s]; counts[t1] * counts[t2]];
                for p in boundaries
                    .patches
                    .iter()
                    .filter(|p| p.axis == a && p.side == s)
                {
                    if !(p.velocity.is_finite() && p.velocity >= 0.0) {
                        return Err(out_of_range(
                            "inflow patch velocity (m/s)",
                            p.velocity,
                            "finite and >= 0",
                        ));
                    }
                    for jv in 0..counts[t2] {
                        for iu in 0..counts[t1] {
                            let cu = geom.origin[t1] + (iu as f64 + 0.5) * geom.dx;
                            let cv = geom.origin[t2] + (jv as f64 + 0.5) * geom.dx;
                            if cu > p.lo[0] && cu < p.hi[0] && cv > p.lo[1] && cv < p.hi[1] {
                                v[iu + counts[t1] * jv] = FaceBc::Inflow(p.velocity);
                            }
                        }
                    }
                }
                face_bc[a][s] = v;
            }
        }
        let n = geom.n_cells();
        let mut wall_in_slot = vec![u32::MAX; n];
        for (q, w) in boundaries.wall_inflows.iter().enumerate() {
            if w.cell >= n || geom.kappa[w.cell] == 0.0 || geom.cut_slot[w.cell] == u32::MAX {
                return Err(out_of_range(
                    "wall inflow cell",
                    w.cell as f64,
                    "a cut cell with a wall patch",
                ));
            }
            wall_in_slot[w.cell] = q as u32;
        }
        let mut band_slot = vec![u32::MAX; n];
        let mut band = vec![];
        {
            let [nx, ny, _] = counts;
            for c in 0..n {
                if geom.kappa[c] == 0.0 {
                    continue;
                }
                let ijk = [c % nx, (c / nx) % ny, c / (nx * ny)];
                let mut near = geom.cut_slot[c] != u32::MAX;
                for d in NEIGHBOURS6 {
                    if let Some(m) = offset_cell(counts, periodic, ijk, d) {
                        near |= geom.cut_slot[m] != u32::MAX;
                    }
                }
                if near {
                    band_slot[c] = band.len() as u32;
                    band.push(c);
                }
            }
        }
        let small = (0..n)
            .filter(|&c| geom.kappa[c] > 0.0 && geom.kappa[c] < 1.0)
            .collect();
        let nf = |a: usize| {
            let mut c = counts;
            c[a] += 1;
            c.iter().product::<usize>()
        };
        let state = State {
            t: 0.0,
            step: 0,
            u: [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            p: vec![0.0; n],
            uf: [vec![0.0; nf(0)], vec![0.0; nf(1)], vec![0.0; nf(2)]],
            eps: vec![1.0; n],
        };
        Ok(Self {
            geom,
            boundaries,
            params,
            state,
            advection: Advection::default(),
            viscous: ViscousMode::default(),
            face_bc,
            wall_in_slot,
            small,
            band,
            band_slot,
            periodic,
            phase_times: PhaseTimes::default(),
            poisson: None,
            work: Workspace::default(),
        })
    }

    /// Condition of the boundary face of `axis`, `side` at cell `(i, j, k)`.
    #[inline]
    /// Sets the velocity of every uniform-inflow face on side `side` (0 low, 1 high) of axis
    /// `axis` to `v` (m/s), for a time-dependent inflow (`[fluid.inlet_ramp]`). Inflow patches
    /// (jet windows) on that side are changed too; walls and outlets are left alone.
    ///
    /// # Errors
    /// [`FluidError::OutOfRange`] if `v` is not finite and >= 0.
    pub fn set_side_inflow(&mut self, axis: usize, side: usize, v: f64) -> Result<()> {
        if !(v.is_finite() && v >= 0.0) {
            return Err(out_of_range(
                format!("inflow velocity of side {axis}/{side} (m/s)"),
                v,
                "finite and >= 0",
            ));
        }
        if let FaceBc::Inflow(_) = self.boundaries.sides[axis][side] {
            self.boundaries.sides[axis][side] = FaceBc::Inflow(v);
        }
        for bc in self.face_bc[axis][side].iter_mut() {
            if let FaceBc::Inflow(_) = bc {
                *bc = FaceBc::Inflow(v);
            }
        }
        Ok(())
    }

    fn bc(&self, axis: usize, side: usize, ijk: [usize; 3]) -> FaceBc {
        let (t1, t2) = tangential(axis);
        self.face_bc[axis][side][ijk[t1] + self.geom.counts[t1] * ijk[t2]]
    }

    /// Cell index of the neighbour of `ijk` across its `side` face along `axis` (with periodic
    /// wrap), or `None` at a non-periodic domain side.
    #[inline]
    fn neighbour(&self, ijk: [usize; 3], axis: usize, side: usize) -> Option<usize> {
        let n = self.geom.counts;
        let mut q = ijk;
        if side == 0 {
            if q[axis] == 0 {
                if !self.periodic[axis] || n[axis] == 1 {
                    return None;
                }
                q[axis] = n[axis] - 1;
            } else {
                q[axis] -= 1;
            }
        } else if q[axis] + 1 == n[axis] {
            if !self.periodic[axis] || n[axis] == 1 {
                return None;
            }
            q[axis] = 0;
        } else {
            q[axis] += 1;
        }
        Some(q[0] + n[0] * (q[1] + n[1] * q[2]))
    }

    /// Face index of the `side` face of cell `ijk` along `axis`.
    #[inline]
    fn face_of(&self, ijk: [usize; 3], axis: usize, side: usize) -> usize {
        let mut q = ijk;
        q[axis] += side;
        face_index(self.geom.counts, axis, q[0], q[1], q[2])
    }

    /// Whether the `side` face of `ijk` along `axis` is a periodic boundary face with a single
    /// cell along the axis (no coupling).
    #[inline]
    fn is_degenerate_periodic(&self, axis: usize) -> bool {
        self.periodic[axis] && self.geom.counts[axis] == 1
    }

    /// Cell gradient of `x` (component `axis`) at cell `c`: aperture-weighted mean of the
    /// face-normal differences over the faces that carry pressure (interior open faces and
    /// outlet faces with x = 0 there).
    fn cell_gradient(&self, x: &[f64], c: usize, ijk: [usize; 3], axis: usize) -> f64 {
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
    pub fn pressure_gradient(&self, axis: usize) -> Vec<f64> {
        self.gradient_of(&self.state.p, axis)
    }

    /// The three components of [`Solver::cell_gradient`] of `x` at the fluid cell `c` =
    /// `(i, j, k)`; `row_inside`: `0 < j < ny - 1` and `0 < k < nz - 1`, where the interior
    /// cells take the same face terms from strides.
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
    fn for_gradient3(
        &self,
        x: &[f64],
        o: [&mut [f64]; 3],
        sink: impl Fn(usize, usize, Option<[f64; 3]>, [&mut f64; 3]) + Sync,
    ) {
        let g = &self.geom;
        let [nx, ny, nz] = g.counts;
        let [o0, o1, o2] = o;
        o0.par_chunks_mut(nx)
            .zip(o1.par_chunks_mut(nx))
            .zip(o2.par_chunks_mut(nx))
            .enumerate()
            .for_each(|(row, ((o0, o1), o2))| {
                let (j, k) = (row % ny, row / ny);
                let row_inside = j > 0 && j + 1 < ny && k > 0 && k + 1 < nz;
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
    fn gradient3(&self, x: &[f64], out: &mut Field3) {
        let [o0, o1, o2] = out;
        self.for_gradient3(x, [o0, o1, o2], |_, _, gr, o| {
            let gr = gr.unwrap_or([0.0; 3]);
            for (v, gv) in o.into_iter().zip(gr) {
                *v = gv;
            }
        });
    }

    fn gradient_of(&self, x: &[f64], axis: usize) -> Vec<f64> {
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

    /// The implicit viscous operator of a step of `dt` (s) (see [`crate::viscous`]): the face
    /// weights `W_f = dt nu eps_f a_f A / |delta|` (m^3) into `weights` and, per component, the
    /// diagonal `eps_c kappa_c V a_c + sum_f W_f` into `diag` (1 in covered cells), with
    /// `a_c = 1 + dt beta / (eps rho) + dt lam_c` the predictor's diagonal without viscosity.
    fn implicit_viscous_operator(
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
        let offset = |c: usize, a: usize| -> f64 {
            let sl = g.cut_slot[c];
            if sl == u32::MAX {
                0.0
            } else {
                g.cut[sl as usize].centroid[a]
            }
        };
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

    /// Stable time step for the current velocities (s): the positivity limit of the explicit
    /// advection plus diffusion, `cfl / (f max_c sum_a |u_a|_c / dx + 6 nu / dx^2)` with `f` the
    /// scheme's [`Advection::courant_factor`] and `|u_a|_c` the largest of the cell's velocity
    /// component and its two face velocities along axis `a`, each face's weighted by
    /// `eps_f / eps_c` as in the advective rate (the per-cell Courant number of the fluxes
    /// through its faces), the inflow velocities included, capped at `dt_max`. Where the step
    /// takes the viscous term implicitly ([`ViscousMode`]) the term `6 nu / dx^2` is left out.
    pub fn stable_dt(&self) -> f64 {
        let g = &self.geom;
        let counts = g.counts;
        let [nx, ny, _] = counts;
        let (u, uf, eps) = (&self.state.u, &self.state.uf, &self.state.eps);
        let cell_speed = (0..g.n_cells())
            .into_par_iter()
            .with_min_len(4096)
            .map(|c| {
                if g.kappa[c] == 0.0 {
                    return 0.0;
                }
                let (i, row) = (c % nx, c / nx);
                let ijk = [i, row % ny, row / ny];
                let fx = i + (nx + 1) * row;
                let fy = i + nx * (ijk[1] + (ny + 1) * ijk[2]);
                let faces = [(fx, 1), (fy, nx), (c, nx * ny)];
                let strides = [1, nx, nx * ny];
                // a face's flux enters the cell's rate as eps_f |u_f| / eps_c (Model A)
                let ratio = |a: usize, hi: bool| {
                    let inside = if hi {
                        ijk[a] + 1 < counts[a]
                    } else {
                        ijk[a] > 0
                    };
                    if !inside {
                        return 1.0;
                    }
                    let nb = if hi { c + strides[a] } else { c - strides[a] };
                    0.5 * (1.0 + eps[nb] / eps[c])
                };
                (0..3)
                    .map(|a| {
                        let (f, step) = faces[a];
                        u[a][c]
                            .abs()
                            .max(ratio(a, false) * uf[a][f].abs())
                            .max(ratio(a, true) * uf[a][f + step].abs())
                    })
                    .sum::<f64>()
            })
            .reduce(|| 0.0, f64::max);
        // inflows not yet in the face field (first step): the interstitial speed v / eps of
        // each inflow face's own cell
        let mut uin = 0.0f64;
        for a in 0..3 {
            let (t1, t2) = tangential(a);
            for s in 0..2 {
                for (q, bc) in self.face_bc[a][s].iter().enumerate() {
                    if let FaceBc::Inflow(v) = bc {
                        let mut ijk = [0usize; 3];
                        ijk[a] = if s == 0 { 0 } else { g.counts[a] - 1 };
                        ijk[t1] = q % g.counts[t1];
                        ijk[t2] = q / g.counts[t1];
                        let c = ijk[0] + nx * (ijk[1] + ny * ijk[2]);
                        let e = if g.kappa[c] > 0.0 {
                            eps[c].max(0.05)
                        } else {
                            1.0
                        };
                        uin = uin.max(*v / e);
                    }
                }
            }
        }
        let dx = self.geom.dx;
        let nu = self.params.viscosity / self.params.density;
        let mut wall_u = 0.0f64;
        for w in &self.boundaries.wall_inflows {
            for v in w.velocity {
                wall_u = wall_u.max(v.abs());
            }
        }
        let adv = self.advection.courant_factor() * cell_speed.max(uin).max(wall_u) / dx;
        let visc = 6.0 * nu / (dx * dx);
        let cfl = self.params.cfl;
        let explicit = cfl / (adv + visc);
        // with the implicit viscous term the advective limit alone (see ViscousMode::Auto:
        // implicit exactly when the explicit step would be viscosity-limited by > 10 %)
        let dt = if self.viscous.implicit(explicit, visc, cfl) {
            cfl / adv
        } else {
            explicit
        };
        dt.min(self.params.dt_max)
    }

    /// Checks the particle fields: lengths, eps_g in (0, 1] and beta >= 0 in fluid cells, all
    /// finite.
    fn check_particles(&self, pf: &ParticleFields<'_>) -> Result<()> {
        let n = self.geom.n_cells();
        for (name, len) in [
            ("eps_g", pf.eps_g.len()),
            ("beta", pf.beta.len()),
            ("beta_up x", pf.beta_up[0].len()),
            ("beta_up y", pf.beta_up[1].len()),
            ("beta_up z", pf.beta_up[2].len()),
        ] {
            if len != n {
                return Err(out_of_range(
                    format!("length of {name}"),
                    len as f64,
                    format!("{n} (cells)"),
                ));
            }
        }
        let bad = (0..n).into_par_iter().find_first(|&c| {
            self.geom.kappa[c] > 0.0
                && !(pf.eps_g[c] > 0.0
                    && pf.eps_g[c] <= 1.0
                    && pf.beta[c] >= 0.0
                    && pf.beta[c].is_finite()
                    && pf.beta_up.iter().all(|b| b[c].is_finite()))
        });
        if let Some(c) = bad {
            let (field, value, allowed) = if !(pf.eps_g[c] > 0.0 && pf.eps_g[c] <= 1.0) {
                ("eps_g", pf.eps_g[c], "(0, 1]")
            } else if !(pf.beta[c] >= 0.0 && pf.beta[c].is_finite()) {
                ("beta", pf.beta[c], ">= 0 and finite")
            } else {
                ("beta_up", f64::NAN, "finite")
            };
            let [nx, ny, _] = self.geom.counts;
            return Err(FluidError::BadParticleField {
                field,
                cell: c,
                ijk: [c % nx, (c / nx) % ny, c / (nx * ny)],
                step: self.state.step,
                value,
                allowed,
            });
        }
        Ok(())
    }

    /// Sets the gas volume fraction of the current state (e.g. the first particle fields before
    /// the first step, so that d(eps)/dt of that step is 0).
    ///
    /// # Errors
    /// [`FluidError::OutOfRange`] for a wrong length or a value outside (0, 1] in a fluid cell.
    pub fn set_eps(&mut self, eps: &[f64]) -> Result<()> {
        if eps.len() != self.geom.n_cells() {
            return Err(out_of_range(
                "length of eps_g",
                eps.len() as f64,
                format!("{}", self.geom.n_cells()),
            ));
        }
        for (c, &e) in eps.iter().enumerate() {
            if self.geom.kappa[c] > 0.0 && !(e > 0.0 && e <= 1.0) {
                return Err(out_of_range(format!("eps_g of cell {c}"), e, "(0, 1]"));
            }
        }
        self.state.eps.copy_from_slice(eps);
        Ok(())
    }

    /// Advances the state by `dt` (s) with the particle fields `pf` (eps_g at the end of the step).
    ///
    /// # Errors
    /// [`FluidError::OutOfRange`] for `dt <= 0`; [`FluidError::BadParticleField`] for invalid
    /// particle fields; [`FluidError::PressureNotConverged`]; [`FluidError::NonFinite`] if the
    /// new velocity or pressure is not finite.
    pub fn step(&mut self, dt: f64, pf: &ParticleFields<'_>) -> Result<StepStats> {
        // On a worker thread of the pool, the many small parallel loops of a step (coarse
        // multigrid levels) run inline instead of each waking the pool from outside.
        rayon::scope(|_| self.step_in_pool(dt, pf))
    }

    /// [`Solver::step_with`] with the solver's own work arrays, which it keeps whatever the
    /// outcome.
    fn step_in_pool(&mut self, dt: f64, pf: &ParticleFields<'_>) -> Result<StepStats> {
        let mut ws = std::mem::take(&mut self.work);
        let out = self.step_with(dt, pf, &mut ws);
        self.work = ws;
        out
    }

    fn step_with(
        &mut self,
        dt: f64,
        pf: &ParticleFields<'_>,
        ws: &mut Workspace,
    ) -> Result<StepStats> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(out_of_range("dt (s)", dt, "finite and > 0"));
        }
        let mut lap = Lap::start(self.phase_times.cpu_clock);
        let mut pt = self.phase_times;
        let cached_poisson = self.poisson.take();
        self.check_particles(pf)?;
        pt.checks += lap.lap();
        let g = &self.geom;
        let [nx, ny, nz] = g.counts;
        let n = g.n_cells();
        ws.fit(n, [0, 1, 2].map(|a| self.state.uf[a].len()));
        let dx = g.dx;
        let area = dx * dx;
        let vol = dx * dx * dx;
        let rho = self.params.density;
        let nu = self.params.viscosity / rho;
        let eps_new = pf.eps_g;
        let eps_old = &self.state.eps;
        let eps_c = |c: usize| if g.kappa[c] > 0.0 { eps_new[c] } else { 1.0 };
        let implicit = self
            .viscous
            .implicit(dt, 6.0 * nu / (dx * dx), self.params.cfl);
        let mut viscous_iterations = 0u64;
        // Face eps (new) for interior faces: mean of the two cells.
        self.gradient3(&self.state.p, &mut ws.gp);
        let gp = &ws.gp;
        // Velocity gradients in the near-wall band (explicit, from u^n).
        self.band
            .par_iter()
            .map(|&c| self.ls_gradient(c))
            .collect_into_vec(&mut ws.band_grad);
        let band_grad = &ws.band_grad;
        pt.gradients += lap.lap();
        let offset = |c: usize| -> [f64; 3] {
            let sl = g.cut_slot[c];
            if sl == u32::MAX {
                [0.0; 3]
            } else {
                g.cut[sl as usize].centroid
            }
        };
        // 1. viscous explicit rates and implicit wall coefficients (the advective rate follows).
        {
            let st = &self.state;
            let [l0, l1, l2] = &mut ws.lam;
            let [m0, m1, m2] = &mut ws.lamu;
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
                        let ijk = [i, j, k];
                        let ec = eps_c(c);
                        let uc = [st.u[0][c], st.u[1][c], st.u[2][c]];
                        let mut vis = [0.0; 3];
                        let mut la = [0.0; 3];
                        let mut lu = [0.0; 3];
                        // sum of the viscous face coefficients (m^3/s), for the point-implicit diagonal
                        let mut vdiag = 0.0;
                        // the compact part of `vis` (the implicit mode's operator): without the
                        // cut cells' transverse-offset corrections (implicit mode, general path)
                        let mut compact = [0.0; 3];
                        let mut plain = false;
                        if i > 0
                            && i + 1 < nx
                            && j > 0
                            && j + 1 < ny
                            && k > 0
                            && k + 1 < nz
                            && self.band_slot[c] == u32::MAX
                        {
                            // Interior cell away from the walls: no cut cell on either side of
                            // any face, so no centroid offsets and no boundary faces; the same
                            // terms as the general path below.
                            plain = true;
                            let strides = [1, nx, nx * ny];
                            let fl = [i + (nx + 1) * row, i + nx * (j + (ny + 1) * k), c];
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
                                    let efn = 0.5 * (ec + eps_c(nb));
                                    for m in 0..3 {
                                        let du = st.u[m][nb] - uc[m];
                                        vis[m] += efn * ap * area * (du / dx);
                                    }
                                    vdiag += efn * ap * area / dx;
                                }
                            }
                        } else {
                            for a in 0..3 {
                                if self.is_degenerate_periodic(a) {
                                    continue;
                                }
                                for side in 0..2 {
                                    let f = self.face_of(ijk, a, side);
                                    let ap = g.aperture[a][f];
                                    if ap == 0.0 {
                                        continue;
                                    }
                                    let sign = if side == 1 { 1.0 } else { -1.0 };
                                    match self.neighbour(ijk, a, side) {
                                        Some(nb) => {
                                            let efn = 0.5 * (ec + eps_c(nb));
                                            // Viscous flux between the value points (centroids of
                                            // cut cells): the difference along the axis, corrected
                                            // for the transverse offset with the mean band gradient.
                                            let (oc, on) = (offset(c), offset(nb));
                                            let shifted = oc != [0.0; 3] || on != [0.0; 3];
                                            let mut delta =
                                                [on[0] - oc[0], on[1] - oc[1], on[2] - oc[2]];
                                            delta[a] += sign * dx;
                                            delta[a] = sign * delta[a].abs().max(0.5 * dx);
                                            for m in 0..3 {
                                                let du = st.u[m][nb] - uc[m];
                                                let dn = if shifted {
                                                    let gc =
                                                        &band_grad[self.band_slot[c] as usize][m];
                                                    let gn =
                                                        &band_grad[self.band_slot[nb] as usize][m];
                                                    let mut corr = 0.0;
                                                    for b in 0..3 {
                                                        if b != a {
                                                            corr +=
                                                                delta[b] * 0.5 * (gc[b] + gn[b]);
                                                        }
                                                    }
                                                    sign * (du - corr) / delta[a]
                                                } else {
                                                    du / dx
                                                };
                                                vis[m] += efn * ap * area * dn;
                                                if implicit {
                                                    compact[m] +=
                                                        efn * ap * area * du / delta[a].abs();
                                                }
                                            }
                                            vdiag += efn * ap * area / delta[a].abs();
                                        }
                                        None => match self.bc(a, side, ijk) {
                                            FaceBc::Wall => {
                                                for m in 0..3 {
                                                    if m != a {
                                                        la[m] += nu * ap * area / (0.5 * dx);
                                                    }
                                                }
                                            }
                                            FaceBc::Inflow(us) => {
                                                let ub = -sign * us / ec;
                                                for m in 0..3 {
                                                    let uw = if m == a { ub } else { 0.0 };
                                                    let l = nu * ap * area / (0.5 * dx);
                                                    la[m] += l;
                                                    lu[m] += l * uw;
                                                }
                                            }
                                            FaceBc::Slip | FaceBc::Outlet | FaceBc::Periodic => {}
                                        },
                                    }
                                }
                            }
                        }
                        let slot = g.cut_slot[c];
                        if slot != u32::MAX {
                            let cc = &g.cut[slot as usize];
                            let l = nu * cc.wall_area / cc.wall_distance;
                            let q = self.wall_in_slot[c];
                            let uw = if q != u32::MAX {
                                self.boundaries.wall_inflows[q as usize].velocity
                            } else {
                                [0.0; 3]
                            };
                            for m in 0..3 {
                                la[m] += l;
                                lu[m] += l * uw[m];
                            }
                        }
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
                            nu * vdiag / ec
                        } else {
                            0.0
                        };
                        for (m, (l, mu)) in out.into_iter().enumerate() {
                            // what stays explicit: everything, or (implicit) the offset corrections,
                            // none away from cut cells
                            let explicit = match (implicit, plain) {
                                (false, _) => vis[m],
                                (true, true) => 0.0,
                                (true, false) => vis[m] - compact[m],
                            };
                            l[i] = (la[m] + vd) / kv;
                            mu[i] = (lu[m] + nu * explicit / ec + vd * uc[m]) / kv;
                        }
                    }
                });
        }
        if implicit {
            self.implicit_viscous_operator(dt, pf, &ws.lam, &mut ws.vis_weights, &mut ws.vis_diag);
        }
        pt.viscous += lap.lap();
        // 3. predictor for a given advective rate `r` (redistributed), from u^n.
        // Writes the predicted velocities into `us` and the coefficients into `dcoef`.
        let (lam, lamu) = (&ws.lam, &ws.lamu);
        let (vis_rhs, vis_corr, cg) = (&mut ws.vis_rhs, &mut ws.vis_corr, &mut ws.cg);
        let (mut stage, mut viscous_solves) = (0usize, 0u64);
        let (vis_weights, vis_diag) = (&ws.vis_weights, &ws.vis_diag);
        let mut predict = |rate: &Field3, us: &mut Field3, dcoef: &mut Field3| -> Result<()> {
            for m in 0..3 {
                let gm = self.params.gravity[m];
                let (u0, r, l, lu, gpm, bu) = (
                    &self.state.u[m],
                    &rate[m],
                    &lam[m],
                    &lamu[m],
                    &gp[m],
                    pf.beta_up[m],
                );
                us[m]
                    .par_iter_mut()
                    .zip(dcoef[m].par_iter_mut())
                    .enumerate()
                    .for_each(|(c, (u, d))| {
                        if g.kappa[c] == 0.0 {
                            (*u, *d) = (0.0, 0.0);
                            return;
                        }
                        let e = eps_new[c];
                        let a = 1.0 + dt * pf.beta[c] / (e * rho) + dt * l[c];
                        *u = (u0[c] + dt * (r[c] + gm + bu[c] / (e * rho) + lu[c] - gpm[c] / rho))
                            / a;
                        *d = dt / (rho * a);
                    });
                if implicit {
                    // right-hand side eps_c kappa_c V a_c u_c^explicit; the initial guess is
                    // the explicit value plus, after the first stage, that stage's implicit
                    // correction (the stages' right-hand sides differ by dt times half the
                    // change of the advective rate)
                    let n = us[m].len();
                    fit(vis_rhs, n);
                    fit(&mut vis_corr[m], n);
                    let first = stage == 0;
                    vis_rhs
                        .par_iter_mut()
                        .zip(us[m].par_iter_mut().zip(vis_corr[m].par_iter()))
                        .enumerate()
                        .for_each(|(c, (b, (u, corr)))| {
                            let e = eps_new[c];
                            let a = 1.0 + dt * pf.beta[c] / (e * rho) + dt * l[c];
                            *b = e * g.kappa[c] * vol * a * *u;
                            if !first {
                                *u += corr;
                            }
                        });
                    let operator = Operator {
                        counts: g.counts,
                        weights: vis_weights,
                        diag: &vis_diag[m],
                    };
                    let it = operator.solve(m, vis_rhs, &mut us[m], cg)?;
                    viscous_iterations += it as u64;
                    viscous_solves += 1;
                    vis_corr[m]
                        .par_iter_mut()
                        .zip(us[m].par_iter().zip(vis_rhs.par_iter()))
                        .enumerate()
                        .for_each(|(c, (corr, (u, b)))| {
                            let e = eps_new[c];
                            let a = 1.0 + dt * pf.beta[c] / (e * rho) + dt * l[c];
                            let kv = g.kappa[c] * vol;
                            *corr = if kv > 0.0 { u - b / (e * kv * a) } else { 0.0 };
                        });
                }
            }
            stage += 1;
            Ok(())
        };
        // 2. advective rate, with flux redistribution in the cut cells (the viscous and wall
        // terms are not redistributed: redistribution would change their steady state, which
        // measured first order instead of second in the tilted-channel test; their stiffness in
        // small cells is taken by the point-implicit diagonal instead). TVD: Heun's method on the
        // advective rate, the second evaluation at the first predictor (face fluxes frozen).
        let (rate, rate2, updates) = (&mut ws.rate, &mut ws.rate2, &mut ws.updates);
        let (us, dcoef) = (&mut ws.us, &mut ws.dcoef);
        self.advection_rate(&self.state.u, eps_new, rate);
        pt.advection += lap.lap();
        self.redistribute(rate, updates);
        pt.redistribution += lap.lap();
        match self.advection {
            Advection::Upwind => predict(rate, us, dcoef)?,
            Advection::Tvd(_) => {
                // first predictor u1 in `us`, then the final one over it
                predict(rate, us, dcoef)?;
                pt.predictor += lap.lap();
                self.advection_rate(us, eps_new, rate2);
                pt.advection += lap.lap();
                self.redistribute(rate2, updates);
                for (r2, r1) in rate2.iter_mut().zip(rate.iter()) {
                    r2.par_iter_mut()
                        .zip(r1.par_iter())
                        .for_each(|(b, a)| *b = 0.5 * (*a + *b));
                }
                pt.redistribution += lap.lap();
                predict(rate2, us, dcoef)?;
            }
        }
        let (us, dcoef) = (&*us, &*dcoef);
        pt.viscous_iterations += viscous_iterations;
        pt.viscous_solves += viscous_solves;
        pt.implicit_viscous_steps += implicit as u64;
        pt.predictor += lap.lap();
        // 4. predicted face velocities and Poisson coefficients.
        let (uhat, w, dface) = (&mut ws.uhat, &mut ws.w, &mut ws.dface);
        for a in 0..3 {
            let mut fc = g.counts;
            fc[a] += 1;
            let (fx, fy) = (fc[0], fc[1]);
            let p = &self.state.p;
            let face = |f: usize, q: [usize; 3], uh: &mut f64, wf: &mut f64, df: &mut f64| {
                let ap = g.aperture[a][f];
                if ap == 0.0 {
                    return;
                }
                let nfa = g.counts[a];
                if self.is_degenerate_periodic(a) {
                    return;
                }
                // cells on either side
                let hi_cell = if q[a] < nfa {
                    Some(q)
                } else if self.periodic[a] {
                    return; // face n is an alias of face 0 on a periodic axis
                } else {
                    None
                };
                let lo_cell = if q[a] > 0 {
                    let mut l = q;
                    l[a] -= 1;
                    Some(l)
                } else if self.periodic[a] {
                    let mut l = q;
                    l[a] = nfa - 1;
                    Some(l)
                } else {
                    None
                };
                let idx = |v: [usize; 3]| v[0] + nx * (v[1] + ny * v[2]);
                match (lo_cell, hi_cell) {
                    (Some(l), Some(r)) => {
                        let (cl, cr) = (idx(l), idx(r));
                        let ul = us[a][cl] + dcoef[a][cl] * gp[a][cl];
                        let ur = us[a][cr] + dcoef[a][cr] * gp[a][cr];
                        let d = 0.5 * (dcoef[a][cl] + dcoef[a][cr]);
                        *uh = 0.5 * (ul + ur) - d * (p[cr] - p[cl]) / dx;
                        *df = d;
                        *wf = 0.5 * (eps_new[cl] + eps_new[cr]) * ap * area * d / dx;
                    }
                    (Some(l), None) | (None, Some(l)) => {
                        let side = if hi_cell.is_none() { 1 } else { 0 };
                        let c = idx(l);
                        let sign = if side == 1 { 1.0 } else { -1.0 };
                        match self.bc(a, side, l) {
                            FaceBc::Inflow(v) => *uh = -sign * v / eps_new[c],
                            FaceBc::Outlet => {
                                let d = dcoef[a][c];
                                let grad = sign * (0.0 - p[c]) / (0.5 * dx);
                                *uh = us[a][c] + d * gp[a][c] - d * grad;
                                *df = d;
                                *wf = eps_new[c] * ap * area * d / (0.5 * dx);
                            }
                            _ => *uh = 0.0,
                        }
                    }
                    (None, None) => {}
                }
            };
            // one task per row of faces along x (face indices from the row, no divisions)
            uhat[a]
                .par_chunks_mut(fx)
                .zip(w[a].par_chunks_mut(fx))
                .zip(dface[a].par_chunks_mut(fx))
                .enumerate()
                .for_each(|(r, ((uh, wf), df))| {
                    let (q1, q2) = (r % fy, r / fy);
                    for i in 0..fx {
                        // faces that `face` leaves alone are 0
                        (uh[i], wf[i], df[i]) = (0.0, 0.0, 0.0);
                        face(fx * r + i, [i, q1, q2], &mut uh[i], &mut wf[i], &mut df[i]);
                    }
                });
        }
        pt.faces += lap.lap();
        // 5. right-hand side and projection.
        let b = &mut ws.b;
        self.mass_balance(uhat, eps_new, eps_old, dt, b);
        b.par_iter_mut().for_each(|v| *v = -*v);
        let mut poisson = match cached_poisson {
            Some(p) if p.has_coefficients(w) => p,
            old => {
                // the new hierarchy takes `w`; the old one's coefficients become the buffer
                let spare = old.map(Poisson::into_coefficients).unwrap_or_default();
                Poisson::new(g.counts, self.periodic, std::mem::replace(w, spare))?
            }
        };
        poisson.tolerance = self.params.pressure_tolerance;
        let phi = &mut ws.phi;
        phi.par_iter_mut().for_each(|v| *v = 0.0);
        pt.pressure_setup += lap.lap();
        let stats = poisson.solve_with(b, phi, &mut ws.solve)?;
        pt.pressure_solve += lap.lap();
        pt.pressure_iterations += stats.iterations as u64;
        // corrections
        for a in 0..3 {
            let mut fc = g.counts;
            fc[a] += 1;
            let (fx, fy) = (fc[0], fc[1]);
            let nfa = g.counts[a];
            let periodic = self.periodic[a];
            let uh = &uhat[a];
            let dfa = &dface[a];
            let phi: &[f64] = phi;
            let correct = |f: usize, q: [usize; 3], uf: &mut f64| {
                let idx = |v: [usize; 3]| v[0] + nx * (v[1] + ny * v[2]);
                if dfa[f] == 0.0 {
                    *uf = uh[f];
                    return;
                }
                let grad = if q[a] == 0 && !periodic {
                    (phi[idx(q)] - 0.0) / (0.5 * dx)
                } else if q[a] == nfa && !periodic {
                    let mut l = q;
                    l[a] -= 1;
                    (0.0 - phi[idx(l)]) / (0.5 * dx)
                } else {
                    let mut l = q;
                    if q[a] == 0 {
                        l[a] = nfa - 1;
                    } else {
                        l[a] -= 1;
                    }
                    (phi[idx(q)] - phi[idx(l)]) / dx
                };
                *uf = uh[f] - dfa[f] * grad;
            };
            self.state.uf[a]
                .par_chunks_mut(fx)
                .enumerate()
                .for_each(|(r, ufr)| {
                    let (q1, q2) = (r % fy, r / fy);
                    for (i, uf) in ufr.iter_mut().enumerate() {
                        correct(fx * r + i, [i, q1, q2], uf);
                    }
                });
            if periodic && nfa > 1 {
                // keep the alias face n equal to face 0
                let (t1, t2) = tangential(a);
                for v in 0..g.counts[t2] {
                    for u in 0..g.counts[t1] {
                        let mut q0 = [0usize; 3];
                        q0[t1] = u;
                        q0[t2] = v;
                        let mut q1 = q0;
                        q1[a] = nfa;
                        let f0 = face_index(g.counts, a, q0[0], q0[1], q0[2]);
                        let f1 = face_index(g.counts, a, q1[0], q1[1], q1[2]);
                        self.state.uf[a][f1] = self.state.uf[a][f0];
                    }
                }
            }
        }
        // cell velocities u = u* - d grad phi (covered cells 0), the gradient taken per cell
        let mut u_new = std::mem::take(&mut self.state.u);
        {
            let [u0, u1, u2] = &mut u_new;
            self.for_gradient3(phi, [u0, u1, u2], |_, c, gphi, o| {
                for (m, v) in o.into_iter().enumerate() {
                    *v = match gphi {
                        Some(gp) => us[m][c] - dcoef[m][c] * gp[m],
                        None => 0.0,
                    };
                }
            });
        }
        self.state.u = u_new;
        self.state
            .p
            .par_iter_mut()
            .zip(phi.par_iter())
            .for_each(|(p, f)| *p += f);
        pt.correction += lap.lap();
        let res = &mut ws.b;
        self.mass_balance(&self.state.uf, eps_new, &self.state.eps, dt, res);
        let res_max = res.par_iter().map(|v| v.abs()).reduce(|| 0.0, f64::max);
        let flux_max = (0..3)
            .map(|a| {
                self.state.uf[a]
                    .par_iter()
                    .map(|v| v.abs())
                    .reduce(|| 0.0, f64::max)
            })
            .fold(0.0, f64::max)
            * area;
        let cont = if flux_max > 0.0 {
            res_max / flux_max
        } else {
            res_max
        };
        self.state.eps.copy_from_slice(eps_new);
        self.state.t += dt;
        self.state.step += 1;
        // finiteness and continuity check
        let bad = (0..n).into_par_iter().find_first(|&c| {
            !(self.state.p[c].is_finite()
                && self.state.u[0][c].is_finite()
                && self.state.u[1][c].is_finite()
                && self.state.u[2][c].is_finite())
        });
        if let Some(c) = bad {
            return Err(FluidError::NonFinite {
                field: if self.state.p[c].is_finite() {
                    "u_g"
                } else {
                    "p"
                },
                cell: c,
                ijk: [c % nx, (c / nx) % ny, c / (nx * ny)],
                step: self.state.step,
                t: self.state.t,
            });
        }
        let _ = nz;
        pt.diagnostics += lap.lap();
        pt.steps += 1;
        self.phase_times = pt;
        self.poisson = Some(poisson);
        Ok(StepStats {
            dt,
            pressure: stats,
            continuity_residual: cont,
        })
    }

    /// Advective rate of each component of `u` (m/s^2), all cells (0 in covered cells):
    /// `-(1/(kappa V eps_c)) sum_f F_f (u_f - u_c)` with the outward face fluxes
    /// `F_f = eps_f a_f A U_f` of the current face field (`eps_f` from the state's eps, `eps_c`
    /// from `eps_new`), inflow faces and wall inflows at their boundary values. Face value
    /// `u_f`: the upwind cell's value (upwind), or that plus the limited increment
    /// `0.5 psi(r) (u_D - u_C)` (TVD) where the upwind cell C, the downwind cell D and the far-upwind
    /// cell U behind C along the face normal are all whole fluid cells (kappa = 1); a face whose
    /// stencil holds a cut or covered cell or reaches the domain side takes the upwind value.
    ///
    /// Written into `out` (cell-sized).
    fn advection_rate(&self, u: &Field3, eps_new: &[f64], out: &mut Field3) {
        let g = &self.geom;
        let [nx, ny, _] = g.counts;
        let n = g.n_cells();
        let area = g.dx * g.dx;
        let vol = area * g.dx;
        let eps_old = &self.state.eps;
        let uf = &self.state.uf;
        let lim = match self.advection {
            Advection::Upwind => None,
            Advection::Tvd(l) => Some(l),
        };
        let full = |c: usize| g.kappa[c] == 1.0;
        let nz = g.counts[2];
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
        o0.par_chunks_mut(nx)
            .zip(o1.par_chunks_mut(nx))
            .zip(o2.par_chunks_mut(nx))
            .enumerate()
            .for_each(|(row, ((o0, o1), o2))| {
                let (j, k) = (row % ny, row / ny);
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
                    let mut adv = [0.0; 3];
                    if i >= 2 && i + 2 < nx && j >= 2 && j + 2 < ny && k >= 2 && k + 2 < nz {
                        // Interior cell (the two-cell TVD stencil lies inside the grid, no wrap):
                        // the same face terms as the general path below, in the same order,
                        // with the neighbour and face indices from strides.
                        let st = [1, nx, nx * ny];
                        let fl = [i + (nx + 1) * (j + ny * k), i + nx * (j + (ny + 1) * k), c];
                        let fh = [fl[0] + 1, fl[1] + nx, fl[2] + nx * ny];
                        let tvd_c = lim.is_some() && full(c);
                        // SAFETY (all unchecked reads below): 2 <= i, j, k and i + 2 < nx etc., so
                        // the cells c +- st, c +- 2 st lie in the grid (cell vectors of length n,
                        // asserted above) and the faces fl, fh in their axis's face range
                        // (aperture and uf lengths asserted above).
                        let uq = |m: usize, q: usize| unsafe { *u[m].get_unchecked(q) };
                        let fullq = |q: usize| unsafe { *g.kappa.get_unchecked(q) } == 1.0;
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
                                let ef = 0.5
                                    * unsafe {
                                        eps_old.get_unchecked(c) + eps_old.get_unchecked(nb)
                                    };
                                let fout =
                                    sign * ef * ap * area * unsafe { uf[a].get_unchecked(f) };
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
                    } else {
                        for a in 0..3 {
                            if self.is_degenerate_periodic(a) {
                                continue;
                            }
                            for side in 0..2 {
                                let f = self.face_of(ijk, a, side);
                                let ap = g.aperture[a][f];
                                if ap == 0.0 {
                                    continue;
                                }
                                let sign = if side == 1 { 1.0 } else { -1.0 };
                                match self.neighbour(ijk, a, side) {
                                    Some(nb) => {
                                        let ef = 0.5 * (eps_old[c] + eps_old[nb]);
                                        let fout = sign * ef * ap * area * uf[a][f];
                                        let far = match lim {
                                            Some(_) if full(c) && full(nb) => {
                                                if fout > 0.0 {
                                                    self.neighbour(ijk, a, 1 - side)
                                                } else if fout < 0.0 {
                                                    let q =
                                                        [nb % nx, (nb / nx) % ny, nb / (nx * ny)];
                                                    self.neighbour(q, a, side)
                                                } else {
                                                    None
                                                }
                                            }
                                            _ => None,
                                        }
                                        .filter(|&m| full(m));
                                        face_advection(
                                            lim,
                                            fout,
                                            far,
                                            |m, q| u[m][q],
                                            &uc,
                                            nb,
                                            &mut adv,
                                        );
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
                                }
                            }
                        }
                    }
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

    /// Per cell: `sum_f eps_f a_f A U_f (outward) + kappa V (eps_new - eps_old)/dt - Q_wall`
    /// (m^3/s), the discrete continuity residual for face velocities `uf`, into `b` (0 in
    /// covered cells).
    fn mass_balance(&self, uf: &Field3, eps_new: &[f64], eps_old: &[f64], dt: f64, b: &mut [f64]) {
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
                if i > 0 && i + 1 < nx && j > 0 && j + 1 < ny && k > 0 && k + 1 < nz {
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

    /// Least-squares gradient of each velocity component at cell `c` (1/s): fit of
    /// `u_m - u_c = grad u . (x_m - x_c)` over the active cells of the 3x3x3 neighbourhood (values at
    /// the cut cells' centroids) and, in a cut cell, the wall point with the wall velocity; weights
    /// 1/|x_m - x_c|^2. First-order accurate, which keeps the viscous face fluxes of the cut cells
    /// accurate to O(dx) and the solution to O(dx^2).
    fn ls_gradient(&self, c: usize) -> [[f64; 3]; 3] {
        let g = &self.geom;
        let [nx, ny, _] = g.counts;
        let ijk = [c % nx, (c / nx) % ny, c / (nx * ny)];
        let off = |m: usize| -> [f64; 3] {
            let sl = g.cut_slot[m];
            if sl == u32::MAX {
                [0.0; 3]
            } else {
                g.cut[sl as usize].centroid
            }
        };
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

    /// Flux redistribution of the three rate components `r` (see the module documentation):
    /// the same arithmetic per component as one pass per component, with the 3x3x3
    /// neighbourhood of each cut cell visited once for all three.
    /// `updates` is work storage.
    fn redistribute(&self, r: &mut Field3, updates: &mut Vec<RedistUpdate>) {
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

const NEIGHBOURS6: [[i64; 3]; 6] = [
    [-1, 0, 0],
    [1, 0, 0],
    [0, -1, 0],
    [0, 1, 0],
    [0, 0, -1],
    [0, 0, 1],
];

/// The cell at `ijk + d` with periodic wrap on periodic axes (none along a periodic axis of one
/// cell), or `None` outside the grid.
fn offset_cell(
    counts: [usize; 3],
    periodic: [bool; 3],
    ijk: [usize; 3],
    d: [i64; 3],
) -> Option<usize> {
    let mut q = [0usize; 3];
    for a in 0..3 {
        let n = counts[a] as i64;
        let mut v = ijk[a] as i64 + d[a];
        if v < 0 || v >= n {
            if !periodic[a] || n == 1 {
                return None;
            }
            v = v.rem_euclid(n);
        }
        q[a] = v as usize;
    }
    Some(q[0] + counts[0] * (q[1] + counts[1] * q[2]))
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
