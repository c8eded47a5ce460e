//! Stiff and extreme DEM cases with the jet bed's beads (d = 1.231 mm, rho = 2615 kg/m^3,
//! e = 0.9165, mu = 0.2173), each row appended to target/validation/results.csv with its wall
//! time:
//! 1. k_n = 5e5, 5e6, 5e7 N/m at dt = tau/20: head-on bead-bead and bead-wall impacts against
//!    the analytic damped linear oscillator (restitution e, duration
//!    pi / sqrt(k/m_eff - (eta/2 m_eff)^2)), as dem/tests/engine/physics_restitution.rs does at 5e5.
//! 2. A time step past `MAX_DT_OVER_TAU` (0.2 tau) is refused before the run, naming the key,
//!    the value and the limit (dem/tests/scene_files/scene_errors.rs covers dt_over_tau = 0.5).
//! 3. 300 beads at 50 m/s into the jet bed's elliptic wall and front plane, normal and at 45
//!    degrees: with k_n = 5e5 the analytic peak overlap exceeds the guard's 10% of the radius and
//!    the run stops with the guard's diagnosis; with k_n = 5e6 it completes, no bead leaves the
//!    bed, and the peak overlap is the damped oscillator's.
//!
//! The DEM side's `jet_bed` wall has no duct walls (the EB ducts exist on the fluid side only,
//! scenes/jetbed_marginal_eb.toml), so there is no duct case here.
//!
//! Scenes are TOML text edited through the `toml` crate.

use crate::dem_common::{analytic_tau, bead_mass, impact, pair_overlap, rel, velocity, D, RHO};
use crate::support::beads::CONTACT_TOML;
use dem::guard::MAX_DT_OVER_TAU;
use dem::vec3::*;
use dem::{DemError, Scene, Simulation};
use std::f64::consts::PI;
use std::time::Instant;
use toml::{Table, Value};

/// The beads' restitution and friction (reference/jetbed.toml).
const E: f64 = 0.9165;
const MU: f64 = 0.2173;
/// The spring constants of the sweep, N/m.
const STIFFNESS: [f64; 3] = [5.0e5, 5.0e6, 5.0e7];

/// A particle-free scene at dt = tau/20 without gravity.
fn base_text() -> String {
    format!(
        r#"
name = "stiff"
[simulation]
duration = 1.0
dt_over_tau = 0.05
gravity = [0.0, 0.0, 0.0]
{CONTACT_TOML}
"#
    )
}

const FLOOR: &str = r#"
type = "plane"
name = "floor"
point = [0.0, 0.0, 0.0]
normal = [0.0, 1.0, 0.0]
"#;

const BED: &str = r#"
type = "jet_bed"
width = 0.2858
max_depth = 0.15169
center_x = 0.16416
"#;

fn base(kn: f64) -> Table {
    let mut t: Table = base_text().parse().unwrap();
    let contact = t["contact"].as_table_mut().unwrap();
    contact.insert("spring_constant".into(), Value::Float(kn));
    assert_eq!(contact["restitution"].as_float(), Some(E));
    assert_eq!(contact["friction"].as_float(), Some(MU));
    t
}

fn vec_value(v: Vec3) -> Value {
    Value::Array(v.iter().map(|&x| Value::Float(x)).collect())
}

fn particle(pos: Vec3, vel: Vec3) -> Value {
    let mut p = Table::new();
    p.insert("type".into(), Value::String("particle".into()));
    p.insert("position".into(), vec_value(pos));
    p.insert("velocity".into(), vec_value(vel));
    p.insert("diameter".into(), Value::Float(D));
    p.insert("density".into(), Value::Float(RHO));
    Value::Table(p)
}

fn set_array(t: &mut Table, key: &str, items: Vec<Value>) {
    t.insert(key.into(), Value::Array(items));
}

fn wall(text: &str) -> Value {
    Value::Table(text.parse().unwrap())
}

fn build(t: &Table) -> dem::Result<Simulation> {
    Scene::from_str(&toml::to_string(t).unwrap(), "stiff scene")?.build()
}

// ---- 1. stiffness sweep ---------------------------------------------------------------------

