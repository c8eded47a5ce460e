//! `jetbed export pressure RUN`: a coupled run's bed pressure drop as the lab records it, a
//! `t,dp` CSV at a fixed rate (default 100 Hz) that `jetbed report pressure` reads.
//!
//! DP = p(tap) - p(outlet), from the fluid side's `pressureTap` (volume average over the tap
//! cells at the back wall) and `outletPressure` (area average over the outlet) monitors, plus,
//! with `--exit-tap-height H`, the freeboard's gas column between the model's outlet and the
//! lab's exit tap ([`metrics::pressure::resample`] says why and how much).

use crate::report::files::Staged;
use crate::report::monitors::{outlet_pressure_by_time, Monitor};
use anyhow::{ensure, Context, Result};
use metrics::pressure::resample::{freeboard_correction, sample_at_rate};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Arguments of `jetbed export pressure`.
#[derive(clap::Args, Debug)]
pub struct PressureExportArgs {
    /// The run folder (target/runs/NAME), holding fluid/monitors/.
    pub run_dir: PathBuf,
    /// The run's scene: gas density, gravity and the outlet's height (top of its grid).
    #[arg(long)]
    pub scene: PathBuf,
    /// Sampling rate of the record, Hz (the lab's: 100).
    #[arg(long, default_value_t = 100.0)]
    pub fs: f64,
    /// Height of the lab's exit pressure tap above the distributor, m (the paper's: 1.66);
    /// the gas column above the model's outlet is added. Absent: DP is tap minus outlet.
    #[arg(long)]
    pub exit_tap_height: Option<f64>,
    /// The CSV to write (default RUN/pressure.csv).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Writes the record and prints `samples`, `freeboard_correction_pa` and `outputs`.
pub fn run(a: &PressureExportArgs) -> Result<()> {
    let (csv, samples, correction) = record_csv(a)?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| a.run_dir.join("pressure.csv"));
    write_staged(&out, &csv)?;
    println!("samples: {samples}");
    println!("freeboard_correction_pa: {correction}");
    println!("outputs: {}", out.display());
    Ok(())
}

/// The record's CSV text (`t,dp`), its sample count and the freeboard correction added (Pa);
/// nothing is written.
///
/// # Errors
/// An unreadable scene or monitor, an exit tap below the outlet, a record that cannot be
/// sampled at `a.fs`.
pub fn record_csv(a: &PressureExportArgs) -> Result<(String, usize, f64)> {
    let gas = scene::FluidCase::from_file(&a.scene)
        .with_context(|| format!("the [fluid] section of {}", a.scene.display()))?;
    let outlet_height = gas.grid.origin[1] + gas.domain_length()[1];
    let g = gas.gravity_magnitude();
    let correction = match a.exit_tap_height {
        Some(h) => {
            ensure!(
                h.is_finite() && h >= outlet_height,
                "--exit-tap-height = {h} m is out of range: allowed >= the model's outlet at {outlet_height} m"
            );
            freeboard_correction(gas.density, g, h, outlet_height)
        }
        None => 0.0,
    };
    let mon = a.run_dir.join("fluid/monitors");
    let tap = Monitor::read(&mon.join("pressureTap.csv"))?;
    let p_out = outlet_pressure_by_time(&mon)?;
    let (t, dp): (Vec<f64>, Vec<f64>) = tap
        .time
        .iter()
        .zip(tap.column("volAverage(p)")?)
        .filter_map(|(t, p)| p_out.get(&t.to_bits()).map(|q| (*t, p - q + correction)))
        .unzip();
    ensure!(
        !t.is_empty(),
        "{} and {} share no sample time",
        mon.join("pressureTap.csv").display(),
        mon.join("outletPressure.csv").display()
    );
    let samples = sample_at_rate(&t, &dp, a.fs).with_context(|| {
        format!(
            "sampling the tap - outlet pressure of {} at {} Hz",
            a.run_dir.display(),
            a.fs
        )
    })?;
    let mut csv = String::from("t,dp\n");
    for (t, v) in &samples {
        writeln!(csv, "{t:?},{v:?}").expect("writing to a String");
    }
    Ok((csv, samples.len(), correction))
}

fn write_staged(out: &Path, text: &str) -> Result<()> {
    let mut staged = Staged::default();
    staged.write(out, text)?;
    staged.commit()
}
