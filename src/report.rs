//! `jetbed report ...`: reports from the records a run (or a lab) wrote; each command reads its
//! input, calls the `metrics` crate and writes tables and figures.

mod files;
mod pressure;
mod run;

use anyhow::Result;
use clap::Subcommand;

/// The report commands.
#[derive(Subcommand)]
pub enum ReportCommand {
    /// A finished coupled run: bed pressure drop against the buoyant weight per area, time
    /// split, and the overview figure (overview.png in the run folder).
    Run(run::RunReportArgs),
    /// Bed pressure statistics of a `t,dp` record: mean and standard deviation over segments
    /// with 95 % CIs, bubbling frequency, spectrum and autocorrelation (tables and figures).
    Pressure(pressure::PressureArgs),
}

/// Runs one report command.
pub fn run(command: ReportCommand) -> Result<()> {
    match command {
        ReportCommand::Run(args) => run::report_run(&args),
        ReportCommand::Pressure(args) => pressure::run(&args),
    }
}
