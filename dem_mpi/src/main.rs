//! `dem_mpi`: runs a DEM scene (the TOML the `dem` engine reads) on the ranks of an MPI job
//! (`mpirun -np R dem_mpi SCENE ...`). With one rank it is the `dem` engine itself. Prints a
//! summary (`key = value` lines) on rank 0 and optionally writes the final state.

use anyhow::{bail, Context, Result};
use clap::Parser;
use dem_mpi::checkpoint;
use dem_mpi::comm::Comm;
use dem_mpi::decomp::{axis_name, parse_shape, Decomp};
use dem_mpi::rank::{Options, RankSim};
use dem_mpi::series::Series;
use dem_mpi::state;
use std::path::PathBuf;
use std::time::Instant;

/// Command line of `dem_mpi`.
#[derive(Parser, Debug)]
#[command(about = "Runs a DEM scene on MPI ranks (slabs along one axis, or a grid of boxes)")]
struct Cli {
    /// The scene (TOML, DEM sections only).
    scene: PathBuf,
    /// Steps to run (default: the scene's duration over its time step).
    #[arg(long)]
    steps: Option<u64>,
    /// Axis normal to the cuts, x, y or z (default: the longest extent of the particles).
    #[arg(long)]
    axis: Option<char>,
    /// Initial cut positions, m, comma separated: along the axis, ranks - 1 values; with
    /// --grid, the cuts of each axis in turn, x's first (default: equal work).
    #[arg(long, value_delimiter = ',')]
    cuts: Option<Vec<f64>>,
    /// A grid of ranks PxxPyxPz (for example 2x2x1; their product the rank count) instead of
    /// slabs: planes cut every axis with more than one rank into layers of equal work.
    #[arg(long)]
    grid: Option<String>,
    /// Keep the cuts fixed instead of rebalancing them at every neighbour-list rebuild.
    #[arg(long)]
    no_rebalance: bool,
    /// Write the final state (ids, positions, velocities, angular velocities) here.
    #[arg(long)]
    state: Option<PathBuf>,
    /// Write the time series (the `dem` engine's timeseries.csv columns, summed over the
    /// ranks) here.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Write checkpoints here (one file per rank and `checkpoint.txt`): at the end, and every
    /// `--checkpoint-every` steps. Several ranks only.
    #[arg(long)]
    checkpoint_dir: Option<PathBuf>,
    /// Steps between checkpoints (with --checkpoint-dir; default: only at the end).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    checkpoint_every: Option<u64>,
    /// Write VTK snapshots of the whole bed here (`particles_step_K.vtk`, the format of
    /// `jetbed run`'s), at the start of a fresh run, every `[output] vtk_interval` of the
    /// scene (default a tenth of its duration; 0: none) and at the end. Several ranks only.
    #[arg(long)]
    vtk_dir: Option<PathBuf>,
    /// Resume from the checkpoint set in this folder (written by as many ranks), up to step
    /// --steps of the whole run (default: the scene's duration).
    #[arg(long)]
    resume: Option<PathBuf>,
}

fn main() {
    let universe = mpi::initialize().expect("MPI initialisation");
    let comm = Comm::new(universe.world());
    let rank = comm.rank;
    if let Err(e) = run(comm) {
        // Every rank fails together (set-up errors are the same on all ranks; a failed step is
        // agreed on by all): rank 0 reports, and a rank reports its own failed step.
        let msg = format!("{e:#}");
        if rank == 0 || (msg.starts_with("rank ") && !msg.ends_with("another rank failed")) {
            eprintln!("dem_mpi (rank {rank}): error: {msg}");
        }
        drop(universe);
        std::process::exit(2);
    }
}

