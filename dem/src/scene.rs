//! The DEM sections of a scene (TOML): typed sections with `deny_unknown_fields`, every value
//! validated with an error naming the field, the value and the allowed range, and the builder
//! that turns a scene into a [`Simulation`] holding only what the scene needs. The whole file
//! (with its gas sections, which the DEM does not know) is read by the `scene` crate; the
//! text readers here take DEM-only scenes (the DEM's own tests and runs, its checkpoints).

mod contact_section;

pub use contact_section::{ContactSection, LiggghtsHookeParams, SpringDashpotParams};

use crate::contact::{collision_time, PairCoefficients};
use crate::forces::ContactCoefficients;
use crate::frozen::FrozenSpec;
use crate::guard::{GuardSettings, MAX_DT_OVER_TAU};
use crate::insert::{InsertSpec, InsertionBounds};
use crate::sim::{LawChoice, Simulation};
use crate::vec3::*;
use crate::wall::{EllipseCylinderY, Wall, WallShape};
use crate::{DemError, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The DEM part of a scene: its name and DEM sections.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Name of the scene (used for the default output folder).
    pub name: String,
    /// Time stepping and gravity.
    pub simulation: SimulationSection,
    /// The contact law and its coefficients.
    pub contact: ContactSection,
    /// Wall surfaces (none: no wall is evaluated).
    #[serde(default)]
    pub walls: Vec<WallSpec>,
    /// Particle insertion blocks, applied in order.
    pub insert: Vec<InsertSpec>,
    /// Output intervals and folder.
    #[serde(default)]
    pub output: OutputSection,
    /// Stability guard limits.
    #[serde(default)]
    pub guard: GuardSettings,
    /// Frozen regions ([`crate::frozen`]; none: every bead moves).
    #[serde(default)]
    pub frozen: Vec<FrozenSpec>,
}

/// `[simulation]`
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSection {
    /// Simulated time to run, s (> 0).
    pub duration: f64,
    /// Time step, s. If absent, dt = dt_over_tau * tau.
    pub dt: Option<f64>,
    /// dt / tau when `dt` is absent (0 < x <= 0.2). Default 0.05 (tau/20, the paper's choice).
    pub dt_over_tau: Option<f64>,
    /// Gravity, m/s^2. Default [0, -9.81, 0] (y up, as the jet bed).
    #[serde(default = "default_gravity")]
    pub gravity: Vec3,
    /// Verlet skin as a fraction of the largest particle diameter (0 < x <= 1). Default 0.1.
    #[serde(default = "default_skin")]
    pub skin_fraction: f64,
}

fn default_gravity() -> Vec3 {
    [0.0, -9.81, 0.0]
}
fn default_skin() -> f64 {
    0.1
}

/// `[[walls]]`: one wall, by `type`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum WallSpec {
    /// A plane; particles on the side `normal` points to.
    Plane {
        /// Name (default `plane<k>`).
        name: Option<String>,
        /// A point on the plane, m.
        point: Vec3,
        /// Normal into the particle region (normalised when read).
        normal: Vec3,
    },
    /// The inside of an axis-aligned box: six planes `<name>.xmin` ... `<name>.zmax`.
    Box {
        /// Name (default `box`).
        name: Option<String>,
        /// Lower corner, m.
        lo: Vec3,
        /// Upper corner, m.
        hi: Vec3,
        /// Faces to leave out, e.g. ["ymax"] for an open top.
        #[serde(default)]
        open: Vec<String>,
    },
    /// The inside of an infinite cylinder.
    Cylinder {
        /// Name (default `cylinder<k>`).
        name: Option<String>,
        /// A point on the axis, m.
        center: Vec3,
        /// Axis direction (normalised when read).
        axis: Vec3,
        /// Radius, m.
        radius: f64,
    },
    /// The jet bed: ellipse of semi-axes width/2 (x) and max_depth (z), centre (center_x, z = 0),
    /// along y, clipped by the front plane z = 0, with the distributor plane y = floor_y.
    JetBed {
        /// Name prefix (default `bed`): walls `bed.ellipse`, `bed.front`, `bed.floor`.
        name: Option<String>,
        /// Bed width W, m.
        width: f64,
        /// Maximum depth D_mx, m.
        max_depth: f64,
        /// x of the ellipse centre, m.
        center_x: f64,
        /// Elevation of the distributor, m (default 0).
        #[serde(default)]
        floor_y: f64,
    },
    /// The outside of an axis-aligned box (an obstacle, e.g. a jet duct).
    ObstacleBox {
        /// Name (default `obstacle<k>`).
        name: Option<String>,
        /// Lower corner, m.
        lo: Vec3,
        /// Upper corner, m.
        hi: Vec3,
    },
}

