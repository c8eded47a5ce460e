//! The step checkpoints of the coupled DEM side on R ranks: after fluid step K (every
//! `checkpoint_every` steps and at the end, the steps the one-process DEM side and the fluid
//! side write theirs at) every rank writes `OUT/checkpoints/step_K.rank_R.bin` and rank 0 then
//! the marker `step_K.txt` (`ranks R`, `fluid_step K`, `t T`: the metadata the one-process
//! side writes beside its `step_K.bin`, so the launcher finds step K in either), and prunes
//! older sets by the policy every side follows ([`coupling::checkpoints::prune`]). A resumed
//! run on the same R ranks takes back each rank's state exactly ([`crate::checkpoint`]) and
//! continues at fluid step K bitwise as the uninterrupted run; on another rank count the run
//! is cut anew from the whole set ([`RankSim::redistributed`]) and continues up to the
//! reassociation of its force sums.

use crate::checkpoint::{self, SetFiles};
use crate::comm::Comm;
use crate::rank::{Options, RankSim};
use anyhow::{bail, Context, Result};
use coupled_dem::checkpoint::check_checkpoint_scene;
use coupled_dem::{read_resume_point, ResumePoint};
use std::path::{Path, PathBuf};

/// Where and how the ranks write their step checkpoints.
pub struct StepCheckpoints<'a> {
    /// `OUT/checkpoints`.
    dir: PathBuf,
    /// The scene text the sets record (bases merged in).
    scene_text: &'a str,
    /// Fluid steps between step checkpoints.
    every: u64,
}

impl<'a> StepCheckpoints<'a> {
    /// The step checkpoints of the DEM side writing into `out`, of the scene `scene_text`,
    /// every `every` fluid steps.
    pub fn new(out: &Path, scene_text: &'a str, every: u64) -> Self {
        StepCheckpoints {
            dir: out.join("checkpoints"),
            scene_text,
            every,
        }
    }

    /// Whether the state after `fluid_steps` completed fluid steps is a cadence checkpoint.
    pub fn due(&self, fluid_steps: u64) -> bool {
        self.every > 0 && fluid_steps.is_multiple_of(self.every)
    }

    /// Writes the set of every rank after fluid step `k` (fluid time `t` s at its end, the
    /// time the resumed run restarts from), then (rank 0) prunes the older sets. Collective.
    ///
    /// # Errors
    /// A file not written on any rank (every rank fails; the earlier sets are unchanged).
    pub fn save(&self, rs: &RankSim, k: u64, t: f64) -> Result<()> {
        let files = SetFiles::coupled_step(&self.dir, k);
        let record = format!("fluid_step {k}\nt {t:?}\n");
        checkpoint::save(rs.comm(), &files, &rs.to_state(self.scene_text), &record).with_context(
            || {
                format!(
                    "the DEM checkpoint of fluid step {k} was not written (disk full?); the earlier checkpoints in {} are unchanged",
                    self.dir.display()
                )
            },
        )?;
        if rs.rank() == 0 {
            // the rank files of every count the run was on (a resume on another count
            // leaves the older sets' files of its ranks), and the step files of one process
            // (`step_K.bin`) where the run moved from one onto ranks
            checkpoint::prune_steps(&self.dir, self.every, k, rs.comm().size)?;
        }
        Ok(())
    }
}

