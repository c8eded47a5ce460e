//! One finished run's metrics and cost, computed with the study's report code from its run
//! folder: the bed pressure drop's statistics (`jetbed export pressure` then the
//! `jetbed report pressure` reduction), the front-face Froude metrics where the run recorded
//! the front face (`jetbed report front`), the bed height from the final DEM state, the
//! expected peak overlap of the scene and the measured one, and the wall and simulated time of
//! its coupled steps.

use crate::export::pressure::{record_csv, PressureExportArgs};
use crate::report::monitors::read_csv;
use anyhow::{ensure, Context, Result};
use metrics::ladder::RunCost;
use metrics::pressure::{self, PressureConfig};
use std::path::{Path, PathBuf};

/// How the pressure record is reduced.
#[derive(Clone, Copy, Debug)]
pub struct PressureSettings {
    /// Sampling rate of the exported record, Hz.
    pub fs: f64,
    /// Start-up time dropped, s.
    pub discard_s: f64,
    /// Segment length, s (None: the whole record after the discard is one segment).
    pub segment_s: Option<f64>,
}

/// The metrics and cost of the finished run in `run_dir` of the scene `scene`; the exported
/// pressure record is kept as `keep/pressure.csv`.
///
/// # Errors
/// Missing or malformed records (the reports' errors, naming the file).
pub fn measure(
    variant: &str,
    run_dir: &Path,
    scene: &Path,
    p: PressureSettings,
    keep: &Path,
) -> Result<RunCost> {
    let mut metrics: Vec<(String, f64)> = vec![];
    let mut push = |name: &str, v: f64| metrics.push((name.to_string(), v));
    let stats = pressure_of(run_dir, scene, p, keep)?;
    push("dp_mean", stats.dp_mean);
    push("dp_std", stats.dp_std);
    push("f_bub", stats.f_bub);
    if let Some(why) = front_unmeasurable(run_dir, scene)? {
        eprintln!("note: {variant}: no front-face metrics: {why}");
    } else {
        let map = crate::report::front::compute(run_dir, scene, 2.0)
            .with_context(|| format!("the front-face metrics of {}", run_dir.display()))?;
        let m = |x: metrics::front::Penetration| x.value().unwrap_or(f64::NAN);
        push("penetration_left", m(map.penetration_left));
        push("penetration_right", m(map.penetration_right));
        push("fr_mean", map.fr_mean);
    }
    let whole = scene::Scene::from_file(scene)?;
    push(
        "bed_height",
        bed_height(run_dir, whole.fluid()?.grid.origin[1])?,
    );
    if let Some(f) = &whole.fidelity {
        push("peak_overlap_expected", f.overlap.fraction_of_diameter);
    }
    if let Some(v) = measured_peak_overlap(run_dir)? {
        push("peak_overlap_measured", v);
    }
    let (wall_s, sim_s) = coupled_time(run_dir)?;
    Ok(RunCost {
        variant: variant.to_string(),
        metrics,
        wall_s,
        sim_s,
    })
}

/// Why the run's front-face metrics cannot be measured (None: they can): no record, or a bed
/// whose window grid (W x W from the distributor) does not reach the penetration line y = 8 cm.
fn front_unmeasurable(run_dir: &Path, scene: &Path) -> Result<Option<String>> {
    if !run_dir.join(crate::report::front::RUN_RECORD).is_file() {
        return Ok(Some(format!(
            "the run wrote no {}",
            crate::report::front::RUN_RECORD
        )));
    }
    let (width, dp) = crate::report::front::scene_geometry(scene)?;
    Ok(metrics::front::FroudeSettings::study(width, dp)
        .validate()
        .err()
        .map(|e| format!("the study's windows on a bed {width} m wide: {e}")))
}