/// `[output]`
#[derive(Clone, Debug, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields)]
pub struct OutputSection {
    /// Output folder (default `target/runs/<name>`).
    pub dir: Option<PathBuf>,
    /// Simulated time between VTK snapshots, s (default duration / 10; 0 = none).
    pub vtk_interval: Option<f64>,
    /// Simulated time between CSV rows, s (default duration / 200).
    pub csv_interval: Option<f64>,
    /// Simulated time between checkpoints, s (default duration / 4).
    pub checkpoint_interval: Option<f64>,
}

impl Scene {
    /// Reads and validates a scene file.
    ///
    /// # Errors
    /// A [`DemError::SceneParse`] for syntax, missing or unknown keys and wrong types (the
    /// message names the key and line), a [`DemError::InvalidField`] for values out of range.
    pub fn from_file(path: &Path) -> Result<Scene> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| DemError::io(format!("reading scene {}", path.display()), e))?;
        let mut scene = Scene::from_str(&text, &path.display().to_string())?;
        scene.resolve_paths(path.parent().unwrap_or(Path::new(".")));
        Ok(scene)
    }

    /// Parses and validates scene text; `origin` names it in messages.
    pub fn from_str(text: &str, origin: &str) -> Result<Scene> {
        let scene: Scene = toml::from_str(text).map_err(|e| DemError::SceneParse {
            path: origin.to_string(),
            message: e.to_string(),
        })?;
        scene.validate()?;
        Ok(scene)
    }

    /// Makes the relative paths inside the insertion blocks relative to `base` (the scene
    /// file's folder).
    pub fn resolve_paths(&mut self, base: &Path) {
        for ins in &mut self.insert {
            ins.resolve_paths(base);
        }
    }

    /// Checks every value against its allowed range.
    pub fn validate(&self) -> Result<()> {
        let s = &self.simulation;
        positive("simulation.duration", s.duration)?;
        if let Some(dt) = s.dt {
            positive("simulation.dt", dt)?;
        }
        if let Some(r) = s.dt_over_tau {
            in_range("simulation.dt_over_tau", r, 0.0, false, MAX_DT_OVER_TAU)?;
        }
        if s.dt.is_some() && s.dt_over_tau.is_some() {
            return Err(DemError::field(
                "simulation.dt",
                "set together with simulation.dt_over_tau",
                "one of the two",
            ));
        }
        finite_vec("simulation.gravity", s.gravity)?;
        in_range("simulation.skin_fraction", s.skin_fraction, 0.0, false, 1.0)?;
        self.contact.validate()?;
        for (k, w) in self.walls.iter().enumerate() {
            for wall in w.expand(k)? {
                wall.validate(&format!("walls[{k}]"))?;
            }
        }
        if self.insert.is_empty() {
            return Err(DemError::field(
                "insert",
                "an empty list",
                "at least one [[insert]] block",
            ));
        }
        for (k, ins) in self.insert.iter().enumerate() {
            ins.validate(&format!("insert[{k}]"))?;
        }
        let o = &self.output;
        for (f, v) in [
            ("output.vtk_interval", o.vtk_interval),
            ("output.csv_interval", o.csv_interval),
            ("output.checkpoint_interval", o.checkpoint_interval),
        ] {
            if let Some(v) = v {
                nonneg(f, v)?;
            }
        }
        in_range(
            "guard.max_overlap_fraction",
            self.guard.max_overlap_fraction,
            0.0,
            false,
            1.0,
        )?;
        positive("guard.energy_tolerance", self.guard.energy_tolerance)?;
        for (k, f) in self.frozen.iter().enumerate() {
            f.validate(&format!("frozen[{k}]"))?;
        }
        Ok(())
    }

    /// The wall surfaces of the scene.
    pub fn walls(&self) -> Result<Vec<Wall>> {
        let mut out = Vec::new();
        for (k, w) in self.walls.iter().enumerate() {
            out.extend(w.expand(k)?);
        }
        if out.len() > u16::MAX as usize {
            return Err(DemError::field(
                "walls",
                out.len(),
                "at most 65535 surfaces",
            ));
        }
        Ok(out)
    }

    /// The law and its coefficients.
    pub fn coefficients(&self) -> (LawChoice, ContactCoefficients) {
        self.contact.coefficients()
    }

    /// The run's time step (s) for the collision time `tau` (s): `simulation.dt`, or
    /// `simulation.dt_over_tau` (default 0.05) times `tau`.
    pub fn time_step(&self, tau: f64) -> f64 {
        match (self.simulation.dt, self.simulation.dt_over_tau) {
            (Some(dt), _) => dt,
            (None, r) => r.unwrap_or(0.05) * tau,
        }
    }

    /// Builds the run: inserts the particles, resolves the time step, checks it against the
    /// collision time, and evaluates the initial forces.
    ///
    /// # Errors
    /// Insertion failures, and a time step above [`MAX_DT_OVER_TAU`] of the collision time
    /// (the message gives the limit in seconds).
    pub fn build(&self) -> Result<Simulation> {
        let all = self.inserted()?;
        self.build_part(&all, |_| true)
    }

    /// The particles the scene's insertion blocks place, in order, ids set ([`Scene::build`]
    /// makes them a run).
    ///
    /// # Errors
    /// Insertion failures.
    pub fn inserted(&self) -> Result<Vec<crate::particles::ParticleInit>> {
        crate::insert::inserted(&self.insert, &self.walls()?)
    }

    /// Hands every particle of [`Scene::inserted`] to `f` in order without holding them
    /// ([`crate::insert::each_inserted`]); returns the insertion's count and bounds (what
    /// [`Scene::build_selected`] needs of the whole run).
    ///
    /// # Errors
    /// Insertion failures.
    pub fn each_inserted(
        &self,
        f: impl FnMut(&crate::particles::ParticleInit),
    ) -> Result<InsertionBounds> {
        crate::insert::each_inserted(&self.insert, &self.walls()?, f)
    }

    /// Builds the run of the particles `keep` selects out of the scene's whole insertion `all`
    /// ([`Scene::inserted`]), in their order, with the time step and the neighbour skin of the
    /// whole run (its lightest pair and its largest radius): one rank's part of a distributed
    /// start. With every particle kept it is [`Scene::build`].
    ///
    /// # Errors
    /// As [`Scene::build`].
    pub fn build_part(
        &self,
        all: &[crate::particles::ParticleInit],
        keep: impl Fn(&crate::particles::ParticleInit) -> bool,
    ) -> Result<Simulation> {
        let mut particles = crate::particles::Particles::default();
        for q in all.iter().filter(|q| keep(q)) {
            particles.push(q);
        }
        self.build_selected(particles, &InsertionBounds::of(all))
    }

    /// Builds the run of `particles` (a part of the scene's insertion, in its order) with the
    /// time step and the neighbour skin of the whole run, from the whole insertion's `bounds`
    /// ([`Scene::each_inserted`]): the part of a start that never holds the whole insertion.
    ///
    /// # Errors
    /// As [`Scene::build`].
    pub fn build_selected(
        &self,
        particles: crate::particles::Particles,
        bounds: &InsertionBounds,
    ) -> Result<Simulation> {
        let walls = self.walls()?;
        let (dt, tau) = self.run_time_step(bounds)?;
        let (law, coef) = self.coefficients();
        let skin = self.simulation.skin_fraction * 2.0 * bounds.max_radius;
        let mut sim = Simulation::new(
            particles,
            walls,
            law,
            coef,
            self.simulation.gravity,
            dt,
            skin,
            tau,
            self.guard,
        )?;
        sim.freeze_pending = self.frozen.clone();
        Ok(sim)
    }

    /// The time step of the run of an insertion with `bounds` (s) and its collision time tau
    /// (s): tau from the run's lightest pair and the wall contact of its lightest particle, the
    /// step from the scene ([`Scene::time_step`]), checked against the limit.
    ///
    /// # Errors
    /// No particles, an overdamped contact, a time step above [`MAX_DT_OVER_TAU`] of tau (the
    /// message gives the limit in seconds).
    pub fn run_time_step(&self, bounds: &InsertionBounds) -> Result<(f64, f64)> {
        if bounds.count == 0 {
            return Err(DemError::field(
                "insert",
                "no particles inserted",
                "at least one particle",
            ));
        }
        let (law, coef) = self.coefficients();
        let tau = run_collision_time(law, &coef, &bounds.lightest_pair())?;
        let dt = self.time_step(tau);
        if dt > MAX_DT_OVER_TAU * tau * (1.0 + 1e-12) {
            return Err(DemError::field(
                "simulation.dt",
                format!("{dt:.4e} s (= {:.3} tau)", dt / tau),
                format!(
                    "<= {:.4e} s: at most {MAX_DT_OVER_TAU} of the collision time tau = {tau:.4e} s",
                    MAX_DT_OVER_TAU * tau
                ),
            ));
        }
        Ok((dt, tau))
    }

    /// Output folder: `output.dir` or `target/runs/<name>`.
    pub fn output_dir(&self) -> PathBuf {
        self.output
            .dir
            .clone()
            .unwrap_or_else(|| PathBuf::from("target/runs").join(&self.name))
    }
}

