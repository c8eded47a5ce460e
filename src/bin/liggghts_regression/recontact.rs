//! Kind::Recontact: exact-mode runs in which a pair separates and touches again and a particle
//! hits a wall twice, compared with LIGGGHTS at every step.
//!
//! LIGGGHTS 3.8 keeps a particle-particle tangential history after the pair separates and
//! clears it only at a neighbour-list rebuild at which the pair does not overlap; a primitive
//! wall's history is cleared the first step without overlap (docs/liggghts.md gives the source
//! functions and the experiments). These scenes make that visible: in one no rebuild happens
//! between the two contacts of the pair (the kept history changes the second contact); in the
//! other a fast bead elsewhere makes both engines rebuild while the pair is apart but still in
//! the list (the history is cleared then). The harness checks that our run really is such a case
//! before it compares.

use super::*;

/// What our run shows about the contacts of particles 1 and 2 (the scene's pair).
#[derive(Debug, Default)]
struct Episodes {
    /// Particle-particle contact episodes (steps with a contact after steps without).
    pair: u32,
    /// Particle-wall contact episodes (over all particles and walls).
    wall: u32,
    /// Re-contacts after the pair left its previous contact with a non-zero history and no
    /// list rebuild happened until it touched again (LIGGGHTS keeps the history).
    unbuilt_gap: u32,
    /// Re-contacts after the pair left with a non-zero history and the list was rebuilt while
    /// the pair was apart by less than the skin, so still listed (LIGGGHTS clears it then).
    listed_rebuild_gap: u32,
}

/// Follows the contacts of a run step by step and fills [`Episodes`].
struct Tracker {
    ep: Episodes,
    pairs_before: u64,
    walls_before: u64,
    /// While the pair is apart: the history it left with, whether the list was rebuilt
    /// since, and whether a rebuild found it apart by less than the skin.
    apart: Option<(f64, bool, bool)>,
}

impl Tracker {
    /// Notes the step just taken; `hist_before` / `builds_before`: the largest pair history and
    /// the build count before it.
    fn observe(&mut self, sim: &Simulation, hist_before: f64, builds_before: u64) -> Result<()> {
        let (pc, wc) = (sim.stats.pair_contacts, sim.stats.wall_contacts);
        let rebuilt = sim.neighbours.builds > builds_before;
        if self.pairs_before > 0 && pc == 0 {
            // Left the contact: the history of its last step.
            self.apart = Some((hist_before, false, false));
        }
        if let Some((_, any, listed)) = self.apart.as_mut() {
            if rebuilt {
                *any = true;
                *listed |= pair_gap(sim)? < sim.neighbours.skin;
            }
        }
        if self.pairs_before == 0 && pc > 0 {
            if let Some((h, any, listed)) = self.apart.take() {
                if h > 0.0 && !any {
                    self.ep.unbuilt_gap += 1;
                }
                if h > 0.0 && listed {
                    self.ep.listed_rebuild_gap += 1;
                }
            }
            self.ep.pair += 1;
        }
        if self.walls_before == 0 && wc > 0 {
            self.ep.wall += 1;
        }
        (self.pairs_before, self.walls_before) = (pc, wc);
        Ok(())
    }
}

/// Worst difference so far per (particle id, quantity: dx v omega, component).
type WorstMap = std::collections::BTreeMap<(u32, usize, usize), Worst>;

/// Compares our state with LIGGGHTS's frame of the same step. `floors`: displacement, speed
/// and spin scales of the scene (the rule of `contact`: each vector's magnitude, floored at
/// 1e-3 of its scale, so a zero component compares against round-off of the scale).
fn compare_step(
    worst: &mut WorstMap,
    l: &Frame,
    sim: &Simulation,
    x0: &std::collections::BTreeMap<u32, Vec3>,
    floors: [f64; 3],
) -> Result<()> {
    let p = &sim.particles;
    for i in 0..p.len() {
        let id = p.id[i];
        let a = l.get(&id).with_context(|| format!("atom {id} missing"))?;
        let ours_dx = sub(p.position[i], x0[&id]);
        let lig_dx = sub(a.x, x0[&id]);
        for (q, la, ob) in [
            (0, lig_dx, ours_dx),
            (1, a.v, p.velocity[i]),
            (2, a.w, p.omega[i]),
        ] {
            let s = norm(la).max(norm(ob)).max(floors[q] * 1e-3);
            for c in 0..3 {
                let rel = (la[c] - ob[c]).abs() / s;
                let e = worst.entry((id, q, c)).or_insert(Worst {
                    rel: -1.0,
                    lig: 0.0,
                    ours: 0.0,
                    scale: s,
                });
                if rel > e.rel || rel.is_nan() {
                    *e = Worst {
                        rel,
                        lig: la[c],
                        ours: ob[c],
                        scale: s,
                    };
                }
            }
        }
    }
    Ok(())
}

/// Gap between particles 1 and 2 (distance minus the radii), m.
fn pair_gap(sim: &Simulation) -> Result<f64> {
    let (a, b) = (
        sim.index_of(1).context("particle 1")?,
        sim.index_of(2).context("particle 2")?,
    );
    let p = &sim.particles;
    Ok(norm(sub(p.position[b], p.position[a])) - p.radius[a] - p.radius[b])
}

