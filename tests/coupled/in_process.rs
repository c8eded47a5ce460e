//! The coupled DEM side as a library, run in-process: the DEM side (`coupled_dem::run`) and the
//! native fluid side (`fluid::run::run_with`) as two threads of this test, joined by the
//! in-process link (`coupling::LocalLink`) instead of shared memory, with the same session
//! code. On the settling scene (tests/support/settling.rs) it must give
//! - the drag law's terminal velocity (Wen & Yu's formula written out in the test support,
//!   bisection on the force balance; tolerance 2 %, the settling validation's), and
//! - bitwise the same bead and gas as the same scene run as two processes over shared memory
//!   by the launcher (`jetbed couple`): the link carries the words unchanged, so any difference
//!   would be a difference in the code paths.

use crate::support::{in_process, record, renamed_scene, run_scene, Fluid};
use std::path::Path;

#[test]
fn in_process_settling_matches_the_drag_law_and_the_two_process_run() {
    let scene = renamed_scene("settling", "val_settling_in_process");
    let out = crate::support::root().join("target/in_process/settling");
    let _ = std::fs::remove_dir_all(&out);
    let run = in_process::run(&scene, &out, &mut |_| {});
    let (summary, wall) = (
        run.dem.expect("the DEM side of the in-process run"),
        run.wall_s,
    );
    run.fluid.expect("the fluid side of the in-process run");
    println!(
        "in-process: {} fluid steps, {} DEM steps; wall {wall:.2} s",
        summary.fluid_steps, summary.dem_steps
    );
    assert_eq!(summary.fluid_steps, 400, "4 ms at dt_f = 1e-5 s");
    let mine = dem::checkpoint::load(&out.join("dem/checkpoint.bin"))
        .unwrap()
        .sim;
    let v = -mine.particles.velocity[0][1];
    let ut = crate::support::settling::terminal_velocity(1.0);
    record(
        "coupled_in_process_settling",
        "terminal_velocity_m_s",
        ut,
        v,
        wall,
    );
    // 2 %: the settling validation's tolerance (its voidage range is within 1e-5 of 1 here)
    assert!(
        approx::abs_diff_eq!(v, ut, epsilon = 0.02 * ut),
        "settling velocity {v} m/s against Wen-Yu's {ut} m/s"
    );

    let (run, _) = run_scene("settling", Fluid::Native);
    let theirs = dem::checkpoint::load(&run.join("dem/checkpoint.bin"))
        .unwrap()
        .sim;
    assert_eq!(mine.particles.position, theirs.particles.position);
    assert_eq!(mine.particles.velocity, theirs.particles.velocity);
    assert_eq!(mine.particles.omega, theirs.particles.omega);
    let gas = |dir: &Path| std::fs::read(dir.join("fluid/checkpoint/latest.bin")).unwrap();
    assert!(
        gas(&out) == gas(&run),
        "the gas state of the in-process run differs from the two-process run's"
    );
}
