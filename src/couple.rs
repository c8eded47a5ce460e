//! `jetbed couple SCENE`: the launcher of a coupled run. It starts the DEM side and a fluid
//! side joined by the coupling channels of run NAME (the scene's name), shows one progress
//! display for the pair, resumes an interrupted run from the latest fluid step both sides
//! checkpointed, stops the other side when one fails (naming which and why), and writes the
//! run's report (`summary.txt`, `overview.png`).
//!
//! Outputs go under target/runs/NAME/: dem/, fluid/, dem.log, fluid.log, summary.txt and
//! overview.png. Exit codes: 0 done, 1 a side failed, 2 bad arguments or set-up, 3 the run is
//! already finished (use --force), 75 stopped at its wall limit (`--wall-hours`) and 130
//! interrupted (for both: run the same command again to continue).
//!
//! A finished run whose scene now ends later (only `fluid.end_time` / `simulation.duration`
//! changed, [`scene::extension`]) is extended from its last checkpoint; `scene.merged.toml` in
//! the run folder keeps the scene text the run was made with, so a resume with any other
//! change of the scene is refused before anything starts.

mod chunk;
mod foam_move;
mod hosts;
mod resume;
mod sides;
mod stage;
mod stall;
mod stopped;
mod watch;

use anyhow::{Context, Result};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

use crate::report::{self, run::RunReportArgs};

/// The fluid side of a coupled run (the scene crate's choice, shared with clap).
pub use scene::FluidSide;

/// How a coupled run is launched: its fluid side, threads and DEM ranks (the options that
/// `jetbed couple`, `jetbed calibrate` and `jetbed study ladder` share).
#[derive(clap::Args, Debug, Clone)]
pub struct Launch {
    /// Which fluid side runs.
    #[arg(long, value_enum, default_value_t = FluidSide::Native)]
    pub fluid: FluidSide,
    /// DEM worker threads (default: all cores; with --ranks R, per rank, default the cores
    /// over R).
    #[arg(long)]
    pub threads: Option<usize>,
    /// DEM ranks: above 1 the DEM side runs as `mpirun -np R dem_mpi_coupled` (slabs with
    /// ghosts and migration; docs/mpi.md), with either fluid side: each rank exchanges its
    /// own cells with the native side, or with OpenFOAM processor r when --np is R (the
    /// default); with another --np N above 1, the case is cut into N slabs along the cut
    /// axis (or --fluid-grid), each exchanged by one DEM rank (on slabs floor(j R / N) for
    /// slab j: with N > R a rank exchanges several adjacent slabs; on a --grid the same along
    /// each axis); with --np 1 rank 0 exchanges the whole grid with OpenFOAM. Such a run
    /// writes per-rank step checkpoints and resumes on the same rank count (bitwise) or,
    /// with the native fluid side, on another count (cut anew) or in one process (joined).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub ranks: u32,
    /// With --ranks R: the DEM ranks on a grid of boxes PxxPyxPz (product R, e.g. 2x1x2)
    /// instead of slabs; paired with the fluid side, the grid's cells are owned in equal boxes
    /// of the same shape, and OpenFOAM's processors (--np R) are decomposed to them; with
    /// another --np the processors' slabs go to the ranks of the grid (docs/mpi.md).
    #[arg(long, value_parser = parse_grid)]
    pub grid: Option<[usize; 3]>,
    /// Several machines: an MPI hostfile (`NAME [slots=N]` a line) on which the DEM ranks
    /// fill the slots in order and every OpenFOAM processor runs on the host of the DEM rank
    /// that exchanges its cells (the pairs talk through shared memory). With --ranks above 1
    /// and --fluid openfoam on more than one processor; the run folder and the build must be
    /// at the same paths on every host (docs/mpi.md, "Several machines").
    #[arg(long)]
    pub hostfile: Option<PathBuf>,
}

