//! Accuracy against run time of the two gas solvers (the Rust-native `fluid` crate and our
//! OpenFOAM solver jetbedFoam) where advection dominates, on a problem with an exact solution:
//! the decaying Taylor-Green vortex array (scenes/validation/taylor_green.toml: 2 x 2 vortices
//! in a 0.1 m box with slip walls, periodic along y, A = 1 m/s, air, Re = 6,700, cell Reynolds
//! number 100-420, one L / A; single phase, both sides standalone from the same initial field).
//!
//! Reference (computed here, never from either solver's output): Taylor & Green (1937),
//!   u_x =  A sin(k x) cos(k z) exp(-2 nu k^2 t),  u_z = -A cos(k x) sin(k z) exp(-2 nu k^2 t),
//! k = 2 pi / L, at the cell centres of every cell at the written time t = 0.1 s. The error
//! of a run is the rms over the cells of |(u_x, u_z) - exact| divided by the exact amplitude
//! A exp(-2 nu k^2 t). Each side runs at 16, 32 and 64 cells across, each at its own stable
//! time step (native: half its explicit TVD scheme's positivity limit; OpenFOAM: Courant 0.5,
//! implicit Euler), on one core each (`JETBED_TG_THREADS=2` for two).
//!
//! Asserted, per side:
//! * rms error at 64 cells < 3 %. Why: a second-order scheme's leading error, the truncation
//!   term (k dx)^2 of the advective flux per unit advected phase k A t, is
//!   (k dx)^2 k A t = 0.0606 at dx = L / 64 times a coefficient that is 1/6 - 1/12 for central
//!   differences; 3 % allows a coefficient of 1/2 (the limiters clip the extrema). A first-order
//!   scheme fails it: upwind's numerical viscosity ~|u| dx / 2 decays the field like
//!   exp(-k^2 |u| dx t) = exp(-0.62 |u|/A) here, i.e. by 10-40 % (the native solver's upwind
//!   scheme measures 13 %, docs/validation.md);
//! * observed order of the rms error between 32 and 64 cells > 1.5 (second order expected;
//!   fails for first order);
//! * kinetic energy not above the initial one (no forcing: the exact energy only decays, so a
//!   gain would be an instability), and the field still uniform along the periodic y
//!   (spread < 1e-4 A: nothing in the case varies along y, so only the iterative solvers'
//!   residuals do, 1e-13 A native and 1e-6 - 1e-9 A OpenFOAM measured; a y-dependence large
//!   enough to matter for the errors asserted (> 3e-3) would be well above it).
//!
//! Not asserted: which side is more accurate or faster. Printed and recorded (results.csv rows
//! `taylor_green_native_N`, `taylor_green_openfoam_N`): the errors, energies, steps, wall and
//! CPU seconds of each run, and per grid the ratios between the sides.
//!
//! Wall time: the solver run only (native: fluid::run::run in-process; OpenFOAM: jetbedFoam,
//! without generate_case and blockMesh, printed). CPU: user + system of the process (native)
//! or of the children (OpenFOAM).
//!
//! Needs scripts/setup_openfoam.sh (run first, idempotent). Run:
//! `cargo test --release --test fluid_sides taylor_green:: -- --nocapture` (~40 s on 1 core each).

use crate::support::standalone::{self, order, SolverRun, YCells};
use crate::support::{record, root, Vtk};
use std::f64::consts::PI;

/// Amplitude A (m/s) and wavelength L (m) of the scene's vortex array, and nu (m^2/s).
const A: f64 = 1.0;
const L: f64 = 0.1;
const NU: f64 = 1.8e-5 / 1.2;
/// The grids (cells across L); the scene holds the finest.
const GRIDS: [usize; 3] = [16, 32, 64];

/// The exact amplitude A exp(-2 nu k^2 t) at time t (m/s).
fn amplitude(t: f64) -> f64 {
    let k = 2.0 * PI / L;
    A * (-2.0 * NU * k * k * t).exp()
}

/// The exact (u_x, u_z) at (x, z) and time t.
fn exact(x: f64, z: f64, t: f64) -> (f64, f64) {
    let k = 2.0 * PI / L;
    let f = amplitude(t);
    (
        f * (k * x).sin() * (k * z).cos(),
        -f * (k * x).cos() * (k * z).sin(),
    )
}

