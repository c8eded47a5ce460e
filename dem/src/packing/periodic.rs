//! A block of equal beads settled under gravity (-y) on a floor at y = 0, periodic in x and z,
//! with the softened spring of [`super::settler`] and the small friction [`SETTLE_FRICTION`]
//! (nearly the dense random packing of the paper's "64 % static packing"). The block is what the bed generator tiles: being
//! periodic, its copies join without seams. It is left at the softened spring's overlaps; the
//! tiled bed is unloaded to the real spring afterwards ([`super::unload`]).

use super::settler::{Settler, SettlerParams};
use crate::vec3::*;
use crate::wall::{Wall, WallShape};
use crate::Result;
use rand::{Rng, SeedableRng};
use std::sync::atomic::{AtomicBool, Ordering};

/// Time step times sqrt(k_s / m) of the settler: a bead pressed by 12 contacts has
/// omega_max ~ sqrt(2 x 12 k_s / m) ~ 4.9 sqrt(k_s / m), so dt omega_max ~ 1, inside symplectic
/// Euler's limit 2 (0.1 gave the same beds at twice the cost, docs/packing.md).
pub const DT_OMEGA: f64 = 0.2;
/// Restitution of the settler's contacts (strongly dissipative: the pour comes to rest fast).
pub const SETTLE_RESTITUTION: f64 = 0.3;
/// The block is at rest when its kinetic energy per bead is below this times m g d.
pub const REST_KINETIC: f64 = 1e-6;
/// Periods of the slowest mode the block (after its fall) and the tiled bed (before its
/// unload) may take to come to rest (the packing creeps on at friction 0.05: 30 periods gave
/// the same beds, docs/packing.md).
pub const REST_PERIODS: f64 = 10.0;
/// Bead-bead friction of the settler, in the block and in the unload: small, so that the
/// packing is nearly as dense as a frictionless one (the paper's 64 %) and keeps its contacts
/// while unloaded, yet hyperstatic, so that it comes to rest. The scene's larger friction acts
/// in the final relaxation only (a static state stays static under a larger friction). 0.05
/// gave core solid fractions 0.623-0.625 and bulk coordination 5.50-5.53 for the CI beds, 0.02
/// gives 0.627-0.629 and 5.67-5.69 (docs/packing.md).
pub const SETTLE_FRICTION: f64 = 0.02;

/// The settled periodic block.
#[derive(Clone, Debug, PartialEq)]
pub struct PeriodicBlock {
    /// Period along x, m.
    pub lx: f64,
    /// Period along z, m.
    pub lz: f64,
    /// Bead radius, m.
    pub radius: f64,
    /// Bead centres, x in [0, lx), z in [0, lz), y above the floor y = 0, m.
    pub positions: Vec<Vec3>,
    /// Beads times settler steps of its settle.
    pub bead_steps: u64,
}

/// What the block is made of.
#[derive(Clone, Copy, Debug)]
pub struct BlockSpec {
    /// Period along x, m (at least 3.5 diameters).
    pub lx: f64,
    /// Period along z, m (at least 3.5 diameters).
    pub lz: f64,
    /// Height of the settled block, m (sets the bead count at ~0.64 packing).
    pub height: f64,
    /// Bead diameter, m.
    pub diameter: f64,
    /// Bead mass, kg.
    pub mass: f64,
    /// The softened spring k_s, N/m.
    pub ks: f64,
    /// k_t / k_n of the scene's law.
    pub kt_ratio: f64,
    /// eta_t / eta_n of the scene's law.
    pub tangential_damping: f64,
    /// |g|, m/s^2.
    pub gravity: f64,
    /// Seed of the initial jitter.
    pub seed: u64,
}

/// Reports a stage's progress: (stage name, step, planned steps of the stage).
pub type StageReport<'a> = &'a (dyn Fn(&str, u64, u64) + Sync);

/// Slowest (acoustic) angular frequency of a column `layers` beads high on springs `ks`:
/// (pi / 2) sqrt(k_s / m) / layers, 1/s.
pub fn slowest_mode(ks: f64, mass: f64, layers: f64) -> f64 {
    0.5 * std::f64::consts::PI * (ks / mass).sqrt() / layers.max(1.0)
}

