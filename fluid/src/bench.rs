//! The `fluid` benchmark: a single-phase jet into the semicircular bed (EB jets at 197 m/s, the
//! marginal condition's U = 0.5405 m/s, eps_g = 1, no particles) on a grid of about `cells`
//! cells with the paper's domain (Lx = 2 Lz, Ly = 4 Lz; the counts are 2m x 4m x m with m a
//! multiple of 4, so 7M gives the paper's 192 x 384 x 96 at 1.71 mm), run with a fixed time
//! step for `warmup` untimed steps, `steps` timed ones and one more untimed step (the step in
//! which OpenFOAM writes its fields and function objects, so both solvers end at the same time
//! after the same number of equal steps). The figure is grid cells times steps per wall second,
//! counting every cell of the grid (covered ones too), as the coupling grid is what both sides
//! share; the fluid-cell figure is printed beside it. The accuracy probes after the last step
//! are the tap pressure and the gas velocity along the left jet's axis.
//!
//! The OpenFOAM side of the comparison (same grid, same dt, same steps) is run by the `jetbed`
//! CLI (`jetbed bench fluid`), which writes the scene of [`openfoam_scene`] for
//! openfoam_case/generate_case.py.

use crate::case::{
    CaseSolver, FluidCase, GeometryCase, GeometryKind, GridCase, JetCase, JetModel, MonitorCase,
    NativeCase,
};
use crate::error::{out_of_range, Result};
use crate::monitors::Monitors;
use crate::profile::PhaseTimes;
use crate::solver::{Advection, GasOnly, Solver};
use std::time::Instant;

/// Benchmark settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BenchOptions {
    /// Requested grid cells (the counts are rounded, see the module documentation).
    pub cells: usize,
    /// Untimed steps before the timed ones.
    pub warmup: usize,
    /// Timed steps.
    pub steps: usize,
    /// Fixed time step (s); `None`: 0.7 times the solver's stable step at the start (inflow
    /// velocities only), see [`default_dt`].
    pub dt: Option<f64>,
    /// Advection scheme.
    pub advection: Advection,
    /// `Some(C)`: each step at the solver's own stable step for the Courant number C
    /// (`sum_a |u_a| dt / dx`, at most the scheme's positivity limit: 0.5 for TVD, 1 for
    /// upwind) instead of the fixed `dt`, over the same simulated time as the fixed-step run:
    /// warm-up until `warmup dt`, timed steps until the next step would reach
    /// `(warmup + steps + 1) dt`, then one untimed step that ends there.
    pub own_courant: Option<f64>,
}

/// Gas velocity at one probe point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Probe {
    /// Point (m).
    pub point: [f64; 3],
    /// Interstitial gas velocity of the cell holding the point (m/s).
    pub u: [f64; 3],
}

/// Benchmark result.
#[derive(Debug, Clone, PartialEq)]
pub struct FluidBench {
    /// Grid cells.
    pub cells: usize,
    /// Grid counts.
    pub counts: [usize; 3],
    /// Cells holding fluid.
    pub fluid_cells: usize,
    /// Cell edge (m).
    pub dx: f64,
    /// Untimed steps before the timed ones.
    pub warmup: usize,
    /// Timed steps.
    pub steps: usize,
    /// Simulated time at which the timed span was asked to start (s): `warmup dt` of the
    /// options (with `own_courant` the timed steps start at the first step end at or after it).
    pub t_warm: f64,
    /// Simulated time of the timed steps (s).
    pub timed_sim_s: f64,
    /// Wall time of the timed steps (s).
    pub wall_s: f64,
    /// CPU time of this process (all threads) over the timed steps (s), from /proc/self/stat
    /// (0 where unavailable).
    pub cpu_s: f64,
    /// Grid cells times timed steps per wall second.
    pub cell_steps_per_s: f64,
    /// Fluid cells times timed steps per wall second.
    pub fluid_cell_steps_per_s: f64,
    /// Mean pressure CG iterations per timed step.
    pub pressure_iterations: f64,
    /// The fixed time step (s); with [`BenchOptions::own_courant`] the reference step that
    /// sets the simulated spans.
    pub dt: f64,
    /// Solver's stable step at the end over `dt` (dimensionless; < 1: dt was above the
    /// scheme's positivity limit at the end; with [`BenchOptions::own_courant`] the stable
    /// step is that of the chosen Courant number).
    pub stability_margin: f64,
    /// Time after the last step (s): (warmup + steps + 1) dt of the options.
    pub t_end: f64,
    /// Mean pressure over the pressure-tap cells after the last step (Pa).
    pub tap_pressure: f64,
    /// Gas velocity along the left jet axis after the last step.
    pub centreline: Vec<Probe>,
    /// Time per stage of the step over the timed steps (s, summed; [`crate::step`]).
    pub stages: PhaseTimes,
}

