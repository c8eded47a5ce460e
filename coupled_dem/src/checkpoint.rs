//! The DEM side's checkpoints in a coupled run: the latest state (`checkpoint.bin`), the step
//! checkpoints `checkpoints/step_K.{bin,txt}` kept by the policy every side follows
//! ([`coupling::checkpoints`]), and the checks a resumed run makes on them.

use anyhow::{bail, Context, Result};
use dem::{Scene, Simulation};
use std::path::Path;

/// Where a resumed coupled run starts: the fluid step K both sides restart from and the time
/// t_K (s) at its start, as recorded next to the DEM checkpoint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResumePoint {
    /// Fluid steps completed before the checkpoint (the first step of the resumed run is K).
    pub fluid_step: u64,
    /// Fluid time at the checkpoint, s (t + dt_f of step K - 1).
    pub t: f64,
}

/// Reads the metadata file of DEM checkpoint `cp` (`cp` with extension `txt`: lines
/// `fluid_step K` and `t T`).
///
/// # Errors
/// A missing or malformed file, named.
pub fn read_resume_point(cp: &Path) -> Result<ResumePoint> {
    let meta = cp.with_extension("txt");
    let text = std::fs::read_to_string(&meta).with_context(|| {
        format!(
            "reading {} (the fluid step and time of checkpoint {})",
            meta.display(),
            cp.display()
        )
    })?;
    let (mut k, mut t) = (None, None);
    for line in text.lines() {
        let mut w = line.split_whitespace();
        match (w.next(), w.next()) {
            (Some("fluid_step"), Some(v)) => k = v.parse::<u64>().ok(),
            (Some("t"), Some(v)) => t = v.parse::<f64>().ok(),
            _ => {}
        }
    }
    match (k, t) {
        (Some(fluid_step), Some(t)) if t.is_finite() => Ok(ResumePoint { fluid_step, t }),
        _ => bail!(
            "{}: expected lines `fluid_step K` and `t T`, got {text:?}",
            meta.display()
        ),
    }
}

/// A resumed run's checkpoint `cp_path`, which records the scene text `cp_text`, must come
/// from this scene (`scene_text`, built as `scene`, read from `scene_path`): same name, and the
/// same text or that text ending later.
///
/// # Errors
/// Another scene, another text, or no scene recorded; each names the checkpoint.
pub fn check_checkpoint_scene(
    cp_path: &Path,
    cp_text: &str,
    scene_text: &str,
    scene: &Scene,
    scene_path: &Path,
) -> Result<()> {
    if cp_text.is_empty() {
        bail!(
            "checkpoint {} records no scene (written by an older build): cannot check it belongs to {}; start over with --force",
            cp_path.display(),
            scene_path.display()
        );
    }
    let theirs = scene::Scene::from_str(cp_text, &cp_path.display().to_string())
        .ok()
        .and_then(|s| s.name)
        .unwrap_or_else(|| "<unreadable>".into());
    if theirs != scene.name {
        bail!(
            "checkpoint {} is of scene `{theirs}`, not of `{}` ({})",
            cp_path.display(),
            scene.name,
            scene_path.display()
        );
    }
    // a scene whose only change is a later end continues its run (scene::extension)
    let extended = matches!(
        scene::extension::compare(cp_text, scene_text),
        Ok(scene::extension::Change::LaterEnd(..))
    );
    if cp_text != scene_text && !extended {
        bail!(
            "checkpoint {} was written with a different text of scene `{}` than {} has now: a resumed run must use the scene it started with, or that scene ending later (`fluid.end_time`, `simulation.duration`); use --force to start over",
            cp_path.display(),
            scene.name,
            scene_path.display()
        );
    }
    Ok(())
}

/// Where and how the DEM side writes its checkpoints.
pub struct CheckpointCtx<'a> {
    /// The DEM side's output folder.
    pub out: &'a Path,
    /// The scene text the checkpoints record (bases merged in).
    pub scene_text: &'a str,
    /// Fluid steps between step checkpoints.
    pub every: u64,
}

