//! `dem_mpi_coupled`: the DEM side of a coupled run on the ranks of an MPI job
//! (`mpirun -np R dem_mpi_coupled SCENE --couple NAME --output DIR [--paired]`, started by
//! `jetbed couple SCENE --ranks R`). The ranks that own cells speak the coupling protocol with
//! the fluid side over shared-memory links exactly as the one-process DEM side does (the same
//! messages, on their cells): with `--paired` every rank on its box of cells (a slab of
//! layers, or with `--grid` a box of a grid of boxes) over channels `NAME_rR`, or with
//! `--paired-boxes FxxFyxFz` on the fluid side's boxes ([`dem_mpi::links`]), else rank 0 on the
//! whole grid over `NAME` ([`dem_mpi::coupled`]). It writes
//! `coupling.csv` and the front record `front.bin` (rank 0, [`dem_mpi::front`]), the step checkpoints of every rank at the scene's cadence and at
//! the end ([`dem_mpi::coupled_checkpoint`]: `checkpoints/step_K.rank_R.bin` + `step_K.txt`),
//! and, at the end, the whole bed gathered on rank 0 as `checkpoint.bin` (the final state for
//! the report, not a resume point) and `particles_final.vtk`. `--resume
//! OUT/checkpoints/step_K.txt` continues from fluid step K: bitwise on the rank count that
//! wrote the set, on another count cut anew ([`dem_mpi::rank::RankSim::redistributed`]). Any error
//! ends every rank (MPI_Abort) with the rank named.

use anyhow::{bail, Context, Result};
use clap::Parser;
use coupled_dem::checkpoint::CheckpointCtx;
use coupled_dem::record::{open_coupling_csv, write_row};
use coupled_dem::{
    allocate_fluid_forces, connect_shared_memory, CoupledSceneSpec, Exchange, ResumePoint,
};
use coupling::protocol::ErrorCode;
use coupling::window::{grid_box_owners, owner_boxes, owner_shape, pair_run_name, CellBox};
use coupling::FluidFieldsView;
use dem_mpi::comm::Comm;
use dem_mpi::coupled::{root_owns_all, RanksSide};
use dem_mpi::coupled_checkpoint::{self, StepCheckpoints};
use dem_mpi::decomp::parse_shape;
use dem_mpi::front::RanksFront;
use dem_mpi::gather::whole_on_root;
use dem_mpi::geometry::GridGeometry;
use dem_mpi::links::{FluidLinks, Order};
use dem_mpi::rank::{Options, RankSim};
use mpi::traits::*;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Command line of `dem_mpi_coupled`.
#[derive(Parser, Debug)]
#[command(about = "The DEM side of a coupled run on MPI ranks (rank 0 talks to the fluid side)")]
struct Cli {
    /// The coupled scene (TOML with [fluid] and [coupling]).
    scene: PathBuf,
    /// The coupled run's name (its channels' services).
    #[arg(long)]
    couple: String,
    /// Output folder (coupling.csv, checkpoints/, checkpoint.bin, particles_final.vtk).
    #[arg(long)]
    output: PathBuf,
    /// Continue from the step checkpoint set with this marker (OUT/checkpoints/step_K.txt),
    /// written by as many ranks of a run of this scene; the fluid side must resume at step K.
    #[arg(long)]
    resume: Option<PathBuf>,
    /// A fresh run of a scene with a `[start]` stage starts from this final checkpoint of the
    /// stage's run (`dem/checkpoint.bin`, written by one process; `jetbed couple` runs the
    /// stage first): every rank reads it and takes its box.
    #[arg(long)]
    start_from: Option<PathBuf>,
    /// Axis normal to the cuts, x, y or z (default: the longest extent of the particles).
    #[arg(long)]
    axis: Option<char>,
    /// A grid of ranks PxxPyxPz (their product the rank count) instead of slabs: the
    /// particles cut into boxes of equal work along each axis, and with `--paired` the grid's
    /// cells owned in a grid of equal boxes of the same shape
    /// (`coupling::window::owner_boxes`). Not with `--axis`.
    #[arg(long)]
    grid: Option<String>,
    /// Keep the cuts fixed (equal work at start) instead of rebalancing them at every
    /// neighbour-list rebuild.
    #[arg(long)]
    no_rebalance: bool,
    /// Every rank exchanges its own cells with the fluid side, over channels of its own
    /// (`NAME_rR`): equal blocks of layers along the grid's longer horizontal axis
    /// (`coupling::window::cut_axis`, which the particles are cut along too), or with `--grid`
    /// the equal boxes of that grid; the fluid side `fluid_native --paired-ranks R
    /// [--paired-grid G]` or R jetbedFoam processors decomposed to the same boxes
    /// (`generate_case.py --blocks`); without it rank 0 alone exchanges the whole grid over
    /// `NAME`.
    #[arg(long)]
    paired: bool,
    /// With `--paired`: the fluid side's boxes, when they are not the ranks' own: a grid
    /// FxxFyxFz of equal boxes (slabs along the cut axis are one such grid), box j exchanged
    /// over channels `NAME_rJ` by the rank `coupling::window::grid_box_owners` names (along
    /// each axis fluid layer j of F goes to the ranks' layer floor(j P / F), P the ranks'
    /// boxes along it: slabs along the cut axis, or `--grid`): with fewer boxes than ranks
    /// along an axis some ranks own none, with more a rank owns adjacent boxes, one session
    /// each.
    #[arg(long)]
    paired_boxes: Option<String>,
}

