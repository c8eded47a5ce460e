//! A coupled run whose DEM side is on 2 MPI ranks (`jetbed couple SCENE --ranks 2`) resumes
//! bitwise: the fluidized column (scenes/validation/fluidized.toml, 2,000 beads) shortened to
//! 80 fluid steps of 0.2 ms with checkpoints every 10 steps is run straight through, and run as
//! a chunk stopped by its wall limit (`--wall-hours`, exit 75, at the first common checkpoint
//! K after the limit) then resumed by the same command. The resumed run must say it resumed
//! from a checkpoint step 0 < K < 80, end in the straight run's final DEM state bit for bit
//! (positions, velocities and time; both sides' checkpoints hold their whole state and the
//! exchange is deterministic, the ranks' deposition sums added in rank order), and its
//! dem/coupling.csv must equal the straight run's row for row in every column that is not a
//! wall time (step, t, dt_f, substeps, the deposition's and the contacts' numbers, wall force).
//! The same on a 2 x 1 x 2 grid of 4 DEM ranks (`--ranks 4 --grid 2x1x2`).
//! Also: resuming the interrupted native 2-rank run with `--fluid openfoam` is refused before
//! anything starts (exit code 2), the message naming both fluid sides; a one-process chunk
//! resumes on 2 ranks, and a 2-rank chunk in one process; an OpenFOAM chunk moves to other
//! processor counts (2 + 2 to 1 + 1, and 1 + 1 to a 2 x 1 x 2 grid of 4 + 4).

use crate::support::resume::{final_state_difference, resumed_step, root, run_dir, run_script};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Fluid steps of the test scene (end_time 0.016 s / dt 2e-4 s): long enough that the run
/// cannot end between the first checkpoint after the wall limit and the launcher's stop (it
/// probes the checkpoints every 25 ms; one of these steps takes 5-40 ms here: 5 ms on a
/// quiet machine, 2026-12-25, where the earlier probe every 250 ms let the chunk run to its
/// end).
const STEPS: u64 = 80;
/// `[coupling] checkpoint_every` of the test scene.
const EVERY: u64 = 10;

/// Fluid steps of the OpenFOAM move test's scene: its chunk stops at the first common
/// checkpoint after the launcher's first look, which OpenFOAM's start-up (decomposePar,
/// mpirun) delays by a few tenths of a second; 80 steps left that chunk ending at step 60 on a
/// quiet machine, too close to the end.
const MOVE_STEPS: u64 = 400;
/// Steps of the OpenFOAM move test's reference runs (`--steps`): the moved run is compared up
/// to 20 steps after its resume, which must lie this far in.
const MOVE_COMPARED: u64 = 120;

/// target/resume_tests/NAME.toml: the fluidized column ending after [`STEPS`] fluid steps,
/// checkpoints every [`EVERY`] steps, named NAME (edited through the toml crate).
fn scene(name: &str) -> PathBuf {
    scene_of(name, STEPS)
}

/// The scene of [`scene`] ending after `steps` fluid steps.
fn scene_of(name: &str, steps: u64) -> PathBuf {
    let text = std::fs::read_to_string(root().join("scenes/validation/fluidized.toml")).unwrap();
    let mut t: toml::Table = text.parse().unwrap();
    let end = steps as f64 * 2.0e-4;
    t.insert("name".into(), toml::Value::String(name.into()));
    for (sec, key, v) in [
        ("simulation", "duration", toml::Value::Float(end)),
        ("fluid", "end_time", toml::Value::Float(end)),
        ("fluid", "dt", toml::Value::Float(2.0e-4)),
        (
            "coupling",
            "checkpoint_every",
            toml::Value::Integer(EVERY as i64),
        ),
    ] {
        let s = t[sec].as_table_mut().unwrap();
        assert!(s.contains_key(key), "{sec}.{key} missing from the scene");
        s.insert(key.into(), v);
    }
    let dir = root().join("target/resume_tests");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, toml::to_string(&t).unwrap()).unwrap();
    p
}

