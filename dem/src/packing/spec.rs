//! What a generated bed depends on, read from a scene: the beads, the contact law, gravity, the
//! walls, the count, the seed and the generator's version. Its hash is the cache key.

use crate::forces::ContactCoefficients;
use crate::guard::GuardSettings;
use crate::insert::InsertSpec;
use crate::scene::{run_collision_time, Scene};
use crate::sim::LawChoice;
use crate::vec3::*;
use crate::wall::{Wall, WallShape};
use crate::{DemError, Result};
use serde::Serialize;

/// Version of the generator: raise it whenever a change alters the beds it makes, so that
/// cached beds of an older generator are not reused.
pub const GENERATOR_VERSION: u32 = 5;

/// How the settled block becomes the bed (docs/packing.md).
#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq, Default)]
pub enum Route {
    /// The block is tiled and clipped at the softened spring, and the whole tiled bed is
    /// settled and unloaded ([`super::unload`]) before the final relaxation. The default: the
    /// beds it makes meet every acceptance criterion.
    #[default]
    UnloadBed,
    /// The block is unloaded to the real spring's overlaps alone (periodic, its cost does not
    /// grow with the bed), then tiled and clipped; only the layer next to the side walls is
    /// settled again ([`super::wall_layer`]) before the final relaxation. Not yet usable: the
    /// held beads next to the re-settled layer are not at rest in the real law and the bed
    /// flows (docs/packing.md, "What is left").
    UnloadBlock,
}

/// Everything a generated bed depends on (SI units).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct BedSpec {
    /// Generator version ([`GENERATOR_VERSION`]).
    pub version: u32,
    /// Bead diameter, m.
    pub diameter: f64,
    /// Bead density, kg/m^3.
    pub density: f64,
    /// Number of beads.
    pub count: usize,
    /// Lower corner of the region the bed may fill (the scene's insert block), m.
    pub lo: Vec3,
    /// Upper corner of that region, m.
    pub hi: Vec3,
    /// The wall surfaces.
    pub walls: Vec<Wall>,
    /// Index in `walls` of the floor (a plane with normal +y).
    pub floor: usize,
    /// The contact law of the final relaxation.
    pub law: LawChoice,
    /// Its coefficients.
    pub coefficients: ContactCoefficients,
    /// |g| (gravity is along -y), m/s^2.
    pub gravity: f64,
    /// Time step of the final relaxation, s.
    pub dt: f64,
    /// Collision time of the law, s.
    pub collision_time: f64,
    /// Verlet skin, m.
    pub skin: f64,
    /// Stability guard of the relaxation.
    pub guard: GuardSettings,
    /// Period of the settled block along x and z, in diameters.
    pub block_diameters: f64,
    /// Seed of the block's initial jitter.
    pub seed: u64,
    /// How the block becomes the bed.
    pub route: Route,
}

impl BedSpec {
    /// Mass of one bead, kg.
    pub fn mass(&self) -> f64 {
        self.density * std::f64::consts::PI / 6.0 * self.diameter.powi(3)
    }

    /// Reads the spec from a scene: its first insert block (lattice or random, with a count)
    /// gives the beads and the region, its walls must include a floor (a plane with normal +y),
    /// and gravity must point along -y.
    ///
    /// # Errors
    /// Names the scene field that does not fit and what is allowed.
    pub fn from_scene(scene: &Scene, seed: u64, block_diameters: f64) -> Result<BedSpec> {
        let g = scene.simulation.gravity;
        if !(g[0] == 0.0 && g[2] == 0.0 && g[1] < 0.0) {
            return Err(DemError::field(
                "simulation.gravity",
                format!("{g:?}"),
                "[0, -g, 0] with g > 0 (the bed generator settles along -y)",
            ));
        }
        let (diameter, density, count, lo, hi) =
            match scene.insert.as_slice() {
                [InsertSpec::Lattice {
                    diameter,
                    density,
                    count: Some(count),
                    lo,
                    hi,
                    ..
                }]
                | [InsertSpec::Random {
                    diameter,
                    density,
                    count,
                    lo,
                    hi,
                    ..
                }] => (*diameter, *density, *count, *lo, *hi),
                _ => return Err(DemError::field(
                    "insert",
                    format!("{} block(s)", scene.insert.len()),
                    "exactly one block of type lattice (with count) or random: the beads to pack",
                )),
            };
        if !(block_diameters >= 3.5 && block_diameters.is_finite()) {
            return Err(DemError::field(
                "block width",
                block_diameters,
                ">= 3.5 bead diameters",
            ));
        }
        let walls = scene.walls()?;
        let floor = walls
            .iter()
            .position(|w| matches!(w.shape, WallShape::Plane { normal, .. } if normal == [0.0, 1.0, 0.0]))
            .ok_or_else(|| {
                DemError::field(
                    "walls",
                    "no floor",
                    "a plane (or box face, or jet_bed) with normal [0, 1, 0] for the bed to rest on",
                )
            })?;
        let (law, coefficients) = scene.coefficients();
        let mass = density * std::f64::consts::PI / 6.0 * diameter.powi(3);
        let tau = run_collision_time(law, &coefficients, &[mass, mass])?;
        let dt = scene.time_step(tau);
        Ok(BedSpec {
            version: GENERATOR_VERSION,
            diameter,
            density,
            count,
            lo,
            hi,
            walls,
            floor,
            law,
            coefficients,
            gravity: -g[1],
            dt,
            collision_time: tau,
            skin: scene.simulation.skin_fraction * diameter,
            guard: scene.guard,
            block_diameters,
            seed,
            route: Route::default(),
        })
    }

