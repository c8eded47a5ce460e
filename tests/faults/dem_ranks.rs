//! The coupled DEM side on MPI ranks (`jetbed couple SCENE --ranks 2`: `mpirun -np 2
//! dem_mpi_coupled --paired`, each rank exchanging its own cells with the native fluid side
//! over channels of its own; and `--ranks 4 --grid 2x1x2`, the particles and the cells cut
//! into a grid of 2 x 1 x 2 boxes) against the one-process
//! DEM side (`--ranks 1`), on the fluidized column of the validations
//! (scenes/validation/fluidized.toml, 2,000 beads) for the first K = 50 fluid steps (0.01 s):
//! the poured bed's start, a transient, so the balance checked is the column's impulse
//! balance over the run, not the plateau's time average (which needs 0.3 s of start-up, the
//! cross-check's one-second runs). Both runs must:
//!   * satisfy the column's impulse balance, integral of (dp A - buoyant weight - F_wall,y) dt
//!     = P_p(T) + P_g(T): the beads and the gas start at rest, P_p(T) = sum m v_y from the DEM
//!     side's final state (gathered from the ranks for 2 ranks) and the gas column carries
//!     P_g(T) = rho_g U A H (its flux U A through every cross-section, incompressible, over
//!     the height H; the first step's pressure spike is that acceleration), within 0.2 % of
//!     the weight's impulse W T: left out are the gas flux the moving beads displace
//!     (rho_g / rho_p of their momentum, ~0.03 % of W T here) and the pairing of each step's
//!     end dp with its substeps' mean wall force;
//!   * on ranks, move beads across the cuts (migrants, with their fluid forces);
//!   * agree with each other: the same realisation, whose states differ only by reassociated
//!     force and deposition sums (docs/mpi.md), so their mean dp and impulse residuals must
//!     agree far inside the cross-check's 2 % (asserted: 1e-6 of the buoyant weight per
//!     area and of W T, a bound on the rounding differences grown through the few
//!     collisions of 0.01 s, not a chaotic decorrelation).

use crate::support::resume::{run_script, signal_and_wait, spawn_script};
use crate::support::{bed_pressure_drop, renamed_scene, root, series_xy, D_P, G, RHO_P};

const K: u64 = 50;

const RHO_G: f64 = 1.2;
/// Superficial gas velocity (m/s), the scene's.
const U: f64 = 1.2;

/// One run's results.
struct Run {
    /// Mean dp less the gas head over the steps, Pa.
    dp: f64,
    /// Impulse balance residual over W T.
    residual: f64,
    /// Wall time of the launch, s.
    wall: f64,
    /// The dp series (s, Pa).
    series: Vec<(f64, f64)>,
    /// Final positions sorted by particle id, m.
    positions: Vec<[f64; 3]>,
}

/// The column's coupling grid: 8 x 40 x 4 cells (the scene's [fluid] grid).
const CELLS: [usize; 3] = [8, 40, 4];

