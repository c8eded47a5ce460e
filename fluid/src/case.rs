//! Case files: the `[fluid]` table of a scene, the same keys the OpenFOAM side's generator reads
//! (docs/openfoam.md, "Scene keys read"), so one scene drives either fluid side. Other top-level
//! tables (`[dem]`, ...) are ignored; unknown keys inside `[fluid]` are errors naming the key.
//!
//! Keys the native solver does not use: `n_outer_correctors`, `n_correctors` (PIMPLE loop counts
//! of OpenFOAM; the projection here is non-iterative) and `n_procs` (the native solver uses the
//! rayon threads it is given). `max_courant` must be <= 1 here: it is the fraction of the
//! explicit scheme's positivity limit (for the default TVD advection the Courant number
//! `sum_a |u_a| dt / dx` is then at most `max_courant / 2`, see [`crate::solver::Advection`]);
//! `[fluid.native] courant_number` sets the native side's Courant number directly instead (up to
//! the scheme's limit, 0.5 with TVD), e.g. to match OpenFOAM's maxCo.
//! Native-only keys live in `[fluid.native]`; `[fluid.openfoam]` (OpenFOAM-only switches) is
//! checked for unknown keys and otherwise ignored.

use crate::error::{out_of_range, FluidError, Result};
use crate::geometry::{Geometry, LevelSet};
use crate::initial::TaylorGreenCase;
use crate::solver::{
    Advection, Boundaries, FaceBc, FluidParams, InflowPatch, Limiter, Solver, WallInflow,
};
use crate::viscous::ViscousMode;
use serde::Deserialize;
use std::path::Path;

fn d_density() -> f64 {
    1.2
}
fn d_viscosity() -> f64 {
    1.8e-5
}
fn d_gravity() -> [f64; 3] {
    [0.0, -9.81, 0.0]
}
fn d_courant() -> f64 {
    0.5
}

/// The `[fluid]` table.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FluidCase {
    /// Gas density (kg/m^3).
    #[serde(default = "d_density")]
    pub density: f64,
    /// Gas dynamic viscosity (Pa s).
    #[serde(default = "d_viscosity")]
    pub viscosity: f64,
    /// Superficial inflow velocity at y = 0 (m/s).
    pub superficial_velocity: f64,
    /// Gravity (m/s^2).
    #[serde(default = "d_gravity")]
    pub gravity: [f64; 3],
    /// End time (s).
    pub end_time: f64,
    /// Largest (and initial) time step (s).
    pub dt: f64,
    /// CFL number, (0, 1].
    #[serde(default = "d_courant")]
    pub max_courant: f64,
    /// Field output interval (s), default end_time.
    pub write_interval: Option<f64>,
    /// OpenFOAM only (ignored).
    pub n_outer_correctors: Option<u32>,
    /// OpenFOAM only (ignored).
    pub n_correctors: Option<u32>,
    /// OpenFOAM only (ignored).
    pub n_procs: Option<u32>,
    /// The coupling grid.
    pub grid: GridCase,
    /// Geometry.
    pub geometry: GeometryCase,
    /// Jets (jet_bed only).
    pub jets: Option<JetCase>,
    /// Monitors.
    pub monitors: Option<MonitorCase>,
    /// Fixed particle phase (standalone runs, no DEM).
    pub fixed_bed: Option<FixedBedCase>,
    /// Native-solver options.
    pub native: Option<NativeCase>,
    /// Time-dependent superficial inflow velocity (optional).
    pub inlet_ramp: Option<InletRampCase>,
    /// OpenFOAM-side switches (`[fluid.openfoam]`): checked for unknown keys and types so that a
    /// scene is valid for both fluid sides, otherwise ignored here.
    pub openfoam: Option<OpenFoamCase>,
    /// Initial velocity field: the Taylor-Green vortex array (box columns only; default rest).
    pub taylor_green: Option<TaylorGreenCase>,
}

