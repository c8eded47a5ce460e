//! `jetbed report pressure` end to end on generated records: the printed statistics of a pure
//! sinusoid against their closed forms, the four output files, and bad input that must exit
//! non-zero without creating or touching any output.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const FS: f64 = 100.0;
const DP0: f64 = 3563.3;
const A: f64 = 20.0;
const F: f64 = 1.5; // 9 whole periods per 6 s segment, 45 per 30 s record

/// A 30 s record at 100 Hz of `DP0 + A sin(2 pi F t)`, rows edited by `row`.
fn write_record(path: &Path, row: impl Fn(usize, String) -> String) {
    let mut s = String::from("t,dp\n");
    for i in 0..3000 {
        let t = i as f64 / FS;
        s += &row(i, format!("{t},{}", DP0 + A * (2.0 * PI * F * t).sin()));
        s.push('\n');
    }
    std::fs::write(path, s).unwrap();
}

fn jetbed(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_jetbed"))
        .args(args)
        .output()
        .expect("the jetbed binary runs")
}

/// The value printed on the line `name: value`.
fn printed(out: &Output, name: &str) -> f64 {
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout
        .lines()
        .find_map(|l| l.strip_prefix(&format!("{name}: ")))
        .unwrap_or_else(|| panic!("no `{name}:` line in\n{stdout}"));
    line.trim().parse().unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn a_sinusoid_record_gives_its_closed_form_statistics_and_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("marginal.csv");
    write_record(&csv, |_, r| r);
    let out = jetbed(&["report", "pressure", s(&csv), "--fs", "100"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // whole periods per segment: each segment's mean is DP0 and its sample variance is
    // (n/2) A^2 / (n-1) exactly (n = 600); only rounding of ~3563 Pa sums remains (1e-9 rel)
    let n: f64 = 600.0;
    assert!(approx::abs_diff_eq!(
        printed(&out, "dp_mean"),
        DP0,
        epsilon = 1e-9 * DP0
    ));
    let std = A * (n / 2.0 / (n - 1.0)).sqrt();
    assert!(approx::abs_diff_eq!(
        printed(&out, "dp_std"),
        std,
        epsilon = 1e-9 * std
    ));
    // identical segments: zero spread, so zero half-widths (to rounding)
    assert!(printed(&out, "dp_mean_ci95").abs() < 1e-8);
    assert!(printed(&out, "dp_std_ci95").abs() < 1e-8);
    // F lies on a bin of the 30 s record
    assert!(approx::abs_diff_eq!(
        printed(&out, "f_bub"),
        F,
        epsilon = 1e-9
    ));
    assert_eq!(printed(&out, "segments"), 5.0);
    let names: Vec<String> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| l.split(':').next().unwrap().to_string())
        .collect();
    assert_eq!(
        names,
        [
            "dp_mean",
            "dp_mean_ci95",
            "dp_std",
            "dp_std_ci95",
            "f_bub",
            "segments"
        ]
    );

    let folder = dir.path().join("marginal_pressure");
    let spectrum = std::fs::read_to_string(folder.join("spectrum.csv")).unwrap();
    assert!(spectrum.starts_with("f,amplitude\n"));
    assert_eq!(spectrum.lines().count(), 1 + 1501); // bins 0 ..= N/2 of N = 3000
    let acf = std::fs::read_to_string(folder.join("acf.csv")).unwrap();
    assert!(acf.starts_with("lag_s,r\n"));
    assert_eq!(acf.lines().count(), 1 + 1001); // lags 0 ..= 10 s
    for png in ["spectrum.png", "acf.png"] {
        let bytes = std::fs::read(folder.join(png)).unwrap();
        assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "{png} is no PNG");
        assert!(bytes.len() > 5_000, "{png}: {} bytes", bytes.len());
    }
    // nothing but the four outputs (no temporary files left)
    let mut names: Vec<String> = std::fs::read_dir(&folder)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        ["acf.csv", "acf.png", "spectrum.csv", "spectrum.png"]
    );
}

#[test]
fn one_segment_prints_nan_half_widths() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("r.csv");
    write_record(&csv, |_, r| r);
    let folder = dir.path().join("figs");
    let out = jetbed(&[
        "report",
        "pressure",
        s(&csv),
        "--segment",
        "30",
        "--out",
        s(&folder),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.lines().any(|l| l == "dp_mean_ci95: nan"), "{stdout}");
    assert!(stdout.lines().any(|l| l == "dp_std_ci95: nan"), "{stdout}");
    assert!(stdout.lines().any(|l| l == "segments: 1"), "{stdout}");
    assert!(folder.join("acf.png").is_file());
}

#[test]
fn bad_input_exits_non_zero_and_leaves_outputs_alone() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.csv");
    write_record(&bad, |i, r| {
        if i == 100 {
            format!("{},nan", i as f64 / FS)
        } else {
            r
        }
    });
    let out = jetbed(&["report", "pressure", s(&bad)]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("line 102") && stderr.contains("dp"),
        "{stderr}"
    );
    assert!(
        !dir.path().join("bad_pressure").exists(),
        "an output folder was created"
    );

    // a good run fills a folder; bad runs into it (a gap, a wrong --fs, too short a record for
    // one segment) change nothing there
    let good = dir.path().join("good.csv");
    write_record(&good, |_, r| r);
    let folder = dir.path().join("out");
    assert!(
        jetbed(&["report", "pressure", s(&good), "--out", s(&folder)])
            .status
            .success()
    );
    let before = snapshot(&folder);
    let gap = dir.path().join("gap.csv");
    write_record(&gap, |i, r| if i == 500 { String::new() } else { r });
    std::fs::write(
        &gap,
        std::fs::read_to_string(&gap).unwrap().replace("\n\n", "\n"),
    )
    .unwrap();
    let cases: [(&[&str], &str); 3] = [
        (&[s(&gap)], "t = 5.01"),
        (&[s(&good), "--fs", "50"], "--fs is 50 Hz"),
        (&[s(&good), "--discard", "27"], "one segment"),
    ];
    for (args, expected) in cases {
        let mut all = vec!["report", "pressure"];
        all.extend_from_slice(args);
        all.extend_from_slice(&["--out", s(&folder)]);
        let out = jetbed(&all);
        assert!(!out.status.success(), "{args:?} succeeded");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
        assert_eq!(snapshot(&folder), before, "{args:?} changed the outputs");
    }
}

/// Every file in `dir` with its bytes.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            let bytes = std::fs::read(&p).unwrap();
            (p, bytes)
        })
        .collect();
    files.sort();
    files
}