/// Head-on impact of two beads at 0.5 m/s each (physics_restitution's scene): measured
/// (restitution, contact duration s).
fn pair_impact(kn: f64) -> (f64, f64) {
    let mut t = base(kn);
    set_array(
        &mut t,
        "insert",
        vec![
            particle([0.0; 3], [0.5, 0.0, 0.0]),
            particle([0.0013, 0.0, 0.0], [-0.5, 0.0, 0.0]),
        ],
    );
    let sim = build(&t).unwrap();
    let v0 = velocity(&sim, 2)[0] - velocity(&sim, 1)[0];
    let out = impact(sim, pair_overlap, 1_000_000);
    let v1 = velocity(&out.sim, 2)[0] - velocity(&out.sim, 1)[0];
    (-v1 / v0, out.duration)
}

/// A bead onto a plane at 0.7 m/s (physics_restitution's wall scene): measured (restitution,
/// contact duration s).
fn wall_impact(kn: f64) -> (f64, f64) {
    let mut t = base(kn);
    set_array(&mut t, "walls", vec![wall(FLOOR)]);
    set_array(
        &mut t,
        "insert",
        vec![particle([0.0, 0.00065, 0.0], [0.0, -0.7, 0.0])],
    );
    let sim = build(&t).unwrap();
    let v0 = sim.particles.velocity[0][1];
    let out = impact(
        sim,
        |s| s.particles.radius[0] - s.particles.position[0][1],
        1_000_000,
    );
    (-out.sim.particles.velocity[0][1] / v0, out.duration)
}

#[test]
fn restitution_and_duration_over_the_stiffness_sweep() {
    for kn in STIFFNESS {
        for (site, m_eff, run) in [
            (
                "pp",
                0.5 * bead_mass(),
                pair_impact as fn(f64) -> (f64, f64),
            ),
            ("pw", bead_mass(), wall_impact),
        ] {
            let clock = Instant::now();
            let (e, dur) = run(kn);
            let wall_s = clock.elapsed().as_secs_f64();
            let tau = analytic_tau(m_eff, kn, E);
            let case = format!("dem_stiff_{site}_kn{kn:.0e}");
            // docs/dem.md: restitution within 0.5%, duration within 2% at dt = tau/20
            for (q, reference, value, tol) in [
                ("restitution", E, e, 0.005),
                ("contact_duration_s", tau, dur, 0.02),
            ] {
                println!(
                    "{case} {q}: {value:.6e} vs {reference:.6e} ({:+.3}%), {wall_s:.3} s",
                    100.0 * (value - reference) / reference
                );
                crate::support::record(&case, q, reference, value, wall_s);
                assert!(
                    rel(value, reference) < tol,
                    "{case} {q}: {value} vs {reference}"
                );
            }
        }
    }
}

// ---- 2. time step past the limit ------------------------------------------------------------

/// The number after `marker` in `text` (up to the next space, `]` or `)`).
fn number_after(text: &str, marker: &str) -> f64 {
    let rest = &text[text
        .find(marker)
        .unwrap_or_else(|| panic!("no `{marker}` in: {text}"))
        + marker.len()..];
    let end = rest.find([' ', ']', ')']).unwrap_or(rest.len());
    rest[..end]
        .parse()
        .unwrap_or_else(|_| panic!("no number after `{marker}` in: {text}"))
}

#[test]
fn dt_over_tau_past_the_limit_is_refused_before_the_run() {
    let clock = Instant::now();
    let mut t = base(5.0e5);
    t["simulation"]
        .as_table_mut()
        .unwrap()
        .insert("dt_over_tau".into(), Value::Float(0.25));
    set_array(&mut t, "insert", vec![particle([0.0; 3], [0.0; 3])]);
    let err = build(&t).unwrap_err();
    let wall_s = clock.elapsed().as_secs_f64();
    let msg = err.to_string();
    println!("{msg}");
    assert!(matches!(err, DemError::InvalidField { .. }), "{msg}");
    for m in ["`simulation.dt_over_tau`", "0.25"] {
        assert!(msg.contains(m), "message lacks `{m}`: {msg}");
    }
    // the allowed range "(0, 0.2]": its upper end is the documented limit (docs/dem.md)
    let limit = number_after(&msg, "(0, ");
    crate::support::record(
        "dem_dt_over_tau_refused",
        "dt_over_tau_limit",
        0.2,
        limit,
        wall_s,
    );
    assert_eq!(limit, 0.2, "{msg}");
    assert_eq!(MAX_DT_OVER_TAU, 0.2);
}

