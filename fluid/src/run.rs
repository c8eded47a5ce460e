//! The fluid process: builds the solver from a case, and either runs coupled as the fluid side
//! of the coupling protocol (coupling/PROTOCOL.md: the fluid leads; HELLO with the grid and the
//! fluid fractions; per step it sends u_g and grad p at t_k with dt_f, receives eps_g, beta and
//! beta*u_p for t_k + dt_f and advances) or standalone with the case's fixed particle phase.
//! Writes monitors (CSV), VTK fields and checkpoints; resumes from a checkpoint.

use crate::case::CaseSolver;
use crate::error::{FluidError, Result};
use crate::monitors::{MonitorFiles, Monitors};
use crate::output::{read_checkpoint, write_checkpoint, write_vtk};
use crate::solver::{ParticleFields, Solver};
use coupling::protocol::ErrorCode;
use coupling::transport::Channel;
use coupling::window::{self, CellBox};
use coupling::{CouplingGrid, Incoming, Link, Session, SessionConfig};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// How to run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Scene / case file with a `[fluid]` table.
    pub case: PathBuf,
    /// Output folder (monitors/, vtk/, checkpoint/).
    pub out: PathBuf,
    /// Coupling run name; `None` runs standalone with `[fluid.fixed_bed]` (or eps_g = 1).
    pub run: Option<String>,
    /// Checkpoint to resume from (in a coupled run: the step checkpoint of the step K the DEM
    /// side resumes from; the step counter sent to it continues at K).
    pub resume: Option<PathBuf>,
    /// Stop after this many steps (default: run to the case's end_time).
    pub max_steps: Option<u64>,
    /// Silence from the DEM side after which the run stops (default 3 s, reported within 5 s).
    pub peer_timeout: Duration,
    /// DEM ranks that each exchange their own cells (the boxes of
    /// [`coupling::window::owner_boxes`]: equal blocks of layers along the grid's longer
    /// horizontal axis, or the grid of boxes `paired_grid`), each over channels of its own
    /// (`NAME_rR`); 1: one DEM side exchanging the whole grid over `NAME`.
    pub paired_ranks: usize,
    /// The grid of boxes (owners along x, y, z; product `paired_ranks`) the paired DEM ranks'
    /// cells are cut into (`dem_mpi_coupled --paired --grid`); `None`: slabs.
    pub paired_grid: Option<[usize; 3]>,
}

/// One DEM partner of a coupled run: the cells of the grid it exchanges and its session.
pub struct Part<L: Link> {
    /// The partner's cells.
    pub cells: CellBox,
    /// The session with it.
    pub session: Session<L>,
}

/// What a run did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSummary {
    /// Steps done in this run.
    pub steps: u64,
    /// Final time (s).
    pub t: f64,
    /// Wall time (s).
    pub wall_s: f64,
    /// Grid cells times steps per wall second.
    pub cell_steps_per_s: f64,
    /// The solver's phase times and iteration counts over its life (this run and, after a
    /// resume, only this process's steps).
    pub phases: crate::profile::PhaseTimes,
}

fn latest_checkpoint_path(out: &Path) -> PathBuf {
    out.join("checkpoint").join("latest.bin")
}

/// Path of the step-numbered checkpoint after `step` fluid steps under output folder `out`
/// (`checkpoint/step_K.bin`, [`coupling::checkpoints::step_stem`]), as a coupled run writes them.
pub fn step_checkpoint_path(out: &Path, step: u64) -> PathBuf {
    out.join("checkpoint")
        .join(format!("{}.bin", coupling::checkpoints::step_stem(step)))
}

/// Runs the fluid process.
///
/// # Errors
/// Case, solver, output and coupling errors ([`FluidError`]); on a solver failure in a coupled
/// run the DEM side is sent an ERROR with the text, and the message names the last checkpoint.
pub fn run(opts: &RunOptions) -> Result<RunSummary> {
    run_parts(opts, |solver| connect(opts, solver))
}

/// As [`run`], with the coupling session opened by `connect` on the built solver (`Ok(None)`:
/// standalone). [`run`] connects over shared memory when `opts.run` names a coupled run; a
/// caller that runs both sides in one process passes a session over the in-process link
/// ([`coupling::LocalLink`], [`handshake_in_process`]).
///
/// # Errors
/// As [`run`].
pub fn run_with<L: Link>(
    opts: &RunOptions,
    connect: impl FnOnce(&Solver) -> Result<Option<Session<L>>>,
) -> Result<RunSummary> {
    run_parts(opts, |solver| {
        let whole = CellBox::whole(solver.geom.counts);
        Ok(connect(solver)?
            .map(|session| Part {
                cells: whole,
                session,
            })
            .into_iter()
            .collect())
    })
}