/// The columns of dem/coupling.csv in `dir` that are not wall times, one row per step.
fn deterministic_rows(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("dem/coupling.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let timing = ["exchange_s", "dem_s", "wait_s", "interp_s"];
    let keep: Vec<usize> = (0..header.len())
        .filter(|&i| !timing.contains(&header[i]))
        .collect();
    assert!(keep.len() >= 9, "coupling.csv columns: {header:?}");
    lines
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            keep.iter().map(|&i| c[i]).collect::<Vec<_>>().join(",")
        })
        .collect()
}

#[test]
fn two_rank_coupled_run_resumes_bitwise() {
    let _load = crate::shared();
    resumes_bitwise("resume_ranks", &["--ranks", "2"], "2 ranks");
}

/// The same on a 2 x 1 x 2 grid of DEM ranks (`--ranks 4 --grid 2x1x2`), each exchanging its
/// box of cells with the native side: the checkpoint set holds the boxes, the resumed run
/// keeps them and ends bitwise in the straight run's state.
#[test]
fn grid_coupled_run_resumes_bitwise() {
    let _load = crate::shared();
    resumes_bitwise(
        "resume_grid",
        &["--ranks", "4", "--grid", "2x1x2"],
        "4 ranks",
    );
}

/// Runs the test scene `name` straight and as a chunk resumed, both with the DEM options
/// `ranks` (whose DEM side runs on `on`, e.g. "2 ranks"), and asserts the resume bitwise;
/// on 2 ranks also the refusal of another rank count with OpenFOAM.
fn resumes_bitwise(name: &str, ranks: &[&str], on: &str) {
    let t0 = Instant::now();
    let ref_name = format!("{name}_ref");
    let (ref_scene, sc) = (scene(&ref_name), scene(name));
    let with =
        |extra: &[&'static str]| -> Vec<&str> { extra.iter().chain(ranks).copied().collect() };
    let straight = run_script(&ref_scene, &with(&["--force"]));
    assert!(straight.status.success(), "the straight {on} run failed");
    let t_straight = t0.elapsed().as_secs_f64();
    let dir = run_dir(name);
    let _ = std::fs::remove_dir_all(&dir);
    // a wall limit of 0.036 s has passed at the first look: the chunk ends at the first
    // common checkpoint after it
    let chunk = run_script(&sc, &with(&["--wall-hours", "0.00001"]));
    let err = String::from_utf8_lossy(&chunk.stderr);
    assert_eq!(chunk.status.code(), Some(75), "chunk: {err}");
    assert!(
        !dir.join("summary.txt").exists(),
        "a chunk wrote summary.txt"
    );
    if on == "2 ranks" {
        // another fluid side is refused before anything starts
        let other = run_script(&sc, &["--ranks", "1", "--fluid", "openfoam"]);
        let err = String::from_utf8_lossy(&other.stderr);
        assert_eq!(
            other.status.code(),
            Some(2),
            "--ranks 1 --fluid openfoam: {err}"
        );
        assert!(
            err.contains("fluid=native np=1 ranks=2") && err.contains("fluid=openfoam"),
            "the refusal does not name both fluid sides: {err}"
        );
    }
    let resumed = run_script(&sc, &with(&[]));
    assert!(resumed.status.success(), "the resumed run failed");
    let k = resumed_step(&resumed, name);
    assert!(
        k > 0 && k.is_multiple_of(EVERY) && k < STEPS,
        "resumed from step {k}"
    );
    let dem_log = std::fs::read_to_string(dir.join("dem.log")).unwrap();
    assert!(
        dem_log.contains(&format!("DEM side on {on}: fluid steps {k}..{STEPS}")),
        "the resumed DEM side did not run steps {k}..{STEPS} on {on}: {dem_log}"
    );
    if let Some(g) = ranks.iter().skip_while(|a| **a != "--grid").nth(1) {
        assert!(
            dem_log.contains(&format!("grid {g}, cuts")),
            "the resumed DEM side is not on the grid {g}: {dem_log}"
        );
    }
    assert!(dir.join("summary.txt").is_file(), "no summary.txt");
    let (a, b) = (
        deterministic_rows(&dir),
        deterministic_rows(&run_dir(&ref_name)),
    );
    assert_eq!(
        b.len() as u64,
        STEPS,
        "the straight run's coupling.csv rows"
    );
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        assert_eq!(x, y, "coupling.csv row {i} (resumed at {k}) differs");
    }
    assert_eq!(a.len(), b.len(), "coupling.csv rows");
    let (dx, dv, bitwise) = final_state_difference(&dir, &run_dir(&ref_name));
    eprintln!(
        "{on} resume from step {k}: max |dx| = {dx:e} m, |dv| = {dv:e} m/s, bitwise {bitwise}; \
         straight run {t_straight:.1} s, test {:.1} s",
        t0.elapsed().as_secs_f64()
    );
    assert!(
        bitwise,
        "final state differs from the straight run: |dx| {dx:e} m, |dv| {dv:e} m/s"
    );
}

