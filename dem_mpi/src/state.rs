//! The final state of a run as one file, written by rank 0 and read by the tests: every
//! particle's id, position (m), velocity (m/s) and angular velocity (rad/s), sorted by id
//! (bincode).

use dem::particles::Particles;
use dem::sim::is_ghost;
use dem::vec3::Vec3;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One particle's final state.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct Row {
    /// Particle id.
    pub id: u32,
    /// Position, m.
    pub position: Vec3,
    /// Velocity, m/s.
    pub velocity: Vec3,
    /// Angular velocity, rad/s.
    pub omega: Vec3,
}

/// The rows of the owned particles of `p` (`ghost` as in [`dem::Simulation::ghost`]), sorted
/// by id.
pub fn rows(p: &Particles, ghost: &[bool]) -> Vec<Row> {
    let mut v: Vec<Row> = (0..p.len())
        .filter(|&i| !is_ghost(ghost, i))
        .map(|i| Row {
            id: p.id[i],
            position: p.position[i],
            velocity: p.velocity[i],
            omega: p.omega[i],
        })
        .collect();
    v.sort_by_key(|r| r.id);
    v
}

/// Writes `rows` to `path`.
///
/// # Errors
/// I/O errors, naming the file.
pub fn write(path: &Path, rows: &[Row]) -> anyhow::Result<()> {
    let bytes = bincode::serialize(rows)?;
    std::fs::write(path, bytes)
        .map_err(|e| anyhow::anyhow!("writing the final state {}: {e}", path.display()))
}

/// Reads a file written by [`write`].
///
/// # Errors
/// I/O and format errors, naming the file.
pub fn read(path: &Path) -> anyhow::Result<Vec<Row>> {
    let bytes = std::fs::read(path)
        .map_err(|e| anyhow::anyhow!("reading the final state {}: {e}", path.display()))?;
    Ok(bincode::deserialize(&bytes)?)
}
