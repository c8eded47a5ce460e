//! Settling scenes: a pour in both engines, compared by its statistics.

use super::*;

pub(crate) fn settle(path: &Path, dir: &Path) -> Result<Vec<Row>> {
    let scene = Scene::from_file(path).map_err(anyhow::Error::from)?;
    let name = scene.name.clone();
    let probe = scene.build().map_err(anyhow::Error::from)?;
    let m = probe.particles.mass[0];
    ensure!(
        probe.particles.mass.iter().all(|&x| x == m),
        "settle scenes must be monodisperse"
    );
    let dt = probe.dt;
    let steps = steps_of(&scene, dt);
    let thermo = (steps / 200).max(1);
    let up = up_axis(&scene)?;
    let exact = hooke_equivalent(&scene, m)?;
    let (data, _) = write_shared_data(&scene, dir, steps)?;
    let walls = primitive_walls(&exact)?;
    let vessel = match scene.walls.first() {
        Some(WallSpec::Box { lo, hi, .. }) => Vessel::Box { lo: *lo, hi: *hi },
        _ => bail!("settle scenes need a box as first wall"),
    };
    // LIGGGHTS serial: results do not depend on the rank count, and on a shared 2-core machine
    // two busy-polling MPI ranks of a small system run up to 20x slower than one.
    let input = liggghts_input(
        &exact,
        &data,
        steps,
        dt,
        &LigOutput {
            thermo,
            dump_every: 0,
        },
    )?;
    // Ours: one thread below 2000 particles (per-step overhead dominates), else two.
    let threads = if probe.particles.len() < 2000 { 1 } else { 2 };
    let modes = [("exact", &exact), ("default", &scene)];
    // With one thread each, the three runs (LIGGGHTS, our exact mode, our default law) are
    // independent single-core jobs: they run side by side, which on 2 cores halves the wall time
    // of the quick set. Their printed speeds are then measured under that load (the statistics
    // compared here do not depend on timing); the throughput scene measures speed alone.
    let concurrent = threads == 1;
    let liggghts_run = || -> Result<(String, f64)> {
        let t0 = Instant::now();
        let log = run_liggghts(dir, &input, 1, "liggghts")?;
        Ok((log, t0.elapsed().as_secs_f64()))
    };
    let ours_run = |sc: &Scene| run_ours(sc, &data, dt, steps, thermo, &walls, threads);
    let ours_run = &ours_run;
    let (lig, ours): (Result<(String, f64)>, Vec<Result<OursRun>>) = if concurrent {
        std::thread::scope(|scope| {
            let handles: Vec<_> = modes
                .iter()
                .map(|(_, sc)| scope.spawn(move || ours_run(sc)))
                .collect();
            let lig = liggghts_run();
            let ours = handles
                .into_iter()
                .map(|h| {
                    h.join()
                        .unwrap_or_else(|_| bail!("our engine's run panicked"))
                })
                .collect();
            (lig, ours)
        })
    } else {
        let lig = liggghts_run();
        (lig, modes.iter().map(|(_, sc)| ours_run(sc)).collect())
    };
    let (log, lig_wall) = lig?;
    let load = if concurrent {
        ", the three runs side by side"
    } else {
        ""
    };
    eprintln!(
        "  liggghts 1 rank{load}: {lig_wall:.1} s, {:.3e} particle-steps/s",
        loop_rate(&log)?
    );
    let ncol = 4 + 3 * walls.len();
    let tr = thermo_rows(&log, ncol);
    ensure!(!tr.is_empty(), "no thermo rows in the LIGGGHTS log");
    let lsteps: Vec<u64> = tr.iter().map(|r| r[0] as u64).collect();
    // store_force is the force on the particles; the force on the wall is its negative.
    let lforces: Vec<Vec<Vec3>> = tr
        .iter()
        .map(|r| {
            (0..walls.len())
                .map(|k| [-r[4 + 3 * k], -r[5 + 3 * k], -r[6 + 3 * k]])
                .collect()
        })
        .collect();
    let late = steps - steps / 5;
    let lig_hist = History {
        wall_final: late_mean(&lsteps, &lforces, late),
        steps: lsteps,
        ke: tr.iter().map(|r| r[2] + r[3]).collect(),
    };
    let dump = read_dump(&dir.join("final.dump"))?;
    let lx: Vec<Vec3> = dump.values().map(|a| a.x).collect();
    let lr: Vec<f64> = dump.values().map(|a| a.radius).collect();
    let lig_pack = packing(&lx, &lr, up, vessel);

    let mut rows = Vec::new();
    for ((mode, _), run) in modes.iter().zip(ours) {
        let mut run = run?;
        eprintln!(
            "  ours ({mode}) {threads} thread(s){load}: {:.1} s, {:.3e} particle-steps/s",
            run.wall_s,
            steps as f64 * run.sim.particles.len() as f64 / run.wall_s
        );
        run.hist.wall_final = late_mean(&run.hist.steps[1..], &run.forces, late);
        let sim = &run.sim;
        let ours_pack = packing(&sim.particles.position, &sim.particles.radius, up, vessel);
        let sc_name = format!("{name}[{mode}]");
        rows.extend(settle_rows(
            &sc_name,
            &lig_pack,
            &ours_pack,
            &lig_hist,
            &run.hist,
            &walls,
            up,
            dt,
            sim.total_weight(),
            2.0 * sim.particles.radius[0],
        ));
        // Both engines against the analytic floor load (the weight) are in the floor rows.
    }
    Ok(rows)
}

