//! Cut cells down to a fluid volume fraction of 1e-4: the step stays stable and the gas mass is
//! conserved.
//!
//! Geometry: a column of 10 x 12 x 2 cells of 1 mm (z periodic), gas entering at y = 0 with a
//! superficial velocity of 0.5 m/s and leaving through the pressure outlet at the top, no-slip
//! side walls in x. An embedded planar wall, fluid where x < x_w, cuts the column:
//! * axis-aligned at x_w = (6 + f) dx for f = 1e-4, 1e-3, 1e-2, 0.1, 0.5 and 0.9, so the cells
//!   of column i = 6 hold exactly the fraction f (the geometry keeps cells down to its floor
//!   `KAPPA_MIN` = 1e-9 and closes smaller ones);
//! * tilted, x_w = (5 + 1e-4) dx + 0.25 y, so the fractions of the cut cells run over (0, 1)
//!   along y (the smallest, where the wall clips a cell's corner: 2e-8).
//!
//! The particle phase is prescribed: eps_g(x, t) = 0.65 + 0.25 sin(2 pi t / T + k . x) with
//! T = 40 steps, so the gas volume in the column changes every step. Over 120 steps at the
//! solver's stable time step, with the pressure solved to a relative residual of 1e-13:
//! * stable: every velocity and pressure finite, and max |u| below 3 times the largest
//!   interstitial inflow speed 0.5 / 0.4 m/s (the laminar column's peak is 1.5 times its mean;
//!   a cut-cell instability grows without bound);
//! * mass: per step, inflow - outflow - d/dt (sum_c kappa_c V eps_c) (the discrete continuity
//!   summed over the column: interior face fluxes cancel) relative to the inflow, below 1e-12.
//!
//! The pressure tolerance sets that balance: the global imbalance is the sum of the
//! projection's per-cell residuals, not a property of the cut cells (it is the same at every
//! fraction). Measured: at the default 1e-9 it is 2.7e-11 (f = 1e-4) and 3.8e-11 (tilted); at
//! 1e-13, 1.2e-13 to 2.3e-13. Each run prints its smallest fraction and worst imbalance, and
//! appends them with its wall time to target/validation/results.csv.

use crate::support::record;
use fluid::geometry::{Geometry, LevelSet, KAPPA_MIN};
use fluid::solver::{Boundaries, FaceBc, FluidParams, ParticleFields, Solver};
use std::f64::consts::PI;
use std::time::Instant;

const DX: f64 = 0.001;
const N: [usize; 3] = [10, 12, 2];
const U_IN: f64 = 0.5;
const EPS_MIN: f64 = 0.4;
const STEPS: usize = 120;
/// Period of the prescribed eps_g, steps.
const PERIOD: f64 = 40.0;
/// Relative residual of the pressure solve (see the module doc).
const PRESSURE_TOL: f64 = 1e-13;
/// Mass balance tolerance, relative to the inflow.
const MASS_TOL: f64 = 1e-12;

/// The prescribed gas fraction at cell `c` after `step` steps.
fn eps_at(c: usize, step: usize) -> f64 {
    let (i, j, k) = (c % N[0], (c / N[0]) % N[1], c / (N[0] * N[1]));
    let phase = 0.7 * i as f64 + 0.45 * j as f64 + PI * k as f64;
    0.65 + 0.25 * (2.0 * PI * step as f64 / PERIOD + phase).sin()
}

fn solver(wall: LevelSet, tolerance: f64) -> Solver {
    let geom = Geometry::new(&wall, [0.0; 3], DX, N).unwrap();
    let bounds = Boundaries {
        sides: [
            [FaceBc::Wall, FaceBc::Wall],
            [FaceBc::Inflow(U_IN), FaceBc::Outlet],
            [FaceBc::Periodic, FaceBc::Periodic],
        ],
        patches: vec![],
        wall_inflows: vec![],
    };
    let params = FluidParams {
        gravity: [0.0, -9.81, 0.0],
        pressure_tolerance: tolerance,
        ..FluidParams::air()
    };
    let mut s = Solver::new(geom, bounds, params).unwrap();
    let n = s.geom.n_cells();
    let eps0: Vec<f64> = (0..n).map(|c| eps_at(c, 0)).collect();
    s.set_eps(&eps0).unwrap();
    s
}

/// What a run measured.
struct Outcome {
    /// Smallest fluid fraction of a cut cell.
    kappa_min: f64,
    /// Largest |mass imbalance| of a step relative to the inflow.
    imbalance: f64,
    /// Largest |u| over the run, m/s.
    u_max: f64,
    /// Wall time, s.
    wall_s: f64,
}

