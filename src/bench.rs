//! Benchmark commands (figures printed as `name: value` lines).

use anyhow::Result;
use clap::Subcommand;

/// What to benchmark.
#[derive(Subcommand)]
pub enum BenchCommand {
    /// DEM throughput on a dense settled bed.
    Dem {
        /// Particles in a box (ignored with --scene).
        #[arg(long, default_value_t = 100_000)]
        particles: usize,
        /// `jetbed`: the full 7.4 million particle bed.
        #[arg(long)]
        scene: Option<String>,
        /// Worker threads.
        #[arg(long, default_value_t = 2)]
        threads: usize,
        /// Timed steps.
        #[arg(long, default_value_t = 200)]
        steps: u64,
    },
}

/// Runs a benchmark.
pub fn run(cmd: BenchCommand) -> Result<()> {
    match cmd {
        BenchCommand::Dem { .. } => anyhow::bail!("bench dem: not written yet"),
    }
}
