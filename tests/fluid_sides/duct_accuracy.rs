//! Accuracy against run time of the two gas solvers (the Rust-native `fluid` crate and our
//! OpenFOAM solver jetbedFoam) on a problem with an analytic answer: laminar, fully developed
//! flow in a square duct (scenes/validation/duct.toml: side D = 10 mm, length 4 D, Re = U D/nu
//! = 5, single phase, both sides standalone with eps_g = 1 and no drag).
//!
//! Reference (computed here, never from either solver's output): the Fourier series of the
//! rectangular duct, -a < x < a, -b < z < b (Shah & London 1978; White, Viscous Fluid Flow,
//! eq. 3-48), with G = -dp/dy:
//!   u(x, z) = 16 a^2 G / (mu pi^3) sum_{n odd} (-1)^((n-1)/2)
//!             [1 - cosh(n pi z / 2a) / cosh(n pi b / 2a)] cos(n pi x / 2a) / n^3,
//!   u_mean  = a^2 G / (3 mu) [1 - 192 a / (pi^5 b) sum_{n odd} tanh(n pi b / 2a) / n^5],
//! so u / u_mean is free of G; u_mean = U (the inflow) by continuity. Evaluated at the cell
//! centres of the layer of cells at mid-height (y = 2 D, 2.3 entrance lengths
//! (0.6 + 0.056 Re) D = 0.88 D downstream of the inlet) and compared with the measured u_y / U
//! there. Each side at 8 and 16 cells across, each with its own stable time step (native: its
//! TVD advection limit, the viscous term implicit at this cell Reynolds number; OpenFOAM:
//! Courant limit, viscosity implicit).
//!
//! Measured and asserted, per side:
//! * rms and max of u_y/U - u/u_mean over the 16 x 16 cells at 16 cells across: rms < 2 %
//!   and max < 4 % of U. Why these: the developed profile's Laplacian is uniform,
//!   |Laplacian(u/U)| = 1 / (u_mean mu / (G D^2)) = 1 / 0.03514 = 28.5 / D^2 (from the mean's
//!   series), so a second-order scheme's error scale, h^2/12 |Laplacian(u/U)|, is 0.93 % of U
//!   at h = D/16 (3.7 % at D/8); the tolerances are about twice that for the rms and, the
//!   largest error being the centreline deficit at ~2x the rms, four times that for the max.
//!   A first-order defect (error halving per refinement from the 8-cell level, ~4 % rms) fails
//!   them and the order below. Measured: rms 1.15 %, max 2.34 % on both sides
//!   (docs/validation.md, "Square duct");
//! * observed order of the rms error between 8 and 16 cells > 1.5 (second order expected;
//!   1.5 leaves room for the grids not yet being in the asymptotic range, and fails for a
//!   first-order error);
//! * steady state: the largest change of u_y/U over the last write interval (end_time/4) is
//!   < 5 % of the rms error, so what is measured is the discretisation error, not the
//!   transient (the slowest viscous mode decays like exp(-2 pi^2 nu t / D^2): 5e-5 by the
//!   end time, a conservative bound since the fixed flow rate makes the deviations decay
//!   faster; measured change <= 1e-7 U, see the scene).
//!
//! Also printed: the largest difference of u between the two sides in the layer (1.5e-6 U at
//! 16 cells: both reach the same discrete steady state, docs/validation.md).
//!
//! Not asserted: which side is more accurate or faster. Printed and recorded (results.csv rows
//! `duct_native_N`, `duct_openfoam_N`): the errors, steps, wall and CPU seconds of each run
//! and the ratios of errors and of times between the sides.
//!
//! Cores: both sides on one core (native: a 1-thread rayon pool; OpenFOAM: serial), so the
//! comparison is at equal cores and less disturbed by other jobs on a loaded machine; set
//! `JETBED_DUCT_THREADS=2` for the native side on 2 threads and OpenFOAM on 2 MPI ranks.
//! Wall time: the solver run only (native: fluid::run::run; OpenFOAM: jetbedFoam, not the case
//! generation and blockMesh, which are printed). CPU: the process's (native) or the children's
//! (OpenFOAM) user + system time from /proc/self/stat.
//!
//! Needs scripts/setup_openfoam.sh (run first, idempotent). Run:
//! `cargo test --release --test fluid_sides duct_accuracy:: -- --nocapture`.

use crate::support::standalone::{self, order, YCells};
use crate::support::{record, root, Vtk};
use std::path::PathBuf;

/// Inflow (superficial = interstitial, eps_g = 1) velocity of the scene (m/s).
const U: f64 = 0.05;
/// The grids (cells across the duct); the scene holds the finer.
const GRIDS: [usize; 2] = [8, 16];

