//! Benchmark commands: each prints `name: value` lines (figures, not pass/fail).

use anyhow::Result;
use clap::Subcommand;
pub(crate) use hcp::{dense_bed_of, hcp_bed, relaxed_hcp, HCP_BEADS};
use std::path::{Path, PathBuf};

mod hcp;
mod liggghts;
mod mpi;
mod mpi_model;
mod omissions;
mod openfoam;

/// What to benchmark.
#[derive(Subcommand)]
pub enum BenchCommand {
    /// DEM throughput on a bed of beads (a tiled box of N beads, the dense hcp bed of the
    /// LIGGGHTS comparison, or the full jet bed); prints the mean coordination and calls the
    /// state dense only at a coordination of at least 5.
    Dem {
        /// Beads in a box; with `--scene hcp` the beads of the hcp bed, widened in x and z
        /// beyond 100,000 (ignored with `--scene jetbed` and `--bed`).
        #[arg(long, default_value_t = 100_000)]
        particles: usize,
        /// `jetbed`: the full 7.4 million bead semicircular bed; `hcp`: the hcp bed of
        /// scenes/regression/dense_bed.toml (100,000 beads, or `--particles` on a floor widened
        /// to the same layers within one), relaxed as the LIGGGHTS comparison relaxes it.
        #[arg(long, conflicts_with = "bed")]
        scene: Option<String>,
        /// The settled packed bed of this scene (`jetbed bed SCENE`, seed 1, block 10 d: taken
        /// from its cache under target/beds/, or made and cached first), at the scene's law.
        #[arg(long)]
        bed: Option<PathBuf>,
        /// Worker threads.
        #[arg(long, default_value_t = 2)]
        threads: usize,
        /// Timed steps.
        #[arg(long, default_value_t = 200)]
        steps: u64,
        /// Particle-particle kernel: `lanes` (four contacts at a time in double precision, the
        /// default), `lanes_f32` (eight at a time in single precision for the default law; the
        /// exact law runs `lanes`), `scalar` (the reference), `both`: the same steps from the
        /// same state with `scalar` and `lanes`, alternating in rounds of 10 steps, and whether
        /// their end states are bitwise equal, or `f32_vs_lanes`: the same with `lanes` and
        /// `lanes_f32`, and how far apart their end states are.
        #[arg(long, default_value = "lanes")]
        kernel: String,
    },
    /// Native fluid solver against OpenFOAM's jetbedFoam on the same grid (single-phase jet
    /// into the semicircular bed, EB jets at 197 m/s, no particles), same fixed dt, same steps,
    /// same number of cores (rayon threads / MPI ranks).
    Fluid {
        /// Grid cells (counts 2m x 4m x m; 7000000 gives the paper's 192 x 384 x 96, 1.71 mm).
        #[arg(long, default_value_t = 200_000)]
        cells: usize,
        /// Threads of the native solver and MPI ranks of OpenFOAM.
        #[arg(long, default_value_t = 2)]
        threads: usize,
        /// Timed steps.
        #[arg(long, default_value_t = 20)]
        steps: usize,
        /// Untimed steps before the timed ones (>= 1).
        #[arg(long, default_value_t = 3)]
        warmup: usize,
        /// Fixed time step (s); default 0.7 times the native solver's stable step at rest.
        #[arg(long)]
        dt: Option<f64>,
        /// Native advection scheme: tvd (TVD with the van Leer limiter, = van_leer), koren,
        /// minmod (TVD with those limiters) or upwind.
        #[arg(long, default_value = "tvd")]
        advection: String,
        /// Skip the OpenFOAM side.
        #[arg(long)]
        no_openfoam: bool,
        /// Each side at its own time-step control over the same simulated time (warm-up to
        /// W dt, timed to (W + S + 1) dt, dt the fixed step): the native solver at its stable
        /// step for --native-courant, OpenFOAM at maxCo 0.5 (generate_case.py's
        /// adjustTimeStep, first step dt); prints wall seconds per simulated second.
        #[arg(long)]
        own_dt: bool,
        /// With --own-dt: the native step's Courant number sum_a |u_a| dt/dx, up to the
        /// scheme's positivity limit (0.5 for TVD, the paper scene's value; 1 for upwind).
        #[arg(long, default_value_t = 0.5, requires = "own_dt")]
        native_courant: f64,
    },
    /// Strong scaling of the DEM alone over MPI ranks against LIGGGHTS 3.8 in one run: the
    /// dense hcp bed of `--scene hcp` (100,000 beads) written once as a data file both engines
    /// read, `dem_mpi` and LIGGGHTS (the regression harness's translation) on 1 and 2 ranks of
    /// one thread each, the same steps and law; throughputs, ratios, scaling efficiencies, our
    /// bytes sent per step; then the full jet bed's time per simulated second projected at
    /// --project ranks from the measured per-rank figures and an assumed network
    /// (docs/performance.md, "The DEM on MPI ranks"). Needs dem_mpi built beside jetbed.
    Mpi {
        /// Beads of the dense hcp bed (100,000: the regression scene's; more: its floor widened
        /// in x and z to the same layers within one, e.g. 7400000 for the jet bed's count).
        #[arg(long, default_value_t = 100_000)]
        particles: usize,
        /// Timed steps of each engine at each rank count.
        #[arg(long, default_value_t = 1000)]
        steps: u64,
        /// Rounds of the four runs (ours and LIGGGHTS on 1 and 2 ranks, in that order); the
        /// best of each is kept (the one least slowed by other load on the machine).
        #[arg(long, default_value_t = 1)]
        rounds: usize,
        /// Rank counts of the projection, comma separated.
        #[arg(long, value_delimiter = ',', default_value = "64,512,1392")]
        project: Vec<usize>,
        /// Assumed latency of one message, s (InfiniBand MPI latency is 1-2 us).
        #[arg(long, default_value_t = 2.0e-6)]
        latency: f64,
        /// Assumed bandwidth of one rank's messages, bytes/s (a 200 Gb/s HDR InfiniBand
        /// port shared by the 48 ranks of a node: 25 GB/s / 48).
        #[arg(long, default_value_t = 0.52e9)]
        bandwidth: f64,
        /// Scene of the projected bed (beads, bead size, time step).
        #[arg(long, default_value = "scenes/jetbed_marginal_eb.toml")]
        jetbed_scene: PathBuf,
    },
    /// What leaving out a part of the physics saves (friction and its histories, walls), in
    /// time and state memory, on the dense hcp bed: the variants in one run, alternating.
    Omissions {
        /// Timed steps per variant.
        #[arg(long, default_value_t = 200)]
        steps: u64,
        /// Worker threads.
        #[arg(long, default_value_t = 2)]
        threads: usize,
    },
    /// One full fluid-step exchange (both ways, all fields) through the iceoryx2 channels,
    /// against copying the same bytes once in one process.
    Exchange {
        /// Grid cells (the jet bed's 192 x 384 x 96 grid has 7.08M).
        #[arg(long, default_value_t = 7_000_000)]
        cells: usize,
        /// Repetitions (the median is printed).
        #[arg(long, default_value_t = 10)]
        repeats: usize,
    },
}