fn main() {
    let universe = mpi::initialize().expect("MPI initialisation");
    let world = universe.world();
    let comm = Comm::new(universe.world());
    let rank = comm.rank;
    if let Err(e) = run(comm) {
        eprintln!("dem_mpi_coupled (rank {rank}): error: {e:#}");
        // ends every rank: one that fails alone would leave the others waiting in a
        // collective
        world.abort(2);
    }
}

fn run(comm: Comm) -> Result<()> {
    let cli = Cli::parse();
    let ranks = comm.size;
    let mut startup = StartupTimes::new();
    let grid = rank_grid(&cli, ranks)?;
    let (mut links, owners) = connect_owner(&cli, &comm, grid)?;
    startup.lap("connect");
    let cs = CoupledSceneSpec::read(&cli.scene)?;
    startup.lap("read the scene");
    let coupling = cs.whole.coupling()?;
    let axis = match grid {
        Some(_) => None,
        None => slab_axis(&cli, cs.spec.counts)?,
    };
    let opts = Options {
        axis,
        cuts: None,
        grid,
        rebalance: !cli.no_rebalance,
    };
    let root = comm.rank == 0;
    if root {
        std::fs::create_dir_all(&cli.output)
            .with_context(|| format!("creating {}", cli.output.display()))?;
    }
    let (rs, start, n_total, dt_p_max) = start_or_resume(&cli, &cs, comm, &opts)?;
    startup.lap("this rank's particles, decomposition, ghosts, lists");
    let n = cs.spec.counts.iter().product::<usize>();
    let own = links.fractions();
    let geometry = GridGeometry::assemble(rs.comm(), &cs.spec, &owners, &own)?;
    let exchange = Exchange::new(coupling, cs.gas, cs.parcel, dt_p_max);
    startup.lap("coupling grid");
    let mut side = RanksSide::new(rs, exchange, geometry, owners, own)?;
    startup.lap("windows, first deposition");
    startup.report(side.rs.comm());
    let first_step = start.map_or(0, |r| r.fluid_step);
    let mut csv = match root {
        true => Some(open_coupling_csv(
            &cli.output.join("coupling.csv"),
            start.map(|_| first_step),
        )?),
        false => None,
    };
    let steps_cp = StepCheckpoints::new(&cli.output, &cs.text, coupling.checkpoint_every);
    let mut front = match coupling.front_record {
        Some(spec) => Some(RanksFront::open(
            side.rs.rank(),
            cs.whole.dem()?,
            &cli.scene,
            spec,
            &cli.output,
            start.map(|r| r.t),
        )?),
        None => None,
    };
    let (mut fluid_steps, mut t_done) = (first_step, start.map_or(0.0, |r| r.t));
    // DEM substeps and their wall time on this rank, for the figures line
    let (mut dem_steps, mut dem_s) = (0u64, 0.0f64);
    let t0 = Instant::now();
    loop {
        let tx = Instant::now();
        // the resume point is checked against the first step the fluid side sends
        let from = start.filter(|_| fluid_steps == first_step);
        let order = links.receive(side.rs.comm(), from, fluid_steps)?;
        let wait_s = tx.elapsed().as_secs_f64();
        let Order::Step { k, t, dt_f, gas } = order else {
            break;
        };
        // the owned cells' gas is freed once the windows have theirs (it is not needed in
        // the substeps and the deposition)
        let gas = side.gather_gas(&{ gas });
        let view = FluidFieldsView::new(side.window_cells(), &gas)?;
        let o = match side.step(&view, dt_f) {
            Ok(o) => o,
            Err(e) => {
                links.send_error(ErrorCode::Other, &format!("DEM side: {e:#}"));
                bail!("DEM side, fluid step {k}: {e:#}");
            }
        };
        dem_steps += o.substeps;
        dem_s += o.dem_s;
        let tx = Instant::now();
        links.send_dem_fields(k, t + dt_f, dt_f, side.owned_fields())?;
        fluid_steps += 1;
        t_done = t + dt_f;
        if let Some(f) = front.as_mut() {
            f.after_step(t_done, &side.rs.sim, side.rs.comm())?;
        }
        if let Some(c) = csv.as_mut() {
            let ex = o.deposit_s + tx.elapsed().as_secs_f64();
            write_row(c, k, t_done, dt_f, &o, ex, wait_s)?;
        }
        if steps_cp.due(fluid_steps) {
            // the coupling.csv rows before it are on disk (write_row flushes each), and so
            // must the front record's frames be
            if let Some(f) = front.as_mut() {
                f.flush()?;
            }
            steps_cp.save(&side.rs, fluid_steps, t_done)?;
        }
    }
    if let Some(f) = front.take() {
        f.finish()?;
    }
    if fluid_steps > first_step && !steps_cp.due(fluid_steps) {
        // the end, a resume point of a later extension as on one process
        steps_cp.save(&side.rs, fluid_steps, t_done)?;
    }
    let ranks = side.rs.comm().size;
    let t = side.rs.traffic;
    let moved = side.rs.comm().sum_u64(&[
        t.migrants,
        t.migrant_active_histories,
        side.exchanged_values(),
    ]);
    let coupled_steps = (fluid_steps - first_step).max(1);
    let figures = figures_line(&side, n_total, dem_steps, dem_s);
    let (cuts, window, redistributions) =
        (cuts_text(&side.rs.decomp), side.window(), t.redistributions);
    if let Some(sim) = whole_on_root(side.into_rank(), n_total)? {
        let ctx = CheckpointCtx {
            out: &cli.output,
            scene_text: &cs.text,
            every: coupling.checkpoint_every,
        };
        ctx.save(&sim, fluid_steps, t_done, false)?;
        dem::output::write_vtk(&cli.output.join("particles_final.vtk"), &sim)?;
        eprintln!(
            "DEM side on {ranks} ranks: fluid steps {first_step}..{fluid_steps}, {n_total} particles, {:.2} s; {} migrants ({} with contact histories), {} redistributions, {}; coupling exchange between the ranks {:.4e} bytes per fluid step (grid {n} cells; rank 0's window {:?})",
            t0.elapsed().as_secs_f64(),
            moved[0],
            moved[1],
            redistributions,
            cuts,
            8.0 * moved[2] as f64 / coupled_steps as f64,
            window
        );
        // the launcher's report reads this line (as the one-process side's) from dem.log; on
        // the same stream as the line above, so that mpirun's forwarding of the two streams
        // cannot interleave them
        eprintln!("{figures}");
    }
    Ok(())
}