/// The jet-bed case with about `cells` grid cells: counts 2m x 4m x m, m a multiple of 4
/// (for the multigrid), EB jets, fixed step `dt` (s) and `steps` steps.
pub fn jet_case(cells: usize) -> FluidCase {
    let lz = 0.16416;
    let dx = (8.0 * lz * lz * lz / cells as f64).cbrt();
    let m = (((lz / dx) / 4.0).round().max(1.0) as usize) * 4;
    let counts = [2 * m, 4 * m, m];
    let dx = lz / m as f64;
    FluidCase {
        density: 1.2,
        viscosity: 1.8e-5,
        superficial_velocity: 0.5405,
        gravity: [0.0, -9.81, 0.0],
        end_time: 1.0,
        dt: 1e-3,
        max_courant: 0.5,
        write_interval: None,
        n_outer_correctors: None,
        n_correctors: None,
        n_procs: None,
        grid: GridCase {
            origin: [0.0; 3],
            dx,
            cells: counts,
        },
        geometry: GeometryCase {
            kind: GeometryKind::JetBed,
            side_walls: None,
            y_ends: None,
            width: Some(0.2858),
            max_depth: Some(0.15169),
        },
        jets: Some(JetCase {
            model: JetModel::Eb,
            diameter: 0.00386,
            velocity: 197.0,
            left_elevation: 0.0513,
            right_elevation: 0.0547,
            depth: 0.0171f64.max(2.5 * dx),
            duct_edge: Some(0.00513),
        }),
        monitors: Some(MonitorCase {
            pressure_tap_elevation: 0.07036,
        }),
        fixed_bed: None,
        native: Some(NativeCase::default()),
        inlet_ramp: None,
        openfoam: None,
        taylor_green: None,
    }
}

/// The default fixed step (s): 0.7 times `s.stable_dt()` of the state at rest (the inflow
/// velocities set the limit), leaving room for the velocities the jets develop.
pub fn default_dt(s: &Solver) -> f64 {
    0.7 * s.stable_dt()
}

/// Probe points along the left jet's axis: the centres (shifted by dx/4 in y and z, so that a
/// point on a node line still lies inside one cell on either mesh) of the first `count` whole
/// fluid cells inside the bed wall, going +x from the duct exit.
pub fn centreline_points(case: &FluidCase, s: &Solver, count: usize) -> Vec<[f64; 3]> {
    let g = &s.geom;
    let [nx, ny, _] = g.counts;
    let Ok(Some(layout)) = case.jet_layout() else {
        return vec![];
    };
    let b = case.geometry.max_depth.unwrap_or(1.0);
    let Some(left) = layout.iter().find(|l| l.side < 0) else {
        return vec![];
    };
    let y = 0.5 * (left.window_y.0 + left.window_y.1) + 0.25 * g.dx;
    let z = 0.5 * (left.window_z.0 + left.window_z.1) + 0.25 * g.dx;
    let jj = ((y - g.origin[1]) / g.dx).floor() as usize;
    let kk = ((z - g.origin[2]) / g.dx).floor() as usize;
    let cx = case.bed_centre_x();
    let mut out = vec![];
    // from the duct (x < wall) towards the centre: skip until inside the bed, then take whole
    // fluid cells
    let mut inside = false;
    for i in 0..nx / 2 {
        let c = i + nx * (jj + ny * kk);
        let x = g.origin[0] + (i as f64 + 0.5) * g.dx;
        let a = 0.5 * case.geometry.width.unwrap_or(0.0);
        let xw = cx - a * (1.0 - (z / b).powi(2)).max(0.0).sqrt();
        if x > xw {
            inside = true;
        }
        if inside && g.kappa[c] == 1.0 {
            out.push([x + 0.25 * g.dx, y, z]);
            if out.len() == count {
                break;
            }
        }
    }
    out
}