/// `[fluid.openfoam]`: switches of the OpenFOAM side (openfoam_case/generate_case.py). The native
/// solver reads them only to reject misspelt keys; it always keeps d(eps_g)/dt in continuity.
#[derive(Debug, Clone, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct OpenFoamCase {
    /// Whether jetbedFoam keeps d(eps_g)/dt in its continuity equation (default true).
    pub voidage_rate_in_continuity: Option<bool>,
}

/// `[fluid.inlet_ramp]`: the superficial inflow velocity at y = 0 as a piecewise-linear function
/// of time through the points (`times[i]`, `velocities[i]`): `superficial_velocity` before
/// `times[0]`, linear between points, `velocities[last]` after the last. Used for the U_mf
/// procedure (settle, then ramp U slowly). Native solver only.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct InletRampCase {
    /// Times (s), strictly increasing, >= 0.
    pub times: Vec<f64>,
    /// Superficial velocities at those times (m/s), >= 0.
    pub velocities: Vec<f64>,
}

impl InletRampCase {
    /// Checks the table.
    ///
    /// # Errors
    /// [`FluidError::OutOfRange`] naming the key: empty or unequal lengths, times not
    /// finite / negative / not strictly increasing, velocities not finite or negative.
    pub fn validate(&self) -> Result<()> {
        if self.times.is_empty() || self.times.len() != self.velocities.len() {
            return Err(out_of_range(
                "fluid.inlet_ramp.times (length)",
                self.times.len() as f64,
                format!(
                    "at least 1 and equal to the length of fluid.inlet_ramp.velocities ({})",
                    self.velocities.len()
                ),
            ));
        }
        for (i, &t) in self.times.iter().enumerate() {
            let prev = if i == 0 { 0.0 } else { self.times[i - 1] };
            if !(t.is_finite() && t >= 0.0 && (i == 0 || t > prev)) {
                return Err(out_of_range(
                    format!("fluid.inlet_ramp.times[{i}] (s)"),
                    t,
                    "finite, >= 0 and strictly increasing",
                ));
            }
        }
        for (i, &v) in self.velocities.iter().enumerate() {
            if !(v.is_finite() && v >= 0.0) {
                return Err(out_of_range(
                    format!("fluid.inlet_ramp.velocities[{i}] (m/s)"),
                    v,
                    "finite and >= 0",
                ));
            }
        }
        Ok(())
    }

    /// The superficial velocity at time `t` (m/s); `before` is returned for t < times[0].
    pub fn velocity(&self, t: f64, before: f64) -> f64 {
        let (ts, vs) = (&self.times, &self.velocities);
        if t < ts[0] {
            return before;
        }
        for i in 1..ts.len() {
            if t <= ts[i] {
                let w = (t - ts[i - 1]) / (ts[i] - ts[i - 1]);
                return vs[i - 1] + w * (vs[i] - vs[i - 1]);
            }
        }
        vs[vs.len() - 1]
    }
}

/// `[fluid.grid]`.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GridCase {
    /// Lower corner (m).
    pub origin: [f64; 3],
    /// Cell edge (m).
    pub dx: f64,
    /// Cells along x, y, z.
    pub cells: [usize; 3],
}

/// Geometry kinds.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum GeometryKind {
    /// Box column (no embedded boundary).
    Box,
    /// The semicircular jet bed.
    JetBed,
}

/// Side-wall kinds of a box column.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
pub enum SideWalls {
    /// No-slip.
    #[serde(rename = "noSlip")]
    NoSlip,
    /// Free slip.
    #[serde(rename = "slip")]
    Slip,
}

/// Ends of a box column along y.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum YEnds {
    /// Uniform superficial inflow at y = 0, pressure outlet at the top (the default).
    InflowOutlet,
    /// Periodic: the top joined to the bottom (no inflow, no hydrostatic head; for verification
    /// fields such as the Taylor-Green vortex).
    Periodic,
}