/// Runs a benchmark.
pub fn run(cmd: BenchCommand) -> Result<()> {
    match cmd {
        BenchCommand::Dem {
            particles,
            scene,
            bed,
            threads,
            steps,
            kernel,
        } => {
            let source = match (&scene, &bed) {
                (_, Some(b)) => StateSource::Bed(b),
                (Some(s), None) => StateSource::Named(s, particles),
                (None, None) => StateSource::Box(particles),
            };
            bench_dem(source, threads, steps, &kernel)
        }
        BenchCommand::Fluid {
            cells,
            threads,
            steps,
            warmup,
            dt,
            advection,
            no_openfoam,
            own_dt,
            native_courant,
        } => bench_fluid(
            FluidRun {
                cells,
                threads,
                steps,
                warmup,
                dt,
                own_courant: own_dt.then_some(native_courant),
            },
            &advection,
            !no_openfoam,
        ),
        BenchCommand::Mpi {
            particles,
            steps,
            rounds,
            project,
            latency,
            bandwidth,
            jetbed_scene,
        } => mpi::bench_mpi(&mpi::MpiRun {
            particles,
            steps,
            rounds,
            project,
            latency_s: latency,
            bandwidth,
            jetbed_scene,
        }),
        BenchCommand::Omissions { steps, threads } => omissions::bench_omissions(steps, threads),
        BenchCommand::Exchange { cells, repeats } => {
            let f = coupling::bench::exchange(cells, repeats)?;
            println!("cells: {cells}");
            println!("exchange_ms: {:.3}", f.exchange_ms);
            println!("memcpy_ms: {:.3}", f.memcpy_ms);
            println!("ratio: {:.3}", f.exchange_ms / f.memcpy_ms);
            Ok(())
        }
    }
}

