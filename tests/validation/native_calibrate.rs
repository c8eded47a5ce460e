//! The drag calibration procedure end to end with the Rust-native fluid side:
//! `jetbed calibrate scenes/validation/calibrate_small.toml --law wen_yu --values 0.85,0.95,1.05`
//! (three velocity-ramp runs of the 3,000-bead column of scenes/validation/umf.toml).
//!
//! Reference, per run: the Wen-Yu force balance of that run's packed bed with the drag diameter
//! psi d_p, written out from the published formula (Wen & Yu 1966, the per-particle form of
//! Gidaspow 1994; `crate::support::wen_yu_beta_d`, not the coupling crate's), solved cell by
//! cell on the voidage the fluid side held at the ramp's start (the end of the shared start-up
//! stage, scenes/validation/calibrate_small_startup.toml, t = 0.15 s of its run) in the two
//! network limits of tests/support/network.rs (columns in
//! parallel, layers in series), which bracket any flow the grid can carry. As in
//! tests/validation/native_umf.rs, each detected U_mf must lie within its bracket widened by 5 %
//! (the tolerance) on each side, and each bracket must be narrower than +-5 % about its
//! centre, so the check can fail.
//!
//! Then the calibration's own arithmetic against closed-form least squares of the three
//! (psi, U_mf) points: slope Sxy / Sxx, intercept, and psi* = (0.5325 - a) / b, to the 4
//! decimals summary.txt prints; calibrated.toml must hold psi* as the Wen-Yu drag. A second call
//! must reuse all three runs (no simulation) and write the same umf.csv. The start-up stage runs
//! once: the first run runs it, the other two reuse it.

use crate::support::network::{invert, Bed};
use crate::support::*;
use std::process::Command;

const RHO_G: f64 = 1.2;
const MU_G: f64 = 1.8e-5;
/// The values the test runs.
const VALUES: [f64; 3] = [0.85, 0.95, 1.05];
/// The end of the start-up stage's run (s): the beads every ramp starts from.
const STAGE_END: f64 = 0.15;
/// The measured U_mf the calibration aims at (reference/jetbed.toml, particles.u_mf).
const TARGET: f64 = 0.5325;

/// Drag per unit bed volume (Pa/m) at local superficial velocity `u` through voidage `eps`.
fn drag_gradient(psi: f64, eps: f64, u: f64) -> f64 {
    if eps >= 1.0 - 1e-12 || u <= 0.0 {
        return 0.0;
    }
    (1.0 - eps) * wen_yu_beta_d(psi * D_P, RHO_G, MU_G, eps, u / eps) * u / (eps * eps)
}

fn calibrate(values: &str) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_jetbed"))
        .current_dir(root())
        .args([
            "calibrate",
            "scenes/validation/calibrate_small.toml",
            "--law",
            "wen_yu",
            "--values",
            values,
        ])
        .output()
        .expect("jetbed calibrate");
    let text = format!(
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    (out.status.success(), text)
}

/// The number after `key` in `text`, up to the next space.
fn number_after(text: &str, key: &str) -> f64 {
    let rest = text
        .split(key)
        .nth(1)
        .unwrap_or_else(|| panic!("{key} not in:\n{text}"));
    rest.split_whitespace().next().unwrap().parse().unwrap()
}

