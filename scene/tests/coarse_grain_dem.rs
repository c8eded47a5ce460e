//! Coarse-grained parcels and softened springs against answers known beforehand
//! (docs/fidelity.md): the scaled linear spring-dashpot's restitution and contact duration
//! (Cundall & Strack 1979's damped oscillator with k' = alpha f k_n and m' = alpha^3 m), and a
//! settled column's floor load (the real weight) and height (the resolved bed's). The scene
//! crate resolves the parcels; the DEM engine runs them unchanged.

mod common;
use common::*;
use std::f64::consts::PI;

fn bead_mass() -> f64 {
    RHO * PI / 6.0 * D.powi(3)
}

/// Collision time of the damped linear spring, pi / sqrt(k / m_eff - (eta / 2 m_eff)^2), with
/// eta from restitution e (docs/design.md, "Contacts"), s.
fn analytic_tau(m_eff: f64, k: f64, e: f64) -> f64 {
    let l = e.ln().abs();
    let eta = 2.0 * (m_eff * k).sqrt() * l / (PI * PI + l * l).sqrt();
    PI / (k / m_eff - (eta / (2.0 * m_eff)).powi(2)).sqrt()
}

fn build(text: &str) -> (scene::Scene, dem::Simulation) {
    let s = scene::Scene::from_str(text, "test").unwrap();
    let sim = s.dem().unwrap().build().unwrap();
    (s, sim)
}

/// Steps until `overlap` has been positive and is negative again; returns the contact
/// duration (zero crossings interpolated linearly in time) and the final state.
fn impact(
    mut sim: dem::Simulation,
    overlap: impl Fn(&dem::Simulation) -> f64,
) -> (f64, dem::Simulation) {
    let mut prev = overlap(&sim);
    assert!(prev < 0.0, "starts in contact");
    let mut t0 = None;
    for _ in 0..200_000 {
        let tp = sim.time;
        sim.step().unwrap();
        let now = overlap(&sim);
        let cross = tp + (sim.time - tp) * prev / (prev - now);
        match t0 {
            None if now > 0.0 => t0 = Some(cross),
            Some(t) if now <= 0.0 => return (cross - t, sim),
            _ => {}
        }
        prev = now;
    }
    panic!("the contact did not end");
}

/// A frictionless impact scene without gravity at dt = tau' / 20: `contact` closes the
/// `[contact]` table (restitutions, and any `[[walls]]` after it), `inserts` are its blocks.
fn impact_scene(contact: &str, inserts: &str, alpha: f64, f: f64) -> String {
    format!(
        "name = \"cg_impact\"\n[simulation]\nduration = 1.0\ndt_over_tau = 0.05\ngravity = [0.0, 0.0, 0.0]\n[contact]\nlaw = \"spring_dashpot\"\nspring_constant = {KN}\nfriction = 0.0\n{contact}\n{inserts}{}",
        fidelity(alpha, f)
    )
}

fn fidelity(alpha: f64, f: f64) -> String {
    format!("[fidelity]\ncoarse_grain = {alpha}\nspring_softening = {f}\n")
}

/// Two parcels head-on and one onto a floor, alpha = 3 and f = 0.5 (k' = 1.5 k_n, m' = 27 m).
/// References: the damped oscillator's tau with the scaled coefficients, and tau' = tau
/// alpha / sqrt(f) of the real beads (the scaling law itself). Tolerances as the resolved
/// impact tests of the DEM (dem/tests/engine/physics_restitution.rs): restitution within 0.5 %,
/// duration within 2 % at dt = tau' / 20 (velocity Verlet's errors there: docs/dem.md).
#[test]
fn parcel_impacts_keep_restitution_and_scale_the_contact_duration() {
    // the paper's restitution for both: the integrator's restitution error at tau/20 grows as e
    // falls (docs/dem.md), the same for beads and parcels, whose dt / tau is the same
    let (alpha, f, e, ew, v) = (3.0, 0.5, 0.9165, 0.9165, 0.5);
    let dp = alpha * D;
    let probe = |x: [f64; 3], u: [f64; 3]| {
        format!(
            "[[insert]]\ntype = \"particle\"\nposition = {x:?}\nvelocity = {u:?}\ndiameter = {D}\ndensity = {RHO}\n"
        )
    };
    let pair = impact_scene(
        &format!("restitution = {e}"),
        &(probe([0.0; 3], [v, 0.0, 0.0]) + &probe([1.05 * dp, 0.0, 0.0], [-v, 0.0, 0.0])),
        alpha,
        f,
    );
    let (s, sim) = build(&pair);
    assert_eq!(s.dem().unwrap().insert.len(), 2);
    assert!(
        approx::abs_diff_eq!(sim.particles.radius[0], 0.5 * dp, epsilon = 1e-15),
        "parcel diameter alpha d_p"
    );
    let m = alpha.powi(3) * bead_mass();
    assert!(
        approx::abs_diff_eq!(sim.particles.mass[0], m, epsilon = 1e-12 * m),
        "parcel mass alpha^3 m"
    );
    let k = alpha * f * KN;
    let tau_parcel = analytic_tau(0.5 * m, k, e);
    let tau_bead = analytic_tau(0.5 * bead_mass(), KN, e);
    // the scaling law, exact for the damped oscillator: tau' = tau alpha / sqrt(f)
    assert!(approx::abs_diff_eq!(
        tau_parcel / tau_bead,
        alpha / f.sqrt(),
        epsilon = 1e-12
    ));
    let gap = |s: &dem::Simulation| {
        let p = &s.particles;
        let dx = p.position[1][0] - p.position[0][0];
        p.radius[0] + p.radius[1] - dx.abs()
    };
    let v0 = sim.particles.velocity[1][0] - sim.particles.velocity[0][0];
    let t_pp = std::time::Instant::now();
    let (dur, end) = impact(sim, gap);
    let v1 = end.particles.velocity[1][0] - end.particles.velocity[0][0];
    let e_meas = -v1 / v0;
    println!(
        "parcel-parcel (alpha {alpha}, f {f}): e {e_meas:.5} (input {e}), duration {dur:.4e} s against {tau_parcel:.4e} s (= {:.3} tau_bead); {:.3} s",
        dur / tau_bead,
        t_pp.elapsed().as_secs_f64()
    );
    assert!(
        approx::abs_diff_eq!(e_meas, e, epsilon = 0.005 * e),
        "restitution {e_meas} against {e}"
    );
    assert!(
        approx::abs_diff_eq!(dur, tau_parcel, epsilon = 0.02 * tau_parcel),
        "duration {dur} against {tau_parcel}"
    );

    let wall = impact_scene(
        &format!(
            "restitution = 0.5\nrestitution_wall = {ew}\n[[walls]]\ntype = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 1.0, 0.0]"
        ),
        &probe([0.0, 0.55 * dp, 0.0], [0.0, -v, 0.0]),
        alpha,
        f,
    );
    let (_, sim) = build(&wall);
    let floor = |s: &dem::Simulation| s.particles.radius[0] - s.particles.position[0][1];
    let (dur, end) = impact(sim, floor);
    let e_meas = end.particles.velocity[0][1] / v;
    let tau_w = analytic_tau(m, k, ew);
    println!("parcel-wall: e {e_meas:.5} (input {ew}), duration {dur:.4e} s against {tau_w:.4e} s");
    assert!(
        approx::abs_diff_eq!(e_meas, ew, epsilon = 0.005 * ew),
        "wall restitution {e_meas} against {ew}"
    );
    assert!(
        approx::abs_diff_eq!(dur, tau_w, epsilon = 0.02 * tau_w),
        "wall duration {dur} against {tau_w}"
    );
}