/// The same chunk (2 DEM ranks, stopped by its wall limit at checkpoint K) resumed on 3 DEM
/// ranks (`--ranks 3`: every rank reads the 2 ranks' set and the run is cut anew): it must
/// say so, run steps K..80 on 3 ranks and stay the straight 2-rank run's realisation. Not
/// bitwise: the new slabs associate force and deposition sums differently. Asserted as the
/// 2-rank column against one process (tests/faults/dem_ranks.rs): the bed pressure drop of
/// every monitor sample within 1e-6 of the buoyant weight per area (a bound on rounding
/// differences grown through the few collisions of 16 ms, not a decorrelation); the final
/// positions' largest difference is printed.
#[test]
fn two_rank_coupled_run_resumes_on_three_ranks() {
    let _load = crate::shared();
    moved_chunk_stays_the_straight_run(
        ("resume_ranks3_ref", "resume_ranks3"),
        &["--ranks", "2"],
        "3",
        "was written by 2 ranks; cutting it anew for 3 ranks",
        "2 ranks",
    );
}

/// Runs the scene NAME straight with `before` (the launch arguments of the rank count it
/// starts on) as `names.0`, and as `names.1` in a chunk stopped by its wall limit, resumed on
/// `ranks` DEM ranks; asserts that dem.log says `moved` and that the resumed run ran the
/// remaining steps on `ranks` ranks, and that its bed pressure drop stays within 1e-6 of the
/// buoyant weight per area of the straight run at every monitor sample; prints the final
/// state's difference (`label` names the count it started on).
fn moved_chunk_stays_the_straight_run(
    names: (&str, &str),
    before: &[&str],
    ranks: &str,
    moved: &str,
    label: &str,
) {
    use crate::support::{bed_pressure_drop, D_P, G, RHO_P};
    let (ref_name, name) = names;
    let (ref_scene, sc) = (scene(ref_name), scene(name));
    let straight = run_script(&ref_scene, &[&["--force"], before].concat());
    assert!(
        straight.status.success(),
        "the straight run ({label}) failed"
    );
    let dir = run_dir(name);
    let _ = std::fs::remove_dir_all(&dir);
    let chunk = run_script(&sc, &[before, &["--wall-hours", "0.00001"]].concat());
    assert_eq!(chunk.status.code(), Some(75), "the chunk on {label}");
    let resumed = run_script(&sc, &["--ranks", ranks]);
    assert!(
        resumed.status.success(),
        "the run resumed on {ranks} ranks failed"
    );
    let k = resumed_step(&resumed, name);
    assert!(k > 0 && k < STEPS, "resumed from step {k}");
    let dem_log = std::fs::read_to_string(dir.join("dem.log")).unwrap();
    let ran = match ranks {
        "1" => format!("DEM side done: fluid steps {k}..{STEPS}"),
        r => format!("DEM side on {r} ranks: fluid steps {k}..{STEPS}"),
    };
    for want in [moved.to_string(), ran] {
        assert!(
            dem_log.contains(&want),
            "dem.log lacks '{want}':\n{dem_log}"
        );
    }
    let (a, b) = (
        bed_pressure_drop(&dir),
        bed_pressure_drop(&run_dir(ref_name)),
    );
    assert_eq!(a.len(), b.len(), "monitor samples");
    // the column: 2,000 beads in 20 x 10 mm (the scene)
    let reference =
        2000.0 * std::f64::consts::PI / 6.0 * D_P.powi(3) * (RHO_P - 1.2) * G / (0.02 * 0.01);
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x.1 - y.1).abs())
        .fold(0.0f64, f64::max);
    let (dx, dv, _) = final_state_difference(&dir, &run_dir(ref_name));
    eprintln!(
        "{label} to step {k}, then {ranks} ranks: largest dp difference {worst:.3e} Pa ({:.2e} of {reference:.2} Pa), final |dx| {dx:.3e} m, |dv| {dv:.3e} m/s",
        worst / reference
    );
    assert!(
        worst < 1e-6 * reference,
        "dp differs by up to {worst} Pa from the straight run"
    );
    // the policy pruned whole steps: no state file is left without its step's .txt
    for e in std::fs::read_dir(dir.join("dem/checkpoints"))
        .unwrap()
        .flatten()
    {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(stem) = name
            .strip_suffix(".bin")
            .map(|s| s.split('.').next().unwrap())
        else {
            continue;
        };
        assert!(
            dir.join("dem/checkpoints")
                .join(format!("{stem}.txt"))
                .is_file(),
            "{name} is left without {stem}.txt"
        );
    }
}

