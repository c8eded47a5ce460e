//! Checkpoints: the complete [`Simulation`] plus the scene text and the output bookkeeping,
//! serialised with bincode and written atomically (temporary file, then rename).

use crate::sim::Simulation;
use crate::{DemError, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Version of the checkpoint layout; a mismatch is refused with a clear message.
pub const FORMAT_VERSION: u32 = 3;

/// What a checkpoint holds.
#[derive(Serialize, Deserialize)]
pub struct Checkpoint {
    /// Layout version ([`FORMAT_VERSION`]).
    pub format_version: u32,
    /// The scene file's text, so a resumed run needs nothing else.
    pub scene_text: String,
    /// Byte length of the CSV time series when the checkpoint was written (rows after it are
    /// dropped on resume).
    pub csv_len: u64,
    /// Index of the next VTK snapshot.
    pub next_vtk: u64,
    /// The run state.
    pub sim: Simulation,
}

/// What [`save`] writes: a [`Checkpoint`] that borrows the state instead of owning a copy (the
/// same bytes; a copy of a 7.4M-bead state would be another ~3 GB at every checkpoint).
#[derive(Serialize)]
pub struct CheckpointRef<'a> {
    /// Layout version ([`FORMAT_VERSION`]).
    pub format_version: u32,
    /// The scene file's text.
    pub scene_text: &'a str,
    /// Byte length of the CSV time series when the checkpoint was written.
    pub csv_len: u64,
    /// Index of the next VTK snapshot.
    pub next_vtk: u64,
    /// The run state.
    pub sim: &'a Simulation,
}

/// Writes `cp` to `path` atomically.
pub fn save(path: &Path, cp: &CheckpointRef) -> Result<()> {
    let tmp = path.with_extension("tmp");
    let written = write_to(&tmp, path, cp).and_then(|()| {
        std::fs::rename(&tmp, path)
            .map_err(|e| DemError::io(format!("renaming to {}", path.display()), e))
    });
    if written.is_err() {
        // a full disk leaves a partial temporary file: remove it; `path` is untouched
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

/// Serialises `cp` into `tmp` (the temporary file of checkpoint `path`).
fn write_to(tmp: &Path, path: &Path, cp: &CheckpointRef) -> Result<()> {
    let f = std::fs::File::create(tmp)
        .map_err(|e| DemError::io(format!("creating {}", tmp.display()), e))?;
    let mut w = std::io::BufWriter::new(f);
    bincode::serialize_into(&mut w, cp).map_err(|e| DemError::Checkpoint {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    use std::io::Write;
    w.flush()
        .map_err(|e| DemError::io(format!("writing {}", tmp.display()), e))
}

/// Reads a checkpoint.
pub fn load(path: &Path) -> Result<Checkpoint> {
    let f = std::fs::File::open(path)
        .map_err(|e| DemError::io(format!("opening {}", path.display()), e))?;
    let mut cp: Checkpoint =
        bincode::deserialize_from(std::io::BufReader::new(f)).map_err(|e| {
            DemError::Checkpoint {
                path: path.display().to_string(),
                message: format!("unreadable ({e}); was it written by this version?"),
            }
        })?;
    if cp.format_version != FORMAT_VERSION {
        return Err(DemError::Checkpoint {
            path: path.display().to_string(),
            message: format!(
                "format version {} (this build reads {FORMAT_VERSION})",
                cp.format_version
            ),
        });
    }
    cp.sim.after_load();
    Ok(cp)
}
