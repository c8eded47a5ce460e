//! The start-up stage of a scene with `[start] stage` (`scene::start`): run once, kept and
//! reused. Its run is named by the stage scene's name and a digest of its merged text and of
//! the fluid side (`NAME_xxxxxxxx` under target/runs/), so every scene naming the same stage
//! shares one run, and a changed stage is a new run, never an old one reused.

use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};

use super::CoupleArgs;

/// The run name of stage `stage` (its scene name and the first 8 hex digits of the SHA-1 of
/// its merged text and fluid-side choice).
fn stage_run_name(a: &CoupleArgs, stage: &Path) -> Result<String> {
    let (whole, text) = scene::Scene::from_file_with_text(stage)
        .with_context(|| format!("reading the stage {}", stage.display()))?;
    let name = whole
        .name
        .with_context(|| format!("the stage {} has no `name`", stage.display()))?;
    let key = format!(
        "{text}\n# fluid={} np={}\n",
        a.launch.fluid,
        a.fluid_procs()
    );
    let digest = sha1_smol::Sha1::from(key.as_bytes()).digest().to_string();
    let run = format!("{name}_{}", &digest[..8]);
    if !coupling::transport::is_valid_run_name(&run) {
        bail!(
            "the stage's run name {run} is not allowed (1-64 letters, digits, '_' or '-'): shorten the name of {}",
            stage.display()
        );
    }
    Ok(run)
}

/// Makes sure stage `stage` has run to its end (runs or resumes it, or reuses its finished
/// run) and returns its final DEM checkpoint.
///
/// # Errors
/// An unreadable stage, a failed stage run (the launcher's message, naming the stage).
pub fn ensure(a: &CoupleArgs, stage: &Path) -> Result<PathBuf> {
    let name = stage_run_name(a, stage)?;
    let dir = PathBuf::from("target/runs").join(&name);
    let checkpoint = dir.join("dem/checkpoint.bin");
    let finished = dir.join("summary.txt").is_file() && checkpoint.is_file();
    // a finished run of an older build whose checkpoint this build cannot read is run again
    let stale = match finished {
        true => dem::checkpoint::load(&checkpoint).err(),
        false => None,
    };
    if finished && stale.is_none() {
        println!(
            "== start-up stage {}: finished run reused ({})",
            stage.display(),
            dir.display()
        );
        return Ok(checkpoint);
    }
    if let Some(e) = &stale {
        println!(
            "== start-up stage {}: its finished run {} cannot be read by this build ({e}); running it again",
            stage.display(),
            dir.display()
        );
    }
    println!(
        "== start-up stage {}: running it first, as run {name}",
        stage.display()
    );
    let args = CoupleArgs {
        scene: stage.to_path_buf(),
        launch: super::Launch {
            fluid: a.launch.fluid,
            threads: a.launch.threads,
            // on one process; a run on ranks reads its final state whole and cuts it
            ranks: 1,
            grid: None,
            // on this host (one DEM process: not started by mpirun)
            hostfile: None,
        },
        np: Some(a.fluid_procs()),
        fluid_grid: None,
        steps: None,
        force: stale.is_some(),
        stall_timeout: a.stall_timeout,
        // a chunk's wall limit covers the stage too (the scene's run gets what is left)
        wall_hours: a.wall_hours,
    };
    super::run_named(&args, Some(name.clone()))
        .with_context(|| format!("the start-up stage {} (run {name})", stage.display()))?;
    Ok(checkpoint)
}
