//! Settled beds from the packing generator (dem::packing) at CI size: a box and a small
//! semicircular jet bed of the study's beads, each checked against the acceptance criteria of
//! docs/packing.md and the LIGGGHTS poured bed; the cache key and the cached state; a stopped
//! generation resumed to the same bed.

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

/// The study's bead and law (reference/jetbed.toml: d = 1.231 mm, rho = 2615 kg/m^3,
/// k_n = 5e5 N/m, e = 0.9165, mu = 0.2173, dt = tau/20), in walls given by `walls`.
fn scene(walls: &str, count: usize, hi: [f64; 3]) -> String {
    format!(
        r#"
name = "packing_test"
[simulation]
duration = 1.0
dt_over_tau = 0.05
gravity = [0.0, -9.81, 0.0]
{CONTACT_TOML}
{walls}
[[insert]]
type = "random"
diameter = 0.001231
density = 2615.0
count = {count}
lo = [0.0, 0.0, 0.0]
hi = [{}, {}, {}]
"#,
        hi[0], hi[1], hi[2]
    )
}

/// Solid fraction of the core of LIGGGHTS 3.8's poured 3000-bead column of the same beads
/// (scenes/regression/settle_column.toml, docs/liggghts.md "Full set": 0.6046).
const LIGGGHTS_POURED: f64 = 0.6046;
/// Random close packing of equal spheres, 0.64 (Scott and Kilgour 1969: 0.637; Berryman 1983:
/// 0.64 +- 0.02): no random packing is denser.
const RCP: f64 = 0.64;

fn cache_dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn check(text: &str, name: &str) {
    let sc = Scene::from_str(text, name).unwrap();
    let spec = BedSpec::from_scene(&sc, 1, 10.0).unwrap();
    let opts = BedOptions {
        cache_dir: Some(cache_dir(name)),
        ..Default::default()
    };
    let bed = settled_bed(&spec, text, &opts).unwrap();
    let m = bed.metrics;
    eprintln!("{name}: {m:?} {:?}", bed.timings);
    assert_eq!(m.count, spec.count);
    // Acceptance (docs/packing.md): bulk coordination >= 5 (2 d from walls and surface left out).
    assert!(
        m.bulk_coordination >= 5.0,
        "{name}: bulk coordination {}",
        m.bulk_coordination
    );
    assert!(
        m.bulk_count > spec.count / 10,
        "{name}: bulk of {} beads",
        m.bulk_count
    );
    // No overlap above 0.5 % of d: the real spring under the bed's weight gives ~1e-5 d.
    assert!(
        m.max_pair_overlap < 0.005,
        "{name}: pair overlap {} d",
        m.max_pair_overlap
    );
    assert!(
        m.max_wall_overlap < 0.005,
        "{name}: wall overlap {} d",
        m.max_wall_overlap
    );
    // Every bead inside the walls: its centre at least r (less the allowed overlap) inside.
    assert!(
        m.min_centre_clearance > 0.495,
        "{name}: clearance {} d",
        m.min_centre_clearance
    );
    // At rest the floor carries the weight: the static balance, within 1 %.
    assert!(
        approx::abs_diff_eq!(m.floor_load_ratio, 1.0, epsilon = 0.01),
        "{name}: floor load {}",
        m.floor_load_ratio
    );
    // Packing against the LIGGGHTS pour: the generator settles and unloads the bed with a small
    // friction (0.02, nearly the paper's frictionless 64 %) and relaxes it with the scene's, so
    // its core must be at least as dense as the pour with the scene's friction (less its 0.01
    // realisation spread) and no denser than random close packing (+0.005: sampling error and
    // the core's finite size).
    assert!(
        m.core_solid_fraction >= LIGGGHTS_POURED - 0.01 && m.core_solid_fraction <= RCP + 0.005,
        "{name}: core solid fraction {}",
        m.core_solid_fraction
    );
}

#[test]
fn box_bed_meets_the_acceptance_criteria() {
    // The 16 d box of the LIGGGHTS poured column (scenes/regression/settle_column.toml).
    let w = 16.0 * D;
    let walls = format!(
        "[[walls]]\ntype = \"box\"\nlo = [0.0, 0.0, 0.0]\nhi = [{w}, 0.1, {w}]\nopen = [\"ymax\"]"
    );
    check(&scene(&walls, 3000, [w, 0.1, w]), "box");
}

