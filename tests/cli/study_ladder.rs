//! `jetbed study ladder` on the 400-bead column (scenes/validation/ladder_tiny.toml, 0.03 s
//! per run): a bad `--vary` is refused naming the key and its range before anything runs; each
//! row of ladder.csv holds the metric that the report pipeline (`jetbed export pressure`, then
//! `jetbed report pressure`) computes from the same run folder, the bed height of the final
//! checkpoint, and the cost that the run's `dem/coupling.csv` gives; rel_error and cost_ratio
//! follow from them; the reference's rows have rel_error 0 and cost_ratio 1; the second seed
//! differs from the first; a second call reuses every run.

use super::root;
use std::collections::HashMap;
use std::path::Path;
use std::process::{Command, Output};

const SCENE: &str = "scenes/validation/ladder_tiny.toml";
const FS: &str = "1000";
const RUNS: [&str; 3] = ["val_ladder_cg1", "val_ladder_cg2", "val_ladder_cg1_seed2"];

fn ladder(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_jetbed"))
        .args(["study", "ladder", SCENE])
        .args(args)
        .current_dir(root())
        .output()
        .unwrap()
}

fn jetbed(args: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_jetbed"))
        .args(args)
        .current_dir(root())
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

/// `name: value` of a report's printed lines.
fn printed(text: &str, name: &str) -> f64 {
    let line = text
        .lines()
        .find_map(|l| l.strip_prefix(&format!("{name}: ")))
        .unwrap_or_else(|| panic!("no {name} in {text}"));
    line.trim().parse().unwrap()
}

/// ladder.csv as (variant, metric) -> the six numbers after them.
fn read_ladder(path: &Path) -> HashMap<(String, String), [f64; 6]> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("variant,metric,reference,value,rel_error,wall_s,cost_per_sim_s,cost_ratio")
    );
    lines
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            assert_eq!(c.len(), 8, "{l}");
            let n: Vec<f64> = c[2..].iter().map(|x| x.parse().unwrap()).collect();
            ((c[0].into(), c[1].into()), n.try_into().unwrap())
        })
        .collect()
}