/// A chunk of one DEM process (`jetbed run --couple`, stopped by its wall limit at checkpoint
/// K) resumed on 2 DEM ranks (`--ranks 2`: every rank reads the one process's step checkpoint
/// and takes its slab): it must say so, run steps K..80 on 2 ranks and stay the straight
/// one-process run's realisation, to the bound of the 3-rank resume above (the one-process
/// column and the 2-rank column agree to it, tests/faults/dem_ranks.rs).
#[test]
fn one_process_chunk_resumes_on_two_ranks() {
    let _load = crate::shared();
    moved_chunk_stays_the_straight_run(
        ("resume_one_to_two_ref", "resume_one_to_two"),
        &[],
        "2",
        "was written by one process; cutting it for 2 ranks",
        "one process",
    );
}

/// The 2-rank chunk (stopped by its wall limit at checkpoint K) resumed in one DEM process
/// (`--ranks 1`: the one-process side joins the ranks' set, builds the lists and puts the
/// histories back by particle id): it must say so, run steps K..80 in one process and stay the
/// straight 2-rank run's realisation to the bound of the moves above.
#[test]
fn two_rank_chunk_resumes_in_one_process() {
    let _load = crate::shared();
    moved_chunk_stays_the_straight_run(
        ("resume_two_to_one_ref", "resume_two_to_one"),
        &["--ranks", "2"],
        "1",
        "was written by 2 ranks; joining it into one process",
        "2 ranks",
    );
}

