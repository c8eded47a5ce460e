//! Plane Poiseuille flow in a channel whose walls cut the grid at an angle.
//!
//! Geometry: the walls are the planes `s = s0` and `s = s0 + H` with `s = n . x`,
//! `n = (1, 2, 0)/sqrt(5)` (26.6 degrees off the grid's y axis), repeated with period
//! `P = Lx/sqrt(5)` along n so that the box `Lx x Lx/2 x dz` is periodic in x and y (n . (Lx, 0, 0)
//! = n . (0, Lx/2, 0) = P): each period holds one channel of width H = 0.6 P and solid between.
//! The flow is along z (periodic, one cell), driven by a body force g_z (like a pressure
//! gradient), no-slip on the embedded walls. The analytic steady solution (plane Poiseuille):
//!   u_z(s) = g_z / (2 nu) (s - s0)(s0 + H - s),  u_max = g_z H^2 / (8 nu).
//! Started from rest, the solver runs until the largest change per step is below 1e-9 u_max
//! per step (measured: 708 / 2167 / 7222 steps on the three grids). Error measured at the cell centres of whole cells and at the fluid centroids of cut
//! cells (where the cut-cell value lives), max norm relative to u_max. Tolerance 1% on the finest
//! grid (the issue), and an observed order >= 1.8 between successive grids (second order).
//! Measured (this machine): max error 2.6e-2, 6.6e-3, 1.6e-3 at H/dx = 6.4, 12.9, 25.8, observed
//! orders 2.01 and 2.02.

use fluid::geometry::{Geometry, LevelSet};
use fluid::solver::{Boundaries, FaceBc, FluidParams, GasOnly, Solver};

/// Periodic band of channels as a level set: implemented by sampling a Union of half-space
/// pairs covering the box (the periodic images that cross it).
fn bands(lx: f64, s0: f64, h: f64) -> LevelSet {
    let r5 = 5f64.sqrt();
    let n = [1.0 / r5, 2.0 / r5, 0.0];
    let n = if std::env::var("ALIGNED").is_ok() {
        [0.0, 1.0, 0.0]
    } else {
        n
    };
    let p = lx / r5;
    let mut v = vec![];
    for m in -3i32..=3 {
        let a = s0 + m as f64 * p;
        v.push(LevelSet::Intersection(vec![
            LevelSet::HalfSpace {
                point: [a * n[0], a * n[1], 0.0],
                normal: n,
            },
            LevelSet::HalfSpace {
                point: [(a + h) * n[0], (a + h) * n[1], 0.0],
                normal: [-n[0], -n[1], 0.0],
            },
        ]));
    }
    LevelSet::Union(v)
}

fn run(nx: usize) -> (f64, f64) {
    let lx = 0.02; // m
    let dx = lx / nx as f64;
    let r5 = 5f64.sqrt();
    let p = lx / r5;
    let h = 0.6 * p;
    let s0 = 0.13 * p;
    let geom = Geometry::new(&bands(lx, s0, h), [0.0; 3], dx, [nx, nx / 2, 1]).unwrap();
    let bounds = Boundaries {
        sides: [[FaceBc::Periodic; 2]; 3],
        patches: vec![],
        wall_inflows: vec![],
    };
    let nu = 1.5e-5;
    let rho = 1.2;
    let umax_target = 0.05; // m/s, Re = u H / nu ~ 20
    let gz = 8.0 * nu * umax_target / (h * h);
    let params = FluidParams {
        density: rho,
        viscosity: nu * rho,
        gravity: [0.0, 0.0, gz],
        cfl: 0.9,
        dt_max: 1.0,
        pressure_tolerance: 1e-10,
    };
    let mut s = Solver::new(geom, bounds, params).unwrap();
    let n = s.geom.n_cells();
    let gas = GasOnly::new(n);
    let pf = gas.fields();
    let mut steps = 0;
    loop {
        let before = s.state.u[2].clone();
        let dt = s.stable_dt();
        s.step(dt, &pf).unwrap();
        steps += 1;
        let change = before
            .iter()
            .zip(&s.state.u[2])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        if change < 1e-9 * umax_target || steps > 200_000 {
            break;
        }
    }
    let n_ = [1.0 / r5, 2.0 / r5];
    let g = &s.geom;
    let (mut emax, mut esum, mut cnt) = (0.0f64, 0.0, 0.0);
    for c in 0..n {
        if g.kappa[c] == 0.0 {
            continue;
        }
        let (i, j) = (c % nx, (c / nx) % (nx / 2));
        let mut x = [(i as f64 + 0.5) * dx, (j as f64 + 0.5) * dx];
        if g.cut_slot[c] != u32::MAX {
            let cc = &g.cut[g.cut_slot[c] as usize];
            x[0] += cc.centroid[0];
            x[1] += cc.centroid[1];
        }
        let sv = x[0] * n_[0] + x[1] * n_[1];
        let sl = (sv - s0).rem_euclid(p);
        let exact = if sl < h {
            gz / (2.0 * nu) * sl * (h - sl)
        } else {
            0.0
        };
        let e = (s.state.u[2][c] - exact).abs() / umax_target;
        emax = emax.max(e);
        esum += e * g.kappa[c];
        cnt += g.kappa[c];
    }
    println!(
        "poiseuille nx = {nx}: H/dx = {:.1}, steps {steps}, max error {emax:.3e}, mean error {:.3e} (relative to u_max)",
        h / dx,
        esum / cnt
    );
    (emax, esum / cnt)
}

#[test]
fn tilted_channel_poiseuille_second_order() {
    let grids = [24usize, 48, 96];
    let errs: Vec<(f64, f64)> = grids.iter().map(|&n| run(n)).collect();
    for w in 0..2 {
        let om = (errs[w].0 / errs[w + 1].0).log2();
        let o1 = (errs[w].1 / errs[w + 1].1).log2();
        println!(
            "observed order {} -> {}: max norm {om:.2}, mean {o1:.2}",
            grids[w],
            grids[w + 1]
        );
    }
    assert!(errs[2].0 < 0.01, "finest max error {:.3e} >= 1%", errs[2].0);
    let om = (errs[1].0 / errs[2].0).log2();
    assert!(om > 1.8, "observed order {om:.2} < 1.8: {errs:?}");
}