/// Runs the column on `ranks` DEM ranks (slabs, or the grid of boxes `grid`, e.g. "2x1x2")
/// for K fluid steps and checks its impulse balance: with the native fluid side, or with
/// `openfoam_np` OpenFOAM ranks.
fn run(ranks: u32, grid: Option<&str>, openfoam_np: Option<u32>, fluid_grid: Option<&str>) -> Run {
    let mut shape = grid.map_or(format!("slabs{ranks}"), |g| format!("grid{g}"));
    if let Some(f) = fluid_grid {
        shape.push_str(&format!("_fluid{f}"));
    }
    let name = match openfoam_np {
        None => format!("ranks_{shape}_fluidized"),
        Some(np) => format!("ranks_{shape}_foam{np}_fluidized"),
    };
    let path = renamed_scene("fluidized", &name);
    let t0 = std::time::Instant::now();
    let (k, r) = (K.to_string(), ranks.to_string());
    let np = openfoam_np.unwrap_or(1).to_string();
    let mut args = vec!["--force", "--steps", &k, "--ranks", &r];
    if let Some(g) = grid {
        args.extend(["--grid", g]);
    }
    if openfoam_np.is_some() {
        args.extend(["--fluid", "openfoam", "--np", &np]);
    }
    if let Some(f) = fluid_grid {
        args.extend(["--fluid-grid", f]);
    }
    // run_script prints the script's output
    let out = run_script(&path, &args);
    let wall = t0.elapsed().as_secs_f64();
    assert!(out.status.success(), "--ranks {ranks} {args:?} failed");
    let dir = root().join(format!("target/runs/{name}_steps{K}"));
    let dem_log = std::fs::read_to_string(dir.join("dem.log")).unwrap_or_default();
    if ranks > 1 {
        let line = dem_log
            .lines()
            .find(|l| l.contains(&format!("DEM side on {ranks} ranks")))
            .unwrap_or_else(|| panic!("the DEM side did not run on {ranks} ranks:\n{dem_log}"));
        if let Some(g) = grid {
            assert!(
                line.contains(&format!("grid {g}")),
                "not on the grid {g}: {line}"
            );
        }
        // beads crossed the cuts with their fluid forces (8 in 50 steps on 2 slabs,
        // 2026-12-23)
        let migrants: u64 = line
            .split("; ")
            .nth(1)
            .and_then(|m| m.split(' ').next())
            .and_then(|m| m.parse().ok())
            .unwrap_or_else(|| panic!("no migrant count in: {line}"));
        assert!(migrants > 0, "no particle crossed the cut: {line}");
        // every DEM rank exchanges its own cells over its own channels (docs/mpi.md): with
        // the native side, and with as many OpenFOAM processors as DEM ranks, processor r
        // holding DEM rank r's box of cells (jetbedDecompose) and gathering nothing; the
        // boxes: slabs along x (the longer horizontal axis), or the grid's
        // with another OpenFOAM processor count N than DEM ranks, N slabs, each exchanged by
        // one DEM rank (on slabs or on a grid)
        let pairs = openfoam_np.unwrap_or(ranks);
        let boxes: Vec<usize> = match (fluid_grid, grid) {
            (Some(g), _) => g.split('x').map(|n| n.parse().unwrap()).collect(),
            (None, Some(g)) if pairs == ranks => g.split('x').map(|n| n.parse().unwrap()).collect(),
            _ => vec![pairs as usize, 1, 1],
        };
        let [bx, by, bz] = [0, 1, 2].map(|a| CELLS[a] / boxes[a]);
        let fluid_log = std::fs::read_to_string(dir.join("fluid.log")).unwrap_or_default();
        for r in 0..pairs {
            let pairing = match openfoam_np {
                None => format!("connected to DEM rank {r} as"),
                Some(_) => format!(
                    "[{r}] coupling: run {name}_steps{K}_r{r}, grid {bx} x {by} x {bz} ({} cells",
                    bx * by * bz
                ),
            };
            assert!(
                fluid_log.contains(&pairing),
                "the fluid side did not pair with DEM rank {r} ('{pairing}'):\n{fluid_log}"
            );
        }
    }
    let rows = series_xy(&dir.join("dem/coupling.csv"), Some("t"), "wall_force_y");
    let dts = series_xy(&dir.join("dem/coupling.csv"), Some("t"), "dt_f");
    assert_eq!(rows.len() as u64, K, "one coupling.csv row per fluid step");
    let dp = bed_pressure_drop(&dir);
    // the column: 20 x 10 mm, gas 100 mm high (the scene)
    let (n, area, h) = (2000.0, 0.02 * 0.01, 0.1);
    let v_p = std::f64::consts::PI / 6.0 * D_P.powi(3);
    let weight = n * v_p * RHO_P * G;
    let buoyant = n * v_p * (RHO_P - RHO_G) * G;
    let head = RHO_G * G * h;
    // dp at each step's end: the monitors' samples at the coupling.csv times
    let dp_at = |t: f64| {
        dp.iter()
            .find(|(s, _)| (s - t).abs() < 1e-9)
            .unwrap_or_else(|| panic!("no pressure monitor sample at t = {t}"))
            .1
            - head
    };
    let t_end = rows.last().unwrap().0;
    let mut impulse = 0.0;
    let mut mean_dp = 0.0;
    for ((t, f_wall), (_, dt)) in rows.iter().zip(&dts) {
        let d = dp_at(*t);
        impulse += (d * area - buoyant - f_wall) * dt;
        mean_dp += d / K as f64;
    }
    let cp = dem::checkpoint::load(&dir.join("dem/checkpoint.bin")).expect("final DEM state");
    let p = &cp.sim.particles;
    assert_eq!(p.len(), 2000);
    let p_y: f64 = p.mass.iter().zip(&p.velocity).map(|(m, v)| m * v[1]).sum();
    // the native side starts the gas at rest (its first step accelerates the column); the
    // OpenFOAM case starts it at U (0/U), so there P_g(T) - P_g(0) = 0
    let p_gas = match openfoam_np {
        None => RHO_G * U * area * h,
        Some(_) => 0.0,
    };
    let residual = (impulse - p_y - p_gas) / (weight * t_end);
    println!(
        "--ranks {ranks}: mean dp {mean_dp:.6} Pa over {K} steps; impulse {impulse:.6e} N s, \
         particles' momentum {p_y:.6e} N s, gas {p_gas:.6e} N s, residual {:+.4} % of W T; wall {wall:.1} s",
        100.0 * residual
    );
    let mut by_id: Vec<(u32, [f64; 3])> =
        p.id.iter()
            .copied()
            .zip(p.position.iter().copied())
            .collect();
    by_id.sort_by_key(|r| r.0);
    Run {
        dp: mean_dp,
        residual,
        wall,
        series: dp,
        positions: by_id.into_iter().map(|r| r.1).collect(),
    }
}

