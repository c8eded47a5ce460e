//! Uniform gas flow through a fixed particle bed of known eps_g and beta, against the analytic
//! momentum balance; and the d(eps_g)/dt term of continuity against the exact volume balance.
//!
//! Column: box of 5 x 50 x 5 cells (dx = 2 mm, height H = 0.1 m), free-slip side walls, uniform
//! superficial inflow U at y = 0, pressure outlet p = 0 at y = H; eps_g = 0.4, beta = 5000
//! kg/(m^3 s), u_p = 0 (the fixed-bed scene of the OpenFOAM side, scenes/fluid_only/
//! fixed_bed_column.toml). Steady state: by continuity the interstitial velocity is u = U/eps
//! everywhere; Model A's momentum balance with du/dt = 0, u.grad u = 0 (uniform), no shear (slip
//! walls, uniform profile) reads
//!   0 = -eps dp/dy - eps rho g + beta (0 - U/eps)
//! so dp/dy = -(beta U / eps^2 + rho g) and the pressure drop from the inlet plane to the outlet is
//!   dp = p(0) - p(H) = (beta U / eps^2 + rho g) H.
//! The discrete scheme is exact for uniform fields and a linear pressure, so the only error is
//! the pressure solver's residual (tolerance 1e-12 here) and rounding: tolerance 1e-6 relative,
//! as the issue asks.

use fluid::geometry::{Geometry, LevelSet};
use fluid::solver::{Boundaries, FaceBc, FluidParams, ParticleFields, Solver};

fn column(u_in: f64) -> Solver {
    let counts = [5, 50, 5];
    let geom = Geometry::new(&LevelSet::All, [0.0; 3], 0.002, counts).unwrap();
    let bounds = Boundaries {
        sides: [
            [FaceBc::Slip, FaceBc::Slip],
            [FaceBc::Inflow(u_in), FaceBc::Outlet],
            [FaceBc::Slip, FaceBc::Slip],
        ],
        patches: vec![],
        wall_inflows: vec![],
    };
    let mut params = FluidParams::air();
    params.pressure_tolerance = 1e-12;
    Solver::new(geom, bounds, params).unwrap()
}

#[test]
fn fixed_bed_pressure_drop_matches_momentum_balance() {
    let (u_in, eps, beta) = (0.5, 0.4, 5000.0);
    let mut s = column(u_in);
    let n = s.geom.n_cells();
    let e = vec![eps; n];
    let b = vec![beta; n];
    let z = vec![0.0; n];
    s.set_eps(&e).unwrap();
    let pf = ParticleFields {
        eps_g: &e,
        beta: &b,
        beta_up: [&z, &z, &z],
    };
    for _ in 0..40 {
        let dt = s.stable_dt();
        s.step(dt, &pf).unwrap();
    }
    let rho = s.params.density;
    let g = 9.81;
    let h = 0.1;
    let exact = (beta * u_in / (eps * eps) + rho * g) * h;
    let mon = fluid::monitors::Monitors::new(&s, 0.05);
    let got = mon.inlet_pressure(&s);
    let rel = (got - exact).abs() / exact;
    println!("fixed bed: dp = {got} Pa, analytic {exact} Pa, rel {rel:e}");
    assert!(rel < 1e-6, "dp {got} vs {exact} (rel {rel:e})");
    for c in 0..n {
        let rel_u = (s.state.u[1][c] - u_in / eps).abs() / (u_in / eps);
        assert!(rel_u < 1e-9, "cell {c}: u_y = {}", s.state.u[1][c]);
    }
}

/// eps_g rises at a uniform rate r (particles leave every cell alike): the gas volume held in the
/// column grows by r V per second, so continuity d(eps)/dt + div(eps u) = 0 integrated over the
/// column gives the outlet volume flow Q_out = U A - r V exactly (A the cross-section, V the
/// column volume). Tolerance 1e-9 relative: the pressure solver's tolerance is 1e-12.
#[test]
fn d_eps_dt_enters_continuity() {
    let u_in = 0.5;
    let mut s = column(u_in);
    let n = s.geom.n_cells();
    let z = vec![0.0; n];
    let b = vec![1000.0; n];
    let mut eps = 0.45;
    let rate = 2.0; // 1/s, eps_g increases (particles leave): gas accumulates, outflow falls
    s.set_eps(&vec![eps; n]).unwrap();
    let area = 0.01 * 0.01;
    let vol = area * 0.1;
    for _ in 0..10 {
        let dt = 1e-4;
        eps += rate * dt;
        let e = vec![eps; n];
        let pf = ParticleFields {
            eps_g: &e,
            beta: &b,
            beta_up: [&z, &z, &z],
        };
        let st = s.step(dt, &pf).unwrap();
        assert!(st.continuity_residual < 1e-9, "{st:?}");
        let q_out = fluid::monitors::outlet_flow(&s);
        let exact = u_in * area - rate * vol;
        let rel = (q_out - exact).abs() / exact;
        assert!(rel < 1e-9, "outlet flow {q_out} vs {exact} (rel {rel:e})");
    }
}