/// As [`run_with`], with the DEM partners (none: standalone) that `connect` opens.
fn run_parts<L: Link>(
    opts: &RunOptions,
    connect: impl FnOnce(&Solver) -> Result<Vec<Part<L>>>,
) -> Result<RunSummary> {
    let scene = scene::Scene::from_file(&opts.case)?;
    let case = scene.fluid()?.clone();
    let mut solver = case.build()?;
    let n = solver.geom.n_cells();
    if let Some(r) = &opts.resume {
        read_checkpoint(&mut solver, r)?;
        eprintln!(
            "fluid: resumed from {} at step {} t = {:.6e} s",
            r.display(),
            solver.state.step,
            solver.state.t
        );
    }
    let tap_y = case.tap_elevation();
    let jets = !solver.boundaries.patches.is_empty() || !solver.boundaries.wall_inflows.is_empty();
    let mon = Monitors::new(&solver, tap_y);
    let resume_t = opts.resume.as_ref().map(|_| solver.state.t);
    let mut files = MonitorFiles::open(&opts.out, mon, jets, resume_t)?;
    let write_interval = case.write_interval();
    let mut next_write =
        (solver.state.t / write_interval).floor() * write_interval + write_interval;
    let ckpt_path = latest_checkpoint_path(&opts.out);
    let start = Instant::now();
    let start_step = solver.state.step;
    let fixed = case.fixed_bed.clone();
    let mut parts = connect(&solver)?;
    let coupled = !parts.is_empty();
    let mut assembled = Vec::new();
    // Coupled: the DEM side's `[coupling] checkpoint_every`, so both sides have checkpoints
    // of the same fluid steps to resume from; standalone: `[fluid.native] checkpoint_every`.
    let ckpt_every = if coupled {
        scene.coupled_checkpoint_every()
    } else {
        case.native_checkpoint_every()
    };
    let (fe, fb, fu) = standalone_fields(fixed.as_ref(), n);
    if !coupled && opts.resume.is_none() {
        solver.set_eps(&fe)?;
    }
    let mut first = opts.resume.is_none();
    let end = case.end_time;
    let stall_at = crate::fault::stall_step();
    loop {
        crate::fault::stall_if_asked(stall_at, solver.state.step);
        let done_steps = solver.state.step - start_step;
        if solver.state.t >= end * (1.0 - 1e-12) || opts.max_steps.is_some_and(|m| done_steps >= m)
        {
            break;
        }
        let mut dt = solver.stable_dt();
        if solver.state.t + dt > end {
            dt = (end - solver.state.t).max(1e-15);
        }
        if let Some(r) = &case.inlet_ramp {
            // the inflow of the step's end time (the projection imposes it at t + dt)
            let u = r.velocity(solver.state.t + dt, case.superficial_velocity);
            solver.set_side_inflow(1, 0, u)?;
        }
        let result = match parts.as_mut_slice() {
            [one] if one.cells == CellBox::whole(solver.geom.counts) => {
                coupled_step(&mut one.session, &mut solver, dt, first)
            }
            [] => {
                let pf = ParticleFields {
                    eps_g: &fe,
                    beta: &fb,
                    beta_up: [&fu[0], &fu[1], &fu[2]],
                };
                solver.step(dt, &pf).map(|_| true)
            }
            several => paired_step(several, &mut assembled, &mut solver, dt, first),
        };
        match result {
            Ok(true) => {}
            Ok(false) => {
                eprintln!(
                    "fluid: the DEM side shut down after step {}",
                    solver.state.step
                );
                return Ok(summary(&solver, start_step, start));
            }
            Err(e) => {
                let text = format!(
                    "fluid failed at step {} (t = {:.6e} s): {e}; last checkpoint: {}",
                    solver.state.step,
                    solver.state.t,
                    if ckpt_path.exists() {
                        ckpt_path.display().to_string()
                    } else {
                        "none".into()
                    }
                );
                if !matches!(e, FluidError::Coupling(_)) {
                    for p in parts.iter_mut() {
                        p.session.send_error(ErrorCode::Other, &text);
                    }
                }
                eprintln!("{text}");
                return Err(e);
            }
        }
        first = false;
        files.write(&solver)?;
        if solver.state.t >= next_write * (1.0 - 1e-9) {
            let p = opts
                .out
                .join("vtk")
                .join(format!("fluid_{:08}.vtk", solver.state.step));
            write_vtk(&solver, &p)?;
            next_write += write_interval;
        }
        if solver.state.step % ckpt_every == 0 {
            write_checkpoint(&solver, &ckpt_path)?;
            if coupled {
                write_step_checkpoint(&solver, &opts.out, ckpt_every)?;
            }
        }
    }
    write_checkpoint(&solver, &ckpt_path)?;
    if coupled {
        write_step_checkpoint(&solver, &opts.out, ckpt_every)?;
    }
    for p in parts.iter_mut() {
        p.session.shutdown()?;
    }
    Ok(summary(&solver, start_step, start))
}

