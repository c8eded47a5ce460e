//! `[fluid]`: the gas side of a scene (grid, gas properties, geometry, jets, monitors), the same
//! keys for both fluid sides (docs/openfoam.md, "Scene keys read"). Values are checked in
//! [`crate::fluid_check`]; derived values (jet layout, tap, cadence) are in [`crate::derived`].
//!
//! Keys one side does not use: `n_outer_correctors`, `n_correctors`, `n_procs`,
//! `[fluid.openfoam]` and `fixed_bed.eps_rate` are OpenFOAM's (PIMPLE loop counts, ranks,
//! switches, an imposed d(eps_g)/dt); `[fluid.native]` and `[fluid.inlet_ramp]` are the native
//! solver's (`inlet_ramp` is also written into OpenFOAM's inlet table).

pub use crate::choices::{
    AdvectionScheme, GeometryKind, JetModel, LimiterChoice, SideWalls, ViscousChoice, YEnds,
};
use serde::{Deserialize, Serialize};

/// Air at 20 C and 1 atm, kg/m^3: the gas density when `fluid.density` is absent.
pub const DEFAULT_DENSITY: f64 = 1.2;
/// Air at 20 C, Pa s: the gas viscosity when `fluid.viscosity` is absent.
pub const DEFAULT_VISCOSITY: f64 = 1.8e-5;
/// Default `fluid.max_courant` (dimensionless).
pub const DEFAULT_MAX_COURANT: f64 = 0.5;
/// Default EB duct edge, m: three times the paper's 1.71 mm duct cell.
pub const DEFAULT_DUCT_EDGE: f64 = 3.0 * 0.00171;

fn d_density() -> f64 {
    DEFAULT_DENSITY
}
fn d_viscosity() -> f64 {
    DEFAULT_VISCOSITY
}
fn d_gravity() -> [f64; 3] {
    [0.0, -9.81, 0.0]
}
fn d_courant() -> f64 {
    DEFAULT_MAX_COURANT
}

/// The `[fluid]` table.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FluidCase {
    /// Gas density, kg/m^3 (> 0; default [`DEFAULT_DENSITY`]).
    #[serde(default = "d_density")]
    pub density: f64,
    /// Gas dynamic viscosity, Pa s (> 0; default [`DEFAULT_VISCOSITY`]).
    #[serde(default = "d_viscosity")]
    pub viscosity: f64,
    /// Superficial inflow velocity at y = 0, m/s (>= 0).
    pub superficial_velocity: f64,
    /// Gravity, m/s^2.
    #[serde(default = "d_gravity")]
    pub gravity: [f64; 3],
    /// End time, s (> 0).
    pub end_time: f64,
    /// Largest (and initial) time step, s (> 0).
    pub dt: f64,
    /// Courant number as a fraction of the explicit scheme's limit, (0, 1] (default 0.5).
    #[serde(default = "d_courant")]
    pub max_courant: f64,
    /// Field output interval, s (default `end_time`).
    pub write_interval: Option<f64>,
    /// OpenFOAM: PIMPLE outer correctors, 1..=50 (default 1).
    pub n_outer_correctors: Option<u32>,
    /// OpenFOAM: pressure correctors, 1..=10 (default 2).
    pub n_correctors: Option<u32>,
    /// OpenFOAM: MPI ranks, 1..=256 (default 1).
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
    /// OpenFOAM-side switches.
    pub openfoam: Option<OpenFoamCase>,
    /// Initial velocity field: the Taylor-Green vortex array (box columns only; default rest).
    pub taylor_green: Option<TaylorGreenCase>,
}

/// `[fluid.openfoam]`: switches of the OpenFOAM side.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct OpenFoamCase {
    /// Whether jetbedFoam keeps d(eps_g)/dt in its continuity equation (default true).
    pub voidage_rate_in_continuity: Option<bool>,
}

/// `[fluid.inlet_ramp]`: the superficial inflow velocity at y = 0 as a piecewise-linear function
/// of time through the points (`times[i]`, `velocities[i]`): `superficial_velocity` before
/// `times[0]`, linear between points, `velocities[last]` after the last.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct InletRampCase {
    /// Times, s: strictly increasing, >= 0.
    pub times: Vec<f64>,
    /// Superficial velocities at those times, m/s (>= 0).
    pub velocities: Vec<f64>,
}