/// Shortest collision time over the particle-particle pair of the two lightest particles and the
/// wall contact of the lightest particle, s.
pub fn run_collision_time(law: LawChoice, c: &ContactCoefficients, mass: &[f64]) -> Result<f64> {
    let mut sorted: Vec<f64> = mass.to_vec();
    sorted.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let m1 = *sorted.first().ok_or_else(|| {
        DemError::field("insert", "no particles inserted", "at least one particle")
    })?;
    let m2 = sorted.get(1).copied().unwrap_or(m1);
    let eta = |coef: &PairCoefficients, m: f64| match law {
        LawChoice::SpringDashpot => coef.normal_damping * (m * coef.kn).sqrt(),
        LawChoice::LiggghtsHooke => coef.normal_damping * m,
    };
    let m_pp = m1 * m2 / (m1 + m2);
    let tau_pp = collision_time(m_pp, c.pp.kn, eta(&c.pp, m_pp));
    let tau_pw = collision_time(m1, c.pw.kn, eta(&c.pw, m1));
    let tau = tau_pp.min(tau_pw);
    if !(tau.is_finite() && tau > 0.0) {
        return Err(DemError::field(
            "contact",
            "overdamped contact (no collision time)",
            "damping below critical: 2 sqrt(k_n m_eff)",
        ));
    }
    Ok(tau)
}