    /// The cache key: SHA-1 (hex) of the spec's bincode bytes. Any change of a field changes it.
    pub fn key(&self) -> String {
        let bytes = bincode::serialize(self).expect("a bed spec serialises");
        sha1_smol::Sha1::from(bytes).digest().to_string()
    }

    /// Floor elevation, m.
    pub fn floor_y(&self) -> f64 {
        match self.walls[self.floor].shape {
            WallShape::Plane { point, .. } => point[1],
            _ => unreachable!("the floor is a plane (checked in from_scene)"),
        }
    }

    /// Whether a bead centred at `x` lies inside every wall with a clearance of at least
    /// `clearance` (m) beyond its radius.
    pub fn fits(&self, x: Vec3, clearance: f64) -> bool {
        let r = 0.5 * self.diameter;
        self.walls
            .iter()
            .all(|w| w.level_set(x, r + clearance + self.diameter).0 >= r + clearance)
    }

    /// Horizontal area of the region inside the walls (beds's cross-section), m^2: the share
    /// of a d/4 grid over the region's x-z rectangle, 2 d above the floor, where a bead fits.
    pub fn cross_section(&self) -> f64 {
        let h = 0.25 * self.diameter;
        let y = self.floor_y() + 2.0 * self.diameter;
        let (nx, nz) = (
            ((self.hi[0] - self.lo[0]) / h).ceil() as usize,
            ((self.hi[2] - self.lo[2]) / h).ceil() as usize,
        );
        let mut inside = 0usize;
        for i in 0..nx {
            for k in 0..nz {
                let x = [
                    self.lo[0] + (i as f64 + 0.5) * h,
                    y,
                    self.lo[2] + (k as f64 + 0.5) * h,
                ];
                if self.walls.iter().all(|w| w.level_set(x, h).0 >= 0.0) {
                    inside += 1;
                }
            }
        }
        inside as f64 * h * h
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A 1 cm box of 1 mm beads, open at the top.
    pub(crate) const SCENE: &str = r#"
name = "t"
[simulation]
duration = 1.0
[contact]
law = "spring_dashpot"
spring_constant = 5.0e5
restitution = 0.9
friction = 0.2
[[walls]]
type = "box"
lo = [0.0, 0.0, 0.0]
hi = [0.01, 0.05, 0.01]
open = ["ymax"]
[[insert]]
type = "random"
diameter = 1.0e-3
density = 2500.0
count = 100
lo = [0.0, 0.0, 0.0]
hi = [0.01, 0.05, 0.01]
"#;

    #[test]
    fn cross_section_of_a_box_is_its_area() {
        let sc = Scene::from_str(SCENE, "t").unwrap();
        let s = BedSpec::from_scene(&sc, 1, 10.0).unwrap();
        // The d/4 grid of a 1 cm box (40 x 40 cells) is exact up to the cells cut by the
        // walls: cell centres at h/2 from the wall lie inside.
        assert!(approx::abs_diff_eq!(
            s.cross_section(),
            1e-4,
            epsilon = 1e-12
        ));
    }

    #[test]
    fn a_scene_without_floor_is_refused_by_name() {
        let text = SCENE.replace("open = [\"ymax\"]", "open = [\"ymax\", \"ymin\"]");
        let sc = Scene::from_str(&text, "t").unwrap();
        let e = BedSpec::from_scene(&sc, 1, 10.0).unwrap_err().to_string();
        assert!(e.contains("walls") && e.contains("normal [0, 1, 0]"), "{e}");
    }
}
