//! Benchmark commands: each prints `name: value` lines (figures, not pass/fail).

use anyhow::Result;
use clap::Subcommand;
use std::path::PathBuf;

/// What to benchmark.
#[derive(Subcommand)]
pub enum BenchCommand {
    /// DEM throughput on a dense settled bed (a box of N beads, or the full jet bed).
    Dem {
        /// Beads in a box (ignored with --scene).
        #[arg(long, default_value_t = 100_000)]
        particles: usize,
        /// `jetbed`: the full 7.4 million bead semicircular bed.
        #[arg(long)]
        scene: Option<String>,
        /// Worker threads.
        #[arg(long, default_value_t = 2)]
        threads: usize,
        /// Timed steps.
        #[arg(long, default_value_t = 200)]
        steps: u64,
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
            threads,
            steps,
        } => bench_dem(particles, scene.as_deref(), threads, steps),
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

fn bench_dem(n: usize, scene: Option<&str>, threads: usize, steps: u64) -> Result<()> {
    let pool = crate::thread_pool(Some(threads))?;
    let cache_dir = PathBuf::from("target/bench");
    let prep0 = std::time::Instant::now();
    let state = pool.install(|| match scene {
        None => dem::bench_state::dense_box(n, &cache_dir.join(format!("dense_box_{n}.bin")), true),
        Some("jetbed") => {
            dem::bench_state::jet_bed(7_400_000, &cache_dir.join("jetbed_7400000.bin"), true)
        }
        Some(other) => Err(dem::DemError::field("--scene", other, "jetbed")),
    })?;
    let prep_s = prep0.elapsed().as_secs_f64();
    let mut sim = state.sim;
    sim.times = Default::default();
    let builds0 = sim.neighbours.builds;
    let t0 = std::time::Instant::now();
    pool.install(|| sim.run_steps(steps))?;
    let wall = t0.elapsed().as_secs_f64();
    let np = sim.particles.len();
    let t = sim.times;
    println!("state: {}", state.description);
    println!("preparation_s: {prep_s:.1}");
    println!("particles: {np}");
    println!("threads: {threads}");
    println!("steps: {steps}");
    println!("neighbour_builds: {}", sim.neighbours.builds - builds0);
    println!(
        "mean_coordination: {:.2}",
        2.0 * sim.stats.pair_contacts as f64 / np as f64
    );
    println!(
        "half_list_entries_per_particle: {:.2}",
        sim.neighbours.partners.len() as f64 / np as f64
    );
    println!(
        "particle_steps_per_s: {:.4e}",
        np as f64 * steps as f64 / wall
    );
    println!(
        "bytes_per_particle: {:.0}",
        peak_rss_bytes() as f64 / np as f64
    );
    println!(
        "state_bytes_per_particle: {:.0}",
        sim.heap_bytes() as f64 / np as f64
    );
    let f = |x: f64| 100.0 * x / wall;
    println!(
        "time_split_percent: neighbour {:.1}, contacts {:.1}, walls {:.1}, integration {:.1}",
        f(t.neighbour),
        f(t.contacts),
        f(t.walls),
        f(t.integrate)
    );
    Ok(())
}

/// Peak resident memory of this process (VmHWM), bytes; 0 where /proc is unavailable.
fn peak_rss_bytes() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse::<u64>().ok())
        })
        .map(|kb| kb * 1024)
        .unwrap_or(0)
}