/// An interrupted OpenFOAM run moved to another processor count (its case reconstructed at the
/// resume time and decomposed anew, src/couple/foam_move.rs): a 2 + 2 chunk resumed on 1 + 1,
/// and a 1 + 1 chunk resumed on a 2 x 1 x 2 grid of 4 DEM ranks paired with 4 processors
/// (jetbedDecompose by the grid's boxes), the column run for [`MOVE_STEPS`] steps. Each moved
/// run must say it moved, resume at a checkpoint 0 < K < [`MOVE_COMPARED`] - 20, finish, and
/// continue the interrupted run's state: up to step K + 20 its bed pressure drop is, at every
/// monitor sample, within 1e-4 of the buoyant weight per area (250.45 Pa) of the straight run
/// on the chunk's own processors (`--steps MOVE_COMPARED`): the same run to step K, then the
/// other decomposition's pressure solves, which stop at their tolerance by other paths (2 + 2
/// against 1 + 1 over 50 steps: 4.5e-9 of it, tests/faults/dem_ranks.rs). Later the bed's
/// chaos parts the two runs (over 400 steps the moved 2 + 2 -> 1 + 1 run ends 5 Pa from a
/// straight 1 + 1 run, 2 % of W/A), so only the steps after the move are compared. The bound
/// was set after the first runs (80 steps against the straight 1 + 1 run: 2.9e-5 Pa and
/// 5.4e-6 Pa, 2026-12-25).
#[test]
fn openfoam_run_moves_to_other_processor_counts() {
    let _load = crate::alone();
    let scale = 250.45;
    for (name, before, after, procs) in [
        (
            "move_foam_down",
            &["--ranks", "2"][..],
            &["--ranks", "1"][..],
            (2, 1),
        ),
        (
            "move_foam_grid",
            &["--ranks", "1"][..],
            &["--ranks", "4", "--grid", "2x1x2"][..],
            (1, 4),
        ),
    ] {
        let ref_name = format!("{name}_ref");
        let n = MOVE_COMPARED.to_string();
        let mut args = vec!["--force", "--fluid", "openfoam", "--steps", &n];
        args.extend(before);
        let straight = run_script(&scene_of(&ref_name, MOVE_STEPS), &args);
        assert!(straight.status.success(), "{name}: the straight run failed");
        let reference = crate::support::bed_pressure_drop(
            &root().join(format!("target/runs/{ref_name}_steps{MOVE_COMPARED}")),
        );
        assert_eq!(reference.len() as u64, MOVE_COMPARED, "monitor samples");
        let sc = scene_of(name, MOVE_STEPS);
        let dir = run_dir(name);
        let _ = std::fs::remove_dir_all(&dir);
        let mut args = vec!["--fluid", "openfoam", "--wall-hours", "0.00001"];
        args.extend(before);
        let chunk = run_script(&sc, &args);
        assert_eq!(chunk.status.code(), Some(75), "{name}: the chunk");
        let mut args = vec!["--fluid", "openfoam"];
        args.extend(after);
        let resumed = run_script(&sc, &args);
        assert!(resumed.status.success(), "{name}: the moved run failed");
        let k = resumed_step(&resumed, name);
        assert!(
            k > 0 && k + 20 <= MOVE_COMPARED,
            "{name}: resumed from step {k}"
        );
        let said = String::from_utf8_lossy(&resumed.stdout);
        let moving = format!(
            "moving the OpenFOAM case from {} to {} processor(s)",
            procs.0, procs.1
        );
        assert!(said.contains(&moving), "{name}: no '{moving}' in:\n{said}");
        if procs.1 == 4 {
            let fluid_log = std::fs::read_to_string(dir.join("fluid.log")).unwrap();
            for r in 0..4 {
                let pairing = format!("[{r}] coupling: run {name}_r{r}, grid 4 x 40 x 2");
                assert!(fluid_log.contains(&pairing), "{name}: no '{pairing}'");
            }
        }
        let dp = crate::support::bed_pressure_drop(&dir);
        assert_eq!(dp.len() as u64, MOVE_STEPS, "{name}: monitor samples");
        let dev = dp
            .iter()
            .zip(&reference)
            .take(k as usize + 20)
            .map(|(a, b)| {
                assert!(
                    (a.0 - b.0).abs() < 1e-12,
                    "{name}: samples at {} and {}",
                    a.0,
                    b.0
                );
                (a.1 - b.1).abs()
            })
            .fold(0.0f64, f64::max);
        eprintln!(
            "{name}: resumed at step {k} on {} processor(s); largest dp difference from the straight run on {} to step {} {dev:e} Pa ({:.2e} of W/A)",
            procs.1,
            procs.0,
            k + 20,
            dev / scale
        );
        assert!(dev < 1e-4 * scale, "{name}: dp differs by {dev:e} Pa");
    }
}
