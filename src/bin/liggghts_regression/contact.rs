//! Single-contact scenes: both engines from the same two-particle state, compared component by component.

use super::*;

pub(crate) fn contact(path: &Path, dir: &Path) -> Result<Vec<Row>> {
    let (scene, name, dt, steps, data) = prepare(path, dir)?;
    let input = liggghts_input(
        &scene,
        &data,
        steps,
        dt,
        &LigOutput {
            thermo: 0,
            dump_every: 0,
        },
    )?;
    run_liggghts(dir, &input, 1, "liggghts")?;
    let lig = read_dump(&dir.join("final.dump"))?;
    let mut sim = from_data(&scene, &data)
        .build()
        .map_err(anyhow::Error::from)?;
    let x0 = sim.particles.position.clone();
    let vscale = speed_scale(&sim.particles);
    ensure!(vscale > 0.0, "contact scenes need a moving particle");
    sim.run_steps(steps).map_err(anyhow::Error::from)?;
    let p = &sim.particles;
    let mut rows = Vec::new();
    rows.push(Row::new(
        &name,
        "steps",
        steps as f64,
        sim.step as f64,
        Rule::Abs { tol: 0.0 },
    ));
    let t = steps as f64 * dt;
    // 1e-9: LIGGGHTS and we evaluate the same formulas in a different order; round-off
    // (1e-16 relative per operation) grows through the ~100-step contact to ~1e-13, far below.
    const EXACT: f64 = 1e-9;
    for (i, &x0i) in x0.iter().enumerate() {
        let id = p.id[i];
        let l = lig.get(&id).with_context(|| format!("atom {id} missing"))?;
        let r = p.radius[i];
        let ours_dx = sub(p.position[i], x0i);
        let lig_dx = sub(l.x, x0i);
        for (q, a, b, floor) in [
            ("dx", lig_dx, ours_dx, vscale * t),
            ("v", l.v, p.velocity[i], vscale),
            ("omega", l.w, p.omega[i], vscale / r),
        ] {
            let s = norm(a).max(norm(b)).max(floor * 1e-3);
            for (c, axn) in ["x", "y", "z"].iter().enumerate() {
                rows.push(Row::new(
                    &name,
                    &format!("p{id}.{q}{axn}"),
                    a[c],
                    b[c],
                    Rule::Rel {
                        tol: EXACT,
                        floor: s,
                    },
                ));
            }
        }
    }
    Ok(rows)
}

// ---------------------------------------------------------------------------------------------
// Packing statistics (the same code for both engines' final states)
