//! Checkpoint sets of a run on R ranks, without MPI: one file per rank ([`SetFiles`]:
//! `DIR/rank_K.bin` for the DEM-only program, `DIR/step_K.rank_R.bin` for step K of a coupled
//! run) holding that rank's whole part of the run ([`RankState`]), and a marker (`DIR/checkpoint.txt`,
//! or `DIR/step_K.txt`, `ranks R` first) that completes the set. The ranks write and read
//! their own parts with `dem_mpi::checkpoint`; [`read_whole`] joins every part into the whole
//! run, for a resume on another rank count or in one process.

use crate::history::HistoryMap;
use anyhow::{bail, Context, Result};
use dem::Simulation;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::path::{Path, PathBuf};

/// Layout version of the rank files; another is refused. 3: a coupled run's particles carry
/// no external-force array (the pressure force is folded into the linear drag); 4: nor a
/// beta_p array (the deposition spreads the drag coefficient V_p beta_p); 5: frozen regions;
/// 6: a grid of ranks (the boxes and one exchange plan per cut axis).
pub const FORMAT_VERSION: u32 = 6;

/// One rank's part of a checkpoint. It borrows the rank's simulation and ghost mask when
/// written (no copy of the state at each checkpoint) and owns them when read.
#[derive(Serialize, Deserialize)]
pub struct RankState<'a> {
    /// [`FORMAT_VERSION`].
    pub format_version: u32,
    /// Ranks of the run that wrote it.
    pub ranks: usize,
    /// This rank.
    pub rank: usize,
    /// The scene text the run was started from.
    pub scene_text: String,
    /// The local simulation (owned particles and ghosts).
    pub sim: Cow<'a, Simulation>,
    /// Its ghost mask (not part of a `dem` checkpoint).
    pub ghost: Cow<'a, [bool]>,
    /// The boxes of the ranks.
    pub decomp: crate::decomp::Decomp,
    /// Per cut axis, the local indices of the particles sent as ghosts below / above.
    pub send_idx: Vec<[Vec<usize>; 2]>,
    /// Per cut axis, the local indices of the ghosts received from below / above.
    pub recv_idx: Vec<[Vec<usize>; 2]>,
    /// The run's common particle mass, kg, when all are equal.
    pub uniform_mass: Option<f64>,
    /// Width of the ghost layers, m.
    pub ghost_width: f64,
    /// Whether the cuts are rebalanced at rebuilds.
    pub rebalance: bool,
}

/// The files of one checkpoint set: `DIR/{prefix}rank_R.bin` per rank and the marker
/// `DIR/{marker}`.
#[derive(Clone, Debug)]
pub struct SetFiles {
    /// The folder.
    pub dir: PathBuf,
    /// What the rank files' names start with.
    prefix: String,
    /// The marker's file name.
    marker: String,
}

impl SetFiles {
    /// The DEM-only program's set in `dir`: `rank_R.bin` and `checkpoint.txt` (each new set
    /// replaces the last).
    pub fn program(dir: &Path) -> Self {
        SetFiles {
            dir: dir.to_path_buf(),
            prefix: String::new(),
            marker: "checkpoint.txt".into(),
        }
    }

    /// The set of a coupled run after fluid step `k` in `dir`: `step_K.rank_R.bin` and
    /// `step_K.txt` (K as [`coupling::checkpoints::step_stem`] writes it).
    pub fn coupled_step(dir: &Path, k: u64) -> Self {
        let stem = coupling::checkpoints::step_stem(k);
        SetFiles {
            dir: dir.to_path_buf(),
            prefix: format!("{stem}."),
            marker: format!("{stem}.txt"),
        }
    }

    /// The set whose marker is the file `marker` (`DIR/step_K.txt` or `DIR/checkpoint.txt`).
    pub fn of_marker(marker: &Path) -> Self {
        let dir = marker.parent().unwrap_or(Path::new(".")).to_path_buf();
        let name = marker
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().to_string());
        let prefix = match name.strip_suffix("txt") {
            Some(stem) if name != "checkpoint.txt" => stem.to_string(),
            _ => String::new(),
        };
        SetFiles {
            dir,
            prefix,
            marker: name,
        }
    }

    /// The file of rank `rank`.
    pub fn rank_file(&self, rank: usize) -> PathBuf {
        self.dir.join(format!("{}rank_{rank}.bin", self.prefix))
    }

    /// The file that completes the set.
    pub fn marker(&self) -> PathBuf {
        self.dir.join(&self.marker)
    }
}

/// One more than the highest rank R of any `step_K.rank_R.bin` in `dir` (0 if none).
pub fn rank_files_in(dir: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    entries
        .flatten()
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            let rank = name.strip_suffix(".bin")?.rsplit_once(".rank_")?.1;
            rank.parse::<usize>().ok().map(|r| r + 1)
        })
        .max()
        .unwrap_or(0)
}