/// Arguments of `jetbed couple`.
#[derive(clap::Args, Debug)]
pub struct CoupleArgs {
    /// The scene (TOML with [fluid] and [coupling]).
    pub scene: PathBuf,
    /// Fluid side, threads and DEM ranks.
    #[command(flatten)]
    pub launch: Launch,
    /// OpenFOAM ranks (decomposePar and mpirun when > 1); default --ranks, so that each DEM
    /// rank exchanges its own cells with an OpenFOAM processor of its own.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub np: Option<u32>,
    /// With --fluid openfoam on another processor count N than --ranks: the processors'
    /// boxes a grid FxxFyxFz of equal boxes (product N) instead of N slabs along the cut axis;
    /// each box exchanged by one DEM rank (docs/mpi.md).
    #[arg(long, value_parser = parse_grid)]
    pub fluid_grid: Option<[usize; 3]>,
    /// Stop after the first K fluid steps, as run NAME_stepsK in its own folder, always from
    /// the start (a benchmark of the scene's start).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub steps: Option<u64>,
    /// Start over even if the run folder holds a finished or interrupted run.
    #[arg(long)]
    pub force: bool,
    /// Wall-clock hours of this invocation (a chunk of a long run): once they have passed, the
    /// run stops at the next fluid step both sides checkpoint (`[coupling] checkpoint_every`)
    /// with exit code 75; the same command continues it from there.
    #[arg(long, value_parser = positive_hours)]
    pub wall_hours: Option<f64>,
    /// Seconds the pair may go without completing a fluid step, once this launch has
    /// completed its first, before the launcher takes it as stalled (both sides alive, no
    /// progress: a deadlock), says what each side was doing and stops both (exit 1). Default:
    /// 20 x the longest gap between two steps so far, at least 120 s; before the first step,
    /// an hour (the start-up).
    #[arg(long, value_parser = positive_seconds)]
    pub stall_timeout: Option<f64>,
}

/// Parses `--grid`: three positive counts PxxPyxPz ([`coupling::window::parse_shape`]).
pub fn parse_grid(s: &str) -> std::result::Result<[usize; 3], String> {
    coupling::window::parse_shape(s)
}

/// Parses `--stall-timeout`: a finite number of seconds > 0.
pub fn positive_seconds(s: &str) -> std::result::Result<f64, String> {
    positive(s, "--stall-timeout", "seconds", "600")
}

/// `s` as a finite number > 0, or the error naming the option `flag`, its `unit` and an
/// `example`.
fn positive(s: &str, flag: &str, unit: &str, example: &str) -> std::result::Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!(
            "{flag} {s}: allowed a number of {unit} > 0 (e.g. {example})"
        )),
    }
}

impl CoupleArgs {
    /// The OpenFOAM processors: `--np`, by default `--ranks` (1 with the native side).
    pub fn fluid_procs(&self) -> u32 {
        match (self.np, self.launch.fluid) {
            (Some(n), _) => n,
            (None, FluidSide::Openfoam) => self.launch.ranks,
            (None, FluidSide::Native) => 1,
        }
    }

    /// Whether the DEM ranks exchange their own cells over channels of their own: with the
    /// native side for any rank count above 1, with OpenFOAM on more than one processor:
    /// one per DEM rank (the case decomposed to the DEM ranks' boxes of cells), or another
    /// count N, the case cut into N slabs along the cut axis (or --fluid-grid), each
    /// exchanged by one DEM rank ([`coupling::window::grid_box_owners`]).
    pub fn paired(&self) -> bool {
        let n = self.fluid_procs();
        self.launch.ranks > 1 && (self.launch.fluid == FluidSide::Native || n > 1)
    }

    /// The fluid side's boxes of cells when paired: its processors (OpenFOAM) or the DEM
    /// ranks (native).
    pub fn paired_boxes(&self) -> u32 {
        match self.launch.fluid {
            FluidSide::Openfoam => self.fluid_procs(),
            FluidSide::Native => self.launch.ranks,
        }
    }
}

/// Parses `--wall-hours`: a finite number of hours > 0.
pub fn positive_hours(s: &str) -> std::result::Result<f64, String> {
    positive(s, "--wall-hours", "hours", "2 or 0.5")
}

/// A failure with the exit code the launcher ends with.
#[derive(Debug)]
pub struct Exit(pub i32, pub String);

impl std::fmt::Display for Exit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.1)
    }
}

impl std::error::Error for Exit {}

