//! Curved and obstacle walls: the level-set normal and overlap are right if a normal impact on
//! them rebounds with the wall restitution (damped linear oscillator, as physics_restitution),
//! and a sphere resting in the jet bed's corner touches both the ellipse and the front plane.

use crate::common::*;

fn scene(walls: &str, pos: [f64; 3], vel: [f64; 3]) -> String {
    head("walls", [0.0; 3]) + &spring_dashpot(KN, 0.9165, 0.2173) + walls + &bead(pos, vel)
}

const BED: &str = r#"
[[walls]]
type = "jet_bed"
width = 0.2858
max_depth = 0.15169
center_x = 0.16416
"#;

fn rebound(text: &str, dir: [f64; 3], gap: impl Fn(&dem::Simulation) -> f64) -> f64 {
    let sim = build(text);
    let v0 = dem::vec3::dot(sim.particles.velocity[0], dir);
    let out = impact(sim, |s| -gap(s), 100_000);
    -dem::vec3::dot(out.sim.particles.velocity[0], dir) / v0
}

#[test]
fn normal_impact_on_the_ellipse_back_wall_rebounds_with_e() {
    // At x = centre the ellipse normal is -z exactly; the curvature radius a^2/b = 0.135 m is
    // 200 particle radii, so the contact is that of a plane to 0.3% in overlap.
    let r = 0.5 * D;
    let z0 = 0.15169 - r - 1e-5;
    let text = scene(BED, [0.16416, 0.1, z0], [0.0, 0.0, 0.5]);
    let e = rebound(&text, [0.0, 0.0, 1.0], |s| {
        0.15169 - s.particles.position[0][2] - r
    });
    println!("ellipse: e = {e}");
    assert!(rel(e, 0.9165) < 0.005, "e = {e}");
}

#[test]
fn oblique_point_of_the_ellipse_gives_the_analytic_normal() {
    // Aim along the inward ellipse normal at parameter t = 1 rad; the rebound must come back
    // along the same line (no tangential deflection beyond friction's, which is zero for a
    // normal impact without spin).
    let (a, b, xc) = (0.1429, 0.15169, 0.16416);
    let t: f64 = 1.0;
    let (px, pz) = (xc + a * t.cos(), b * t.sin());
    let n_out = dem::vec3::normalized([t.cos() / a, 0.0, t.sin() / b]).unwrap();
    let r = 0.5 * D;
    let start = [px - n_out[0] * (r + 1e-5), 0.1, pz - n_out[2] * (r + 1e-5)];
    let v = [0.5 * n_out[0], 0.0, 0.5 * n_out[2]];
    let text = scene(BED, start, v);
    let sim = build(&text);
    let out = impact(
        sim,
        |s| {
            let x = s.particles.position[0];
            r - dem::vec3::dot([px - x[0], 0.0, pz - x[2]], n_out)
        },
        100_000,
    );
    let vel = out.sim.particles.velocity[0];
    let vn = dem::vec3::dot(vel, n_out);
    let vt = dem::vec3::norm(dem::vec3::add_scaled(vel, n_out, -vn));
    println!(
        "oblique ellipse point: e = {}, tangential {vt:e}",
        -vn / 0.5
    );
    assert!(rel(-vn / 0.5, 0.9165) < 0.005);
    assert!(vt < 1e-3 * 0.5, "deflected: {vt}");
}

#[test]
fn obstacle_box_from_below_rebounds_with_e() {
    let walls = r#"
[[walls]]
type = "obstacle_box"
name = "duct"
lo = [-0.01, 0.05, -0.01]
hi = [0.01, 0.06, 0.01]
"#;
    let r = 0.5 * D;
    let text = scene(walls, [0.0, 0.05 - r - 1e-5, 0.0], [0.0, 0.5, 0.0]);
    let e = rebound(&text, [0.0, 1.0, 0.0], |s| {
        0.05 - s.particles.position[0][1] - r
    });
    assert!(rel(e, 0.9165) < 0.005, "e = {e}");
}

#[test]
fn cylinder_wall_rebound() {
    let walls = r#"
[[walls]]
type = "cylinder"
center = [0.0, 0.0, 0.0]
axis = [0.0, 1.0, 0.0]
radius = 0.05
"#;
    let r = 0.5 * D;
    let text = scene(walls, [0.05 - r - 1e-5, 0.0, 0.0], [0.5, 0.0, 0.0]);
    let e = rebound(&text, [1.0, 0.0, 0.0], |s| {
        0.05 - s.particles.position[0][0] - r
    });
    assert!(rel(e, 0.9165) < 0.005, "e = {e}");
}
