//! Stiff and extreme cases end with a clear diagnosis, never a silent blow-up.

use crate::common::*;

fn wall_impact(speed: f64, kn: f64) -> String {
    floor_impact(
        "impact",
        kn,
        0.9165,
        0.2173,
        [0.0, 0.00065, 0.0],
        [0.0, -speed, 0.0],
    )
}

#[test]
fn jet_speed_impact_on_a_soft_spring_stops_with_an_overlap_diagnosis() {
    // 200 m/s into a wall with k_n = 5e5 N/m: peak overlap v sqrt(m/k) = 0.45 mm = 73% of r.
    let mut sim = build(&wall_impact(200.0, KN));
    let err = sim.run_steps(10_000).unwrap_err().to_string();
    println!("{err}");
    for m in [
        "particle id 1",
        "wall `floor`",
        "% of its radius",
        "spring constant",
    ] {
        assert!(err.contains(m), "diagnosis lacks `{m}`: {err}");
    }
    // detected within one step of crossing the 10% limit: overlap then < 10% + v dt / r
    let overlap = sim.particles.radius[0] - sim.particles.position[0][1];
    let per_step = 200.0 * sim.dt / sim.particles.radius[0];
    assert!(
        overlap / sim.particles.radius[0] < 0.1 + per_step,
        "detected late: {overlap}"
    );
}

#[test]
fn stiff_spring_keeps_restitution() {
    // k_n = 5e9 N/m (10^4 stiffer): tau = 50 ns, the default dt = tau/20 follows, e is unchanged.
    let sim = build(&wall_impact(5.0, 5.0e9));
    let v0 = sim.particles.velocity[0][1];
    let out = impact(
        sim,
        |s| s.particles.radius[0] - s.particles.position[0][1],
        1_000_000,
    );
    let e = -out.sim.particles.velocity[0][1] / v0;
    assert!(rel(e, 0.9165) < 0.005, "e = {e}");
}

#[test]
fn time_step_past_the_verlet_limit_is_caught_by_the_energy_check() {
    // Bypass the scene's dt check (it refuses > 0.2 tau) to see the run-time guard work:
    // at dt = 0.8 tau Verlet is unstable for an undamped contact (limit 2 tau / pi = 0.64 tau).
    let text = with_value(&wall_impact(0.5, KN), &["contact", "restitution"], 1.0);
    let mut sim = build(&text);
    sim.dt = 0.8 * sim.collision_time;
    let err = sim.run_steps(1000).unwrap_err().to_string();
    println!("{err}");
    assert!(
        err.contains("energy grew") || err.contains("% of its radius"),
        "no diagnosis: {err}"
    );
    assert!(
        err.contains("dt_over_tau") || err.contains("dt/tau"),
        "no advice: {err}"
    );
}

#[test]
fn non_finite_state_is_reported_with_the_particle() {
    let mut sim = build(&wall_impact(0.5, KN));
    sim.particles.velocity[0][0] = f64::NAN;
    let err = sim.step().unwrap_err().to_string();
    assert!(
        err.contains("non-finite") && err.contains("particle id 1"),
        "{err}"
    );
}

#[test]
fn a_bed_at_rest_passes_the_default_guard_and_a_later_blow_up_is_still_caught() {
    // 400 frictional beads poured into a box and left to come to rest with the default guard
    // (energy_tolerance 0.05). A soft spring (1e3 N/m) keeps the step count small. Then the
    // time step is pushed to 0.8 tau, past Verlet's 2 tau / pi limit for one undamped contact:
    // the resting contacts' modes grow geometrically and the guard must stop the run.
    let text = head("rest", [0.0, -9.81, 0.0])
        + &spring_dashpot(1.0e3, 0.3, 0.2173)
        + &closed_box([0.008, 0.05, 0.008])
        + &random_pour(400, [0.008, 0.04, 0.008], 11);
    let mut sim = build(&text);
    let settle = (0.25 / sim.dt).ceil() as u64;
    sim.run_steps(settle)
        .expect("a bed coming to rest must pass the default guard");
    // at rest: the kinetic energy is a tiny part of the largest seen during the pour
    let ke = sim.stats.kinetic_translational + sim.stats.kinetic_rotational;
    assert!(
        ke < 1e-3 * sim.guard.active_energy_max,
        "not at rest after 0.25 s: {ke:.3e} J of {:.3e} J",
        sim.guard.active_energy_max
    );
    sim.dt = 0.8 * sim.collision_time;
    let err = sim.run_steps(2000).unwrap_err().to_string();
    println!("{err}");
    assert!(
        err.contains("energy grew") || err.contains("% of its radius"),
        "no diagnosis: {err}"
    );
}
