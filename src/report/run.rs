//! `jetbed report run`: the report of a finished coupled run, printed and drawn.
//!
//! Reference: a fluidized bed carries its buoyant weight, dp = sum m (1 - rho_g/rho_p) g / A
//! ([`metrics::bed_weight`]), with A the bed cross-section as the fluid side's inlet monitor
//! measures it (the `Area` column of `inletPressure.csv`: the column for box scenes, the
//! cut-cell semi-ellipse for the jet bed) and the beads of the DEM side's final checkpoint. The
//! measured pressure drop is the inlet-plane average minus the outlet-plane average,
//! time-averaged over the second half of the run.
//!
//! Time split (from `dem/coupling.csv`, per fluid step): DEM substeps, interpolation of the gas
//! to the beads with the drag law, deposition and sending, and waiting for the fluid side (its
//! solve plus the channel latency).
//!
//! The figure `overview.png` in the run folder ([`metrics::overview`]): the pressure drop
//! against time with the buoyant weight per area on it, and the final beads seen from the
//! front (x across, y up), coloured by speed.

use super::monitors::{inlet_minus_outlet, outlet_pressure_by_time, read_csv, Monitor};
use anyhow::{Context, Result};
use metrics::overview::{BeadView, Overview};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Arguments of `jetbed report run`.
#[derive(clap::Args, Debug)]
pub struct RunReportArgs {
    /// The run folder (target/runs/NAME).
    pub run_dir: PathBuf,
    /// The scene the run was started from.
    #[arg(long)]
    pub scene: PathBuf,
    /// Which fluid side ran, for the report's header.
    #[arg(long, value_enum, default_value_t = scene::FluidSide::Native)]
    pub fluid: scene::FluidSide,
    /// Wall time of the whole run, s, as the launcher measured it (default: the run folder's
    /// `wall_seconds.txt`, every invocation of the launcher summed).
    #[arg(long, default_value_t = f64::NAN)]
    pub wall_s: f64,
}

/// The file in a run folder holding the launcher's wall seconds of the pair, summed over every
/// invocation (chunks, resumes, extensions).
pub const RUN_WALL: &str = "wall_seconds.txt";

/// The run's wall time as [`RUN_WALL`] records it, s (None: absent or unreadable).
pub fn recorded_wall_s(run_dir: &Path) -> Option<f64> {
    std::fs::read_to_string(run_dir.join(RUN_WALL))
        .ok()
        .and_then(|t| t.trim().parse::<f64>().ok())
        .filter(|v| v.is_finite() && *v >= 0.0)
}

/// Prints the report and writes `overview.png` into the run folder.
pub fn report_run(a: &RunReportArgs) -> Result<()> {
    print!("{}", report_text(a)?);
    Ok(())
}

