//! The interior fast paths of the step's stages against their general paths on the same state.
//!
//! The stages "gradients" (cell gradient), "viscous" (wall and viscous terms), "advection"
//! (upwind and the three TVD limiters) and the continuity balance of the projection each have
//! an interior fast path that takes the general path's face terms from strides instead of the
//! neighbour and boundary look-ups. The reference is the general path ([`Path::General`], every
//! cell), which handles the domain sides, periodic wrap, cut cells and inflows; on the cells
//! where the fast path applies the two must give the same numbers.
//!
//! Grid: 16 x 10 x 14 cells of 1 cm holding an elliptic cylinder along y (semi-axes 6.5 and
//! 6 cm, centred in x-z), so there are cut cells, cells next to them, whole interior cells and
//! cells on the domain sides; y is periodic (the general path wraps, the fast path must not be
//! used there). State: velocities, face velocities, pressure and two different eps fields from
//! a fixed pseudo-random sequence, so that every face term is non-zero and differs from its
//! neighbours'.
//!
//! Tolerances: the fast paths evaluate the same expressions in the same order, so they must
//! agree bit for bit, with one exception: with the implicit viscous term, the general path keeps
//! `vis - compact` explicit, where per face `vis` adds `K (du/dx)` and `compact` adds
//! `(K du)/dx` (`K = eps_f a_f A`), while the fast path (no offset corrections) keeps exactly 0.
//! The two products differ by at most 2 roundings each (relative 2 eps each, eps = f64 machine
//! epsilon), and each sum of 6 face terms adds at most 6 roundings of the running sum, so
//! `|vis - compact| <= 16 eps sum_f |K du/dx|` with margin; the explicit rate is that times
//! `nu / (eps_c kappa V)`. The test bounds `K <= A` (eps_f, a_f <= 1).

use fluid::geometry::{Geometry, LevelSet};
use fluid::solver::{Advection, Boundaries, FaceBc, FluidParams, Limiter, Solver};
use fluid::step::paths::ViscousTerms;
use fluid::step::Path;

const N: [usize; 3] = [16, 10, 14];
const DX: f64 = 0.01;

/// A deterministic sequence in [0, 1) (64-bit LCG, Knuth's MMIX constants).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn solver() -> Solver {
    let ls = LevelSet::EllipticCylinderY {
        cx: 0.08,
        cz: 0.07,
        a: 0.065,
        b: 0.06,
    };
    let geom = Geometry::new(&ls, [0.0; 3], DX, N).unwrap();
    let bounds = Boundaries {
        sides: [
            [FaceBc::Wall, FaceBc::Wall],
            [FaceBc::Periodic, FaceBc::Periodic],
            [FaceBc::Wall, FaceBc::Outlet],
        ],
        patches: vec![],
        wall_inflows: vec![],
    };
    let params = FluidParams {
        density: 1.2,
        viscosity: 1.8e-5,
        gravity: [0.0, 0.0, -9.81],
        cfl: 0.5,
        dt_max: 1.0,
        pressure_tolerance: 1e-10,
    };
    let mut s = Solver::new(geom, bounds, params).unwrap();
    let mut r = Lcg(12345);
    let n = s.geom.n_cells();
    for c in 0..n {
        if s.geom.kappa[c] > 0.0 {
            for m in 0..3 {
                s.state.u[m][c] = 2.0 * r.next() - 1.0;
            }
            s.state.p[c] = 100.0 * r.next();
            s.state.eps[c] = 0.4 + 0.6 * r.next();
        }
    }
    for a in 0..3 {
        for f in 0..s.state.uf[a].len() {
            if s.geom.aperture[a][f] > 0.0 {
                s.state.uf[a][f] = 2.0 * r.next() - 1.0;
            }
        }
    }
    s
}

/// The end-of-step eps: another field in [0.4, 1) (1 in covered cells).
fn eps_new(s: &Solver) -> Vec<f64> {
    let mut r = Lcg(777);
    s.geom
        .kappa
        .iter()
        .map(|&k| if k > 0.0 { 0.4 + 0.6 * r.next() } else { 1.0 })
        .collect()
}

/// Asserts two fields equal bit for bit, naming the first cell that is not.
fn assert_bitwise(what: &str, fast: &[f64], general: &[f64]) {
    assert_eq!(fast.len(), general.len());
    for (c, (a, b)) in fast.iter().zip(general).enumerate() {
        assert!(
            a.to_bits() == b.to_bits(),
            "{what}: cell {c}: fast {a:e} != general {b:e}"
        );
    }
}

