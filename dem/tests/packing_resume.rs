//! A bed generation stopped part way (dem::packing::resume) goes on from its checkpoint to the
//! same bed, bit for bit, as one that was never stopped: stopped in the tiled bed's settle,
//! in its unload ramp and in the real law's relaxation. Checkpoints written at every check do
//! not change the bed either, and a finished bed leaves no resume file.

#[path = "../../tests/support/beads.rs"]
mod beads;
use beads::{CONTACT_TOML, D_P as D};
use dem::packing::{resume, settled_bed, Bed, BedOptions, BedSpec, RelaxLimits};
use dem::run::Progress;
use dem::{DemError, Scene};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// 300 beads of the study in a 5 d box (the cache test's bed, a little larger).
fn scene() -> String {
    let w = 5.0 * D;
    format!(
        r#"
name = "resume_test"
[simulation]
duration = 1.0
dt_over_tau = 0.05
gravity = [0.0, -9.81, 0.0]
{CONTACT_TOML}
[[walls]]
type = "box"
lo = [0.0, 0.0, 0.0]
hi = [{w}, 0.1, {w}]
open = ["ymax"]
[[insert]]
type = "random"
diameter = 0.001231
density = 2615.0
count = 300
lo = [0.0, 0.0, 0.0]
hi = [{w}, 0.1, {w}]
"#
    )
}

fn cache_dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("resume_{name}"));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// When to stop, from (step, total, reports of the stage so far).
type Rule = fn(u64, u64, u32) -> bool;

/// Raises `flag` at the first progress report of stage `stage` that `when` (step, total,
/// reports of the stage so far) accepts.
struct StopAt {
    current: Arc<Mutex<String>>,
    stage: &'static str,
    when: Rule,
    seen: Mutex<u32>,
    flag: Arc<AtomicBool>,
}

impl Progress for StopAt {
    fn update(&self, step: u64, total: u64, _time: f64) {
        if *self.current.lock().unwrap() != self.stage {
            return;
        }
        let mut seen = self.seen.lock().unwrap();
        *seen += 1;
        if (self.when)(step, total, *seen) {
            self.flag.store(true, Ordering::Relaxed);
        }
    }
    fn finish(&self, _cleanly: bool) {}
}

fn options(dir: &Path) -> BedOptions {
    BedOptions {
        cache_dir: Some(dir.to_path_buf()),
        relax: Some(RelaxLimits {
            min_steps: 300,
            max_steps: 400,
            ..Default::default()
        }),
        ..Default::default()
    }
}

fn same_bed(a: &Bed, b: &Bed, what: &str) {
    // (assert!, not assert_eq!: a failure would print every bead.)
    assert!(
        a.sim.particles == b.sim.particles,
        "{what}: particles differ"
    );
    assert!(
        a.sim.neighbours == b.sim.neighbours,
        "{what}: pair lists differ"
    );
    assert_eq!(a.sim.time.to_bits(), b.sim.time.to_bits(), "{what}: time");
    assert_eq!(a.timings.relax_steps, b.timings.relax_steps, "{what}");
    assert_eq!(
        a.timings.unload_bead_steps, b.timings.unload_bead_steps,
        "{what}: unload work"
    );
}

#[test]
fn a_stopped_generation_goes_on_to_the_same_bed() {
    let text = scene();
    let sc = Scene::from_str(&text, "resume").unwrap();
    let spec = BedSpec::from_scene(&sc, 1, 5.0).unwrap();
    let key = spec.key();
    let reference = settled_bed(&spec, &text, &options(&cache_dir("reference"))).unwrap();
    assert!(!reference.from_cache);

    // Checkpoints at every check (every 50-100 steps) leave the bed as it was, and a finished
    // bed removes its resume files.
    let dir = cache_dir("every_check");
    let opts = BedOptions {
        checkpoint_every: Some(Duration::ZERO),
        ..options(&dir)
    };
    same_bed(
        &settled_bed(&spec, &text, &opts).unwrap(),
        &reference,
        "checkpoints at every check",
    );
    assert!(!resume::header_path(&dir, &key).exists());
    assert!(!resume::sim_path(&dir, &key).exists());

    // Where to stop: the tiled bed's settle (its second check), the middle of the unload's
    // planned steps (always inside the ramp: it spans 10 to 10 + 2 e periods of 20 + 2 e, with
    // e the e-folds of the unload), the relaxation's second report.
    let stops: [(&str, &'static str, Rule); 3] = [
        ("settle", "unload", |_, _, seen| seen == 2),
        ("ramp", "unload", |step, total, _| step >= total / 2),
        ("relax", "relax", |_, _, seen| seen == 2),
    ];
    for (name, stage, when) in stops {
        let dir = cache_dir(name);
        let current = Arc::new(Mutex::new(String::new()));
        let flag = Arc::new(AtomicBool::new(false));
        let seen_stage = current.clone();
        let opts = BedOptions {
            stop: Some(flag.clone()),
            stage: Some(Arc::new(move |s: &str| {
                *seen_stage.lock().unwrap() = s.to_string()
            })),
            progress: Some(Arc::new(StopAt {
                current,
                stage,
                when,
                seen: Mutex::new(0),
                flag: flag.clone(),
            })),
            ..options(&dir)
        };
        match settled_bed(&spec, &text, &opts) {
            Err(DemError::Stopped) => {}
            Err(e) => panic!("{name}: {e}"),
            Ok(_) => panic!("{name}: the generation was not stopped"),
        }
        assert!(
            flag.load(Ordering::Relaxed),
            "{name}: the stop was not raised"
        );
        assert!(
            resume::header_path(&dir, &key).exists(),
            "{name}: no resume file after the stop"
        );
        assert!(
            !dir.join(format!("{key}.bin")).exists(),
            "{name}: a bed cached"
        );
        let resumed = settled_bed(&spec, &text, &options(&dir)).unwrap();
        assert!(!resumed.from_cache);
        same_bed(&resumed, &reference, name);
        assert!(
            !resume::header_path(&dir, &key).exists(),
            "{name}: the resume file stays after the bed is made"
        );
    }
}
