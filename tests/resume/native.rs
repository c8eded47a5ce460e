//! An interrupted coupled run (native fluid side) resumes from the last checkpoint both sides
//! have: scripts/run_coupled.sh is stopped with SIGTERM to its process group after the step-30
//! checkpoints of a 60-step run (checkpoints every 10 steps), then run again without --force.
//! It must say it resumed from a step K > 0, finish with summary.txt, leave dem/coupling.csv
//! and fluid/monitors/*.csv continuous (every step once, times strictly increasing), and end in
//! the same particle state as an uninterrupted run, bit for bit: both sides' checkpoints hold
//! their complete state in binary and the exchange is deterministic.
//! Also: the DEM side refuses a checkpoint of another scene, and a fluid side that resumed at
//! another step than the DEM side, with messages that name what does not match. And a long run
//! made of pieces: a chunk stopped by its wall limit (`--wall-hours`), resumed, then extended
//! to a later end by editing only `end_time`, ends in the uninterrupted run's state bit for bit.

use crate::support::resume::*;
use std::process::Command;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// The uninterrupted reference run (resume_native_ref), run once for the tests of this file.
fn reference_once(ref_scene: &std::path::Path) {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| run_script(ref_scene, &["--force"]).status.success());
    assert!(ok, "reference run failed");
}

#[test]
fn interrupted_native_run_resumes_bitwise() {
    let _load = crate::shared();
    let t0 = Instant::now();
    let (ref_name, name) = ("resume_native_ref", "resume_native");
    let (ref_scene, scene_path) = (scene(ref_name), scene(name));
    reference_once(&ref_scene);
    let dir = run_dir(name);
    let _ = std::fs::remove_dir_all(&dir);
    let ready = |d: &std::path::Path| {
        dem_has(d, 30) && d.join("fluid/checkpoint/step_000000030.bin").is_file()
    };
    let cut = run_and_interrupt(&scene_path, name, &[], ready, Duration::from_secs(600));
    assert!(
        !cut.status.success(),
        "the interrupted run reported success"
    );
    assert!(
        !dir.join("summary.txt").exists(),
        "an interrupted run wrote summary.txt"
    );
    let k = resume_to_end(&scene_path, &[], name, STEPS);
    assert!(dir.join("summary.txt").is_file(), "no summary.txt");
    let dem_log = std::fs::read_to_string(dir.join("dem.log")).unwrap();
    assert!(
        dem_log.contains(&format!("fluid steps {k}..{STEPS}")),
        "dem.log: {dem_log}"
    );
    check_coupling_csv(&dir);
    check_monitors(&dir, &run_dir(ref_name));
    let (dx, dv, bitwise) = final_state_difference(&dir, &run_dir(ref_name));
    eprintln!(
        "native resume from step {k}: max |dx| = {dx:e} m, |dv| = {dv:e} m/s, bitwise {bitwise}"
    );
    assert!(
        bitwise,
        "final state differs from the uninterrupted run: |dx| {dx:e} m, |dv| {dv:e} m/s"
    );
    sides_resumed_at_different_steps_stop_with_both_steps(name, &scene_path);
    eprintln!(
        "interrupted_native_run_resumes_bitwise: {:.1} s",
        t0.elapsed().as_secs_f64()
    );
}

#[test]
fn resume_refuses_another_scene() {
    let _load = crate::shared();
    // A checkpoint of scene A given to scene B (another name), and to a changed text of A.
    let name = "resume_refuse";
    let a = scene(name);
    let dir = root().join("target/resume_tests/refuse");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let whole = scene::Scene::from_file(&a).unwrap();
    let sim = whole.dem().unwrap().build().unwrap();
    let cp = dir.join("step_000000010.bin");
    dem::checkpoint::save(
        &cp,
        &dem::checkpoint::CheckpointRef {
            format_version: dem::checkpoint::FORMAT_VERSION,
            scene_text: &std::fs::read_to_string(&a).unwrap(),
            csv_len: 0,
            next_vtk: 0,
            sim: &sim,
        },
    )
    .unwrap();
    std::fs::write(cp.with_extension("txt"), "fluid_step 10\nt 0.002\n").unwrap();
    let other = scene("resume_refuse_other");
    let changed = dir.join("changed.toml");
    let mut t: toml::Table = std::fs::read_to_string(&a).unwrap().parse().unwrap();
    let fluid = t["fluid"].as_table_mut().unwrap();
    fluid.insert("superficial_velocity".into(), toml::Value::Float(0.9));
    std::fs::write(&changed, toml::to_string(&t).unwrap()).unwrap();
    for (s, want) in [
        (
            &other,
            "is of scene `resume_refuse`, not of `resume_refuse_other`",
        ),
        (&changed, "different text of scene `resume_refuse`"),
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_jetbed"))
            .args(["run"])
            .arg(s)
            .args(["--couple", "resume_refuse", "--quiet", "--resume"])
            .arg(&cp)
            .arg("--output")
            .arg(dir.join("out"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(want), "{s:?}: {err}");
    }
}

/// With the checkpoints the finished run left (steps 50 and 60 on both sides), a DEM side
/// resumed at 60 and a fluid side resumed at 50 must both stop, the DEM side naming both steps.
fn sides_resumed_at_different_steps_stop_with_both_steps(name: &str, sc: &std::path::Path) {
    let dir = run_dir(name);
    let (k_dem, k_fluid) = (STEPS, STEPS - EVERY);
    let work = root().join("target/resume_tests/mismatch");
    let _ = std::fs::remove_dir_all(&work);
    std::fs::create_dir_all(work.join("dem")).unwrap();
    std::fs::copy(dir.join("dem/coupling.csv"), work.join("dem/coupling.csv")).unwrap();
    let fluid = Command::new(root().join("target/release/fluid_native"))
        .arg(sc)
        .arg("--out")
        .arg(work.join("fluid"))
        .args(["--run", "resume_mismatch_x", "--resume"])
        .arg(dir.join(format!("fluid/checkpoint/step_{k_fluid:09}.bin")))
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let dem = Command::new(env!("CARGO_BIN_EXE_jetbed"))
        .arg("run")
        .arg(sc)
        .args(["--couple", "resume_mismatch_x", "--quiet", "--resume"])
        .arg(dir.join(format!("dem/checkpoints/step_{k_dem:09}.bin")))
        .arg("--output")
        .arg(work.join("dem"))
        .output()
        .unwrap();
    let fl = fluid.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&dem.stderr);
    assert!(!dem.status.success(), "DEM side accepted a mismatched step");
    assert!(
        err.contains(&format!("resumed at fluid step {k_dem}"))
            && err.contains(&format!("sent step {k_fluid}")),
        "DEM side: {err}"
    );
    assert!(!fl.status.success(), "fluid side did not stop");
}

