//! `[start]`: a coupled run that begins from the beads of another run, its start-up stage.
//!
//! `stage = "startup.toml"` names a coupled scene (relative to the folder of the scene file
//! that was opened) that is run first, once: the launcher keeps its run and reuses it for every
//! scene that names the same stage text. This scene's run then starts at t = 0 from the stage's
//! final beads (positions, velocities, spins, contacts and their tangential histories), with
//! its own gas from rest. The paper's start-up is such a stage: the hcp lattice fluidized at
//! 0.70 m/s for 1 s and left to settle with the gas off for 1 s, shared by the calibration and
//! the study runs.
//!
//! The stage must hold the same beads in the same walls: its `[contact]`, `[[walls]]`,
//! `[[insert]]`, `[fidelity]` and its DEM step and gravity (`simulation.dt_over_tau`,
//! `simulation.gravity`) must equal this scene's, or the scene is refused, naming the part
//! that differs. A stage does not start from another stage.

use crate::error::{field, Result};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// `[start]` as written.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct StartSection {
    /// The start-up stage: a coupled scene file, relative to the folder of the scene that was
    /// opened (absolute once [`crate::Scene::from_file`] has read it).
    pub stage: PathBuf,
}

/// The tables a stage must share with the scene it starts.
const SAME_TABLES: [&str; 4] = ["contact", "walls", "insert", "fidelity"];
/// The `[simulation]` keys a stage must share with the scene it starts.
const SAME_SIMULATION_KEYS: [&str; 2] = ["dt_over_tau", "gravity"];

/// Resolves `start.stage` against `folder` and checks the stage: a coupled scene with a name,
/// without a `[start]` of its own, whose beads and walls are those of `own` (this scene's
/// merged table).
///
/// # Errors
/// [`crate::SceneError::Field`] naming `start.stage` and what is wrong; the stage file's own
/// errors.
pub fn resolve_and_check(start: &mut StartSection, folder: &Path, own: &Table) -> Result<()> {
    if start.stage.is_relative() {
        start.stage = folder.join(&start.stage);
    }
    let shown = start.stage.display().to_string();
    if !start.stage.is_file() {
        return Err(field(
            "start.stage",
            &shown,
            "an existing coupled scene file (relative to this scene's folder)",
        ));
    }
    let stage = crate::Scene::from_file(&start.stage)?;
    if stage.start.is_some() {
        return Err(field(
            "start.stage",
            &shown,
            "a scene without a [start] of its own (a stage starts from its own [[insert]])",
        ));
    }
    if stage.name.is_none() || stage.dem.is_none() || stage.coupling.is_none() {
        return Err(field(
            "start.stage",
            &shown,
            "a coupled scene with a `name`, the DEM sections, [fluid] and [coupling]",
        ));
    }
    let (theirs, _) = crate::base::merged_table(&start.stage)?;
    if let Some(part) = first_difference(own, &theirs) {
        return Err(field(
            "start.stage",
            &shown,
            format!(
                "a stage with this scene's beads and walls: its `{part}` differs from this scene's"
            ),
        ));
    }
    Ok(())
}

/// The first part of the bed (a table of [`SAME_TABLES`] or `simulation.KEY`) that differs
/// between two merged scenes.
fn first_difference(a: &Table, b: &Table) -> Option<String> {
    for t in SAME_TABLES {
        if a.get(t) != b.get(t) {
            return Some(t.to_string());
        }
    }
    let sim = |s: &Table, k: &str| -> Option<Value> {
        s.get("simulation")
            .and_then(Value::as_table)
            .and_then(|t| t.get(k))
            .cloned()
    };
    SAME_SIMULATION_KEYS
        .into_iter()
        .find(|k| sim(a, k) != sim(b, k))
        .map(|k| format!("simulation.{k}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> Table {
        text.parse().unwrap()
    }

    #[test]
    fn differences_are_named_by_their_part() {
        let a = table(
            "[contact]\nspring_constant = 1.0\n[simulation]\ndt_over_tau = 0.05\nduration = 1.0\n",
        );
        let same_bed = table(
            "[contact]\nspring_constant = 1.0\n[simulation]\ndt_over_tau = 0.05\nduration = 2.0\n",
        );
        assert_eq!(first_difference(&a, &same_bed), None);
        let softer = table("[contact]\nspring_constant = 2.0\n[simulation]\ndt_over_tau = 0.05\n");
        assert_eq!(first_difference(&a, &softer).as_deref(), Some("contact"));
        let other_dt = table("[contact]\nspring_constant = 1.0\n[simulation]\ndt_over_tau = 0.1\n");
        assert_eq!(
            first_difference(&a, &other_dt).as_deref(),
            Some("simulation.dt_over_tau")
        );
        let fidelity = table("[contact]\nspring_constant = 1.0\n[simulation]\ndt_over_tau = 0.05\n[fidelity]\ncoarse_grain = 2.0\n");
        assert_eq!(first_difference(&a, &fidelity).as_deref(), Some("fidelity"));
    }
}
