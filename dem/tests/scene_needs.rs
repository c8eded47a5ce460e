//! A scene builds only what it needs: no friction, no tangential history; no walls, no wall
//! lists; no gas, no external-force or drag arrays.

mod common;
use common::*;

fn scene(friction: f64, walls: bool) -> String {
    let w = if walls {
        "[[walls]]\ntype = \"box\"\nlo = [0.0, 0.0, 0.0]\nhi = [0.01, 0.01, 0.01]\n"
    } else {
        ""
    };
    format!(
        r#"
name = "needs"
[simulation]
duration = 1.0
[contact]
law = "spring_dashpot"
spring_constant = {KN}
restitution = 0.9
friction = {friction}
{w}
[[insert]]
type = "lattice"
lattice = "hcp"
diameter = {D}
density = {RHO}
spacing = 0.999
lo = [0.0, 0.0, 0.0]
hi = [0.01, 0.01, 0.01]
"#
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