#[test]
fn calibration_runs_find_each_beds_force_balance_umf_and_fit_them() {
    let build = Command::new("cargo")
        .current_dir(root())
        .args([
            "build",
            "--release",
            "-q",
            "-p",
            "fluid",
            "--bin",
            "fluid_native",
        ])
        .status()
        .expect("cargo build fluid_native");
    assert!(build.success());
    let runs = root().join("target/runs");
    if std::env::var_os("JETBED_REUSE_RUNS").is_none() {
        for v in VALUES {
            let dir = runs.join(format!(
                "val_cal_wen_yu_{}",
                format!("{v}").replace('.', "p")
            ));
            let _ = std::fs::remove_dir_all(dir);
        }
        let _ = std::fs::remove_dir_all(runs.join("val_cal_cal_wen_yu"));
        for e in std::fs::read_dir(&runs).into_iter().flatten().flatten() {
            if e.file_name()
                .to_string_lossy()
                .starts_with("val_cal_startup_")
            {
                let _ = std::fs::remove_dir_all(e.path());
            }
        }
    }
    let values = "0.85,0.95,1.05";
    let t0 = std::time::Instant::now();
    let (ok, text) = calibrate(values);
    let wall = t0.elapsed().as_secs_f64();
    println!("{text}");
    assert!(ok, "jetbed calibrate failed:\n{text}");
    // the stage ran once, for the first run, and the other two started from its run
    let stage_run = text
        .lines()
        .find_map(|l| l.split("running it first, as run ").nth(1))
        .unwrap_or_else(|| panic!("the start-up stage did not run:\n{text}"))
        .trim()
        .to_string();
    assert_eq!(text.matches("running it first").count(), 1, "{text}");
    assert_eq!(
        text.matches("start-up stage").count(),
        VALUES.len(),
        "{text}"
    );
    let stage_fields = field_files(&runs.join(&stage_run), Fluid::Native);
    let cal = runs.join("val_cal_cal_wen_yu");
    let csv = std::fs::read_to_string(cal.join("umf.csv")).unwrap();
    let rows: Vec<Vec<String>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    assert_eq!(rows.len(), VALUES.len(), "{csv}");
    let (n, area) = (3000.0, 0.02 * 0.01);
    let v_p = std::f64::consts::PI / 6.0 * D_P.powi(3);
    let weight = n * v_p * (RHO_P - RHO_G) * G / area;
    let mut umf = vec![];
    for (row, &psi) in rows.iter().zip(&VALUES) {
        let p: f64 = row[0].parse().unwrap();
        assert_eq!(p, psi);
        let value: f64 = row[1].parse().unwrap();
        let run = root().join(&row[4]);
        assert!(run.is_dir(), "{}", run.display());
        let bed = Bed::new(field_at(&stage_fields, STAGE_END), move |e, u| {
            drag_gradient(psi, e, u)
        });
        let u_columns = invert(|u| bed.dp_columns(u), 0.99 * weight, 5.0);
        let u_layers = invert(|u| bed.dp_layers(u), 0.99 * weight, 5.0);
        let centre = 0.5 * (u_columns + u_layers);
        let half = 0.5 * (u_layers - u_columns);
        println!(
            "psi {psi}: U_mf from the ramp {value:.4} m/s; Wen-Yu network bracket [{u_columns:.4}, \
             {u_layers:.4}] m/s (centre {centre:.4}, +-{:.2} %); measured vs centre {:+.2} %",
            100.0 * half / centre,
            100.0 * (value - centre) / centre
        );
        record(
            &format!("coupled_native_calibrate_psi{psi}"),
            "U_mf_m_s",
            centre,
            value,
            wall / VALUES.len() as f64,
        );
        assert!(
            half < 0.05 * centre,
            "psi {psi}: the bracket [{u_columns}, {u_layers}] m/s is wider than +-5 %"
        );
        assert!(
            value > 0.95 * u_columns && value < 1.05 * u_layers,
            "psi {psi}: U_mf {value} m/s outside [{u_columns}, {u_layers}] m/s widened by 5 %"
        );
        umf.push(value);
    }
    // closed-form least squares of the three points
    let m = VALUES.len() as f64;
    let (pbar, ubar) = (VALUES.iter().sum::<f64>() / m, umf.iter().sum::<f64>() / m);
    let sxx: f64 = VALUES.iter().map(|p| (p - pbar).powi(2)).sum();
    let sxy: f64 = VALUES
        .iter()
        .zip(&umf)
        .map(|(p, u)| (p - pbar) * (u - ubar))
        .sum();
    let slope = sxy / sxx;
    let p_star = (TARGET - (ubar - slope * pbar)) / slope;
    let summary = std::fs::read_to_string(cal.join("summary.txt")).unwrap();
    // summary.txt prints psi* with 4 decimals: half a unit of the last place
    let printed = number_after(&summary, "wen_yu = ");
    assert!(
        approx::abs_diff_eq!(printed, p_star, epsilon = 0.5e-4 + 1e-12),
        "{printed} vs {p_star}\n{summary}"
    );
    let part = std::fs::read_to_string(cal.join("calibrated.toml")).unwrap();
    let written = number_after(&part, "sphericity = ");
    // written with full precision ({:?}): equal to the closed form to round-off of 3-point sums
    assert!(
        approx::abs_diff_eq!(written, p_star, epsilon = 1e-9 * p_star.abs()),
        "{written} vs {p_star}"
    );
    let png = std::fs::read(cal.join("calibration.png")).unwrap();
    assert!(
        png.starts_with(b"\x89PNG\r\n\x1a\n") && png.len() > 5_000,
        "not a drawn PNG"
    );

    let (ok, again) = calibrate(values);
    assert!(ok, "second call failed:\n{again}");
    assert_eq!(
        again.matches("finished run reused").count(),
        VALUES.len(),
        "{again}"
    );
    assert_eq!(std::fs::read_to_string(cal.join("umf.csv")).unwrap(), csv);
}
