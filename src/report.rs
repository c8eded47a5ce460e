//! `jetbed report ...`: the study's metrics from a run's records (tables printed as
//! `name: value` lines, maps and figures written to a folder). Each report lives in its own
//! module; this file only lists them.

use anyhow::Result;
use clap::Subcommand;
use std::path::PathBuf;

/// Which report.
#[derive(Subcommand)]
pub enum ReportCommand {
    /// Front-face Froude map, jet penetrations P_jL / P_jR at y = 8 cm and mean Fr, from a
    /// front-face particle record (the simulation's analogue of the paper's PIV).
    Front {
        /// A front-face record: a `.bin` record, a `.csv` (`t,x,y,z,vx,vy,vz`) or a run folder
        /// holding `dem/front.bin`.
        input: PathBuf,
        /// The run's scene (TOML): the bed width W (its `jet_bed` wall) and d_p.
        #[arg(long)]
        scene: PathBuf,
        /// Depth filter in particle diameters: particles with z_p <= depth d_p are used.
        #[arg(long, default_value_t = 2.0)]
        depth: f64,
        /// Output folder (default: `<input stem>_front` beside the input).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

/// Runs one report.
pub fn run(cmd: ReportCommand) -> Result<()> {
    match cmd {
        ReportCommand::Front {
            input,
            scene,
            depth,
            out,
        } => crate::report_front::report(&input, &scene, depth, out.as_deref()),
    }
}
