//! Frozen regions (dem::frozen): a frozen bead does not move whatever pushes it, a free bead
//! meets it with the scene's law, and the work of the frozen beads' own pairs and walls is
//! left out. References: the damped linear oscillator of a bead against an immovable partner
//! (Cundall & Strack 1979), the static overlap m g / k_n of a bead resting on it, and a
//! brute-force count of the pairs.

use crate::common::*;
use dem::vec3::*;

/// A `[[frozen]]` block for the box `lo`..`hi` (m) at time `at` (s).
fn frozen(lo: Vec3, hi: Vec3, at: f64) -> String {
    format!("[[frozen]]\nlo = {lo:?}\nhi = {hi:?}\nat = {at:?}\n")
}

/// The box around the bead at the origin (centres within a tenth of a diameter).
fn around_origin() -> String {
    frozen([-1e-4; 3], [1e-4; 3], 0.0)
}

#[test]
fn a_bead_rebounds_from_a_frozen_bead_as_from_an_immovable_partner() {
    // The pair keeps the law's damping eta_n = c sqrt(m_eff k_n) with m_eff = m/2 (as for two
    // free beads); against a partner that cannot move the bead's own mass m oscillates, so its
    // damping ratio is the scene's over sqrt(2) and its restitution follows from that ratio.
    let e = 0.9165;
    let text = head("frozen_pair", [0.0; 3])
        + &spring_dashpot(KN, e, 0.0)
        + &bead([0.0; 3], [0.0; 3])
        + &bead([0.0013, 0.0, 0.0], [-0.5, 0.0, 0.0])
        + &around_origin();
    let sim = build(&text);
    let x_frozen = sim.particles.position[sim.index_of(1).unwrap()];
    let v0 = velocity(&sim, 2)[0];
    let out = impact(sim, pair_overlap, 100_000);
    assert_eq!(out.sim.frozen_count(), 1);
    let a = out.sim.index_of(1).unwrap();
    assert_eq!(
        out.sim.particles.position[a], x_frozen,
        "the frozen bead moved"
    );
    assert_eq!(out.sim.particles.velocity[a], [0.0; 3]);
    let e_meas = -velocity(&out.sim, 2)[0] / v0;
    let l = e.ln().abs();
    let zeta = l / (std::f64::consts::PI.powi(2) + l * l).sqrt() / 2f64.sqrt();
    let e_ref = (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
    let tau_ref = std::f64::consts::PI / (KN / bead_mass() * (1.0 - zeta * zeta)).sqrt();
    println!(
        "frozen partner: e = {e_meas:.6} (analytic {e_ref:.6}), duration {:.4e} s (analytic {tau_ref:.4e} s)",
        out.duration
    );
    // the restitution tests' tolerances (0.5 %, 2 %): the step is tau/20 of a free pair and
    // resolves this longer contact better
    assert!(
        rel(e_meas, e_ref) < 0.005,
        "restitution {e_meas} vs {e_ref}"
    );
    assert!(
        rel(out.duration, tau_ref) < 0.02,
        "duration {}",
        out.duration
    );
}

#[test]
fn a_bead_rests_on_a_frozen_bead_that_gravity_and_the_floor_leave_alone() {
    // The frozen bead floats 5 d above the floor under gravity; a free bead set on top of it
    // settles to the static overlap m g / k_n, and the frozen bead carries its weight.
    let g = 9.81;
    let y0 = 5.0 * D;
    let m = bead_mass();
    let text = head("frozen_rest", [0.0, -g, 0.0])
        + &spring_dashpot(KN, 0.5, 0.2)
        + FLOOR
        + &bead([0.0, y0, 0.0], [0.0; 3])
        + &bead([0.0, y0 + D, 0.0], [0.0; 3])
        + &frozen([-1e-4, y0 - 1e-4, -1e-4], [1e-4, y0 + 1e-4, 1e-4], 0.0);
    let mut sim = build(&text);
    // e = 0.5: the bead's oscillation on the contact decays by e per half period (~4e-6 s);
    // 4000 steps of ~2e-7 s are ~200 periods
    sim.run_steps(4000).unwrap();
    let (a, b) = (sim.index_of(1).unwrap(), sim.index_of(2).unwrap());
    assert_eq!(
        sim.particles.position[a],
        [0.0, y0, 0.0],
        "the frozen bead moved"
    );
    assert_eq!(
        sim.stats.wall_contacts, 0,
        "a frozen bead has no wall contact"
    );
    let overlap = pair_overlap(&sim);
    let static_overlap = m * g / KN;
    println!(
        "resting: overlap {overlap:.4e} m (m g / k_n = {static_overlap:.4e}), frozen bead's force {:?} N, weight {:.4e} N",
        sim.particles.force[a],
        m * g
    );
    // 1 %: after ~200 damped periods the oscillation left is far below it
    assert!(rel(overlap, static_overlap) < 0.01, "overlap {overlap}");
    assert!(rel(-sim.particles.force[a][1], m * g) < 0.01);
    assert!(norm(sim.particles.velocity[b]) < 1e-6);
}

/// The dense bed of the shared helpers with its beads below `y_cut` frozen at time `at`.
fn bed_with_frozen_base(y_cut: f64, at: f64) -> String {
    dense_bed_scene("spring_dashpot", 0.015, false) + &frozen([-1.0; 3], [1.0, y_cut, 1.0], at)
}

#[test]
fn the_pairs_of_two_frozen_beads_leave_the_list_and_nothing_frozen_moves() {
    let y_cut = 0.0075;
    let mut sim = build(&bed_with_frozen_base(y_cut, 0.0));
    sim.run_steps(1).unwrap();
    let n_frozen = sim.frozen_count();
    let held: Vec<(u32, Vec3)> = (0..sim.particles.len())
        .filter(|&i| sim.particles.frozen[i])
        .map(|i| (sim.particles.id[i], sim.particles.position[i]))
        .collect();
    assert!(
        n_frozen > 500 && n_frozen < sim.particles.len() - 500,
        "{n_frozen}"
    );
    assert!(held.iter().all(|(_, x)| x[1] < y_cut));
    sim.run_steps(400).unwrap();
    assert!(sim.neighbours.builds > 1, "the run must cross a rebuild");
    // brute force: every pair within the list's reach, less those of two frozen beads
    let p = &sim.particles;
    let skin = sim.neighbours.skin;
    let (mut within, mut both) = (0usize, 0usize);
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            let reach = p.radius[i] + p.radius[j] + skin;
            if norm2(sub(p.position[i], p.position[j])) < reach * reach {
                within += 1;
                both += usize::from(p.frozen[i] && p.frozen[j]);
            }
        }
    }
    // the list was built at the last rebuild and beads moved since, by less than half the
    // skin each: compare with the brute force at the build positions' reach only loosely,
    // and exactly on the frozen pairs (frozen beads have not moved)
    let listed = sim.neighbours.partners.len();
    let frozen_listed = (0..p.len())
        .flat_map(|i| {
            let (s, e) = (
                sim.neighbours.offsets[i] as usize,
                sim.neighbours.offsets[i + 1] as usize,
            );
            sim.neighbours.partners[s..e]
                .iter()
                .map(move |&j| (i, j as usize))
        })
        .filter(|&(i, j)| p.frozen[i] && p.frozen[j])
        .count();
    println!(
        "{n_frozen} of {} beads frozen: {listed} listed pairs, {within} within reach now, {both} of them frozen pairs left out",
        p.len()
    );
    assert_eq!(frozen_listed, 0, "pairs of two frozen beads in the list");
    assert!(
        both > 1000,
        "the frozen base must have pairs of its own: {both}"
    );
    assert!(
        listed < within,
        "the list holds the frozen pairs: {listed} >= {within}"
    );
    for (id, x) in &held {
        let i = sim.index_of(*id).unwrap();
        assert_eq!(p.position[i], *x, "frozen bead {id} moved");
        assert_eq!(p.velocity[i], [0.0; 3]);
    }
}

#[test]
fn a_freeze_later_in_the_run_resumes_bitwise_identically() {
    // the checkpoint is taken before the freeze's time: the pending region is part of the state
    let probe = build(&bed_with_frozen_base(0.0075, 0.0));
    let at = 150.5 * probe.dt;
    let mut straight = build(&bed_with_frozen_base(0.0075, at));
    let mut first = straight.clone();
    straight.run_steps(300).unwrap();
    first.run_steps(100).unwrap();
    assert_eq!(first.frozen_count(), 0);
    let mut resumed = through_checkpoint(&first, "frozen_cp");
    resumed.run_steps(200).unwrap();
    assert!(straight.frozen_count() > 500);
    assert_eq!(straight.particles, resumed.particles);
    assert_eq!(straight.neighbours, resumed.neighbours);
}