fn run(wall: LevelSet, tolerance: f64) -> Outcome {
    let clock = Instant::now();
    let mut s = solver(wall, tolerance);
    let n = s.geom.n_cells();
    let vol = DX.powi(3);
    let kappa = s.geom.kappa.clone();
    let kappa_min = kappa
        .iter()
        .copied()
        .filter(|&k| k > 0.0 && k < 1.0)
        .fold(1.0, f64::min);
    let q_in = U_IN * s.geom.bottom_area();
    let zero = vec![0.0; n];
    let (mut imbalance, mut u_max) = (0.0f64, 0.0f64);
    for step in 1..=STEPS {
        let eps: Vec<f64> = (0..n).map(|c| eps_at(c, step)).collect();
        let gas_before: f64 = (0..n).map(|c| kappa[c] * vol * s.state.eps[c]).sum();
        let dt = s.stable_dt();
        s.step(
            dt,
            &ParticleFields {
                eps_g: &eps,
                beta: &zero,
                beta_up: [&zero, &zero, &zero],
            },
        )
        .unwrap_or_else(|e| panic!("step {step}: {e}"));
        let gas_after: f64 = (0..n).map(|c| kappa[c] * vol * s.state.eps[c]).sum();
        let q_out = fluid::monitors::outlet_flow(&s);
        let rel = (q_in - q_out - (gas_after - gas_before) / dt) / q_in;
        imbalance = imbalance.max(rel.abs());
        for c in (0..n).filter(|&c| kappa[c] > 0.0) {
            assert!(s.state.p[c].is_finite(), "step {step}: p[{c}] not finite");
            for a in 0..3 {
                let u = s.state.u[a][c];
                assert!(u.is_finite(), "step {step}: u[{a}][{c}] not finite");
                u_max = u_max.max(u.abs());
            }
        }
    }
    Outcome {
        kappa_min,
        imbalance,
        u_max,
        wall_s: clock.elapsed().as_secs_f64(),
    }
}

/// Checks and records a run; `kappa_ref` is the smallest fraction the geometry was built to
/// hold.
fn check(case: &str, o: &Outcome, kappa_ref: f64) {
    let u_bound = 3.0 * U_IN / EPS_MIN;
    println!(
        "{case}: smallest cut fraction {:.3e}, worst mass imbalance {:.3e} of the inflow, max |u| \
         {:.3} m/s (bound {u_bound:.3}), {STEPS} steps in {:.2} s",
        o.kappa_min, o.imbalance, o.u_max, o.wall_s
    );
    record(case, "kappa_min", kappa_ref, o.kappa_min, o.wall_s);
    record(case, "mass_imbalance_rel", 0.0, o.imbalance, o.wall_s);
    record(case, "u_max_m_s", u_bound, o.u_max, o.wall_s);
    assert!(
        o.imbalance < MASS_TOL,
        "{case}: imbalance {:.3e}",
        o.imbalance
    );
    assert!(o.u_max < u_bound, "{case}: max |u| {} m/s", o.u_max);
}

/// Fluid where x < x_w (a wall parallel to the column).
fn plane(x_w: f64) -> LevelSet {
    LevelSet::HalfSpace {
        point: [x_w, 0.0, 0.0],
        normal: [-1.0, 0.0, 0.0],
    }
}

#[test]
fn axis_aligned_walls_from_fraction_1e_4_to_0_9() {
    assert_eq!(KAPPA_MIN, 1e-9);
    for f in [1e-4, 1e-3, 1e-2, 0.1, 0.5, 0.9] {
        let o = run(plane((6.0 + f) * DX), PRESSURE_TOL);
        // the cut column holds exactly f (planar wall: the moments are exact)
        assert!(
            approx::abs_diff_eq!(o.kappa_min, f, epsilon = 1e-9 * f.max(1e-3)),
            "fraction {} for f = {f}",
            o.kappa_min
        );
        check(&format!("fluid_cut_cell_f{f:.0e}"), &o, f);
    }
}

#[test]
fn tilted_wall_through_every_fraction() {
    let wall = LevelSet::HalfSpace {
        point: [(5.0 + 1e-4) * DX, 0.0, 0.0],
        normal: [-1.0, 0.25, 0.0],
    };
    let o = run(wall, PRESSURE_TOL);
    assert!(o.kappa_min < 1e-4, "smallest fraction {}", o.kappa_min);
    check("fluid_cut_cell_tilted", &o, 1e-4);
}
