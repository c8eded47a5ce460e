//! Dense, settled benchmark states built without simulating a 34 cm fall (docs/design.md, "Benchmark states"):
//! a box of beads is settled once with a soft preparation spring from a jittered loose lattice,
//! switched to the real material and relaxed; the jet bed is made by tiling such a block through
//! the bed's level set. States are cached as checkpoints so a second call starts at once.

use crate::contact::{damping_factor_from_restitution, PairCoefficients};
use crate::forces::ContactCoefficients;
use crate::guard::GuardSettings;
use crate::particles::{ParticleInit, Particles};
use crate::scene::run_collision_time;
use crate::sim::{LawChoice, Simulation};
use crate::vec3::*;
use crate::wall::Wall;
use crate::{DemError, Result};
use rand::{Rng, SeedableRng};
use std::path::Path;

/// The jet bed's bead (reference/jetbed.toml): diameter, m.
pub const BEAD_DIAMETER: f64 = 0.001231;
/// Bead density, kg/m^3.
pub const BEAD_DENSITY: f64 = 2615.0;
/// Spring constant, N/m.
pub const BEAD_KN: f64 = 5.0e5;
/// Restitution (particle-particle and particle-wall).
pub const BEAD_RESTITUTION: f64 = 0.9165;
/// Friction (particle-particle and particle-wall).
pub const BEAD_FRICTION: f64 = 0.2173;

/// A prepared state and how it was made.
pub struct BenchState {
    /// The state, at dt = tau/20 with the bead material.
    pub sim: Simulation,
    /// How the state was made (printed by the benchmark).
    pub description: String,
}

/// Contact coefficients of the bead material with spring `kn` and restitution `e`.
pub fn bead_coefficients(kn: f64, e: f64) -> ContactCoefficients {
    let pp = PairCoefficients {
        kn,
        kt: 2.0 / 7.0 * kn,
        friction: BEAD_FRICTION,
        normal_damping: damping_factor_from_restitution(e),
        tangential_damping: 0.5,
    };
    ContactCoefficients { pp, pw: pp }
}

/// Rebuilds `sim` with coefficients `coef` at dt = tau/20 (guard restarted).
fn with_material(sim: Simulation, coef: ContactCoefficients) -> Result<Simulation> {
    let tau = run_collision_time(LawChoice::SpringDashpot, &coef, &sim.particles.mass)?;
    Simulation::new(
        sim.particles,
        sim.walls,
        LawChoice::SpringDashpot,
        coef,
        sim.gravity,
        0.05 * tau,
        sim.neighbours.skin,
        tau,
        GuardSettings::default(),
    )
}

fn mean_coordination(sim: &Simulation) -> f64 {
    2.0 * sim.stats.pair_contacts as f64 / sim.particles.len().max(1) as f64
}

/// Settles about `n` beads in a square box (height ~ 1.6 x width) and caches the state in
/// `cache` (a checkpoint file). Preparation: simple cubic lattice at 1.02 d with +-0.009 d jitter
/// (solid fraction 0.49), soft spring k_n = 500 N/m with e = 0.3 until the kinetic energy is
/// below 1e-4 of the potential energy drop, stiffened to 5e5 N/m in ten damped stages, then the
/// bead material and 300 relaxation steps.
pub fn dense_box(n: usize, cache: &Path, progress: Option<&dyn Fn(&str)>) -> Result<BenchState> {
    let describe = |s: &Simulation| {
        format!(
            "box of {} beads settled from a jittered cubic lattice with a soft preparation spring, \
             stiffened to k_n = 5e5 N/m in ten damped stages, relaxed 300 steps with the bead \
             material; mean coordination {:.2}",
            s.particles.len(),
            mean_coordination(s)
        )
    };
    if let Ok(cp) = crate::checkpoint::load(cache) {
        if cp.sim.particles.len() == n_lattice(n).0 || (n > BLOCK && cp.sim.particles.len() == n) {
            let sim = cp.sim;
            return Ok(BenchState {
                description: format!("{} (cached {})", describe(&sim), cache.display()),
                sim,
            });
        }
    }
    if n > BLOCK {
        return tiled_box(n, cache, progress);
    }
    let (count, per_side, layers) = n_lattice(n);
    let a = 1.02 * BEAD_DIAMETER;
    let r = 0.5 * BEAD_DIAMETER;
    let width = per_side as f64 * a + 0.02 * BEAD_DIAMETER;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(42);
    let mut particles = Particles::default();
    let mut id = 1u32;
    for l in 0..layers {
        for k in 0..per_side {
            for i in 0..per_side {
                let mut jitter = || rng.gen_range(-0.009..0.009) * BEAD_DIAMETER;
                let x = [
                    r + 0.01 * BEAD_DIAMETER + i as f64 * a + jitter(),
                    r + 0.01 * BEAD_DIAMETER + l as f64 * a + jitter(),
                    r + 0.01 * BEAD_DIAMETER + k as f64 * a + jitter(),
                ];
                particles.push(&ParticleInit {
                    id,
                    position: x,
                    velocity: [0.0; 3],
                    omega: [0.0; 3],
                    diameter: BEAD_DIAMETER,
                    density: BEAD_DENSITY,
                });
                id += 1;
            }
        }
    }
    debug_assert_eq!(particles.len(), count);
    let walls = box_walls(width, layers as f64 * a * 2.0, width);
    let soft = bead_coefficients(500.0, 0.3);
    let tau = run_collision_time(LawChoice::SpringDashpot, &soft, &particles.mass)?;
    let mut sim = Simulation::new(
        particles,
        walls,
        LawChoice::SpringDashpot,
        soft,
        [0.0, -9.81, 0.0],
        0.05 * tau,
        0.1 * BEAD_DIAMETER,
        tau,
        GuardSettings::default(),
    )?;
    let pe0 = sim.stats.potential;
    for chunk in 0.. {
        sim.run_steps(500)?;
        let ke = sim.stats.kinetic_translational + sim.stats.kinetic_rotational;
        let drop = pe0 - sim.stats.potential;
        if let Some(report) = progress {
            report(&format!(
                "preparing dense box: t = {:.3} s, KE/dPE = {:.2e}",
                sim.time,
                ke / drop.max(1e-300)
            ));
        }
        if (chunk > 10 && ke < 1e-4 * drop) || chunk > 2000 {
            break;
        }
    }
    // Stiffen in 10 steps of ~2x with heavy damping, 100 collision times each, so the soft
    // overlaps relax quasi-statically instead of exploding when the real spring is switched on.
    for s in 1..=10 {
        let kn = 500.0 * (BEAD_KN / 500.0f64).powf(s as f64 / 10.0);
        sim = with_material(sim, bead_coefficients(kn, 0.3))?;
        sim.run_steps(2000)?;
    }
    let mut sim = with_material(sim, bead_coefficients(BEAD_KN, BEAD_RESTITUTION))?;
    sim.run_steps(300)?;
    save_cache(cache, &sim)?;
    Ok(BenchState {
        description: describe(&sim),
        sim,
    })
}