/// The reference itself: divergence-free, and a solution of the momentum equation: the
/// advective acceleration (u . grad) u equals -grad p / rho with
/// p / rho = (A^2 / 4)(cos 2kx + cos 2kz) (at t = 0), checked by central differences.
#[test]
fn the_exact_field_solves_the_euler_balance() {
    let k = 2.0 * PI / L;
    let h = 1e-6;
    let p = |x: f64, z: f64| (A * A / 4.0) * ((2.0 * k * x).cos() + (2.0 * k * z).cos());
    for &(x, z) in &[(0.013, 0.027), (0.051, 0.088), (0.074, 0.009)] {
        let (u, w) = exact(x, z, 0.0);
        let d = |f: &dyn Fn(f64, f64) -> f64, ax: usize| {
            if ax == 0 {
                (f(x + h, z) - f(x - h, z)) / (2.0 * h)
            } else {
                (f(x, z + h) - f(x, z - h)) / (2.0 * h)
            }
        };
        let ux = |x: f64, z: f64| exact(x, z, 0.0).0;
        let uz = |x: f64, z: f64| exact(x, z, 0.0).1;
        let div = d(&ux, 0) + d(&uz, 1);
        assert!(div.abs() < 1e-6 * A * k, "div {div}");
        let ax = u * d(&ux, 0) + w * d(&ux, 1) + d(&p, 0);
        let az = u * d(&uz, 0) + w * d(&uz, 1) + d(&p, 1);
        assert!(
            ax.abs() < 1e-6 * A * A * k && az.abs() < 1e-6 * A * A * k,
            "momentum residual {ax} {az}"
        );
    }
}

/// Both sides refuse the same bad scenes with a message naming the key: a periodic column with
/// an inflow or gravity along y, and a vortex wavelength that does not fit the box.
#[test]
fn both_sides_refuse_the_same_bad_scenes() {
    let base = std::fs::read_to_string(root().join("scenes/validation/taylor_green.toml")).unwrap();
    let dir = root().join("target/validation/taylor_green");
    std::fs::create_dir_all(&dir).unwrap();
    for (i, (from, to, key)) in [
        (
            "superficial_velocity = 0.0",
            "superficial_velocity = 0.1",
            "fluid.superficial_velocity",
        ),
        (
            "gravity = [0.0, 0.0, 0.0]",
            "gravity = [0.0, -9.81, 0.0]",
            "fluid.gravity[1]",
        ),
        (
            "wavelength = 0.1",
            "wavelength = 0.03",
            "fluid.taylor_green.wavelength",
        ),
    ]
    .into_iter()
    .enumerate()
    {
        assert!(base.contains(from));
        let path = dir.join(format!("bad_{i}.toml"));
        std::fs::write(&path, base.replace(from, to)).unwrap();
        let native = fluid::case::FluidCase::from_file(&path)
            .map_err(fluid::FluidError::from)
            .and_then(|c| fluid::case::CaseSolver::build(&c))
            .err()
            .unwrap_or_else(|| panic!("native side accepted {to}"))
            .to_string();
        assert!(native.contains(key), "native: {native}");
        let out = std::process::Command::new("python3")
            .arg(root().join("openfoam_case/generate_case.py"))
            .arg(&path)
            .arg(dir.join(format!("bad_case_{i}")))
            .output()
            .unwrap();
        let msg = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "generate_case.py accepted {to}");
        assert!(msg.contains(key), "generate_case.py: {msg}");
    }
}

/// One run's result.
struct Run {
    side: &'static str,
    n: usize,
    /// rms |u - exact| / (A exp(-2 nu k^2 t)) over all cells at the last written time
    rms: f64,
    /// kinetic energy (mean of u_x^2 + u_z^2) at the end over the exact one at the end, and
    /// over the initial one
    energy: (f64, f64),
    /// largest |u(i, j, k) - u(i, 0, k)| over the cells (m/s): departure from y-uniformity
    y_spread: f64,
    t: f64,
    run: SolverRun,
}

fn analyse(side: &'static str, n: usize, run: SolverRun) -> Run {
    let last: &Vtk = run
        .fields
        .last()
        .unwrap_or_else(|| panic!("{side} {n}: no written field"));
    let [nx, ny, nz] = last.counts;
    assert_eq!([nx, nz], [n, n], "{side}: grid");
    let dx = L / n as f64;
    let t = last.t;
    let (mut e2, mut ke, mut ke_exact, mut ke0, mut spread) = (0.0, 0.0, 0.0, 0.0, 0.0_f64);
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let u = last.u[i + nx * (j + ny * k)];
                let u0 = last.u[i + nx * ny * k];
                let (x, z) = ((i as f64 + 0.5) * dx, (k as f64 + 0.5) * dx);
                let (ex, ez) = exact(x, z, t);
                let (ix, iz) = exact(x, z, 0.0);
                e2 += (u[0] - ex).powi(2) + (u[2] - ez).powi(2);
                ke += u[0] * u[0] + u[2] * u[2];
                ke_exact += ex * ex + ez * ez;
                ke0 += ix * ix + iz * iz;
                for m in 0..3 {
                    spread = spread.max((u[m] - u0[m]).abs());
                }
            }
        }
    }
    let cells = (nx * ny * nz) as f64;
    Run {
        side,
        n,
        rms: (e2 / cells).sqrt() / amplitude(t),
        energy: (ke / ke_exact, ke / ke0),
        y_spread: spread,
        t,
        run,
    }
}

