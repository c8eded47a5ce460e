//! A bed generation that stops (Ctrl-C, a killed process) goes on where it stood: while it
//! unloads the tiled bed ([`super::unload`]) and while it relaxes it in the real law
//! ([`super::relax`]) it writes its state every few minutes, and on a stop request, next to the
//! cache as `<key>.resume` (and `<key>.resume.sim`, the relaxation's run in the
//! [`crate::checkpoint`] format). The next call with the same spec reads it and takes the same
//! steps as an uninterrupted generation, bit for bit; a finished bed removes both files.

use super::cache;
use super::settler::{SettlerState, SettlerStateRef};
use super::unload::UnloadAt;
use super::BedTimings;
use crate::checkpoint;
use crate::sim::Simulation;
use crate::vec3::Vec3;
use crate::{DemError, Result};
use serde::{Deserialize, Serialize};
use std::io::{BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

/// Layout of the resume files; a file of another version is ignored (the generation starts
/// again).
pub const RESUME_VERSION: u32 = 1;

/// Which part of the generation a resume file continues.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
enum Phase {
    /// The unload of the tiled bed in the settler; the settler's state and the centres at rest
    /// under g follow the header.
    Unload { at: UnloadAt },
    /// The relaxation in the real law, `taken` steps done; the run is in `<key>.resume.sim`.
    Relax { taken: u64 },
}

#[derive(Serialize, Deserialize)]
struct Header {
    version: u32,
    key: String,
    timings: BedTimings,
    phase: Phase,
}

/// A generation read back from its resume files.
pub enum Saved {
    /// In the unload: the settler's state, where it stands, and the centres at rest under g
    /// (past the settle), m.
    Unload {
        /// The settler's state.
        settler: Box<SettlerState>,
        /// Where the unload goes on from.
        at: UnloadAt,
        /// Centres at rest under the full gravity, m.
        soft: Option<Vec<Vec3>>,
        /// Time and work spent so far.
        timings: BedTimings,
    },
    /// In the relaxation: the run and its steps done.
    Relax {
        /// The run.
        sim: Box<Simulation>,
        /// Relaxation steps done.
        taken: u64,
        /// Time and work spent so far.
        timings: BedTimings,
    },
}

/// The resume file of the bed `key` in the cache folder `dir`.
pub fn header_path(dir: &Path, key: &str) -> PathBuf {
    dir.join(format!("{key}.resume"))
}

/// The relaxation's run of the bed `key` in `dir`.
pub fn sim_path(dir: &Path, key: &str) -> PathBuf {
    dir.join(format!("{key}.resume.sim"))
}

fn io(what: &str, path: &Path, e: std::io::Error) -> DemError {
    DemError::io(format!("{what} {}", path.display()), e)
}

fn encode(path: &Path, e: bincode::Error) -> DemError {
    DemError::Checkpoint {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// Writes `write`'s output to `path` through a temporary file and a rename, so that a stop
/// in the middle leaves the previous file whole.
fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<std::fs::File>) -> Result<()>,
) -> Result<()> {
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d).map_err(|e| io("creating", d, e))?;
    }
    let tmp = path.with_extension("resume-tmp");
    let f = std::fs::File::create(&tmp).map_err(|e| io("creating", &tmp, e))?;
    let mut w = BufWriter::new(f);
    let written = write(&mut w)
        .and_then(|()| w.flush().map_err(|e| io("writing", &tmp, e)))
        .and_then(|()| std::fs::rename(&tmp, path).map_err(|e| io("renaming to", path, e)));
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

/// Writes the resume file of `key` in `dir`: the header of `phase` with `timings`, then what
/// `body` writes after it.
fn write_resume(
    dir: &Path,
    key: &str,
    timings: &BedTimings,
    phase: Phase,
    body: impl FnOnce(&mut BufWriter<std::fs::File>) -> bincode::Result<()>,
) -> Result<()> {
    let path = header_path(dir, key);
    let header = Header {
        version: RESUME_VERSION,
        key: key.to_string(),
        timings: *timings,
        phase,
    };
    write_atomically(&path, |w| {
        bincode::serialize_into(&mut *w, &header)
            .and_then(|()| body(w))
            .map_err(|e| encode(&path, e))
    })
}

/// Saves an unload: the settler's `state`, where it stands, and the centres at rest under g
/// once known.
pub fn save_unload(
    dir: &Path,
    key: &str,
    timings: &BedTimings,
    state: SettlerStateRef,
    at: UnloadAt,
    soft: Option<&[Vec3]>,
) -> Result<()> {
    write_resume(dir, key, timings, Phase::Unload { at }, |w| {
        bincode::serialize_into(&mut *w, &state)?;
        bincode::serialize_into(&mut *w, &soft)
    })
}

/// Saves the relaxation's run `sim` after `taken` steps (`scene_text`: the scene it is made
/// for, as the run's checkpoints carry it), in the cache's format.
pub fn save_relax(
    dir: &Path,
    key: &str,
    timings: &BedTimings,
    sim: &Simulation,
    taken: u64,
    scene_text: &str,
) -> Result<()> {
    cache::save(&sim_path(dir, key), sim, scene_text)?;
    write_resume(dir, key, timings, Phase::Relax { taken }, |_| Ok(()))
}

/// The saved generation of the bed `key` in `dir`, if there is a readable one of this layout
/// and key (anything else is treated as absent: the generation starts again and overwrites it).
pub fn load(dir: &Path, key: &str) -> Option<Saved> {
    let path = header_path(dir, key);
    let mut r = BufReader::new(std::fs::File::open(&path).ok()?);
    let header: Header = bincode::deserialize_from(&mut r).ok()?;
    if header.version != RESUME_VERSION || header.key != key {
        return None;
    }
    match header.phase {
        Phase::Unload { at } => {
            let settler: Box<SettlerState> = bincode::deserialize_from(&mut r).ok()?;
            let soft: Option<Vec<Vec3>> = bincode::deserialize_from(&mut r).ok()?;
            let past_settle = !matches!(at, UnloadAt::Settle(_));
            let whole = soft
                .as_ref()
                .map_or(!past_settle, |s| s.len() == settler.x.len());
            whole.then_some(Saved::Unload {
                settler,
                at,
                soft,
                timings: header.timings,
            })
        }
        Phase::Relax { taken } => {
            let cp = checkpoint::load(&sim_path(dir, key)).ok()?;
            Some(Saved::Relax {
                sim: Box::new(cp.sim),
                taken,
                timings: header.timings,
            })
        }
    }
}

/// Removes the resume files of the bed `key` in `dir` (absent ones are no error).
pub fn remove(dir: &Path, key: &str) {
    let _ = std::fs::remove_file(header_path(dir, key));
    let _ = std::fs::remove_file(sim_path(dir, key));
}
