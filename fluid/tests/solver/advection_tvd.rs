//! Order and boundedness of the advection schemes, against the exact solution of a profile
//! carried by a uniform flow.
//!
//! Set-up: a periodic box `L x dx x dx` (L = 0.1 m, one cell across y and z), uniform gas
//! velocity `u_x = U = 1 m/s`, no gravity, no particles, and a transverse velocity profile
//! `u_y(x, 0) = f(x)`. Then `u_x = U`, `p = const` and
//! `u_y(x, t) = sum_k f_k exp(-nu k^2 t) e^{ik(x - U t)}` solve the incompressible Navier-Stokes
//! equations exactly (`u . grad u_y = U d_x u_y`, `div u = 0`): the profile is translated and
//! each Fourier mode decays viscously. This is the reference; nothing in it comes from the
//! solver.
//!
//! 1. Smooth profile `f = A sin(2 pi x / L)` advected over one period (t = L/U), step from
//!    `stable_dt` rounded down so that a whole number of steps ends at t = L/U. Error: mean of
//!    |u_y - exact| / A over the cells (L1) and the largest (max norm), on nx = 32, 64, 128 cells
//!    (0.8 ... 3.1 mm). Requirement: observed L1 order > 1.8 between successive grids
//!    for the TVD scheme with the van Leer (default) and Koren limiters (second order; the limiter clips the two extrema to first order over
//!    O(1) cells, which costs the max norm more than the L1 norm, so the max norm is printed,
//!    not asserted). The upwind scheme is run too, as a check that the test can tell the
//!    orders apart: its observed order must be below 1.2 (first order).
//! 2. Step profile (`u_y = 1 m/s` on a quarter of the period, 0 elsewhere) advected over half a
//!    period: every step must keep `min u_y >= 0` and `max u_y <= 1` to within 1e-12 m/s
//!    (the rounding of sums of ~1 m/s terms plus the 1e-10 relative pressure tolerance acting
//!    on a pressure increment that is zero in the exact solution), i.e. no new extrema (TVD),
//!    and the total variation must not grow by more than 1e-12 m/s per step, at the default
//!    step and up to the scheme's positivity limit (Courant 0.5 along x); at twice the limit
//!    the total variation must grow (the check can fail).
//!
//! Measured (this machine, under load; the test takes ~2.5 s): van Leer L1 error 3.20e-2,
//! 8.48e-3, 1.95e-3 (orders 1.92, 2.12; max norm 1.46, 1.59); Koren 1.26e-2, 2.50e-3,
//! 4.12e-4 (2.33, 2.60); minmod 1.62, 1.86; upwind 0.86, 0.89 (L1 error 5.5e-2 at nx = 128,
//! 28x the van Leer error). Step: no new
//! extrema at all (min 0, max 1 exactly), largest TV growth per step 1.3e-15 m/s (rounding).

use fluid::case::CaseSolver;
use fluid::geometry::{Geometry, LevelSet};
use fluid::solver::{Advection, Boundaries, FaceBc, FluidParams, GasOnly, Limiter, Solver};

const L: f64 = 0.1;
const U: f64 = 1.0;
const RHO: f64 = 1.2;
const MU: f64 = 1.8e-5;

fn solver(nx: usize, scheme: Advection, profile: impl Fn(f64) -> f64) -> Solver {
    solver_at(nx, scheme, 0.5, profile)
}

/// As [`solver`] with the time-step fraction `cfl` of the scheme's positivity limit.
fn solver_at(nx: usize, scheme: Advection, cfl: f64, profile: impl Fn(f64) -> f64) -> Solver {
    let dx = L / nx as f64;
    let geom = Geometry::new(&LevelSet::All, [0.0; 3], dx, [nx, 1, 1]).unwrap();
    let bounds = Boundaries {
        sides: [[FaceBc::Periodic; 2]; 3],
        patches: vec![],
        wall_inflows: vec![],
    };
    let params = FluidParams {
        density: RHO,
        viscosity: MU,
        gravity: [0.0; 3],
        cfl,
        dt_max: 1.0,
        pressure_tolerance: 1e-10,
    };
    let mut s = Solver::new(geom, bounds, params).unwrap();
    s.advection = scheme;
    for i in 0..nx {
        let x = (i as f64 + 0.5) * dx;
        s.state.u[0][i] = U;
        s.state.u[1][i] = profile(x);
    }
    for f in s.state.uf[0].iter_mut() {
        *f = U;
    }
    s
}

/// Runs `s` to time `t_end` with equal steps no longer than `stable_dt`, calling `each` after
/// every step.
fn advance(s: &mut Solver, t_end: f64, mut each: impl FnMut(&Solver)) -> usize {
    let n = s.geom.n_cells();
    let gas = GasOnly::new(n);
    let pf = gas.fields();
    let steps = (t_end / s.stable_dt()).ceil() as usize;
    let dt = t_end / steps as f64;
    for _ in 0..steps {
        s.step(dt, &pf).unwrap();
        each(s);
    }
    steps
}