/// The run's name (checked: it names the folder and the channels' services).
fn run_name(a: &CoupleArgs, whole: &scene::Scene) -> Result<String> {
    let Some(name) = whole.name.clone() else {
        return Err(Exit(
            2,
            format!(
                "{} has no `name`: a coupled run is named by its scene",
                a.scene.display()
            ),
        )
        .into());
    };
    if !coupling::transport::is_valid_run_name(&name) {
        return Err(Exit(
            2,
            format!(
                "scene name '{name}' in {} is not allowed: use 1-64 letters, digits, '_' or '-'",
                a.scene.display()
            ),
        )
        .into());
    }
    Ok(match a.steps {
        Some(k) => format!("{name}_steps{k}"),
        None => name,
    })
}

/// Fluid steps of the whole scene (end_time / dt) and the /dev/shm the channels need.
fn scene_size(whole: &scene::Scene, path: &Path) -> Result<(u64, u64)> {
    let gas = whole
        .fluid()
        .with_context(|| format!("the [fluid] section of {}", path.display()))?;
    let steps = (gas.end_time / gas.dt).round() as u64;
    let cells = gas.grid.cells.iter().product::<usize>();
    Ok((steps, coupling::session::shm_bytes_for_cells(cells)))
}

/// The exit code of a chunk that reached its wall limit (`--wall-hours`; EX_TEMPFAIL: run the
/// same command again).
pub const CHUNK_EXIT: i32 = 75;

/// What is left of a wall limit of `hours` (None: no limit) counted from `started`, in hours;
/// exit code [`CHUNK_EXIT`] once it has passed (`next` names what would have started).
///
/// # Errors
/// The [`Exit`] of a passed limit.
pub fn hours_left(hours: Option<f64>, started: Instant, next: &str) -> Result<Option<f64>> {
    let Some(h) = hours else {
        return Ok(None);
    };
    let left = h - started.elapsed().as_secs_f64() / 3600.0;
    if left <= 0.0 {
        return Err(Exit(
            CHUNK_EXIT,
            format!("the wall limit ({h} h) has passed before {next} could start; run the same command again to continue"),
        )
        .into());
    }
    Ok(Some(left))
}

/// Adds `secs` of this invocation to the run's wall time in `run_dir`
/// ([`report::run::RUN_WALL`]) and returns the sum, s (this invocation's alone if the file
/// cannot be written).
fn add_wall_time(run_dir: &Path, secs: f64) -> f64 {
    let path = run_dir.join(report::run::RUN_WALL);
    let total = report::run::recorded_wall_s(run_dir).unwrap_or(0.0) + secs;
    if std::fs::write(&path, format!("{total:.3}\n")).is_err() {
        return secs;
    }
    total
}

/// The file in a run folder holding the merged scene text the run was made with.
pub const RUN_SCENE: &str = "scene.merged.toml";

/// How the scene `text` relates to the one the run in `run_dir` was made with (None: the run
/// folder records none, as runs of older builds).
fn scene_change(run_dir: &Path, text: &str) -> Result<Option<scene::extension::Change>> {
    let Ok(old) = std::fs::read_to_string(run_dir.join(RUN_SCENE)) else {
        return Ok(None);
    };
    Ok(Some(scene::extension::compare(&old, text)?))
}

/// A finished run in `run_dir`: extended when its scene now ends later (its summary kept as
/// `summary_until_T.txt`), otherwise refused (exit 3).
fn reopen_finished(
    run_dir: &Path,
    name: &str,
    change: Option<scene::extension::Change>,
) -> Result<()> {
    use scene::extension::Change;
    match change {
        Some(Change::LaterEnd(old, new)) => {
            println!("== extending the finished run {name} from t = {old} s to {new} s (its scene now ends later; --force starts over)");
            std::fs::rename(
                run_dir.join("summary.txt"),
                run_dir.join(format!("summary_until_{old}.txt")),
            )?;
            Ok(())
        }
        Some(Change::Other) => Err(Exit(3, format!("{} is a finished run of another text of this scene (kept in its {RUN_SCENE}); use --force to run it again, or change only `fluid.end_time` to a later time to extend it", run_dir.display())).into()),
        _ => Err(Exit(3, format!("{} is a finished run (summary.txt exists); use --force to run it again, or set a later `fluid.end_time` in the scene to extend it", run_dir.display())).into()),
    }
}

