//! The memory traffic of one step, as a lower bound: the bytes a step between two neighbour
//! rebuilds must move between memory and the cores if every array it uses is streamed exactly
//! once (read, and written where the step changes it), with no cache reuse across steps. A
//! benchmark divides its particle-steps per second times this figure by the machine's
//! measured stream bandwidth to say how far a run is from the memory-bandwidth limit: a
//! fraction well below 1 means the step is bound by arithmetic or latency, not by bandwidth.
//!
//! Per particle: position, velocity, spin, force and torque (24 B each) read and written; radius
//! and mass (8 B each) read; the position at the last rebuild (24 B, or 12 B in single
//! precision: the skin test) and the two list offsets (pairs and walls, 4 B each) read; an
//! external force (24 B) and a linear drag (coefficient and target velocity, 32 B) read when
//! present. Per pair-list entry: the
//! partner index (4 B) read, the tangential history (24 B, or 12 B stored in single precision,
//! none without friction) read and written; for each wall-list entry its wall id (2 B) read and
//! its history (24 B) read and written. A rebuild's own traffic is not counted.

use crate::sim::Simulation;

/// Bytes one step streams at the least, split by what they belong to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepTraffic {
    /// Particle arrays, B.
    pub particles: f64,
    /// Pair- and wall-list entries with their histories, B.
    pub lists: f64,
}

impl StepTraffic {
    /// Bytes per step in all.
    pub fn total(&self) -> f64 {
        self.particles + self.lists
    }
}

/// The lower-bound traffic of one step of `sim` in its current state (list lengths as built).
pub fn step_traffic(sim: &Simulation) -> StepTraffic {
    let p = &sim.particles;
    let n = p.len() as f64;
    let read_write = 2.0 * 24.0 * 5.0;
    let nb = &sim.neighbours;
    let read_only = 2.0 * 8.0
        + nb.position_at_build.word_bytes() as f64
        + 2.0 * 4.0
        + if p.external_force.is_some() {
            24.0
        } else {
            0.0
        }
        + if p.drag.is_some() { 32.0 } else { 0.0 };
    let pair_entry = 4.0 + 2.0 * nb.history.entry_bytes() as f64;
    let wall_entry = 2.0 + 2.0 * 24.0;
    StepTraffic {
        particles: n * (read_write + read_only),
        lists: nb.partners.len() as f64 * pair_entry + nb.wall_ids.len() as f64 * wall_entry,
    }
}
