//! `jetbed report pressure FILE.csv`: bed pressure statistics of a `t,dp` record.

use super::files::{number, Staged};
use anyhow::{Context, Result};
use metrics::pressure::{self, figures, PressureConfig, PressureStats};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Arguments of `jetbed report pressure`.
#[derive(clap::Args)]
pub struct PressureArgs {
    /// The record: CSV with exactly the columns `t,dp` (s, Pa), uniformly sampled.
    pub file: PathBuf,
    /// Expected sampling rate (Hz); the record's must match it (default: 1 / its median step).
    #[arg(long)]
    pub fs: Option<f64>,
    /// Seconds dropped at the start (start-up transient).
    #[arg(long, default_value_t = 0.0)]
    pub discard: f64,
    /// Segment length (s) of the mean and standard deviation statistics.
    #[arg(long, default_value_t = 6.0)]
    pub segment: f64,
    /// Output folder (default: `<stem>_pressure/` beside the input). Only the four output files
    /// in it are overwritten.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Reads the record, prints the statistics (stdout: exactly the six `name: value` lines) and
/// writes spectrum.csv, acf.csv, spectrum.png and
/// acf.png; nothing is created or overwritten unless everything succeeds.
pub fn run(args: &PressureArgs) -> Result<()> {
    let record = pressure::read_record(&args.file, args.fs)?;
    let config = PressureConfig {
        discard_s: args.discard,
        segment_s: args.segment,
        ..PressureConfig::default()
    };
    let stats = pressure::pressure_stats(&record, &config)
        .with_context(|| format!("reducing {}", args.file.display()))?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| super::files::beside(&args.file, "pressure"));
    let created = !out.exists();
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    if let Err(e) = write_outputs(&out, &stats) {
        if created {
            // nothing was renamed into it: leave no empty folder behind
            let _ = std::fs::remove_dir(&out);
        }
        return Err(e);
    }
    for (name, value) in [
        ("dp_mean", stats.dp_mean),
        ("dp_mean_ci95", stats.dp_mean_ci95),
        ("dp_std", stats.dp_std),
        ("dp_std_ci95", stats.dp_std_ci95),
        ("f_bub", stats.f_bub),
    ] {
        println!("{name}: {}", number(value));
    }
    println!("segments: {}", stats.segments);
    eprintln!("outputs: {}", out.display());
    Ok(())
}

/// The four outputs, staged under temporary names and renamed into `out` together; an output
/// that already exists is replaced (and said so on stderr), nothing else in `out` is touched.
fn write_outputs(out: &Path, stats: &PressureStats) -> Result<()> {
    let names = ["spectrum.csv", "acf.csv", "spectrum.png", "acf.png"];
    let mut staged = Staged::default();
    staged.write(&out.join(names[0]), &spectrum_csv(stats))?;
    staged.write(&out.join(names[1]), &acf_csv(stats))?;
    figures::spectrum_figure(&staged.temp_for(&out.join(names[2])), stats)?;
    figures::acf_figure(&staged.temp_for(&out.join(names[3])), stats)?;
    for name in names {
        if out.join(name).exists() {
            eprintln!("replacing {}", out.join(name).display());
        }
    }
    staged.commit()
}

fn spectrum_csv(stats: &PressureStats) -> String {
    let mut s = String::from("f,amplitude\n");
    for (f, a) in stats
        .spectrum
        .frequency
        .iter()
        .zip(&stats.spectrum.amplitude)
    {
        let _ = writeln!(s, "{},{}", number(*f), number(*a));
    }
    s
}

fn acf_csv(stats: &PressureStats) -> String {
    let mut s = String::from("lag_s,r\n");
    for (lag, r) in stats.acf.lag_s.iter().zip(&stats.acf.r) {
        let _ = writeln!(s, "{},{}", number(*lag), number(*r));
    }
    s
}
