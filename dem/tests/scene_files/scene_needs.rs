//! A scene builds only what it needs: no friction, no tangential history; no walls, no wall
//! lists; no gas, no external-force or drag arrays.

use crate::common::*;

fn scene(friction: f64, walls: bool) -> String {
    let w = if walls {
        closed_box([0.01; 3])
    } else {
        String::new()
    };
    head("needs", [0.0, -9.81, 0.0])
        + &spring_dashpot(KN, 0.9, friction)
        + &w
        + &format!(
            "[[insert]]\ntype = \"lattice\"\nlattice = \"hcp\"\ndiameter = {D:?}\n\
             density = {RHO:?}\nspacing = 0.999\nlo = [0.0, 0.0, 0.0]\nhi = [0.01, 0.01, 0.01]\n"
        )
}

#[test]
fn frictionless_scene_keeps_no_tangential_history() {
    let mut sim = build(&scene(0.0, true));
    sim.run_steps(10).unwrap();
    assert!(
        sim.stats.pair_contacts > 100,
        "the lattice must be in contact"
    );
    assert!(sim.neighbours.history.is_empty());
    assert!(sim.neighbours.wall_history.is_empty());
    let mut f = build(&scene(0.3, true));
    f.run_steps(10).unwrap();
    assert_eq!(f.neighbours.history.len(), f.neighbours.partners.len());
}

#[test]
fn scene_without_walls_evaluates_none() {
    let sim = build(&scene(0.3, false));
    assert!(sim.walls.is_empty());
    assert!(sim.neighbours.wall_ids.is_empty());
}

#[test]
fn scene_without_gas_allocates_no_gas_arrays() {
    let sim = build(&scene(0.3, true));
    assert!(sim.particles.external_force.is_none());
    assert!(sim.particles.drag.is_none());
}