/// One settle in our engine: the final state, its kinetic-energy history and the wall forces
/// every `thermo` steps, and its wall time (s).
struct OursRun {
    sim: Simulation,
    hist: History,
    forces: Vec<Vec<Vec3>>,
    wall_s: f64,
}

/// Runs `sc` from the shared data file for `steps` steps of `dt` on `threads` threads.
fn run_ours(
    sc: &Scene,
    data: &Path,
    dt: f64,
    steps: u64,
    thermo: u64,
    walls: &[PrimWall],
    threads: usize,
) -> Result<OursRun> {
    let mut sim = from_data(sc, data).build().map_err(anyhow::Error::from)?;
    ensure!(sim.dt == dt, "time step differs");
    let mut hist = History {
        steps: vec![0],
        ke: vec![sim.stats.kinetic_translational + sim.stats.kinetic_rotational],
        wall_final: vec![],
    };
    let mut forces: Vec<Vec<Vec3>> = Vec::new();
    let t0 = Instant::now();
    pool(threads)?.install(|| -> Result<()> {
        for s in 1..=steps {
            sim.step().map_err(anyhow::Error::from)?;
            if s % thermo == 0 {
                forces.push(
                    walls
                        .iter()
                        .map(|w| sim.wall_force(&w.name).unwrap_or([0.0; 3]))
                        .collect(),
                );
                hist.steps.push(s);
                hist.ke
                    .push(sim.stats.kinetic_translational + sim.stats.kinetic_rotational);
            }
        }
        Ok(())
    })?;
    Ok(OursRun {
        sim,
        hist,
        forces,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

#[allow(clippy::too_many_arguments)]
pub(crate) fn settle_rows(
    scene: &str,
    lp: &Packing,
    op: &Packing,
    lh: &History,
    oh: &History,
    walls: &[PrimWall],
    up: usize,
    dt: f64,
    weight: Vec3,
    d: f64,
) -> Vec<Row> {
    // 0.01 for a core of ~1000 beads (random packings of one pour differ by ~0.005); a 500-bead settle's core holds ~150
    // beads, whose solid fraction spreads by ~0.01 between realizations of the same pour: 0.02.
    let phi_tol = if scene.starts_with("settle_small") {
        0.02
    } else {
        0.01
    };
    // Bulk coordination (beads 2 d clear of the floor, the side walls and the surface, as
    // dem::packing measures its beds): the column's bulk holds ~1000 beads, whose mean's
    // standard error is ~1 %, so the 5 % of the whole-bed row; settle_small's holds only ~35
    // (per-bead spread ~1.2 contacts: standard error ~4 % per engine, ~6 % for the
    // difference), so 10 %. Set after seeing settle_small's first result (3.9 % apart).
    let bulk_z_tol = if scene.starts_with("settle_small") {
        0.10
    } else {
        0.05
    };
    let mut rows = vec![
        Row::new(
            scene,
            "solid_fraction(abs)",
            lp.solid_fraction,
            op.solid_fraction,
            Rule::Abs { tol: phi_tol },
        ),
        Row::new(
            scene,
            "coordination",
            lp.coordination,
            op.coordination,
            Rule::Rel {
                tol: 0.05,
                floor: 0.0,
            },
        ),
        Row::new(
            scene,
            "bulk_coordination",
            lp.bulk_coordination,
            op.bulk_coordination,
            Rule::Rel {
                tol: bulk_z_tol,
                floor: 0.0,
            },
        ),
        Row::new(
            scene,
            "mean_height_m",
            lp.mean_height,
            op.mean_height,
            Rule::Rel {
                tol: 0.03,
                floor: 0.0,
            },
        ),
        Row::new(
            scene,
            "surface_m",
            lp.surface,
            op.surface,
            Rule::Abs { tol: 0.5 * d },
        ),
    ];
    rows.extend(history_rows(scene, lh, oh, dt));
    rows.extend(wall_rows(scene, lh, oh, walls, up, weight));
    rows
}

/// The kinetic-energy history's rows: its peak, the times it falls below 10 % and 1 % of
/// the peak, and its final fraction of the peak.
fn history_rows(scene: &str, lh: &History, oh: &History, dt: f64) -> Vec<Row> {
    let mut rows = Vec::new();
    let (lk, lt10, lt, lf) = history_stats(lh, dt);
    let (ok, ot10, ot, of) = history_stats(oh, dt);
    rows.push(Row::new(
        scene,
        "ke_peak_J",
        lk,
        ok,
        Rule::Rel {
            tol: 0.02,
            floor: 0.0,
        },
    ));
    rows.push(Row::new(
        scene,
        "ke_below_10%_time_s",
        lt10,
        ot10,
        Rule::Rel {
            tol: 0.15,
            floor: 0.0,
        },
    ));
    rows.push(Row::new(
        scene,
        "ke_below_1%_time_s",
        lt,
        ot,
        Rule::Rel {
            tol: 0.15,
            floor: 0.0,
        },
    ));
    rows.push(Row::new(
        scene,
        "ke_final/ke_peak",
        lf,
        of,
        Rule::BothBelow { tol: 1e-3 },
    ));
    rows
}

/// The walls' final loads: the floor's normal force and its ratio to the weight, and each
/// side wall's force magnitude.
fn wall_rows(
    scene: &str,
    lh: &History,
    oh: &History,
    walls: &[PrimWall],
    up: usize,
    weight: Vec3,
) -> Vec<Row> {
    let mut rows = Vec::new();
    let w = norm(weight);
    for (k, wall) in walls.iter().enumerate() {
        let (lf, of) = (lh.wall_final[k], oh.wall_final[k]);
        let is_floor = wall.args.starts_with(["x", "y", "z"][up]) && wall.name.ends_with("min");
        if is_floor {
            rows.push(Row::new(
                scene,
                &format!("{}.F_normal_N", wall.name),
                -lf[up],
                -of[up],
                Rule::Rel {
                    tol: 0.01,
                    floor: 0.0,
                },
            ));
            // At rest on frictionless side walls the floor carries the whole weight.
            rows.push(Row::new(
                scene,
                "floor_load/weight",
                -lf[up] / w,
                -of[up] / w,
                Rule::BothNear {
                    target: 1.0,
                    tol: 0.01,
                },
            ));
        } else if !wall.args.starts_with(["x", "y", "z"][up]) {
            // Side walls: the horizontal load a settled bed exerts depends on its contact
            // network (history of the fall); compared at 30% of the larger, floored by 1% of W.
            rows.push(Row::new(
                scene,
                &format!("{}.|F|_N", wall.name),
                norm(lf),
                norm(of),
                Rule::Rel {
                    tol: 0.3,
                    floor: 0.01 * w,
                },
            ));
        }
    }
    rows
}

// ---------------------------------------------------------------------------------------------
// Kind::Throughput