/// `[fluid.geometry]`.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GeometryCase {
    /// Kind.
    pub kind: GeometryKind,
    /// Box only: side walls (default noSlip).
    pub side_walls: Option<SideWalls>,
    /// Box only: the column's ends along y (default inflow at the bottom, outlet at the top).
    pub y_ends: Option<YEnds>,
    /// Jet bed: W (m), the ellipse semi-axis along x is W/2.
    pub width: Option<f64>,
    /// Jet bed: D_mx (m), the semi-axis along z.
    pub max_depth: Option<f64>,
}

/// Jet models.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
pub enum JetModel {
    /// Ducts in the geometry, inflow window at their far ends.
    #[serde(rename = "EB")]
    Eb,
    /// Inflow through the bed-wall faces at the jet position.
    #[serde(rename = "flow")]
    Flow,
    /// No jets.
    #[serde(rename = "none")]
    None,
}

/// `[fluid.jets]`.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct JetCase {
    /// Model.
    pub model: JetModel,
    /// Jet diameter D_j (m).
    pub diameter: f64,
    /// Jet velocity (m/s); the volume flow is velocity * pi D_j^2 / 4.
    pub velocity: f64,
    /// Left jet axis elevation (m).
    pub left_elevation: f64,
    /// Right jet axis elevation (m).
    pub right_elevation: f64,
    /// Jet axis depth from the front plane (m).
    pub depth: f64,
    /// EB duct edge (m), default 3 * 1.71 mm.
    pub duct_edge: Option<f64>,
}

/// `[fluid.monitors]`.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MonitorCase {
    /// Tap elevation y_DP (m).
    pub pressure_tap_elevation: f64,
}

/// `[fluid.fixed_bed]`.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FixedBedCase {
    /// Gas volume fraction (dimensionless).
    pub eps_g: f64,
    /// Drag coefficient sum (kg/(m^3 s)).
    pub beta: f64,
    /// Particle velocity (m/s).
    pub u_p: [f64; 3],
}

/// `[fluid.native]`.
#[derive(Debug, Clone, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct NativeCase {
    /// Checkpoint every this many steps (default 1000).
    pub checkpoint_every: Option<u64>,
    /// Relative residual tolerance of the pressure solve (default 1e-9).
    pub pressure_tolerance: Option<f64>,
    /// Advection scheme: `"tvd"` (default: second-order limited MUSCL with Heun's method, time
    /// step at half the upwind Courant limit) or `"upwind"` (first order, forward Euler).
    pub advection: Option<String>,
    /// Limiter of the `"tvd"` scheme: `"van_leer"` (default), `"koren"` or `"minmod"`.
    pub limiter: Option<String>,
    /// Viscous term: `"auto"` (default: implicit at low cell Reynolds number), `"explicit"` or
    /// `"implicit"` ([`crate::viscous::ViscousMode`]).
    pub viscous: Option<String>,
    /// Courant number of the native step, `sum_a |u_a| dt / dx` (dimensionless), in place of
    /// the shared `max_courant` (which this side reads as a fraction of its scheme's positivity
    /// limit: Courant `max_courant / 2` with TVD, so 0.25 at the default 0.5, against OpenFOAM's
    /// maxCo 0.5). Allowed: (0, 1 / f] with f the scheme's
    /// [`crate::solver::Advection::courant_factor`], i.e. 0.5 with TVD, 1 with upwind.
    pub courant_number: Option<f64>,
}

impl NativeCase {
    /// The viscous treatment these keys select.
    ///
    /// # Errors
    /// A message naming the key, the value and the allowed values.
    pub fn viscous(&self) -> std::result::Result<ViscousMode, String> {
        match self.viscous.as_deref() {
            None | Some("auto") => Ok(ViscousMode::Auto),
            Some("explicit") => Ok(ViscousMode::Explicit),
            Some("implicit") => Ok(ViscousMode::Implicit),
            Some(other) => Err(format!(
                "fluid.native.viscous = \"{other}\" is not allowed: allowed \"auto\", \"explicit\" or \"implicit\""
            )),
        }
    }