/// The coupling sessions of a coupled run (`opts.run`), connected as the fluid side on the
/// solver's grid: one on the whole grid, or one per DEM rank on its box of cells
/// (`opts.paired_ranks` above 1); none for a standalone run.
fn connect(opts: &RunOptions, solver: &Solver) -> Result<Vec<Part<Channel>>> {
    let Some(r) = &opts.run else {
        return Ok(Vec::new());
    };
    let grid = coupling_grid(solver)?;
    let n = solver.geom.n_cells();
    let config = |name: &str| {
        let mut cfg = SessionConfig::new(name);
        cfg.peer_timeout = opts.peer_timeout;
        cfg
    };
    if opts.paired_ranks <= 1 {
        let session = Session::connect_fluid(&config(r), &grid)?;
        eprintln!("fluid: connected as the fluid side of run '{r}', {n} cells");
        return Ok(vec![Part {
            cells: CellBox::whole(grid.counts()),
            session,
        }]);
    }
    let counts = grid.counts();
    let shape = window::owner_shape(counts, opts.paired_ranks, opts.paired_grid)?;
    let mut parts = Vec::new();
    for (rank, cells) in window::owner_boxes(counts, shape)
        .into_iter()
        .enumerate()
        .filter(|(_, b)| !b.is_empty())
    {
        let own = window::grid_of(&grid, &cells)?;
        let name = window::pair_run_name(r, rank);
        let session = Session::connect_fluid(&config(&name), &own)?;
        eprintln!(
            "fluid: connected to DEM rank {rank} as '{name}', cells {:?}..{:?} ({} cells)",
            cells.lo,
            cells.hi,
            own.n_cells()
        );
        parts.push(Part { cells, session });
    }
    Ok(parts)
}

/// The coupling grid of `solver`: its cells and their fluid fractions.
///
/// # Errors
/// When the grid is not a valid coupling grid.
pub fn coupling_grid(solver: &Solver) -> Result<CouplingGrid> {
    Ok(CouplingGrid::new(
        solver.geom.origin,
        solver.geom.dx,
        solver.geom.counts,
        solver.geom.kappa.clone(),
    )?)
}

/// The fluid side's session over an open in-process link end (the fluid end of
/// [`coupling::LocalLink::pair`]), for [`run_with`].
///
/// # Errors
/// As the handshake ([`Session::handshake_fluid`]).
pub fn handshake_in_process(
    end: coupling::LocalLink,
    solver: &Solver,
) -> Result<Option<Session<coupling::LocalLink>>> {
    let grid = coupling_grid(solver)?;
    let s = Session::handshake_fluid(end, coupling::protocol::PROTOCOL_VERSION, &grid)?;
    Ok(Some(s))
}

