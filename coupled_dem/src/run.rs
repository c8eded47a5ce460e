//! The DEM side's run: connects to the fluid side over a [`Link`], answers every fluid step
//! with [`DemSide::step`], and writes `coupling.csv`, the front-face record and the
//! checkpoints; resumes from a step checkpoint. Progress and interruption come from the
//! caller (a callback and a flag the program owns).

use crate::checkpoint::{check_checkpoint_scene, read_resume_point, CheckpointCtx, ResumePoint};
use crate::front::FrontDump;
use crate::record::{open_coupling_csv, write_row};
use crate::side::{DemSide, Gas, Parcel, StepError};
use anyhow::{bail, Context, Result};
use coupling::protocol::ErrorCode;
use coupling::{GridSpec, Incoming, Link, Session, SessionConfig};
use dem::Scene;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Summary of the DEM side of a coupled run.
#[derive(Debug, Clone)]
pub struct CoupledSummary {
    /// Fluid step this call started at (0, or K of a resumed run).
    pub first_step: u64,
    /// Fluid steps completed at the end (the step index of the next step).
    pub fluid_steps: u64,
    /// DEM steps taken.
    pub dem_steps: u64,
    /// Particles at the end.
    pub particles: usize,
    /// Of them, frozen beads (dem::frozen).
    pub frozen: usize,
    /// Wall time of the DEM substeps alone (s).
    pub dem_s: f64,
    /// Wall time, s.
    pub wall_s: f64,
    /// Fraction of the wall time spent in the exchange (waiting for and reading/writing the
    /// link, interpolation and deposition included).
    pub exchange_fraction: f64,
    /// Output folder.
    pub output_dir: PathBuf,
}

/// What a run is told.
pub struct RunOptions<'a> {
    /// The coupled scene file.
    pub scene: &'a Path,
    /// Output folder (coupling.csv, checkpoints, front.bin, particles_final.vtk).
    pub out: &'a Path,
    /// A DEM checkpoint of this scene written by a coupled run, to continue from the fluid
    /// step K recorded with it (the fluid side must restart from the same step and time).
    pub resume: Option<&'a Path>,
    /// The final DEM checkpoint of the scene's start-up stage (`[start] stage`, see
    /// [`scene::start`]): a fresh run starts at t = 0 from its beads. Ignored on resume.
    pub start_from: Option<&'a Path>,
    /// Set by the program to stop after the current step with a checkpoint (Ctrl-C).
    pub stop: &'a AtomicBool,
}

/// Progress after each fluid step: the step k, the time at its end (s) and its substeps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// The fluid step just answered.
    pub step: u64,
    /// Simulated time at its end, s.
    pub t: f64,
    /// DEM substeps it took.
    pub substeps: u64,
}

/// The shared-memory connection of coupled run `run` (between two processes). The DEM side
/// listens only between fluid steps and its subcycles can take a second or two, so it allows
/// 2 s of silence (not the default 3 s) to report a dead fluid side within 5 s.
pub fn connect_shared_memory(run: &str) -> impl FnOnce(&GridSpec) -> Result<Session> + '_ {
    move |spec| {
        let mut cfg = SessionConfig::new(run);
        cfg.peer_timeout = std::time::Duration::from_secs(2);
        Session::connect_dem(&cfg, spec).map_err(|e| {
            anyhow::anyhow!("DEM side: connecting to the fluid side of run `{run}`: {e}")
        })
    }
}

/// A coupled scene as every DEM side reads it.
pub struct CoupledScene {
    /// The whole scene.
    pub whole: scene::Scene,
    /// Its text with its bases merged in: what a checkpoint records and a resume compares.
    pub text: String,
    /// Its DEM part built (the inserted particles at t = 0).
    pub fresh: dem::Simulation,
    /// The scene's DEM step bound, s (a checkpoint's `sim.dt` is the last subcycle's instead).
    pub dt_p_max: f64,
    /// The gas properties the drag law needs.
    pub gas: Gas,
    /// What each particle stands for.
    pub parcel: Parcel,
    /// The coupling grid.
    pub spec: GridSpec,
}

/// Why a scene cannot run coupled.
const NO_FLUID: &str =
    "the scene has no [fluid] section: it is a DEM-only scene, run it without --couple";