    /// The advection scheme these keys select.
    ///
    /// # Errors
    /// A message naming the key, the value and the allowed values: an unknown `advection` or
    /// `limiter`, or a `limiter` given with `advection = "upwind"`.
    pub fn advection(&self) -> std::result::Result<Advection, String> {
        let limiter = match self.limiter.as_deref() {
            None | Some("van_leer") => Limiter::VanLeer,
            Some("koren") => Limiter::Koren,
            Some("minmod") => Limiter::Minmod,
            Some(other) => {
                return Err(format!(
                    "fluid.native.limiter = \"{other}\" is not allowed: allowed \"van_leer\", \"koren\" or \"minmod\""
                ))
            }
        };
        match self.advection.as_deref() {
            None | Some("tvd") => Ok(Advection::Tvd(limiter)),
            Some("upwind") if self.limiter.is_none() => Ok(Advection::Upwind),
            Some("upwind") => Err(format!(
                "fluid.native.limiter = \"{}\" is only allowed with fluid.native.advection = \"tvd\"",
                self.limiter.as_deref().unwrap_or_default()
            )),
            Some(other) => Err(format!(
                "fluid.native.advection = \"{other}\" is not allowed: allowed \"tvd\" or \"upwind\""
            )),
        }
    }
}

impl FluidCase {
    /// |g| (m/s^2) of the case's gravity vector.
    pub fn gravity_magnitude(&self) -> f64 {
        self.gravity.iter().map(|x| x * x).sum::<f64>().sqrt()
    }