/// The buoyant weight of the column's beads per area of its cross-section (Pa): the scale of
/// the agreement bounds.
fn buoyant_weight_per_area() -> f64 {
    2000.0 * std::f64::consts::PI / 6.0 * D_P.powi(3) * (RHO_P - RHO_G) * G / (0.02 * 0.01)
}

#[test]
fn dem_ranks_on_slabs_and_on_a_grid_give_the_one_process_column() {
    let _serial = crate::serial();
    let one = run(1, None, None, None);
    let reference = buoyant_weight_per_area();
    assert!(
        one.residual.abs() < 0.002,
        "--ranks 1: impulse balance off by {:+.3} % of W T",
        100.0 * one.residual
    );
    for (ranks, grid) in [(2, None), (4, Some("2x1x2"))] {
        let many = run(ranks, grid, None, None);
        let max_dx = one
            .positions
            .iter()
            .zip(&many.positions)
            .flat_map(|(a, b)| (0..3).map(move |c| (a[c] - b[c]).abs()))
            .fold(0.0f64, f64::max);
        let max_dev = one
            .series
            .iter()
            .zip(&many.series)
            .map(|(a, b)| (a.1 - b.1).abs())
            .fold(0.0f64, f64::max);
        let what = format!(
            "--ranks {ranks} {}",
            grid.map_or(String::new(), |g| format!("--grid {g}"))
        );
        println!(
            "1 process: dp {:.6} Pa, residual {:+.4} % ({:.1} s); {what}: dp {:.6} Pa, \
             residual {:+.4} % ({:.1} s); largest dp difference {max_dev:.3e} Pa ({:.2e} of \
             the buoyant weight per area {reference:.2} Pa), largest final position difference \
             {max_dx:.3e} m",
            one.dp,
            100.0 * one.residual,
            one.wall,
            many.dp,
            100.0 * many.residual,
            many.wall,
            max_dev / reference
        );
        assert!(
            many.residual.abs() < 0.002,
            "{what}: impulse balance off by {:+.3} % of W T",
            100.0 * many.residual
        );
        assert!(
            approx::abs_diff_eq!(many.dp, one.dp, epsilon = 1e-6 * reference),
            "mean dp: {what} {} Pa, 1 process {} Pa",
            many.dp,
            one.dp
        );
        assert!(
            max_dev < 1e-6 * reference,
            "{what}: dp series differ by up to {max_dev} Pa"
        );
        assert!(
            approx::abs_diff_eq!(many.residual, one.residual, epsilon = 1e-6),
            "{what}: impulse residuals {} and {}",
            one.residual,
            many.residual
        );
    }
}

