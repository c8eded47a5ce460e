//! Settling under gravity into a box, to rest: static force balance and packing.
//!
//! References: at static equilibrium the floor carries the whole weight N m g when the side
//! walls are frictionless (they can only push horizontally), so |F_floor| = N m g; tolerance 1%
//! (issue), the residual being the bed's remaining momentum change. Random packings of frictional
//! spheres settle to solid fractions between random loose (~0.55-0.58 for mu ~ 0.3-1) and random
//! close packing (0.64) (Onoda & Liniger 1990; Song, Wang & Makse 2008); the issue asks for
//! 0.58-0.645 in the bulk, measured away from walls and the free surface.

use crate::common::*;
use dem::vec3::*;

const N: usize = 2500;

fn settle() -> dem::Simulation {
    // A softer spring (k_n = 5e3 N/m, tau = 50 us) keeps the test affordable; overlaps stay
    // below 1e-4 of the radius under this bed's weight, so the packing is that of rigid spheres.
    let w = 15.0 * D;
    let text = head("settle", [0.0, -9.81, 0.0])
        + &spring_dashpot(5000.0, 0.5, 0.3)
        + "friction_wall = 0.0\n"
        + &closed_box([w, 0.05, w])
        + "open = [\"ymax\"]\n"
        + &random_pour(N, [w, 0.028, w], 3);
    let mut sim = build(&text);
    let steps = (0.25 / sim.dt) as u64;
    sim.run_steps(steps).unwrap();
    sim
}

/// Solid fraction in [lo, hi] by sampling a 40^3 point grid (sampling error ~ 0.3%).
fn solid_fraction(sim: &dem::Simulation, lo: Vec3, hi: Vec3) -> f64 {
    let p = &sim.particles;
    let k = 40;
    let mut hit = 0usize;
    for a in 0..k {
        for b in 0..k {
            for c in 0..k {
                let x = [
                    lo[0] + (a as f64 + 0.5) / k as f64 * (hi[0] - lo[0]),
                    lo[1] + (b as f64 + 0.5) / k as f64 * (hi[1] - lo[1]),
                    lo[2] + (c as f64 + 0.5) / k as f64 * (hi[2] - lo[2]),
                ];
                if (0..p.len()).any(|i| norm2(sub(p.position[i], x)) < p.radius[i] * p.radius[i]) {
                    hit += 1;
                }
            }
        }
    }
    hit as f64 / (k * k * k) as f64
}

#[test]
fn settled_bed_floor_carries_weight_and_packs_randomly() {
    let t0 = std::time::Instant::now();
    let sim = settle();
    let wall_s = t0.elapsed().as_secs_f64();
    let weight = -sim.total_weight()[1];
    let floor = -sim.wall_force("box.ymin").unwrap()[1]; // the particles push the floor down
    let ke = sim.stats.kinetic_translational + sim.stats.kinetic_rotational;
    let top = sim.particles.top_centre_y();
    let w = 15.0 * D;
    let phi = solid_fraction(
        &sim,
        [3.0 * D, 2.0 * D, 3.0 * D],
        [w - 3.0 * D, top - 3.0 * D, w - 3.0 * D],
    );
    println!(
        "settle: floor {floor:.6e} N vs weight {weight:.6e} N ({:+.3}%), KE {ke:.3e} J, bed top {top:.4e} m, \
         bulk solid fraction {phi:.4}, wall {wall_s:.1} s",
        100.0 * (floor - weight) / weight
    );
    assert!(ke < 1e-3 * weight * D, "bed not at rest: KE {ke}");
    assert!(
        rel(floor, weight) < 0.01,
        "floor {floor} vs weight {weight}"
    );
    assert!((0.58..=0.645).contains(&phi), "solid fraction {phi}");
}