    /// Reads the `[fluid]` table of a scene file.
    ///
    /// # Errors
    /// [`FluidError::Case`] if the file is unreadable, not TOML, has no `[fluid]` table, or has
    /// an unknown key or a wrong type in it.
    pub fn from_file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| FluidError::Case {
            path: path.display().to_string(),
            detail: e.to_string(),
        })?;
        Self::from_str(&text).map_err(|e| match e {
            FluidError::Case { detail, .. } => FluidError::Case {
                path: path.display().to_string(),
                detail,
            },
            e => e,
        })
    }

    /// Parses scene text (see [`FluidCase::from_file`]).
    ///
    /// # Errors
    /// As [`FluidCase::from_file`].
    #[allow(clippy::should_implement_trait)]
    pub fn from_str(text: &str) -> Result<Self> {
        let err = |d: String| FluidError::Case {
            path: "<text>".into(),
            detail: d,
        };
        let v: toml::Table = toml::from_str(text).map_err(|e| err(e.to_string()))?;
        let f = v
            .get("fluid")
            .ok_or_else(|| err("no [fluid] table".into()))?
            .clone();
        let c: FluidCase = f
            .try_into()
            .map_err(|e: toml::de::Error| err(format!("[fluid]: {e}")))?;
        c.advection().map_err(err)?;
        if let Some(n) = &c.native {
            n.viscous().map_err(err)?;
        }
        Ok(c)
    }

    /// Solver parameters.
    ///
    /// # Errors
    /// [`FluidError::OutOfRange`] for `max_courant` outside (0, 1] or bad tolerances.
    pub fn params(&self) -> Result<FluidParams> {
        if !(self.max_courant > 0.0 && self.max_courant <= 1.0) {
            return Err(out_of_range(
                "fluid.max_courant",
                self.max_courant,
                "(0, 1] for the native solver (fraction of the explicit advection-diffusion limit)",
            ));
        }
        let cfl = match self.native.as_ref().and_then(|n| n.courant_number) {
            None => self.max_courant,
            Some(c) => {
                // the scheme is checked when the case is read; its limit sets the range
                let f = self.advection().unwrap_or_default().courant_factor();
                if !(c > 0.0 && c * f <= 1.0) {
                    return Err(out_of_range(
                        "fluid.native.courant_number",
                        c,
                        format!(
                            "(0, {}] (the positivity limit of the advection scheme)",
                            1.0 / f
                        ),
                    ));
                }
                c * f
            }
        };
        Ok(FluidParams {
            density: self.density,
            viscosity: self.viscosity,
            gravity: self.gravity,
            cfl,
            dt_max: self.dt,
            pressure_tolerance: self
                .native
                .as_ref()
                .and_then(|n| n.pressure_tolerance)
                .unwrap_or(1e-9),
        })
    }

    /// Builds the solver: geometry (level sets, cut cells), boundary conditions and jets.
    ///
    /// # Errors
    /// [`FluidError::OutOfRange`] naming the key for missing or out-of-range values;
    /// [`FluidError::Case`] for an unknown `[fluid.native]` advection scheme or limiter.
    pub fn build(&self) -> Result<Solver> {
        let advection = self.advection().map_err(|detail| FluidError::Case {
            path: "<case>".into(),
            detail,
        })?;
        let viscous = self
            .native
            .as_ref()
            .map_or(Ok(ViscousMode::Auto), NativeCase::viscous)
            .map_err(|detail| FluidError::Case {
                path: "<case>".into(),
                detail,
            })?;
        let mut s = self.build_solver()?;
        s.advection = advection;
        s.viscous = viscous;
        if let Some(tg) = &self.taylor_green {
            tg.validate(self)?;
            let eps = self.fixed_bed.as_ref().map_or(1.0, |f| f.eps_g);
            tg.apply(&mut s, self.superficial_velocity / eps);
        }
        Ok(s)
    }

    /// The advection scheme of `[fluid.native]` (the default TVD scheme without the table).
    ///
    /// # Errors
    /// As [`NativeCase::advection`].
    pub fn advection(&self) -> std::result::Result<Advection, String> {
        self.native
            .as_ref()
            .map_or(Ok(Advection::default()), NativeCase::advection)
    }

    /// A periodic column has no inflow and no hydrostatic head: `superficial_velocity`,
    /// `gravity[1]` must be 0 and `[fluid.inlet_ramp]` absent.
    fn check_periodic_ends(&self) -> Result<()> {
        let why = "0 with fluid.geometry.y_ends = \"periodic\" (no inflow, no hydrostatic head)";
        if self.superficial_velocity != 0.0 {
            return Err(out_of_range(
                "fluid.superficial_velocity (m/s)",
                self.superficial_velocity,
                why,
            ));
        }
        if self.gravity[1] != 0.0 {
            return Err(out_of_range(
                "fluid.gravity[1] (m/s^2)",
                self.gravity[1],
                why,
            ));
        }
        if self.inlet_ramp.is_some() {
            return Err(out_of_range(
                "fluid.inlet_ramp (table)",
                f64::NAN,
                "absent with fluid.geometry.y_ends = \"periodic\"",
            ));
        }
        Ok(())
    }

    fn build_solver(&self) -> Result<Solver> {
        let g = &self.grid;
        let params = self.params()?;
        if !(self.superficial_velocity.is_finite() && self.superficial_velocity >= 0.0) {
            return Err(out_of_range(
                "fluid.superficial_velocity (m/s)",
                self.superficial_velocity,
                ">= 0",
            ));
        }
        if !(self.end_time.is_finite() && self.end_time > 0.0) {
            return Err(out_of_range("fluid.end_time (s)", self.end_time, "> 0"));
        }
        if let Some(r) = &self.inlet_ramp {
            r.validate()?;
        }
        let len = [
            g.dx * g.cells[0] as f64,
            g.dx * g.cells[1] as f64,
            g.dx * g.cells[2] as f64,
        ];
        let inflow = FaceBc::Inflow(self.superficial_velocity);
        match self.geometry.kind {
            GeometryKind::Box => {
                let wall = match self.geometry.side_walls.unwrap_or(SideWalls::NoSlip) {
                    SideWalls::NoSlip => FaceBc::Wall,
                    SideWalls::Slip => FaceBc::Slip,
                };
                let ends = match self.geometry.y_ends.unwrap_or(YEnds::InflowOutlet) {
                    YEnds::InflowOutlet => [inflow, FaceBc::Outlet],
                    YEnds::Periodic => {
                        self.check_periodic_ends()?;
                        [FaceBc::Periodic; 2]
                    }
                };
                let geom = Geometry::new(&LevelSet::All, g.origin, g.dx, g.cells)?;
                Solver::new(
                    geom,
                    Boundaries {
                        sides: [[wall, wall], ends, [wall, wall]],
                        patches: vec![],
                        wall_inflows: vec![],
                    },
                    params,
                )
            }
            GeometryKind::JetBed => {
                if self.geometry.y_ends.is_some() {
                    return Err(out_of_range(
                        "fluid.geometry.y_ends (jet_bed)",
                        f64::NAN,
                        "only with fluid.geometry.kind = \"box\"",
                    ));
                }
                let w = self.geometry.width.ok_or_else(|| {
                    out_of_range("fluid.geometry.width (m)", f64::NAN, "required for jet_bed")
                })?;
                let b = self.geometry.max_depth.ok_or_else(|| {
                    out_of_range(
                        "fluid.geometry.max_depth (m)",
                        f64::NAN,
                        "required for jet_bed",
                    )
                })?;
                if !(w > 0.0 && w < len[0]) {
                    return Err(out_of_range(
                        "fluid.geometry.width (m)",
                        w,
                        format!("(0, {}) (the domain width)", len[0]),
                    ));
                }
                if !(b > 0.0 && b < len[2]) {
                    return Err(out_of_range(
                        "fluid.geometry.max_depth (m)",
                        b,
                        format!("(0, {}) (the domain depth)", len[2]),
                    ));
                }
                if g.origin[2] != 0.0 {
                    return Err(out_of_range(
                        "fluid.grid.origin z (m)",
                        g.origin[2],
                        "0 (the front plane) for jet_bed",
                    ));
                }
                let cx = g.origin[0] + 0.5 * len[0];
                let bed = LevelSet::EllipticCylinderY {
                    cx,
                    cz: 0.0,
                    a: 0.5 * w,
                    b,
                };
                let jets = self.jets.clone().filter(|j| j.model != JetModel::None);
                let layout = match &jets {
                    Some(j) => Some(layout_jets(j, g.origin, g.dx, len, b)?),
                    None => None,
                };
                let mut members = vec![bed];
                let mut patches = vec![];
                if let (Some(j), Some(l)) = (&jets, &layout) {
                    if j.model == JetModel::Eb {
                        for jl in l {
                            let (x0, x1) = if jl.side < 0 {
                                (g.origin[0] - 10.0 * g.dx, cx)
                            } else {
                                (cx, g.origin[0] + len[0] + 10.0 * g.dx)
                            };
                            members.push(LevelSet::Box {
                                lo: [x0, jl.duct_y.0, jl.duct_z.0],
                                hi: [x1, jl.duct_y.1, jl.duct_z.1],
                            });
                            let area =
                                (jl.window_y.1 - jl.window_y.0) * (jl.window_z.1 - jl.window_z.0);
                            patches.push(InflowPatch {
                                axis: 0,
                                side: if jl.side < 0 { 0 } else { 1 },
                                lo: [jl.window_y.0, jl.window_z.0],
                                hi: [jl.window_y.1, jl.window_z.1],
                                velocity: j.velocity * std::f64::consts::PI * j.diameter.powi(2)
                                    / 4.0
                                    / area,
                            });
                        }
                    }
                }
                let ls = if members.len() == 1 {
                    members.pop().unwrap()
                } else {
                    LevelSet::Union(members)
                };
                let geom = Geometry::new(&ls, g.origin, g.dx, g.cells)?;
                let mut wall_inflows = vec![];
                if let (Some(j), Some(l)) = (&jets, &layout) {
                    if j.model == JetModel::Flow {
                        for jl in l {
                            wall_inflows.extend(flow_jet(&geom, jl, j, cx)?);
                        }
                    }
                }
                Solver::new(
                    geom,
                    Boundaries {
                        sides: [
                            [FaceBc::Wall, FaceBc::Wall],
                            [inflow, FaceBc::Outlet],
                            [FaceBc::Wall, FaceBc::Wall],
                        ],
                        patches,
                        wall_inflows,
                    },
                    params,
                )
            }
        }
    }
}