/// (L1, max) error of the sine profile after one period, relative to the amplitude.
fn sine_error(nx: usize, scheme: Advection) -> (f64, f64) {
    let a = 0.1; // m/s
    let k = 2.0 * std::f64::consts::PI / L;
    let mut s = solver(nx, scheme, |x| a * (k * x).sin());
    let t_end = L / U;
    let steps = advance(&mut s, t_end, |_| {});
    let decay = (-(MU / RHO) * k * k * t_end).exp();
    let dx = L / nx as f64;
    let (mut e1, mut emax) = (0.0, 0.0f64);
    for i in 0..nx {
        let x = (i as f64 + 0.5) * dx;
        let exact = a * decay * (k * (x - U * t_end)).sin();
        let e = (s.state.u[1][i] - exact).abs() / a;
        e1 += e / nx as f64;
        emax = emax.max(e);
    }
    println!("{scheme:?} nx = {nx}: {steps} steps, L1 error {e1:.3e}, max error {emax:.3e}");
    (e1, emax)
}

fn orders(scheme: Advection) -> Vec<f64> {
    let grids = [32usize, 64, 128];
    let e: Vec<(f64, f64)> = grids.iter().map(|&n| sine_error(n, scheme)).collect();
    let mut o = vec![];
    for w in 0..2 {
        let o1 = (e[w].0 / e[w + 1].0).log2();
        let om = (e[w].1 / e[w + 1].1).log2();
        println!(
            "{scheme:?} observed order {} -> {}: L1 {o1:.2}, max {om:.2}",
            grids[w],
            grids[w + 1]
        );
        o.push(o1);
    }
    o
}

#[test]
fn tvd_second_order_on_smooth_profile() {
    for lim in [Limiter::VanLeer, Limiter::Koren] {
        let o = orders(Advection::Tvd(lim));
        for v in o {
            assert!(v > 1.8, "{lim:?}: observed L1 order {v:.2} <= 1.8");
        }
    }
    // minmod clips every extremum hardest (measured 1.62 on the coarse pair): printed only.
    orders(Advection::Tvd(Limiter::Minmod));
    let o = orders(Advection::Upwind);
    assert!(
        o[1] < 1.2,
        "upwind observed order {:.2}: the test does not separate the orders",
        o[1]
    );
}

/// Step profile advected over half a period at the fraction `cfl` of the positivity limit
/// (Courant number `cfl / 2`): (steps, min, max - 1, largest total-variation growth per step).
fn step_profile(lim: Limiter, cfl: f64) -> (usize, f64, f64, f64) {
    let nx = 64;
    let mut s = solver_at(nx, Advection::Tvd(lim), cfl.min(1.0), |x| {
        if x > 0.25 * L && x < 0.5 * L {
            1.0
        } else {
            0.0
        }
    });
    // beyond the limit Solver::new refuses: set the fraction afterwards
    s.params.cfl = cfl;
    let tv = |s: &Solver| -> f64 {
        (0..nx)
            .map(|i| (s.state.u[1][(i + 1) % nx] - s.state.u[1][i]).abs())
            .sum()
    };
    let mut tv_prev = tv(&s);
    let (mut lo, mut hi, mut tv_growth) = (0.0f64, 1.0f64, 0.0f64);
    let steps = advance(&mut s, 0.5 * L / U, |s| {
        for &v in &s.state.u[1] {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        let t = tv(s);
        tv_growth = tv_growth.max(t - tv_prev);
        tv_prev = t;
    });
    (steps, lo, hi - 1.0, tv_growth)
}

/// The step's Courant number here: `stable_dt` sums `|u_x| + |u_y|` (2 m/s in the step) while
/// only `u_x` (1 m/s) advects, so the Courant number along x is `cfl / 4`. At the default
/// fraction (0.5: x-Courant 0.125), at the fraction 1 (what `[fluid.native] courant_number =
/// 0.5` gives in general) and at 2 (x-Courant 0.5, the positivity limit of the scheme in one
/// dimension) the TVD scheme makes no new extrema and does not raise the total variation; at
/// x-Courant 1 (fraction 4) the van Leer and Koren limiters do, so the limit is real and this
/// test can tell.
#[test]
fn tvd_no_new_extrema_on_step() {
    for lim in [Limiter::VanLeer, Limiter::Koren, Limiter::Minmod] {
        for cfl in [0.5, 1.0, 2.0] {
            let (steps, lo, over, tv_growth) = step_profile(lim, cfl);
            println!(
                "{lim:?} at x-Courant {}: {steps} steps, min {lo:.3e}, max - 1 {over:.3e}, largest TV growth per step {tv_growth:.3e}",
                cfl / 4.0
            );
            assert!(lo >= -1e-12, "{lim:?}, {cfl}: new minimum {lo:e}");
            assert!(over <= 1e-12, "{lim:?}, {cfl}: new maximum 1 + {over:e}");
            assert!(
                tv_growth <= 1e-12,
                "{lim:?}, {cfl}: total variation grew by {tv_growth:e}"
            );
        }
    }
    for lim in [Limiter::VanLeer, Limiter::Koren] {
        let (_, _, _, tv_growth) = step_profile(lim, 4.0);
        println!("{lim:?} at x-Courant 1: largest TV growth per step {tv_growth:.3e}");
        assert!(
            tv_growth > 1e-6,
            "{lim:?}: at twice the positivity limit the total variation did not grow: the test \
             cannot tell"
        );
    }
}

/// The text of scenes/fluid_only/jetbed_coarse.toml with `extra` lines at the top of its
/// `[fluid.native]` table.
fn coarse_case_with(extra: &str) -> String {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenes/fluid_only/jetbed_coarse.toml"
    ))
    .unwrap();
    // the extra keys merged into [fluid.native] through the toml crate
    let mut t: toml::Table = text.parse().unwrap();
    let native = t["fluid"]["native"].as_table_mut().unwrap();
    native.extend(extra.parse::<toml::Table>().unwrap());
    toml::to_string(&t).unwrap()
}