/// Analytic u / u_mean of the square duct at (x, z), -1/2 <= x, z <= 1/2 in units of D, from
/// the series above (a = b = 1/2). Terms to n = 399: the pointwise series converges like 1/n^3
/// (remainder < 1e-5 of the peak), the mean's like 1/n^5.
fn series(x: f64, z: f64) -> f64 {
    let a = 0.5_f64;
    let pi = std::f64::consts::PI;
    let (mut s5, mut u) = (0.0, 0.0);
    for m in (1..400).step_by(2) {
        let k = m as f64 * pi / (2.0 * a);
        s5 += (k * a).tanh() / (m as f64).powi(5);
        // cosh(k z) / cosh(k a) without overflow
        let r = ((k * (z - a)).exp() + (-k * (z + a)).exp()) / (1.0 + (-2.0 * k * a).exp());
        let sign = if (m / 2) % 2 == 0 { 1.0 } else { -1.0 };
        u += sign * (1.0 - r) * (k * x).cos() / (m as f64).powi(3);
    }
    let mean = a * a / 3.0 * (1.0 - 192.0 / pi.powi(5) * s5);
    16.0 * a * a / pi.powi(3) * u / mean
}

/// [`series`] at the centres of an n x n layer of cells, index i + n k (i along x, k along z).
fn analytic(n: usize) -> Vec<f64> {
    let c = |i: usize| (i as f64 + 0.5) / n as f64 - 0.5;
    let mut out = vec![0.0; n * n];
    for kz in 0..n {
        for ix in 0..n {
            out[ix + n * kz] = series(c(ix), c(kz));
        }
    }
    out
}

/// The reference itself: centreline u_max / u_mean = 2.0962 for the square duct (Shah & London
/// 1978, table of rectangular ducts, aspect ratio 1), the mean of the series' u/u_mean is 1
/// (midpoint rule on 200 x 200 points: error h^2/24 |Laplacian(u/u_mean)| = 2e-5) and u = 0 on
/// the walls.
#[test]
fn series_reproduces_the_tabulated_square_duct() {
    let centre = series(0.0, 0.0);
    assert!(
        approx::abs_diff_eq!(centre, 2.0962, epsilon = 1e-4),
        "u_max/u_mean = {centre}"
    );
    let m = 200;
    let mean = analytic(m).iter().sum::<f64>() / (m * m) as f64;
    assert!(
        approx::abs_diff_eq!(mean, 1.0, epsilon = 5e-5),
        "mean = {mean}"
    );
    for t in [-0.5, -0.3, 0.0, 0.2, 0.5] {
        for w in [
            series(0.5, t),
            series(t, 0.5),
            series(-0.5, t),
            series(t, -0.5),
        ] {
            assert!(w.abs() < 1e-5, "wall value {w}");
        }
    }
}

/// u_y / U over the layer of cells j (index i + nx k).
fn layer(v: &Vtk, j: usize) -> Vec<f64> {
    let [nx, ny, nz] = v.counts;
    let mut out = Vec::with_capacity(nx * nz);
    for k in 0..nz {
        for i in 0..nx {
            out.push(v.u[i + nx * (j + ny * k)][1] / U);
        }
    }
    out
}

/// One run's result.
struct Run {
    side: &'static str,
    n: usize,
    rms: f64,
    max: f64,
    /// largest |change| of u_y/U in the layer over the last write interval
    change: f64,
    /// mean of u_y/U over the layer
    mean: f64,
    /// peak of u_y/U over the layer, and the analytic peak at the cell centres
    peak: (f64, f64),
    /// u_y/U over the layer (index i + n k)
    layer: Vec<f64>,
    steps: u64,
    wall_s: f64,
    cpu_s: f64,
}

fn analyse(
    side: &'static str,
    n: usize,
    fields: &[Vtk],
    steps: u64,
    wall_s: f64,
    cpu_s: f64,
) -> Run {
    assert!(
        fields.len() >= 2,
        "{side} {n}: fewer than two written fields"
    );
    let last = &fields[fields.len() - 1];
    let prev = &fields[fields.len() - 2];
    assert_eq!([last.counts[0], last.counts[2]], [n, n], "square duct");
    let j = last.counts[1] / 2;
    let got = layer(last, j);
    let before = layer(prev, j);
    let want = analytic(n);
    let e: Vec<f64> = got.iter().zip(&want).map(|(g, w)| g - w).collect();
    let rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
    let max = e.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let change = got
        .iter()
        .zip(&before)
        .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
    let mean = got.iter().sum::<f64>() / got.len() as f64;
    let pk = |v: &[f64]| v.iter().cloned().fold(f64::MIN, f64::max);
    if std::env::var_os("JETBED_DUCT_LAYERS").is_some() {
        // development aid: the error along the duct (entrance and outlet regions)
        for jj in 0..last.counts[1] {
            let g = layer(last, jj);
            let r = (g
                .iter()
                .zip(&want)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                / g.len() as f64)
                .sqrt();
            println!(
                "  {side} {n}: layer {jj} (y/D = {:.3}): rms {r:.3e}",
                (jj as f64 + 0.5) / n as f64
            );
        }
    }
    Run {
        side,
        n,
        rms,
        max,
        change,
        mean,
        peak: (pk(&got), pk(&want)),
        layer: got,
        steps,
        wall_s,
        cpu_s,
    }
}