/// Decides between a fresh start, a resume and an extension, and prepares the run folder.
fn prepare_folder(
    a: &CoupleArgs,
    name: &str,
    run_dir: &Path,
    text: &str,
) -> Result<Option<resume::ResumePoint>> {
    use scene::extension::Change;
    let force = a.force || a.steps.is_some();
    let change = if force {
        None
    } else {
        scene_change(run_dir, text)?
    };
    if run_dir.join("summary.txt").is_file() && !force {
        reopen_finished(run_dir, name, change)?;
    }
    let mut conf = match (a.launch.ranks, a.launch.grid) {
        (1, _) => format!("fluid={} np={}", a.launch.fluid, a.fluid_procs()),
        (r, None) => format!("fluid={} np={} ranks={r}", a.launch.fluid, a.fluid_procs()),
        (r, Some([x, y, z])) => format!(
            "fluid={} np={} ranks={r} grid={x}x{y}x{z}",
            a.launch.fluid,
            a.fluid_procs()
        ),
    };
    if let Some([x, y, z]) = a.fluid_grid {
        // another decomposition of the case: a resume under another one moves it
        conf.push_str(&format!(" fluid_grid={x}x{y}x{z}"));
    }
    let mut point = None;
    // the processors that wrote an OpenFOAM case to be decomposed anew for this command
    let mut foam_move = None;
    if run_dir.is_dir() && !force {
        if let Ok(old) = std::fs::read_to_string(run_dir.join("run.conf")) {
            foam_move = resumable_under(a, run_dir, &old, &conf)?;
        }
        if change == Some(Change::Other) {
            return Err(Exit(2, format!("{} is an interrupted run of another text of this scene (kept in its {RUN_SCENE}): a run resumes only with the scene it started with, or that scene ending later; --force starts over", run_dir.display())).into());
        }
        match resume::find(run_dir, a.launch.fluid) {
            Ok(p) => {
                println!(
                    "== resuming run {name} from fluid step {}, t = {} s (interrupted run in {}; --force starts over)",
                    p.step,
                    p.time,
                    run_dir.display()
                );
                resume::prune(run_dir, a.launch.fluid, p.step)?;
                if let Some(old_np) = foam_move {
                    foam_move::redecompose(a, run_dir, name, &p.fluid_ref, old_np)?;
                }
                for side in ["dem", "fluid"] {
                    let log = run_dir.join(format!("{side}.log"));
                    if log.is_file() {
                        std::fs::rename(&log, run_dir.join(format!("{side}.log.before_step_{}", p.step)))?;
                    }
                }
                point = Some(p);
            }
            Err(why) => println!(
                "== run {name}: {} holds an interrupted run with nothing to resume from ({why}); starting fresh",
                run_dir.display()
            ),
        }
    }
    if point.is_none() {
        if run_dir.exists() {
            std::fs::remove_dir_all(run_dir)
                .with_context(|| format!("removing {}", run_dir.display()))?;
        }
        std::fs::create_dir_all(run_dir)
            .with_context(|| format!("creating {}", run_dir.display()))?;
    }
    std::fs::write(run_dir.join("run.conf"), format!("{conf}\n"))?;
    std::fs::write(run_dir.join(RUN_SCENE), text)?;
    Ok(point)
}

/// Whether the interrupted run in `run_dir`, started with the run.conf line `old`, resumes
/// under this command's `conf`: only with the same fluid side. Another DEM rank count or grid
/// is a move (the ranks' sets are cut anew, joined into one process, or a one process's state
/// cut: dem_mpi::RankSim::redistributed, rank_set::set::read_whole); the native side's
/// checkpoint is the whole grid's; an OpenFOAM case written for other processors or other
/// ranks' boxes is decomposed anew ([`foam_move::redecompose`]): `Some(processors that wrote
/// it)`.
///
/// # Errors
/// Another fluid side (exit 2, naming both configurations).
fn resumable_under(a: &CoupleArgs, run_dir: &Path, old: &str, conf: &str) -> Result<Option<u32>> {
    let value = |c: &str, key: &str| {
        c.split_whitespace()
            .find_map(|w| w.strip_prefix(key))
            .map(str::to_string)
    };
    if value(old, "fluid=") != value(conf, "fluid=") {
        return Err(Exit(2, format!("{} is an interrupted run started with '{}', not '{conf}': give the same --fluid to resume it, or --force to start over", run_dir.display(), old.trim())).into());
    }
    if a.launch.fluid == FluidSide::Native || old.trim() == conf.trim() {
        return Ok(None);
    }
    let old_np = value(old, "np=").and_then(|n| n.parse().ok()).unwrap_or(1);
    Ok(Some(old_np))
}