/// `[fluid.native] courant_number`: the native step's Courant number in place of the shared
/// `max_courant` (a fraction of the positivity limit there): the solver's fraction is the
/// number times the scheme's factor, and values beyond the scheme's limit are refused naming
/// the key and the range.
#[test]
fn courant_number_key() {
    let params = |extra: &str| {
        fluid::case::FluidCase::from_str(&coarse_case_with(extra))
            .unwrap()
            .params()
    };
    let shared = fluid::case::FluidCase::from_str(&coarse_case_with(""))
        .unwrap()
        .max_courant;
    assert_eq!(params("").unwrap().cfl, shared);
    assert_eq!(params("courant_number = 0.5").unwrap().cfl, 1.0);
    assert_eq!(params("courant_number = 0.2").unwrap().cfl, 0.4);
    assert_eq!(
        params("advection = \"upwind\"\ncourant_number = 0.9")
            .unwrap()
            .cfl,
        0.9
    );
    for (extra, allowed) in [
        ("courant_number = 0.6", "(0, 0.5]"),
        ("courant_number = 0.0", "(0, 0.5]"),
        ("advection = \"upwind\"\ncourant_number = 1.2", "(0, 1]"),
    ] {
        let e = params(extra).unwrap_err().to_string();
        assert!(
            e.contains("fluid.native.courant_number") && e.contains(allowed),
            "{extra}: {e}"
        );
        println!("{extra}: {e}");
    }
}

/// `[fluid.native] advection` / `limiter`: default, each allowed value, and errors that name the
/// key and the allowed values.
#[test]
fn advection_keys_of_the_scene() {
    let scheme = |extra: &str| {
        fluid::case::FluidCase::from_str(&coarse_case_with(extra)).map(|c| c.advection())
    };
    assert_eq!(scheme("").unwrap(), Advection::Tvd(Limiter::VanLeer));
    assert_eq!(scheme("advection = \"upwind\"").unwrap(), Advection::Upwind);
    assert_eq!(
        scheme("advection = \"tvd\"\nlimiter = \"koren\"").unwrap(),
        Advection::Tvd(Limiter::Koren)
    );
    assert_eq!(
        scheme("limiter = \"minmod\"").unwrap(),
        Advection::Tvd(Limiter::Minmod)
    );
    // unknown values are refused by the scene's parser (the message quotes the line with the
    // key and lists the allowed values); a limiter without TVD by the scene's checks
    for (extra, key, allowed) in [
        ("advection = \"central\"", "advection", "`tvd` or `upwind`"),
        ("limiter = \"superbee\"", "limiter", "`minmod`"),
        (
            "advection = \"upwind\"\nlimiter = \"koren\"",
            "fluid.native.limiter",
            "\"tvd\"",
        ),
    ] {
        let e = scheme(extra).unwrap_err().to_string();
        assert!(e.contains(key) && e.contains(allowed), "{extra}: {e}");
        println!("{extra}: {e}");
    }
    // the solver built from the scene uses the scheme
    let c = fluid::case::FluidCase::from_str(&coarse_case_with("advection = \"upwind\"")).unwrap();
    assert_eq!(c.build().unwrap().advection, Advection::Upwind);
}