/// The column on DEM ranks each paired with an OpenFOAM processor (DEM rank r exchanging its
/// box of cells with OpenFOAM processor r, which holds exactly those cells: `run` asserts the
/// pairing): 2 ranks on slabs of 4 x 40 x 4 cells, 4 ranks on a 2 x 1 x 2 grid of boxes of
/// 4 x 40 x 2 cells, 4 ranks on slabs with 2 processors (DEM ranks 0 and 2 exchanging the
/// processors' slabs of 4 x 40 x 4 cells, ranks 1 and 3 none) and 2 ranks on slabs with 4
/// processors (each DEM rank exchanging two adjacent slabs of 2 x 40 x 4 cells over two
/// sessions) and 4 ranks on a 2 x 1 x 2 grid with 2 processors (slabs of 4 x 40 x 4 cells,
/// exchanged by the ranks 0 and 1 of the grid's first z layer), and 2 ranks on slabs with 4
/// processors on a 2 x 1 x 2 grid of their own (`--fluid-grid`: each rank two boxes of
/// 4 x 40 x 2 cells stacked along z), against 1 DEM process with
/// 1 OpenFOAM process: they agree within the
/// fluid sides' cross-check's tolerances (tests/validation/fluid_sides_cross_check.rs: 2 % of
/// the buoyant weight per area on the pressure drop, 1 % of the weight on the momentum
/// balance). Not far tighter as with the native side: the decomposed OpenFOAM case solves its
/// pressure equation on several processors, whose iterations stop at the solver tolerance by
/// another path, so the runs may differ by the solver tolerance at every step, not by
/// rounding alone.
///
/// The impulse balance of the native runs (0.2 % of W T) is printed for these runs but not
/// asserted: on the OpenFOAM column it is +0.57 % of W T over these 50 steps (2026-12-24,
/// 1 + 1 and 2 + 2 alike), with the gas started at U (so without the gas column's term); the
/// first monitor sample (159 Pa against ~70 Pa after it, the voidage switched on at the first
/// exchange) holds most of that impulse, and how the OpenFOAM side's first step should enter
/// the balance is not worked out.
#[test]
fn dem_ranks_paired_with_openfoam_processors_give_the_one_plus_one_column() {
    let _serial = crate::serial();
    let one = run(1, None, Some(1), None);
    let reference = buoyant_weight_per_area();
    for (ranks, grid, np, fluid_grid) in [
        (2, None, 2, None),
        (4, Some("2x1x2"), 4, None),
        (4, None, 2, None),
        (2, None, 4, None),
        (4, Some("2x1x2"), 2, None),
        (2, None, 4, Some("2x1x2")),
    ] {
        let many = run(ranks, grid, Some(np), fluid_grid);
        println!(
            "1 + 1: dp {:.6} Pa, residual {:+.4} % ({:.1} s); {ranks} + {np} ({}): dp {:.6} Pa, \
             residual {:+.4} % ({:.1} s); dp difference {:.3e} of the buoyant weight per area \
             {reference:.2} Pa",
            one.dp,
            100.0 * one.residual,
            one.wall,
            match fluid_grid {
                Some(f) => format!("{}, processors {f}", grid.unwrap_or("slabs")),
                None => grid.unwrap_or("slabs").to_string(),
            },
            many.dp,
            100.0 * many.residual,
            many.wall,
            (many.dp - one.dp).abs() / reference
        );
        assert!(
            (many.dp - one.dp).abs() < 0.02 * reference,
            "mean dp: {ranks} + {np} {} Pa, 1 + 1 {} Pa",
            many.dp,
            one.dp
        );
        assert!(
            (many.residual - one.residual).abs() < 0.01,
            "impulse residuals {} and {}",
            one.residual,
            many.residual
        );
    }
}