fn threads() -> usize {
    standalone::threads("JETBED_TG_THREADS")
}

fn scene(n: usize) -> std::path::PathBuf {
    standalone::rescaled_scene(
        "scenes/validation/taylor_green.toml",
        n,
        "taylor_green",
        "taylor_green",
        YCells::Kept,
    )
}

fn native(n: usize) -> Run {
    analyse(
        "native",
        n,
        standalone::native_at("taylor_green", &scene(n), n, threads()),
    )
}

fn openfoam(n: usize) -> Run {
    analyse(
        "openfoam",
        n,
        standalone::openfoam_at("taylor_green", &scene(n), n, threads()),
    )
}

#[test]
fn taylor_green_vortex_against_the_exact_decay_both_sides() {
    let runs = standalone::both_sides(&GRIDS, native, openfoam);
    let get = |side: &str, n: usize| runs.iter().find(|r| r.side == side && r.n == n).unwrap();
    println!(
        "\nTaylor-Green vortex, Re = A L / nu = {:.0}, t = L / A, rms |u - exact| / amplitude ({} core(s) per side)",
        A * L / NU,
        threads()
    );
    println!("| cells across | side | t (s) | rms error | order | KE / exact KE | KE / initial KE | y spread (m/s) | steps | wall (s) | CPU (s) |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for r in &runs {
        let o = GRIDS
            .iter()
            .position(|&g| g == r.n)
            .filter(|&i| i > 0)
            .map_or("-".to_string(), |i| {
                format!("{:.2}", order(get(r.side, GRIDS[i - 1]).rms, r.rms))
            });
        println!(
            "| {} | {} | {:.4} | {:.3e} | {o} | {:.5} | {:.5} | {:.1e} | {} | {:.2} | {:.2} |",
            r.n,
            r.side,
            r.t,
            r.rms,
            r.energy.0,
            r.energy.1,
            r.y_spread,
            r.run.steps,
            r.run.wall_s,
            r.run.cpu_s
        );
    }
    for &n in &GRIDS {
        let (a, b) = (get("native", n), get("openfoam", n));
        println!(
            "{n} across: native / OpenFOAM: rms error {:.3}, steps {:.2}, wall {:.2}, CPU {:.2}",
            a.rms / b.rms,
            a.run.steps as f64 / b.run.steps as f64,
            a.run.wall_s / b.run.wall_s,
            a.run.cpu_s / b.run.cpu_s
        );
    }
    for r in &runs {
        let case = format!("taylor_green_{}_{}", r.side, r.n);
        record(
            &case,
            "u_rms_error_over_amplitude",
            f64::NAN,
            r.rms,
            r.run.wall_s,
        );
        record(
            &case,
            "kinetic_energy_over_exact",
            1.0,
            r.energy.0,
            r.run.wall_s,
        );
        record(&case, "steps", f64::NAN, r.run.steps as f64, r.run.wall_s);
        record(&case, "cpu_s", f64::NAN, r.run.cpu_s, r.run.wall_s);
    }
    let mut fails = vec![];
    let [_, mid, fine] = GRIDS;
    for side in ["native", "openfoam"] {
        let (c, f) = (get(side, mid), get(side, fine));
        let o = order(c.rms, f.rms);
        record(
            &format!("taylor_green_{side}"),
            "observed_order_rms",
            2.0,
            o,
            c.run.wall_s + f.run.wall_s,
        );
        let ok = f.rms < 0.03; // false for NaN
        if !ok {
            fails.push(format!(
                "{side}: rms error {:.3e} at {fine} across >= 3 %",
                f.rms
            ));
        }
        let ok = o > 1.5;
        if !ok {
            fails.push(format!(
                "{side}: observed order {o:.2} between {mid} and {fine} <= 1.5"
            ));
        }
        for &n in &GRIDS {
            let r = get(side, n);
            let ok = (r.t - L / A).abs() < 1e-9;
            if !ok {
                fails.push(format!(
                    "{side} {n}: last field at t = {} s, not L / A",
                    r.t
                ));
            }
            let ok = r.energy.1 <= 1.0;
            if !ok {
                fails.push(format!(
                    "{side} {n}: kinetic energy grew to {:.6} of the initial",
                    r.energy.1
                ));
            }
            let ok = r.y_spread < 1e-4 * A;
            if !ok {
                fails.push(format!(
                    "{side} {n}: the field is not uniform along y: spread {:.2e} m/s",
                    r.y_spread
                ));
            }
        }
    }
    assert!(fails.is_empty(), "{}", fails.join("\n"));
}
