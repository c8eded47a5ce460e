//! Checkpoints of a run on R ranks: one file per rank ([`SetFiles`]: `DIR/rank_K.bin` for the
//! DEM-only program, `DIR/step_K.rank_R.bin` for step K of a coupled run) holding that rank's
//! whole part of the run (its `dem` simulation with owned particles, ghosts, lists,
//! tangential histories and fluid forces; the ghost mask; the boxes; the ghost exchange plan; the scene text), and a marker
//! (`DIR/checkpoint.txt`, or `DIR/step_K.txt`), written by rank 0 after every rank has written
//! its file, which makes the set complete (`ranks R` and what the caller records: the DEM step
//! and time, or the fluid step and time of a coupled run). A resumed run on the same R ranks
//! continues bitwise as the uninterrupted one would: every rank takes back exactly its state,
//! and the next step starts from the same lists, ghosts and cuts.
//!
//! A set written by R ranks resumes on any number of ranks ([`load`]): on R, bitwise; on
//! another count, every rank reads the whole set and the run is cut anew
//! ([`crate::rank::RankSim::redistributed`]): the same particles, velocities, stored forces
//! and tangential histories, on new boxes, so it continues as the uninterrupted run up to the
//! reassociation of force sums that any change of decomposition brings (docs/mpi.md).

use crate::comm::Comm;
use anyhow::{bail, Context, Result};
use dem::Simulation;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::io::Write;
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

/// The extension of rank `rank`'s file of a coupled step set (`step_K.<ext>`), for the
/// pruning policy of [`coupling::checkpoints::prune`].
pub fn rank_ext(rank: usize) -> String {
    format!("rank_{rank}.bin")
}

/// Writes this rank's part as `files` and, once every rank has written its own, the marker
/// (rank 0): `ranks R` and then `record` (lines the caller keeps with the set). The previous
/// set under the same names stays readable until the marker is replaced: the rank files are
/// written under temporary names and renamed only after every rank has written.
///
/// # Errors
/// I/O errors (naming the file) on any rank; every rank then fails together.
pub fn save(comm: &Comm, files: &SetFiles, state: &RankState, record: &str) -> Result<()> {
    let dir = &files.dir;
    let written = (|| -> Result<PathBuf> {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let tmp = files.rank_file(state.rank).with_extension("tmp");
        // streamed to the file: a rank's state is not assembled in memory first (at 3.7M
        // beads a rank's bytes are ~0.5 GB)
        let f =
            std::fs::File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
        let mut w = std::io::BufWriter::new(f);
        bincode::serialize_into(&mut w, state)
            .with_context(|| format!("writing {}", tmp.display()))?;
        w.flush()
            .with_context(|| format!("writing {}", tmp.display()))?;
        Ok(tmp)
    })();
    let failed = comm.max(if written.is_err() { 1.0 } else { 0.0 });
    let tmp = match written {
        Err(e) => return Err(e),
        Ok(_) if failed > 0.0 => bail!(
            "rank {}: another rank could not write its checkpoint file",
            comm.rank
        ),
        Ok(t) => t,
    };
    // every rank has its new file: drop the old marker, rename, then mark the new set
    if comm.rank == 0 {
        let _ = std::fs::remove_file(files.marker());
    }
    comm.barrier();
    let file = files.rank_file(state.rank);
    std::fs::rename(&tmp, &file).with_context(|| format!("renaming to {}", file.display()))?;
    comm.barrier();
    if comm.rank == 0 {
        let m = files.marker();
        let text = format!("ranks {}\n{record}", state.ranks);
        std::fs::write(&m, text).with_context(|| format!("writing {}", m.display()))?;
    }
    comm.barrier();
    Ok(())
}

/// The caller's record of a run on R ranks as `save` writes it: the DEM step and time.
pub fn dem_record(sim: &dem::Simulation) -> String {
    format!("step {}\nt {:e}\n", sim.step, sim.time)
}

/// Reads this rank's part of the checkpoint set `files`, written by as many ranks as this run
/// has; `scene_ok` judges the scene text the set records (an error says why it is refused).
///
/// # Errors
/// An incomplete set (no marker), a scene `scene_ok` refuses, an unreadable file; each names
/// the file and what to change.
pub fn load(
    comm: &Comm,
    files: &SetFiles,
    scene_ok: impl Fn(&Path, &str) -> Result<()>,
) -> Result<Loaded> {
    let dir = &files.dir;
    let m = files.marker();
    let text = std::fs::read_to_string(&m).with_context(|| {
        format!(
            "{} not found: {} holds no complete checkpoint set",
            m.display(),
            dir.display()
        )
    })?;
    let ranks: usize = text
        .lines()
        .find_map(|l| l.strip_prefix("ranks "))
        .and_then(|v| v.trim().parse().ok())
        .with_context(|| format!("{}: no `ranks` line", m.display()))?;
    if ranks != comm.size {
        return gather(files, ranks, scene_ok);
    }
    let state = read_rank(files, comm.rank, comm.size)?;
    scene_ok(&files.rank_file(comm.rank), &state.scene_text)?;
    Ok(Loaded::Own(state))
}

/// What a rank takes from a set ([`load`]).
pub enum Loaded {
    /// Its own part of a set written by as many ranks.
    Own(RankState<'static>),
    /// The whole run, from a set written by `written_by` ranks (another count): every owned
    /// particle in rank order with its stored force and fluid forces (no lists: rebuild them),
    /// the settings, step, time, stats and guard of rank 0's part (the stats and the guard are
    /// the run's, reduced over its ranks), and the pair and wall histories of every part.
    Gathered {
        /// The run's state (lists not built).
        sim: Simulation,
        /// Its histories.
        map: crate::history::HistoryMap,
        /// The rank count that wrote the set.
        written_by: usize,
    },
}

/// Every part of a set written by `ranks` ranks, joined ([`Loaded::Gathered`]).
fn gather(
    files: &SetFiles,
    ranks: usize,
    scene_ok: impl Fn(&Path, &str) -> Result<()>,
) -> Result<Loaded> {
    let mut whole: Option<Simulation> = None;
    let mut map = crate::history::HistoryMap::default();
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
                let particles = crate::rank::select(&part.particles, owned);
                let mut sim = part;
                sim.particles = particles;
                sim.ghost = Vec::new();
                sim.neighbours = dem::neighbour::NeighbourList::new(sim.neighbours.skin);
                whole = Some(sim);
            }
        }
    }
    let sim = whole.context("a set of no ranks")?;
    Ok(Loaded::Gathered {
        sim,
        map,
        written_by: ranks,
    })
}

/// The part of rank `rank` of a set written by `ranks` ranks, checked.
fn read_rank(files: &SetFiles, rank: usize, ranks: usize) -> Result<RankState<'static>> {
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