/// The final cuts of the particles' boxes, for the end line: the slabs' axis and cuts, or the
/// grid's shape and the cuts of each axis it cuts (m).
fn cuts_text(d: &dem_mpi::decomp::Decomp) -> String {
    use dem_mpi::decomp::axis_name;
    if d.is_slabs() {
        return format!("cuts along {} {:?}", axis_name(d.axis), d.slab_cuts());
    }
    let [px, py, pz] = d.shape;
    let axes: Vec<String> = d
        .cut_axes()
        .map(|a| format!("{} {:?}", axis_name(a), d.cuts[a]))
        .collect();
    format!("grid {px}x{py}x{pz}, cuts {}", axes.join(", "))
}

/// The wall time of each start-up stage on this rank.
struct StartupTimes {
    lap: Instant,
    stages: Vec<(&'static str, f64)>,
}

impl StartupTimes {
    fn new() -> Self {
        StartupTimes {
            lap: Instant::now(),
            stages: Vec::new(),
        }
    }

    /// Ends stage `name` now.
    fn lap(&mut self, name: &'static str) {
        self.stages.push((name, self.lap.elapsed().as_secs_f64()));
        self.lap = Instant::now();
    }

    /// Prints on rank 0 each stage's longest time over the ranks (s), with peak memory so
    /// far (the largest rank's VmHWM). Collective.
    fn report(&self, comm: &Comm) {
        let times: Vec<String> = self
            .stages
            .iter()
            .map(|(name, s)| format!("{name} {:.2} s", comm.max(*s)))
            .collect();
        let peak = comm.max(coupled_dem::memory::peak_rss_bytes() as f64);
        if comm.rank == 0 {
            eprintln!(
                "DEM start-up on {} ranks (longest rank per stage): {}; largest rank's peak memory so far {:.3e} bytes",
                comm.size,
                times.join(", "),
                peak
            );
        }
    }
}

/// The `DEM side figures` line of a run of `n_total` particles whose rank 0 took `dem_steps`
/// substeps in `dem_s` s: throughput and the ranks' peak memory (summed, and the largest).
/// Collective.
fn figures_line(side: &RanksSide, n_total: usize, dem_steps: u64, dem_s: f64) -> String {
    let comm = side.rs.comm();
    let peak = coupled_dem::memory::peak_rss_bytes();
    let peak_sum = comm.sum_u64(&[peak])[0];
    let peak_max = comm.max(peak as f64);
    format!(
        "DEM side figures: particles {n_total}, particle_steps_per_s {:.4e} (DEM substeps only, rank 0's wall time), peak_rss_bytes_per_particle {:.0} (all {} ranks' peaks summed), rank_peak_rss_bytes_max {peak_max:.0}",
        n_total as f64 * dem_steps as f64 / dem_s.max(1e-12),
        peak_sum as f64 / n_total.max(1) as f64,
        comm.size
    )
}

/// The shape of `--grid` (its product `ranks`), refused with `--axis`; `None`: slabs.
fn rank_grid(cli: &Cli, ranks: usize) -> Result<Option<[usize; 3]>> {
    let Some(text) = &cli.grid else {
        return Ok(None);
    };
    let g = parse_shape(text)?;
    if cli.axis.is_some() {
        bail!("--grid with --axis: allowed one of them (--axis cuts slabs)");
    }
    if g.iter().product::<usize>() != ranks {
        bail!(
            "--grid {text} has {} ranks but the run has {ranks}; allowed: a grid whose product is the rank count",
            g.iter().product::<usize>()
        );
    }
    Ok(Some(g))
}

/// The axis the particles are cut along: `--axis`, and with `--paired` the grid's cut axis
/// (the fluid side's blocks of cells lie along it) for a grid of `counts` cells; `None`:
/// the particles' longest extent.
fn slab_axis(cli: &Cli, counts: [usize; 3]) -> Result<Option<usize>> {
    let axis = match cli.axis {
        None => None,
        Some(c @ ('x' | 'y' | 'z')) => Some(c as usize - 'x' as usize),
        Some(c) => bail!("--axis is {c:?}; allowed: x, y or z"),
    };
    if !cli.paired {
        return Ok(axis);
    }
    let cut = coupling::window::cut_axis(counts);
    if axis.is_some_and(|a| a != cut) {
        bail!("--axis with --paired: allowed only the grid's cut axis {} (the fluid side's blocks of cells lie along it)", ['x', 'y', 'z'][cut]);
    }
    Ok(Some(cut))
}

/// This rank's sessions with the fluid side, when it owns cells (every rank, or with
/// `--paired-boxes` the owners of the fluid side's boxes, with `--paired`; else rank 0),
/// opened before the scene is built: a bed of millions of beads takes minutes on a rank, and
/// the sessions' heartbeats keep the fluid side waiting meanwhile. Returned with the cells
/// every rank owns ([`owners_of`], the ranks' grid `grid`).
fn connect_owner(
    cli: &Cli,
    comm: &Comm,
    grid: Option<[usize; 3]>,
) -> Result<(FluidLinks, Vec<CellBox>)> {
    let whole = scene::Scene::from_file(&cli.scene)
        .with_context(|| format!("reading {}", cli.scene.display()))?;
    let spec = coupled_dem::run::grid_spec(&whole)?;
    let (owners, fluid) = owners_of(cli, grid, spec.counts, comm.size)?;
    let mut parts = Vec::new();
    for (j, (b, r)) in fluid.iter().enumerate() {
        if *r != comm.rank {
            continue;
        }
        let name = match cli.paired {
            true => pair_run_name(&cli.couple, j),
            false => cli.couple.clone(),
        };
        parts.push((*b, connect_shared_memory(&name)(&b.spec_of(&spec))?));
    }
    Ok((FluidLinks::new(owners[comm.rank], parts), owners))
}

/// The fluid side's boxes of cells, each with the DEM rank that exchanges it.
type FluidBoxes = Vec<(CellBox, usize)>;

/// The cells each of `ranks` ranks owns of a grid of `counts` cells, and the fluid side's
/// boxes with the rank that exchanges each: where the ranks pair with the fluid side
/// (`--paired`), the boxes of the grid of owners (slabs along the cut axis, or the ranks'
/// `grid`'s shape), one per rank, or with `--paired-boxes` the fluid side's own boxes owned
/// as [`grid_box_owners`] says (a rank's box the hull of its fluid boxes, which make one
/// box); else the whole grid on rank 0.
fn owners_of(
    cli: &Cli,
    grid: Option<[usize; 3]>,
    counts: [usize; 3],
    ranks: usize,
) -> Result<(Vec<CellBox>, FluidBoxes)> {
    if !cli.paired {
        return Ok((
            root_owns_all(counts, ranks),
            vec![(CellBox::whole(counts), 0)],
        ));
    }
    let shape = owner_shape(counts, ranks, grid)?;
    let fluid_shape = match &cli.paired_boxes {
        None => shape,
        Some(text) => parse_shape(text).with_context(|| format!("--paired-boxes {text}"))?,
    };
    let fluid = owner_boxes(counts, fluid_shape);
    let by = grid_box_owners(fluid_shape, shape);
    let mut owners = vec![CellBox::default(); ranks];
    for (b, &r) in fluid.iter().zip(&by) {
        // a rank's boxes are adjacent along every axis: its box is their hull
        owners[r] = match owners[r].is_empty() {
            true => *b,
            false => CellBox {
                lo: std::array::from_fn(|a| owners[r].lo[a].min(b.lo[a])),
                hi: std::array::from_fn(|a| owners[r].hi[a].max(b.hi[a])),
            },
        };
    }
    Ok((owners, fluid.into_iter().zip(by).collect()))
}

/// This rank's part of the run: resumed from `cli.resume`, started from the final state of
/// the scene's start-up stage (`cli.start_from`, read whole by every rank and cut into boxes
/// as a one-process run that moves onto ranks is), or started from the scene (each rank
/// building its own particles only), with the fluid step it resumes at, the scene's particle
/// count and its DEM step bound (a checkpoint's `sim.dt` is the last subcycle's). Collective.
fn start_or_resume(
    cli: &Cli,
    cs: &CoupledSceneSpec,
    comm: Comm,
    opts: &Options,
) -> Result<(RankSim, Option<ResumePoint>, usize, f64)> {
    let scene = cs.whole.dem()?;
    // the whole insertion's count and step bound, without holding it
    let whole_insertion = || -> Result<(usize, f64)> {
        let bounds = scene.each_inserted(|_| {})?;
        Ok((bounds.count, scene.run_time_step(&bounds)?.0))
    };
    Ok(match &cli.resume {
        Some(marker) => {
            let (n_total, dt_p_max) = whole_insertion()?;
            let on = (cs.text.as_str(), scene, cli.scene.as_path());
            let (rs, rp) = coupled_checkpoint::resume(marker, comm, on, n_total, opts)?;
            (rs, Some(rp), n_total, dt_p_max)
        }
        None if cs.whole.start.is_some() || cli.start_from.is_some() => {
            let (n_total, dt_p_max) = whole_insertion()?;
            let rs = from_stage(cli, cs, n_total, comm, opts)?;
            (rs, None, n_total, dt_p_max)
        }
        None => {
            let rs = dem_mpi::start::start(scene, comm, opts, |sim| {
                allocate_fluid_forces(&mut sim.particles)
            })?;
            let n_total = rs.comm().sum_u64(&[rs.owned() as u64])[0] as usize;
            let dt_p_max = rs.sim.dt;
            (rs, None, n_total, dt_p_max)
        }
    })
}

/// This rank's part of the final state of the scene's start-up stage (`cli.start_from`, of
/// `n_total` particles): every rank reads it whole, and it is cut into boxes as a one-process
/// run that moves onto ranks is. Collective.
fn from_stage(
    cli: &Cli,
    cs: &CoupledSceneSpec,
    n_total: usize,
    comm: Comm,
    opts: &Options,
) -> Result<RankSim> {
    let staged = coupled_dem::run::stage_start(
        &cs.whole,
        cli.start_from.as_deref(),
        &cli.scene,
        n_total,
        &cs.whole.dem()?.frozen,
    )?;
    let mut sim = staged.expect("a scene with a [start] stage");
    allocate_fluid_forces(&mut sim.particles);
    let map = dem_mpi::history::collect(&sim.particles, &sim.neighbours, &[]);
    if comm.rank == 0 {
        eprintln!(
            "DEM side: starting from the stage's final state {}; cutting it for {} ranks",
            cli.start_from.as_deref().unwrap_or(Path::new("")).display(),
            comm.size
        );
    }
    RankSim::redistributed(sim, &map, comm, opts)
}
