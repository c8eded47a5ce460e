//! `jetbed report ...`: the study's metrics from records a run (or a lab) wrote; each command
//! reads its input, calls the `metrics` crate and writes tables and figures.

mod files;
mod pressure;

use anyhow::Result;
use clap::Subcommand;

/// The report commands.
#[derive(Subcommand)]
pub enum ReportCommand {
    /// Bed pressure statistics of a `t,dp` record: mean and standard deviation over segments
    /// with 95 % CIs, bubbling frequency, spectrum and autocorrelation (tables and figures).
    Pressure(pressure::PressureArgs),
}

/// Runs one report command.
pub fn run(command: ReportCommand) -> Result<()> {
    match command {
        ReportCommand::Pressure(args) => pressure::run(&args),
    }
}