/// The coupling grid of a coupled scene (its `[fluid]` grid), without building anything.
///
/// # Errors
/// A DEM-only scene.
pub fn grid_spec(whole: &scene::Scene) -> Result<GridSpec> {
    let gas = whole.fluid.as_ref().context(NO_FLUID)?;
    Ok(GridSpec {
        origin: gas.grid.origin,
        dx: gas.grid.dx,
        counts: gas.grid.cells,
    })
}

/// A coupled scene read and checked, its DEM part not built: what [`CoupledScene`] holds
/// besides the built particles (the DEM ranks each build their own part).
pub struct CoupledSceneSpec {
    /// The whole scene.
    pub whole: scene::Scene,
    /// Its text with its bases merged in: what a checkpoint records and a resume compares.
    pub text: String,
    /// The gas properties the drag law needs.
    pub gas: Gas,
    /// What each particle stands for.
    pub parcel: Parcel,
    /// The coupling grid.
    pub spec: GridSpec,
}

impl CoupledSceneSpec {
    /// Reads the scene at `path`.
    ///
    /// # Errors
    /// An unreadable or invalid scene, or one without `[fluid]` (a DEM-only scene).
    pub fn read(path: &Path) -> Result<Self> {
        let (whole, text) = scene::Scene::from_file_with_text(path)
            .with_context(|| format!("reading {}", path.display()))?;
        let spec = grid_spec(&whole)?;
        let gas = whole.fluid.as_ref().context(NO_FLUID)?;
        Ok(Self {
            gas: Gas {
                density: gas.density,
                viscosity: gas.viscosity,
            },
            parcel: Parcel {
                alpha: whole.coarse_grain(),
                beads: whole.beads_per_parcel(),
            },
            spec,
            text,
            whole,
        })
    }
}

impl CoupledScene {
    /// Reads and builds the scene at `path`.
    ///
    /// # Errors
    /// An unreadable or invalid scene, or one without `[fluid]` (a DEM-only scene).
    pub fn read(path: &Path) -> Result<Self> {
        let CoupledSceneSpec {
            whole,
            text,
            gas,
            parcel,
            spec,
        } = CoupledSceneSpec::read(path)?;
        let fresh = whole.dem()?.build()?;
        Ok(Self {
            dt_p_max: fresh.dt,
            gas,
            parcel,
            spec,
            fresh,
            text,
            whole,
        })
    }
}

/// Runs the DEM side: `connect` opens the session on the scene's grid (see
/// [`connect_shared_memory`]), `on_step` hears of every fluid step answered.
///
/// # Errors
/// Scene, checkpoint and output errors; the fluid side's errors and a lost fluid side (a
/// resumable checkpoint of the last completed step is written first); a DEM instability (the
/// fluid side is told, and a checkpoint of the failed state is written, marked not
/// resumable).
pub fn run<L: Link>(
    opts: &RunOptions<'_>,
    connect: impl FnOnce(&GridSpec) -> Result<Session<L>>,
    on_step: &mut dyn FnMut(&Progress),
) -> Result<CoupledSummary> {
    let scene_path = opts.scene;
    let out = opts.out;
    let CoupledScene {
        whole,
        text: scene_text,
        fresh,
        dt_p_max,
        gas: gas_props,
        parcel,
        spec,
    } = CoupledScene::read(scene_path)?;
    let scene = whole.dem()?;
    let cs = whole.coupling()?;
    let (sim, start) = match opts.resume {
        None => (staged(fresh, &whole, opts.start_from, scene_path)?, None),
        Some(cp_path) => {
            // only its count is compared: freed before the checkpoint's state is read
            let count = fresh.particles.len();
            drop(fresh);
            resumed(cp_path, &scene_text, scene, scene_path, count)?
        }
    };
    std::fs::create_dir_all(out)?;
    let front = match cs.front_record {
        Some(spec) => Some(FrontDump::open(
            scene,
            scene_path,
            spec,
            out,
            start.map(|r| r.t),
        )?),
        None => None,
    };
    let session = connect(&spec)?;
    let side = DemSide::new(sim, session.shared_grid(), cs, gas_props, parcel, dt_p_max)?;
    let csv = open_coupling_csv(&out.join("coupling.csv"), start.map(|r| r.fluid_step))?;
    let first_step = start.map_or(0, |r| r.fluid_step);
    let mut lp = StepLoop {
        session,
        side,
        csv,
        front,
        ctx: CheckpointCtx {
            out,
            scene_text: &scene_text,
            every: cs.checkpoint_every,
        },
        start,
        first_step,
        fluid_steps: first_step,
        // Fluid time at the end of the last completed step (the checkpoint's time on resume).
        t_done: start.map_or(0.0, |r| r.t),
        exchange_s: 0.0,
        dem_steps: 0,
        dem_total_s: 0.0,
    };
    let t0 = Instant::now();
    while lp.answer_step(opts.stop, on_step)? {}
    lp.finish(t0)
}

