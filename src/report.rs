//! `jetbed report ...`: reports from the records a run (or a lab) wrote; each command reads its
//! input, calls the `metrics` crate and prints `name: value` lines and writes tables and figures.
//! Each report lives in its own module; this file only lists them.

pub mod files;
pub mod front;
pub mod monitors;
mod pressure;
pub mod run;
mod study;

use anyhow::Result;
use clap::Subcommand;
use std::path::PathBuf;

/// The report commands.
#[derive(Subcommand)]
pub enum ReportCommand {
    /// A finished coupled run: bed pressure drop against the buoyant weight per area, time
    /// split, and the overview figure (overview.png in the run folder).
    Run(run::RunReportArgs),
    /// Bed pressure statistics of a `t,dp` record: mean and standard deviation over segments
    /// with 95 % CIs, bubbling frequency, spectrum and autocorrelation (tables and figures).
    Pressure(pressure::PressureArgs),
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
    /// The paper's Table 4 beside ours: a folder of runs `<condition>_<variant>` each holding
    /// the two reports' printed lines (`pressure.txt`, `front.txt`) gives table4.md,
    /// table4.csv and a bar chart per condition.
    Study(study::StudyArgs),
}

/// Runs one report command.
pub fn run(command: ReportCommand) -> Result<()> {
    match command {
        ReportCommand::Run(args) => run::report_run(&args),
        ReportCommand::Pressure(args) => pressure::run(&args),
        ReportCommand::Front {
            input,
            scene,
            depth,
            out,
        } => front::report(&input, &scene, depth, out.as_deref()),
        ReportCommand::Study(args) => study::run(&args),
    }
}
