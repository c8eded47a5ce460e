//! The calibration's runs: one run scene per parameter value (the calibration scene with its
//! bases merged, renamed, its drag law replaced), run through the launcher's library entry. A
//! finished run of the same scene text is reused; an interrupted one is resumed by the
//! launcher; one whose scene text changed since is started over.

use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};

use super::CalibrateArgs;
use crate::couple::{self, CoupleArgs, Launch};

/// The calibration scene as read once: merged TOML, name and gas.
pub struct BaseScene {
    /// The merged scene (bases in, `base` removed).
    pub table: toml::Table,
    /// Its name.
    pub name: String,
    /// Its gas.
    pub fluid: scene::FluidCase,
}

impl BaseScene {
    /// Reads and checks the calibration scene: a coupled scene with a name.
    ///
    /// # Errors
    /// The scene's own errors; a scene without a name, DEM part, `[fluid]` or `[coupling]`.
    pub fn read(path: &Path) -> Result<BaseScene> {
        let whole = scene::Scene::from_file(path)
            .with_context(|| format!("reading the scene {}", path.display()))?;
        whole.dem()?;
        whole.coupling()?;
        let fluid = whole.fluid()?.clone();
        let name = whole
            .name
            .clone()
            .with_context(|| format!("{} has no `name`", path.display()))?;
        let (mut table, _) = scene::base::merged_table(path)?;
        // the run scenes live elsewhere (the calibration's folder): name the stage absolutely
        if let Some(st) = &whole.start {
            let stage = std::fs::canonicalize(&st.stage)
                .with_context(|| format!("the start-up stage {}", st.stage.display()))?;
            let mut start = toml::Table::new();
            start.insert(
                "stage".into(),
                toml::Value::String(stage.display().to_string()),
            );
            table.insert("start".into(), toml::Value::Table(start));
        }
        Ok(BaseScene { table, name, fluid })
    }
}

/// A value's run: its folder and its scene file.
pub struct Run {
    /// target/runs/NAME.
    pub dir: PathBuf,
    /// The run scene.
    pub scene: PathBuf,
}

/// The run name of value `p`: NAME_LAW_VALUE with the value's `.` written `p`.
fn run_name(base: &str, law: scene::TunedLaw, p: f64) -> Result<String> {
    let v = format!("{p}").replace('.', "p");
    let name = format!("{base}_{}_{v}", law.name());
    if !coupling::transport::is_valid_run_name(&name) {
        bail!("the run name {name} of {} = {p} is not allowed (1-64 letters, digits, '_' or '-'): shorten the scene's name", law.name());
    }
    Ok(name)
}

/// The run scene's text: the merged scene renamed, with the drag law at `p`.
fn run_scene_text(base: &BaseScene, law: scene::TunedLaw, p: f64, name: &str) -> Result<String> {
    let mut t = base.table.clone();
    t.insert("name".into(), toml::Value::String(name.into()));
    let drag: toml::Table = format!("drag = {}", super::drag_inline(law, p)).parse()?;
    let coupling = t
        .get_mut("coupling")
        .and_then(toml::Value::as_table_mut)
        .context("the scene has no [coupling] table")?;
    coupling.extend(drag);
    Ok(format!(
        "# written by `jetbed calibrate --law {}`: the calibration scene with the drag law at {p}\n{}",
        law.name(),
        toml::to_string(&t)?
    ))
}

/// Makes sure the run of value `p` is finished: reuses a finished run of the same scene text,
/// otherwise runs (or resumes) it.
///
/// # Errors
/// An unwritable scene, a failed run (the launcher's message).
pub fn ensure_run(
    base: &BaseScene,
    a: &CalibrateArgs,
    cal_dir: &Path,
    p: f64,
    wall_hours: Option<f64>,
) -> Result<Run> {
    let name = run_name(&base.name, a.law, p)?;
    let text = run_scene_text(base, a.law, p, &name)?;
    let scene_path = cal_dir.join("scenes").join(format!("{name}.toml"));
    ensure_scene_run(&name, &text, &scene_path, &a.launch, wall_hours)
        .with_context(|| format!("the calibration run {name}"))
}

/// Makes sure the run NAME of the scene `text` (written to `scene_path`) is finished in
/// target/runs/NAME: a finished run of the same scene text is reused (nothing runs), an
/// interrupted one is resumed by the launcher, one whose scene now ends later is extended from
/// its end, one whose scene text changed otherwise is started over.
///
/// # Errors
/// An unwritable scene, a failed run (the launcher's message).
pub fn ensure_scene_run(
    name: &str,
    text: &str,
    scene_path: &Path,
    launch: &Launch,
    wall_hours: Option<f64>,
) -> Result<Run> {
    use scene::extension::Change;
    let dir = PathBuf::from("target/runs").join(name);
    // the scene files hold merged text: the comparison the launcher makes with the run folder
    let change = match std::fs::read_to_string(scene_path) {
        Ok(old) => scene::extension::compare(&old, text)?,
        Err(_) => Change::Other,
    };
    let run = Run {
        dir: dir.clone(),
        scene: scene_path.to_path_buf(),
    };
    if change == Change::Same && dir.join("summary.txt").is_file() {
        println!("== {name}: finished run reused ({})", dir.display());
        return Ok(run);
    }
    // a later end extends the run (the launcher continues it from its last checkpoint)
    let force = change == Change::Other && dir.exists();
    if force {
        println!(
            "== {name}: the run scene changed since {} was started: starting over",
            dir.display()
        );
    }
    crate::report::files::write_one(scene_path, text)?;
    let args = CoupleArgs {
        scene: scene_path.to_path_buf(),
        launch: launch.clone(),
        // the default: one OpenFOAM processor per DEM rank (one on one process)
        np: None,
        fluid_grid: None,
        steps: None,
        force,
        wall_hours,
        stall_timeout: None,
    };
    couple::run(&args)?;
    Ok(run)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_names_carry_the_value_and_refuse_long_names() {
        assert_eq!(
            run_name("cal", scene::TunedLaw::WenYu, 1.1).unwrap(),
            "cal_wen_yu_1p1"
        );
        let long = "x".repeat(60);
        let e = run_name(&long, scene::TunedLaw::SyamlalObrien, 0.45).unwrap_err();
        assert!(e.to_string().contains("shorten"), "{e}");
    }
}
