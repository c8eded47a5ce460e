//! Generated beds on disk: one checkpoint file (the [`crate::checkpoint`] format) per spec,
//! named by the spec's key, so a second request with the same parameters loads at once.

use crate::checkpoint::{self, CheckpointRef, FORMAT_VERSION};
use crate::sim::Simulation;
use crate::Result;
use std::path::{Path, PathBuf};

/// Default folder of the cached beds (relative to the working directory).
pub const DEFAULT_DIR: &str = "target/beds";

/// Path of the bed with key `key` in `dir`.
pub fn path_of(dir: &Path, key: &str) -> PathBuf {
    dir.join(format!("{key}.bin"))
}

/// The cached state at `path`, if there is a readable one (an unreadable or outdated file is
/// treated as absent and will be overwritten).
pub fn load(path: &Path) -> Option<Simulation> {
    if !path.exists() {
        return None;
    }
    checkpoint::load(path).ok().map(|cp| cp.sim)
}

/// Writes `sim` to `path` atomically, with `scene_text` (the scene it was made for).
pub fn save(path: &Path, sim: &Simulation, scene_text: &str) -> Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)
            .map_err(|e| crate::DemError::io(format!("creating {}", dir.display()), e))?;
    }
    checkpoint::save(
        path,
        &CheckpointRef {
            format_version: FORMAT_VERSION,
            scene_text,
            csv_len: 0,
            next_vtk: 0,
            sim,
        },
    )
}
