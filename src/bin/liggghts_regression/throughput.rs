//! Throughput on the dense bed: both engines on the same state and cores.

use super::*;

pub(crate) fn throughput(path: &Path, dir: &Path) -> Result<Vec<Row>> {
    let scene = Scene::from_file(path).map_err(anyhow::Error::from)?;
    let name = scene.name.clone();
    // The dense state: the scene's lattice relaxed under gravity for `duration`, by our engine,
    // written once as the shared data file (both engines start from it).
    let data = dir.join("dense.data");
    let probe_dt = scene.build().map_err(anyhow::Error::from)?.dt;
    let relax = steps_of(&scene, probe_dt);
    if !data.exists() {
        let mut sim = scene.build().map_err(anyhow::Error::from)?;
        let t0 = Instant::now();
        pool(2)?.install(|| sim.run_steps(relax).map_err(anyhow::Error::from))?;
        eprintln!(
            "  dense state: {} particles relaxed {relax} steps in {:.1} s",
            sim.particles.len(),
            t0.elapsed().as_secs_f64()
        );
        for v in sim.particles.velocity.iter_mut() {
            *v = [0.0; 3];
        }
        for w in sim.particles.omega.iter_mut() {
            *w = [0.0; 3];
        }
        let (lo, hi) = domain(&scene, &sim.particles, 0, sim.dt);
        write_shared_data_file(&data, &sim.particles, lo, hi)?;
    }
    let m = scene.build().map_err(anyhow::Error::from)?.particles.mass[0];
    let exact = hooke_equivalent(&scene, m)?;
    let timed: u64 = 1000;
    let sim0 = from_data(&exact, &data)
        .build()
        .map_err(anyhow::Error::from)?;
    let n = sim0.particles.len();
    let pk = packing(
        &sim0.particles.position,
        &sim0.particles.radius,
        up_axis(&scene)?,
        match scene.walls.first() {
            Some(WallSpec::Box { lo, hi, .. }) => Vessel::Box { lo: *lo, hi: *hi },
            _ => bail!("dense bed needs a box"),
        },
    );
    eprintln!(
        "  dense state: {n} particles, coordination {:.2}, core solid fraction {:.3}",
        pk.coordination, pk.solid_fraction
    );
    let mut rows = vec![
        Row::new(
            &name,
            "particles",
            n as f64,
            n as f64,
            Rule::Abs { tol: 0.0 },
        ),
        Row::new(
            &name,
            "state_coordination",
            pk.coordination,
            pk.coordination,
            Rule::Abs { tol: 0.0 },
        ),
    ];
    for cores in [2usize, 1] {
        let input = liggghts_input(
            &exact,
            &data,
            timed,
            sim0.dt,
            &LigOutput {
                thermo: 0,
                dump_every: 0,
            },
        )?;
        let log = run_liggghts(dir, &input, cores, &format!("liggghts_{cores}core"))?;
        let lig_rate = loop_rate(&log)?;
        // Ours: the same law (exact mode) and state; timed over the same steps after one step
        // of warm-up (LIGGGHTS's loop time also excludes its setup).
        let mut best = 0.0f64;
        // "exact_scalar": the exact mode with the scalar reference pair kernel, for the speed
        // of the default lanes kernel against it in the same run; "default_f32": the default
        // law with the single-precision kernel (both printed, not rows).
        for (mode, sc) in [
            ("exact", &exact),
            ("exact_scalar", &exact),
            ("default", &scene),
            ("default_f32", &scene),
        ] {
            let mut sim = from_data(sc, &data).build().map_err(anyhow::Error::from)?;
            if mode == "exact_scalar" {
                sim.pair_kernel = dem::forces::PairKernel::Scalar;
            } else if mode == "default_f32" {
                sim.pair_kernel = dem::forces::PairKernel::LanesF32;
            }
            let rate = pool(cores)?.install(|| -> Result<f64> {
                sim.step().map_err(anyhow::Error::from)?;
                let t0 = Instant::now();
                sim.run_steps(timed).map_err(anyhow::Error::from)?;
                Ok(timed as f64 * n as f64 / t0.elapsed().as_secs_f64())
            })?;
            eprintln!(
                "  {cores} core(s): liggghts {lig_rate:.3e}, ours ({mode}) {rate:.3e} particle-steps/s"
            );
            if mode == "exact" {
                best = rate;
            } else if mode == "default" {
                rows.push(Row::new(
                    &name,
                    &format!(
                        "throughput_{cores}core{}_default_law",
                        if cores > 1 { "s" } else { "" }
                    ),
                    lig_rate,
                    rate,
                    Rule::AtLeast { tol: 2.0 },
                ));
            }
        }
        rows.push(Row::new(
            &name,
            &format!("throughput_{cores}core{}", if cores > 1 { "s" } else { "" }),
            lig_rate,
            best,
            Rule::AtLeast { tol: 2.0 },
        ));
    }
    Ok(rows)
}

// ---------------------------------------------------------------------------------------------
// Kind::Example