impl WallSpec {
    /// Expands one scene wall into wall surfaces; `k` is its index in `walls`.
    pub fn expand(&self, k: usize) -> Result<Vec<Wall>> {
        let field = format!("walls[{k}]");
        Ok(match self {
            WallSpec::Plane {
                name,
                point,
                normal,
            } => vec![Wall {
                name: name.clone().unwrap_or(format!("plane{k}")),
                shape: WallShape::Plane {
                    point: *point,
                    normal: unit(&format!("{field}.normal"), *normal)?,
                },
            }],
            WallSpec::Box { name, lo, hi, open } => {
                let base = name.clone().unwrap_or("box".into());
                let faces = ["xmin", "xmax", "ymin", "ymax", "zmin", "zmax"];
                for o in open {
                    if !faces.contains(&o.as_str()) {
                        return Err(DemError::field(
                            format!("{field}.open"),
                            o,
                            "xmin, xmax, ymin, ymax, zmin, zmax",
                        ));
                    }
                }
                if !(0..3).all(|a| lo[a] < hi[a]) {
                    return Err(DemError::field(
                        format!("{field}.hi"),
                        format!("{hi:?}"),
                        format!("every component > lo = {lo:?}"),
                    ));
                }
                let mut v = Vec::new();
                for (f, face) in faces.iter().enumerate() {
                    if open.iter().any(|o| o == face) {
                        continue;
                    }
                    let axis = f / 2;
                    let mut normal = [0.0; 3];
                    normal[axis] = if f % 2 == 0 { 1.0 } else { -1.0 };
                    let point = if f % 2 == 0 { *lo } else { *hi };
                    v.push(Wall {
                        name: format!("{base}.{face}"),
                        shape: WallShape::Plane { point, normal },
                    });
                }
                v
            }
            WallSpec::Cylinder {
                name,
                center,
                axis,
                radius,
            } => vec![Wall {
                name: name.clone().unwrap_or(format!("cylinder{k}")),
                shape: WallShape::Cylinder {
                    center: *center,
                    axis: unit(&format!("{field}.axis"), *axis)?,
                    radius: *radius,
                },
            }],
            WallSpec::JetBed {
                name,
                width,
                max_depth,
                center_x,
                floor_y,
            } => {
                positive(&format!("{field}.width"), *width)?;
                positive(&format!("{field}.max_depth"), *max_depth)?;
                let base = name.clone().unwrap_or("bed".into());
                vec![
                    Wall {
                        name: format!("{base}.ellipse"),
                        shape: WallShape::EllipseY(EllipseCylinderY {
                            cx: *center_x,
                            cz: 0.0,
                            a: 0.5 * width,
                            b: *max_depth,
                        }),
                    },
                    Wall {
                        name: format!("{base}.front"),
                        shape: WallShape::Plane {
                            point: [0.0; 3],
                            normal: [0.0, 0.0, 1.0],
                        },
                    },
                    Wall {
                        name: format!("{base}.floor"),
                        shape: WallShape::Plane {
                            point: [0.0, *floor_y, 0.0],
                            normal: [0.0, 1.0, 0.0],
                        },
                    },
                ]
            }
            WallSpec::ObstacleBox { name, lo, hi } => vec![Wall {
                name: name.clone().unwrap_or(format!("obstacle{k}")),
                shape: WallShape::BoxObstacle { lo: *lo, hi: *hi },
            }],
        })
    }
}

