//! Driving a whole run: VTK snapshots, CSV time series, periodic checkpoints, a stop flag
//! (checkpoint and clean exit) and resume. What the user sees (a progress bar) and how a stop is
//! asked for (Ctrl-C) belong to the caller: it passes a [`Progress`] and a stop flag in
//! [`RunOptions`].

use crate::checkpoint::{self, CheckpointRef, FORMAT_VERSION};
use crate::output::{csv_header, csv_row, write_vtk};
use crate::scene::Scene;
use crate::sim::Simulation;
use crate::{DemError, Result};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// How a run ended.
#[derive(Debug)]
pub enum RunEnd {
    /// Reached the scene's duration.
    Finished,
    /// Stopped by the stop flag (or `max_steps`); a checkpoint was written.
    Interrupted,
}

/// Where a run reports how far it is; the caller decides how to show it.
pub trait Progress: Send + Sync {
    /// Called at the start and every 50 steps: the step reached, the run's total steps and the
    /// simulated time (s).
    fn update(&self, step: u64, total: u64, time: f64);
    /// Called once when the run stops: `cleanly` is false when it failed.
    fn finish(&self, cleanly: bool);
}

/// Options of [`run`].
#[derive(Clone, Default)]
pub struct RunOptions {
    /// Receives the run's progress (none: nothing is reported).
    pub progress: Option<Arc<dyn Progress>>,
    /// When raised (by the caller's Ctrl-C handler, say), the run writes a checkpoint and
    /// returns [`RunEnd::Interrupted`] before its next step.
    pub stop: Option<Arc<AtomicBool>>,
    /// Stop after this many steps in this call (for tests of resume); `None` = run to the end.
    pub max_steps: Option<u64>,
    /// Output folder override.
    pub output_dir: Option<PathBuf>,
}

/// Summary of a run.
#[derive(Debug)]
pub struct RunSummary {
    /// How it ended.
    pub end: RunEnd,
    /// The output folder.
    pub output_dir: PathBuf,
    /// The last checkpoint written.
    pub checkpoint: PathBuf,
    /// Steps taken in this call.
    pub steps: u64,
    /// Wall time of this call, s.
    pub wall_s: f64,
    /// Final state.
    pub sim: Simulation,
}

struct Schedule {
    total: u64,
    vtk_every: u64,
    csv_every: u64,
    checkpoint_every: u64,
}

/// Steps between the VTK snapshots of a run of `scene` at step `dt` (s): the scene's
/// `output.vtk_interval` (default a tenth of the duration), `None` for an interval of 0 (no
/// snapshots).
pub fn snapshot_every(scene: &Scene, dt: f64) -> Option<u64> {
    Some(schedule(scene, dt).vtk_every).filter(|&e| e != u64::MAX)
}

fn schedule(scene: &Scene, dt: f64) -> Schedule {
    let d = scene.simulation.duration;
    let steps = |t: f64| ((t / dt).round() as u64).max(1);
    let o = &scene.output;
    let every = |v: Option<f64>, default: f64| match v {
        Some(0.0) => u64::MAX,
        Some(x) => steps(x),
        None => steps(default),
    };
    Schedule {
        total: ((d / dt) - 1e-9).ceil().max(1.0) as u64,
        vtk_every: every(o.vtk_interval, d / 10.0),
        csv_every: every(o.csv_interval, d / 200.0),
        checkpoint_every: every(o.checkpoint_interval, d / 4.0),
    }
}

/// Runs a scene from its start, or from `resume` (a checkpoint path).
///
/// # Errors
/// Scene errors, I/O errors, and [`DemError::Unstable`]; in the last case the failing state is
/// written as `unstable_<step>.vtk` and the message says where the last good checkpoint is.
pub fn run(
    scene_path: Option<&Path>,
    resume: Option<&Path>,
    opts: &RunOptions,
) -> Result<RunSummary> {
    run_from(scene_path, None, resume, opts)
}

/// Runs `scene`, already read and resolved by the caller (the `scene` crate's parcels of a
/// `[fidelity]` scene), from its start; `text` is the DEM-only scene text recorded in the
/// checkpoints (it must read back as `scene`, so a resumed run sees the same particles).
///
/// # Errors
/// As [`run`].
pub fn run_scene(scene: &Scene, text: &str, opts: &RunOptions) -> Result<RunSummary> {
    run_from(None, Some((scene.clone(), text.to_string())), None, opts)
}