fn threads() -> usize {
    standalone::threads("JETBED_DUCT_THREADS")
}

fn scene(n: usize) -> PathBuf {
    standalone::rescaled_scene(
        "scenes/validation/duct.toml",
        n,
        "duct",
        "duct",
        YCells::Scaled,
    )
}

fn native(n: usize) -> Run {
    let r = standalone::native_at("duct", &scene(n), n, threads());
    analyse("native", n, &r.fields, r.steps, r.wall_s, r.cpu_s)
}

fn openfoam(n: usize) -> Run {
    let r = standalone::openfoam_at("duct", &scene(n), n, threads());
    analyse("openfoam", n, &r.fields, r.steps, r.wall_s, r.cpu_s)
}

/// U D / nu of the scene (checks that its inflow is [`U`]).
fn reynolds() -> f64 {
    let f = scene::FluidCase::from_file(&root().join("scenes/validation/duct.toml")).unwrap();
    assert_eq!(f.superficial_velocity, U, "the scene's inflow");
    let d = f.domain_length()[0];
    U * d * f.density / f.viscosity
}

#[test]
fn square_duct_profile_against_the_series_both_sides() {
    let runs = standalone::both_sides(&GRIDS, native, openfoam);
    let get = |side: &str, n: usize| runs.iter().find(|r| r.side == side && r.n == n).unwrap();
    println!(
        "\nsquare duct, Re = U D / nu = {:.3}, u_y/U at mid-height against the series ({} core(s) per side)",
        reynolds(),
        threads()
    );
    println!("| cells across | side | rms error | max error | order (rms) | order (max) | peak u/U (series) | layer mean u/U | change over last interval | steps | wall (s) | CPU (s) |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for r in &runs {
        let (o_rms, o_max) = if r.n == GRIDS[1] {
            let c = get(r.side, GRIDS[0]);
            (
                format!("{:.2}", order(c.rms, r.rms)),
                format!("{:.2}", order(c.max, r.max)),
            )
        } else {
            ("-".into(), "-".into())
        };
        println!(
            "| {} | {} | {:.3e} | {:.3e} | {o_rms} | {o_max} | {:.4} ({:.4}) | {:.5} | {:.1e} | {} | {:.1} | {:.1} |",
            r.n, r.side, r.rms, r.max, r.peak.0, r.peak.1, r.mean, r.change, r.steps, r.wall_s, r.cpu_s
        );
    }
    for &n in &GRIDS {
        let (a, b) = (get("native", n), get("openfoam", n));
        let diff = a
            .layer
            .iter()
            .zip(&b.layer)
            .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()));
        println!(
            "{n} across: native / OpenFOAM: rms error {:.4}, max error {:.4}, steps {:.2}, wall {:.2}, CPU {:.2}; largest |native - OpenFOAM| in the layer {diff:.2e} U",
            a.rms / b.rms,
            a.max / b.max,
            a.steps as f64 / b.steps as f64,
            a.wall_s / b.wall_s,
            a.cpu_s / b.cpu_s
        );
    }
    for r in &runs {
        let case = format!("duct_{}_{}", r.side, r.n);
        record(&case, "u_rms_error_over_U", f64::NAN, r.rms, r.wall_s);
        record(&case, "u_max_error_over_U", f64::NAN, r.max, r.wall_s);
        record(&case, "peak_u_over_U", r.peak.1, r.peak.0, r.wall_s);
        record(&case, "steps", f64::NAN, r.steps as f64, r.wall_s);
        record(&case, "cpu_s", f64::NAN, r.cpu_s, r.wall_s);
    }
    let mut fails = vec![];
    for side in ["native", "openfoam"] {
        let (c, f) = (get(side, GRIDS[0]), get(side, GRIDS[1]));
        let o = order(c.rms, f.rms);
        record(
            &format!("duct_{side}"),
            "observed_order_rms",
            2.0,
            o,
            c.wall_s + f.wall_s,
        );
        let ok = f.rms < 0.02; // false for NaN
        if !ok {
            fails.push(format!(
                "{side}: rms error {:.3e} at {} across >= 2 %",
                f.rms, f.n
            ));
        }
        let ok = f.max < 0.04;
        if !ok {
            fails.push(format!(
                "{side}: max error {:.3e} at {} across >= 4 %",
                f.max, f.n
            ));
        }
        let ok = o > 1.5;
        if !ok {
            fails.push(format!("{side}: observed order {o:.2} <= 1.5"));
        }
        for r in [c, f] {
            let ok = r.change < 0.05 * r.rms;
            if !ok {
                fails.push(format!(
                    "{side} {}: not steady: change {:.2e} over the last interval >= 5 % of the rms error {:.2e}",
                    r.n, r.change, r.rms
                ));
            }
        }
    }
    assert!(fails.is_empty(), "{}", fails.join("\n"));
}