/// The scene of the chunk test ending at `end` (s) instead of 0.012 s (edited through the toml
/// crate: `fluid.end_time` and `simulation.duration`).
fn scene_ending_at(name: &str, end: f64) -> std::path::PathBuf {
    let p = scene(name);
    let mut t: toml::Table = std::fs::read_to_string(&p).unwrap().parse().unwrap();
    for (sec, key) in [("fluid", "end_time"), ("simulation", "duration")] {
        let section = t[sec].as_table_mut().unwrap();
        assert!(section.contains_key(key), "{sec}.{key} missing");
        section.insert(key.into(), toml::Value::Float(end));
    }
    std::fs::write(&p, toml::to_string(&t).unwrap()).unwrap();
    p
}

#[test]
fn chunked_then_extended_run_equals_a_straight_run() {
    let _load = crate::shared();
    let t0 = Instant::now();
    let name = "resume_chunks";
    let dir = run_dir(name);
    let _ = std::fs::remove_dir_all(&dir);
    // first half (0.006 s = 30 steps); a wall limit of 0.036 s has passed at the first look,
    // so the chunk ends at the first common checkpoint after it
    let half = scene_ending_at(name, 0.006);
    let chunk = run_script(&half, &["--wall-hours", "0.00001"]);
    let text = String::from_utf8_lossy(&chunk.stderr);
    assert_eq!(chunk.status.code(), Some(75), "chunk: {text}");
    assert!(text.contains("stopped at its wall limit"), "{text}");
    assert!(
        !dir.join("summary.txt").exists(),
        "a chunk wrote summary.txt"
    );
    let k = resume_to_end(&half, &[], name, STEPS / 2);
    // the finished half, the same scene ending later: extended, not started over
    let whole = scene_ending_at(name, 0.012);
    let ext = run_script(&whole, &[]);
    assert!(ext.status.success(), "the extension failed");
    let out = String::from_utf8_lossy(&ext.stdout);
    assert!(
        out.contains(&format!(
            "extending the finished run {name} from t = 0.006 s to 0.012 s"
        )),
        "{out}"
    );
    assert_eq!(resumed_step(&ext, name), STEPS / 2);
    assert!(dir.join("summary.txt").is_file() && dir.join("summary_until_0.006.txt").is_file());
    check_coupling_csv(&dir);
    // the report's wall time is every invocation's, so it holds all the coupled steps
    let summary = std::fs::read_to_string(dir.join("summary.txt")).unwrap();
    let outside: f64 = summary
        .split_once("s of the wall time (")
        .and_then(|(_, r)| r.split_whitespace().next()?.parse().ok())
        .unwrap_or_else(|| panic!("no time split in summary.txt:\n{summary}"));
    assert!(outside >= 0.0, "summary.txt: {summary}");
    reference_once(&scene("resume_native_ref"));
    let (dx, dv, bitwise) = final_state_difference(&dir, &run_dir("resume_native_ref"));
    assert!(
        bitwise,
        "chunked and extended run differs from the straight run: |dx| {dx:e} m, |dv| {dv:e} m/s"
    );
    // any other change of the finished run's scene is refused, naming the way out
    let mut other: toml::Table = std::fs::read_to_string(&whole).unwrap().parse().unwrap();
    let fluid = other["fluid"].as_table_mut().unwrap();
    fluid.insert("superficial_velocity".into(), toml::Value::Float(0.9));
    std::fs::write(&whole, toml::to_string(&other).unwrap()).unwrap();
    let refused = run_script(&whole, &[]);
    let err = String::from_utf8_lossy(&refused.stderr);
    assert_eq!(refused.status.code(), Some(3), "{err}");
    assert!(
        err.contains("another text of this scene") && err.contains("--force"),
        "{err}"
    );
    eprintln!(
        "chunked_then_extended_run_equals_a_straight_run: chunk ended at step {k}, {:.1} s",
        t0.elapsed().as_secs_f64()
    );
}
