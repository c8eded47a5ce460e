//! The final relaxation: the tiled and clipped beads as a run with the scene's own contact law,
//! walls, gravity and time step, stepped until the floor carries the bed's weight and the beads
//! are at rest.

use super::spec::BedSpec;
use crate::particles::{ParticleInit, Particles};
use crate::run::Progress;
use crate::sim::Simulation;
use crate::vec3::*;
use crate::{DemError, Result};
use std::sync::atomic::{AtomicBool, Ordering};

/// Steps between checks of the rest criteria.
const CHECK_EVERY: u64 = 100;

/// When the relaxation stops.
#[derive(Clone, Copy, Debug)]
pub struct RelaxLimits {
    /// Steps always taken, so that the near-wall beads find their walls.
    pub min_steps: u64,
    /// Steps at most.
    pub max_steps: u64,
    /// Rest: kinetic energy per bead below this times m g d.
    pub kinetic_tolerance: f64,
    /// Rest: |floor load / weight - 1| below this.
    pub load_tolerance: f64,
}

impl Default for RelaxLimits {
    /// 2000 to 50,000 steps; rest at a kinetic energy per bead below 1e-6 m g d and the floor
    /// load within 0.2 %. The kinetic bound is not 1e-8: a few surface beads left on two
    /// contacts by the unload (stable at g k_s / k, not under g) roll off their perches under
    /// the real gravity and carry most of the kinetic energy (1e-8 to 1e-7 m g d per bead after
    /// 2000 steps of the CI beds, growing slowly), while the bulk is at rest (docs/packing.md).
    fn default() -> Self {
        RelaxLimits {
            min_steps: 2000,
            max_steps: 50_000,
            kinetic_tolerance: 1e-6,
            load_tolerance: 2e-3,
        }
    }
}

/// The run of the bed at `positions`, at rest (zero velocities), with its forces evaluated.
pub fn bed_simulation(spec: &BedSpec, positions: &[Vec3]) -> Result<Simulation> {
    let mut p = Particles::default();
    for (k, &x) in positions.iter().enumerate() {
        p.push(&ParticleInit {
            id: k as u32 + 1,
            position: x,
            velocity: [0.0; 3],
            omega: [0.0; 3],
            diameter: spec.diameter,
            density: spec.density,
        });
    }
    Simulation::new(
        p,
        spec.walls.clone(),
        spec.law,
        spec.coefficients,
        [0.0, -spec.gravity, 0.0],
        spec.dt,
        spec.skin,
        spec.collision_time,
        spec.guard,
    )
}

/// Gives the run's bead-bead contacts the tangential displacements `history` of `pairs`
/// (indices of the beads as given to [`bed_simulation`], i < j, sorted); the run's own pairs
/// absent there keep theirs.
pub fn set_pair_history(sim: &mut Simulation, pairs: &[[u32; 2]], history: &[Vec3]) {
    let nl = &mut sim.neighbours;
    if nl.history.len() != nl.partners.len() {
        return;
    }
    let id = &sim.particles.id;
    for i in 0..id.len() {
        for e in nl.offsets[i] as usize..nl.offsets[i + 1] as usize {
            let (a, b) = (id[i] - 1, id[nl.partners[e] as usize] - 1);
            let key = [a.min(b), a.max(b)];
            if let Ok(k) = pairs.binary_search(&key) {
                // The stored displacement is that of the lower index against the higher one.
                let s = if a < b {
                    history[k]
                } else {
                    scale(history[k], -1.0)
                };
                nl.history.set(e, s);
            }
        }
    }
}

/// Floor load over the bed's weight (1 when the floor carries everything).
pub fn floor_load_ratio(sim: &Simulation, floor: usize) -> f64 {
    let w = sim.total_weight()[1];
    sim.stats.wall_force[floor][1] / w
}

/// Writes a checkpoint of the relaxation when one is due (always when stopping): called every
/// 50 steps with the run, the steps done and whether a stop was asked.
pub type RelaxSave<'a> = &'a mut dyn FnMut(&Simulation, u64, bool) -> Result<()>;

/// Steps `sim`, which has taken `from` relaxation steps, until it is at rest with the floor
/// carrying its weight (see [`RelaxLimits`]), or `limits.max_steps`. Returns the steps taken in
/// all. `progress` sees (step, max_steps, time); `save` writes checkpoints.
///
/// # Errors
/// An unstable step, the writer's error, or [`DemError::Stopped`] when `stop` is raised.
pub fn relax(
    sim: &mut Simulation,
    spec: &BedSpec,
    limits: RelaxLimits,
    progress: Option<&dyn Progress>,
    stop: Option<&AtomicBool>,
    from: u64,
    mut save: Option<RelaxSave>,
) -> Result<u64> {
    let n = sim.particles.len().max(1) as f64;
    let ke_scale = n * spec.mass() * spec.gravity * spec.diameter;
    let mut taken = from;
    while taken < limits.max_steps {
        sim.step()?;
        taken += 1;
        if taken >= limits.min_steps && taken.is_multiple_of(CHECK_EVERY) {
            let ke = sim.stats.kinetic_translational + sim.stats.kinetic_rotational;
            let load = floor_load_ratio(sim, spec.floor);
            if ke < limits.kinetic_tolerance * ke_scale
                && (load - 1.0).abs() < limits.load_tolerance
            {
                break;
            }
        }
        if taken.is_multiple_of(50) {
            if let Some(p) = progress {
                p.update(taken, limits.max_steps, sim.time);
            }
            let stopping = stop.is_some_and(|f| f.load(Ordering::Relaxed));
            if let Some(save) = save.as_mut() {
                save(sim, taken, stopping)?;
            }
            if stopping {
                return Err(DemError::Stopped);
            }
        }
    }
    Ok(taken)
}