fn unit(field: &str, v: Vec3) -> Result<Vec3> {
    normalized(v)
        .ok_or_else(|| DemError::field(field, format!("{v:?}"), "a finite non-zero vector"))
}

/// Error unless `v` is finite and > 0.
pub fn positive(field: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(DemError::field(field, v, "> 0 (finite)"))
    }
}

/// Error unless `v` is finite and >= 0.
pub fn nonneg(field: &str, v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(DemError::field(field, v, ">= 0 (finite)"))
    }
}

/// Error unless lo < v <= hi (or lo <= v <= hi with `lo_inclusive`).
pub fn in_range(field: &str, v: f64, lo: f64, lo_inclusive: bool, hi: f64) -> Result<()> {
    let ok = v.is_finite() && (if lo_inclusive { v >= lo } else { v > lo }) && v <= hi;
    if ok {
        Ok(())
    } else {
        let l = if lo_inclusive { "[" } else { "(" };
        Err(DemError::field(field, v, format!("{l}{lo}, {hi}]")))
    }
}

/// Error unless every component of `hi` exceeds that of `lo` (the corners of a box); names
/// `{field}.hi`.
pub fn ordered_corners(field: &str, lo: Vec3, hi: Vec3) -> Result<()> {
    if (0..3).all(|k| lo[k] < hi[k]) {
        Ok(())
    } else {
        Err(DemError::field(
            format!("{field}.hi"),
            format!("{hi:?}"),
            format!("every component > lo = {lo:?}"),
        ))
    }
}

/// Error unless every component is finite.
pub fn finite_vec(field: &str, v: Vec3) -> Result<()> {
    if is_finite(v) {
        Ok(())
    } else {
        Err(DemError::field(
            field,
            format!("{v:?}"),
            "finite components",
        ))
    }
}