#[test]
fn explicit_dt_past_the_limit_is_refused_at_the_stiffest_spring() {
    let kn = 5.0e7;
    // the scene's tau is the shorter of bead-bead (m_eff = m/2) and bead-wall (no walls here)
    let tau = analytic_tau(0.5 * bead_mass(), kn, E);
    let dt = 0.3 * tau;
    let clock = Instant::now();
    let mut t = base(kn);
    let sim_table = t["simulation"].as_table_mut().unwrap();
    sim_table.remove("dt_over_tau");
    sim_table.insert("dt".into(), Value::Float(dt));
    set_array(
        &mut t,
        "insert",
        vec![
            particle([0.0; 3], [0.5, 0.0, 0.0]),
            particle([0.0013, 0.0, 0.0], [-0.5, 0.0, 0.0]),
        ],
    );
    let err = build(&t).unwrap_err();
    let wall_s = clock.elapsed().as_secs_f64();
    let msg = err.to_string();
    println!("{msg}");
    for m in [
        "`simulation.dt`",
        "0.2 of the collision time",
        &format!("{dt:.4e} s"),
    ] {
        assert!(msg.contains(m), "message lacks `{m}`: {msg}");
    }
    let limit_s = number_after(&msg, "<= ");
    let tau_msg = number_after(&msg, "tau = ");
    crate::support::record(
        "dem_dt_refused_kn5e7",
        "dt_limit_s",
        0.2 * tau,
        limit_s,
        wall_s,
    );
    // both printed to 5 significant digits
    assert!(
        rel(limit_s, 0.2 * tau) < 1e-4,
        "limit {limit_s} vs {}",
        0.2 * tau
    );
    assert!(rel(tau_msg, tau) < 1e-4, "tau {tau_msg} vs {tau}");
}

// ---- 3. beads at 50 m/s onto the jet bed's walls ---------------------------------------------

/// Impact speed, m/s.
const V_JET: f64 = 50.0;
/// Gap between a bead's surface and the wall at the start, m.
const GAP: f64 = 1.0e-5;

#[derive(Clone, Copy, Debug)]
enum Target {
    /// The curved wall `bed.ellipse`, each bead aimed along the local normal.
    Ellipse,
    /// The flat front plane `bed.front` (z = 0).
    Front,
}

/// 20 x 15 beads one gap from `target`, 2 cm apart along the wall and 1 cm apart in y, moving
/// at V_JET into it, at `angle` (rad) from the normal with the tangential part along +y (the
/// walls are y-invariant, so every bead sees the same contact).
fn volley(target: Target, angle: f64) -> Vec<Value> {
    let (a, b, xc) = (0.1429, 0.15169, 0.16416);
    let r = 0.5 * D;
    let mut beads = Vec::new();
    for k in 0..20 {
        let (point, n_out) = match target {
            Target::Ellipse => {
                let t = 0.25 + k as f64 * (PI - 0.5) / 19.0;
                let n = normalized([t.cos() / a, 0.0, t.sin() / b]).unwrap();
                ([xc + a * t.cos(), 0.0, b * t.sin()], n)
            }
            Target::Front => ([xc - 0.1 + k as f64 * 0.01, 0.0, 0.0], [0.0, 0.0, -1.0]),
        };
        for j in 0..15 {
            let y = 0.02 + 0.01 * j as f64;
            let pos = add_scaled([point[0], y, point[2]], n_out, -(r + GAP));
            let vel = add_scaled(
                scale(n_out, V_JET * angle.cos()),
                [0.0, 1.0, 0.0],
                V_JET * angle.sin(),
            );
            beads.push(particle(pos, vel));
        }
    }
    beads
}

/// Undamped peak overlap v sqrt(m_eff / k) and the damped one
/// v / w0 exp(-zeta / sqrt(1 - zeta^2) atan(sqrt(1 - zeta^2) / zeta)), m, of a linear
/// spring-dashpot with restitution e hit at normal speed v.
fn peak_overlap(v: f64, m_eff: f64, k: f64, e: f64) -> (f64, f64) {
    let l = e.ln().abs();
    let zeta = l / (PI * PI + l * l).sqrt();
    let undamped = v * (m_eff / k).sqrt();
    let s = (1.0 - zeta * zeta).sqrt();
    (undamped, undamped * (-zeta / s * (s / zeta).atan()).exp())
}

/// Outcome of one volley.
struct Volley {
    /// The guard's verdict.
    result: dem::Result<()>,
    /// Largest wall overlap seen / radius.
    max_overlap: f64,
    /// Largest wall overlap / radius the contact pass measured (`StepStats`), over the steps.
    max_overlap_stats: f64,
    /// Largest pair overlap / radius the contact pass measured, over the steps.
    max_pair_overlap_stats: f64,
    /// Largest number of bead centres outside the bed (phi < 0 on a wall) at any step.
    max_outside: usize,
    /// Beads outside at the end.
    outside_end: usize,
    /// Beads that touched the wall.
    touched: usize,
    /// Wall time, s.
    wall_s: f64,
    /// The simulation when it ended.
    sim: Simulation,
}