/// The DEM side between connecting and the end of the run: the session, the side, its
/// records and what the summary counts.
struct StepLoop<'a, L: Link> {
    session: Session<L>,
    side: DemSide,
    csv: std::io::BufWriter<std::fs::File>,
    front: Option<FrontDump>,
    ctx: CheckpointCtx<'a>,
    /// The resume point this run started from (none: a fresh run).
    start: Option<ResumePoint>,
    first_step: u64,
    /// Fluid steps completed (the index of the next step).
    fluid_steps: u64,
    /// Fluid time at the end of the last completed step, s.
    t_done: f64,
    /// Wall time of the exchange so far, s.
    exchange_s: f64,
    dem_steps: u64,
    /// Wall time of the DEM substeps so far, s.
    dem_total_s: f64,
}

impl<L: Link> StepLoop<'_, L> {
    /// Answers one fluid step: receives it, runs the DEM substeps, sends the DEM fields back,
    /// records it (coupling.csv row, front-record frame, checkpoint every `every` steps) and
    /// tells `on_step`. `Ok(false)` when the run ends here (the fluid side ended it, or `stop`
    /// was set: a checkpoint is written).
    fn answer_step(
        &mut self,
        stop: &AtomicBool,
        on_step: &mut dyn FnMut(&Progress),
    ) -> Result<bool> {
        let tx = Instant::now();
        let msg = match self.session.receive() {
            Ok(Incoming::Step(m)) => m,
            Ok(Incoming::Shutdown { step }) => {
                let _ = self.session.shutdown();
                eprintln!("DEM side: fluid side ended the run after step {step}");
                return Ok(false);
            }
            Err(e) => {
                self.save(true)?;
                bail!(
                    "DEM side: {e}\nDEM checkpoint at fluid step {}: {}",
                    self.fluid_steps,
                    self.ctx.out.join("checkpoint.bin").display()
                );
            }
        };
        // waiting for the fluid side's step: its solve plus the link's latency
        let wait_s = tx.elapsed().as_secs_f64();
        let (k, t, dt_f) = (msg.header.step, msg.header.t, msg.header.dt_f);
        if self.fluid_steps == self.first_step {
            if let Err(text) = check_first_step(self.start, self.first_step, k, t, dt_f) {
                self.session.send_error(ErrorCode::StepOrder, &text);
                bail!(text);
            }
        }
        let stepped = self.side.step(&msg.fluid_fields()?, dt_f);
        drop(msg);
        let advanced = match stepped {
            Ok(a) => a,
            Err(StepError::Unstable(e)) => {
                // A state inside the subcycles is no step boundary: not a resume point.
                self.save(false)?;
                self.session
                    .send_error(ErrorCode::Other, &format!("DEM side: {e}"));
                bail!("DEM side unstable during fluid step {k}: {e}");
            }
            Err(e) => bail!("DEM side: fluid step {k}: {e}"),
        };
        self.exchange_s += wait_s + advanced.interp_s;
        let tx = Instant::now();
        // deposited straight into the message that sends it
        let side = &mut self.side;
        let (deposition, deposit_s) = self
            .session
            .send_dem_fields_in_place(k, t + dt_f, dt_f, |out| {
                let td = Instant::now();
                let r = side.deposit_into(out)?;
                Ok((r, td.elapsed().as_secs_f64()))
            })
            .map_err(|e| anyhow::anyhow!("DEM side: depositing and sending step {k}: {e}"))?;
        let o = advanced.outcome(deposition, deposit_s);
        self.dem_steps += o.substeps;
        self.dem_total_s += o.dem_s;
        // deposition and sending
        let ex = tx.elapsed().as_secs_f64();
        self.exchange_s += ex;
        self.fluid_steps += 1;
        self.t_done = t + dt_f;
        if let Some(f) = self.front.as_mut() {
            f.after_step(self.t_done, self.side.sim())?;
        }
        write_row(&mut self.csv, k, self.t_done, dt_f, &o, ex, wait_s)?;
        if self.fluid_steps.is_multiple_of(self.ctx.every) {
            // The front-record frames of the steps before the checkpoint must be on disk (the
            // coupling.csv rows are: write_row flushes each).
            if let Some(f) = self.front.as_mut() {
                f.flush()?;
            }
            self.save(true)?;
        }
        on_step(&Progress {
            step: k,
            t: self.t_done,
            substeps: o.substeps,
        });
        if stop.load(Ordering::SeqCst) {
            self.save(true)?;
            let _ = self.session.shutdown();
            eprintln!(
                "DEM side: interrupted; checkpoint at fluid step {}",
                self.fluid_steps
            );
            return Ok(false);
        }
        Ok(true)
    }

    /// A checkpoint of the current state at the last completed step (`resumable`: at a step
    /// boundary).
    fn save(&self, resumable: bool) -> Result<()> {
        self.ctx
            .save(self.side.sim(), self.fluid_steps, self.t_done, resumable)
    }

    /// Closes the records, writes the final checkpoint and particles_final.vtk, and sums up
    /// the run begun at `t0`.
    fn finish(mut self, t0: Instant) -> Result<CoupledSummary> {
        if let Some(f) = self.front.take() {
            f.finish()?;
        }
        self.save(true)?;
        let out = self.ctx.out;
        dem::output::write_vtk(&out.join("particles_final.vtk"), self.side.sim())?;
        let wall_s = t0.elapsed().as_secs_f64();
        Ok(CoupledSummary {
            first_step: self.first_step,
            fluid_steps: self.fluid_steps,
            dem_steps: self.dem_steps,
            particles: self.side.sim().particles.len(),
            frozen: self.side.sim().frozen_count(),
            dem_s: self.dem_total_s,
            wall_s,
            exchange_fraction: self.exchange_s / wall_s.max(1e-12),
            output_dir: out.to_path_buf(),
        })
    }
}

