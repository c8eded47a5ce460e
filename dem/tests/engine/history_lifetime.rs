//! When a tangential history ends, per law.
//!
//! The physical law (`spring_dashpot`) forgets a contact's tangential displacement the step the
//! contact ends: a new contact starts from zero (Cundall & Strack 1979). The LIGGGHTS law
//! (`liggghts_hooke`) follows LIGGGHTS 3.8 (its source and experiments, docs/liggghts.md): a
//! particle-particle history is left untouched while the pair is apart and in the neighbour
//! list, and cleared only at a list rebuild at which the pair does not overlap; a primitive
//! wall's history is cleared the first step without overlap. The harness compares these runs
//! with LIGGGHTS itself (scenes/regression/recontact_channel*.toml); these tests check the
//! rules directly on the state, without LIGGGHTS.
//!
//! Scene: two beads in a channel between two planes: they collide obliquely with spin, fly
//! apart, bounce off their walls and collide again. The first pair contact ends with a normal
//! force above zero, so its history is not clipped to zero by the Coulomb limit at the end.

use crate::common::*;
use dem::vec3::*;

/// The channel scene; `trigger`: add a bead far from everything moving 5 m/s along y, which
/// makes the list rebuild every ~615 steps (half a skin of motion) while the pair stays listed.
fn channel(law: &str, trigger: bool) -> dem::Simulation {
    let third = if trigger {
        format!(
            "[[insert]]\ntype = \"particle\"\nposition = [0.0, 4.0e-3, 0.0]\n\
             velocity = [0.0, 5.0, 0.0]\ndiameter = {D}\ndensity = {RHO}"
        )
    } else {
        String::new()
    };
    let contact = match law {
        "liggghts_hooke" => {
            "law = \"liggghts_hooke\"\nkn = 5.0e5\nkt = 142857.14285714287\n\
             gamman = 34719.49137961703\ngammat = 17359.745689808515\nfriction = 0.2173\n\
             gamman_wall = 24550.38779387508\ngammat_wall = 12275.19389693754"
        }
        _ => "law = \"spring_dashpot\"\nspring_constant = 5.0e5\nrestitution = 0.9165\nfriction = 0.2173",
    };
    build(&format!(
        r#"
name = "channel"
[simulation]
duration = 1.0
dt = 2.0e-7
gravity = [0.0, 0.0, 0.0]
skin_fraction = 1.0
[contact]
{contact}
[[walls]]
type = "plane"
name = "left"
point = [-1.29e-3, 0.0, 0.0]
normal = [1.0, 0.0, 0.0]
[[walls]]
type = "plane"
name = "right"
point = [1.30e-3, 0.0, 0.0]
normal = [-1.0, 0.0, 0.0]
[[insert]]
type = "particle"
position = [-6.40e-4, 1.0e-5, -2.0e-5]
velocity = [0.2, 0.03, -0.02]
omega = [40.0, -60.0, 90.0]
diameter = {D}
density = {RHO}
[[insert]]
type = "particle"
position = [6.454e-4, -1.0e-5, 1.5e-5]
velocity = [-0.15, -0.02, 0.01]
omega = [-20.0, 70.0, -30.0]
diameter = {D}
density = {RHO}
{third}
"#
    ))
}

/// One step's view of the pair's and the walls' histories.
struct Seen {
    pair_contact: bool,
    pair_history: Vec3,
    wall_contacts: u64,
    wall_history: f64,
    builds: u64,
    /// Gap between the pair's surfaces, m.
    gap: f64,
    /// Verlet skin, m.
    skin: f64,
}

fn look(s: &dem::Simulation) -> Seen {
    Seen {
        pair_contact: pair_overlap(s) > 0.0,
        pair_history: s
            .neighbours
            .history
            .to_vec()
            .first()
            .copied()
            .unwrap_or([0.0; 3]),
        wall_contacts: s.stats.wall_contacts,
        wall_history: s
            .neighbours
            .wall_history
            .iter()
            .map(|h| norm(*h))
            .fold(0.0, f64::max),
        builds: s.neighbours.builds,
        gap: -pair_overlap(s),
        skin: s.neighbours.skin,
    }
}