/// (wall, simulated) time of a run from its coupling.csv, summed here independently.
fn cost(run: &Path) -> (f64, f64) {
    let text = std::fs::read_to_string(run.join("dem/coupling.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let at = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let (mut wall, mut sim) = (0.0, 0.0);
    for l in lines {
        let c: Vec<f64> = l.split(',').map(|x| x.parse().unwrap_or(0.0)).collect();
        wall += ["dem_s", "interp_s", "exchange_s", "wait_s"]
            .iter()
            .map(|n| c[at(n)])
            .sum::<f64>();
        sim += c[at("dt_f")];
    }
    (wall, sim)
}

/// The largest of the measured overlaps (`max_overlap_pp`, `max_overlap_pw`, fractions of d)
/// over a run's coupling.csv, read here independently.
fn peak_overlap(run: &Path) -> f64 {
    let text = std::fs::read_to_string(run.join("dem/coupling.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let at = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let (pp, pw) = (at("max_overlap_pp"), at("max_overlap_pw"));
    lines
        .map(|l| {
            let c: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            c[pp].max(c[pw])
        })
        .fold(0.0, f64::max)
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs())
}

#[test]
fn the_ladder_reports_the_pipeline_metrics_and_costs_and_reuses_its_runs() {
    let out = root().join("target/cli_ladder");
    let _ = std::fs::remove_dir_all(&out);
    for r in RUNS {
        let _ = std::fs::remove_dir_all(root().join("target/runs").join(r));
    }
    let common = [
        "--end-time",
        "0.03",
        "--fs",
        FS,
        "--out",
        "target/cli_ladder",
    ];

    // refused before anything runs: a value outside the scene crate's range, an unknown key
    let bad = ladder(&[&["--vary", "spring_softening=1,1.5"][..], &common].concat());
    let e = String::from_utf8_lossy(&bad.stderr);
    assert!(!bad.status.success());
    assert!(
        e.contains("fidelity.spring_softening") && e.contains("(0, 1]"),
        "{e}"
    );
    let bad = ladder(&[&["--vary", "grid=0.001,0.002"][..], &common].concat());
    let e = String::from_utf8_lossy(&bad.stderr);
    assert!(
        e.contains("--vary grid") && e.contains("coarse_grain, spring_softening, dt_over_tau, dx"),
        "{e}"
    );
    assert!(
        !root().join("target/runs").join(RUNS[0]).exists(),
        "a refused ladder started a run"
    );

    let args = [&["--vary", "coarse_grain=1,2", "--seeds", "2"][..], &common].concat();
    let first = ladder(&args);
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let csv = out.join("ladder.csv");
    let rows = read_ladder(&csv);
    let csv_text = std::fs::read_to_string(&csv).unwrap();
    let png = std::fs::read(out.join("ladder.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");

    check_rows_against_the_runs(&out, &rows);
    check_reuse_and_extension(&args, &csv, &csv_text);
}

/// Each run's row of the ladder against its pressure record re-exported and reported by the
/// CLI, its final bed height and its cost, and the reference row's own errors and ratio.
fn check_rows_against_the_runs(out: &Path, rows: &HashMap<(String, String), [f64; 6]>) {
    let (ref_wall, ref_sim) = cost(&root().join("target/runs").join(RUNS[0]));
    for (run, variant) in RUNS.iter().zip(["cg1", "cg2", "cg1_seed2"]) {
        let dir = root().join("target/runs").join(run);
        let scene = out.join("scenes").join(format!("{run}.toml"));
        let rec = out.join(format!("check_{variant}.csv"));
        jetbed(&[
            "export",
            "pressure",
            dir.to_str().unwrap(),
            "--scene",
            scene.to_str().unwrap(),
            "--fs",
            FS,
            "--out",
            rec.to_str().unwrap(),
        ]);
        // the ladder's default segment is the whole record: n samples / fs
        let n = std::fs::read_to_string(&rec).unwrap().lines().count() - 1;
        let seg = format!("{:?}", n as f64 / 1000.0);
        let rep = jetbed(&[
            "report",
            "pressure",
            rec.to_str().unwrap(),
            "--fs",
            FS,
            "--segment",
            &seg,
        ]);
        let cp = dem::checkpoint::load(&dir.join("dem/checkpoint.bin")).unwrap();
        let y = &cp.sim.particles.position;
        let height = 2.0 * y.iter().map(|p| p[1]).sum::<f64>() / y.len() as f64;
        let (wall, sim) = cost(&dir);
        for (metric, want) in [
            ("dp_mean", printed(&rep, "dp_mean")),
            ("dp_std", printed(&rep, "dp_std")),
            ("f_bub", printed(&rep, "f_bub")),
            ("bed_height", height),
            ("peak_overlap_measured", peak_overlap(&dir)),
        ] {
            let r = rows[&(variant.to_string(), metric.to_string())];
            let reference = rows[&("cg1".to_string(), metric.to_string())][1];
            // same records, same code path for the pressure; the height summed in another
            // order: rounding only
            assert!(
                close(r[1], want, 1e-12),
                "{variant} {metric}: {} against {want}",
                r[1]
            );
            assert_eq!(r[0], reference, "{variant} {metric}: reference column");
            assert!(
                close(r[2], (r[1] - r[0]).abs() / r[0].abs(), 1e-12),
                "{variant} {metric} rel_error"
            );
            // the times summed in the same order from the same file: rounding only
            assert!(
                close(r[3], wall, 1e-12) && close(r[4], wall / sim, 1e-12),
                "{variant} cost"
            );
            assert!(
                close(r[5], (wall / sim) / (ref_wall / ref_sim), 1e-12),
                "{variant} cost_ratio"
            );
            if variant == "cg1" {
                assert_eq!((r[2], r[5]), (0.0, 1.0), "the reference's own row");
            }
        }
    }
    // another seed is another random fill: the noise floor is not zero
    assert!(rows[&("cg1_seed2".into(), "bed_height".into())][2] > 0.0);
}

/// A second call reuses the finished runs (nothing rerun, the same CSV); a later end time
/// extends each one from its end, keeping the rows it had.
fn check_reuse_and_extension(args: &[&str], csv: &Path, csv_text: &str) {
    let modified = |r: &str| {
        std::fs::metadata(root().join("target/runs").join(r).join("dem/coupling.csv"))
            .unwrap()
            .modified()
            .unwrap()
    };
    let before: Vec<_> = RUNS.iter().map(|r| modified(r)).collect();
    let again = ladder(args);
    let text = String::from_utf8_lossy(&again.stdout);
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    assert_eq!(text.matches("finished run reused").count(), 3, "{text}");
    let after: Vec<_> = RUNS.iter().map(|r| modified(r)).collect();
    assert_eq!(before, after, "a reused run was run again");
    assert_eq!(std::fs::read_to_string(csv).unwrap(), csv_text);

    // a later end extends every finished run from its end: the rows of the first 0.03 s kept
    // as they were, new ones up to t = 0.036 s
    let records = |r: &str| {
        std::fs::read_to_string(root().join("target/runs").join(r).join("dem/coupling.csv"))
            .unwrap()
    };
    let kept: Vec<String> = RUNS.iter().map(|r| records(r)).collect();
    let longer: Vec<&str> = args
        .iter()
        .map(|a| if *a == "0.03" { "0.036" } else { *a })
        .collect();
    let extended = ladder(&longer);
    let text = String::from_utf8_lossy(&extended.stdout);
    assert!(
        extended.status.success(),
        "{}",
        String::from_utf8_lossy(&extended.stderr)
    );
    assert_eq!(
        text.matches("extending the finished run").count(),
        3,
        "{text}"
    );
    for (r, old) in RUNS.iter().zip(&kept) {
        let new = records(r);
        assert!(
            new.starts_with(old.as_str()),
            "{r}: the first 0.03 s changed"
        );
        let last_t = |t: &str| -> f64 {
            let row = t.lines().last().unwrap();
            row.split(',').nth(1).unwrap().parse().unwrap()
        };
        assert!(
            approx::abs_diff_eq!(last_t(old), 0.03, epsilon = 1e-9),
            "{r}: ends at {}",
            last_t(old)
        );
        assert!(
            approx::abs_diff_eq!(last_t(&new), 0.036, epsilon = 1e-9),
            "{r}: extended to {}",
            last_t(&new)
        );
        assert!(new.lines().count() > old.lines().count(), "{r}");
    }
}

/// `--ranks 2` reaches the ladder's runs (the launch options `jetbed calibrate` shares): the
/// same variant on one process and on two DEM ranks paired with the native fluid side, each
/// under a scene name of its own (so that neither reuses the other's run), gives the same
/// metrics. Reference: the one-process run; the ranks' deposition and exchange are the whole
/// grid's to rounding (docs/mpi.md; `tests/faults/dem_ranks.rs` holds dp to 1e-6 of W/A), so
/// each metric within 1e-6 relative.
#[test]
fn ladder_runs_go_on_the_dem_ranks_asked_for() {
    let dir = root().join("target/validation/scenes");
    std::fs::create_dir_all(&dir).unwrap();
    let mut tables = vec![];
    for (ranks, conf) in [
        ("1", "fluid=native np=1"),
        ("2", "fluid=native np=1 ranks=2"),
    ] {
        let name = format!("val_ladder_ranks{ranks}");
        let scene = dir.join(format!("{name}.toml"));
        let base = root().join(SCENE);
        std::fs::write(
            &scene,
            format!("base = {:?}\nname = {name:?}\n", base.display().to_string()),
        )
        .unwrap();
        let run = root().join("target/runs").join(format!("{name}_cg1"));
        let out = root().join("target/runs").join(format!("{name}_ladder"));
        for d in [&run, &out] {
            let _ = std::fs::remove_dir_all(d);
        }
        jetbed(&[
            "study",
            "ladder",
            scene.to_str().unwrap(),
            "--vary",
            "coarse_grain=1",
            "--ranks",
            ranks,
            "--end-time",
            "0.01",
            "--fs",
            FS,
            "--out",
            out.to_str().unwrap(),
        ]);
        let written = std::fs::read_to_string(run.join("run.conf")).unwrap();
        assert_eq!(written.trim(), conf, "{}", run.display());
        tables.push(read_ladder(&out.join("ladder.csv")));
    }
    let (one, two) = (&tables[0], &tables[1]);
    assert_eq!(one.len(), two.len());
    for (key, a) in one {
        let b = two
            .get(key)
            .unwrap_or_else(|| panic!("no {key:?} on 2 ranks"));
        assert!(
            close(a[1], b[1], 1e-6),
            "{key:?}: {} against {}",
            a[1],
            b[1]
        );
    }
}