/// Whole fluid cells whose 2-cell stencil lies inside the grid (the advection fast path), and
/// those of them with whole fluid face neighbours (the viscous fast path): both must be there,
/// and so must cells that only the general path handles.
#[test]
fn the_grid_has_both_kinds_of_cell() {
    let s = solver();
    let [nx, ny, nz] = N;
    let k = &s.geom.kappa;
    let (mut deep, mut plain, mut other) = (0, 0, 0);
    for c in 0..s.geom.n_cells() {
        let (i, j, kk) = (c % nx, (c / nx) % ny, c / (nx * ny));
        if k[c] == 0.0 {
            continue;
        }
        let inside =
            |m: usize| i >= m && i + m < nx && j >= m && j + m < ny && kk >= m && kk + m < nz;
        if inside(2) && k[c] == 1.0 {
            deep += 1;
        }
        let nbs = [c - 1, c + 1, c - nx, c + nx, c - nx * ny, c + nx * ny];
        if inside(1) && k[c] == 1.0 && nbs.iter().all(|&m| k[m] == 1.0) {
            plain += 1;
        } else {
            other += 1;
        }
    }
    let cut = k.iter().filter(|&&v| v > 0.0 && v < 1.0).count();
    assert!(
        deep > 50 && plain > 50 && other > 50 && cut > 20,
        "{deep} {plain} {other} {cut}"
    );
}

#[test]
fn cell_gradient_fast_equals_general() {
    let s = solver();
    let p = s.state.p.clone();
    let fast = s.cell_gradients_by(&p, Path::Fast);
    let general = s.cell_gradients_by(&p, Path::General);
    for m in 0..3 {
        assert_bitwise(&format!("grad p component {m}"), &fast[m], &general[m]);
    }
}

#[test]
fn advection_fast_equals_general() {
    let mut s = solver();
    let e = eps_new(&s);
    for scheme in [
        Advection::Upwind,
        Advection::Tvd(Limiter::VanLeer),
        Advection::Tvd(Limiter::Koren),
        Advection::Tvd(Limiter::Minmod),
    ] {
        s.advection = scheme;
        let u = s.state.u.clone();
        let fast = s.advection_rate_by(&u, &e, Path::Fast);
        let general = s.advection_rate_by(&u, &e, Path::General);
        for m in 0..3 {
            assert_bitwise(&format!("{scheme:?} rate {m}"), &fast[m], &general[m]);
        }
    }
}

#[test]
fn continuity_fast_equals_general() {
    let s = solver();
    let e = eps_new(&s);
    let fast = s.continuity_residual_by(&e, 1e-4, Path::Fast);
    let general = s.continuity_residual_by(&e, 1e-4, Path::General);
    assert_bitwise("continuity residual", &fast, &general);
}

/// The solver, the end-of-step eps and the "viscous" stage's outputs by the fast and the
/// general path, the viscous term implicit or not.
fn viscous_both(implicit: bool) -> (Solver, Vec<f64>, ViscousTerms, ViscousTerms) {
    let s = solver();
    let e = eps_new(&s);
    let fast = s.viscous_terms_by(&e, implicit, Path::Fast);
    let general = s.viscous_terms_by(&e, implicit, Path::General);
    (s, e, fast, general)
}

#[test]
fn viscous_explicit_fast_equals_general() {
    let (_, _, fast, general) = viscous_both(false);
    for m in 0..3 {
        assert_bitwise(&format!("lambda {m}"), &fast.lambda[m], &general.lambda[m]);
        assert_bitwise(&format!("rate {m}"), &fast.rate[m], &general.rate[m]);
    }
}

#[test]
fn viscous_implicit_fast_equals_general_to_rounding() {
    let (s, e, fast, general) = viscous_both(true);
    let [nx, ny, nz] = N;
    let nu = s.params.viscosity / s.params.density;
    let (area, vol) = (DX * DX, DX * DX * DX);
    let mut largest = 0.0f64;
    for m in 0..3 {
        assert_bitwise(&format!("lambda {m}"), &fast.lambda[m], &general.lambda[m]);
        for c in 0..s.geom.n_cells() {
            let kap = s.geom.kappa[c];
            let (i, j, k) = (c % nx, (c / nx) % ny, c / (nx * ny));
            let (a, b) = (fast.rate[m][c], general.rate[m][c]);
            let inside = i > 0 && i + 1 < nx && j > 0 && j + 1 < ny && k > 0 && k + 1 < nz;
            if kap == 0.0 || !inside {
                // the general path on both sides: bit for bit
                assert_eq!(a.to_bits(), b.to_bits(), "rate {m} cell {c}");
                continue;
            }
            let u = &s.state.u[m];
            let nbs = [c - 1, c + 1, c - nx, c + nx, c - nx * ny, c + nx * ny];
            let sum: f64 = nbs.iter().map(|&q| area * (u[q] - u[c]).abs() / DX).sum();
            let bound = 16.0 * f64::EPSILON * nu * sum / (e[c] * kap * vol);
            assert!(
                approx::abs_diff_eq!(a, b, epsilon = bound),
                "rate {m} cell {c}: fast {a:e} general {b:e} bound {bound:e}"
            );
            largest = largest.max((a - b).abs() / bound.max(f64::MIN_POSITIVE));
        }
    }
    println!("largest difference / bound: {largest:.3}");
}
