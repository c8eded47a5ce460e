//! Interpolation: exact for linear fields away from walls, a convex combination of fluid-cell
//! values near walls (covered-cell values never leak in), and the adjoint of deposition.
//!
//! References: trilinear interpolation reproduces polynomials of degree 1 per axis (an identity);
//! the adjoint identity sum_p V_p beta_p u(x_p) = sum_c beta_c V_f,c u_c holds because both use
//! the same weights. Tolerances are relative, 1e-12: rounding of sums of 8 products.

// Index loops over the three vector components read closer to the formulas here.
#![allow(clippy::needless_range_loop)]

use coupling::{
    CouplingGrid, DemFields, DepositOptions, Depositor, DragWeights, FluidFieldsView,
    GasAtParticle, Interpolator, Kernel, Particles,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn linear_fields(g: &CouplingGrid, a: [[f64; 4]; 6]) -> Vec<f64> {
    let n = g.n_cells();
    let mut data = vec![0.0; 6 * n];
    for c in 0..n {
        let [i, j, k] = g.ijk(c);
        let x = g.cell_centre(i, j, k);
        for (comp, co) in a.iter().enumerate() {
            data[comp * n + c] = co[0] + co[1] * x[0] + co[2] * x[1] + co[3] * x[2];
        }
    }
    data
}

const COEFFS: [[f64; 4]; 6] = [
    [0.3, 2.0, -1.0, 0.5],
    [-1.2, 0.1, 7.0, -3.0],
    [0.0, -4.0, 0.25, 9.0],
    [100.0, 1e3, -2e3, 5e2],
    [-9.81e3, 3.0, 4.0, -5.0],
    [1.0, 0.0, 0.0, 1e4],
];

#[test]
fn exact_for_linear_fields_away_from_walls() {
    let dx = 0.01;
    let g = CouplingGrid::all_fluid([0.1, -0.2, 0.0], dx, [9, 7, 11]).unwrap();
    let data = linear_fields(&g, COEFFS);
    let view = FluidFieldsView::new(g.n_cells(), &data).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    // Positions at least half a cell inside the grid, so all 8 stencil centres exist.
    let o = g.origin();
    let pos: Vec<[f64; 3]> = (0..2000)
        .map(|_| {
            let mut x = [0.0; 3];
            for a in 0..3 {
                let len = g.counts()[a] as f64 * dx;
                x[a] = o[a] + rng.gen_range(0.5 * dx..len - 0.5 * dx);
            }
            x
        })
        .collect();
    let radii = vec![5e-4; pos.len()];
    let mut out = vec![GasAtParticle::default(); pos.len()];
    Interpolator::new(Kernel::Trilinear)
        .interpolate(&g, &view, None, &pos, &radii, &mut out)
        .unwrap();
    for (p, x) in pos.iter().enumerate() {
        for (comp, co) in COEFFS.iter().enumerate() {
            let exact = co[0] + co[1] * x[0] + co[2] * x[1] + co[3] * x[2];
            let scale = co.iter().map(|v| v.abs()).sum::<f64>();
            let got = if comp < 3 {
                out[p].u_g[comp]
            } else {
                out[p].grad_p[comp - 3]
            };
            assert!(
                approx::abs_diff_eq!(got, exact, epsilon = 1e-12 * scale),
                "particle {p} comp {comp}: {got} vs {exact}"
            );
        }
    }
}

#[test]
fn covered_cells_never_leak_into_particles() {
    // Wall at y = 0.0237 (cells j <= 1 covered, j = 2 cut). Covered cells carry 1e30.
    let (o, dx, counts) = ([0.0; 3], 0.01, [6, 8, 5]);
    let g0 = CouplingGrid::all_fluid(o, dx, counts).unwrap();
    let frac: Vec<f64> = (0..g0.n_cells())
        .map(|c| ((g0.ijk(c)[1] as f64 * dx + dx - 0.0237) / dx).clamp(0.0, 1.0))
        .collect();
    let g = CouplingGrid::new(o, dx, counts, frac).unwrap();
    let mut data = linear_fields(&g, COEFFS);
    let n = g.n_cells();
    let mut lo = [f64::INFINITY; 6];
    let mut hi = [f64::NEG_INFINITY; 6];
    for c in 0..n {
        for comp in 0..6 {
            if g.is_fluid(c) {
                lo[comp] = lo[comp].min(data[comp * n + c]);
                hi[comp] = hi[comp].max(data[comp * n + c]);
            } else {
                data[comp * n + c] = 1e30;
            }
        }
    }
    let view = FluidFieldsView::new(n, &data).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let pos: Vec<[f64; 3]> = (0..1000)
        .map(|_| {
            [
                rng.gen_range(0.0..0.06),
                rng.gen_range(0.0..0.05),
                rng.gen_range(0.0..0.05),
            ]
        })
        .collect();
    let radii = vec![5e-4; pos.len()];
    let mut out = vec![GasAtParticle::default(); pos.len()];
    Interpolator::new(Kernel::Trilinear)
        .interpolate(&g, &view, None, &pos, &radii, &mut out)
        .unwrap();
    for o in &out {
        for comp in 0..6 {
            let v = if comp < 3 {
                o.u_g[comp]
            } else {
                o.grad_p[comp - 3]
            };
            let tol = 1e-12 * (hi[comp].abs() + lo[comp].abs());
            assert!(
                v >= lo[comp] - tol && v <= hi[comp] + tol,
                "comp {comp}: {v}"
            );
        }
    }
}

#[test]
fn interpolation_is_the_adjoint_of_deposition() {
    let (o, dx, counts) = ([0.0; 3], 0.01, [6, 8, 5]);
    let g0 = CouplingGrid::all_fluid(o, dx, counts).unwrap();
    let frac: Vec<f64> = (0..g0.n_cells())
        .map(|c| ((g0.ijk(c)[1] as f64 * dx + dx - 0.0237) / dx).clamp(0.0, 1.0))
        .collect();
    let g = CouplingGrid::new(o, dx, counts, frac).unwrap();
    let n = g.n_cells();
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let np = 500;
    let x: Vec<[f64; 3]> = (0..np)
        .map(|_| {
            [
                rng.gen_range(0.0..0.06),
                rng.gen_range(0.0..0.08),
                rng.gen_range(0.0..0.05),
            ]
        })
        .collect();
    let r = vec![4e-4; np];
    let u = vec![[0.0; 3]; np];
    let b: Vec<f64> = (0..np).map(|_| rng.gen_range(1e3..1e4)).collect();
    let data: Vec<f64> = (0..6 * n).map(|_| rng.gen_range(-1.0..1.0)).collect();
    let view = FluidFieldsView::new(n, &data).unwrap();
    let mut dep = Depositor::new(&g);
    let mut f = DemFields::new(n);
    let opts = DepositOptions {
        kernel: Kernel::Trilinear,
        max_solid_fraction: 0.7,
    };
    let rep = dep
        .deposit(
            &g,
            &Particles {
                positions: &x,
                radii: &r,
                velocities: &u,
                beta: DragWeights::Beta(&b),
            },
            &opts,
            &mut f,
        )
        .unwrap();
    assert_eq!(
        rep.overfull_cells, 0,
        "adjointness holds only without redistribution"
    );
    let mut out = vec![GasAtParticle::default(); np];
    Interpolator::new(Kernel::Trilinear)
        .interpolate(&g, &view, None, &x, &r, &mut out)
        .unwrap();
    let mut lhs = 0.0;
    let mut scale = 0.0;
    for p in 0..np {
        let vb = 4.0 / 3.0 * std::f64::consts::PI * r[p].powi(3) * b[p];
        lhs += vb * out[p].u_g[0];
        scale += vb;
    }
    let rhs: f64 = (0..n)
        .map(|c| f.beta()[c] * g.fluid_volume(c) * data[c])
        .sum();
    assert!(
        approx::abs_diff_eq!(lhs, rhs, epsilon = 1e-12 * scale),
        "{lhs} vs {rhs}"
    );
}