/// The rank count R of a set's marker text (its `ranks R` line); `None` for the metadata of a
/// one process's checkpoint, which has none.
pub fn marker_ranks(text: &str) -> Option<usize> {
    text.lines()
        .find_map(|l| l.strip_prefix("ranks "))
        .and_then(|v| v.trim().parse().ok())
}

/// Prunes the step checkpoints in `dir` after writing step `newest` by the policy every side
/// follows ([`coupling::checkpoints::prune`], every `every` steps), the steps counted by
/// their `.txt`: with a step's metadata go its one-process state (`step_K.bin`) and the
/// files of its ranks (`step_K.rank_R.bin`) of every count the run was on, at least `ranks`
/// (a run moved between counts, or between one process and ranks, leaves the older steps'
/// files of the other count).
///
/// # Errors
/// When `dir` cannot be read.
pub fn prune_steps(dir: &Path, every: u64, newest: u64, ranks: usize) -> std::io::Result<()> {
    let ranks = rank_files_in(dir).max(ranks);
    let mut exts = vec!["txt".to_string(), "bin".to_string()];
    exts.extend((0..ranks).map(rank_ext));
    let exts: Vec<&str> = exts.iter().map(String::as_str).collect();
    coupling::checkpoints::prune(dir, every, newest, &exts)
}

/// The extension of rank `rank`'s file of a coupled step set (`step_K.<ext>`), for the
/// pruning policy of [`coupling::checkpoints::prune`].
pub fn rank_ext(rank: usize) -> String {
    format!("rank_{rank}.bin")
}

/// Every part of the set `files`, written by `ranks` ranks, joined into the whole run:
/// every owned particle in rank order with its stored force and fluid forces (no lists:
/// build them), the settings, step, time, stats and guard of rank 0's part (the stats and the
/// guard are the run's, reduced over its ranks), and the pair and wall histories of every
/// part; `scene_ok` judges the scene text each part records. No MPI: a process without ranks
/// reads a set this way too.
///
/// # Errors
/// A part missing, unreadable, of another layout or of another set, or of a scene `scene_ok`
/// refuses.
pub fn read_whole(
    files: &SetFiles,
    ranks: usize,
    scene_ok: impl Fn(&Path, &str) -> Result<()>,
) -> Result<(Simulation, HistoryMap)> {
    let mut whole: Option<Simulation> = None;
    let mut map = HistoryMap::default();
    for r in 0..ranks {
        let state = read_rank(files, r, ranks)?;
        scene_ok(&files.rank_file(r), &state.scene_text)?;
        let part = state.sim.into_owned();
        let ghost = state.ghost.into_owned();
        let got = crate::history::collect(&part.particles, &part.neighbours, &ghost);
        map.pairs.extend(got.pairs);
        map.walls.extend(got.walls);
        let owned = (0..part.particles.len()).filter(|&i| !ghost[i]);
        match whole.as_mut() {
            Some(sim) => {
                for i in owned {
                    crate::wire::Record::of(&part.particles, i).push_to(&mut sim.particles);
                }
            }
            None => {
                // rank 0's part gives the settings, clock, stats and guard
                let particles = crate::wire::select(&part.particles, owned);
                let mut sim = part;
                sim.particles = particles;
                sim.ghost = Vec::new();
                sim.neighbours = dem::neighbour::NeighbourList::new(sim.neighbours.skin);
                whole = Some(sim);
            }
        }
    }
    let sim = whole.context("a set of no ranks")?;
    Ok((sim, map))
}

/// The part of rank `rank` of the set `files` written by `ranks` ranks, checked (layout
/// version, rank and count).
///
/// # Errors
/// An unreadable file, another layout, a part of another rank or count; each names the file.
pub fn read_rank(files: &SetFiles, rank: usize, ranks: usize) -> Result<RankState<'static>> {
    let file = files.rank_file(rank);
    let f = std::fs::File::open(&file).with_context(|| format!("reading {}", file.display()))?;
    // read as it is decoded: the file's bytes are not held beside the state
    let mut state: RankState<'static> = bincode::deserialize_from(std::io::BufReader::new(f))
        .with_context(|| format!("{} is not a dem_mpi rank checkpoint", file.display()))?;
    state.sim.to_mut().after_load();
    if state.format_version != FORMAT_VERSION {
        bail!(
            "{}: format version {} (this build reads {FORMAT_VERSION})",
            file.display(),
            state.format_version
        );
    }
    if state.rank != rank || state.ranks != ranks {
        bail!(
            "{} belongs to rank {} of {}, not to rank {rank} of {ranks}",
            file.display(),
            state.rank,
            state.ranks,
        );
    }
    Ok(state)
}

/// The DEM-only program's judgement of a set's scene text: exactly `scene_text`.
///
/// # Errors
/// Another text, naming the file.
pub fn same_scene(scene_text: &str) -> impl Fn(&Path, &str) -> Result<()> + '_ {
    move |file, theirs| {
        if theirs != scene_text {
            bail!(
                "{} was written with another text of the scene: a run resumes only with the scene it started with",
                file.display()
            );
        }
        Ok(())
    }
}
