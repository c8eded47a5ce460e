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
//! One step `t -> t + dt` (eps^n -> eps^{n+1} given, beta, beta u_p given; the code is in
//! [`crate::step`], one named, timed stage a file):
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

use crate::error::{out_of_range, Result};
use crate::geometry::{face_index, Geometry};
use crate::poisson::{Poisson, SolveStats};
use crate::profile::PhaseTimes;
use crate::viscous::ViscousMode;
use crate::workspace::Workspace;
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

/// Owned particle-free coupling fields for `n` cells: gas fraction 1 and no drag, for runs of
/// the gas alone (benchmarks, free jets, single-phase tests).
#[derive(Debug, Clone)]
pub struct GasOnly {
    one: Vec<f64>,
    zero: Vec<f64>,
}

impl GasOnly {
    /// The fields of a grid of `n` cells.
    pub fn new(n: usize) -> Self {
        Self {
            one: vec![1.0; n],
            zero: vec![0.0; n],
        }
    }

    /// Borrowed as the solver's `ParticleFields`.
    pub fn fields(&self) -> ParticleFields<'_> {
        ParticleFields {
            eps_g: &self.one,
            beta: &self.zero,
            beta_up: [&self.zero, &self.zero, &self.zero],
        }
    }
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
    /// The last step's pressure increment (Pa; `p += dp`): the next pressure solve's initial
    /// guess (the increment changes little from step to step, so the solve starts closer to
    /// its answer than from zero). 0 before the first step and in covered cells.
    pub dp: Vec<f64>,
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
    pub(crate) face_bc: [[Vec<FaceBc>; 2]; 3],
    /// Wall inflow per cell: index into `boundaries.wall_inflows` or u32::MAX.
    pub(crate) wall_in_slot: Vec<u32>,
    /// Cells that are cut (0 < kappa < 1), for the redistribution.
    pub(crate) small: Vec<usize>,
    /// Cells that are cut or touch a cut cell through a face: where the velocity gradient is
    /// reconstructed (least squares) for the viscous fluxes; `band_slot[c]` indexes it.
    pub(crate) band: Vec<usize>,
    /// Slot of each cell in `band` (u32::MAX outside it).
    pub(crate) band_slot: Vec<u32>,
    /// Whether each axis is periodic.
    pub(crate) periodic: [bool; 3],
    /// Time per phase of [`Solver::step`] (s; wall clock, or CPU time where its `cpu_clock` is
    /// set), accumulated since the solver was built or the caller reset it, for profiling.
    pub phase_times: PhaseTimes,
    /// The pressure operator of the last step, reused while its face coefficients are unchanged
    /// (fixed dt, no drag change).
    pub(crate) poisson: Option<Poisson>,
    /// Work arrays of the step, kept between steps (not part of the state or checkpoints).
    pub(crate) work: Workspace,
}

/// Runs `f(row, j, k, rows)` on each x-row (`j`, `k`) of the three cell fields `o` of a grid of
/// `counts` cells, the rows in parallel, `rows` the row's `nx` entries of each field.
#[inline(always)]
pub(crate) fn par_rows3(
    counts: [usize; 3],
    o: [&mut [f64]; 3],
    f: impl Fn(usize, usize, usize, [&mut [f64]; 3]) + Sync + Send,
) {
    let [nx, ny, _] = counts;
    let [o0, o1, o2] = o;
    o0.par_chunks_mut(nx)
        .zip(o1.par_chunks_mut(nx))
        .zip(o2.par_chunks_mut(nx))
        .enumerate()
        .for_each(|(row, ((o0, o1), o2))| f(row, row % ny, row / ny, [o0, o1, o2]));
}

#[inline]
pub(crate) fn tangential(a: usize) -> (usize, usize) {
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
            dp: vec![0.0; n],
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

    pub(crate) fn bc(&self, axis: usize, side: usize, ijk: [usize; 3]) -> FaceBc {
        let (t1, t2) = tangential(axis);
        self.face_bc[axis][side][ijk[t1] + self.geom.counts[t1] * ijk[t2]]
    }

    /// Cell index of the neighbour of `ijk` across its `side` face along `axis` (with periodic
    /// wrap), or `None` at a non-periodic domain side.
    #[inline]
    pub(crate) fn neighbour(&self, ijk: [usize; 3], axis: usize, side: usize) -> Option<usize> {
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
    pub(crate) fn face_of(&self, ijk: [usize; 3], axis: usize, side: usize) -> usize {
        let mut q = ijk;
        q[axis] += side;
        face_index(self.geom.counts, axis, q[0], q[1], q[2])
    }

    /// Whether the `side` face of `ijk` along `axis` is a periodic boundary face with a single
    /// cell along the axis (no coupling).
    #[inline]
    pub(crate) fn is_degenerate_periodic(&self, axis: usize) -> bool {
        self.periodic[axis] && self.geom.counts[axis] == 1
    }

    /// Calls `f(axis, side, face, aperture, sign, neighbour)` for each open face (aperture > 0)
    /// of the cell `ijk`, the axes in order and the low side first, skipping a periodic axis of
    /// one cell; `sign` is the outward direction (-1 low, +1 high), `neighbour` as
    /// [`Solver::neighbour`].
    #[inline(always)]
    pub(crate) fn for_open_faces(
        &self,
        ijk: [usize; 3],
        mut f: impl FnMut(usize, usize, usize, f64, f64, Option<usize>),
    ) {
        for a in 0..3 {
            if self.is_degenerate_periodic(a) {
                continue;
            }
            for side in 0..2 {
                let face = self.face_of(ijk, a, side);
                let ap = self.geom.aperture[a][face];
                if ap == 0.0 {
                    continue;
                }
                let sign = if side == 1 { 1.0 } else { -1.0 };
                f(a, side, face, ap, sign, self.neighbour(ijk, a, side));
            }
        }
    }

    /// Offset of cell `c`'s value point from its centre (m): a cut cell's centroid offset, 0
    /// elsewhere.
    #[inline]
    pub(crate) fn value_offset(&self, c: usize) -> [f64; 3] {
        let sl = self.geom.cut_slot[c];
        if sl == u32::MAX {
            [0.0; 3]
        } else {
            self.geom.cut[sl as usize].centroid
        }
    }

    /// Cell gradient of the pressure (Pa/m), component `axis`, all cells (0 in covered cells).
    pub fn pressure_gradient(&self, axis: usize) -> Vec<f64> {
        self.gradient_of(&self.state.p, axis)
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
pub(crate) fn offset_cell(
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