/// The report's text (what `jetbed report run` prints); writes `overview.png` into the run folder.
pub fn report_text(a: &RunReportArgs) -> Result<String> {
    let scene_text = scene::base::merged_text(&a.scene)
        .with_context(|| format!("reading the scene {}", a.scene.display()))?;
    let whole = scene::Scene::from_str(&scene_text, &a.scene.display().to_string())
        .with_context(|| format!("parsing the scene {}", a.scene.display()))?;
    let scene_name = whole.name.clone().unwrap_or_default();
    let wall_s = if a.wall_s.is_nan() {
        recorded_wall_s(&a.run_dir).unwrap_or(f64::NAN)
    } else {
        a.wall_s
    };
    let gas = whole
        .fluid()
        .with_context(|| format!("the [fluid] section of {}", a.scene.display()))?;
    let mon = a.run_dir.join("fluid/monitors");
    let (series, area) = inlet_minus_outlet(&mon)?;
    let p_out = outlet_pressure_by_time(&mon)?;
    let t_end = Monitor::read(&mon.join("inletPressure.csv"))?
        .time
        .last()
        .copied()
        .context("inletPressure.csv has no rows")?;
    let window: Vec<f64> = series
        .iter()
        .filter(|(t, _)| *t >= 0.5 * t_end)
        .map(|p| p.1)
        .collect();
    let mean_dp = window.iter().sum::<f64>() / window.len().max(1) as f64;

    let cp_path = a.run_dir.join("dem/checkpoint.bin");
    let cp = dem::checkpoint::load(&cp_path)
        .with_context(|| format!("the DEM side's final state {}", cp_path.display()))?;
    let parts = &cp.sim.particles;
    let n = parts.position.len();
    let beads = parts.mass.iter().zip(&parts.radius).map(|(m, r)| {
        let volume = 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
        (*m, m / volume)
    });
    let g = gas.gravity_magnitude();
    let reference = metrics::bed_weight::buoyant_weight_per_area(beads, gas.density, g, area);
    let rel = (mean_dp - reference) / reference;

    let steps = CouplingRecord::read(&a.run_dir.join("dem/coupling.csv"))?;
    let figures = dem_log_figures(&a.run_dir.join("dem.log"));
    let mut out = String::new();
    let mut line = |s: String| {
        out.push_str(&s);
        out.push('\n');
    };
    let run = a.run_dir.file_name().unwrap_or_default().to_string_lossy();
    line(format!(
        "coupled run {run} of scene {scene_name} (fluid side: {})",
        a.fluid
    ));
    line(format!(
        "  simulated time        {t_end:.6} s in {} fluid steps, wall {:.1} s",
        steps.rows, wall_s
    ));
    let frozen = match figures.get("frozen").map(String::as_str) {
        None | Some("0") => String::new(),
        Some(k) => format!(" ({k} of them frozen)"),
    };
    line(format!(
        "  particles             {n}{frozen}, {:.0} DEM substeps",
        steps.sum("substeps")
    ));
    line(format!(
        "  bed pressure drop     {mean_dp:.2} Pa (inlet - outlet, mean over t >= {:.4} s, {} samples)",
        0.5 * t_end,
        window.len()
    ));
    line(format!(
        "  buoyant weight / area {reference:.2} Pa (bed area {area:.6e} m^2 from the inlet monitor)"
    ));
    line(format!("  relative difference   {:+.2} %", 100.0 * rel));
    if let Some(tap) = tap_minus_outlet(&mon.join("pressureTap.csv"), &p_out, 0.5 * t_end)? {
        line(format!(
            "  tap - outlet          {tap:.2} Pa (pressure-tap volume, same window)"
        ));
    }
    time_split(&mut line, &steps, wall_s);
    if let Some(v) = figures.get("particle_steps_per_s") {
        line(format!("  DEM particle-steps/s  {v} (substeps only)"));
    }
    if let Some(v) = figures.get("peak_rss_bytes_per_particle") {
        let whole = match figures.get("rank_peak_rss_bytes_max") {
            // several DEM ranks: their peaks summed, and the largest rank's
            Some(max) => format!("all DEM ranks' peaks summed; largest rank {max} bytes"),
            None => "whole DEM process".into(),
        };
        line(format!(
            "  DEM peak memory       {v} bytes per particle ({whole})"
        ));
    }
    let figure = a.run_dir.join("overview.png");
    let views: Vec<BeadView> = parts
        .position
        .iter()
        .zip(&parts.velocity)
        .map(|(x, v)| BeadView {
            x: x[0],
            y: x[1],
            speed: (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt(),
        })
        .collect();
    let (o, dx, c) = (gas.grid.origin, gas.grid.dx, gas.grid.cells);
    metrics::overview::draw_overview(
        &figure,
        &Overview {
            title: format!("run {run}, scene {scene_name}, fluid side {}", a.fluid),
            pressure_drop: &series,
            weight_per_area: reference,
            window_start: 0.5 * t_end,
            beads: &views,
            extent: (
                (o[0], o[0] + dx * c[0] as f64),
                (o[1], o[1] + dx * c[1] as f64),
            ),
        },
    )?;
    line(format!("  figure                {}", figure.display()));
    Ok(out)
}

/// The coupled-step time split and its shares.
fn time_split(line: &mut impl FnMut(String), steps: &CouplingRecord, wall_s: f64) {
    let (dem_s, interp_s, send_s, wait_s) = (
        steps.sum("dem_s"),
        steps.sum("interp_s"),
        steps.sum("exchange_s"),
        steps.sum("wait_s"),
    );
    let all = dem_s + interp_s + send_s + wait_s;
    let share = |x: f64| 100.0 * x / all.max(1e-9);
    line(format!(
        "  coupled steps         {all:.2} s of the wall time ({:.1} s before and after them: build, setup, output)",
        wall_s - all
    ));
    line(format!(
        "  DEM substeps          {dem_s:.2} s ({:.1} % of the coupled steps)",
        share(dem_s)
    ));
    line(format!(
        "  interpolation + drag  {interp_s:.2} s ({:.1} %)",
        share(interp_s)
    ));
    line(format!(
        "  deposition + send     {send_s:.2} s ({:.1} %)",
        share(send_s)
    ));
    line(format!(
        "  exchange (both)       {:.2} s ({:.1} %)",
        interp_s + send_s,
        share(interp_s + send_s)
    ));
    line(format!(
        "  waiting for the fluid {wait_s:.2} s ({:.1} %: its solve and the channel latency)",
        share(wait_s)
    ));
}

/// Mean of the tap pressure minus the outlet pressure over t >= `from`, if the run has a tap.
fn tap_minus_outlet(path: &Path, p_out: &HashMap<u64, f64>, from: f64) -> Result<Option<f64>> {
    if !path.exists() {
        return Ok(None);
    }
    let tap = Monitor::read(path)?;
    let d: Vec<f64> = tap
        .time
        .iter()
        .zip(tap.column("volAverage(p)")?)
        .filter(|(t, _)| **t >= from)
        .filter_map(|(t, p)| p_out.get(&t.to_bits()).map(|q| p - q))
        .collect();
    Ok((!d.is_empty()).then(|| d.iter().sum::<f64>() / d.len() as f64))
}

/// The DEM side's per-fluid-step record (`dem/coupling.csv`).
struct CouplingRecord {
    names: Vec<String>,
    table: Vec<Vec<f64>>,
    rows: usize,
}

impl CouplingRecord {
    fn read(path: &Path) -> Result<Self> {
        let (names, table) = read_csv(path)?;
        Ok(CouplingRecord {
            rows: table.len(),
            names,
            table,
        })
    }

    /// Sum of a column over the steps (0 for a column the record does not have).
    fn sum(&self, name: &str) -> f64 {
        match self.names.iter().position(|n| n == name) {
            Some(c) => self.table.iter().map(|r| r[c]).sum(),
            None => 0.0,
        }
    }
}

/// The DEM side's `DEM side figures:` line of dem.log as name -> value (empty if absent).
fn dem_log_figures(path: &Path) -> HashMap<String, String> {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    text.lines()
        .filter_map(|l| l.strip_prefix("DEM side figures:"))
        .flat_map(|rest| rest.split(','))
        .filter_map(|part| {
            let mut w = part.split_whitespace();
            Some((w.next()?.to_string(), w.next()?.to_string()))
        })
        .collect()
}
