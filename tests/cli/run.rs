//! The `jetbed run` command as a user drives it: Ctrl-C writes a checkpoint and exits cleanly,
//! `--resume` continues bitwise identically to an uninterrupted run, a bad scene exits non-zero
//! with a message naming the field.

use crate::beads::CONTACT_TOML;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

fn scene(dir: &Path) -> std::path::PathBuf {
    let text = format!(
        r#"
name = "cli"
[simulation]
duration = 0.02
{CONTACT_TOML}
[[walls]]
type = "box"
lo = [0.0, 0.0, 0.0]
hi = [0.015, 0.05, 0.015]
open = ["ymax"]
[[insert]]
type = "random"
diameter = 0.001231
density = 2615.0
count = 600
lo = [0.0, 0.0, 0.0]
hi = [0.015, 0.03, 0.015]
seed = 5
[output]
vtk_interval = 0.0
checkpoint_interval = 0.005
"#
    );
    let p = dir.join("scene.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn jetbed() -> Command {
    Command::new(env!("CARGO_BIN_EXE_jetbed"))
}

#[test]
fn ctrl_c_checkpoints_and_resume_matches_a_straight_run() {
    let dir = std::env::temp_dir().join(format!("jetbed_cli_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let sc = scene(&dir);
    let straight = jetbed()
        .args(["run", sc.to_str().unwrap(), "--quiet", "--output"])
        .arg(dir.join("a"))
        .output()
        .unwrap();
    assert!(
        straight.status.success(),
        "{}",
        String::from_utf8_lossy(&straight.stderr)
    );

    let child = jetbed()
        .args(["run", sc.to_str().unwrap(), "--quiet", "--output"])
        .arg(dir.join("b"))
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Signal once the run has visibly started (20 of its ~200 time-series rows written), so the
    // signal lands inside the run however fast the machine is; a run that still ends first is
    // a failure of this test, not a pass without resuming.
    let series = dir.join("b/timeseries.csv");
    let started = Instant::now();
    while std::fs::read_to_string(&series)
        .map(|t| t.lines().count())
        .unwrap_or(0)
        < 20
    {
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "the run wrote no time series in 120 s"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    let _ = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status();
    let t0 = Instant::now();
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "interrupted run failed: {stdout}");
    assert!(t0.elapsed() < Duration::from_secs(10));
    assert!(
        stdout.contains("Interrupted"),
        "the run ended before Ctrl-C took effect, so resume was not exercised: {stdout}"
    );
    let cp = dir.join("b/checkpoint.bin");
    let at_interrupt = dem::checkpoint::load(&cp).unwrap().sim.step;
    let resumed = jetbed()
        .args(["run", "--quiet", "--resume"])
        .arg(&cp)
        .arg("--output")
        .arg(dir.join("b"))
        .output()
        .unwrap();
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    let a = dem::checkpoint::load(&dir.join("a/checkpoint.bin"))
        .unwrap()
        .sim;
    let b = dem::checkpoint::load(&cp).unwrap().sim;
    assert!(
        at_interrupt < a.step,
        "the checkpoint at the interrupt (step {at_interrupt}) is not before the end ({})",
        a.step
    );
    assert_eq!(a.step, b.step);
    assert_eq!(
        a.particles, b.particles,
        "resumed run differs from the straight run"
    );
    let csv_a = std::fs::read_to_string(dir.join("a/timeseries.csv")).unwrap();
    let csv_b = std::fs::read_to_string(dir.join("b/timeseries.csv")).unwrap();
    assert_eq!(csv_a, csv_b);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_scene_exits_nonzero_naming_the_field() {
    let dir = std::env::temp_dir().join(format!("jetbed_cli_bad_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let sc = scene(&dir);
    let mut t: toml::Table = std::fs::read_to_string(&sc).unwrap().parse().unwrap();
    let contact = t["contact"].as_table_mut().unwrap();
    contact.insert("restitution".into(), toml::Value::Float(1.5));
    std::fs::write(&sc, toml::to_string(&t).unwrap()).unwrap();
    let out = jetbed()
        .args(["run", sc.to_str().unwrap(), "--quiet"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("contact.restitution") && err.contains("1.5"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}
