//! Writing a report's outputs so that an error never leaves a file that looks complete: every
//! output is first written under a temporary name in its folder, and only when all of them are
//! written are they renamed over their final names.

use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

/// A set of outputs written to temporary names, renamed into place by [`Staged::commit`];
/// dropped without committing, it removes its temporary files.
#[derive(Default)]
pub struct Staged {
    files: Vec<(PathBuf, PathBuf)>,
    committed: bool,
}

impl Staged {
    /// The temporary path for the final output `path` (same folder and extension, so writers
    /// that infer the format from the extension still work), remembered for [`Staged::commit`].
    pub fn temp_for(&mut self, path: &Path) -> PathBuf {
        let name = path
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        let ext = path
            .extension()
            .map_or_else(String::new, |e| format!(".{}", e.to_string_lossy()));
        let temp = path.with_file_name(format!(".{name}.partial-{}{ext}", std::process::id()));
        self.files.push((temp.clone(), path.to_path_buf()));
        temp
    }

    /// Writes `contents` to the temporary path of `path`.
    pub fn write(&mut self, path: &Path, contents: &str) -> Result<()> {
        let temp = self.temp_for(path);
        std::fs::write(&temp, contents).with_context(|| format!("writing {}", temp.display()))
    }

    /// Renames every temporary file over its final name.
    pub fn commit(mut self) -> Result<()> {
        for (temp, path) in &self.files {
            std::fs::rename(temp, path)
                .with_context(|| format!("renaming {} to {}", temp.display(), path.display()))?;
        }
        self.committed = true;
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.committed {
            for (temp, _) in &self.files {
                let _ = std::fs::remove_file(temp);
            }
        }
    }
}

/// Writes one output through a temporary name and a rename (a [`Staged`] of one file), so a
/// reader never sees it half written.
pub fn write_one(path: &Path, contents: &str) -> Result<()> {
    let mut staged = Staged::default();
    staged.write(path, contents)?;
    staged.commit()
}

/// The default output folder of a report: `<input stem>_<suffix>` beside the input (a file or
/// a run folder).
pub fn beside(input: &Path, suffix: &str) -> PathBuf {
    let stem = input
        .file_stem()
        .map_or_else(|| "record".into(), |s| s.to_string_lossy().into_owned());
    input
        .parent()
        .unwrap_or(Path::new("."))
        .join(format!("{stem}_{suffix}"))
}

/// A number as Rust's shortest round-trip form, NaN as `nan` (the reports' `name: value` lines
/// and CSV cells).
pub fn number(v: f64) -> String {
    if v.is_nan() {
        "nan".to_string()
    } else {
        v.to_string()
    }
}
