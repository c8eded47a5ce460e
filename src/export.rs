//! `jetbed export ...`: a run's records in portable formats.

pub mod pressure;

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
    /// A coupled run's bed pressure drop (tap minus outlet, optionally plus the freeboard to
    /// the lab's exit tap) as a `t,dp` CSV at a fixed rate, for `jetbed report pressure`.
    Pressure(pressure::PressureExportArgs),
}

/// Runs one export.
pub fn run(cmd: ExportCommand) -> Result<()> {
    match cmd {
        ExportCommand::Front { input, csv } => crate::report::front::export(&input, &csv),
        ExportCommand::Pressure(a) => pressure::run(&a),
    }
}