/// The state of a resumed run: checkpoint `cp_path`, checked against the scene.
fn resumed(
    cp_path: &Path,
    scene_text: &str,
    scene: &Scene,
    scene_path: &Path,
    inserted: usize,
) -> Result<(dem::Simulation, Option<ResumePoint>)> {
    let sim = match ranks_set_of(cp_path) {
        Some(ranks) => joined_set(cp_path, ranks, scene_text, scene, scene_path)?,
        None => {
            let cp = dem::checkpoint::load(cp_path)?;
            check_checkpoint_scene(cp_path, &cp.scene_text, scene_text, scene, scene_path)?;
            cp.sim
        }
    };
    if sim.particles.len() != inserted {
        bail!(
            "checkpoint {} holds {} particles, scene {} inserts {inserted}",
            cp_path.display(),
            sim.particles.len(),
            scene_path.display(),
        );
    }
    let rp = read_resume_point(cp_path)?;
    Ok((sim, Some(rp)))
}

/// The rank count R of the step whose one-process state file would be `cp_path`
/// (`step_K.bin`) when the step was written by R DEM ranks instead: no such file, and its
/// `step_K.txt` has a `ranks R` line.
fn ranks_set_of(cp_path: &Path) -> Option<usize> {
    if cp_path.is_file() {
        return None;
    }
    let text = std::fs::read_to_string(cp_path.with_extension("txt")).ok()?;
    rank_set::set::marker_ranks(&text)
}

/// The whole run of the set of step K written by `ranks` DEM ranks (`cp_path` the
/// one-process file name of that step): every part joined ([`rank_set::set::read_whole`],
/// each checked against the scene as a one-process checkpoint is), the lists built and the
/// tangential histories put back by particle id. The stored forces are kept (the next first
/// half kick uses them, as on the ranks).
fn joined_set(
    cp_path: &Path,
    ranks: usize,
    scene_text: &str,
    scene: &Scene,
    scene_path: &Path,
) -> Result<dem::Simulation> {
    let marker = cp_path.with_extension("txt");
    let files = rank_set::set::SetFiles::of_marker(&marker);
    let (mut sim, map) = rank_set::set::read_whole(&files, ranks, |file, theirs| {
        check_checkpoint_scene(file, theirs, scene_text, scene, scene_path)
    })?;
    eprintln!(
        "DEM side: the set {} was written by {ranks} ranks; joining it into one process",
        marker.display()
    );
    sim.rebuild();
    let only_touching = sim.law.pair_history_until_rebuild();
    rank_set::history::apply(&sim.particles, &mut sim.neighbours, &map, only_touching);
    Ok(sim)
}

