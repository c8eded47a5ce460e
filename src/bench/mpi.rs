//! `jetbed bench mpi`: strong scaling of the DEM alone over MPI ranks against LIGGGHTS 3.8 in
//! one run. The dense hcp bed of `bench dem --scene hcp` is written once as a data file that
//! both engines read; `dem_mpi` (the exact LIGGGHTS law) and LIGGGHTS (the regression harness's
//! translation of the same scene) each run the same steps on 1 and 2 ranks of one thread, the 2
//! ranks cut normal to x in both (LIGGGHTS's `processors * 1 1`). Then the full jet bed's time
//! per simulated second is projected from the measured per-rank figures ([`super::mpi_model`]).

use super::liggghts::{engine, translate};
use super::mpi_model::{project, Bed, Costs, Shape};
use anyhow::{ensure, Context, Result};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Settings of `bench mpi`.
pub(super) struct MpiRun {
    /// Beads of the dense hcp bed ([`super::dense_bed_of`]).
    pub(super) particles: usize,
    /// Timed steps of each engine and rank count.
    pub(super) steps: u64,
    /// Rounds of the four runs (the best of each is kept).
    pub(super) rounds: usize,
    /// Rank counts of the projection.
    pub(super) project: Vec<usize>,
    /// Assumed message latency, s.
    pub(super) latency_s: f64,
    /// Assumed bandwidth of one rank's messages, bytes/s.
    pub(super) bandwidth: f64,
    /// The full bed's scene (time step, beads, bead size).
    pub(super) jetbed_scene: PathBuf,
}

/// The 1-minute load average and the two after it (the machine is shared).
fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "?".into())
}

/// `dem_mpi`'s summary (`key = value` lines of rank 0).
type Summary = HashMap<String, String>;

fn value(s: &Summary, key: &str) -> Result<f64> {
    s.get(key)
        .with_context(|| format!("dem_mpi printed no `{key}`"))?
        .parse()
        .with_context(|| format!("dem_mpi's `{key}`"))
}

/// Runs `f` (which starts and waits for child processes) and returns its result with the cores
/// its children used: their CPU seconds over its wall seconds.
fn cores_used<T>(f: impl FnOnce() -> Result<T>) -> Result<(T, f64)> {
    let (cpu0, t0) = (super::children_cpu_seconds(), std::time::Instant::now());
    let out = f()?;
    let cpu = super::children_cpu_seconds() - cpu0;
    Ok((out, cpu / t0.elapsed().as_secs_f64()))
}