/// A jet snapped to the grid (as openfoam_case/generate_case.py `layout_jets`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JetLayout {
    /// -1 left wall (duct to x = origin), +1 right wall.
    pub side: i32,
    /// Inflow window along y (m).
    pub window_y: (f64, f64),
    /// Inflow window along z (m).
    pub window_z: (f64, f64),
    /// Duct extent along y (m).
    pub duct_y: (f64, f64),
    /// Duct extent along z (m).
    pub duct_z: (f64, f64),
}

/// Snaps the jets to the grid: an n x n window (n = round(sqrt(pi/4) D_j / dx)) centred on a
/// node (n even) or a cell centre (n odd), a duct of m = max(round(duct_edge/dx), n + 1) cells
/// on grid planes containing it.
///
/// # Errors
/// [`FluidError::OutOfRange`] for a duct that would touch the front plane, reach past half the
/// bed depth, or leave the domain in y.
pub fn layout_jets(
    j: &JetCase,
    origin: [f64; 3],
    dx: f64,
    len: [f64; 3],
    depth: f64,
) -> Result<Vec<JetLayout>> {
    let n = ((std::f64::consts::PI / 4.0).sqrt() * j.diameter / dx)
        .round()
        .max(1.0) as i64;
    let m = ((j.duct_edge.unwrap_or(3.0 * 0.00171) / dx + 1e-9).round() as i64).max(n + 1);
    let snap = |v: f64, o0: f64| {
        let u = (v - o0) / dx;
        let centre = if n % 2 == 0 {
            u.round()
        } else {
            (u - 1e-9).ceil() - 0.5
        };
        let w0 = o0 + (centre - n as f64 / 2.0) * dx;
        let d0 = w0 - ((m - n) / 2) as f64 * dx;
        ((w0, w0 + n as f64 * dx), (d0, d0 + m as f64 * dx))
    };
    let mut out = vec![];
    for (side, elev) in [(-1, j.left_elevation), (1, j.right_elevation)] {
        let (wy, dy) = snap(elev, origin[1]);
        let (wz, dz) = snap(j.depth, origin[2]);
        if dz.0 < dx {
            return Err(out_of_range(
                "fluid.jets.depth (m)",
                j.depth,
                format!(
                    ">= {} (the duct must not touch the front plane)",
                    (m as f64 / 2.0 + 1.0) * dx
                ),
            ));
        }
        if dz.1 > 0.5 * depth {
            return Err(out_of_range(
                "fluid.jets.depth (m)",
                j.depth,
                format!("<= half the bed depth ({})", 0.5 * depth),
            ));
        }
        if !(origin[1] + 2.0 * dx <= dy.0 && dy.1 <= origin[1] + len[1] - 2.0 * dx) {
            return Err(out_of_range(
                "fluid.jets.*_elevation (m)",
                elev,
                "inside the domain, 2 dx from its ends",
            ));
        }
        out.push(JetLayout {
            side,
            window_y: wy,
            window_z: wz,
            duct_y: dy,
            duct_z: dz,
        });
    }
    Ok(out)
}