fn run(comm: Comm) -> Result<()> {
    let cli = Cli::parse();
    let scene = dem::Scene::from_file(&cli.scene)
        .with_context(|| format!("reading scene {}", cli.scene.display()))?;
    // the scene's duration over the run's time step
    let steps_of = |dt: f64| {
        cli.steps
            .unwrap_or(((scene.simulation.duration / dt) - 1e-9).ceil().max(1.0) as u64)
    };
    if comm.size == 1
        && (cli.resume.is_some() || cli.checkpoint_dir.is_some() || cli.vtk_dir.is_some())
    {
        bail!("--resume, --checkpoint-dir and --vtk-dir need several ranks; on one rank run `jetbed run` (its checkpoints resume bitwise, it writes the snapshots)");
    }
    if cli.checkpoint_every.is_some() && cli.checkpoint_dir.is_none() {
        bail!("--checkpoint-every needs --checkpoint-dir (where the checkpoints go)");
    }
    let opts = options(&cli, comm.size)?;
    if comm.size == 1 {
        let sim = scene.build()?;
        let steps = steps_of(sim.dt);
        return run_one_rank(&cli, &scene, sim, steps);
    }
    let scene_text = std::fs::read_to_string(&cli.scene)
        .with_context(|| format!("reading scene {}", cli.scene.display()))?;
    let mut rs = match &cli.resume {
        Some(dir) => {
            let files = checkpoint::SetFiles::program(dir);
            match checkpoint::load(&comm, &files, checkpoint::same_scene(&scene_text))? {
                checkpoint::Loaded::Own(state) => RankSim::from_state(state, comm),
                checkpoint::Loaded::Gathered { sim, map, .. } => {
                    RankSim::redistributed(sim, &map, comm, &opts)?
                }
            }
        }
        // every rank builds its own box's particles only
        None => dem_mpi::start::start(&scene, comm, &opts, |_| {})?,
    };
    let steps = steps_of(rs.sim.dt);
    let n = rs.comm().sum_u64(&[rs.owned() as u64])[0];
    let first = rs.sim.step;
    if first > steps {
        bail!("--steps {steps}: the checkpoint is at step {first} already; allowed: --steps >= {first}");
    }
    let mut series = Series::open(cli.csv.as_deref(), rs.rank() == 0, &scene, &rs.sim)?;
    let snapshots = Snapshots::new(cli.vtk_dir.as_deref(), &scene, rs.sim.dt, steps, n)?;
    if first == 0 {
        snapshots.after_step(&rs, 0)?;
    }
    rs.comm().barrier();
    let start = rs.traffic;
    let t0 = Instant::now();
    for k in first..steps {
        rs.step()?;
        series.after_step(&rs.sim, k + 1 == steps)?;
        snapshots.after_step(&rs, k + 1)?;
        if let (Some(dir), Some(every)) = (&cli.checkpoint_dir, cli.checkpoint_every) {
            if (k + 1) % every == 0 && k + 1 < steps {
                save(&rs, dir, &scene_text)?;
            }
        }
    }
    if let Some(dir) = &cli.checkpoint_dir {
        save(&rs, dir, &scene_text)?;
    }
    let steps = steps - first;
    let wall = rs.comm().max(t0.elapsed().as_secs_f64());
    let t = rs.traffic;
    let totals = rs.comm().sum_u64(&[
        t.ghost_bytes - start.ghost_bytes,
        t.migrant_bytes - start.migrant_bytes,
        t.migrants - start.migrants,
        t.migrant_active_histories - start.migrant_active_histories,
    ]);
    let owned = rs.comm().sum_u64(&[rs.owned() as u64]);
    // the busiest rank's share: bytes sent per step, ghosts held (at the end)
    let ghosts = (rs.sim.particles.len() - rs.owned()) as f64;
    let rank_max = rs.comm().max_each(&[
        (t.ghost_bytes - start.ghost_bytes) as f64,
        (t.migrant_bytes - start.migrant_bytes) as f64,
        ghosts,
    ]);
    let msg_s = t.message_seconds - start.message_seconds;
    let msg_max = rs.comm().max(msg_s);
    let msg_min = rs.comm().min(msg_s);
    let force_s = rs.sim.times.contacts + rs.sim.times.walls;
    let (force_min, force_max) = (rs.comm().min(force_s), rs.comm().max(force_s));
    // the whole bed on rank 0 only when it is to be written (7.4M rows: 0.6 GB)
    let rows = match cli.state {
        Some(_) => rs.gather_rows(),
        None => Vec::new(),
    };
    if rs.rank() == 0 {
        let gathered = cli.state.is_none() || rows.len() as u64 == n;
        if !gathered || owned[0] != n {
            bail!(
                "{} particles at the end ({} gathered), {n} at the start",
                owned[0],
                rows.len()
            );
        }
        let per_step = |b: u64| format!("{:.1}", b as f64 / steps.max(1) as f64);
        summary(&[
            ("ranks", rs.comm().size.to_string()),
            ("particles", n.to_string()),
            ("steps", steps.to_string()),
            ("wall_s", format!("{wall:.4}")),
            (
                "particle_steps_per_s",
                format!("{:.4e}", (n * steps) as f64 / wall),
            ),
            ("bytes_per_step", per_step(totals[0] + totals[1])),
            ("ghost_bytes_per_step", per_step(totals[0])),
            ("migrant_bytes_per_step", per_step(totals[1])),
            (
                "rank_max_ghost_bytes_per_step",
                per_step(rank_max[0] as u64),
            ),
            (
                "rank_max_migrant_bytes_per_step",
                per_step(rank_max[1] as u64),
            ),
            ("rank_max_ghosts", format!("{}", rank_max[2] as u64)),
            ("ghost_width_m", format!("{:.6e}", rs.ghost_width())),
            ("message_s_min_max", format!("{msg_min:.4} {msg_max:.4}")),
            (
                "force_pass_s_min_max",
                format!("{force_min:.4} {force_max:.4}"),
            ),
            ("migrants", totals[2].to_string()),
            ("migrant_active_histories", totals[3].to_string()),
            (
                "redistributions",
                (t.redistributions - start.redistributions).to_string(),
            ),
        ]);
        decomposition_summary(&rs.decomp);
        if let Some(path) = &cli.state {
            state::write(path, &rows)?;
        }
    }
    Ok(())
}