/// Runs until the pair's second contact starts; returns the states of all steps.
fn until_recontact(mut s: dem::Simulation) -> Vec<Seen> {
    let mut seen = vec![look(&s)];
    let mut contacts = 0;
    for _ in 0..20_000 {
        s.step().unwrap();
        let now = look(&s);
        if now.pair_contact && !seen.last().unwrap().pair_contact {
            contacts += 1;
        }
        seen.push(now);
        if contacts == 2 {
            return seen;
        }
    }
    panic!("the pair did not touch twice");
}

/// (last step of the first pair contact, first step of the second).
fn pair_gap(seen: &[Seen]) -> (usize, usize) {
    let end = seen
        .windows(2)
        .position(|w| w[0].pair_contact && !w[1].pair_contact)
        .unwrap();
    let again = seen.len() - 1;
    (end, again)
}

#[test]
fn liggghts_law_keeps_pair_history_across_separation_without_rebuild() {
    let seen = until_recontact(channel("liggghts_hooke", false));
    let (end, again) = pair_gap(&seen);
    let h = seen[end].pair_history;
    assert!(norm(h) > 0.0, "first contact must end with a history");
    // Skin = d: no particle moves half a diameter, so the list is never rebuilt.
    assert_eq!(seen[again].builds, 1, "no rebuild in this run");
    for (k, s) in seen.iter().enumerate().take(again).skip(end + 1) {
        // Untouched while apart: bit for bit the value of the last contact step.
        assert_eq!(s.pair_history, h, "step {k}: history changed while apart");
    }
}

#[test]
fn liggghts_law_clears_pair_history_at_a_rebuild_while_apart() {
    let seen = until_recontact(channel("liggghts_hooke", true));
    let (end, again) = pair_gap(&seen);
    assert!(norm(seen[end].pair_history) > 0.0);
    let first_build = (end + 1..again)
        .find(|&k| seen[k].builds > seen[end].builds)
        .expect("the trigger bead must force a rebuild while the pair is apart");
    // Apart by less than the skin: the pair is in the new list, so only the overlap test of
    // the rebuild (not the list cutoff) clears its history.
    let b = &seen[first_build];
    assert!(
        b.gap > 0.0 && b.gap < b.skin,
        "gap {} skin {}",
        b.gap,
        b.skin
    );
    for (k, s) in seen.iter().enumerate().take(again).skip(end + 1) {
        if k < first_build {
            assert_eq!(s.pair_history, seen[end].pair_history, "step {k}");
        } else {
            assert_eq!(
                s.pair_history, [0.0; 3],
                "step {k}: not cleared by the rebuild"
            );
        }
    }
}

#[test]
fn physical_law_clears_pair_history_when_contact_ends() {
    let seen = until_recontact(channel("spring_dashpot", false));
    let (end, again) = pair_gap(&seen);
    assert!(norm(seen[end].pair_history) > 0.0);
    for (k, s) in seen.iter().enumerate().take(again).skip(end + 1) {
        assert_eq!(
            s.pair_history, [0.0; 3],
            "step {k}: history kept while apart"
        );
    }
}

#[test]
fn both_laws_clear_wall_history_when_wall_contact_ends() {
    for law in ["liggghts_hooke", "spring_dashpot"] {
        let seen = until_recontact(channel(law, false));
        let (mut wall_episodes, mut with_history) = (0, 0);
        for w in seen.windows(2) {
            if w[0].wall_contacts > 0 && w[1].wall_contacts == 0 {
                wall_episodes += 1;
                // The LIGGGHTS law may end a contact with a zero history already (the Coulomb
                // limit is zero once limitForce clamps F_n); count those that do not.
                with_history += usize::from(w[0].wall_history > 0.0);
                assert_eq!(
                    w[1].wall_history, 0.0,
                    "{law}: wall history kept while apart"
                );
            }
        }
        assert!(
            with_history >= 1,
            "{law}: no wall contact ended with a history"
        );
        assert!(wall_episodes >= 2, "{law}: both beads must hit their walls");
    }
}
