//! `jetbed bench omissions`: what leaving out a part of the physics saves, on the dense hcp bed
//! of the LIGGGHTS comparison (100,000 beads, coordination 6.8). A scene builds only what it
//! names (docs/design.md, "Scenes"): friction zero on both contact kinds keeps no tangential
//! history and skips the tangential force; no walls evaluates no wall contact. Each variant is
//! the same state with that part taken out and its lists rebuilt; the variants run the same
//! steps alternating in rounds of 10 (a changing load hits them alike). Printed per variant:
//! throughput, its time per step over the full physics', and the bytes of state per bead
//! (particle arrays and lists, capacity) beside the full physics'. The variants are other
//! physics: this measures cost, not accuracy (a scene may leave out only what it does not need).
//! A frozen lower half (dem::frozen) is the omission of a region that would not move.

use anyhow::Result;

use super::{alternate, TimedSteps, COMPARE_ROUND};

/// One variant: its name and what it takes out of the state.
struct Variant {
    name: &'static str,
    what: &'static str,
    strip: fn(&mut dem::Simulation),
}

fn frictionless(sim: &mut dem::Simulation) {
    sim.coefficients.pp.friction = 0.0;
    sim.coefficients.pw.friction = 0.0;
}

fn wall_free(sim: &mut dem::Simulation) {
    sim.walls.clear();
}

/// The beads below the bed's mid-height frozen (dem::frozen): their pairs with each other, their
/// wall contacts and their integration left out.
fn lower_half_frozen(sim: &mut dem::Simulation) {
    let y = sim.particles.position.iter().map(|x| x[1]);
    let (lo, hi) = y.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
        (a.min(y), b.max(y))
    });
    let big = 1e3;
    sim.freeze(&[dem::frozen::FrozenSpec {
        lo: [-big; 3],
        hi: [big, 0.5 * (lo + hi), big],
        at: 0.0,
    }]);
}

fn neither(sim: &mut dem::Simulation) {
    frictionless(sim);
    wall_free(sim);
}

/// Runs the variants for `steps` steps each on `threads` threads and prints their figures.
pub fn bench_omissions(steps: u64, threads: usize) -> Result<()> {
    let pool = crate::thread_pool(Some(threads))?;
    let state = pool.install(|| super::hcp_bed(super::HCP_BEADS))?;
    let variants = [
        Variant {
            name: "full",
            what: "the scene as it is: bead friction with tangential histories, box walls",
            strip: |_| {},
        },
        Variant {
            name: "no_friction",
            what: "friction 0 on pairs and walls: no tangential histories, no tangential force",
            strip: frictionless,
        },
        Variant {
            name: "no_walls",
            what: "the box walls removed: no wall candidates or wall contacts",
            strip: wall_free,
        },
        Variant {
            name: "no_friction_no_walls",
            what: "both",
            strip: neither,
        },
        Variant {
            name: "lower_half_frozen",
            what: "the beads below mid-height frozen: no pairs among them, no wall contacts, not integrated",
            strip: lower_half_frozen,
        },
    ];
    let mut runs: Vec<TimedSteps> = variants
        .iter()
        .map(|v| {
            let mut sim = state.sim.clone();
            (v.strip)(&mut sim);
            sim.rebuild();
            // the lists at their length (a clone's capacity), as a scene built without the
            // part would hold them; the rebuild carries the pair histories over
            sim.neighbours = sim.neighbours.clone();
            TimedSteps::new(sim, dem::forces::PairKernel::Lanes)
        })
        .collect();
    drop(state);
    alternate(&pool, &mut runs, steps)?;
    let np = runs[0].sim.particles.len() as f64;
    let full_s = runs[0].wall_s;
    let full_bytes = runs[0].sim.heap_bytes() as f64 / np;
    let c = &runs[0].sim.coefficients;
    println!(
        "state: the dense hcp bed (scenes/regression/dense_bed.toml, relaxed), {np} beads, friction {} between beads and {} at walls, {} walls",
        c.pp.friction,
        c.pw.friction,
        runs[0].sim.walls.len()
    );
    println!("threads: {threads}");
    println!("steps: {steps} per variant, alternating in rounds of {COMPARE_ROUND}");
    for (v, r) in variants.iter().zip(&runs) {
        let bytes = r.sim.heap_bytes() as f64 / np;
        println!(
            "{}: {:.4e} particle-steps/s, time per step {:.3} of full (saves {:.1} %), cpu {:.2} s, state {:.0} B per bead (saves {:.0} B); {}",
            v.name,
            np * steps as f64 / r.wall_s,
            r.wall_s / full_s,
            100.0 * (1.0 - r.wall_s / full_s),
            r.cpu_s,
            bytes,
            full_bytes - bytes,
            v.what
        );
    }
    Ok(())
}
