//! What a generated bed is checked by: coordination in the bulk, overlaps, clearance from the
//! walls, floor load against the weight, surface height and solid fraction.

pub use super::settler::Grid;
use super::spec::BedSpec;
use crate::sim::Simulation;
use crate::vec3::*;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

/// Layer next to the walls and below the surface left out of the bulk, in diameters.
pub const BULK_MARGIN: f64 = 2.0;
/// Margins of the core solid fraction (as the LIGGGHTS harness's settle scenes): from the
/// walls and floor, and below the surface, in diameters.
pub const CORE_WALL_MARGIN: f64 = 1.5;
/// See [`CORE_WALL_MARGIN`].
pub const CORE_SURFACE_MARGIN: f64 = 2.5;
/// Random sample points of the core solid fraction (standard error ~0.0008).
const CORE_SAMPLES: usize = 400_000;

/// Figures of one bed (lengths in diameters where the name says so, else SI).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BedMetrics {
    /// Beads.
    pub count: usize,
    /// Beads in the bulk: centres at least [`BULK_MARGIN`] d from every wall (floor included)
    /// and below the surface.
    pub bulk_count: usize,
    /// Mean number of touching neighbours of a bulk bead.
    pub bulk_coordination: f64,
    /// Mean number of touching neighbours over all beads.
    pub coordination: f64,
    /// Largest bead-bead overlap / d.
    pub max_pair_overlap: f64,
    /// Largest bead-wall overlap / d.
    pub max_wall_overlap: f64,
    /// Smallest distance of a bead centre inside a wall (level set) / d: > 0.5 - overlap.
    pub min_centre_clearance: f64,
    /// Floor load / weight.
    pub floor_load_ratio: f64,
    /// Mean over 2 d wide columns (2 d clear of the walls) of the highest bead top above the
    /// floor, m.
    pub surface_height: f64,
    /// Solid fraction of the core ([`CORE_WALL_MARGIN`], [`CORE_SURFACE_MARGIN`]).
    pub core_solid_fraction: f64,
    /// Bead volume / (cross-section x surface height).
    pub bed_solid_fraction: f64,
    /// Kinetic energy (translational + rotational) per bead / (m g d).
    pub kinetic_per_bead: f64,
}

/// Whether the point `p` lies inside some bead, |p - x_j| < r_j, among centres `x` (m) sorted
/// in `grid` (cells of at least the largest radius), `radius(j)` the radius of bead j (m).
pub fn covered(grid: &Grid, x: &[Vec3], p: Vec3, radius: impl Fn(usize) -> f64) -> bool {
    let mut hit = false;
    grid.for_each_near(p, |j| {
        let r = radius(j);
        hit |= norm2(sub(p, x[j])) < r * r
    });
    hit
}

/// Number of touching neighbours of each bead, |x_i - x_j| < r_i + r_j (each pair counted at
/// both ends), among beads of centres `x` and radii `r` (m) sorted in `grid` (cells of at
/// least the largest diameter).
pub fn touching_per_bead(grid: &Grid, x: &[Vec3], r: &[f64]) -> Vec<u32> {
    let mut contacts = vec![0u32; x.len()];
    for i in 0..x.len() {
        grid.for_each_near(x[i], |j| {
            if j > i && norm2(sub(x[i], x[j])) < (r[i] + r[j]) * (r[i] + r[j]) {
                contacts[i] += 1;
                contacts[j] += 1;
            }
        });
    }
    contacts
}