/// The beads a fresh run starts from: the scene's own insert, or the final state of its
/// start-up stage ([`stage_start`]).
fn staged(
    fresh: dem::Simulation,
    whole: &scene::Scene,
    start_from: Option<&Path>,
    scene_path: &Path,
) -> Result<dem::Simulation> {
    let count = fresh.particles.len();
    Ok(
        match stage_start(whole, start_from, scene_path, count, &fresh.freeze_pending)? {
            Some(sim) => sim,
            None => fresh,
        },
    )
}

/// The final state of the start-up stage of `whole` (the scene at `scene_path`, inserting
/// `count` particles, with the frozen regions `frozen` of its own): checkpoint `start_from`
/// of the stage's run, checked against the stage's scene, with the clock set back to zero
/// and the stage's frozen beads moving again; `None` for a scene without a `[start]` stage.
///
/// # Errors
/// A checkpoint without a stage or a stage without one, a checkpoint of another text of the
/// stage or of another particle count, an unreadable checkpoint.
pub fn stage_start(
    whole: &scene::Scene,
    start_from: Option<&Path>,
    scene_path: &Path,
    count: usize,
    frozen: &[dem::frozen::FrozenSpec],
) -> Result<Option<dem::Simulation>> {
    let (stage, cp_path) = match (&whole.start, start_from) {
        (None, None) => return Ok(None),
        (None, Some(cp)) => bail!(
            "a start-up checkpoint ({}) was given, but {} has no [start] stage",
            cp.display(),
            scene_path.display()
        ),
        (Some(st), None) => bail!(
            "{} starts from the beads of its stage {}: run it with `jetbed couple`, which runs the stage first, or give the stage run's dem/checkpoint.bin",
            scene_path.display(),
            st.stage.display()
        ),
        (Some(st), Some(cp)) => (&st.stage, cp),
    };
    let cp = dem::checkpoint::load(cp_path)?;
    let stage_text = scene::base::merged_text(stage)
        .with_context(|| format!("reading the stage {}", stage.display()))?;
    if cp.scene_text != stage_text {
        bail!(
            "{} is not the end of stage {} as it is now (the checkpoint records another scene text): run the stage again (`jetbed couple` does)",
            cp_path.display(),
            stage.display()
        );
    }
    if cp.sim.particles.len() != count {
        bail!(
            "the stage's checkpoint {} holds {} particles, scene {} inserts {count}",
            cp_path.display(),
            cp.sim.particles.len(),
            scene_path.display(),
        );
    }
    let mut sim = cp.sim;
    // the run's own frozen regions, on its own clock; the stage's frozen beads move again
    sim.freeze_pending = frozen.to_vec();
    if !sim.particles.frozen.is_empty() {
        sim.particles.frozen.clear();
        sim.rebuild();
    }
    sim.restart_clock();
    Ok(Some(sim))
}

/// The first step the fluid side sends must be the one this side starts at (step K and time
/// t_K of a resumed run).
pub fn check_first_step(
    start: Option<ResumePoint>,
    first_step: u64,
    k: u64,
    t: f64,
    dt_f: f64,
) -> std::result::Result<(), String> {
    if let Some(rp) = start {
        // The session accepts any first step; a resumed run must see exactly K, t_K.
        if k == first_step && (t - rp.t).abs() > 1e-9 * rp.t.abs().max(dt_f.abs()) {
            return Err(format!(
                "DEM side resumed at fluid step {} t = {:?} s, but the fluid side sent step {k} at t = {t:?} s: both sides must restart from the same checkpoint",
                rp.fluid_step, rp.t
            ));
        }
    }
    if k != first_step {
        return Err(format!(
            "DEM side {} fluid step {first_step}, but the fluid side sent step {k} (t = {t:?} s): both sides must restart from the same fluid step",
            if start.is_some() { "resumed at" } else { "starts at" }
        ));
    }
    Ok(())
}
