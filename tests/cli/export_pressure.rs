//! `jetbed export pressure RUN --scene SCENE`: a run's tap-minus-outlet pressure sampled at a
//! fixed rate, as `jetbed report pressure` reads it. Monitors are written here from known
//! functions at uneven fluid-step times; the record must be those functions' difference at
//! t_k = t_0 + k / F_s (linear in time, so linear interpolation is exact), plus the freeboard
//! rho_g |g| (H - y_outlet) when the lab's exit-tap height H is given.

use std::path::Path;
use std::process::Command;

const SCENE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/fluidized_column.toml");

fn tap(t: f64) -> f64 {
    250.0 + 300.0 * t
}
fn outlet(t: f64) -> f64 {
    2.0 - 10.0 * t
}

/// Writes fluid/monitors/{pressureTap,outletPressure}.csv for times 0 .. ~0.1 s in uneven steps.
fn write_monitors(run: &Path) {
    let mon = run.join("fluid/monitors");
    std::fs::create_dir_all(&mon).unwrap();
    let times: Vec<f64> = (0..400)
        .map(|i| 2.5e-4 * i as f64 + 1e-4 * ((i * 5) % 2) as f64)
        .collect();
    let mut a = String::from("Time,volAverage(p)\n");
    let mut b = String::from("Time,Area,areaAverage(p)\n");
    for t in &times {
        a.push_str(&format!("{t:.9e},{:.12e}\n", tap(*t)));
        b.push_str(&format!("{t:.9e},3.125e-4,{:.12e}\n", outlet(*t)));
    }
    std::fs::write(mon.join("pressureTap.csv"), a).unwrap();
    std::fs::write(mon.join("outletPressure.csv"), b).unwrap();
}

fn export(run: &Path, extra: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_jetbed"))
        .args(["export", "pressure"])
        .arg(run)
        .args(["--scene", SCENE, "--fs", "100"])
        .args(extra)
        .output()
        .unwrap()
}

fn rows(path: &Path) -> Vec<(f64, f64)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,dp"));
    lines
        .map(|l| {
            let (t, v) = l.split_once(',').unwrap();
            (t.parse().unwrap(), v.parse().unwrap())
        })
        .collect()
}

#[test]
fn the_record_is_tap_minus_outlet_at_the_rate_plus_the_freeboard() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    write_monitors(&run);
    let out = export(&run, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let plain = rows(&run.join("pressure.csv"));
    // the monitors span 0 .. 0.09985 s: samples at 0, 0.01, ..., 0.09
    assert_eq!(plain.len(), 10);
    for (k, (t, dp)) in plain.iter().enumerate() {
        // 1e-12 s: t_k is computed as k / 100 from t_0 = 0
        assert!(
            approx::abs_diff_eq!(*t, k as f64 / 100.0, epsilon = 1e-12),
            "{t}"
        );
        // 1e-9 relative: round-off of the 12-digit monitor values and the interpolation weight
        let want = tap(*t) - outlet(*t);
        assert!(
            approx::abs_diff_eq!(*dp, want, epsilon = 1e-9 * want),
            "{t}: {dp} vs {want}"
        );
    }
    let with_freeboard = dir.path().join("lab.csv");
    let out = export(
        &run,
        &[
            "--exit-tap-height",
            "1.66",
            "--out",
            with_freeboard.to_str().unwrap(),
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // the scene's gas: rho_g = 1.2 kg/m^3, g = 9.81 m/s^2, outlet at 40 x 2.5 mm = 0.1 m
    let column = 1.2 * 9.81 * (1.66 - 0.1);
    for ((_, a), (_, b)) in plain.iter().zip(rows(&with_freeboard)) {
        assert!(
            (b - a - column).abs() < 1e-9 * a,
            "{b} - {a} is not {column}"
        );
    }
    assert!(String::from_utf8_lossy(&out.stdout).contains("freeboard_correction_pa: 18.36"));
}

#[test]
fn bad_input_is_refused_and_leaves_the_record_as_it_was() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    write_monitors(&run);
    assert!(export(&run, &[]).status.success());
    let before = std::fs::read(run.join("pressure.csv")).unwrap();
    // an exit tap below the model's outlet
    let out = export(&run, &["--exit-tap-height", "0.05"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--exit-tap-height"));
    // a monitor whose times go back
    let tap_file = run.join("fluid/monitors/pressureTap.csv");
    let text = std::fs::read_to_string(&tap_file).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines.swap(10, 11);
    std::fs::write(&tap_file, lines.join("\n")).unwrap();
    let out = export(&run, &[]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("does not come after"), "{err}");
    assert_eq!(std::fs::read(run.join("pressure.csv")).unwrap(), before);
}