fn run_from(
    scene_path: Option<&Path>,
    given: Option<(Scene, String)>,
    resume: Option<&Path>,
    opts: &RunOptions,
) -> Result<RunSummary> {
    let (scene, scene_text, mut sim, csv_len, mut next_vtk) = match resume {
        Some(cp_path) => {
            let cp = checkpoint::load(cp_path)?;
            let scene = Scene::from_str(
                &cp.scene_text,
                &format!("{} (scene inside)", cp_path.display()),
            )?;
            (scene, cp.scene_text, cp.sim, Some(cp.csv_len), cp.next_vtk)
        }
        None if given.is_some() => {
            let (scene, text) = given.unwrap();
            let sim = scene.build()?;
            (scene, text, sim, None, 0)
        }
        None => {
            let path = scene_path
                .ok_or_else(|| DemError::field("scene", "none", "a scene file or --resume"))?;
            let text = std::fs::read_to_string(path)
                .map_err(|e| DemError::io(format!("reading scene {}", path.display()), e))?;
            let scene = Scene::from_file(path)?;
            let sim = scene.build()?;
            (scene, text, sim, None, 0)
        }
    };
    let dir = opts
        .output_dir
        .clone()
        .unwrap_or_else(|| scene.output_dir());
    std::fs::create_dir_all(&dir)
        .map_err(|e| DemError::io(format!("creating {}", dir.display()), e))?;
    let csv_path = dir.join("timeseries.csv");
    let cp_path = dir.join("checkpoint.bin");
    let mut csv = open_csv(&csv_path, csv_len, &sim)?;
    let sch = schedule(&scene, sim.dt);
    let stopped = || opts.stop.as_ref().is_some_and(|f| f.load(Ordering::SeqCst));
    let bar = opts.progress.as_deref();
    if let Some(b) = bar {
        b.update(sim.step, sch.total, sim.time);
    }
    let t0 = std::time::Instant::now();
    let start_step = sim.step;
    let io_err = |e: std::io::Error| DemError::io(format!("writing {}", csv_path.display()), e);
    if sim.step == 0 {
        writeln!(csv, "{}", csv_row(&sim)).map_err(io_err)?;
        if sch.vtk_every != u64::MAX {
            write_vtk(&dir.join(format!("particles_{next_vtk:06}.vtk")), &sim)?;
            next_vtk += 1;
        }
    }
    let write_cp = |sim: &Simulation,
                    csv: &mut std::io::BufWriter<std::fs::File>,
                    next_vtk: u64|
     -> Result<()> {
        csv.flush()
            .map_err(|e| DemError::io("flushing csv".to_string(), e))?;
        let len = std::fs::metadata(&csv_path).map(|m| m.len()).unwrap_or(0);
        checkpoint::save(
            &cp_path,
            &CheckpointRef {
                format_version: FORMAT_VERSION,
                scene_text: &scene_text,
                csv_len: len,
                next_vtk,
                sim,
            },
        )
    };
    let mut end = RunEnd::Finished;
    while sim.step < sch.total {
        if stopped() || opts.max_steps.is_some_and(|m| sim.step - start_step >= m) {
            end = RunEnd::Interrupted;
            break;
        }
        if let Err(e) = sim.step() {
            let bad = dir.join(format!("unstable_{:08}.vtk", sim.step));
            let _ = write_vtk(&bad, &sim);
            let _ = csv.flush();
            if let Some(b) = bar {
                b.finish(false);
            }
            let last = if cp_path.exists() {
                format!(
                    "last good state: {} (resume with --resume)",
                    cp_path.display()
                )
            } else {
                "no checkpoint was written before the failure; lower output.checkpoint_interval"
                    .into()
            };
            return Err(DemError::Unstable {
                step: sim.step,
                time: sim.time,
                diagnosis: format!("{e}\nfailing state written to {}; {last}", bad.display()),
            });
        }
        let s = sim.step;
        if s % sch.csv_every == 0 || s == sch.total {
            writeln!(csv, "{}", csv_row(&sim)).map_err(io_err)?;
        }
        if sch.vtk_every != u64::MAX && (s % sch.vtk_every == 0 || s == sch.total) {
            write_vtk(&dir.join(format!("particles_{next_vtk:06}.vtk")), &sim)?;
            next_vtk += 1;
        }
        if s % sch.checkpoint_every == 0 {
            write_cp(&sim, &mut csv, next_vtk)?;
        }
        if let Some(b) = bar {
            if s % 50 == 0 {
                b.update(s, sch.total, sim.time);
            }
        }
    }
    write_cp(&sim, &mut csv, next_vtk)?;
    if let Some(b) = bar {
        b.update(sim.step, sch.total, sim.time);
        b.finish(true);
    }
    Ok(RunSummary {
        end,
        output_dir: dir,
        checkpoint: cp_path,
        steps: sim.step - start_step,
        wall_s: t0.elapsed().as_secs_f64(),
        sim,
    })
}

fn open_csv(
    path: &Path,
    keep: Option<u64>,
    sim: &Simulation,
) -> Result<std::io::BufWriter<std::fs::File>> {
    let err = |e| DemError::io(format!("opening {}", path.display()), e);
    let f = match keep {
        Some(len) if path.exists() => {
            let f = std::fs::OpenOptions::new()
                .write(true)
                .open(path)
                .map_err(err)?;
            f.set_len(len).map_err(err)?;
            let mut f = f;
            use std::io::Seek;
            f.seek(std::io::SeekFrom::End(0)).map_err(err)?;
            f
        }
        _ => {
            let mut f = std::fs::File::create(path).map_err(err)?;
            writeln!(f, "{}", csv_header(sim)).map_err(err)?;
            f
        }
    };
    Ok(std::io::BufWriter::new(f))
}
