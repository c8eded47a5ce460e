//! Where an interrupted coupled run resumes: the latest fluid step K > 0 that both sides hold a
//! checkpoint of, and the pruning of what the interrupted attempt wrote after K.
//!
//! The DEM side's checkpoint of step K is `dem/checkpoints/step_K.bin` with its `.txt` (written
//! last; it holds `fluid_step K` and `t T`); on R DEM ranks, one `step_K.rank_R.bin` per rank
//! with the `.txt` (also `ranks R`) written after all of them. The native fluid side's is
//! `fluid/checkpoint/step_K.bin`; OpenFOAM's is a time folder whose `uniform/couplingStep`
//! says `step K;` (in every `processor*/` of a decomposed case).

use anyhow::{bail, Result};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::FluidSide;
use coupling::checkpoints::{step_of, step_of_any};

/// A resume point both sides have.
#[derive(Debug, Clone, PartialEq)]
pub struct ResumePoint {
    /// The fluid step K.
    pub step: u64,
    /// Simulated time of step K, s.
    pub time: f64,
    /// What the fluid side resumes from: the native checkpoint file, or the OpenFOAM time
    /// folder's name.
    pub fluid_ref: String,
}

/// DEM checkpoints: fluid step -> simulated time.
fn dem_steps(run: &Path) -> BTreeMap<u64, f64> {
    let mut out = BTreeMap::new();
    let Ok(dir) = std::fs::read_dir(run.join("dem/checkpoints")) else {
        return out;
    };
    for e in dir.flatten() {
        let p = e.path();
        let name = e.file_name().to_string_lossy().to_string();
        if step_of(&name, "txt").is_none() {
            continue;
        }
        let text = std::fs::read_to_string(&p).unwrap_or_default();
        if !dem_files_present(&p, &text) {
            continue;
        }
        let value = |key: &str| {
            text.lines()
                .find_map(|l| l.strip_prefix(key)?.strip_prefix(' ').map(str::trim))
                .map(str::to_string)
        };
        let k = value("fluid_step").and_then(|v| v.parse::<u64>().ok());
        let t = value("t").and_then(|v| v.parse::<f64>().ok());
        if let (Some(k), Some(t)) = (k, t) {
            out.insert(k, t);
        }
    }
    out
}

/// Whether the state files of the DEM step checkpoint with metadata `meta` (`step_K.txt`,
/// holding `text`) are there: `step_K.bin`, or with a line `ranks R` one `step_K.rank_r.bin`
/// for every rank r < R.
fn dem_files_present(meta: &Path, text: &str) -> bool {
    match rank_set::set::marker_ranks(text) {
        None => meta.with_extension("bin").is_file(),
        Some(r) => (0..r).all(|i| meta.with_extension(rank_set::set::rank_ext(i)).is_file()),
    }
}

/// Native fluid checkpoints: step -> file.
fn native_steps(run: &Path) -> BTreeMap<u64, PathBuf> {
    let mut out = BTreeMap::new();
    if let Ok(dir) = std::fs::read_dir(run.join("fluid/checkpoint")) {
        for e in dir.flatten() {
            if let Some(k) = step_of(&e.file_name().to_string_lossy(), "bin") {
                out.insert(k, e.path());
            }
        }
    }
    out
}

/// Whether a folder name is an OpenFOAM time.
fn is_time(name: &str) -> bool {
    name.parse::<f64>().is_ok_and(f64::is_finite)
}

/// The case roots holding time folders: `processor*/` of a decomposed case, else the case.
fn foam_roots(run: &Path) -> Vec<PathBuf> {
    let case = run.join("fluid");
    let mut procs: Vec<PathBuf> = std::fs::read_dir(&case)
        .map(|d| {
            d.flatten()
                .map(|e| e.path())
                .filter(|p| {
                    p.is_dir()
                        && p.file_name().is_some_and(|n| {
                            let n = n.to_string_lossy();
                            n.strip_prefix("processor").is_some_and(|i| {
                                !i.is_empty() && i.bytes().all(|b| b.is_ascii_digit())
                            })
                        })
                })
                .collect()
        })
        .unwrap_or_default();
    procs.sort();
    if procs.is_empty() {
        vec![case]
    } else {
        procs
    }
}

