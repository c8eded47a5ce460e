//! The stability guard: refuses a time step above [`MAX_DT_OVER_TAU`] before a run, and after
//! every step detects a blow-up (non-finite state, overlap above a fraction of the radius,
//! mechanical energy growing with no input) and stops with a diagnosis.

use crate::forces::OverlapSite;
use crate::sim::{Simulation, StepStats};
use crate::vec3::*;
use crate::DemError;
use serde::{Deserialize, Serialize};

/// Largest allowed dt / tau (tau the collision time). Velocity Verlet on one linear contact is
/// stable up to dt = 2 tau / pi = 0.64 tau, but a particle with 12 contacts feels up to ~12 k_n in
/// one mode (stability ~ 0.18 tau), and restitution errors reach ~10% near tau/5
/// (docs/dem.md): beyond tau/5 results are not trustworthy, so a scene may not ask for it.
pub const MAX_DT_OVER_TAU: f64 = 0.2;

/// Limits the guard enforces after every step.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GuardSettings {
    /// Largest allowed overlap as a fraction of the (smaller) radius. Default 0.1.
    #[serde(default = "default_overlap")]
    pub max_overlap_fraction: f64,
    /// Allowed growth of the mechanical energy without input, in one step or since the start,
    /// as a fraction of the largest kinetic + elastic energy seen so far. Default 0.05.
    #[serde(default = "default_energy")]
    pub energy_tolerance: f64,
}

fn default_overlap() -> f64 {
    0.1
}
fn default_energy() -> f64 {
    0.05
}

impl Default for GuardSettings {
    fn default() -> Self {
        GuardSettings {
            max_overlap_fraction: default_overlap(),
            energy_tolerance: default_energy(),
        }
    }
}

/// Guard state carried through a run (part of a checkpoint).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Guard {
    /// The limits.
    pub settings: GuardSettings,
    /// Mechanical energy at the start, J.
    pub energy_start: f64,
    /// Largest kinetic + elastic energy seen, J.
    pub active_energy_max: f64,
    /// Round-off scale of the potential energy sum, J.
    pub potential_scale: f64,
}

impl Guard {
    /// A guard with the given limits, to be started by [`Guard::start`].
    pub fn new(settings: GuardSettings) -> Self {
        Guard {
            settings,
            energy_start: 0.0,
            active_energy_max: 0.0,
            potential_scale: 0.0,
        }
    }

    /// Records the initial energy.
    pub fn start(&mut self, s: &StepStats, potential_scale: f64) {
        self.energy_start = s.mechanical_energy();
        self.active_energy_max = active(s);
        self.potential_scale = potential_scale;
    }

    /// Takes the energy references of a new run that continues these beads (the clock set back
    /// to zero): the start energy from `s`, while the largest kinetic + elastic energy seen
    /// keeps what the beads went through before (a bed at rest after a start-up stage would
    /// otherwise give the checks the scale of its resting contacts alone).
    pub fn restart(&mut self, s: &StepStats, potential_scale: f64) {
        self.energy_start = s.mechanical_energy();
        self.active_energy_max = self.active_energy_max.max(active(s));
        self.potential_scale = potential_scale;
    }

    /// Checks the state after a step; `before` are the stats of the previous step.
    pub fn check(
        &mut self,
        sim: &Simulation,
        before: &StepStats,
        nonfinite: Option<usize>,
        site: OverlapSite,
        potential_scale: f64,
    ) -> crate::Result<()> {
        let p = &sim.particles;
        let fail = |diagnosis: String| DemError::Unstable {
            step: sim.step,
            time: sim.time,
            diagnosis,
        };
        let ratio = sim.dt / sim.collision_time;
        if let Some(i) = nonfinite {
            return Err(fail(format!(
                "particle id {} (index {i}) has a non-finite state: position {:?}, velocity {:?}. \
                 dt = {:.3e} s is {:.3} of the collision time {:.3e} s; reduce simulation.dt_over_tau \
                 or check external forces",
                p.id[i], p.position[i], p.velocity[i], sim.dt, ratio, sim.collision_time
            )));
        }
        let lim = self.settings.max_overlap_fraction;
        if sim.stats.max_overlap_ratio > lim || sim.stats.max_overlap_ratio.is_nan() {
            let what = match site {
                OverlapSite::Pair(i, j) => format!(
                    "particle id {} at {:?} overlaps particle id {} at {:?} (relative speed {:.3e} m/s)",
                    p.id[i],
                    p.position[i],
                    p.id[j],
                    p.position[j],
                    norm(sub(p.velocity[i], p.velocity[j]))
                ),
                OverlapSite::Wall(i, w) => format!(
                    "particle id {} at {:?} overlaps wall `{}` (speed {:.3e} m/s)",
                    p.id[i],
                    p.position[i],
                    sim.walls[w].name,
                    norm(p.velocity[i])
                ),
                OverlapSite::None => "unknown contact".to_string(),
            };
            return Err(fail(format!(
                "{what} by {:.1}% of its radius (limit {:.1}%, guard.max_overlap_fraction). \
                 The contact spring k_n = {:.3e} N/m is too soft for this impact speed (peak overlap \
                 ~ v sqrt(m_eff / k_n)), or dt/tau = {ratio:.3} is too large: raise the spring \
                 constant, lower the impact speed, or reduce simulation.dt_over_tau",
                100.0 * sim.stats.max_overlap_ratio,
                100.0 * lim,
                sim.coefficients.pp.kn
            )));
        }
        let now = &sim.stats;
        let act = active(now);
        self.active_energy_max = self.active_energy_max.max(act);
        let tol = self.settings.energy_tolerance;
        let floor = 1e-9 * potential_scale + 1e-30;
        let step_gain = now.mechanical_energy()
            - before.mechanical_energy()
            - (now.external_work - before.external_work);
        let total_gain = now.mechanical_energy() - self.energy_start - now.external_work;
        // Both checks use the largest kinetic + elastic energy seen as their scale. The step's
        // own active energy would not do: in a bed at rest it is the static elastic energy of
        // the load-bearing contacts, and single events without any instability (a contact that
        // formed between two steps, storing up to k (v dt)^2 / 2 that no kinetic energy paid
        // for; a Coulomb-limited tangential spring reset) change it by several per cent in one
        // step. A blow-up grows geometrically, so it passes this limit within a few steps.
        let gain_limit = tol * self.active_energy_max + floor;
        if step_gain > gain_limit || total_gain > gain_limit {
            let fastest = (0..p.len())
                .max_by(|&a, &b| {
                    norm2(p.velocity[a])
                        .partial_cmp(&norm2(p.velocity[b]))
                        .unwrap_or(std::cmp::Ordering::Equal)
                })
                .unwrap_or(0);
            return Err(fail(format!(
                "mechanical energy grew without input: {:.3e} J in the last step, {:.3e} J since \
                 the start (limit {:.1}% of the kinetic + elastic energy, guard.energy_tolerance). \
                 Fastest particle: id {} at {:?}, speed {:.3e} m/s. dt = {:.3e} s is {ratio:.3} of \
                 the collision time {:.3e} s: reduce simulation.dt_over_tau (0.05 is the default)",
                step_gain,
                total_gain,
                100.0 * tol,
                p.id.get(fastest).copied().unwrap_or(0),
                p.position.get(fastest).copied().unwrap_or([0.0; 3]),
                p.velocity.get(fastest).map(|v| norm(*v)).unwrap_or(0.0),
                sim.dt,
                sim.collision_time
            )));
        }
        Ok(())
    }
}

fn active(s: &StepStats) -> f64 {
    s.kinetic_translational + s.kinetic_rotational + s.elastic
}
