//! `jetbed report study` end to end on a folder of two synthetic runs: the printed table's rows
//! against relative errors worked out by hand from the paper's experiment values, the four
//! outputs, a second run that skips its own output folder, and bad input (a wrongly named
//! folder, a missing line) that exits non-zero naming the problem and leaves the outputs alone.

use approx::assert_relative_eq;
use std::path::Path;
use std::process::{Command, Output};

fn jetbed(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_jetbed"))
        .args(args)
        .output()
        .expect("the jetbed binary runs")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A run folder with the two reports' printed lines, as `jetbed report ...` prints them.
fn write_run(dir: &Path, name: &str, dp_mean: f64, dp_std: f64, front: &str) {
    let run = dir.join(name);
    std::fs::create_dir_all(&run).unwrap();
    std::fs::write(
        run.join("pressure.txt"),
        format!(
            "dp_mean: {dp_mean}\ndp_mean_ci95: 3.1\ndp_std: {dp_std}\ndp_std_ci95: 1.2\nf_bub: 1.5\nsegments: 25\n"
        ),
    )
    .unwrap();
    std::fs::write(run.join("front.txt"), front).unwrap();
}

fn study_dir() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    write_run(
        dir.path(),
        "marginal_EB_WenYu",
        3741.465,
        26.196,
        "penetration_left: 0.0892\npenetration_right: nan\nfr_mean: 0.396\nframes: 6000\noutputs: x\n",
    );
    write_run(
        dir.path(),
        "slight_EB_Syam",
        3680.6,
        41.72,
        "penetration_left: 0.1189\npenetration_right: 0.1138\nfr_mean: 1.151\nframes: 6000\noutputs: x\n",
    );
    dir
}

#[test]
fn two_runs_give_the_table_and_its_outputs() {
    let dir = study_dir();
    let out = jetbed(&["report", "study", s(dir.path())]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    // marginal experiment 3563.3 Pa, 21.83 Pa, 0.0892 m, 0.495: ours are +5 %, +20 %, 0 %,
    // missing, -20 % of them by construction (3563.3 * 1.05 = 3741.465, 21.83 * 1.2 = 26.196,
    // 0.495 * 0.8 = 0.396); the slight run equals the slight experiment: 0 % everywhere
    for line in [
        "| ours | EB_WenYu | 3741.5 (+5.0 %) | 26.20 (+20.0 %) | 0.0892 (+0.0 %) | - | 0.396 (-20.0 %) |",
        "| ours | EB_Syam | 3680.6 (+0.0 %) | 41.72 (+0.0 %) | 0.1189 (+0.0 %) | 0.1138 (+0.0 %) | 1.151 (+0.0 %) |",
        "| experiment | - | 3563.3 ± 3.6 | 21.83 ± 0.66 | 0.0892 ± 0.0013 | 0.0895 ± 0.0008 | 0.495 ± 0.017 |",
        // the CIs as the paper gives them (13.75 Pa keeps its two decimals)
        "| experiment | - | 3680.6 ± 13.75 | 41.72 ± 2.13 | 0.1189 ± 0.005 | 0.1138 ± 0.0053 | 1.151 ± 0.113 |",
    ] {
        assert!(stdout.lines().any(|l| l == line), "no line\n{line}\nin\n{stdout}");
    }
    assert_eq!(stdout.matches("| ours |").count(), 2, "{stdout}");
    let report = dir.path().join("study_report");
    let md = std::fs::read_to_string(report.join("table4.md")).unwrap();
    assert_eq!(md, stdout, "table4.md is what was printed");
    let csv = std::fs::read_to_string(report.join("table4.csv")).unwrap();
    // 2 conditions x 5 paper rows + 2 runs, 5 metrics each, and the header
    assert_eq!(csv.lines().count(), 1 + (2 * 5 + 2) * 5);
    let rel: f64 = csv
        .lines()
        .find(|l| l.starts_with("marginal,ours,EB_WenYu,dp_std,"))
        .unwrap()
        .rsplit(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    // (26.196 - 21.83) / 21.83 = 0.2 up to the rounding of the decimal inputs (1e-12 relative)
    assert_relative_eq!(rel, 0.2, max_relative = 1e-12);
    for c in ["marginal", "slight"] {
        let img = image_size(&report.join(format!("table4_{c}.png")));
        assert!(img > 1000, "table4_{c}.png is {img} bytes");
    }
    // a second run skips its own output folder inside DIR
    let again = jetbed(&["report", "study", s(dir.path())]);
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
}

fn image_size(path: &Path) -> u64 {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(
        &bytes[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is not a PNG",
        path.display()
    );
    bytes.len() as u64
}

#[test]
fn bad_input_exits_non_zero_naming_it_and_keeps_the_outputs() {
    let dir = study_dir();
    let report = dir.path().join("study_report");
    let ok = jetbed(&["report", "study", s(dir.path())]);
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let before = std::fs::read(report.join("table4.csv")).unwrap();
    std::fs::write(report.join("table4.md"), "earlier table").unwrap();

    // a folder that is not <condition>_<variant>
    let bad = dir.path().join("marginal_EB_Wenyu");
    std::fs::create_dir(&bad).unwrap();
    let out = jetbed(&["report", "study", s(dir.path())]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("marginal_EB_Wenyu") && err.contains("allowed names"),
        "{err}"
    );
    assert!(
        err.contains("slight_flow_Syam"),
        "the allowed names are listed: {err}"
    );
    std::fs::remove_dir(&bad).unwrap();

    // a front.txt without its fr_mean line
    let front = dir.path().join("slight_EB_Syam").join("front.txt");
    std::fs::write(&front, "penetration_left: 0.1\npenetration_right: 0.1\n").unwrap();
    let out = jetbed(&["report", "study", s(dir.path())]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("fr_mean") && err.contains("front.txt"),
        "{err}"
    );

    // a value that is not a number
    std::fs::write(
        &front,
        "penetration_left: 0.1\npenetration_right: 0.1\nfr_mean: high\n",
    )
    .unwrap();
    let out = jetbed(&["report", "study", s(dir.path())]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("fr_mean") && err.contains("`high`"), "{err}");

    assert_eq!(
        std::fs::read_to_string(report.join("table4.md")).unwrap(),
        "earlier table"
    );
    assert_eq!(std::fs::read(report.join("table4.csv")).unwrap(), before);
    let leftovers: Vec<_> = std::fs::read_dir(&report)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains("partial"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
}