/// A column of `beads` real beads poured into a 15 x 15 mm box with frictionless walls and
/// settled: (floor load over the last 20 ms (N), bed height (m), wall time (s), the real weight
/// (N)). Height: twice the mean centre height (a uniform bed from 0 to H has its solid's
/// centroid at H / 2).
fn settled_column(alpha: f64) -> (f64, f64, f64, f64) {
    let beads = 2000;
    let text = head("cg_column", 0.35)
        + &spring_dashpot(1.0e3, 0.3, 0.2173)
        + "friction_wall = 0.0\n"
        + &closed_box([0.015, 0.08, 0.015])
        + &random_pour(D, RHO, beads, [0.015, 0.045, 0.015])
        + "seed = 3\n"
        + &fidelity(alpha, 1.0);
    let (s, mut sim) = build(&text);
    let weight = beads as f64 * bead_mass() * 9.81;
    assert_eq!(
        sim.particles.len() as f64 * s.beads_per_parcel(),
        beads as f64
    );
    let t = std::time::Instant::now();
    let steps = (0.35 / sim.dt).ceil() as u64;
    let tail = (0.02 / sim.dt).ceil() as u64;
    let mut load = 0.0;
    for i in 0..steps {
        sim.step().unwrap();
        if i >= steps - tail {
            load -= sim.stats.wall_force.iter().map(|f| f[1]).sum::<f64>() / tail as f64;
        }
    }
    let p = &sim.particles;
    let h = 2.0 * p.position.iter().map(|x| x[1]).sum::<f64>() / p.len() as f64;
    (load, h, t.elapsed().as_secs_f64(), weight)
}

/// Floor load: the real bed's weight, 1 % (the settled bed's residual motion over 20 ms; the
/// parcels' total mass is exactly the beads' here, 2000 = 250 x 2^3). Height: the resolved
/// bed's within 10 %. A random packing's solid fraction does not depend on the sphere size,
/// but it falls within about half a diameter of every wall and of the free surface; in this
/// 15 mm column (12 bead or 6 parcel diameters across) that layer covers ~16 % of the bed
/// for the beads and twice that for the parcels, at roughly half the bulk fraction, so the
/// parcels' bed may stand up to ~8 % higher from geometry alone. A wider column would be
/// the tighter test; this is the one that fits the test budget of a loaded 2-core machine.
#[test]
fn settled_coarse_column_carries_the_real_weight_at_the_resolved_height() {
    let (load1, h1, wall1, weight) = settled_column(1.0);
    let (load2, h2, wall2, _) = settled_column(2.0);
    println!(
        "settled column: resolved floor load {load1:.5e} N, height {:.3} mm, {wall1:.1} s; alpha 2: {load2:.5e} N, height {:.3} mm, {wall2:.1} s; real weight {weight:.5e} N; height {:+.2} %",
        1e3 * h1,
        1e3 * h2,
        100.0 * (h2 - h1) / h1
    );
    assert!(
        approx::abs_diff_eq!(load1, weight, epsilon = 0.01 * weight),
        "resolved floor load {load1} against {weight}"
    );
    assert!(
        approx::abs_diff_eq!(load2, weight, epsilon = 0.01 * weight),
        "parcels' floor load {load2} against {weight}"
    );
    assert!(
        approx::abs_diff_eq!(h2, h1, epsilon = 0.10 * h1),
        "parcel bed {h2} m against the resolved {h1} m"
    );
}
