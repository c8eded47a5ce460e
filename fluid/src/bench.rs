//! The `fluid` benchmark: a single-phase jet into the semicircular bed (EB jets at 197 m/s, the
//! marginal condition's U = 0.5405 m/s, eps_g = 1, no particles) on a grid of about `cells`
//! cells with the paper's domain (Lx = 2 Lz, Ly = 4 Lz), timed over a number of steps after
//! warm-up steps. The figure is grid cells times steps per wall second, counting every cell of
//! the grid (covered ones too), as the coupling grid is what both sides share; the fluid-cell
//! figure is printed beside it. The OpenFOAM comparison on the same grid is a later step.

use crate::case::{
    FluidCase, GeometryCase, GeometryKind, GridCase, JetCase, JetModel, MonitorCase,
};
use crate::error::Result;
use crate::solver::ParticleFields;
use std::time::Instant;

/// Benchmark result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FluidBench {
    /// Grid cells.
    pub cells: usize,
    /// Cells holding fluid.
    pub fluid_cells: usize,
    /// Cell edge (m).
    pub dx: f64,
    /// Timed steps.
    pub steps: usize,
    /// Wall time of the timed steps (s).
    pub wall_s: f64,
    /// Grid cells times steps per second.
    pub cell_steps_per_s: f64,
    /// Mean pressure CG iterations per step.
    pub pressure_iterations: f64,
    /// Mean time step (s).
    pub dt: f64,
}

/// The jet-bed case with about `cells` grid cells (counts rounded to multiples of 4 for the
/// multigrid), EB jets.
pub fn jet_case(cells: usize) -> FluidCase {
    let lz = 0.16416;
    let l = [2.0 * lz, 4.0 * lz, lz];
    let dx = (l[0] * l[1] * l[2] / cells as f64).cbrt();
    let c = |len: f64| (((len / dx) / 4.0).round().max(1.0) as usize) * 4;
    let counts = [c(l[0]), c(l[1]), c(l[2])];
    let dx = l[2] / counts[2] as f64;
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
        native: None,
        inlet_ramp: None,
    }
}

/// Runs the benchmark: `warmup` untimed steps, then `steps` timed ones.
///
/// # Errors
/// Solver errors.
pub fn bench_fluid(cells: usize, warmup: usize, steps: usize) -> Result<FluidBench> {
    let case = jet_case(cells);
    let mut s = case.build()?;
    let n = s.geom.n_cells();
    let one = vec![1.0; n];
    let zero = vec![0.0; n];
    let pf = ParticleFields {
        eps_g: &one,
        beta: &zero,
        beta_up: [&zero, &zero, &zero],
    };
    for _ in 0..warmup {
        let dt = s.stable_dt();
        s.step(dt, &pf)?;
    }
    let t0 = Instant::now();
    let (mut its, mut dts) = (0usize, 0.0);
    for _ in 0..steps {
        let dt = s.stable_dt();
        let st = s.step(dt, &pf)?;
        its += st.pressure.iterations;
        dts += dt;
    }
    let wall = t0.elapsed().as_secs_f64();
    Ok(FluidBench {
        cells: n,
        fluid_cells: s.geom.kappa.iter().filter(|&&k| k > 0.0).count(),
        dx: s.geom.dx,
        steps,
        wall_s: wall,
        cell_steps_per_s: n as f64 * steps as f64 / wall,
        pressure_iterations: its as f64 / steps.max(1) as f64,
        dt: dts / steps.max(1) as f64,
    })
}