impl InletRampCase {
    /// The superficial velocity at time `t` (s), m/s; `before` is returned for t < times[0].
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

/// `[fluid.grid]`: the coupling grid (uniform, cubic cells).
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GridCase {
    /// Lower corner, m.
    pub origin: [f64; 3],
    /// Cell edge, m (> 0).
    pub dx: f64,
    /// Cells along x, y, z (>= 1 each).
    pub cells: [usize; 3],
}

/// `[fluid.geometry]`.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GeometryCase {
    /// Kind.
    pub kind: GeometryKind,
    /// Box only: side walls (default noSlip).
    pub side_walls: Option<SideWalls>,
    /// Box only: the column's ends along y (default inflow at the bottom, outlet at the top).
    pub y_ends: Option<YEnds>,
    /// Jet bed: W, m; the ellipse semi-axis along x is W/2.
    pub width: Option<f64>,
    /// Jet bed: D_mx, m; the semi-axis along z.
    pub max_depth: Option<f64>,
}

/// `[fluid.jets]`.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct JetCase {
    /// Model.
    pub model: JetModel,
    /// Jet diameter D_j, m (> 0).
    pub diameter: f64,
    /// Jet velocity, m/s (>= 0); the volume flow is velocity * pi D_j^2 / 4.
    pub velocity: f64,
    /// Left jet axis elevation, m.
    pub left_elevation: f64,
    /// Right jet axis elevation, m.
    pub right_elevation: f64,
    /// Jet axis depth from the front plane, m.
    pub depth: f64,
    /// EB duct edge, m (> 0; default [`DEFAULT_DUCT_EDGE`]).
    pub duct_edge: Option<f64>,
}

/// `[fluid.monitors]`.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MonitorCase {
    /// Tap elevation y_DP, m: inside the domain, 2 dx from its ends.
    pub pressure_tap_elevation: f64,
}

/// `[fluid.fixed_bed]`: a fixed, uniform particle phase.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FixedBedCase {
    /// Gas volume fraction (dimensionless), [0.2, 1].
    pub eps_g: f64,
    /// Drag coefficient sum, kg/(m^3 s) (>= 0).
    pub beta: f64,
    /// Particle velocity, m/s.
    pub u_p: [f64; 3],
    /// OpenFOAM only: imposed d(eps_g)/dt, 1/s, [-10, 10] (default 0; the native solver
    /// rejects a non-zero value).
    pub eps_rate: Option<f64>,
}

/// `[fluid.native]`.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct NativeCase {
    /// Standalone runs: checkpoint every this many steps (>= 1; default 1000).
    pub checkpoint_every: Option<u64>,
    /// Relative residual tolerance of the pressure solve (0, 1) (default 1e-9).
    pub pressure_tolerance: Option<f64>,
    /// Advection scheme (default TVD).
    pub advection: Option<AdvectionScheme>,
    /// Limiter of the TVD scheme (default van Leer; only with `advection = "tvd"`).
    pub limiter: Option<LimiterChoice>,
    /// Viscous term treatment (default auto).
    pub viscous: Option<ViscousChoice>,
    /// Courant number of the native step, `sum_a |u_a| dt / dx` (dimensionless), in place of
    /// the shared `max_courant`; its range depends on the scheme and is checked by the solver.
    pub courant_number: Option<f64>,
}

/// `[fluid.taylor_green]`: the vortex array's amplitude and wavelength.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TaylorGreenCase {
    /// Peak velocity A of each component, m/s (> 0).
    pub amplitude: f64,
    /// Wavelength 2 pi / k along x and z, m (> 0).
    pub wavelength: f64,
}

impl TaylorGreenCase {
    /// Wavenumber k, 1/m.
    pub fn wavenumber(&self) -> f64 {
        2.0 * std::f64::consts::PI / self.wavelength
    }

    /// (u_x, u_z) of the initial field at (x, z) relative to the grid origin, m/s.
    pub fn velocity_xz(&self, x: f64, z: f64) -> (f64, f64) {
        let k = self.wavenumber();
        let (a, b) = (k * x, k * z);
        (
            self.amplitude * a.sin() * b.cos(),
            -self.amplitude * a.cos() * b.sin(),
        )
    }
}
