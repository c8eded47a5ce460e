//! The scene file (TOML), read once for the whole program: the DEM sections through the DEM's
//! own types (`dem::scene`), and the typed `[fluid]` and `[coupling]` sections, every value
//! checked with an error naming the key, the value and the allowed range; defaults and derived
//! values (jet layout, tap elevation, checkpoint cadence) are resolved here and nowhere else.

//!
//! The DEM knows no gas: `dem::Scene` holds only the DEM sections, and this crate depends on
//! `dem`, not the other way round.

pub mod base;
pub mod choices;
pub mod coupling_section;
pub mod derived;
pub mod error;
pub mod extension;
pub mod fidelity;
pub mod fluid;
mod fluid_check;
pub mod resolved;
pub mod start;

pub use choices::*;
pub use coupling_section::{CouplingSection, FrontRecordSection};
pub use derived::{layout_jets, JetLayout};
pub use error::{Result, SceneError};
pub use fidelity::{Fidelity, FidelitySection};
pub use fluid::FluidCase;
pub use start::StartSection;

use dem::frozen::FrozenSpec;
use dem::guard::GuardSettings;
use dem::insert::InsertSpec;
use dem::scene::{ContactSection, OutputSection, SimulationSection, WallSpec};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The file as written: every section optional here, completeness checked in [`Scene::from_str`].
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    base: Option<toml::Value>,
    name: Option<String>,
    simulation: Option<SimulationSection>,
    contact: Option<ContactSection>,
    walls: Option<Vec<WallSpec>>,
    insert: Option<Vec<InsertSpec>>,
    output: Option<OutputSection>,
    guard: Option<GuardSettings>,
    frozen: Option<Vec<FrozenSpec>>,
    fluid: Option<FluidCase>,
    coupling: Option<CouplingSection>,
    fidelity: Option<FidelitySection>,
    start: Option<StartSection>,
}

/// A whole scene: the DEM part (particles, contacts, walls), the gas, the coupling; a scene has
/// the DEM part, the gas, or both (then with `[coupling]`).
#[derive(Clone, Debug)]
pub struct Scene {
    /// The scene's name (`name`; required with the DEM sections).
    pub name: Option<String>,
    /// The DEM sections (`[simulation]`, `[contact]`, `[[walls]]`, `[[insert]]`, `[output]`,
    /// `[guard]`), validated by the DEM.
    pub dem: Option<dem::Scene>,
    /// `[fluid]`.
    pub fluid: Option<FluidCase>,
    /// `[coupling]`.
    pub coupling: Option<CouplingSection>,
    /// `[fidelity]` resolved: the real beads and the parcels that stand for them (`dem` holds
    /// the parcels already).
    pub fidelity: Option<Fidelity>,
    /// `[start]`: the start-up stage whose final beads a coupled run starts from ([`start`]).
    pub start: Option<StartSection>,
}

impl Scene {
    /// Reads and validates a scene file with its bases merged in ([`base`]); relative paths
    /// inside it are taken from its folder.
    ///
    /// # Errors
    /// As [`Scene::from_str`] and [`base::merged_text`].
    pub fn from_file(path: &Path) -> Result<Scene> {
        Ok(Scene::from_file_with_text(path)?.0)
    }

    /// As [`Scene::from_file`], with the merged text it read (what a checkpoint records and a
    /// resumed run compares), so a caller that needs both reads the files once.
    ///
    /// # Errors
    /// As [`Scene::from_file`].
    pub fn from_file_with_text(path: &Path) -> Result<(Scene, String)> {
        let text = base::merged_text(path)?;
        let origin = path.display().to_string();
        let mut s = Scene::from_str(&text, &origin)?;
        let folder = path.parent().unwrap_or(Path::new("."));
        if let Some(d) = &mut s.dem {
            d.resolve_paths(folder);
        }
        if let Some(st) = &mut s.start {
            let own: toml::Table =
                text.parse()
                    .map_err(|e: toml::de::Error| SceneError::Parse {
                        path: origin.clone(),
                        message: e.to_string(),
                    })?;
            start::resolve_and_check(st, folder, &own)?;
        }
        Ok((s, text))
    }