/// Runs `jetbed couple`.
pub fn run(a: &CoupleArgs) -> Result<()> {
    run_named(a, None)
}

/// What several DEM ranks refuse before anything starts (exit 2): a `--grid` without ranks or
/// of another rank count, and more ranks paired with OpenFOAM processors than the grid has
/// layers to give them.
fn refuse_ranks(a: &CoupleArgs, whole: &scene::Scene) -> Result<()> {
    if let Some(g) = a.launch.grid {
        let n: usize = g.iter().product();
        if a.launch.ranks < 2 || n != a.launch.ranks as usize {
            return Err(Exit(2, format!("--grid {}x{}x{} has {n} boxes for --ranks {}; allowed: a grid whose product is --ranks, with --ranks above 1", g[0], g[1], g[2], a.launch.ranks)).into());
        }
    }
    if let Some(g) = a.fluid_grid {
        let n: usize = g.iter().product();
        let (r, np) = (a.launch.ranks, a.fluid_procs());
        if a.launch.fluid != FluidSide::Openfoam || r < 2 || n != np as usize || np == r {
            return Err(Exit(2, format!("--fluid-grid {}x{}x{} ({n} boxes) with --ranks {r} --fluid {} --np {np}: allowed with --fluid openfoam, --ranks above 1 and --np other than --ranks, a grid whose product is --np (with --np equal to --ranks the processors take the ranks' boxes)", g[0], g[1], g[2], a.launch.fluid)).into());
        }
    }
    if let Some(f) = &a.launch.hostfile {
        if a.launch.ranks < 2 || a.launch.fluid != FluidSide::Openfoam || a.fluid_procs() < 2 {
            return Err(Exit(2, format!("--hostfile {} with --ranks {} --fluid {} --np {}: allowed only with --ranks above 1 and --fluid openfoam on more than one processor (every other process runs on this host: the native fluid side and a one-process side are not started by mpirun)", f.display(), a.launch.ranks, a.launch.fluid, a.fluid_procs())).into());
        }
        sides::placement(a, whole).map_err(|e| Exit(2, format!("{e:#}")))?;
    }
    if a.paired() && a.launch.fluid == FluidSide::Openfoam {
        // OpenFOAM's processors take the DEM ranks' blocks: every block must hold cells
        sides::paired_blocks(a, whole).map_err(|e| Exit(2, format!("{e:#}")))?;
    }
    Ok(())
}