/// Mean coordination at and above which `bench dem` calls a state dense (a settled bed of
/// monodisperse spheres has about 6; tiled states that lost their contacts have far less).
const DENSE_COORDINATION: f64 = 5.0;

/// Figures of `steps` timed steps of one kernel from a state.
pub(crate) struct TimedSteps {
    sim: dem::Simulation,
    wall_s: f64,
    /// CPU time of the process over the steps, s (less sensitive to a loaded machine).
    cpu_s: f64,
    contacts: u64,
    wall_contacts: u64,
}

impl TimedSteps {
    fn new(mut sim: dem::Simulation, kernel: dem::forces::PairKernel) -> Self {
        sim.times = Default::default();
        sim.pair_kernel = kernel;
        TimedSteps {
            sim,
            wall_s: 0.0,
            cpu_s: 0.0,
            contacts: 0,
            wall_contacts: 0,
        }
    }

    /// `steps` more timed steps.
    fn advance(&mut self, pool: &rayon::ThreadPool, steps: u64) -> Result<()> {
        let cpu0 = cpu_seconds();
        let t0 = std::time::Instant::now();
        let sim = &mut self.sim;
        let (contacts, wall_contacts) = (&mut self.contacts, &mut self.wall_contacts);
        pool.install(|| -> Result<()> {
            for _ in 0..steps {
                sim.step()?;
                *contacts += sim.stats.pair_contacts;
                *wall_contacts += sim.stats.wall_contacts;
            }
            Ok(())
        })?;
        self.wall_s += t0.elapsed().as_secs_f64();
        self.cpu_s += cpu_seconds() - cpu0;
        Ok(())
    }
}

/// Steps per round of the kernel comparison: the kernels alternate in rounds so that both see
/// the same share of a machine whose load changes.
const COMPARE_ROUND: u64 = 10;

/// `steps` more timed steps of every run in `runs`, alternating in rounds of
/// [`COMPARE_ROUND`] steps, so that a load that changes meanwhile hits them alike.
fn alternate(pool: &rayon::ThreadPool, runs: &mut [TimedSteps], steps: u64) -> Result<()> {
    let mut done = 0;
    while done < steps {
        let k = COMPARE_ROUND.min(steps - done);
        for r in runs.iter_mut() {
            r.advance(pool, k)?;
        }
        done += k;
    }
    Ok(())
}