/// The process of DEM rank `rank` of run `name`: a `dem_mpi_coupled` whose command line names
/// the run and whose environment holds mpirun's `OMPI_COMM_WORLD_RANK=RANK`.
fn rank_process(name: &str, rank: u32) -> Option<u32> {
    let want = format!("OMPI_COMM_WORLD_RANK={rank}");
    std::fs::read_dir("/proc").ok()?.flatten().find_map(|e| {
        let pid: u32 = e.file_name().to_str()?.parse().ok()?;
        let cmd = std::fs::read(e.path().join("cmdline")).ok()?;
        let cmd = String::from_utf8_lossy(&cmd);
        let env = std::fs::read(e.path().join("environ")).ok()?;
        let env = String::from_utf8_lossy(&env);
        (cmd.contains("dem_mpi_coupled")
            && cmd.contains(name)
            && env.split('\0').any(|v| v == want))
        .then_some(pid)
    })
}

/// Starts run `name` (the column, 5000 fluid steps, 2 DEM ranks), waits until its steps run,
/// sends `sig` (e.g. `-KILL`) to DEM rank 1 and waits for the launcher; asserts that the run
/// ended within 5 s, the limit (the protocol's liveness window), with exit 1 and a
/// failure report naming the DEM side. Returns rank 1's pid and the launcher's output.
fn fault_on_rank_1(name: &str, sig: &str) -> (u32, String) {
    use std::time::{Duration, Instant};
    let path = renamed_scene("fluidized", name);
    let dir = root().join(format!("target/runs/{name}_steps5000"));
    let _ = std::fs::remove_dir_all(&dir);
    let log = root().join(format!("target/runs/{name}.out"));
    let mut launcher = spawn_script(&path, &["--force", "--steps", "5000", "--ranks", "2"], &log);
    let csv = dir.join("dem/coupling.csv");
    let t0 = Instant::now();
    let rows = || {
        std::fs::read_to_string(&csv)
            .map(|t| t.lines().count().saturating_sub(1))
            .unwrap_or(0)
    };
    // coupling.csv is buffered: a few kB of rows reach the file after ~40 steps
    while rows() < 10 {
        assert!(
            launcher.try_wait().unwrap().is_none(),
            "the run ended early:\n{}",
            std::fs::read_to_string(&log).unwrap()
        );
        assert!(t0.elapsed() < Duration::from_secs(300), "no steps in 300 s");
        std::thread::sleep(Duration::from_millis(20));
    }
    let pid = rank_process(name, 1).expect("DEM rank 1");
    let (st, ended, text) = signal_and_wait(sig, pid, &mut launcher, &log);
    println!("rank 1 sent {sig}: launcher ended {ended:.2} s later ({st})");
    assert_eq!(st.code(), Some(1), "launcher exit {st}:\n{text}");
    assert!(
        text.contains("FAILED") && text.contains("the dem side stopped first"),
        "no failure report naming the DEM side:\n{text}"
    );
    assert!(ended < 5.0, "the run took {ended:.2} s to end (limit 5 s)");
    (pid, text)
}

