//! Frictional contacts against analytic solutions.
//!
//! 1. Oblique impact on a wall in the sliding regime (Coulomb friction active throughout):
//!    the tangential impulse is mu times the normal impulse, m (1 + e) v_n, so the tangential
//!    velocity of the centre changes by mu (1 + e) v_n (Maw, Barber & Fawcett 1976; Walton 1993).
//! 2. Sticking regime, derived here for e = 1 (no damping): the contact point's tangential
//!    displacement s obeys m_t s'' = -k_t s with the effective tangential mass of a solid sphere
//!    m_t = m / (1 + m r^2 / I) = 2 m / 7. With k_t = 2/7 k_n its frequency sqrt(k_t / m_t) equals
//!    the normal one sqrt(k_n / m), so s(t) = (u0 / w) sin(w t) over the contact time pi / w:
//!    the contact-point slip velocity reverses exactly (u -> -u0), and the spring force is back to
//!    zero as the contact ends. The centre's tangential velocity changes by
//!    (m_t / m)(-2 u0) = -4/7 u0; the slip velocity u = v_t + w_z r after the contact is -u0.
//!    Coulomb never binds when k_t |s| <= mu k_n delta, i.e. (2/7) u0 <= mu v_n, since s and
//!    delta share the factor sin(w t).
//! 3. A sphere launched sliding (v0, no spin) on a plane under gravity ends rolling at
//!    5/7 v0 (friction impulse J: v = v0 - J/m, w r = (5/2) J/m, rolling when equal).

use crate::common::*;

fn oblique(vt: f64, vn: f64, e: f64, mu: f64) -> dem::Simulation {
    let text = floor_impact("oblique", KN, e, mu, [0.0, 0.00062, 0.0], [vt, -vn, 0.0]);
    build(&text)
}

fn floor_overlap(s: &dem::Simulation) -> f64 {
    s.particles.radius[0] - s.particles.position[0][1]
}

#[test]
fn sliding_impact_changes_tangential_velocity_by_mu_one_plus_e_vn() {
    let (vn, vt, e, mu) = (0.5, 1.0, 0.9165, 0.2173);
    let out = impact(oblique(vt, vn, e, mu), floor_overlap, 100_000);
    let dvt = vt - out.sim.particles.velocity[0][0];
    let expect = mu * (1.0 + e) * vn;
    println!("sliding: dv_t = {dvt:.6e}, mu(1+e)v_n = {expect:.6e}");
    // 0.5%: the normal force turns slightly attractive at the end of the damped contact, where
    // Coulomb uses |F_n| (estimated ~0.2% extra impulse for e = 0.9165), plus time discretisation.
    assert!(rel(dvt, expect) < 0.005, "{dvt} vs {expect}");
}

#[test]
fn sticking_impact_matches_the_undamped_tangential_oscillator() {
    let (vn, e, mu) = (0.5, 1.0, 0.5);
    let u0 = 0.2; // (2/7) u0 = 0.057 < mu vn = 0.25: sticks throughout
    let out = impact(oblique(u0, vn, e, mu), floor_overlap, 100_000);
    let p = &out.sim.particles;
    let r = p.radius[0];
    let vt = p.velocity[0][0];
    let wz = p.omega[0][2];
    // contact point slip velocity for a floor below: u = v_x + w_z r (w x (-r y) = w_z r x)
    let slip = vt + wz * r;
    println!(
        "sticking: v_t = {vt:.6e} (expect {:.6e}), slip = {slip:.6e} (expect {:.6e})",
        u0 * 3.0 / 7.0,
        -u0
    );
    // 1%: the time discretisation at dt = tau/20 (phase error of the two oscillators).
    assert!(rel(vt, u0 - 4.0 / 7.0 * u0) < 0.01, "v_t {vt}");
    assert!(rel(slip, -u0) < 0.01, "slip {slip}");
}

#[test]
fn sliding_sphere_ends_rolling_at_five_sevenths() {
    let m = bead_mass();
    let v0 = 0.3;
    let r = 0.5 * D;
    let y0 = r - m * 9.81 / KN; // static overlap: start at equilibrium
    let text = head("rolling", [0.0, -9.81, 0.0])
        + &spring_dashpot(KN, 0.9165, 0.2173)
        + FLOOR
        + &bead([0.0, y0, 0.0], [v0, 0.0, 0.0]);
    let mut sim = build(&text);
    // sliding time v0 (2/7) / (mu g) = 0.04 s; run 0.08 s
    let steps = (0.08 / sim.dt) as u64;
    sim.run_steps(steps).unwrap();
    let v = sim.particles.velocity[0][0];
    println!("rolling: v = {v:.6e}, 5/7 v0 = {:.6e}", 5.0 / 7.0 * v0);
    // 0.5% (issue): the tangential spring keeps a small oscillation after rolling starts
    assert!(rel(v, 5.0 / 7.0 * v0) < 0.005, "{v}");
}
