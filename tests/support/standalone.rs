//! Standalone runs of the two gas solvers (no DEM side) for the fluid-only accuracy tests
//! (tests/fluid_sides/duct_accuracy.rs, tests/fluid_sides/taylor_green.rs): a scene rescaled to
//! another grid, the native solver in-process on a rayon pool of its own, jetbedFoam through
//! generate_case.py + blockMesh (+ decomposePar) with its wall and CPU time, the fields each
//! wrote.

use super::{foam, root, vtk_files, Vtk};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// What one standalone run gives: its written fields (time order), steps, wall and CPU seconds
/// of the solver run only (not the case generation and meshing).
pub struct SolverRun {
    /// The written fields, in time order.
    pub fields: Vec<Vtk>,
    /// Time steps taken (0 for a reused run).
    pub steps: u64,
    /// Wall seconds of the solver run (NaN for a reused run).
    pub wall_s: f64,
    /// User + system CPU seconds of the solver run (NaN for a reused run).
    pub cpu_s: f64,
}

/// User + system CPU seconds of this process (`children` false) or of its waited-for
/// children (`true`), from /proc/self/stat (clock ticks of 1/100 s).
pub fn cpu_seconds(children: bool) -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").expect("/proc/self/stat");
    // fields after the command name in parentheses: state is field 3; utime 14, stime 15,
    // cutime 16, cstime 17 (1-based)
    let rest = &s[s.rfind(')').unwrap() + 2..];
    let f: Vec<f64> = rest
        .split_whitespace()
        .map(|x| x.parse().unwrap_or(0.0))
        .collect();
    let (a, b) = if children { (13, 14) } else { (11, 12) };
    (f[a] + f[b]) / 100.0
}

/// `JETBED_REUSE_RUNS` (development aid, as the coupled validations): re-check the runs already
/// in target/ without running them again (steps 0, times NaN).
pub fn reuse() -> bool {
    std::env::var_os("JETBED_REUSE_RUNS").is_some()
}

/// Cores per side from the environment variable `var` (default 1).
pub fn threads(var: &str) -> usize {
    std::env::var(var)
        .ok()
        .map(|s| s.parse().unwrap_or_else(|_| panic!("{var}: a number")))
        .unwrap_or(1)
}

/// How [`rescaled_scene`] treats the y axis.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum YCells {
    /// Refined with x and z (the same lengths).
    Scaled,
    /// Kept: y keeps its count of cells (its length changes with dx); for fields uniform in
    /// a periodic y.
    Kept,
}