/// Where and when the VTK snapshots of a run go (`--vtk-dir`).
struct Snapshots<'a> {
    dir: Option<&'a std::path::Path>,
    every: Option<u64>,
    last: u64,
    n: u64,
}

impl<'a> Snapshots<'a> {
    /// The snapshots into `dir` of a run of `scene` at step `dt` (s) to step `last`, of `n`
    /// particles; the folder is made.
    fn new(
        dir: Option<&'a std::path::Path>,
        scene: &dem::Scene,
        dt: f64,
        last: u64,
        n: u64,
    ) -> Result<Self> {
        if let Some(d) = dir {
            std::fs::create_dir_all(d).with_context(|| format!("creating {}", d.display()))?;
        }
        Ok(Snapshots {
            dir,
            every: dem::run::snapshot_every(scene, dt),
            last,
            n,
        })
    }

    /// After step `s`: the snapshot, when one is due. Collective.
    fn after_step(&self, rs: &RankSim, s: u64) -> Result<()> {
        let (Some(dir), Some(every)) = (self.dir, self.every) else {
            return Ok(());
        };
        if s.is_multiple_of(every) || s == self.last {
            let path = dir.join(format!("particles_step_{s:09}.vtk"));
            dem_mpi::snapshot::write_vtk(rs, &path, self.n as usize)?;
        }
        Ok(())
    }
}

/// The decomposition the command line asks for, checked against the run's `ranks`.
fn options(cli: &Cli, ranks: usize) -> Result<Options> {
    let axis = match cli.axis {
        None => None,
        Some(c @ ('x' | 'y' | 'z')) => Some(c as usize - 'x' as usize),
        Some(c) => bail!("--axis is {c:?}; allowed: x, y or z"),
    };
    let grid = cli.grid.as_deref().map(parse_shape).transpose()?;
    if ranks == 1 {
        if let Some(g) = grid.filter(|g| *g != [1, 1, 1]) {
            bail!("--grid {g:?} has {} ranks but the run has 1; allowed: a grid whose product is the rank count", g.iter().product::<usize>());
        }
        if let Some(c) = cli.cuts.as_ref().filter(|c| !c.is_empty()) {
            bail!(
                "--cuts has {} values; allowed: exactly ranks - 1 = 0",
                c.len()
            );
        }
    }
    Ok(Options {
        axis,
        cuts: cli.cuts.clone(),
        grid,
        rebalance: !cli.no_rebalance,
    })
}

/// Today's engine on one rank (no MPI traffic): `steps` steps of `sim`, the summary, and the
/// final state if asked.
fn run_one_rank(cli: &Cli, scene: &dem::Scene, mut sim: dem::Simulation, steps: u64) -> Result<()> {
    let n = sim.particles.len() as u64;
    let mut series = Series::open(cli.csv.as_deref(), true, scene, &sim)?;
    let t0 = Instant::now();
    for k in 0..steps {
        sim.step()?;
        series.after_step(&sim, k + 1 == steps)?;
    }
    let wall = t0.elapsed().as_secs_f64();
    summary(&[
        ("ranks", "1".into()),
        ("particles", n.to_string()),
        ("steps", steps.to_string()),
        ("wall_s", format!("{wall:.4}")),
        (
            "particle_steps_per_s",
            format!("{:.4e}", (n * steps) as f64 / wall),
        ),
        ("bytes_per_step", "0".into()),
    ]);
    if let Some(path) = &cli.state {
        state::write(path, &state::rows(&sim.particles, &[]))?;
    }
    Ok(())
}

/// The summary's lines for the boxes: `axis` and `cuts` for slabs; `grid` and the cuts along
/// each cut axis (`cuts_x`, ...) for a grid.
fn decomposition_summary(d: &Decomp) {
    if d.is_slabs() {
        summary(&[
            ("axis", axis_name(d.axis).to_string()),
            ("cuts", format!("{:?}", d.slab_cuts())),
        ]);
        return;
    }
    let [px, py, pz] = d.shape;
    summary(&[("grid", format!("{px}x{py}x{pz}"))]);
    for a in d.cut_axes() {
        println!("cuts_{} = {:?}", axis_name(a), d.cuts[a]);
    }
}

fn summary(items: &[(&str, String)]) {
    for (k, v) in items {
        println!("{k} = {v}");
    }
}

/// A checkpoint set of `rs` in `dir` (each replaces the last), recording the DEM step and time.
fn save(rs: &RankSim, dir: &std::path::Path, scene_text: &str) -> Result<()> {
    let files = checkpoint::SetFiles::program(dir);
    let record = checkpoint::dem_record(&rs.sim);
    checkpoint::save(rs.comm(), &files, &rs.to_state(scene_text), &record)
}