/// Per bead: largest overlap over the walls / radius, and whether its centre is outside.
fn wall_state(sim: &Simulation) -> Vec<(f64, bool)> {
    let p = &sim.particles;
    (0..p.len())
        .map(|i| {
            let phi = sim
                .walls
                .iter()
                .map(|w| w.level_set(p.position[i], 1.0).0)
                .fold(f64::INFINITY, f64::min);
            ((p.radius[i] - phi) / p.radius[i], phi < 0.0)
        })
        .collect()
}

/// Shoots a volley and steps until every bead has hit the wall and left it, or the guard stops
/// the run.
fn shoot(target: Target, angle: f64, kn: f64) -> Volley {
    let clock = Instant::now();
    let mut t = base(kn);
    set_array(&mut t, "walls", vec![wall(BED)]);
    set_array(&mut t, "insert", volley(target, angle));
    let mut sim = build(&t).unwrap();
    let n = sim.particles.len();
    let mut touched = vec![false; n];
    let (mut max_overlap, mut max_outside) = (0.0_f64, 0);
    let (mut stats_wall, mut stats_pair) = (0.0_f64, 0.0_f64);
    let mut result = Ok(());
    for _ in 0..100_000 {
        result = sim.step();
        stats_wall = stats_wall.max(sim.stats.max_wall_overlap_ratio);
        stats_pair = stats_pair.max(sim.stats.max_pair_overlap_ratio);
        let state = wall_state(&sim);
        let mut in_contact = false;
        for (i, &(ov, _)) in state.iter().enumerate() {
            touched[i] |= ov > 0.0;
            in_contact |= ov > 0.0;
            max_overlap = max_overlap.max(ov);
        }
        max_outside = max_outside.max(state.iter().filter(|s| s.1).count());
        if result.is_err() || (!in_contact && touched.iter().all(|&t| t)) {
            break;
        }
    }
    let outside_end = wall_state(&sim).iter().filter(|s| s.1).count();
    Volley {
        result,
        max_overlap,
        max_overlap_stats: stats_wall,
        max_pair_overlap_stats: stats_pair,
        max_outside,
        outside_end,
        touched: touched.iter().filter(|&&t| t).count(),
        wall_s: clock.elapsed().as_secs_f64(),
        sim,
    }
}

fn case_name(target: Target, angle_deg: f64, kn: f64) -> String {
    format!("dem_50ms_{target:?}_{angle_deg:.0}deg_kn{kn:.0e}").to_lowercase()
}

/// The soft spring: the analytic peak is above the guard's limit, so the run must stop with
/// the guard's diagnosis before any bead is through the wall.
fn soft_spring_stops(target: Target, angle_deg: f64) {
    let kn = 5.0e5;
    let r = 0.5 * D;
    let vn = V_JET * angle_deg.to_radians().cos();
    let (undamped, damped) = peak_overlap(vn, bead_mass(), kn, E);
    println!(
        "k_n = {kn:e}: analytic peak overlap {:.1}% (undamped {:.1}%) of r",
        100.0 * damped / r,
        100.0 * undamped / r
    );
    assert!(damped > 0.1 * r, "the case must exceed the guard's limit");
    let v = shoot(target, angle_deg.to_radians(), kn);
    let case = case_name(target, angle_deg, kn);
    let err = v
        .result
        .expect_err("run went past the guard's overlap limit");
    let msg = err.to_string();
    println!("{case}: {msg}");
    let wall_name = match target {
        Target::Ellipse => "wall `bed.ellipse`",
        Target::Front => "wall `bed.front`",
    };
    for m in [
        "particle id",
        wall_name,
        "% of its radius",
        "guard.max_overlap_fraction",
        "raise the spring constant",
    ] {
        assert!(msg.contains(m), "diagnosis lacks `{m}`: {msg}");
    }
    // the named bead is one past the limit
    let id = number_after(&msg, "particle id ") as u32;
    let i = v.sim.index_of(id).unwrap();
    let state = wall_state(&v.sim);
    assert!(
        state[i].0 > 0.1,
        "named bead {id} at {:.3} of r",
        state[i].0
    );
    // detected in the step that crossed the limit: overlap < 10% + vn dt / r
    let per_step = vn * v.sim.dt / r;
    crate::support::record(
        &case,
        "max_overlap_at_stop_over_r",
        0.1,
        v.max_overlap,
        v.wall_s,
    );
    crate::support::record(&case, "beads_outside", 0.0, v.max_outside as f64, v.wall_s);
    println!(
        "{case}: stopped at step {} with max overlap {:.2}% of r (limit 10% + one step {:.2}%), \
         {} beads outside, {:.3} s",
        v.sim.step,
        100.0 * v.max_overlap,
        100.0 * per_step,
        v.max_outside,
        v.wall_s
    );
    assert!(
        v.max_overlap < 0.1 + per_step,
        "detected late: {}",
        v.max_overlap
    );
    assert_eq!(v.max_outside, 0);
}