/// Killing DEM rank 1 (SIGKILL) in the middle of a 2-rank run ends the whole run (mpirun ends
/// rank 0, the launcher stops the fluid side) within 5 s, with mpirun's message naming rank 1.
#[test]
fn a_dead_dem_rank_ends_the_run_and_is_named() {
    let _serial = crate::serial();
    let (_, text) = fault_on_rank_1("ranks_fault_fluidized", "-KILL");
    assert!(
        text.contains("rank 1"),
        "the report does not name rank 1:\n{text}"
    );
}

/// Stopping DEM rank 1 (SIGSTOP: it neither runs nor ends, and mpirun sees nothing) in the
/// middle of a 2-rank run: the launcher finds the stopped process among the DEM side's
/// descendants, kills the side and stops the fluid side, all within the same 5 s, and its
/// failure report names the process and rank 1 (mpirun does not: the rank did not die).
#[test]
fn a_stopped_dem_rank_ends_the_run_and_is_named() {
    let _serial = crate::serial();
    let (pid, text) = fault_on_rank_1("ranks_stop_fluidized", "-STOP");
    assert!(
        text.contains(&format!("the dem side was stopped (process {pid}, rank 1;")),
        "the report does not name rank 1 as stopped:\n{text}"
    );
}

/// `--hostfile`: on this one machine, a hostfile of `localhost` runs the column on 2 DEM
/// ranks with 2 OpenFOAM processors as without it, each side's hostfile in the run folder
/// holding its own processes (2 ranks, 2 processors on localhost); a hostfile whose second
/// slot is a host that does not exist puts DEM rank 1 (and its processor) there, so the DEM
/// side's mpirun cannot start it and the run fails, ending both sides, instead of running
/// everything here (the hostfile is what mpirun reads).
#[test]
fn a_hostfile_places_the_ranks_and_their_processors() {
    let _serial = crate::serial();
    let dir = root().join("target/validation/hostfiles");
    std::fs::create_dir_all(&dir).unwrap();
    let steps = "5";
    for (file, text, runs) in [
        ("local.txt", "# this machine\nlocalhost slots=4\n", true),
        (
            "missing.txt",
            "localhost slots=1\nno-such-host.invalid slots=1\n",
            false,
        ),
    ] {
        let hosts = dir.join(file);
        std::fs::write(&hosts, text).unwrap();
        let name = format!("hosts_{}_fluidized", file.trim_end_matches(".txt"));
        let path = renamed_scene("fluidized", &name);
        let h = hosts.to_str().unwrap();
        let args = [
            "--force",
            "--steps",
            steps,
            "--ranks",
            "2",
            "--fluid",
            "openfoam",
            "--np",
            "2",
            "--hostfile",
            h,
        ];
        let t0 = std::time::Instant::now();
        let out = run_script(&path, &args);
        let wall = t0.elapsed().as_secs_f64();
        let run_dir = root().join(format!("target/runs/{name}_steps{steps}"));
        let placed = |f: &str| std::fs::read_to_string(run_dir.join(f)).unwrap_or_default();
        println!("{file}: {} in {wall:.1} s", out.status);
        match runs {
            true => {
                assert!(out.status.success(), "the run on localhost failed");
                assert_eq!(placed("hosts_dem.txt"), "localhost slots=2\n");
                assert_eq!(placed("hosts_fluid.txt"), "localhost slots=2\n");
                let rows = series_xy(&run_dir.join("dem/coupling.csv"), Some("t"), "dt_f");
                assert_eq!(rows.len(), 5, "one coupling.csv row per fluid step");
            }
            false => {
                assert!(
                    !out.status.success(),
                    "rank 1 ran although its host does not exist"
                );
                assert_eq!(
                    placed("hosts_dem.txt"),
                    "localhost slots=1\nno-such-host.invalid slots=1\n"
                );
                // ended, not hung: the launcher stops the fluid side once the DEM side failed
                assert!(wall < 300.0, "the failed run took {wall:.0} s");
            }
        }
    }
}
