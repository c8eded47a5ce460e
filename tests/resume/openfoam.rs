//! An interrupted coupled run with our OpenFOAM fluid side (jetbedFoam, serial) resumes from
//! the last checkpoint both sides have: scripts/run_coupled.sh --fluid openfoam is stopped
//! with SIGTERM to its process group once both sides hold their step-30 checkpoints of a
//! 60-step run (checkpoints every 10 steps: the DEM side's dem/checkpoints/step_K.bin, the
//! solver's time folder with uniform/couplingStep), then run again without --force. It must say
//! it resumed from a step K > 0, finish with summary.txt, and leave dem/coupling.csv and the
//! merged fluid/monitors/*.csv continuous (every step once, times strictly increasing).
//!
//! Final state against an uninterrupted run: bitwise equal (measured and asserted). The restart
//! reads the binary time folder (fields and phi exact), jetbedFoam restores the exact time and
//! deltaT from uniform/couplingStep (the folder's name has 10 digits only) and creates the
//! old-time eps_g, U, phi from the values read; coupled cases write with `runTime` control, so
//! the restarted run takes the same steps. (Before the old-time fix the first restarted step
//! lost d(eps)/dt and the final states differed by 2e-6 m and 0.02 m/s.)

use crate::support::resume::*;
use std::path::Path;
use std::time::{Duration, Instant};

/// Whether the serial case has the time folder of fluid step `k` (its couplingStep written).
fn foam_has(dir: &Path, k: u64) -> bool {
    let Ok(rd) = std::fs::read_dir(dir.join("fluid")) else {
        return false;
    };
    rd.filter_map(|e| e.ok()).any(|e| {
        std::fs::read_to_string(e.path().join("uniform/couplingStep"))
            .map(|t| {
                t.lines()
                    .any(|l| l.split_whitespace().eq(["step", &format!("{k};")]))
            })
            .unwrap_or(false)
    })
}

#[test]
fn interrupted_openfoam_run_resumes() {
    let _load = crate::shared();
    let t0 = Instant::now();
    let (ref_name, name) = ("resume_foam_ref", "resume_foam");
    let (ref_scene, scene_path) = (scene(ref_name), scene(name));
    let args = ["--fluid", "openfoam"];
    let reference = run_script(&ref_scene, &["--fluid", "openfoam", "--force"]);
    assert!(reference.status.success(), "reference run failed");
    let dir = run_dir(name);
    let _ = std::fs::remove_dir_all(&dir);
    let ready = |d: &Path| dem_has(d, 30) && foam_has(d, 30);
    let cut = run_and_interrupt(&scene_path, name, &args, ready, Duration::from_secs(600));
    assert!(
        !cut.status.success(),
        "the interrupted run reported success"
    );
    assert!(!dir.join("summary.txt").exists());
    let k = resume_to_end(&scene_path, &args, name, STEPS);
    assert!(dir.join("summary.txt").is_file());
    let fluid_log = std::fs::read_to_string(dir.join("fluid.log")).unwrap();
    assert!(
        fluid_log.contains(&format!("coupling: restart at fluid step {k}")),
        "fluid.log does not show the restart at step {k}"
    );
    check_coupling_csv(&dir);
    check_monitors(&dir, &run_dir(ref_name));
    let (dx, dv, bitwise) = final_state_difference(&dir, &run_dir(ref_name));
    eprintln!(
        "openfoam resume from step {k}: max |dx| = {dx:e} m, |dv| = {dv:e} m/s, bitwise {bitwise}"
    );
    assert!(
        bitwise,
        "final state differs from the uninterrupted run: |dx| {dx:e} m, |dv| {dv:e} m/s"
    );
    eprintln!(
        "interrupted_openfoam_run_resumes: {:.1} s",
        t0.elapsed().as_secs_f64()
    );
}
