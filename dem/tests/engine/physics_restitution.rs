//! Normal impacts against the analytic damped linear oscillator (Cundall & Strack 1979):
//! rebound velocity ratio = e and contact duration tau = pi / sqrt(k/m_eff - (eta/2 m_eff)^2),
//! particle-particle (m_eff = m/2) and particle-wall (m_eff = m), at dt = tau/20.
//! Tolerances from the issue: e within 0.5%, tau within 2%.

use crate::common::*;

fn pair_scene(e: f64, dt_over_tau: f64) -> String {
    let v = 0.5;
    head("pp", [0.0; 3])
        + &format!("dt_over_tau = {dt_over_tau:?}\n")
        + &spring_dashpot(KN, e, 0.0)
        + &bead([0.0; 3], [v, 0.0, 0.0])
        // the table goes to dt = tau/5, where Verlet's energy fluctuation within a contact is ~5%
        + "[guard]\nenergy_tolerance = 1.0\n"
        + &bead([0.0013, 0.0, 0.0], [-v, 0.0, 0.0])
}

fn wall_scene(e: f64) -> String {
    head("pw", [0.0; 3])
        + &spring_dashpot(KN, 0.5, 0.0)
        + &format!("restitution_wall = {e:?}\n")
        + FLOOR
        + &bead([0.0, 0.00065, 0.0], [0.0, -0.7, 0.0])
}

/// Measured (restitution, duration) of a head-on particle-particle impact.
pub fn measure_pair(e: f64, dt_over_tau: f64) -> (f64, f64) {
    measure_pair_with(e, dt_over_tau, dem::forces::PairKernel::default())
}

/// [`measure_pair`] with the pair kernel `kernel`.
pub fn measure_pair_with(e: f64, dt_over_tau: f64, kernel: dem::forces::PairKernel) -> (f64, f64) {
    let mut sim = build(&pair_scene(e, dt_over_tau));
    sim.pair_kernel = kernel;
    let v0 = velocity(&sim, 2)[0] - velocity(&sim, 1)[0];
    let out = impact(sim, pair_overlap, 100_000);
    let v1 = velocity(&out.sim, 2)[0] - velocity(&out.sim, 1)[0];
    (-v1 / v0, out.duration)
}

#[test]
fn particle_particle_restitution_and_duration() {
    let e = 0.9165;
    let (e_meas, dur) = measure_pair(e, 0.05);
    let tau = analytic_tau(0.5 * bead_mass(), KN, e);
    println!("pp: e = {e_meas:.6} (input {e}), duration {dur:.4e} s vs tau {tau:.4e} s");
    assert!(rel(e_meas, e) < 0.005, "restitution {e_meas} vs {e}");
    assert!(rel(dur, tau) < 0.02, "duration {dur} vs {tau}");
}

#[test]
fn particle_wall_restitution_and_duration() {
    let e = 0.9165;
    let sim = build(&wall_scene(e));
    let floor_overlap = |s: &dem::Simulation| s.particles.radius[0] - s.particles.position[0][1];
    let v0 = sim.particles.velocity[0][1];
    let out = impact(sim, floor_overlap, 100_000);
    let e_meas = -out.sim.particles.velocity[0][1] / v0;
    let tau = analytic_tau(bead_mass(), KN, e);
    println!(
        "pw: e = {e_meas:.6}, duration {:.4e} s vs tau {tau:.4e} s",
        out.duration
    );
    assert!(rel(e_meas, e) < 0.005, "restitution {e_meas} vs {e}");
    assert!(rel(out.duration, tau) < 0.02);
}

#[test]
fn restitution_of_a_nearly_elastic_contact() {
    // e = 0.99 at tau/20, same tolerance. Strongly damped contacts (e < 0.8) need finer steps:
    // the dashpot sees the half-step velocity and the contact starts at a random phase within
    // a step, see the table in docs/dem.md.
    let (e_meas, _) = measure_pair(0.99, 0.05);
    assert!(rel(e_meas, 0.99) < 0.005, "e = 0.99: {e_meas}");
}

/// Prints the table of restitution error against dt/tau for docs/dem.md:
/// `cargo test --release -p dem --test engine physics_restitution:: -- --ignored --nocapture`.
#[test]
#[ignore]
fn restitution_error_table() {
    println!("| input | dt/tau | e measured | e error | duration error |");
    println!("|---|---|---|---|---|");
    for e in [0.9165, 0.6, 0.3] {
        let tau = analytic_tau(0.5 * bead_mass(), KN, e);
        for inv in [5.0, 10.0, 20.0, 50.0, 100.0] {
            let (em, d) = measure_pair(e, 1.0 / inv);
            println!(
                "| e = {e} | 1/{inv} | {em:.5} | {:+.3}% | {:+.3}% |",
                100.0 * (em - e) / e,
                100.0 * (d - tau) / tau
            );
        }
    }
}