impl CheckpointCtx<'_> {
    /// Writes `checkpoint.bin` (+ `checkpoint_fluid_step.txt`, `checkpoint.txt`): the latest
    /// state; and, when `resumable` (a state at a fluid-step boundary), also
    /// `checkpoints/step_K.bin` + `.txt`, keeping the two latest multiples of `every` and the
    /// newest one, so that a step both sides have survives a kill between their writes. A
    /// resumable state is serialised once, into the step file, and `checkpoint.bin` is linked
    /// to it.
    pub fn save(&self, sim: &Simulation, fluid_step: u64, t: f64, resumable: bool) -> Result<()> {
        self.write(sim, fluid_step, t, resumable).with_context(|| {
            format!(
                "the DEM checkpoint of fluid step {fluid_step} was not written (disk full?); the earlier checkpoints in {} are unchanged",
                self.out.display()
            )
        })
    }

    fn write(&self, sim: &Simulation, fluid_step: u64, t: f64, resumable: bool) -> Result<()> {
        let cp = dem::checkpoint::CheckpointRef {
            format_version: dem::checkpoint::FORMAT_VERSION,
            scene_text: self.scene_text,
            csv_len: 0,
            next_vtk: 0,
            sim,
        };
        let meta = format!("fluid_step {fluid_step}\nt {t:?}\n");
        let latest = self.out.join("checkpoint.bin");
        let step_file = if resumable && fluid_step > 0 {
            let dir = self.out.join("checkpoints");
            std::fs::create_dir_all(&dir)?;
            let bin = dir.join(format!(
                "{}.bin",
                coupling::checkpoints::step_stem(fluid_step)
            ));
            // The state is serialised once; the latest checkpoint is a second name of it.
            dem::checkpoint::save(&bin, &cp)?;
            link_atomic(&bin, &latest)?;
            Some((dir, bin))
        } else {
            dem::checkpoint::save(&latest, &cp)?;
            None
        };
        write_atomic(&latest.with_extension("txt"), &meta)?;
        write_atomic(
            &self.out.join("checkpoint_fluid_step.txt"),
            &format!("{fluid_step}\n"),
        )?;
        if let Some((dir, bin)) = step_file {
            // The metadata last: the launch script counts a step only when its .txt exists.
            write_atomic(&bin.with_extension("txt"), &meta)?;
            // the policy every side follows; the .txt marks a complete step checkpoint. A run
            // moved here from ranks prunes the ranks' step files (step_K.rank_R.bin) with it.
            rank_set::set::prune_steps(&dir, self.every, fluid_step, 0)?;
        }
        Ok(())
    }
}

/// Makes `to` a second name of the file `from` (a hard link; a copy where the file system has
/// none) through `to` with extension `.link` and a rename, so that `to` is always either the
/// old file or the new one. Both files are written once by [`dem::checkpoint::save`] (a new
/// file renamed into place), so a later save under either name never changes the other.
fn link_atomic(from: &Path, to: &Path) -> Result<()> {
    let tmp = to.with_extension("link");
    let _ = std::fs::remove_file(&tmp);
    let linked = std::fs::hard_link(from, &tmp)
        .or_else(|_| std::fs::copy(from, &tmp).map(|_| ()))
        .with_context(|| format!("linking {} to {}", from.display(), tmp.display()))
        .and_then(|()| {
            std::fs::rename(&tmp, to).with_context(|| format!("renaming to {}", to.display()))
        });
    if linked.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    linked
}

/// Writes `text` to `path` through `path` with extension `.part` and a rename, so that a
/// reader never sees a half-written file.
fn write_atomic(path: &Path, text: &str) -> Result<()> {
    let tmp = path.with_extension("part");
    let written = std::fs::write(&tmp, text)
        .with_context(|| format!("writing {}", tmp.display()))
        .and_then(|()| {
            std::fs::rename(&tmp, path).with_context(|| format!("renaming to {}", path.display()))
        });
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written?;
    Ok(())
}