/// A box of exactly `n` > [`BLOCK`] beads tiled from the settled block (square base, height about
/// equal to the width), relaxed 300 steps; cached in `cache`.
fn tiled_box(n: usize, cache: &Path, progress: Option<&dyn Fn(&str)>) -> Result<BenchState> {
    let block = dense_box(
        BLOCK,
        &cache.with_file_name(format!("dense_box_{BLOCK}.bin")),
        progress,
    )?
    .sim;
    let volume = n as f64 * std::f64::consts::PI / 6.0 * BEAD_DIAMETER.powi(3) / 0.6;
    let width = volume.cbrt();
    let walls = box_walls(width, 4.0 * width, width);
    let sites = tile_block(&block, n, &walls, width, width)?;
    let sim = relaxed_beads(&sites, walls, 300)?;
    save_cache(cache, &sim)?;
    Ok(BenchState {
        description: format!(
            "box of {n} beads tiled from a settled {BLOCK}-bead block, relaxed 300 steps; mean \
             coordination {:.2}",
            mean_coordination(&sim)
        ),
        sim,
    })
}

/// Beads of the bead material at rest at `sites` (m) inside `walls`, at dt = tau/20 under
/// gravity, relaxed `steps` steps.
fn relaxed_beads(sites: &[Vec3], walls: Vec<Wall>, steps: u64) -> Result<Simulation> {
    let mut particles = Particles::default();
    for (k, x) in sites.iter().enumerate() {
        particles.push(&ParticleInit {
            id: k as u32 + 1,
            position: *x,
            velocity: [0.0; 3],
            omega: [0.0; 3],
            diameter: BEAD_DIAMETER,
            density: BEAD_DENSITY,
        });
    }
    let coef = bead_coefficients(BEAD_KN, BEAD_RESTITUTION);
    let tau = run_collision_time(LawChoice::SpringDashpot, &coef, &particles.mass)?;
    let mut sim = Simulation::new(
        particles,
        walls,
        LawChoice::SpringDashpot,
        coef,
        [0.0, -9.81, 0.0],
        0.05 * tau,
        0.1 * BEAD_DIAMETER,
        tau,
        GuardSettings::default(),
    )?;
    sim.run_steps(steps)?;
    Ok(sim)
}

/// (count, beads per side, layers) of the preparation lattice for about `n` beads.
fn n_lattice(n: usize) -> (usize, usize, usize) {
    let per_side = ((n as f64 / 1.6).cbrt().round() as usize).max(2);
    let layers = n.div_ceil(per_side * per_side).max(1);
    (per_side * per_side * layers, per_side, layers)
}

fn box_walls(wx: f64, wy: f64, wz: f64) -> Vec<Wall> {
    use crate::scene::WallSpec;
    WallSpec::Box {
        name: Some("box".into()),
        lo: [0.0; 3],
        hi: [wx, wy, wz],
        open: vec![],
    }
    .expand(0)
    .expect("valid box")
}

