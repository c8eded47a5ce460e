//! The implicit linear drag F = c (u - v) that carries the gas drag of coupled runs:
//! relaxation v(t) = u + (v0 - u) exp(-c t / m) (exact solution of m dv/dt = c (u - v)), the
//! terminal velocity u + m g / c under gravity, and stability when c dt / m >> 1. The kick
//! integrates the drag with an exponential integrator, exact for constant coefficients.

use crate::common::*;

fn free_particle(gravity: f64) -> dem::Simulation {
    build(&format!(
        r#"
name = "drag"
[simulation]
duration = 1.0
gravity = [0.0, {gravity}, 0.0]
[contact]
law = "spring_dashpot"
spring_constant = {KN}
restitution = 0.9
friction = 0.0
[[insert]]
type = "particle"
position = [0.0, 0.0, 0.0]
diameter = {D}
density = {RHO}
"#
    ))
}

fn with_drag(mut sim: dem::Simulation, c: f64, u: [f64; 3]) -> dem::Simulation {
    sim.particles.drag = Some(dem::particles::LinearDrag {
        coefficient: vec![c],
        target_velocity: vec![u],
    });
    sim
}

#[test]
fn velocity_relaxes_exponentially_to_the_target() {
    let m = bead_mass();
    let tau_p = 1e-4; // particle response time m / c, s
    let c = m / tau_p;
    let mut sim = with_drag(free_particle(0.0), c, [1.0, 0.0, 0.0]);
    let steps = (tau_p / sim.dt) as u64; // one response time
    sim.run_steps(steps).unwrap();
    let t = sim.time;
    let expect = 1.0 - (-t / tau_p).exp();
    let v = sim.particles.velocity[0][0];
    println!("v = {v}, exact {expect}, dt/tau_p = {}", sim.dt / tau_p);
    // the half kicks integrate a constant-coefficient drag exactly: round-off only
    assert!(rel(v, expect) < 1e-9, "{v} vs {expect}");
}

#[test]
fn terminal_velocity_under_gravity() {
    let m = bead_mass();
    let c = m / 1e-3;
    let mut sim = with_drag(free_particle(-9.81), c, [0.0; 3]);
    sim.run_steps((0.02 / sim.dt) as u64).unwrap(); // 20 response times
    let v = sim.particles.velocity[0][1];
    let expect = -9.81 * m / c;
    assert!(rel(v, expect) < 1e-6, "{v} vs {expect}");
}

#[test]
fn stiff_drag_is_stable() {
    // c dt / m = 1000: an explicit kick would blow up; the implicit one lands on the target.
    let mut sim = free_particle(0.0);
    let c = 1000.0 * bead_mass() / sim.dt;
    sim = with_drag(sim, c, [0.3, -0.2, 0.1]);
    sim.run_steps(50).unwrap();
    let v = sim.particles.velocity[0];
    for (a, b) in v.iter().zip([0.3, -0.2, 0.1]) {
        assert!(approx::abs_diff_eq!(*a, b, epsilon = 1e-9), "{v:?}");
    }
}

#[test]
fn relaxation_factors_match_the_exponential_on_both_sides_of_the_series_limit() {
    // The kick's factors k = 1 - exp(-r) and k / r: a Taylor series for small r, `exp_m1`
    // above. The reference is libm's exp_m1 for every r; the bound is a few ulps (the series'
    // truncation is below 2e-18 relative, the rest is the rounding of its Horner steps).
    let mut r = 1e-12;
    while r < 10.0 {
        let (k, k_over_r) = dem::sim::relaxation_factors(r);
        let exact = -(-r).exp_m1();
        assert!(rel(k, exact) < 4e-16, "r {r}: k {k} against {exact}");
        assert!(rel(k_over_r, exact / r) < 4e-16, "r {r}: k/r {k_over_r}");
        r *= 1.07;
    }
}

#[test]
fn slow_relaxation_is_exact_on_the_series_path() {
    // A response time of 10 ms: r = dt / (2 tau_p) ~ 1e-5 per half kick, the series' range
    // (the coupled runs' usual one). Exact solution as in the test above; over 40,000 steps
    // the round-off grows to ~1e-12, bound 1e-9 as above.
    let m = bead_mass();
    let tau_p = 1e-2;
    let mut sim = with_drag(free_particle(0.0), m / tau_p, [1.0, 0.0, 0.0]);
    assert!(sim.dt / (2.0 * tau_p) < 1e-3, "not the series path");
    sim.run_steps((tau_p / sim.dt) as u64).unwrap();
    let expect = 1.0 - (-sim.time / tau_p).exp();
    let v = sim.particles.velocity[0][0];
    assert!(rel(v, expect) < 1e-9, "{v} vs {expect}");
}