#[test]
fn semicircular_bed_meets_the_acceptance_criteria() {
    let (width, depth) = (26.0 * D, 13.0 * D);
    let walls = format!(
        "[[walls]]\ntype = \"jet_bed\"\nwidth = {width}\nmax_depth = {depth}\ncenter_x = {}",
        0.5 * width
    );
    check(&scene(&walls, 3000, [width, 0.1, depth]), "jet_bed");
}

/// `count` beads of the study in a 5 d box, open at the top.
fn small_box(count: usize) -> String {
    let w = 5.0 * D;
    let walls = format!(
        "[[walls]]\ntype = \"box\"\nlo = [0.0, 0.0, 0.0]\nhi = [{w}, 0.1, {w}]\nopen = [\"ymax\"]"
    );
    scene(&walls, count, [w, 0.1, w])
}

/// The cache: a second call with the same spec loads the identical state from
/// target/.../<key>.bin; a changed parameter gives another key. (A small bed with a short
/// relaxation: what is checked is the cache, not the packing.)
#[test]
fn cached_bed_is_identical_and_keys_follow_the_parameters() {
    let text = small_box(200);
    let sc = Scene::from_str(&text, "cache").unwrap();
    let spec = BedSpec::from_scene(&sc, 1, 5.0).unwrap();
    let opts = BedOptions {
        cache_dir: Some(cache_dir("cache")),
        relax: Some(dem::packing::RelaxLimits {
            min_steps: 100,
            max_steps: 200,
            ..Default::default()
        }),
        ..Default::default()
    };
    let bed = settled_bed(&spec, &text, &opts).unwrap();
    assert!(!bed.from_cache);
    assert_eq!(bed.sim.particles.len(), 200);
    let path = bed.path.clone().unwrap();
    assert!(path.ends_with(format!("{}.bin", spec.key())));
    let again = settled_bed(&spec, &text, &opts).unwrap();
    assert!(again.from_cache);
    assert_eq!(again.sim.particles, bed.sim.particles);
    assert_eq!(again.sim.neighbours, bed.sim.neighbours);
    // Every parameter the bed depends on is in the key.
    let base = spec.key();
    let changes: &[fn(&mut BedSpec)] = &[
        |s| s.seed += 1,
        |s| s.count += 1,
        |s| s.diameter *= 1.001,
        |s| s.density *= 1.001,
        |s| s.coefficients.pp.kn *= 1.001,
        |s| s.coefficients.pp.friction *= 1.001,
        |s| s.gravity *= 1.001,
        |s| s.dt *= 1.001,
        |s| s.block_diameters += 1.0,
        |s| s.hi[0] *= 1.001,
        |s| {
            s.walls.pop();
        },
        |s| s.version += 1,
        |s| s.route = dem::packing::Route::UnloadBlock,
    ];
    for (k, change) in changes.iter().enumerate() {
        let mut other = spec.clone();
        change(&mut other);
        assert_ne!(other.key(), base, "change {k} kept the key");
    }
    assert_eq!(spec.clone().key(), base);
}

// A bed generation stopped part way (dem::packing::resume) goes on from its checkpoint to the
// same bed, bit for bit, as one that was never stopped: stopped in the tiled bed's settle, in
// its unload ramp and in the real law's relaxation. Checkpoints written at every check do not
// change the bed either, and a finished bed leaves no resume file.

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
    // The cache test's bed, a little larger.
    let text = small_box(300);
    let sc = Scene::from_str(&text, "resume").unwrap();
    let spec = BedSpec::from_scene(&sc, 1, 5.0).unwrap();
    let key = spec.key();
    let reference = settled_bed(&spec, &text, &options(&cache_dir("resume_reference"))).unwrap();
    assert!(!reference.from_cache);

    // Checkpoints at every check (every 50-100 steps) leave the bed as it was, and a finished
    // bed removes its resume files.
    let dir = cache_dir("resume_every_check");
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
        let dir = cache_dir(&format!("resume_{name}"));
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