/// Standalone particle fields of `n` cells: eps_g, beta and beta u_p of the case's fixed bed,
/// or none (eps_g = 1, beta = 0).
fn standalone_fields(
    fixed: Option<&scene::fluid::FixedBedCase>,
    n: usize,
) -> (Vec<f64>, Vec<f64>, [Vec<f64>; 3]) {
    match fixed {
        Some(f) => (
            vec![f.eps_g; n],
            vec![f.beta; n],
            [
                vec![f.beta * f.u_p[0]; n],
                vec![f.beta * f.u_p[1]; n],
                vec![f.beta * f.u_p[2]; n],
            ],
        ),
        None => (
            vec![1.0; n],
            vec![0.0; n],
            [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
        ),
    }
}

/// Writes `checkpoint/step_K.bin` of the current step K and prunes the older ones.
fn write_step_checkpoint(solver: &Solver, out: &Path, every: u64) -> Result<()> {
    let k = solver.state.step;
    if k == 0 {
        return Ok(());
    }
    let p = step_checkpoint_path(out, k);
    write_checkpoint(solver, &p)?;
    if let Some(d) = p.parent() {
        // the policy every side follows (coupling::checkpoints); a failed prune is retried
        // after the next write
        let _ = coupling::checkpoints::prune(d, every, k, &["bin"]);
    }
    Ok(())
}

fn summary(s: &Solver, start_step: u64, start: Instant) -> RunSummary {
    let steps = s.state.step - start_step;
    let wall = start.elapsed().as_secs_f64();
    RunSummary {
        steps,
        t: s.state.t,
        wall_s: wall,
        cell_steps_per_s: s.geom.n_cells() as f64 * steps as f64 / wall.max(1e-12),
        phases: s.phase_times,
    }
}

/// One coupled step: send u_g, grad p at t with dt, receive the particle fields, advance.
/// Returns `Ok(false)` if the DEM side shut down instead of answering.
fn coupled_step<L: Link>(
    sess: &mut Session<L>,
    solver: &mut Solver,
    dt: f64,
    first: bool,
) -> Result<bool> {
    let k = solver.state.step;
    let t = solver.state.t;
    let gp = [
        solver.pressure_gradient(0),
        solver.pressure_gradient(1),
        solver.pressure_gradient(2),
    ];
    {
        let mut l = sess.loan_step(k, t, dt)?;
        for c in 0..3 {
            l.append(&solver.state.u[c])?;
        }
        for g in &gp {
            l.append(g)?;
        }
        sess.send_step(l, k)?;
    }
    match sess.receive()? {
        Incoming::Step(m) => {
            check_echoed_dt(m.header.dt_f, dt, k)?;
            advance(solver, m.payload(), dt, first)
        }
        Incoming::Shutdown { .. } => Ok(false),
    }
}

/// One coupled step with several DEM partners, each exchanging its own cells: sends each the
/// gas of its cells, receives and assembles their particle fields into `assembled` (five
/// blocks of the whole grid, reused from step to step), advances. Returns `Ok(false)` if a
/// DEM partner shut down instead of answering.
fn paired_step<L: Link>(
    parts: &mut [Part<L>],
    assembled: &mut Vec<f64>,
    solver: &mut Solver,
    dt: f64,
    first: bool,
) -> Result<bool> {
    let (k, t) = (solver.state.step, solver.state.t);
    let counts = solver.geom.counts;
    let n = solver.geom.n_cells();
    let gp = [
        solver.pressure_gradient(0),
        solver.pressure_gradient(1),
        solver.pressure_gradient(2),
    ];
    for p in parts.iter() {
        let mut loan = p.session.loan_step(k, t, dt)?;
        for field in solver.state.u.iter().chain(gp.iter()) {
            for (start, len) in p.cells.runs(counts) {
                loan.append(&field[start..start + len])?;
            }
        }
        p.session.send_step(loan, k)?;
    }
    assembled.clear();
    assembled.resize(coupling::DEM_COMPONENTS * n, 0.0);
    for p in parts.iter_mut() {
        match p.session.receive()? {
            Incoming::Step(m) => {
                check_echoed_dt(m.header.dt_f, dt, k)?;
                p.cells.add_into(counts, m.payload(), assembled);
            }
            Incoming::Shutdown { .. } => return Ok(false),
        }
    }
    advance(solver, assembled, dt, first)
}

/// Advances `solver` by `dt` (s) with the DEM side's fields `f` (protocol layout: eps_g,
/// beta, beta u_p of every cell); on the `first` step the voidage is also the old one.
fn advance(solver: &mut Solver, f: &[f64], dt: f64, first: bool) -> Result<bool> {
    let n = solver.geom.n_cells();
    let pf = ParticleFields {
        eps_g: &f[..n],
        beta: &f[n..2 * n],
        beta_up: [&f[2 * n..3 * n], &f[3 * n..4 * n], &f[4 * n..5 * n]],
    };
    if first {
        // No earlier voidage: d(eps)/dt of the first step is taken as 0.
        solver.set_eps(pf.eps_g)?;
    }
    solver.step(dt, &pf)?;
    Ok(true)
}

/// The DEM side must echo the step length it was sent.
fn check_echoed_dt(echoed: f64, dt: f64, k: u64) -> Result<()> {
    if (echoed - dt).abs() > 1e-12 * dt {
        return Err(FluidError::Coupling(coupling::CouplingError::Protocol(
            format!("dem echoed dt_f = {echoed} for step {k}, fluid sent {dt}"),
        )));
    }
    Ok(())
}