/// The gas velocity of the cell holding `p` (zero outside the grid or in a covered cell).
pub fn probe(s: &Solver, p: [f64; 3]) -> Probe {
    let g = &s.geom;
    let mut ijk = [0usize; 3];
    for a in 0..3 {
        let v = ((p[a] - g.origin[a]) / g.dx).floor();
        if v < 0.0 || v >= g.counts[a] as f64 {
            return Probe {
                point: p,
                u: [0.0; 3],
            };
        }
        ijk[a] = v as usize;
    }
    let c = ijk[0] + g.counts[0] * (ijk[1] + g.counts[1] * ijk[2]);
    Probe {
        point: p,
        u: [s.state.u[0][c], s.state.u[1][c], s.state.u[2][c]],
    }
}

/// Runs the benchmark (see the module documentation).
///
/// # Errors
/// Solver errors; [`crate::FluidError::OutOfRange`] for `steps` = 0, a bad `dt` or an
/// `own_courant` outside (0, the scheme's positivity limit].
pub fn bench_fluid(o: &BenchOptions) -> Result<FluidBench> {
    if o.steps == 0 {
        return Err(out_of_range("steps", 0.0, ">= 1"));
    }
    let case = jet_case(o.cells);
    let mut s = case.build()?;
    s.advection = o.advection;
    let dt = o.dt.unwrap_or_else(|| default_dt(&s));
    if !(dt.is_finite() && dt > 0.0) {
        return Err(out_of_range("dt (s)", dt, "finite and > 0"));
    }
    if let Some(c) = o.own_courant {
        let f = o.advection.courant_factor();
        if !(c > 0.0 && c * f <= 1.0) {
            return Err(out_of_range(
                "own_courant (jetbed bench fluid --native-courant)",
                c,
                format!("(0, {}] (the scheme's positivity limit)", 1.0 / f),
            ));
        }
        s.params.cfl = c * f;
    }
    let n = s.geom.n_cells();
    let gas = GasOnly::new(n);
    let pf = gas.fields();
    // the step of the fixed-dt run, or the solver's own step (never past `t_stop`)
    let own = o.own_courant.is_some();
    let next_dt = |s: &Solver, t_stop: f64| {
        if own {
            s.stable_dt().min(t_stop - s.state.t)
        } else {
            dt
        }
    };
    let (t_warm, t_end) = (o.warmup as f64 * dt, (o.warmup + o.steps + 1) as f64 * dt);
    let mut warmup = 0;
    while (own && s.state.t < t_warm) || (!own && warmup < o.warmup) {
        s.step(next_dt(&s, t_end), &pf)?;
        warmup += 1;
    }
    s.phase_times = PhaseTimes::default();
    let (t0_sim, c0, t0) = (s.state.t, process_cpu_s(), Instant::now());
    let (mut its, mut steps) = (0usize, 0usize);
    // fixed: `steps` steps; own: while the next step ends before t_end
    loop {
        let h = next_dt(&s, t_end);
        let done = if own {
            s.state.t + h >= t_end * (1.0 - 1e-12)
        } else {
            steps == o.steps
        };
        if done {
            break;
        }
        its += s.step(h, &pf)?.pressure.iterations;
        steps += 1;
    }
    let wall = t0.elapsed().as_secs_f64();
    let cpu = process_cpu_s() - c0;
    let timed_sim_s = s.state.t - t0_sim;
    let stages = s.phase_times;
    s.step(if own { t_end - s.state.t } else { dt }, &pf)?;
    let fluid_cells = s.geom.kappa.iter().filter(|&&k| k > 0.0).count();
    let tap_y = case.tap_elevation();
    let tap = Monitors::new(&s, tap_y).tap_pressure(&s);
    let centreline = centreline_points(&case, &s, 16)
        .into_iter()
        .map(|p| probe(&s, p))
        .collect();
    let per_wall = steps.max(1) as f64 / wall;
    Ok(FluidBench {
        cells: n,
        counts: s.geom.counts,
        fluid_cells,
        dx: s.geom.dx,
        warmup,
        steps,
        t_warm,
        timed_sim_s,
        wall_s: wall,
        cpu_s: cpu,
        cell_steps_per_s: n as f64 * per_wall,
        fluid_cell_steps_per_s: fluid_cells as f64 * per_wall,
        pressure_iterations: its as f64 / steps.max(1) as f64,
        dt,
        stability_margin: s.stable_dt() / dt,
        t_end: s.state.t,
        tap_pressure: tap,
        centreline,
        stages,
    })
}