/// Largest tangential displacement held by any particle-particle entry of the list, m.
fn largest_history(sim: &Simulation) -> f64 {
    sim.neighbours
        .history
        .to_vec()
        .iter()
        .map(|h| norm(*h))
        .fold(0.0, f64::max)
}

/// `Neighbor list builds = N` of the LIGGGHTS log (builds during the run, the setup's excluded).
fn liggghts_builds(log: &str) -> Result<f64> {
    let l = log
        .lines()
        .rev()
        .find(|l| l.starts_with("Neighbor list builds"))
        .context("no `Neighbor list builds` line in the LIGGGHTS log")?;
    let n = l.rsplit('=').next().unwrap_or("").trim();
    n.parse::<f64>()
        .with_context(|| format!("neighbour builds in `{l}`"))
}

/// Largest relative difference of one component over the run and where it occurred.
#[derive(Clone, Copy)]
struct Worst {
    /// Relative difference (|a - b| / s).
    rel: f64,
    /// LIGGGHTS's value there.
    lig: f64,
    /// Ours there.
    ours: f64,
    /// The scale s used there.
    scale: f64,
}

pub(super) fn recontact(path: &Path, dir: &Path, rebuild_between: bool) -> Result<Vec<Row>> {
    let (scene, name, dt, steps, data) = prepare(path, dir)?;
    let out = LigOutput {
        thermo: 0,
        dump_every: 1,
    };
    let input = liggghts_input(&scene, &data, steps, dt, &out)?;
    let log = run_liggghts(dir, &input, 1, "liggghts")?;
    let frames: std::collections::BTreeMap<u64, Frame> =
        read_frames(&dir.join("traj.dump"))?.into_iter().collect();
    let mut sim = from_data(&scene, &data)
        .build()
        .map_err(anyhow::Error::from)?;
    let x0: std::collections::BTreeMap<u32, Vec3> = sim
        .particles
        .id
        .iter()
        .zip(&sim.particles.position)
        .map(|(&id, &x)| (id, x))
        .collect();
    let vscale = speed_scale(&sim.particles);
    ensure!(vscale > 0.0, "re-contact scenes need a moving particle");
    let rmax = sim.particles.max_radius();
    let t_end = steps as f64 * dt;
    let mut worst = WorstMap::new();
    let mut track = Tracker {
        ep: Episodes::default(),
        pairs_before: 0,
        walls_before: 0,
        apart: None,
    };
    let floors = [vscale * t_end, vscale, vscale / rmax];
    for k in 1..=steps {
        let hist_before = largest_history(&sim);
        let builds_before = sim.neighbours.builds;
        sim.step().map_err(anyhow::Error::from)?;
        track.observe(&sim, hist_before, builds_before)?;
        let l = frames
            .get(&k)
            .with_context(|| format!("LIGGGHTS dump has no step {k}"))?;
        compare_step(&mut worst, l, &sim, &x0, floors)?;
    }
    let ep = track.ep;
    eprintln!("  {name}: {ep:?}, builds {}", sim.neighbours.builds - 1);
    // The scene must exercise what it is for, else its rows would prove nothing.
    ensure!(
        ep.wall >= 2,
        "{name}: needs a particle-wall re-contact, saw {} wall contact episodes",
        ep.wall
    );
    if rebuild_between {
        ensure!(
            ep.listed_rebuild_gap >= 1,
            "{name}: needs a re-contact after a rebuild that found the pair apart but listed, \
             with a non-zero history ({ep:?})"
        );
    } else {
        ensure!(
            ep.unbuilt_gap >= 1,
            "{name}: needs a re-contact with the history of the previous contact and no \
             rebuild in between ({ep:?})"
        );
    }
    let mut rows = vec![
        Row::new(
            &name,
            "steps",
            steps as f64,
            sim.step as f64,
            Rule::Abs { tol: 0.0 },
        ),
        // Both engines rebuild when a particle has moved more than half the skin since the
        // last build (the same test on the same positions): the counts must be equal.
        Row::new(
            &name,
            "neighbour_builds",
            liggghts_builds(&log)?,
            (sim.neighbours.builds - 1) as f64,
            Rule::Abs { tol: 0.0 },
        ),
    ];
    // 1e-9, as for single contacts: the same formulas in a different order give round-off of
    // 1e-16 per operation; over the four contacts of these runs it stays below 1e-13 (measured
    // in docs/liggghts.md), while the history kept or cleared at the wrong time changes the
    // second contact by more than 1e-4.
    const EXACT: f64 = 1e-9;
    for ((id, q, c), w) in worst {
        let qn = ["dx", "v", "omega"][q];
        let ax = ["x", "y", "z"][c];
        rows.push(Row::new(
            &name,
            &format!("p{id}.{qn}{ax}(all steps)"),
            w.lig,
            w.ours,
            Rule::Rel {
                tol: EXACT,
                floor: w.scale,
            },
        ));
    }
    Ok(rows)
}