/// Runs kernels `a` and `b` from the same state, alternating in rounds of [`COMPARE_ROUND`]
/// steps, and prints their throughputs, contact times, and whether the end states are bitwise
/// equal (`bitwise`) or how far apart their positions are. Returns `b`'s run.
fn compare_kernels(
    pool: &rayon::ThreadPool,
    sim: dem::Simulation,
    steps: u64,
    (a, b): (dem::forces::PairKernel, dem::forces::PairKernel),
    bitwise: bool,
) -> Result<TimedSteps> {
    let np = sim.particles.len() as f64 * steps as f64;
    let name = |k: dem::forces::PairKernel| match k {
        dem::forces::PairKernel::LanesF32 => "lanes_f32",
        dem::forces::PairKernel::Lanes => "lanes",
        dem::forces::PairKernel::Scalar => "scalar",
    };
    let (na, nb) = (name(a), name(b));
    let mut runs = [TimedSteps::new(sim.clone(), a), TimedSteps::new(sim, b)];
    alternate(pool, &mut runs, steps)?;
    let [first, second] = runs;
    for (name, r) in [(na, &first), (nb, &second)] {
        println!(
            "{name}_kernel: {:.4e} particle-steps/s, contacts {:.3} s, cpu {:.3} s",
            np / r.wall_s,
            r.sim.times.contacts,
            r.cpu_s
        );
    }
    println!(
        "{nb}_over_{na}: {:.3} (whole step, wall), {:.3} (contacts, wall), {:.3} (whole step, cpu time)",
        first.wall_s / second.wall_s,
        first.sim.times.contacts / second.sim.times.contacts,
        first.cpu_s / second.cpu_s
    );
    if bitwise {
        let same = first.sim.particles == second.sim.particles
            && first.sim.neighbours == second.sim.neighbours
            && first.sim.stats == second.sim.stats;
        println!("kernels_bitwise_equal: {}", if same { "yes" } else { "NO" });
    } else {
        let (pa, pb) = (&first.sim.particles, &second.sim.particles);
        let dx = pa
            .position
            .iter()
            .zip(&pb.position)
            .map(|(x, y)| dem::vec3::norm(dem::vec3::sub(*x, *y)))
            .fold(0.0f64, f64::max);
        let d_min = pa.radius.iter().fold(f64::INFINITY, |m, &r| m.min(2.0 * r));
        println!(
            "largest_position_difference: {:.3e} m ({:.3e} of the smallest diameter) after {steps} steps",
            dx,
            dx / d_min
        );
    }
    Ok(second)
}

/// User plus system CPU time of this process so far, s.
fn cpu_seconds() -> f64 {
    rusage_seconds(libc::RUSAGE_SELF)
}

/// User plus system CPU time of this process's ended and waited-for children (and theirs), s.
fn children_cpu_seconds() -> f64 {
    rusage_seconds(libc::RUSAGE_CHILDREN)
}

/// User plus system CPU time of `who` (RUSAGE_SELF or RUSAGE_CHILDREN), s; 0 if unavailable.
fn rusage_seconds(who: libc::c_int) -> f64 {
    // SAFETY: getrusage writes only into the zeroed struct it is given.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: a valid `who` with a valid pointer; no other precondition.
    if unsafe { libc::getrusage(who, &mut u) } != 0 {
        return 0.0;
    }
    let t = |v: libc::timeval| v.tv_sec as f64 + 1e-6 * v.tv_usec as f64;
    t(u.ru_utime) + t(u.ru_stime)
}