/// Measures the bed of `sim` (forces of its last step evaluated) built from `spec`.
pub fn measure(sim: &Simulation, spec: &BedSpec) -> BedMetrics {
    let p = &sim.particles;
    let (d, r) = (spec.diameter, 0.5 * spec.diameter);
    let n = p.len();
    let y0 = spec.floor_y();
    // Contacts per bead from the half list.
    let nl = &sim.neighbours;
    let mut contacts = vec![0u32; n];
    let mut max_pair: f64 = 0.0;
    for i in 0..n {
        for &j in &nl.partners[nl.offsets[i] as usize..nl.offsets[i + 1] as usize] {
            let j = j as usize;
            let gap = norm(sub(p.position[j], p.position[i])) - (p.radius[i] + p.radius[j]);
            if gap < 0.0 {
                contacts[i] += 1;
                contacts[j] += 1;
                max_pair = max_pair.max(-gap / d);
            }
        }
    }
    let clearance: Vec<f64> = p
        .position
        .iter()
        .map(|&x| {
            spec.walls
                .iter()
                .map(|w| w.level_set(x, 3.0 * d).0)
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    let min_phi = clearance.iter().copied().fold(f64::INFINITY, f64::min);
    let surface = surface_height(sim, spec);
    let in_bulk = |i: usize| {
        clearance[i] >= BULK_MARGIN * d && p.position[i][1] - y0 <= surface - BULK_MARGIN * d
    };
    let bulk: Vec<usize> = (0..n).filter(|&i| in_bulk(i)).collect();
    let bulk_z = bulk.iter().map(|&i| contacts[i] as f64).sum::<f64>() / bulk.len().max(1) as f64;
    let area = spec.cross_section();
    let bead_volume = std::f64::consts::PI / 6.0 * d.powi(3);
    let ke = sim.stats.kinetic_translational + sim.stats.kinetic_rotational;
    BedMetrics {
        count: n,
        bulk_count: bulk.len(),
        bulk_coordination: bulk_z,
        coordination: contacts.iter().map(|&c| c as f64).sum::<f64>() / n.max(1) as f64,
        max_pair_overlap: max_pair,
        max_wall_overlap: ((r - min_phi) / d).max(0.0),
        min_centre_clearance: min_phi / d,
        floor_load_ratio: super::relax::floor_load_ratio(sim, spec.floor),
        surface_height: surface,
        core_solid_fraction: core_solid_fraction(sim, spec, surface),
        bed_solid_fraction: n as f64 * bead_volume / (area * surface),
        kinetic_per_bead: ke / (n.max(1) as f64 * spec.mass() * spec.gravity * d),
    }
}

/// See [`BedMetrics::surface_height`], m.
fn surface_height(sim: &Simulation, spec: &BedSpec) -> f64 {
    let d = spec.diameter;
    let w = 2.0 * d;
    let nx = ((spec.hi[0] - spec.lo[0]) / w).ceil().max(1.0) as usize;
    let nz = ((spec.hi[2] - spec.lo[2]) / w).ceil().max(1.0) as usize;
    let mut top = vec![f64::NEG_INFINITY; nx * nz];
    for (x, r) in sim.particles.position.iter().zip(&sim.particles.radius) {
        let i = (((x[0] - spec.lo[0]) / w).floor().max(0.0) as usize).min(nx - 1);
        let k = (((x[2] - spec.lo[2]) / w).floor().max(0.0) as usize).min(nz - 1);
        top[i * nz + k] = top[i * nz + k].max(x[1] + r);
    }
    let y0 = spec.floor_y();
    let (mut sum, mut cols) = (0.0, 0usize);
    for i in 0..nx {
        for k in 0..nz {
            let c = [
                spec.lo[0] + (i as f64 + 0.5) * w,
                y0 + 3.0 * d,
                spec.lo[2] + (k as f64 + 0.5) * w,
            ];
            if top[i * nz + k].is_finite() && spec.fits(c, 2.0 * d) {
                sum += top[i * nz + k] - y0;
                cols += 1;
            }
        }
    }
    sum / cols.max(1) as f64
}

/// Share of random points of the core that lie inside a bead (fixed seed: reproducible).
fn core_solid_fraction(sim: &Simulation, spec: &BedSpec, surface: f64) -> f64 {
    let d = spec.diameter;
    let x = &sim.particles.position;
    if x.is_empty() {
        return 0.0;
    }
    let grid = Grid::new(x, d, None);
    let y0 = spec.floor_y();
    let (ylo, yhi) = (
        y0 + CORE_WALL_MARGIN * d,
        y0 + surface - CORE_SURFACE_MARGIN * d,
    );
    if yhi <= ylo {
        return 0.0;
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let (mut inside, mut total, mut tries) = (0usize, 0usize, 0usize);
    while total < CORE_SAMPLES && tries < 50 * CORE_SAMPLES {
        tries += 1;
        let q = [
            rng.gen_range(spec.lo[0]..spec.hi[0]),
            rng.gen_range(ylo..yhi),
            rng.gen_range(spec.lo[2]..spec.hi[2]),
        ];
        let clear = spec
            .walls
            .iter()
            .all(|w| w.level_set(q, CORE_WALL_MARGIN * d).0 >= CORE_WALL_MARGIN * d);
        if clear {
            total += 1;
            inside += covered(&grid, x, q, |_| 0.5 * d) as usize;
        }
    }
    inside as f64 / total.max(1) as f64
}