/// The `flow` jet: the cut cells on the jet's side whose wall point lies in the window and whose
/// wall normal is within 45 degrees of x; the volume flow U_j pi D_j^2/4 enters through them in
/// proportion to their wall area projected on x, along +-x.
fn flow_jet(geom: &Geometry, jl: &JetLayout, j: &JetCase, cx: f64) -> Result<Vec<WallInflow>> {
    let [nx, ny, _] = geom.counts;
    let mut sel = vec![];
    for cc in &geom.cut {
        let c = cc.cell;
        let ijk = [c % nx, (c / nx) % ny, c / (nx * ny)];
        let x: Vec<f64> = (0..3)
            .map(|a| geom.origin[a] + (ijk[a] as f64 + 0.5) * geom.dx + cc.wall_point[a])
            .collect();
        let on_side = (x[0] - cx) * jl.side as f64 > 0.0;
        let facing = cc.normal[0] * (-jl.side as f64) > std::f64::consts::FRAC_1_SQRT_2;
        if on_side
            && facing
            && x[1] > jl.window_y.0
            && x[1] < jl.window_y.1
            && x[2] > jl.window_z.0
            && x[2] < jl.window_z.1
        {
            sel.push((c, cc.wall_area * cc.normal[0].abs()));
        }
    }
    let ax: f64 = sel.iter().map(|s| s.1).sum();
    if sel.is_empty() || ax <= 0.0 {
        return Err(out_of_range(
            "flow jet: wall cells in the window",
            0.0,
            ">= 1 (window misses the bed wall)",
        ));
    }
    let q = j.velocity * std::f64::consts::PI * j.diameter.powi(2) / 4.0;
    let u = q / ax;
    Ok(sel
        .into_iter()
        .map(|(c, a)| WallInflow {
            cell: c,
            flow: u * a,
            velocity: [-(jl.side as f64) * u, 0.0, 0.0],
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = r#"
[fluid]
superficial_velocity = 0.1
end_time = 1.0
dt = 1e-3
[fluid.grid]
origin = [0.0, 0.0, 0.0]
dx = 0.01
cells = [2, 4, 2]
[fluid.geometry]
kind = "box"
"#;

    #[test]
    fn inlet_ramp_interpolates_piecewise_linearly() {
        let c = FluidCase::from_str(&format!(
            "{BASE}[fluid.inlet_ramp]\ntimes = [0.2, 0.6, 0.8]\nvelocities = [0.0, 0.4, 0.2]\n"
        ))
        .unwrap();
        let r = c.inlet_ramp.clone().unwrap();
        c.build().unwrap();
        for (t, want) in [
            (0.1, 0.1),
            (0.2, 0.0),
            (0.4, 0.2),
            (0.6, 0.4),
            (0.7, 0.3),
            (2.0, 0.2),
        ] {
            let v = r.velocity(t, c.superficial_velocity);
            assert!((v - want).abs() < 1e-12, "t = {t}: {v} != {want}");
        }
    }

    #[test]
    fn bad_inlet_ramps_are_rejected_naming_the_key() {
        for (ramp, key) in [
            ("times = [0.1, 0.1]\nvelocities = [0.0, 1.0]", "times[1]"),
            ("times = [0.1]\nvelocities = [0.0, 1.0]", "times (length)"),
            (
                "times = [0.1, 0.2]\nvelocities = [0.0, -1.0]",
                "velocities[1]",
            ),
            ("times = [-0.1]\nvelocities = [0.0]", "times[0]"),
        ] {
            let c = FluidCase::from_str(&format!("{BASE}[fluid.inlet_ramp]\n{ramp}\n")).unwrap();
            let e = c.build().expect_err(ramp).to_string();
            assert!(e.contains(key), "{e}");
        }
    }

    #[test]
    fn openfoam_table_is_accepted_and_its_keys_checked() {
        let c = FluidCase::from_str(&format!(
            "{BASE}[fluid.openfoam]\nvoidage_rate_in_continuity = false\n"
        ))
        .unwrap();
        assert_eq!(
            c.openfoam.as_ref().unwrap().voidage_rate_in_continuity,
            Some(false)
        );
        c.build().unwrap();
        let e = FluidCase::from_str(&format!("{BASE}[fluid.openfoam]\nvoidage_rate = false\n"))
            .expect_err("misspelt key")
            .to_string();
        assert!(e.contains("voidage_rate"), "{e}");
    }
}
