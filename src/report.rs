//! `jetbed report ...`: reports computed from the records a run (or a lab) wrote.

use anyhow::Result;
use clap::Subcommand;

/// What to report on.
#[derive(Subcommand)]
pub enum ReportCommand {
    /// A finished coupled run: bed pressure drop against the buoyant weight per area, time
    /// split, and the overview figure (overview.png in the run folder).
    Run(crate::run_report::RunReportArgs),
}

/// Runs one report command.
pub fn run(what: ReportCommand) -> Result<()> {
    match what {
        ReportCommand::Run(a) => crate::run_report::report_run(&a),
    }
}