fn save_cache(path: &Path, sim: &Simulation) -> Result<()> {
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d)
            .map_err(|e| DemError::io(format!("creating {}", d.display()), e))?;
    }
    crate::checkpoint::save(
        path,
        &crate::checkpoint::CheckpointRef {
            format_version: crate::checkpoint::FORMAT_VERSION,
            scene_text: "",
            csv_len: 0,
            next_vtk: 0,
            sim,
        },
    )
}

/// Beads of the settled block that large states are tiled from.
pub const BLOCK: usize = 20_000;

/// Tiles the settled `block` over x in [0, lx] and z in [0, lz] and upward, keeps the sites
/// inside every wall, and returns the lowest `count` of them (m). The block is cropped one
/// diameter from its side walls and 1.5 diameters below its top so the tiles do not carry
/// wall layering into the seams.
fn tile_block(
    block: &Simulation,
    count: usize,
    walls: &[Wall],
    lx: f64,
    lz: f64,
) -> Result<Vec<Vec3>> {
    let bp = &block.particles;
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for x in &bp.position {
        for k in 0..3 {
            lo[k] = lo[k].min(x[k]);
            hi[k] = hi[k].max(x[k]);
        }
    }
    let d = BEAD_DIAMETER;
    let crop_lo = [lo[0] + d, lo[1], lo[2] + d];
    let crop_hi = [hi[0] - d, hi[1] - 1.5 * d, hi[2] - d];
    let period: Vec3 = std::array::from_fn(|k| crop_hi[k] - crop_lo[k] + d);
    let sites: Vec<Vec3> = bp
        .position
        .iter()
        .filter(|x| (0..3).all(|k| x[k] >= crop_lo[k] && x[k] <= crop_hi[k]))
        .copied()
        .collect();
    let r = 0.5 * d;
    let (nx, nz) = (
        (lx / period[0]).ceil() as i64,
        (lz / period[2]).ceil() as i64,
    );
    let mut out: Vec<Vec3> = Vec::new();
    let mut ty = 0i64;
    while out.len() < count {
        if ty > 1000 {
            return Err(DemError::Insertion {
                which: "bench state".into(),
                message: format!("tiling reached only {} of {count} beads", out.len()),
            });
        }
        for tz in 0..nz {
            for tx in 0..nx {
                for b in &sites {
                    let x = [
                        b[0] - crop_lo[0] + tx as f64 * period[0] + r,
                        b[1] - crop_lo[1] + ty as f64 * period[1] + r,
                        b[2] - crop_lo[2] + tz as f64 * period[2] + r,
                    ];
                    if x[0] + r <= lx
                        && x[2] + r <= lz
                        && walls.iter().all(|w| w.level_set(x, r).0 >= r)
                    {
                        out.push(x);
                    }
                }
            }
        }
        ty += 1;
    }
    out.sort_by(|a, b| a[1].partial_cmp(&b[1]).unwrap());
    out.truncate(count);
    Ok(out)
}

/// The full jet bed: `count` beads in the semicircular bed (jetbed.toml: W = 0.2858 m,
/// D_mx = 0.15169 m, centre x = Lx / 2 = 0.16416 m, floor y = 0), made by tiling a settled box
/// block (from [`dense_box`] with [`BLOCK`] beads, cached beside `cache`) through the bed, keeping beads inside the
/// level set and below the height that gives `count` beads, then relaxing 200 steps.
pub fn jet_bed(count: usize, cache: &Path, progress: Option<&dyn Fn(&str)>) -> Result<BenchState> {
    let walls = jet_bed_walls();
    let describe = |s: &Simulation, top: f64| {
        format!(
            "jet bed: {} beads tiled from a settled box block through the bed's level set up to \
             y = {top:.4} m, relaxed 200 steps; mean coordination {:.2}",
            s.particles.len(),
            mean_coordination(s)
        )
    };
    if let Ok(cp) = crate::checkpoint::load(cache) {
        if cp.sim.particles.len() == count {
            let top = cp.sim.particles.top_centre_y();
            return Ok(BenchState {
                description: format!("{} (cached {})", describe(&cp.sim, top), cache.display()),
                sim: cp.sim,
            });
        }
    }
    let block_cache = cache.with_file_name(format!("dense_box_{BLOCK}.bin"));
    let block = dense_box(BLOCK, &block_cache, progress)?.sim;
    let candidates = tile_block(&block, count, &walls, 0.32832, 0.16)?;
    drop(block);
    let sim = relaxed_beads(&candidates, walls, 200)?;
    save_cache(cache, &sim)?;
    let top = sim.particles.top_centre_y();
    Ok(BenchState {
        description: describe(&sim, top),
        sim,
    })
}

/// The jet bed's walls from jetbed.toml: ellipse (W/2, D_mx) centred at x = Lx/2, front plane
/// z = 0, distributor y = 0.
pub fn jet_bed_walls() -> Vec<Wall> {
    crate::scene::WallSpec::JetBed {
        name: Some("bed".into()),
        width: 0.2858,
        max_depth: 0.15169,
        center_x: 0.5 * 0.32832,
        floor_y: 0.0,
    }
    .expand(0)
    .expect("valid bed")
}
