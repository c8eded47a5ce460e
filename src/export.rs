//! `jetbed export ...`: a run's binary records in portable formats.

use anyhow::Result;
use clap::Subcommand;
use std::path::PathBuf;

/// Which record.
#[derive(Subcommand)]
pub enum ExportCommand {
    /// A front-face particle record (`.bin`) as CSV (`t,x,y,z,vx,vy,vz`, one row per particle
    /// per frame).
    Front {
        /// The `.bin` record.
        input: PathBuf,
        /// The CSV to write.
        #[arg(long)]
        csv: PathBuf,
    },
}

/// Runs one export.
pub fn run(cmd: ExportCommand) -> Result<()> {
    match cmd {
        ExportCommand::Front { input, csv } => crate::report::front::export(&input, &csv),
    }
}
