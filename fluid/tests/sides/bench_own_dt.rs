//! The benchmark at the solver's own step (`BenchOptions::own_courant`, what `jetbed bench
//! fluid --own-dt` times per simulated second): the jet case at the TVD scheme's positivity
//! limit, Courant 0.5, against the same case at the fixed reference step.

use fluid::bench::{bench_fluid, jet_case, BenchOptions};
use fluid::case::CaseSolver;
use fluid::solver::Advection;

/// Coarse jet bed (24 x 48 x 12 cells), 2 + 30 + 1 reference steps of the default fixed dt
/// (0.7 x the Courant-0.25 step of the inflow at rest: Courant 0.175) simulated at Courant
/// 0.5. The run must end at the same time; its steps must be at least 2x the reference
/// (0.5 / 0.175 = 2.9 for flow at the inflow speed, less where the start-up flow's cell
/// speeds summed over the axes exceed it); and the jet-axis velocities must agree with those
/// of the fixed-step run at the same time to 5 % of the window velocity (the step's time
/// error: the projection is first order in time, and the start-up transient is resolved by
/// both steps; measured 1.7 % of the peak at 884,736 cells, docs/performance.md). Wall time
/// ~0.5 s (release).
#[test]
fn jet_at_the_positivity_limit_matches_the_fixed_step() {
    let o = BenchOptions {
        cells: 12_000,
        warmup: 2,
        steps: 30,
        dt: None,
        advection: Advection::default(),
        own_courant: Some(0.5),
    };
    let own = bench_fluid(&o).unwrap();
    let fixed = bench_fluid(&BenchOptions {
        own_courant: None,
        ..o
    })
    .unwrap();
    assert_eq!(own.counts, [24, 48, 12]);
    let t_end = (o.warmup + o.steps + 1) as f64 * own.dt;
    for t in [own.t_end, fixed.t_end] {
        assert!(
            approx::abs_diff_eq!(t, t_end, epsilon = 1e-12 * t_end),
            "ended at {t:e} s, not {t_end:e}"
        );
    }
    assert!(own.steps >= 1 && own.timed_sim_s > 0.0);
    let mean_dt = own.timed_sim_s / own.steps as f64;
    assert!(
        mean_dt >= 2.0 * own.dt,
        "mean step {mean_dt:e} s, reference {:e} s",
        own.dt
    );
    let s = jet_case(o.cells).build().unwrap();
    let window = s
        .boundaries
        .patches
        .iter()
        .map(|p| p.velocity.abs())
        .fold(0.0, f64::max);
    assert!(window > 1.0, "window velocity {window} m/s");
    assert!(!own.centreline.is_empty());
    for (p, q) in own.centreline.iter().zip(&fixed.centreline) {
        assert_eq!(p.point, q.point);
        for a in 0..3 {
            assert!(
                approx::abs_diff_eq!(p.u[a], q.u[a], epsilon = 0.05 * window),
                "u_{a} at {:?}: {} (Courant 0.5) against {} m/s (fixed step), window {window} m/s",
                p.point,
                p.u[a],
                q.u[a]
            );
        }
    }
    // a Courant number past the scheme's limit is refused, naming the option and the range
    let e = bench_fluid(&BenchOptions {
        own_courant: Some(0.6),
        ..o
    })
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("--native-courant") && e.contains("(0, 0.5]"),
        "{e}"
    );
}