    /// Parses and validates scene text; `origin` names it in messages.
    ///
    /// # Errors
    /// [`SceneError::Parse`] for syntax, unknown keys and wrong types (naming the key and
    /// line), [`SceneError::Field`] for missing sections and values out of range.
    #[allow(clippy::should_implement_trait)]
    pub fn from_str(text: &str, origin: &str) -> Result<Scene> {
        let f: SceneFile = toml::from_str(text).map_err(|e| SceneError::Parse {
            path: origin.to_string(),
            message: e.to_string(),
        })?;
        if f.base.is_some() {
            return Err(SceneError::Parse {
                path: origin.to_string(),
                message: format!(
                    "`{}` names files to merge: only a scene read from a file has bases \
                     (Scene::from_file, or base::merged_text first)",
                    base::BASE_KEY
                ),
            });
        }
        let has_dem = f.simulation.is_some() || f.contact.is_some() || f.insert.is_some();
        let mut dem = if has_dem {
            let need = |k: &str| error::field(k, "absent", "required with the DEM sections");
            let d = dem::Scene {
                name: f.name.clone().ok_or_else(|| need("name"))?,
                simulation: f.simulation.ok_or_else(|| need("simulation"))?,
                contact: f.contact.ok_or_else(|| need("contact"))?,
                walls: f.walls.unwrap_or_default(),
                insert: f.insert.ok_or_else(|| need("insert"))?,
                output: f.output.unwrap_or_default(),
                guard: f.guard.unwrap_or_default(),
                frozen: f.frozen.unwrap_or_default(),
            };
            d.validate()?;
            Some(d)
        } else {
            for (k, present) in [
                ("walls", f.walls.is_some()),
                ("output", f.output.is_some()),
                ("guard", f.guard.is_some()),
                ("frozen", f.frozen.is_some()),
            ] {
                if present {
                    return Err(error::field(
                        k,
                        "a table",
                        "only with [simulation], [contact] and [[insert]]",
                    ));
                }
            }
            None
        };
        if dem.is_none() && f.fluid.is_none() {
            return Err(error::field(
                "simulation / fluid",
                "absent",
                "a DEM scene ([simulation], [contact], [[insert]]), a gas scene ([fluid]), or both",
            ));
        }
        if let Some(g) = &f.fluid {
            g.validate()?;
        }
        if let Some(c) = &f.coupling {
            if dem.is_none() || f.fluid.is_none() {
                return Err(error::field(
                    "coupling",
                    "a table",
                    "only in a scene with both the DEM sections and [fluid]",
                ));
            }
            c.validate()?;
        }
        let fidelity = match (&f.fidelity, dem.as_mut()) {
            (Some(fs), Some(d)) => {
                let r = fs.apply(d, f.fluid.as_ref(), f.coupling.as_ref())?;
                d.validate()?;
                Some(r)
            }
            (Some(_), None) => {
                return Err(error::field(
                    "fidelity",
                    "a table",
                    "only in a scene with the DEM sections",
                ))
            }
            (None, _) => None,
        };
        if let (Some(d), Some(g)) = (&dem, &f.fluid) {
            check_bed_agrees(d, g)?;
        }
        if f.start.is_some() && f.coupling.is_none() {
            return Err(error::field(
                "start",
                "a table",
                "only in a coupled scene (the DEM sections, [fluid] and [coupling])",
            ));
        }
        Ok(Scene {
            name: f.name,
            dem,
            fluid: f.fluid,
            coupling: f.coupling,
            fidelity,
            start: f.start,
        })
    }

    /// The DEM part.
    ///
    /// # Errors
    /// [`SceneError::Field`] if the scene has none (a gas-only scene).
    pub fn dem(&self) -> Result<&dem::Scene> {
        self.dem.as_ref().ok_or_else(|| {
            error::field(
                "simulation",
                "absent",
                "a scene with particles ([simulation], [contact], [[insert]])",
            )
        })
    }

    /// The gas part.
    ///
    /// # Errors
    /// [`SceneError::Field`] if the scene has no `[fluid]` (a DEM-only scene).
    pub fn fluid(&self) -> Result<&FluidCase> {
        self.fluid
            .as_ref()
            .ok_or_else(|| error::field("fluid", "absent", "a scene with gas ([fluid])"))
    }

    /// The coupling settings.
    ///
    /// # Errors
    /// [`SceneError::Field`] if the scene has no `[coupling]`.
    pub fn coupling(&self) -> Result<&CouplingSection> {
        self.coupling.as_ref().ok_or_else(|| {
            error::field(
                "coupling",
                "absent",
                "a coupled scene: [coupling] with the drag law",
            )
        })
    }

