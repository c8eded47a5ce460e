//! Frozen regions: beads held where they are, left out of the work of a step.
//!
//! A scene's `[[frozen]]` block names a box; at its time `at` every bead whose centre lies in
//! the box is frozen for the rest of the run: its velocity and spin are set to zero and never
//! integrated again, a pair of two frozen beads is left out of the neighbour list (no force
//! evaluation, no history), and a frozen bead has no wall contacts. A pair of a frozen and a
//! free bead is an ordinary contact of the scene's law: the free bead feels it, the frozen
//! bead's share is discarded (as LIGGGHTS's `fix freeze` does; the pair's effective mass stays
//! that of two beads, so a bead rebounds from a frozen bead of its own mass with the
//! restitution of a damping ratio 1/sqrt(2) of the scene's, docs/dem.md "Frozen regions").
//!
//! What it saves is the frozen beads' share of the pair, wall and integration work; it is
//! only right where those beads would not move (the static base of a bed, a rough floor made
//! of beads). A frozen bead's weight reaches no wall: the floor load of a run counts only the
//! free beads. The distributed engine (`dem_mpi`) refuses frozen regions.

use crate::scene::{finite_vec, nonneg, ordered_corners};
use crate::sim::{is_ghost, Simulation};
use crate::vec3::Vec3;
use crate::Result;
use serde::{Deserialize, Serialize};

/// `[[frozen]]`: the box whose beads are frozen at time `at`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FrozenSpec {
    /// Lower corner of the box holding the centres to freeze, m.
    pub lo: Vec3,
    /// Upper corner, m (every component above `lo`'s).
    pub hi: Vec3,
    /// Simulated time at which the beads then in the box are frozen, s (>= 0; default 0: at
    /// the first step).
    #[serde(default)]
    pub at: f64,
}

impl FrozenSpec {
    /// Checks the box and the time; `field` names the block (e.g. `frozen[0]`).
    pub fn validate(&self, field: &str) -> Result<()> {
        finite_vec(&format!("{field}.lo"), self.lo)?;
        finite_vec(&format!("{field}.hi"), self.hi)?;
        ordered_corners(field, self.lo, self.hi)?;
        nonneg(&format!("{field}.at"), self.at)
    }

    /// Whether the centre `x` lies in the box (closed below, open above).
    pub fn contains(&self, x: Vec3) -> bool {
        (0..3).all(|k| x[k] >= self.lo[k] && x[k] < self.hi[k])
    }
}

/// Whether particle `i` is frozen under the mask `frozen` (empty: none is).
#[inline(always)]
pub fn is_frozen(frozen: &[bool], i: usize) -> bool {
    !frozen.is_empty() && frozen[i]
}

impl Simulation {
    /// Freezes the beads of every pending region whose time has come (within half a step),
    /// then rebuilds the lists without their pairs. Returns whether anything was frozen.
    pub(crate) fn apply_due_freezes(&mut self) -> bool {
        let now = self.time + 0.5 * self.dt;
        let (due, later): (Vec<FrozenSpec>, Vec<FrozenSpec>) =
            std::mem::take(&mut self.freeze_pending)
                .into_iter()
                .partition(|f| f.at <= now);
        self.freeze_pending = later;
        if due.is_empty() {
            return false;
        }
        self.freeze(&due);
        true
    }

    /// Freezes now the beads whose centres lie in any of `regions` (their times ignored) and
    /// rebuilds the lists without the pairs of two frozen beads. Returns the frozen count.
    pub fn freeze(&mut self, regions: &[FrozenSpec]) -> usize {
        let p = &mut self.particles;
        if p.frozen.is_empty() {
            p.frozen = vec![false; p.len()];
        }
        for i in 0..p.len() {
            if !is_ghost(&self.ghost, i) && regions.iter().any(|f| f.contains(p.position[i])) {
                p.frozen[i] = true;
                p.velocity[i] = [0.0; 3];
                p.omega[i] = [0.0; 3];
            }
        }
        self.rebuild();
        self.frozen_count()
    }

    /// Number of frozen beads.
    pub fn frozen_count(&self) -> usize {
        self.particles.frozen.iter().filter(|f| **f).count()
    }
}