/// The scene `src` (relative to the repository) on the grid with `n` cells along x, the same
/// x and z lengths (the counts divided by the same factor, which must come out whole; y as
/// `y`), written as target/validation/DIR/NAME_n.toml.
pub fn rescaled_scene(src: &str, n: usize, dir: &str, name: &str, y: YCells) -> PathBuf {
    let mut t: toml::Table =
        toml::from_str(&std::fs::read_to_string(root().join(src)).unwrap()).unwrap();
    let grid = t["fluid"]["grid"].as_table().unwrap().clone();
    let dx0 = grid["dx"].as_float().unwrap();
    let c: Vec<i64> = grid["cells"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_integer().unwrap())
        .collect();
    let f = c[0] as f64 / n as f64;
    let mut cells: Vec<i64> = c.iter().map(|&m| (m as f64 / f).round() as i64).collect();
    if y == YCells::Kept {
        cells[1] = c[1];
    }
    let refined = |a: usize| a != 1 || y == YCells::Scaled;
    assert!(
        (0..3).all(|a| !refined(a) || (cells[a] as f64 * f - c[a] as f64).abs() < 1e-9),
        "the scene's cells {c:?} are not divisible to {n} along x"
    );
    let g = t
        .get_mut("fluid")
        .unwrap()
        .as_table_mut()
        .unwrap()
        .get_mut("grid")
        .unwrap()
        .as_table_mut()
        .unwrap();
    g.insert("dx".into(), toml::Value::Float(dx0 * f));
    g.insert(
        "cells".into(),
        toml::Value::Array(cells.into_iter().map(toml::Value::Integer).collect()),
    );
    let dir = root().join("target/validation").join(dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{name}_{n}.toml"));
    std::fs::write(&path, toml::to_string(&t).unwrap()).unwrap();
    path
}

/// The native solver on `scene`, standalone, in-process on a pool of `threads` threads, writing
/// under `out` (removed first); `what` names the run in a failure.
pub fn native(scene: &Path, out: &Path, threads: usize, what: &str) -> SolverRun {
    if reuse() && out.join("vtk").exists() {
        return SolverRun {
            fields: vtk_files(out.parent().unwrap()),
            steps: 0,
            wall_s: f64::NAN,
            cpu_s: f64::NAN,
        };
    }
    let _ = std::fs::remove_dir_all(out);
    let opts = fluid::run::RunOptions {
        case: scene.to_path_buf(),
        out: out.to_path_buf(),
        run: None,
        resume: None,
        max_steps: None,
        peer_timeout: Duration::from_secs(3),
        paired_ranks: 1,
        paired_grid: None,
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let cpu0 = cpu_seconds(false);
    let s = pool
        .install(|| fluid::run::run(&opts))
        .unwrap_or_else(|e| panic!("native {what}: {e}"));
    let cpu_s = cpu_seconds(false) - cpu0;
    SolverRun {
        fields: vtk_files(out.parent().unwrap()),
        steps: s.steps,
        wall_s: s.wall_s,
        cpu_s,
    }
}

/// [`native`] on the `n`-cell scene of test `name`, writing under
/// target/validation/NAME/native_N/fluid.
pub fn native_at(name: &str, scene: &Path, n: usize, threads: usize) -> SolverRun {
    let out = root().join(format!("target/validation/{name}/native_{n}/fluid"));
    native(scene, &out, threads, &format!("{name} {n}"))
}

/// [`openfoam`] on the `n`-cell scene of test `name` on `np` ranks, in the case folder
/// target/openfoam/cases/NAME_N_npNP.
pub fn openfoam_at(name: &str, scene: &Path, n: usize, np: usize) -> SolverRun {
    let case = root().join(format!("target/openfoam/cases/{name}_{n}_np{np}"));
    openfoam(scene, &case, np, &format!("{name} {n}"))
}

/// jetbedFoam on `scene`, standalone, serial or on `np` MPI ranks, in the case folder `case`
/// (generated and meshed first; that time is printed, not counted); `what` names the run.
pub fn openfoam(scene: &Path, case: &Path, np: usize, what: &str) -> SolverRun {
    if reuse() && case.join("case.json").exists() {
        return SolverRun {
            fields: foam::time_fields(case),
            steps: 0,
            wall_s: f64::NAN,
            cpu_s: f64::NAN,
        };
    }
    let t0 = Instant::now();
    foam::generate_and_mesh(&root(), scene, case, np);
    foam::decompose(&root(), case, np);
    let prep = t0.elapsed().as_secs_f64();
    let cpu0 = cpu_seconds(true);
    let t1 = Instant::now();
    let log = foam::run_jetbedfoam(&root(), case, np);
    let wall_s = t1.elapsed().as_secs_f64();
    let cpu_s = cpu_seconds(true) - cpu0;
    if np > 1 {
        foam::run_command(
            Command::new(root().join("scripts/openfoam_run.sh"))
                .args(["reconstructPar", "-case"])
                .arg(case),
            "reconstructPar",
        );
    }
    let steps = log
        .lines()
        .filter(|l| {
            l.strip_prefix("Time = ")
                .and_then(|t| t.trim().parse::<f64>().ok())
                .is_some_and(|t| t > 0.0)
        })
        .count() as u64;
    println!("openfoam {what}: case generation + blockMesh {prep:.1} s (not timed below)");
    SolverRun {
        fields: foam::time_fields(case),
        steps,
        wall_s,
        cpu_s,
    }
}

/// Runs `scripts/setup_openfoam.sh` (idempotent: builds what is missing).
pub fn setup_openfoam() {
    foam::run_command(
        &mut Command::new(root().join("scripts/setup_openfoam.sh")),
        "setup_openfoam.sh",
    );
}

/// Sets OpenFOAM up, then runs every grid of `grids` with the native side and with OpenFOAM,
/// in that order (native n0, OpenFOAM n0, native n1, ...).
pub fn both_sides<R>(
    grids: &[usize],
    native: impl Fn(usize) -> R,
    openfoam: impl Fn(usize) -> R,
) -> Vec<R> {
    setup_openfoam();
    let mut runs = Vec::with_capacity(2 * grids.len());
    for &n in grids {
        runs.push(native(n));
        runs.push(openfoam(n));
    }
    runs
}

/// log2(coarse / fine): the observed order of an error between grids refined by 2.
pub fn order(coarse: f64, fine: f64) -> f64 {
    (coarse / fine).ln() / 2.0_f64.ln()
}