/// A spring stiff enough for the analytic peak to stay below 10% of r: the volley completes,
/// no bead leaves the bed, and the peak overlap is the damped oscillator's.
fn stiff_spring_holds(target: Target, angle_deg: f64) {
    let r = 0.5 * D;
    let vn = V_JET * angle_deg.to_radians().cos();
    // 10% of r at 50 m/s normal needs k_n > m v^2 / (0.1 r)^2 = 1.7e6 N/m; 5e6 gives 5.8%
    let kn = 5.0e6;
    let (undamped, damped) = peak_overlap(vn, bead_mass(), kn, E);
    assert!(undamped < 0.1 * r);
    let v = shoot(target, angle_deg.to_radians(), kn);
    let case = case_name(target, angle_deg, kn);
    if let Err(e) = &v.result {
        panic!("{case}: {e}");
    }
    let n = v.sim.particles.len();
    println!(
        "{case}: {n} beads, {} touched, max overlap {:.3}% of r = {:.4}% of d (damped analytic \
         {:.3}% of r, undamped {:.3}%), {} outside, {} steps, {:.3} s",
        v.touched,
        100.0 * v.max_overlap,
        50.0 * v.max_overlap,
        100.0 * damped / r,
        100.0 * undamped / r,
        v.max_outside,
        v.sim.step,
        v.wall_s
    );
    crate::support::record(
        &case,
        "max_overlap_over_d",
        damped / D,
        v.max_overlap * r / D,
        v.wall_s,
    );
    crate::support::record(&case, "beads_outside", 0.0, v.max_outside as f64, v.wall_s);
    // the contact pass's own measure (what coupling.csv records): the same overlaps, computed
    // there from the same level sets at the same positions; the beads never touch each other
    assert!(
        rel(v.max_overlap_stats, v.max_overlap) < 1e-12,
        "contact pass {} vs {}",
        v.max_overlap_stats,
        v.max_overlap
    );
    assert_eq!(v.max_pair_overlap_stats, 0.0);
    assert_eq!(v.touched, n, "every bead hits the wall");
    assert_eq!(v.max_outside, 0, "beads through the wall");
    assert_eq!(v.outside_end, 0);
    // below the undamped spring's peak; within 2% of the damped one (the duration tolerance:
    // Verlet's amplitude error and the sampling of the peak at tau/28 steps)
    assert!(
        v.max_overlap * r < undamped,
        "{} vs {undamped}",
        v.max_overlap * r
    );
    assert!(
        rel(v.max_overlap * r, damped) < 0.02,
        "peak {} vs {damped}",
        v.max_overlap * r
    );
    // every bead rebounds from the wall
    let moving_in = (0..n)
        .filter(|&i| {
            let p = &v.sim.particles;
            let (_, g) = v
                .sim
                .walls
                .iter()
                .map(|w| w.level_set(p.position[i], 1.0))
                .min_by(|x, y| x.0.total_cmp(&y.0))
                .unwrap();
            dot(p.velocity[i], g) < 0.0
        })
        .count();
    assert_eq!(moving_in, 0, "beads still moving into the wall");
}

#[test]
fn jet_speed_normal_onto_the_ellipse() {
    soft_spring_stops(Target::Ellipse, 0.0);
    stiff_spring_holds(Target::Ellipse, 0.0);
}

#[test]
fn jet_speed_oblique_onto_the_ellipse() {
    soft_spring_stops(Target::Ellipse, 45.0);
    stiff_spring_holds(Target::Ellipse, 45.0);
}

#[test]
fn jet_speed_normal_onto_the_front_plane() {
    soft_spring_stops(Target::Front, 0.0);
    stiff_spring_holds(Target::Front, 0.0);
}

#[test]
fn jet_speed_oblique_onto_the_front_plane() {
    soft_spring_stops(Target::Front, 45.0);
    stiff_spring_holds(Target::Front, 45.0);
}