/// Runs `jetbed couple` as run `name` (default: the scene's name, see [`run_name`]); a scene
/// with a `[start] stage` has its stage run first (or its finished run reused).
fn run_named(a: &CoupleArgs, name: Option<String>) -> Result<()> {
    let started = Instant::now();
    if !a.scene.is_file() {
        return Err(Exit(2, format!("scene file {} not found", a.scene.display())).into());
    }
    let (whole, text) = scene::Scene::from_file_with_text(&a.scene)
        .with_context(|| format!("reading the scene {}", a.scene.display()))?;
    let name = match name {
        Some(n) => n,
        None => run_name(a, &whole)?,
    };
    refuse_ranks(a, &whole)?;
    let (scene_steps, shm_needed) = scene_size(&whole, &a.scene)?;
    let shm_free = coupling::transport::shm_free_bytes()?;
    if shm_free < shm_needed {
        return Err(Exit(2, format!("/dev/shm has {shm_free} bytes free, the channels of this scene need {shm_needed} bytes: enlarge it (e.g. mount -o remount,size=... /dev/shm or docker --shm-size) or free it, nothing was started")).into());
    }
    let run_dir = PathBuf::from("target/runs").join(&name);
    let point = prepare_folder(a, &name, &run_dir, &text)?;
    let start_from = match (&whole.start, &point) {
        (Some(st), None) => Some(stage::ensure(a, &st.stage)?),
        _ => None,
    };
    // what the start-up stage left of the wall limit
    let hours_left = hours_left(a.wall_hours, started, &format!("run {name}"))?;
    let cmds = sides::commands(
        a,
        &whole,
        &name,
        &run_dir,
        point.as_ref(),
        start_from.as_deref(),
    )
    .map_err(|e| Exit(2, format!("{e:#}")))?;
    println!(
        "== run {name}: fluid side {}, outputs in {}",
        a.launch.fluid,
        run_dir.display()
    );
    let t0 = Instant::now();
    // stdout and stderr share one open file (one offset), so neither overwrites the other
    let log = |side: &str| -> Result<(Stdio, Stdio)> {
        let f = std::fs::File::create(run_dir.join(format!("{side}.log")))?;
        Ok((f.try_clone()?.into(), f.into()))
    };
    let (mut fluid_cmd, mut dem_cmd) = (cmds.fluid, cmds.dem);
    // An error exit prints its message, not a backtrace (panics keep theirs with
    // RUST_BACKTRACE): the failure report shows each side's last log lines. Each side in a
    // process group of its own, led by the process started here: the launcher
    // can then find a stopped process anywhere in a side (jetbedFoam under Allrun, a rank under
    // mpirun) and kill the whole side, and a terminal's Ctrl-C reaches the launcher only, which
    // passes it on (watch).
    for c in [&mut fluid_cmd, &mut dem_cmd] {
        c.env("RUST_LIB_BACKTRACE", "0")
            .stdin(Stdio::null())
            .process_group(0);
    }
    let (fluid_out, fluid_err) = log("fluid")?;
    let fluid = fluid_cmd
        .stdout(fluid_out)
        .stderr(fluid_err)
        .spawn()
        .context("starting the fluid side")?;
    let (dem_out, dem_err) = log("dem")?;
    let dem = dem_cmd
        .stdout(dem_out)
        .stderr(dem_err)
        .spawn()
        .context("starting the DEM side")?;
    let total = a.steps.map_or(scene_steps, |k| k.min(scene_steps));
    let first = point.as_ref().map_or(0, |p| p.step);
    let limit = hours_left.map(|h| chunk::WallLimit::new(h, run_dir.clone(), a.launch.fluid));
    let stall = stall::StallWatch::new(a.stall_timeout.map(Duration::from_secs_f64));
    let end = watch::watch(
        dem,
        fluid,
        &run_dir.join("dem/coupling.csv"),
        (total, first),
        limit,
        stall,
    )?;
    let wall = t0.elapsed().as_secs_f64();
    let run_wall = add_wall_time(&run_dir, wall);
    let codes = format!(
        "dem: {}, fluid: {}",
        watch::describe(&end.dem),
        watch::describe(&end.fluid)
    );
    if end.interrupted {
        return Err(Exit(130, format!("run {name} interrupted after {wall:.1} s ({codes}); run the same command again to resume it from the last checkpoint both sides have, or with --force to start over")).into());
    }
    if let Some(k) = end.chunk_end {
        return Err(Exit(
            CHUNK_EXIT,
            format!("run {name} stopped at its wall limit ({} h) after {wall:.1} s, at the checkpoint of fluid step {k} ({codes}); run the same command again to continue from there", a.wall_hours.unwrap_or_default()),
        )
        .into());
    }
    if !(end.dem.success() && end.fluid.success()) {
        let first = end.first;
        let mut text = match &end.stalled {
            Some((s, dem, fluid)) => format!(
                "run {name} FAILED after {wall:.1} s: {} ({codes}); what the sides were doing over 1 s before: the dem side: {dem}; the fluid side: {fluid}",
                s.describe()
            ),
            None => format!(
                "run {name} FAILED after {wall:.1} s: the {} side stopped first ({codes})",
                first.name()
            ),
        };
        if let Some((side, p)) = end.stopped {
            text.push_str(&format!(
                "; the {} side was stopped ({}; SIGSTOP or a debugger: it hung) and the launcher killed it",
                side.name(),
                p.describe()
            ));
        }
        for side in [first, other(first)] {
            let path = run_dir.join(format!("{}.log", side.name()));
            let body = std::fs::read_to_string(&path).unwrap_or_default();
            let lines: Vec<&str> = body.lines().collect();
            text.push_str(&format!("\n---- last lines of {}", path.display()));
            for l in &lines[lines.len().saturating_sub(15)..] {
                text.push_str(&format!("\n{l}"));
            }
        }
        return Err(Exit(1, text).into());
    }
    let summary = report::run::report_text(&RunReportArgs {
        run_dir: run_dir.clone(),
        scene: a.scene.clone(),
        fluid: a.launch.fluid,
        wall_s: run_wall,
    })?;
    report::files::write_one(&run_dir.join("summary.txt"), &summary)?;
    print!("{summary}");
    println!(
        "results: {} (summary.txt, overview.png, dem/, fluid/)",
        run_dir.display()
    );
    Ok(())
}