    /// Fluid steps between the checkpoints of a coupled run (both sides):
    /// `coupling.checkpoint_every`, or its default without `[coupling]` (a fluid side coupled to
    /// a peer other than our DEM side).
    pub fn coupled_checkpoint_every(&self) -> u64 {
        self.coupling
            .as_ref()
            .map_or(coupling_section::DEFAULT_COUPLED_CHECKPOINT_EVERY, |c| {
                c.checkpoint_every
            })
    }

    /// Real beads per DEM particle: alpha^3 of `[fidelity]`, 1 without it.
    pub fn beads_per_parcel(&self) -> f64 {
        self.fidelity.as_ref().map_or(1.0, |f| f.beads_per_parcel)
    }

    /// The coarse-graining factor alpha of `[fidelity]` (parcel over bead diameter), 1 without it.
    pub fn coarse_grain(&self) -> f64 {
        self.fidelity.as_ref().map_or(1.0, |f| f.coarse_grain)
    }

    /// The output folder of the DEM part (`output.dir` or `target/runs/<name>`), or
    /// `target/runs/<name or "scene">` for a gas-only scene.
    pub fn output_dir(&self) -> PathBuf {
        match &self.dem {
            Some(d) => d.output_dir(),
            None => PathBuf::from("target/runs").join(self.name.as_deref().unwrap_or("scene")),
        }
    }
}

/// Every scene file (`*.toml`) below `dir`, sorted; folders named `parts` hold scene
/// fragments meant as bases ([`base`]), not scenes, and are skipped.
///
/// # Errors
/// A folder that cannot be read.
pub fn files_under(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    fn walk(d: &Path, out: &mut Vec<PathBuf>) -> std::io::Result<()> {
        for e in std::fs::read_dir(d)? {
            let p = e?.path();
            if p.is_dir() {
                if p.file_name().is_some_and(|n| n == base::PARTS_DIR) {
                    continue;
                }
                walk(&p, out)?;
            } else if p.extension().is_some_and(|x| x == "toml") {
                out.push(p);
            }
        }
        Ok(())
    }
    let mut out = vec![];
    walk(dir, &mut out)?;
    out.sort();
    Ok(out)
}

/// The DEM's `jet_bed` wall and the gas's jet-bed geometry describe one bed: the same width
/// and depth (m), the ellipse centre in the middle of the gas domain, the distributor at the
/// grid's bottom.
fn check_bed_agrees(d: &dem::Scene, g: &FluidCase) -> Result<()> {
    if g.geometry.kind != GeometryKind::JetBed {
        return Ok(());
    }
    let same = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-3);
    for (k, w) in d.walls.iter().enumerate() {
        if let WallSpec::JetBed {
            width,
            max_depth,
            center_x,
            floor_y,
            ..
        } = w
        {
            for (key, dem_v, gas_v, gas_key) in [
                (
                    "width",
                    *width,
                    g.geometry.width.unwrap_or(f64::NAN),
                    "fluid.geometry.width",
                ),
                (
                    "max_depth",
                    *max_depth,
                    g.geometry.max_depth.unwrap_or(f64::NAN),
                    "fluid.geometry.max_depth",
                ),
                (
                    "center_x",
                    *center_x,
                    g.bed_centre_x(),
                    "the middle of the fluid domain",
                ),
                (
                    "floor_y",
                    *floor_y,
                    g.grid.origin[1],
                    "fluid.grid.origin[1]",
                ),
            ] {
                if !same(dem_v, gas_v) {
                    return Err(error::field(
                        format!("walls[{k}].{key} (m)"),
                        dem_v,
                        format!("{gas_v} ({gas_key}): the DEM and the gas describe one bed"),
                    ));
                }
            }
        }
    }
    Ok(())
}

impl FluidCase {
    /// The `[fluid]` table of a scene file.
    ///
    /// # Errors
    /// As [`Scene::from_file`], and a scene without `[fluid]`.
    pub fn from_file(path: &Path) -> Result<FluidCase> {
        Scene::from_file(path)?
            .fluid
            .ok_or_else(|| SceneError::Parse {
                path: path.display().to_string(),
                message: "no [fluid] table".into(),
            })
    }

    /// The `[fluid]` table of scene text.
    ///
    /// # Errors
    /// As [`Scene::from_str`], and a scene without `[fluid]`.
    #[allow(clippy::should_implement_trait)]
    pub fn from_str(text: &str) -> Result<FluidCase> {
        Scene::from_str(text, "<text>")?
            .fluid
            .ok_or_else(|| SceneError::Parse {
                path: "<text>".into(),
                message: "no [fluid] table".into(),
            })
    }
}
