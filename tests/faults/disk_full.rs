//! A checkpoint that cannot be written (a full disk, simulated with RLIMIT_FSIZE: every write
//! past the limit fails with EFBIG, as ENOSPC would) stops the coupled run with an error that
//! names the cause, and leaves the step checkpoint written before it intact and loadable, with
//! no temporary file left behind. Both sides run in-process (the DEM side and the native fluid
//! side as threads over the in-process link), in a child process of this test so that the limit
//! touches nothing else.

use crate::support::{in_process, root};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The test's name within the faults suite (the child process is this binary, filtered to it).
const TEST: &str = "disk_full::a_full_disk_stops_the_run_and_keeps_the_last_checkpoint";
/// The step after which the disk is full; checkpoints every 100 steps, so step 100's is the
/// last one written and step 200's fails.
const FULL_AFTER: u64 = 150;
/// File size limit, bytes: below the DEM checkpoint's size (it holds the scene text, ~2 kB).
const LIMIT: u64 = 1024;

/// The settling validation scene with a checkpoint every 100 fluid steps, under `dir`.
fn scene(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(root().join("scenes/validation/settling.toml")).unwrap();
    let mut doc: toml::Table = text.parse().unwrap();
    doc.insert("name".into(), "disk_full".into());
    let coupling = doc.get_mut("coupling").unwrap().as_table_mut().unwrap();
    coupling.insert("checkpoint_every".into(), 100.into());
    let p = dir.join("disk_full.toml");
    std::fs::write(&p, toml::to_string(&doc).unwrap()).unwrap();
    p
}

/// The child: runs the scene in-process, fills the disk after FULL_AFTER steps, prints both
/// sides' outcomes.
fn child(dir: &Path) {
    // SAFETY: plain libc calls on this process; SIGXFSZ ignored so a write past the limit
    // fails with EFBIG instead of killing the process.
    unsafe {
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
    let scene = scene(dir);
    let run = in_process::run(&scene, dir, &mut |p| {
        if p.step + 1 == FULL_AFTER {
            let lim = libc::rlimit {
                rlim_cur: LIMIT,
                rlim_max: libc::RLIM_INFINITY,
            };
            // SAFETY: setrlimit on this process with a valid struct.
            assert_eq!(unsafe { libc::setrlimit(libc::RLIMIT_FSIZE, &lim) }, 0);
        }
    });
    println!(
        "DEM_RESULT: {:?}",
        run.dem.map(|s| s.fluid_steps).map_err(|e| format!("{e:#}"))
    );
    println!(
        "FLUID_RESULT: {:?}",
        run.fluid.map(|s| s.steps).map_err(|e| e.to_string())
    );
}

#[test]
fn a_full_disk_stops_the_run_and_keeps_the_last_checkpoint() {
    let _serial = crate::serial();
    if let Some(dir) = std::env::var_os("DISK_FULL_CHILD_DIR") {
        child(Path::new(&dir));
        return;
    }
    let dir = root().join("target/disk_full");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let out = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", TEST, "--nocapture", "--test-threads=1"])
        .env("DISK_FULL_CHILD_DIR", &dir)
        .output()
        .unwrap();
    let text = format!(
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    println!("{text}");
    assert!(out.status.success(), "the child process failed:\n{text}");
    let line = |key: &str| {
        text.lines()
            .find_map(|l| l.find(key).map(|i| &l[i + key.len()..]))
            .unwrap_or_else(|| panic!("no {key} line in:\n{text}"))
            .to_string()
    };
    let (dem, fluid) = (line("DEM_RESULT: "), line("FLUID_RESULT: "));
    // Both sides stop with an error; the DEM side's names the cause (the OS error of the
    // write past the limit, EFBIG) and what it kept.
    assert!(dem.starts_with("Err("), "DEM side: {dem}");
    assert!(fluid.starts_with("Err("), "fluid side: {fluid}");
    assert!(
        dem.contains("File too large") || fluid.contains("File too large"),
        "neither side names the failed write: DEM {dem}, fluid {fluid}"
    );
    // The step-100 checkpoint is intact: it loads, its metadata says step 100, and nothing of
    // step 200 or any temporary file is left.
    let cps = dir.join("dem/checkpoints");
    let cp = coupled_dem::read_resume_point(&cps.join("step_000000100.bin")).unwrap();
    assert_eq!(cp.fluid_step, 100);
    assert!(
        approx::abs_diff_eq!(cp.t, 100.0 * 1e-5, epsilon = 1e-12),
        "t = {}",
        cp.t
    );
    let sim = dem::checkpoint::load(&cps.join("step_000000100.bin"))
        .unwrap()
        .sim;
    assert_eq!(sim.particles.len(), 1);
    let mut left: Vec<String> = std::fs::read_dir(&cps)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    left.sort();
    assert_eq!(
        left,
        ["step_000000100.bin", "step_000000100.txt"],
        "{left:?}"
    );
    for f in std::fs::read_dir(dir.join("dem")).unwrap() {
        let name = f.unwrap().file_name().into_string().unwrap();
        assert!(
            !name.ends_with(".tmp") && !name.ends_with(".part") && !name.ends_with(".link"),
            "temporary file {name} left behind"
        );
    }
    // The latest checkpoint is still the step-100 state, byte for byte.
    assert!(
        std::fs::read(dir.join("dem/checkpoint.bin")).unwrap()
            == std::fs::read(cps.join("step_000000100.bin")).unwrap(),
        "dem/checkpoint.bin is not the step-100 checkpoint"
    );
}