/// Where `bench dem` takes its state from.
enum StateSource<'a> {
    /// A tiled box of this many beads.
    Box(usize),
    /// `--scene jetbed`, or `--scene hcp` with its beads (`--particles`).
    Named(&'a str, usize),
    /// `--bed SCENE`: the scene's settled packed bed.
    Bed(&'a Path),
}

/// The settled packed bed of the scene at `path` (`jetbed bed`'s defaults, cached), as a
/// benchmark state.
fn settled_bed(path: &Path, say: &dyn Fn(&str)) -> Result<dem::bench_state::BenchState> {
    say("settled bed: from the cache or made now (jetbed bed)");
    let bed = crate::bed::settled(
        path,
        crate::bed::DEFAULT_SEED,
        crate::bed::DEFAULT_BLOCK,
        false,
        None,
        true,
        None,
    )?;
    let m = &bed.metrics;
    Ok(dem::bench_state::BenchState {
        description: format!(
            "settled packed bed of {} ({} beads, bulk coordination {:.2}, floor load / weight {:.4}, core solid fraction {:.4}{})",
            path.display(),
            m.count,
            m.bulk_coordination,
            m.floor_load_ratio,
            m.core_solid_fraction,
            bed.path
                .as_ref()
                .map_or(String::new(), |p| format!(", {}", p.display()))
        ),
        sim: bed.sim,
    })
}

fn bench_dem(source: StateSource, threads: usize, steps: u64, kernel: &str) -> Result<()> {
    use dem::forces::PairKernel;
    // one kernel, or two to compare (and whether they must agree bitwise)
    let choice = match kernel {
        "lanes_f32" => Ok(PairKernel::LanesF32),
        "lanes" => Ok(PairKernel::Lanes),
        "scalar" => Ok(PairKernel::Scalar),
        "both" => Err(((PairKernel::Scalar, PairKernel::Lanes), true)),
        "f32_vs_lanes" => Err(((PairKernel::Lanes, PairKernel::LanesF32), false)),
        other => {
            return Err(dem::DemError::field(
                "--kernel",
                other,
                "lanes_f32, lanes, scalar, both or f32_vs_lanes",
            )
            .into())
        }
    };
    let pool = crate::thread_pool(Some(threads))?;
    let cache_dir = PathBuf::from("target/bench");
    let prep0 = std::time::Instant::now();
    let spinner = crate::progress::Spinner::new();
    let say = |m: &str| spinner.say(m);
    let state = pool.install(|| match source {
        StateSource::Box(n) => dem::bench_state::dense_box(
            n,
            &cache_dir.join(format!("dense_box_{n}.bin")),
            Some(&say),
        )
        .map_err(anyhow::Error::from),
        StateSource::Named("jetbed", _) => {
            dem::bench_state::jet_bed(7_400_000, &cache_dir.join("jetbed_7400000.bin"), Some(&say))
                .map_err(anyhow::Error::from)
        }
        StateSource::Named("hcp", n) => hcp_bed(n),
        StateSource::Named(other, _) => {
            Err(dem::DemError::field("--scene", other, "jetbed or hcp").into())
        }
        StateSource::Bed(path) => settled_bed(path, &say),
    })?;
    drop(spinner);
    let prep_s = prep0.elapsed().as_secs_f64();
    let builds0 = state.sim.neighbours.builds;
    let run = match choice {
        Ok(k) => {
            let mut r = TimedSteps::new(state.sim, k);
            r.advance(&pool, steps)?;
            r
        }
        Err((pair, bitwise)) => compare_kernels(&pool, state.sim, steps, pair, bitwise)?,
    };
    let TimedSteps {
        sim,
        wall_s: wall,
        contacts,
        wall_contacts,
        ..
    } = run;
    let np = sim.particles.len();
    let t = sim.times;
    let per_step = |c: u64| c as f64 / (steps.max(1) as f64 * np.max(1) as f64);
    let coordination = 2.0 * per_step(contacts);
    println!("state: {}", state.description);
    println!("preparation_s: {prep_s:.1}");
    println!("particles: {np}");
    println!("threads: {threads}");
    println!("kernel: {kernel}");
    println!("steps: {steps}");
    println!("neighbour_builds: {}", sim.neighbours.builds - builds0);
    println!("mean_coordination: {coordination:.2} (2 x particle-particle contacts / particles, mean over the timed steps)");
    println!("wall_contacts_per_particle: {:.3}", per_step(wall_contacts));
    if coordination >= DENSE_COORDINATION {
        println!("dense: yes (mean coordination >= {DENSE_COORDINATION})");
    } else {
        println!(
            "dense: no (mean coordination {coordination:.2} < {DENSE_COORDINATION}: the figures are not those of a packed bed)"
        );
    }
    println!(
        "half_list_entries_per_particle: {:.2}",
        sim.neighbours.partners.len() as f64 / np as f64
    );
    println!(
        "particle_steps_per_s: {:.4e}",
        np as f64 * steps as f64 / wall
    );
    println!(
        "bytes_per_particle: {:.0} (peak resident memory of this process / particles)",
        coupled_dem::memory::peak_rss_bytes() as f64 / np as f64
    );
    println!(
        "state_bytes_per_particle: {:.0} (particle arrays and neighbour lists, capacity)",
        sim.heap_bytes() as f64 / np as f64
    );
    let traffic = dem::traffic::step_traffic(&sim);
    let moved = traffic.total() / np as f64;
    let triad = crate::triad::triad_bytes_per_s(&pool);
    let reached = moved * np as f64 * steps as f64 / wall;
    println!(
        "bytes_moved_per_particle_step: {moved:.0} (lower bound: every array of a step streamed once; particles {:.0}, lists {:.0}; dem::traffic)",
        traffic.particles / np as f64,
        traffic.lists / np as f64
    );
    println!(
        "triad_bandwidth_gb_s: {:.2} (STREAM triad on {threads} threads, measured in this run)",
        triad / 1e9
    );
    println!(
        "bandwidth_fraction: {:.3} (bytes moved x particle-steps/s = {:.2} GB/s, over the triad bandwidth)",
        reached / triad,
        reached / 1e9
    );
    let other = (wall - t.neighbour - t.contacts - t.walls - t.integrate).max(0.0);
    let f = |x: f64| 100.0 * x / wall;
    println!(
        "time_split_percent: neighbour {:.1}, contacts {:.1}, walls {:.1}, integration {:.1}, other {:.1}",
        f(t.neighbour),
        f(t.contacts),
        f(t.walls),
        f(t.integrate),
        f(other)
    );
    println!(
        "time_split_s: neighbour {:.3}, contacts {:.3}, walls {:.3}, integration {:.3}, other {:.3} (other: stability guard and step bookkeeping)",
        t.neighbour, t.contacts, t.walls, t.integrate, other
    );
    Ok(())
}

/// The run settings of `bench fluid` (see [`BenchCommand::Fluid`]).
struct FluidRun {
    /// Grid cells asked for.
    cells: usize,
    /// Native threads and OpenFOAM ranks.
    threads: usize,
    /// Timed steps (of the fixed dt).
    steps: usize,
    /// Untimed steps before them (of the fixed dt).
    warmup: usize,
    /// Fixed step (s); default 0.7 times the native stable step at rest.
    dt: Option<f64>,
    /// `--own-dt`: the native Courant number.
    own_courant: Option<f64>,
}

fn bench_fluid(r: FluidRun, advection: &str, openfoam: bool) -> Result<()> {
    use fluid::solver::Advection;
    let FluidRun {
        cells,
        threads,
        steps,
        warmup,
        dt,
        own_courant,
    } = r;
    anyhow::ensure!(
        warmup >= 1,
        "--warmup must be >= 1 (the first OpenFOAM step includes its start-up)"
    );
    anyhow::ensure!(steps >= 1, "--steps must be >= 1");
    let advection = match advection {
        "tvd" | "van_leer" => Advection::default(),
        "koren" => Advection::Tvd(fluid::solver::Limiter::Koren),
        "minmod" => Advection::Tvd(fluid::solver::Limiter::Minmod),
        "upwind" => Advection::Upwind,
        other => {
            anyhow::bail!("--advection {other}: allowed tvd (= van_leer), koren, minmod or upwind")
        }
    };
    let pool = crate::thread_pool(Some(threads))?;
    let o = fluid::bench::BenchOptions {
        cells,
        warmup,
        steps,
        dt,
        advection,
        own_courant,
    };
    let own = own_courant.is_some();
    let b = pool.install(|| fluid::bench::bench_fluid(&o))?;
    let case = fluid::bench::jet_case(cells);
    print_native(&b, &case, threads, [warmup, steps], own_courant, advection);
    if !openfoam {
        println!("native_cpu_s_all_threads: {:.3}", b.cpu_s);
        println!("openfoam_cell_steps_per_s: not run (--no-openfoam)");
        println!("centreline (left jet axis, u_x m/s): x_m native");
        for pr in &b.centreline {
            println!("  {:.5} {:.4e}", pr.point[0], pr.u[0]);
        }
        return Ok(());
    }
    let of = openfoam::openfoam_side(&case, &b, threads, warmup + steps + 1, own)?;
    // the machine's load changes while OpenFOAM runs: time the native solver again after it
    let b2 = pool.install(|| fluid::bench::bench_fluid(&o))?;
    print_comparison(&b, &b2, &of, threads, own);
    print_centrelines(&b, &of);
    Ok(())
}

/// Prints the native run's grid, step control (`counts` = warm-up and timed steps), rates,
/// stages and tap pressure.
fn print_native(
    b: &fluid::bench::FluidBench,
    case: &fluid::case::FluidCase,
    threads: usize,
    counts: [usize; 2],
    own_courant: Option<f64>,
    advection: fluid::solver::Advection,
) {
    let [warmup, steps] = counts;
    println!("scene: single-phase jet into the semicircular bed (EB jets 197 m/s, U = 0.5405 m/s, eps_g = 1)");
    println!(
        "grid: {} x {} x {} = {} cells, dx = {:.4e} m",
        b.counts[0], b.counts[1], b.counts[2], b.cells, b.dx
    );
    println!("native_fluid_cells: {}", b.fluid_cells);
    println!("threads: {threads}");
    match own_courant {
        None => println!(
            "dt: {:.6e} s (fixed, both solvers), steps: {warmup} warm-up + {steps} timed + 1, t_end = {:.6e} s",
            b.dt, b.t_end
        ),
        Some(c) => {
            println!(
                "dt: own step control, native Courant {c}, OpenFOAM maxCo {}; warm-up to {:.6e} s, timed to the last step before t_end = {:.6e} s ({warmup} + {steps} + 1 steps of {:.6e} s)",
                case.max_courant,
                b.t_warm,
                b.t_end,
                b.dt
            );
            println!(
                "native_steps: {} warm-up + {} timed + 1, mean timed dt {:.6e} s",
                b.warmup,
                b.steps,
                b.timed_sim_s / b.steps.max(1) as f64
            );
            println!("native_s_per_sim_s: {:.4e}", b.wall_s / b.timed_sim_s);
        }
    }
    println!("native_advection: {advection:?}");
    println!("native_stable_dt_over_dt_at_end: {:.3}", b.stability_margin);
    println!("native_wall_s: {:.3}", b.wall_s);
    println!("native_pressure_iterations: {:.1}", b.pressure_iterations);
    println!("cell_steps_per_s: {:.4e}", b.cell_steps_per_s);
    println!("fluid_cell_steps_per_s: {:.4e}", b.fluid_cell_steps_per_s);
    println!("native_tap_pressure_pa: {:.6e}", b.tap_pressure);
    for line in b.stages.lines("native_stage", b.steps as u64) {
        println!("{line}");
    }
}

/// Prints OpenFOAM's run beside the two native runs (before and after it): rates, CPU, cost
/// per simulated second, their ratios and the tap pressures.
fn print_comparison(
    b: &fluid::bench::FluidBench,
    b2: &fluid::bench::FluidBench,
    of: &openfoam::OpenFoamRun,
    threads: usize,
    own: bool,
) {
    let of_rate = b.cells as f64 * of.steps_timed as f64 / of.wall_s;
    let native_rate = 0.5 * (b.cell_steps_per_s + b2.cell_steps_per_s);
    // wall and CPU seconds per simulated second, the mean of the two native runs
    let native_s_per_sim = 0.5 * (b.wall_s / b.timed_sim_s + b2.wall_s / b2.timed_sim_s);
    let native_cpu_per_sim = 0.5 * (b.cpu_s / b.timed_sim_s + b2.cpu_s / b2.timed_sim_s);
    let (of_s_per_sim, of_cpu_per_sim) = (
        of.wall_s / of.timed_sim_s,
        of.cpu_s * threads as f64 / of.timed_sim_s,
    );
    println!(
        "cell_steps_per_s_after_openfoam: {:.4e}",
        b2.cell_steps_per_s
    );
    println!(
        "native_cpu_s_all_threads: {:.3} / {:.3} (before / after)",
        b.cpu_s, b2.cpu_s
    );
    println!(
        "openfoam_mesh_cells: {}",
        of.mesh_cells.map_or("?".to_string(), |c| c.to_string())
    );
    println!("openfoam_mesh_s: {:.1} (0: cached mesh)", of.mesh_s);
    println!(
        "openfoam_steps_logged: {} ({} timed, mean timed dt {:.6e} s)",
        of.steps_logged,
        of.steps_timed,
        of.timed_sim_s / of.steps_timed.max(1) as f64
    );
    println!("openfoam_wall_s: {:.3}", of.wall_s);
    println!("openfoam_cpu_s_rank0: {:.3}", of.cpu_s);
    println!("openfoam_cell_steps_per_s: {of_rate:.4e}");
    if let Some(mc) = of.mesh_cells {
        println!(
            "openfoam_fluid_cell_steps_per_s: {:.4e}",
            mc as f64 * of.steps_timed as f64 / of.wall_s
        );
    }
    println!(
        "openfoam_cell_steps_per_cpu_s: {:.4e}",
        b.cells as f64 * of.steps_timed as f64 / of.cpu_s
    );
    if own {
        println!(
            "native_s_per_sim_s: {:.4e} / {:.4e} (before / after; CPU s per sim s, mean: {native_cpu_per_sim:.4e})",
            b.wall_s / b.timed_sim_s,
            b2.wall_s / b2.timed_sim_s
        );
        println!("openfoam_s_per_sim_s: {of_s_per_sim:.4e} (CPU s x ranks per sim s: {of_cpu_per_sim:.4e})");
        println!(
            "ratio_per_sim_s: {:.3} (OpenFOAM wall s per simulated s over the native mean)",
            of_s_per_sim / native_s_per_sim
        );
        if native_cpu_per_sim > 0.0 {
            println!(
                "ratio_per_sim_s_cpu: {:.3} (the same in CPU seconds)",
                of_cpu_per_sim / native_cpu_per_sim
            );
        }
    }
    println!(
        "ratio: {:.3} (mean of the two native runs over OpenFOAM, wall time)",
        native_rate / of_rate
    );
    if b.cpu_s > 0.0 && b2.cpu_s > 0.0 {
        println!(
            "ratio_cpu: {:.3} (OpenFOAM rank-0 CPU s x ranks over the native process CPU s, mean of the two runs)",
            of.cpu_s * threads as f64 / (0.5 * (b.cpu_s + b2.cpu_s))
        );
    }
    match of.tap_pressure {
        Some(p) => println!(
            "tap_pressure_pa: native {:.6e}, openfoam {:.6e}, difference {:.3e}",
            b.tap_pressure,
            p,
            b.tap_pressure - p
        ),
        None => println!(
            "tap_pressure_pa: native {:.6e}, openfoam not found",
            b.tap_pressure
        ),
    }
}

/// Prints both sides' left-jet centrelines and their RMS difference.
fn print_centrelines(b: &fluid::bench::FluidBench, of: &openfoam::OpenFoamRun) {
    println!("centreline (left jet axis, u_x m/s): x_m native openfoam");
    let (mut d2, mut n2, mut umax) = (0.0, 0usize, 0.0f64);
    for (pr, ofu) in b.centreline.iter().zip(&of.probes) {
        match ofu {
            Some(u) => {
                println!("  {:.5} {:.4e} {:.4e}", pr.point[0], pr.u[0], u[0]);
                d2 += (pr.u[0] - u[0]).powi(2);
                n2 += 1;
                umax = umax.max(pr.u[0].abs()).max(u[0].abs());
            }
            None => println!("  {:.5} {:.4e} (not found)", pr.point[0], pr.u[0]),
        }
    }
    if n2 > 0 {
        println!(
            "centreline_rms_difference_m_s: {:.4e} ({:.2} % of the largest |u_x| on the axis, {umax:.3e} m/s)",
            (d2 / n2 as f64).sqrt(),
            100.0 * (d2 / n2 as f64).sqrt() / umax.max(1e-30)
        );
    }
}
