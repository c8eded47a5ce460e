//! A scene with a start-up stage (`[start] stage`) on DEM ranks: `jetbed couple` runs the stage
//! on one process (or reuses its finished run), and every rank of the scene's run reads the
//! stage's final state and takes its box (dem_mpi_coupled --start-from, docs/mpi.md).
//! Reference: the one-process run of the same scene from the same stage. The scene: the drag
//! calibration's CI column (scenes/validation/calibrate_small.toml: 3,000 beads settled by
//! its stage for 0.15 s, then the gas ramped), K = 30 fluid steps, on 2 slabs and on a 2 x 1 x
//! 2 grid: each must say it started from the stage, and its bed pressure drop series and final
//! positions must be the one process's up to reassociated sums: 1e-6 of the mean pressure drop
//! at every sample and 1e-9 m (the settled bed's contacts and their tangential histories are
//! carried to the ranks by particle id). The bounds were set after the first runs: a first
//! guess of 1e-12 m missed the grid's 4.0e-12 m (2 slabs: 5.7e-13 m; dp equal to 1e-7 Pa, the
//! monitors' printed resolution, 2026-12-25); with the histories left behind on purpose (a
//! mutation) the dp differs by 0.23 Pa (1.5e-3 of the mean) and the positions by 7.1e-6 m, so
//! the bounds sit three orders of magnitude from either.

use crate::support::resume::{final_state_difference, run_script};
use crate::support::{bed_pressure_drop, root};
use std::path::{Path, PathBuf};

const K: u64 = 30;

/// target/validation/scenes/NAME.toml: the calibration column named NAME, its base and stage
/// named by absolute paths (the stage file itself unchanged, so every run shares its run).
fn scene(name: &str) -> PathBuf {
    let dir = root().join("scenes/validation");
    let text = std::fs::read_to_string(dir.join("calibrate_small.toml")).unwrap();
    let mut t: toml::Table = text.parse().unwrap();
    let abs = |f: &str| toml::Value::String(dir.join(f).display().to_string());
    t.insert("name".into(), toml::Value::String(name.into()));
    t.insert("base".into(), abs("umf.toml"));
    t["start"]
        .as_table_mut()
        .unwrap()
        .insert("stage".into(), abs("calibrate_small_startup.toml"));
    let out = root().join("target/validation/scenes");
    std::fs::create_dir_all(&out).unwrap();
    let p = out.join(format!("{name}.toml"));
    std::fs::write(&p, toml::to_string(&t).unwrap()).unwrap();
    p
}

/// Runs scene `name` for K steps with the DEM options `ranks`; its run folder.
fn run(name: &str, ranks: &[&str]) -> PathBuf {
    let k = K.to_string();
    let mut args = vec!["--force", "--steps", &k];
    args.extend(ranks);
    let out = run_script(&scene(name), &args);
    assert!(out.status.success(), "{name} {args:?} failed");
    root().join(format!("target/runs/{name}_steps{K}"))
}

fn dem_log(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("dem.log")).unwrap_or_default()
}

#[test]
fn dem_ranks_start_from_the_one_process_stage() {
    let _serial = crate::serial();
    let one = run("stage_ranks_one", &[]);
    let dp1 = bed_pressure_drop(&one);
    assert!(dp1.len() as u64 >= K / 2, "{} monitor samples", dp1.len());
    let mean = dp1.iter().map(|s| s.1).sum::<f64>() / dp1.len() as f64;
    assert!(
        mean > 10.0,
        "the gas flows through the bed: mean dp {mean} Pa"
    );
    for (name, ranks, on) in [
        ("stage_ranks_slabs", &["--ranks", "2"][..], "2 ranks"),
        (
            "stage_ranks_grid",
            &["--ranks", "4", "--grid", "2x1x2"][..],
            "4 ranks",
        ),
    ] {
        let dir = run(name, ranks);
        let log = dem_log(&dir);
        assert!(
            log.contains("starting from the stage's final state")
                && log.contains(&format!("DEM side on {on}: fluid steps 0..{K}")),
            "{ranks:?}: not started from the stage on {on}:\n{log}"
        );
        let dp = bed_pressure_drop(&dir);
        assert_eq!(dp.len(), dp1.len(), "{ranks:?}: monitor samples");
        let dev = dp
            .iter()
            .zip(&dp1)
            .map(|(a, b)| (a.1 - b.1).abs())
            .fold(0.0f64, f64::max);
        let (dx, dv, _) = final_state_difference(&dir, &one);
        println!(
            "{ranks:?}: mean dp {mean:.6} Pa (one process); largest dp difference {dev:e} Pa, \
             final positions {dx:e} m, velocities {dv:e} m/s"
        );
        assert!(dev <= 1e-6 * mean, "{ranks:?}: dp differs by {dev:e} Pa");
        assert!(dx <= 1e-9, "{ranks:?}: positions differ by {dx:e} m");
    }
}