/// The other side.
fn other(w: watch::Which) -> watch::Which {
    match w {
        watch::Which::Dem => watch::Which::Fluid,
        watch::Which::Fluid => watch::Which::Dem,
    }
}

/// Runs `jetbed couple` and ends the process with its exit code on failure.
pub fn main(a: &CoupleArgs) -> Result<()> {
    match run(a) {
        Ok(()) => Ok(()),
        Err(e) => match e.downcast_ref::<Exit>() {
            Some(Exit(code, text)) => {
                eprintln!("jetbed couple: {text}");
                std::process::exit(*code)
            }
            None => {
                eprintln!("jetbed couple: {e:#}");
                std::process::exit(2)
            }
        },
    }
}

#[cfg(test)]
mod tests {
    use super::resume;
    use super::FluidSide;

    /// An empty run folder with both sides' checkpoint folders.
    fn run_folder() -> tempfile::TempDir {
        let d = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(d.path().join("dem/checkpoints")).unwrap();
        std::fs::create_dir_all(d.path().join("fluid/checkpoint")).unwrap();
        d
    }

    #[test]
    fn resume_point_is_the_latest_step_both_sides_have() {
        let d = run_folder();
        let run = d.path();
        for k in [10u64, 20, 30] {
            let base = run.join(format!("dem/checkpoints/step_{k:09}"));
            std::fs::write(base.with_extension("bin"), b"x").unwrap();
            std::fs::write(
                base.with_extension("txt"),
                format!("fluid_step {k}\nt {}\n", k as f64 * 1e-3),
            )
            .unwrap();
        }
        for k in [10u64, 20, 40] {
            std::fs::write(run.join(format!("fluid/checkpoint/step_{k:09}.bin")), b"y").unwrap();
        }
        let p = resume::find(run, FluidSide::Native).unwrap();
        assert_eq!((p.step, p.time), (20, 0.02));
        resume::prune(run, FluidSide::Native, 20).unwrap();
        assert!(!run.join("dem/checkpoints/step_000000030.bin").exists());
        assert!(!run.join("fluid/checkpoint/step_000000040.bin").exists());
        assert!(run.join("fluid/checkpoint/step_000000020.bin").exists());
        std::fs::remove_dir_all(run.join("fluid/checkpoint")).unwrap();
        let e = resume::find(run, FluidSide::Native)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("[10, 20]") && e.contains("native fluid side has none"),
            "{e}"
        );
    }

    /// A set of 2 DEM ranks counts once its marker and both rank files are there (step 30's
    /// rank 1 file is missing: a kill between the ranks' writes), and pruning removes the rank
    /// files after K.
    #[test]
    fn a_ranks_set_counts_only_when_complete() {
        let d = run_folder();
        let run = d.path();
        for k in [10u64, 20, 30] {
            let base = run.join(format!("dem/checkpoints/step_{k:09}"));
            let ranks = if k == 30 { 1 } else { 2 };
            for r in 0..ranks {
                std::fs::write(base.with_extension(format!("rank_{r}.bin")), b"x").unwrap();
            }
            std::fs::write(
                base.with_extension("txt"),
                format!("ranks 2\nfluid_step {k}\nt {}\n", k as f64 * 1e-3),
            )
            .unwrap();
            std::fs::write(run.join(format!("fluid/checkpoint/step_{k:09}.bin")), b"y").unwrap();
        }
        let p = resume::find(run, FluidSide::Native).unwrap();
        assert_eq!((p.step, p.time), (20, 0.02));
        resume::prune(run, FluidSide::Native, 20).unwrap();
        let left = |name: &str| run.join("dem/checkpoints").join(name).exists();
        assert!(!left("step_000000030.rank_0.bin") && !left("step_000000030.txt"));
        assert!(left("step_000000020.rank_1.bin") && left("step_000000020.txt"));
    }
}