/// step -> time folder name in one case root.
fn foam_steps_in(root: &Path) -> BTreeMap<u64, String> {
    let mut out = BTreeMap::new();
    let Ok(dir) = std::fs::read_dir(root) else {
        return out;
    };
    for e in dir.flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        let f = e.path().join("uniform/couplingStep");
        if !is_time(&name) || !f.is_file() {
            continue;
        }
        let text = std::fs::read_to_string(&f).unwrap_or_default();
        let step = text.lines().find_map(|l| {
            let v = l.trim().strip_prefix("step")?.trim().strip_suffix(';')?;
            v.trim().parse::<u64>().ok()
        });
        if let Some(k) = step {
            out.insert(k, name);
        }
    }
    out
}

/// OpenFOAM checkpoints every case root has, at the same time: step -> time folder name.
fn foam_steps(run: &Path) -> BTreeMap<u64, String> {
    let per_root: Vec<_> = foam_roots(run).iter().map(|r| foam_steps_in(r)).collect();
    let first = &per_root[0];
    first
        .iter()
        .filter(|(k, t)| per_root[1..].iter().all(|s| s.get(k) == Some(t)))
        .map(|(k, t)| (*k, t.clone()))
        .collect()
}

/// The fluid side's checkpoints: step -> what it resumes from.
fn fluid_steps(run: &Path, fluid: FluidSide) -> BTreeMap<u64, String> {
    match fluid {
        FluidSide::Native => native_steps(run)
            .into_iter()
            .map(|(k, p)| (k, p.display().to_string()))
            .collect(),
        FluidSide::Openfoam => foam_steps(run),
    }
}

/// The latest fluid step K > 0 both sides of run folder `run` have a checkpoint of.
///
/// # Errors
/// When there is none, naming the steps each side has.
pub fn find(run: &Path, fluid: FluidSide) -> Result<ResumePoint> {
    let dem = dem_steps(run);
    let fl = fluid_steps(run, fluid);
    let common = dem.keys().filter(|k| **k > 0 && fl.contains_key(k)).max();
    let Some(&k) = common else {
        let list = |v: Vec<u64>| {
            if v.is_empty() {
                "none".to_string()
            } else {
                format!("{v:?}")
            }
        };
        bail!(
            "no common checkpoint: DEM side has fluid steps {}, {} fluid side has {}",
            list(dem.keys().copied().collect()),
            fluid,
            list(fl.keys().copied().collect())
        );
    };
    Ok(ResumePoint {
        step: k,
        time: dem[&k],
        fluid_ref: fl[&k].clone(),
    })
}

/// Removes what the interrupted attempt wrote after step `k`, so that the resumed run's
/// checkpoints and time folders are the only ones past K: DEM checkpoints > K, native
/// checkpoints > K, OpenFOAM time folders later than step K's (serial and `processor*/`) and
/// monitor folders `postProcessing/*/TIME` started later.
///
/// # Errors
/// When OpenFOAM has no time folder of step K, or a removal fails.
pub fn prune(run: &Path, fluid: FluidSide, k: u64) -> Result<()> {
    if let Ok(dir) = std::fs::read_dir(run.join("dem/checkpoints")) {
        for e in dir.flatten() {
            let name = e.file_name().to_string_lossy().to_string();
            if step_of_any(&name).is_some_and(|s| s > k) {
                std::fs::remove_file(e.path())?;
            }
        }
    }
    match fluid {
        FluidSide::Native => {
            for (_, p) in native_steps(run).range(k + 1..) {
                std::fs::remove_file(p)?;
            }
        }
        FluidSide::Openfoam => {
            let steps = foam_steps(run);
            let Some(t_k) = steps.get(&k).and_then(|t| t.parse::<f64>().ok()) else {
                bail!("no OpenFOAM time folder of step {k} to resume from");
            };
            let mut parents = foam_roots(run);
            if let Ok(pp) = std::fs::read_dir(run.join("fluid/postProcessing")) {
                parents.extend(pp.flatten().map(|e| e.path()));
            }
            for parent in parents {
                let Ok(dir) = std::fs::read_dir(&parent) else {
                    continue;
                };
                for e in dir.flatten() {
                    let name = e.file_name().to_string_lossy().to_string();
                    let later = name.parse::<f64>().is_ok_and(|t| t.is_finite() && t > t_k);
                    if later && e.path().is_dir() {
                        std::fs::remove_dir_all(e.path())?;
                    }
                }
            }
        }
    }
    Ok(())
}