/// The rank of a resumed coupled run: its part of the set whose marker is `marker`
/// (`OUT/checkpoints/step_K.txt`) of the scene `scene_text` (as the one-process side checks:
/// the same text, or that text ending later; `scene` is it built, read from `scene_path`)
/// holding `inserted` particles, written by as many ranks as this run has or by another
/// count (then cut anew with `opts`), or by one process (`marker` then the metadata of its
/// `step_K.bin`; cut with `opts` as well); and the fluid step K and time it resumes at.
/// Collective.
///
/// # Errors
/// No complete set, another scene, another particle count.
pub fn resume(
    marker: &Path,
    comm: Comm,
    (scene_text, scene, scene_path): (&str, &dem::Scene, &Path),
    inserted: usize,
    opts: &Options,
) -> Result<(RankSim, ResumePoint)> {
    if marker.extension().and_then(|e| e.to_str()) != Some("txt") {
        bail!(
            "--resume {}: allowed: the marker step_K.txt of a step checkpoint set written by the ranks, or the metadata step_K.txt of a one-process step checkpoint (OUT/checkpoints/step_K.txt)",
            marker.display()
        );
    }
    let rp = read_resume_point(marker)?;
    if let Some(bin) = one_process_checkpoint(marker) {
        let rs = from_one_process(&bin, comm, (scene_text, scene, scene_path), opts)?;
        return checked(rs, rp, marker, scene_path, inserted);
    }
    let files = SetFiles::of_marker(marker);
    let loaded = checkpoint::load(&comm, &files, |file, theirs| {
        check_checkpoint_scene(file, theirs, scene_text, scene, scene_path)
    })?;
    let rs = match loaded {
        checkpoint::Loaded::Own(state) => RankSim::from_state(state, comm),
        checkpoint::Loaded::Gathered {
            sim,
            map,
            written_by,
        } => {
            if comm.rank == 0 {
                eprintln!(
                    "DEM side: the set {} was written by {written_by} ranks; cutting it anew for {} ranks",
                    marker.display(),
                    comm.size
                );
            }
            RankSim::redistributed(sim, &map, comm, opts)?
        }
    };
    checked(rs, rp, marker, scene_path, inserted)
}

/// The one-process step checkpoint `step_K.bin` beside `marker` when `marker` is its metadata
/// (`fluid_step K`, `t T`, no `ranks` line), not the marker of a set written by ranks.
fn one_process_checkpoint(marker: &Path) -> Option<PathBuf> {
    let text = std::fs::read_to_string(marker).ok()?;
    let bin = marker.with_extension("bin");
    (!text.lines().any(|l| l.starts_with("ranks ")) && bin.is_file()).then_some(bin)
}

/// The rank of a run that one process (`jetbed run --couple`) wrote at `bin`, moved onto
/// this run's ranks: every rank reads the whole state, takes its histories by particle id and
/// its slab cut anew with `opts` ([`RankSim::redistributed`]; the stored forces drive the next
/// first half kick, as in the process that wrote it). Collective.
fn from_one_process(
    bin: &Path,
    comm: Comm,
    (scene_text, scene, scene_path): (&str, &dem::Scene, &Path),
    opts: &Options,
) -> Result<RankSim> {
    let cp = dem::checkpoint::load(bin)?;
    check_checkpoint_scene(bin, &cp.scene_text, scene_text, scene, scene_path)?;
    let map = crate::history::collect(&cp.sim.particles, &cp.sim.neighbours, &[]);
    if comm.rank == 0 {
        eprintln!(
            "DEM side: {} was written by one process; cutting it for {} ranks",
            bin.display(),
            comm.size
        );
    }
    RankSim::redistributed(cp.sim, &map, comm, opts)
}

/// `rs` with the checks every resumed rank makes: the scene's particle count over all ranks,
/// fluid forces carried.
fn checked(
    rs: RankSim,
    rp: ResumePoint,
    marker: &Path,
    scene_path: &Path,
    inserted: usize,
) -> Result<(RankSim, ResumePoint)> {
    let files = SetFiles::of_marker(marker);
    let owned = rs.owned() as u64;
    let total = rs.comm().sum_u64(&[owned])[0];
    if total != inserted as u64 {
        bail!(
            "checkpoint {} holds {total} particles, scene {} inserts {inserted}",
            marker.display(),
            scene_path.display()
        );
    }
    if rs.sim.particles.drag.is_none() {
        bail!(
            "{}: rank {}'s particles carry no fluid forces: not a set of a coupled run",
            files.rank_file(rs.rank()).display(),
            rs.rank()
        );
    }
    Ok((rs, rp))
}

#[cfg(test)]
mod tests {
    use crate::checkpoint::rank_files_in;

    #[test]
    fn the_rank_files_of_an_earlier_count_are_found() {
        let dir = std::env::temp_dir().join(format!("rank_files_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        assert_eq!(rank_files_in(&dir), 0);
        for f in [
            "step_000000010.txt",
            "step_000000010.rank_0.bin",
            "step_000000010.rank_2.bin",
            "step_000000020.rank_1.bin",
            "checkpoint.bin",
        ] {
            std::fs::write(dir.join(f), b"").unwrap();
        }
        assert_eq!(rank_files_in(&dir), 3);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