/// The `jetbed report pressure` statistics of the run's exported `t,dp` record.
fn pressure_of(
    run_dir: &Path,
    scene: &Path,
    p: PressureSettings,
    keep: &Path,
) -> Result<pressure::PressureStats> {
    let args = PressureExportArgs {
        run_dir: run_dir.to_path_buf(),
        scene: scene.to_path_buf(),
        fs: p.fs,
        exit_tap_height: None,
        out: None,
    };
    let (csv, _, _) = record_csv(&args)?;
    std::fs::create_dir_all(keep).with_context(|| format!("creating {}", keep.display()))?;
    let file = keep.join("pressure.csv");
    crate::report::files::write_one(&file, &csv)?;
    let record = pressure::read_record(&file, Some(p.fs))?;
    let skip = (p.discard_s * record.fs).round() as usize;
    ensure!(
        record.dp.len() > skip + 2,
        "{}: {} samples at {} Hz, fewer than the discard of {} s plus 3",
        file.display(),
        record.dp.len(),
        p.fs,
        p.discard_s
    );
    let segment_s = p
        .segment_s
        .unwrap_or((record.dp.len() - skip) as f64 / record.fs);
    let config = PressureConfig {
        discard_s: p.discard_s,
        segment_s,
        ..PressureConfig::default()
    };
    pressure::pressure_stats(&record, &config)
        .with_context(|| format!("reducing {}", file.display()))
}

/// The bed height, m: twice the mean height of the particle centres above the distributor
/// `floor_y` in the run's final DEM state (a bed of uniform solid fraction from the floor up to
/// H has its mean centre height at H / 2).
pub fn bed_height(run_dir: &Path, floor_y: f64) -> Result<f64> {
    let cp: PathBuf = run_dir.join("dem/checkpoint.bin");
    let state = dem::checkpoint::load(&cp)
        .with_context(|| format!("the final DEM state {}", cp.display()))?;
    let pos = &state.sim.particles.position;
    ensure!(!pos.is_empty(), "{}: no particle", cp.display());
    let mean = pos.iter().map(|p| p[1] - floor_y).sum::<f64>() / pos.len() as f64;
    Ok(2.0 * mean)
}

/// The largest particle-particle or particle-wall overlap of the run as a fraction of the
/// (parcel) diameter: the maximum of `max_overlap_pp` and `max_overlap_pw` over the rows of
/// `dem/coupling.csv` (None for a record written before those columns existed).
pub fn measured_peak_overlap(run_dir: &Path) -> Result<Option<f64>> {
    let (names, rows) = read_csv(&run_dir.join("dem/coupling.csv"))?;
    let cols: Vec<usize> = ["max_overlap_pp", "max_overlap_pw"]
        .iter()
        .filter_map(|n| names.iter().position(|c| c == n))
        .collect();
    if cols.len() < 2 {
        return Ok(None);
    }
    Ok(Some(
        rows.iter()
            .flat_map(|r| cols.iter().map(move |&c| r[c]))
            .fold(0.0, f64::max),
    ))
}

/// (wall time, simulated time) of the run's coupled steps, s: the sums over `dem/coupling.csv`
/// of the DEM side's step times (`dem_s + interp_s + exchange_s + wait_s`, the fluid solve
/// being in the wait) and of the fluid steps `dt_f`. The file keeps its rows across a resume,
/// so an interrupted and resumed run counts every step once; the start-up of each side (build,
/// mesh, first state) is not included.
pub fn coupled_time(run_dir: &Path) -> Result<(f64, f64)> {
    let path = run_dir.join("dem/coupling.csv");
    let (names, rows) = read_csv(&path)?;
    let col = |n: &str| {
        names
            .iter()
            .position(|c| c == n)
            .with_context(|| format!("{} has no column {n}", path.display()))
    };
    let wall_cols = [
        col("dem_s")?,
        col("interp_s")?,
        col("exchange_s")?,
        col("wait_s")?,
    ];
    let dt = col("dt_f")?;
    let wall = rows
        .iter()
        .map(|r| wall_cols.iter().map(|&c| r[c]).sum::<f64>())
        .sum();
    let sim: f64 = rows.iter().map(|r| r[dt]).sum();
    ensure!(sim > 0.0, "{}: no coupled step", path.display());
    Ok((wall, sim))
}
