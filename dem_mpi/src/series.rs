//! The time series of a run (`--csv`): the `dem` engine's CSV columns and cadence
//! (`output.csv_interval`, default duration / 200), written by rank 0 from the statistics
//! summed over all ranks, so that a multi-rank run's file reads like a one-rank run's.

use anyhow::{Context, Result};
use dem::output::{csv_header, csv_row};
use dem::{Scene, Simulation};
use std::io::Write;
use std::path::Path;

/// An open time series (or none, on the ranks that do not write).
pub struct Series {
    out: Option<std::io::BufWriter<std::fs::File>>,
    every: u64,
}

impl Series {
    /// Opens `path` (when given and `write`) and writes the header and the row of `sim`'s
    /// current state.
    ///
    /// # Errors
    /// I/O errors, naming the file.
    pub fn open(path: Option<&Path>, write: bool, scene: &Scene, sim: &Simulation) -> Result<Self> {
        let d = scene.simulation.duration;
        let steps = |t: f64| ((t / sim.dt).round() as u64).max(1);
        let every = match scene.output.csv_interval {
            Some(0.0) => u64::MAX,
            Some(x) => steps(x),
            None => steps(d / 200.0),
        };
        let out = match path.filter(|_| write) {
            Some(p) => {
                let f = std::fs::File::create(p)
                    .with_context(|| format!("creating the time series {}", p.display()))?;
                let mut w = std::io::BufWriter::new(f);
                writeln!(w, "{}\n{}", csv_header(sim), csv_row(sim))?;
                Some(w)
            }
            None => None,
        };
        Ok(Series { out, every })
    }

    /// Writes the row of `sim` after a step when the cadence (or `last`) asks for it.
    ///
    /// # Errors
    /// I/O errors.
    pub fn after_step(&mut self, sim: &Simulation, last: bool) -> Result<()> {
        if let Some(w) = self.out.as_mut() {
            if sim.step.is_multiple_of(self.every) || last {
                writeln!(w, "{}", csv_row(sim))?;
            }
            if last {
                w.flush()?;
            }
        }
        Ok(())
    }
}
