//! The shipped LIGGGHTS example (hysteresis/in.noHysteresis) against its translation.

use super::*;

pub(crate) fn example(path: &Path, dir: &Path) -> Result<Vec<Row>> {
    let scene = Scene::from_file(path).map_err(anyhow::Error::from)?;
    let name = scene.name.clone();
    // LIGGGHTS: the shipped input, unmodified, included from a wrapper that only dumps the
    // final state after it.
    let src = Path::new(EXAMPLE_DIR).join("in.noHysteresis");
    let text = std::fs::read_to_string(&src).with_context(|| format!("{}", src.display()))?;
    std::fs::write(dir.join("in.noHysteresis"), &text)?;
    std::fs::create_dir_all(dir.join("post"))?;
    let wrapper = format!(
        "include in.noHysteresis\nwrite_dump all custom final.dump id radius x y z vx vy vz \
         omegax omegay omegaz modify format \"%d{}\"\n",
        " %.17g".repeat(10)
    );
    let t0 = Instant::now();
    run_liggghts(dir, &wrapper, 1, "liggghts")?;
    eprintln!("  liggghts example: {:.1} s", t0.elapsed().as_secs_f64());
    let dump = read_dump(&dir.join("final.dump"))?;
    let lx: Vec<Vec3> = dump.values().map(|a| a.x).collect();
    let lr: Vec<f64> = dump.values().map(|a| a.radius).collect();

    let mut sim = scene.build().map_err(anyhow::Error::from)?;
    let steps = steps_of(&scene, sim.dt);
    let t0 = Instant::now();
    pool(2)?.install(|| sim.run_steps(steps).map_err(anyhow::Error::from))?;
    eprintln!(
        "  ours: {} particles, {steps} steps in {:.1} s",
        sim.particles.len(),
        t0.elapsed().as_secs_f64()
    );
    let up = up_axis(&scene)?;
    let vessel = scene
        .walls
        .iter()
        .find_map(|w| match w {
            WallSpec::Cylinder { center, radius, .. } => Some(Vessel::Cylinder {
                center: *center,
                radius: *radius,
                floor: 0.0,
            }),
            _ => None,
        })
        .context("example scene needs a cylinder")?;
    let lp = packing(&lx, &lr, up, vessel);
    let op = packing(&sim.particles.position, &sim.particles.radius, up, vessel);
    // The example's 1000 beads cover the 5 cm cylinder's floor about once: the final state is
    // close to a monolayer, still sliding (mu = 0.05) at 0.5 s, so a bulk solid fraction has no
    // meaning. Compared instead: the share of beads touching the floor, their mean distance from
    // the axis, the mean height and the coordination number.
    let floor_share = |x: &[Vec3], r: &[f64]| {
        x.iter().zip(r).filter(|(p, r)| p[up] < **r).count() as f64 / x.len() as f64
    };
    let radial = |x: &[Vec3]| {
        x.iter()
            .map(|p| (p[0] * p[0] + p[1] * p[1]).sqrt())
            .sum::<f64>()
            / x.len() as f64
    };
    let (ox, or) = (&sim.particles.position, &sim.particles.radius);
    Ok(vec![
        Row::new(
            &name,
            "particles",
            lx.len() as f64,
            sim.particles.len() as f64,
            Rule::Abs { tol: 0.0 },
        ),
        Row::new(
            &name,
            "floor_contact_share(abs)",
            floor_share(&lx, &lr),
            floor_share(ox, or),
            Rule::Abs { tol: 0.05 },
        ),
        Row::new(
            &name,
            "mean_axis_distance_m",
            radial(&lx),
            radial(ox),
            Rule::Rel {
                tol: 0.05,
                floor: 0.0,
            },
        ),
        Row::new(
            &name,
            "mean_height_m",
            lp.mean_height,
            op.mean_height,
            Rule::Rel {
                tol: 0.05,
                floor: 0.0,
            },
        ),
        Row::new(
            &name,
            "coordination(abs)",
            lp.coordination,
            op.coordination,
            Rule::Abs { tol: 0.1 },
        ),
    ])
}