/// CPU time (user + system, all threads) of this process so far (s), from /proc/self/stat at
/// 100 ticks per second (Linux's USER_HZ); 0 where unavailable.
pub fn process_cpu_s() -> f64 {
    let Ok(t) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    // fields after the parenthesised command name: state is field 3, utime 14, stime 15
    let Some(rest) = t.rsplit_once(')').map(|(_, r)| r) else {
        return 0.0;
    };
    let f: Vec<&str> = rest.split_whitespace().collect();
    let tick = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    (tick(11) + tick(12)) / 100.0
}

/// The `[fluid]` scene of the benchmark case for openfoam_case/generate_case.py: the same grid,
/// geometry, jets and gas, step `dt` (s; the fixed step, or with a Courant-limited step its
/// largest), end time `end` (s, fields written once at the end), `n_procs` ranks, and the
/// case's `max_courant` (OpenFOAM's maxCo where the step is Courant-limited; unused with
/// `--fixed-dt`).
pub fn openfoam_scene(case: &FluidCase, dt: f64, end: f64, n_procs: usize) -> String {
    let g = &case.grid;
    let mut t = format!(
        "# jetbed bench fluid: the native benchmark's case for the OpenFOAM side\n\
         [fluid]\ndensity = {:e}\nviscosity = {:e}\nsuperficial_velocity = {:e}\n\
         gravity = [{:e}, {:e}, {:e}]\nend_time = {:e}\ndt = {:e}\nmax_courant = {:e}\n\
         write_interval = {:e}\nn_procs = {n_procs}\n\n[fluid.grid]\n\
         origin = [{:e}, {:e}, {:e}]\ndx = {:e}\ncells = [{}, {}, {}]\n\n[fluid.geometry]\n\
         kind = \"jet_bed\"\n",
        case.density,
        case.viscosity,
        case.superficial_velocity,
        case.gravity[0],
        case.gravity[1],
        case.gravity[2],
        end,
        dt,
        case.max_courant,
        end,
        g.origin[0],
        g.origin[1],
        g.origin[2],
        g.dx,
        g.cells[0],
        g.cells[1],
        g.cells[2],
    );
    if let Some(w) = case.geometry.width {
        t += &format!("width = {w:e}\n");
    }
    if let Some(b) = case.geometry.max_depth {
        t += &format!("max_depth = {b:e}\n");
    }
    if let Some(j) = &case.jets {
        let model = match j.model {
            JetModel::Eb => "EB",
            JetModel::Flow => "flow",
            JetModel::None => "none",
        };
        t += &format!(
            "\n[fluid.jets]\nmodel = \"{model}\"\ndiameter = {:e}\nvelocity = {:e}\n\
             left_elevation = {:e}\nright_elevation = {:e}\ndepth = {:e}\n",
            j.diameter, j.velocity, j.left_elevation, j.right_elevation, j.depth
        );
        if let Some(d) = j.duct_edge {
            t += &format!("duct_edge = {d:e}\n");
        }
    }
    if let Some(m) = &case.monitors {
        t += &format!(
            "\n[fluid.monitors]\npressure_tap_elevation = {:e}\n",
            m.pressure_tap_elevation
        );
    }
    t
}