/// Jittered simple cubic lattice at 1.15 d (solid fraction 0.34), high enough to settle to `height`.
fn initial_lattice(spec: &BlockSpec) -> Vec<Vec3> {
    let d = spec.diameter;
    let (nx, nz) = (
        (spec.lx / (1.15 * d)).floor() as usize,
        (spec.lz / (1.15 * d)).floor() as usize,
    );
    let (hx, hz) = (spec.lx / nx as f64, spec.lz / nz as f64);
    let hy = 1.15 * d;
    // Beads for `height` at 0.64 packing.
    let bead_volume = std::f64::consts::PI / 6.0 * d.powi(3);
    let n = (0.64 * spec.lx * spec.lz * spec.height / bead_volume).ceil() as usize;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(spec.seed);
    let jitter = 0.5 * (hx.min(hz).min(hy) - d) * 0.99;
    (0..n)
        .map(|k| {
            let (ix, rest) = (k % nx, k / nx);
            let (iz, iy) = (rest % nz, rest / nz);
            let mut j = || rng.gen_range(-jitter..=jitter);
            [
                ((ix as f64 + 0.5) * hx + j()).rem_euclid(spec.lx),
                (iy as f64 + 0.5) * hy + 0.5 * d + j().abs(),
                ((iz as f64 + 0.5) * hz + j()).rem_euclid(spec.lz),
            ]
        })
        .collect()
}

/// The block's floor: the plane y = 0, normal +y.
pub fn block_floor() -> Wall {
    Wall {
        name: "floor".into(),
        shape: WallShape::Plane {
            point: [0.0; 3],
            normal: [0.0, 1.0, 0.0],
        },
    }
}

/// Settles the block (see the module doc): a fall from a jittered loose lattice with a light
/// global damping, then near-critical damping until its kinetic energy per bead is below
/// [`REST_KINETIC`] m g d with the floor carrying its weight within 1 % (or [`REST_PERIODS`]
/// periods of its slowest mode).
/// `report` is called every 100 steps; a raised `stop` ends the work with
/// [`crate::DemError::Stopped`].
///
/// # Errors
/// A period below 3.5 diameters, and a stop request.
pub fn settle_block(
    spec: BlockSpec,
    report: StageReport,
    stop: Option<&AtomicBool>,
) -> Result<PeriodicBlock> {
    let d = spec.diameter;
    for (name, l) in [("lx", spec.lx), ("lz", spec.lz)] {
        if l.is_nan() || l < 3.5 * d {
            return Err(crate::DemError::field(
                format!("packing block {name}"),
                l,
                format!(">= 3.5 diameters ({:.4e} m)", 3.5 * d),
            ));
        }
    }
    let params = SettlerParams {
        diameter: d,
        mass: spec.mass,
        ks: spec.ks,
        kt_ratio: spec.kt_ratio,
        tangential_damping: spec.tangential_damping,
        restitution: SETTLE_RESTITUTION,
        period: Some((spec.lx, spec.lz)),
        walls: vec![block_floor()],
    };
    let mut s = Settler::new(params, initial_lattice(&spec), DT_OMEGA);
    s.friction = SETTLE_FRICTION;
    let g = spec.gravity;
    let omega1 = slowest_mode(spec.ks, spec.mass, spec.height / d);
    let period = 2.0 * std::f64::consts::PI / omega1 / s.dt;
    // The fall from the top of the lattice (~2 heights), lightly damped.
    let fall_steps = ((2.0 * 2.0 * spec.height / g).sqrt() / s.dt).ceil() as u64;
    let max_steps = fall_steps + (REST_PERIODS * period) as u64;
    let each = |_: &Settler, k: u64| {
        report("settle", k, max_steps);
        match stop.is_some_and(|f| f.load(Ordering::Relaxed)) {
            true => Err(crate::DemError::Stopped),
            false => Ok(()),
        }
    };
    s.settle(g, 0.2 * omega1, 0.0, 0, fall_steps, each)?;
    s.settle(g, omega1, REST_KINETIC, 0, max_steps - fall_steps, each)?;
    Ok(PeriodicBlock {
        lx: spec.lx,
        lz: spec.lz,
        radius: 0.5 * d,
        bead_steps: s.steps * s.x.len() as u64,
        positions: s.x,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lattice_start_has_no_overlap() {
        let spec = BlockSpec {
            lx: 5.3e-3,
            lz: 4.1e-3,
            height: 6e-3,
            diameter: 1e-3,
            mass: 1e-6,
            ks: 1e2,
            kt_ratio: 2.0 / 7.0,
            tangential_damping: 0.5,
            gravity: 9.81,
            seed: 1,
        };
        let x = initial_lattice(&spec);
        for i in 0..x.len() {
            for j in i + 1..x.len() {
                let mut dd = sub(x[j], x[i]);
                dd[0] -= spec.lx * (dd[0] / spec.lx).round();
                dd[2] -= spec.lz * (dd[2] / spec.lz).round();
                assert!(norm(dd) >= 1e-3, "beads {i} and {j} overlap at the start");
            }
        }
    }
}