/// Runs `dem_mpi` on `ranks` ranks of one thread each (mpirun above 1; cuts normal to x).
fn run_ours(bin: &Path, scene: &Path, steps: u64, ranks: usize) -> Result<Summary> {
    let mut cmd = if ranks > 1 {
        let mut c = Command::new("mpirun");
        c.args(["--oversubscribe", "-np", &ranks.to_string()])
            .args(["-x", "RAYON_NUM_THREADS"])
            .arg(bin);
        c
    } else {
        Command::new(bin)
    };
    cmd.arg(scene).args(["--steps", &steps.to_string()]);
    if ranks > 1 {
        cmd.args(["--axis", "x"]);
    }
    let out = cmd
        .env("RAYON_NUM_THREADS", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .output()
        .context("starting dem_mpi (mpirun: scripts/setup_mpi.sh)")?;
    ensure!(
        out.status.success(),
        "dem_mpi on {ranks} rank(s) failed ({}): {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    Ok(String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.split_once(" = "))
        .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
        .collect())
}

/// The full bed of `path`: beads, their volume at the paper's 64 % static packing, the paper's
/// static bed height, ghost width and time step as the scene's DEM side sets them.
fn jet_bed(path: &Path) -> Result<Bed> {
    let scene = scene::Scene::from_file(path)?;
    let dem = scene.dem()?;
    let Some(dem::insert::InsertSpec::Lattice {
        diameter,
        density,
        count: Some(count),
        ..
    }) = dem.insert.first()
    else {
        anyhow::bail!(
            "{}: the projection needs a lattice insert with a count",
            path.display()
        );
    };
    let v_p = std::f64::consts::PI / 6.0 * diameter.powi(3);
    let m = density * v_p;
    let (law, c) = dem.coefficients();
    let tau = dem::scene::run_collision_time(law, &c, &[m, m])?;
    let dt = dem.time_step(tau);
    Ok(Bed {
        particles: *count as f64,
        // reference/jetbed.toml: the count assumes 64 % static packing, bed 0.3371 m high
        volume_m3: *count as f64 * v_p / 0.64,
        height_m: 0.3371,
        ghost_width_m: diameter * (1.0 + dem.simulation.skin_fraction),
        dt_s: dt,
    })
}

/// Runs the benchmark and prints its figures.
pub(super) fn bench_mpi(r: &MpiRun) -> Result<()> {
    ensure!(r.steps >= 1, "--steps must be >= 1");
    ensure!(r.rounds >= 1, "--rounds must be >= 1");
    ensure!(
        r.latency_s >= 0.0 && r.bandwidth > 0.0,
        "--latency must be >= 0 s and --bandwidth > 0 bytes/s"
    );
    let bin = std::env::current_exe()?.with_file_name("dem_mpi");
    ensure!(
        bin.exists(),
        "{} not found: build it (cargo build --release -p dem_mpi, or run scripts/bench_mpi.sh)",
        bin.display()
    );
    let bed = jet_bed(&r.jetbed_scene)?;
    let dir = std::fs::canonicalize(".")?.join("target/bench/mpi");
    std::fs::create_dir_all(&dir)?;
    println!("load_average_before: {}", load());
    let scene = super::dense_bed_of(r.particles)?;
    let pool = crate::thread_pool(Some(2))?;
    let state = pool.install(|| super::relaxed_hcp(&scene, r.particles))?;
    let data = dir.join("dense.data");
    let (lo, hi) = translate::domain(&scene, &state.sim.particles, 0, state.sim.dt);
    translate::write_shared_data_file(&data, &state.sim.particles, lo, hi)?;
    let mut exact = translate::hooke_equivalent(&scene, state.sim.particles.mass[0])?;
    exact.insert = vec![dem::insert::InsertSpec::File { path: data.clone() }];
    let scene_path = dir.join("dense_bed_exact.toml");
    std::fs::write(&scene_path, toml::to_string(&exact)?)?;
    let n = state.sim.particles.len() as f64;
    let dt = state.sim.dt;
    let input = translate::liggghts_input(
        &exact,
        &data,
        r.steps,
        dt,
        &translate::LigOutput {
            thermo: 0,
            dump_every: 0,
        },
    )?;
    println!("state: {}", state.description);
    println!("particles: {n}");
    println!(
        "steps: {} of dt = {dt:.4e} s, each engine and rank count",
        r.steps
    );
    println!("law: liggghts_hooke (the LIGGGHTS hooke/stiffness law, both engines)");
    println!("decomposition: 2 ranks cut normal to x in both (LIGGGHTS processors * 1 1, dem_mpi --axis x)");
    let (o, two, theirs) = run_rounds(r, &bin, &scene_path, &dir, &input)?;
    println!(
        "best_of_{}_rounds: ours {:.4e} / {:.4e}, liggghts {:.4e} / {:.4e} particle-steps/s (1 / 2 ranks)",
        r.rounds, o[0], o[1], theirs[0], theirs[1]
    );
    for (k, ranks) in [1, 2].iter().enumerate() {
        println!(
            "ratio_ours_over_liggghts_{ranks}_rank: {:.3}",
            o[k] / theirs[k]
        );
    }
    println!(
        "scaling_efficiency: ours {:.3}, liggghts {:.3} (2-rank throughput / (2 x 1-rank))",
        o[1] / (2.0 * o[0]),
        theirs[1] / (2.0 * theirs[0])
    );
    let bytes_per_ghost = print_communication(&two, &state.sim.particles, n)?;
    println!("load_average_after: {}", load());
    print_projection(r, &bed, o, bytes_per_ghost);
    Ok(())
}

/// The rounds of the four runs (ours and LIGGGHTS on 1 and 2 ranks), each printed; returns
/// the best of ours (1 and 2 ranks), the 2-rank summary of our best, and the best of LIGGGHTS.
fn run_rounds(
    r: &MpiRun,
    bin: &Path,
    scene_path: &Path,
    dir: &Path,
    input: &str,
) -> Result<([f64; 2], Summary, [f64; 2])> {
    // the best of the rounds of each engine and rank count: the run least slowed by the
    // machine's other load (every run is printed)
    let mut ours: [Option<(f64, Summary)>; 2] = [None, None];
    let mut theirs = [0.0f64; 2];
    for round in 1..=r.rounds {
        for (k, ranks) in [1usize, 2].into_iter().enumerate() {
            let (s, cores) = cores_used(|| run_ours(bin, scene_path, r.steps, ranks))?;
            let rate = value(&s, "particle_steps_per_s")?;
            println!(
                "round {round}: ours_{ranks}_rank {rate:.4e} particle-steps/s, {cores:.2} cores used, {:.4e} per core used (load {})",
                rate / cores,
                load()
            );
            if ours[k].as_ref().is_none_or(|(best, _)| rate > *best) {
                ours[k] = Some((rate, s));
            }
            let name = format!("liggghts_{ranks}rank");
            let (log, cores) = cores_used(|| engine::run_liggghts(dir, input, ranks, &name))?;
            let rate = engine::loop_rate(&log)?;
            println!(
                "round {round}: liggghts_{ranks}_rank {rate:.4e} particle-steps/s, {cores:.2} cores used, {:.4e} per core used (load {})",
                rate / cores,
                load()
            );
            theirs[k] = theirs[k].max(rate);
        }
    }
    println!("cores_used: CPU seconds of the run's processes over its wall seconds, start-up included (MPI's busy waiting counts as use)");
    let [Some((o0, _)), Some((o1, two))] = ours else {
        anyhow::bail!("--rounds must be >= 1");
    };
    let o = [o0, o1];
    Ok((o, two, theirs))
}

/// Prints our 2-rank run's communication (bytes per step, busiest rank, time in messages) and
/// checks the ghost count against the bed's geometry; returns the bytes per ghost.
fn print_communication(
    two: &Summary,
    particles: &dem::particles::Particles,
    n: f64,
) -> Result<f64> {
    let (ghost, migrant) = (
        value(two, "ghost_bytes_per_step")?,
        value(two, "migrant_bytes_per_step")?,
    );
    let (ghost_max, ghosts_max) = (
        value(two, "rank_max_ghost_bytes_per_step")?,
        value(two, "rank_max_ghosts")?,
    );
    println!(
        "ours_bytes_per_step: total {:.0} (ghosts {ghost:.0}, migrants {migrant:.0}), busiest rank {ghost_max:.0} ghosts + {:.0} migrants, {ghosts_max:.0} ghosts held",
        ghost + migrant,
        value(two, "rank_max_migrant_bytes_per_step")?
    );
    println!("liggghts_bytes_per_step: not reported by LIGGGHTS");
    println!(
        "ours_message_s_min_max: {} of wall {} s; redistributions {}",
        two.get("message_s_min_max").map_or("?", |s| s.as_str()),
        two.get("wall_s").map_or("?", |s| s.as_str()),
        two.get("redistributions").map_or("?", |s| s.as_str())
    );
    // the model's inputs: this rank's core, the bytes per ghost, and the ghost count's
    // geometry checked on the measured face (n A w with the box's cross-section)
    let bytes_per_ghost = ghost_max / ghosts_max.max(1.0);
    let (mut plo, mut phi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for x in &particles.position {
        for a in 0..3 {
            plo[a] = plo[a].min(x[a]);
            phi[a] = phi[a].max(x[a]);
        }
    }
    let d = 2.0 * particles.max_radius();
    let ext: Vec<f64> = (0..3).map(|a| phi[a] - plo[a] + d).collect();
    let width = value(two, "ghost_width_m")?;
    let geometric = n / (ext[0] * ext[1] * ext[2]) * ext[1] * ext[2] * width;
    println!(
        "model_check: {ghosts_max:.0} ghosts held against n A w = {geometric:.0} (beads per m^3 of the bed's box x its cross-section x the ghost width {width:.4e} m)"
    );
    Ok(bytes_per_ghost)
}

/// Prints the full jet bed's projected time per simulated second at each of `r.project`
/// ranks, for cubes and slabs, from our measured rates `o` (1 and 2 ranks).
fn print_projection(r: &MpiRun, bed: &Bed, o: [f64; 2], bytes_per_ghost: f64) {
    let model = |rate: f64| Costs {
        rate,
        bytes_per_ghost,
        latency_s: r.latency_s,
        bandwidth: r.bandwidth,
    };
    println!(
        "projection: {} beads, dt {:.4e} s ({:.4e} steps per simulated s), ghost width {:.4e} m, {:.2} B per ghost; network assumed: latency {:.1e} s, {:.2e} B/s per rank",
        bed.particles,
        bed.dt_s,
        1.0 / bed.dt_s,
        bed.ghost_width_m,
        bytes_per_ghost,
        r.latency_s,
        r.bandwidth
    );
    let rates = [("1-rank core", o[0]), ("2-rank per rank", 0.5 * o[1])];
    for shape in [Shape::Cubes, Shape::Slabs] {
        for &ranks in &r.project {
            let Some(pr) = project(bed, &model(rates[0].1), ranks, shape) else {
                println!(
                    "projection {shape:?} {ranks} ranks: refused (slabs of {:.3e} m, thinner than the ghost width)",
                    bed.height_m / ranks as f64
                );
                continue;
            };
            let slow = project(bed, &model(rates[1].1), ranks, shape)
                .map_or(f64::NAN, |p| p.per_simulated_s(bed.dt_s));
            println!(
                "projection {shape:?} {ranks} ranks: {:.0} owned + {:.0} ghosts, size {:.3e} m; per step compute {:.3e} s, latency {:.3e} s, transfer {:.3e} s ({:.3e} B); {:.4e} s per simulated s ({:.2} h; {:.4e} s at the {} rate)",
                pr.owned,
                pr.ghosts,
                pr.size_m,
                pr.compute_s,
                pr.latency_s,
                pr.transfer_s,
                pr.bytes,
                pr.per_simulated_s(bed.dt_s),
                pr.per_simulated_s(bed.dt_s) / 3600.0,
                slow,
                rates[1].0
            );
        }
    }
}
