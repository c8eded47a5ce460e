//! `scripts/run_coupled.sh SCENE --steps K` with either fluid side: the coupled run stops
//! cleanly after exactly K fluid steps (the DEM side records one row per step in
//! dem/coupling.csv, both sides end without error, the report is written), in its own run
//! folder NAME_stepsK. The scene is the small fluidized column of the validations
//! (scenes/validation/fluidized.toml, 2,000 beads); K = 3 is the reference (the request), not
//! anything the run produced. OpenFOAM: jetbedFoam's couplingProperties `maxSteps` (written by
//! generate_case.py --max-steps), which also writes the fields of the last step.

use crate::support::{renamed, renamed_scene, root, Fluid};
use std::process::Command;

const K: usize = 3;

fn run_steps(fluid: Fluid) -> std::path::PathBuf {
    let name = format!("steps_{}", fluid.arg());
    let path = renamed_scene("fluidized", &name);
    let out = Command::new("bash")
        .current_dir(root())
        .arg("scripts/run_coupled.sh")
        .arg(&path)
        .args(["--fluid", fluid.arg(), "--steps", &K.to_string()])
        .output()
        .expect("bash scripts/run_coupled.sh");
    let log = format!(
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    println!("{log}");
    assert!(
        out.status.success(),
        "run_coupled.sh --steps {K} failed:\n{log}"
    );
    let run = root().join(format!("target/runs/{name}_steps{K}"));
    let rows = std::fs::read_to_string(run.join("dem/coupling.csv")).unwrap();
    let steps: Vec<usize> = rows
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(steps, (0..K).collect::<Vec<_>>(), "DEM side's fluid steps");
    let summary = std::fs::read_to_string(run.join("summary.txt")).unwrap();
    assert!(
        summary.contains(&format!("in {K} fluid steps")),
        "summary:\n{summary}"
    );
    // The report's figure (`jetbed report run`): a PNG file, not an empty placeholder.
    let png = std::fs::read(run.join("overview.png")).expect("overview.png written");
    assert!(
        png.len() > 10_000 && png.starts_with(b"\x89PNG\r\n\x1a\n"),
        "overview.png is no PNG figure ({} bytes)",
        png.len()
    );
    let dem_log = std::fs::read_to_string(run.join("dem.log")).unwrap();
    assert!(
        dem_log.contains(&format!("fluid steps 0..{K} ({K} steps)")),
        "dem.log:\n{dem_log}"
    );
    run
}

#[test]
fn native_side_stops_after_k_steps() {
    run_steps(Fluid::Native);
}

#[test]
fn openfoam_side_stops_after_k_steps_and_writes_the_last_fields() {
    let run = run_steps(Fluid::OpenFoam);
    let log = std::fs::read_to_string(run.join("fluid.log")).unwrap();
    assert!(
        log.contains(&format!("maxSteps {K} reached")),
        "fluid.log has no maxSteps line"
    );
    // the last step's fields: time folder K dt_f (the scene's dt = 2e-4 s caps the step)
    let dt: f64 = 2.0e-4;
    let (t_fields, last) = std::fs::read_dir(run.join("fluid"))
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            let t: f64 = p.file_name()?.to_str()?.parse().ok()?;
            Some((t, p))
        })
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap();
    assert!(
        approx::abs_diff_eq!(t_fields, K as f64 * dt, epsilon = 1e-12),
        "latest time folder {t_fields}"
    );
    assert!(last.join("U").exists(), "{} has no U", last.display());
    // the last step's monitor row
    let inlet = std::fs::read_to_string(run.join("fluid/monitors/inletPressure.csv")).unwrap();
    let t_last: f64 = inlet
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        approx::abs_diff_eq!(t_last, K as f64 * dt, epsilon = 1e-12),
        "last monitor time {t_last}"
    );
}

/// A scene whose name would not make a run folder of its own ('/', '.', spaces) is refused
/// by the launch script before anything is built, started or removed, with a message that
/// names the key and the allowed characters; nothing is created for it under target/runs.
#[test]
fn launch_refuses_a_scene_name_that_is_no_run_name() {
    let dir = root().join("target/validation/scenes");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(root().join("scenes/validation/fluidized.toml")).unwrap();
    for bad in ["../escaped_run", "u0.9", "two words"] {
        let path = dir.join("bad_name.toml");
        std::fs::write(&path, renamed(&text, "val_fluidized", bad)).unwrap();
        let out = Command::new("bash")
            .current_dir(root())
            .arg("scripts/run_coupled.sh")
            .arg(&path)
            .output()
            .expect("bash scripts/run_coupled.sh");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{bad}: {err}");
        assert!(
            err.contains(&format!("scene name '{bad}'")) && err.contains("letters, digits"),
            "{bad}: {err}"
        );
        assert!(!root().join("target/runs").join(bad).exists(), "{bad}");
        assert!(!root().join("target/escaped_run").exists());
    }
}
