//! A chunk of a long run (`jetbed couple --wall-hours H`): once H wall hours have passed, the
//! launcher waits for the next fluid step K that both sides hold a checkpoint of, and for the
//! fluid side to have sent step K + 1 (so its checkpoint of K is completely written: it writes
//! it before the next step's message), then stops the pair as an interruption does. The run
//! resumes from K with the same command, so a chunk loses only the part of a step in flight.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use super::resume;
use super::FluidSide;

/// How often the run folder is searched for a new common checkpoint once the limit is past
/// (a listing of two folders, cheap at 40 a second): often enough that a run cannot pass
/// many checkpoints, or end, between a checkpoint and the stop. At 250 ms the small column
/// of the resume tests (5 ms a fluid step on a quiet machine, a checkpoint every 10 steps)
/// ran from its checkpoint of step 60 to its end at 80 before the stop (2026-12-25).
const PROBE_EVERY: Duration = Duration::from_millis(25);

/// The wall limit of one invocation and what it has seen of the run's checkpoints.
pub struct WallLimit {
    /// Wall time after which the chunk ends.
    after: Duration,
    started: Instant,
    run_dir: PathBuf,
    fluid: FluidSide,
    /// The latest common checkpoint when the limit passed (None: none yet).
    at_limit: Option<Option<u64>>,
    /// A newer common checkpoint found since, whose step the fluid side has moved past.
    newer: Option<u64>,
    last_probe: Option<Instant>,
}

impl WallLimit {
    /// A limit of `hours` wall hours from now for the run in `run_dir`.
    pub fn new(hours: f64, run_dir: PathBuf, fluid: FluidSide) -> WallLimit {
        WallLimit {
            after: Duration::from_secs_f64(hours * 3600.0),
            started: Instant::now(),
            run_dir,
            fluid,
            at_limit: None,
            newer: None,
            last_probe: None,
        }
    }

    /// Whether the wall limit has passed (the launcher then watches the run more often).
    pub fn past(&self) -> bool {
        self.started.elapsed() >= self.after
    }

    /// The step K the chunk ends at, once it is reached: the limit has passed, both sides hold
    /// a checkpoint of K newer than the one they held at the limit, and the DEM side's record
    /// shows fluid step K + 1 under way (`last_step`: the last row's step index of
    /// dem/coupling.csv, whose row k is the answer to the fluid side's step k, 0-based).
    pub fn reached(&mut self, last_step: Option<u64>) -> Option<u64> {
        if self.started.elapsed() < self.after {
            return None;
        }
        if let Some(k) = self.newer {
            return last_step.is_some_and(|s| s >= k).then_some(k);
        }
        if self.last_probe.is_some_and(|t| t.elapsed() < PROBE_EVERY) {
            return None;
        }
        self.last_probe = Some(Instant::now());
        let common = resume::find(&self.run_dir, self.fluid).ok().map(|p| p.step);
        match self.at_limit {
            None => self.at_limit = Some(common),
            Some(before) if common > before => self.newer = common,
            Some(_) => {}
        }
        None
    }
}
