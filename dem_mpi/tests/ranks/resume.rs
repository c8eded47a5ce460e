//! A run on 2 ranks stopped at a checkpoint and resumed on 2 ranks ends in the state of the
//! uninterrupted 2-rank run, bit for bit (each rank takes back its particles, ghosts, lists,
//! histories, cuts and exchange plan, so every later force is summed in the same order). The
//! scene is scenes/mpi/colliding_blocks.toml (400 beads, two blocks at +-2 m/s meeting at the
//! cut: contacts across the face, migrations and rebuilds on both sides of the resume). A set
//! written by 2 ranks is refused on 3, and with another text of the scene, naming what to change.

use crate::common::*;

const STEPS: &str = "4000";

#[test]
fn two_rank_run_resumes_bitwise_and_refuses_another_decomposition() {
    let t0 = std::time::Instant::now();
    let dir = tempfile::tempdir().unwrap();
    let scene = format!(
        "{}/../scenes/mpi/colliding_blocks.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let straight = mpirun_ok(
        2,
        &[&scene, "--steps", STEPS, "--state", &path("straight.bin")],
    );
    let cp = path("cp");
    let first = mpirun_ok(
        2,
        &[
            &scene,
            "--steps",
            "2000",
            "--checkpoint-dir",
            &cp,
            "--checkpoint-every",
            "500",
        ],
    );
    let marker = std::fs::read_to_string(dir.path().join("cp/checkpoint.txt")).unwrap();
    assert!(
        marker.contains("ranks 2") && marker.contains("step 2000"),
        "{marker}"
    );
    let rest = mpirun_ok(
        2,
        &[
            &scene,
            "--resume",
            &cp,
            "--steps",
            STEPS,
            "--state",
            &path("resumed.bin"),
        ],
    );
    assert_eq!(rest["steps"], "2000", "{rest:?}");
    assert!(
        straight["redistributions"] != "0" && first["migrants"] != "0",
        "the scene must migrate and rebuild: {straight:?} {first:?}"
    );
    assert_eq!(
        read_state(&dir.path().join("resumed.bin")),
        read_state(&dir.path().join("straight.bin")),
        "2 ranks resumed at step 2000 vs 2 ranks straight, bitwise"
    );
    let three = mpirun(3, &[&scene, "--resume", &cp, "--steps", STEPS]);
    let err = String::from_utf8_lossy(&three.stderr);
    assert!(
        !three.status.success()
            && err.contains("written by 2 ranks")
            && err.contains("mpirun -np 2"),
        "{err}"
    );
    let changed = path("changed.toml");
    let mut t: toml::Table = std::fs::read_to_string(&scene).unwrap().parse().unwrap();
    let contact = t["contact"].as_table_mut().unwrap();
    contact.insert("friction".into(), toml::Value::Float(0.3));
    std::fs::write(&changed, toml::to_string(&t).unwrap()).unwrap();
    let other = mpirun(2, &[&changed, "--resume", &cp, "--steps", STEPS]);
    let err = String::from_utf8_lossy(&other.stderr);
    assert!(
        !other.status.success() && err.contains("another text of the scene"),
        "{err}"
    );
    eprintln!(
        "two_rank_run_resumes_bitwise: {:.1} s",
        t0.elapsed().as_secs_f64()
    );
}
