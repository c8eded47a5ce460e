//! The processes of a side and the stopped ones among them (SIGSTOP, a debugger): a stopped
//! process never ends by itself and a stopped rank holds up its whole side, so the launcher
//! looks for them in each side and names them (process id and, under mpirun, rank). A side is
//! the process the launcher started (a group leader), its process group and every descendant:
//! mpirun puts each rank in a process group of its own.

use std::time::{Duration, Instant};

/// How long a process of a side must stay stopped before the launcher takes the side as hung,
/// s: long enough that a job-control stop and continue in between scans is not taken for a
/// hang, short against the sides' 5 s liveness window (the whole run must end within it).
pub const STOPPED_LIMIT: Duration = Duration::from_secs(1);

/// Time between two scans of /proc while both sides run (each reads every process's stat).
pub const SCAN_EVERY: Duration = Duration::from_millis(250);

/// A stopped process of a side.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StoppedProcess {
    /// Its process id.
    pub pid: u32,
    /// Its MPI rank (`OMPI_COMM_WORLD_RANK` in its environment), for a rank under mpirun.
    pub rank: Option<u32>,
}

impl StoppedProcess {
    /// "process PID, rank R" or "process PID".
    pub fn describe(&self) -> String {
        match self.rank {
            Some(r) => format!("process {}, rank {r}", self.pid),
            None => format!("process {}", self.pid),
        }
    }
}

/// One process: id, parent, process group, state letter and CPU time (/proc/PID/stat).
#[derive(Clone, Copy, Debug)]
struct Proc {
    pid: u32,
    ppid: u32,
    pgrp: u32,
    state: char,
    /// User and system CPU time so far, in clock ticks.
    cpu_ticks: u64,
}

/// Every process of the machine that /proc shows.
fn processes() -> Vec<Proc> {
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    entries
        .flatten()
        .filter_map(|e| {
            let pid: u32 = e.file_name().to_str()?.parse().ok()?;
            let stat = std::fs::read_to_string(e.path().join("stat")).ok()?;
            // After the command name (in parentheses, may hold spaces): state, ppid, pgrp,
            // ..., utime and stime (the 12th and 13th fields after the state)
            let f: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
            let field = |i: usize| f.get(i).and_then(|v| v.parse::<u64>().ok());
            Some(Proc {
                pid,
                ppid: field(1)? as u32,
                pgrp: field(2)? as u32,
                state: f.first()?.chars().next()?,
                cpu_ticks: field(11).unwrap_or(0) + field(12).unwrap_or(0),
            })
        })
        .collect()
}

/// The processes of the side led by `leader`: its process group and every descendant.
fn side(leader: u32) -> Vec<Proc> {
    let all = processes();
    let mut out: Vec<Proc> = all
        .iter()
        .copied()
        .filter(|p| p.pgrp == leader || p.pid == leader)
        .collect();
    // descendants, breadth first (a rank's parent is mpirun or its daemon)
    let mut k = 0;
    while k < out.len() {
        let parent = out[k].pid;
        for p in all.iter().filter(|p| p.ppid == parent) {
            if !out.iter().any(|q| q.pid == p.pid) {
                out.push(*p);
            }
        }
        k += 1;
    }
    out
}

/// The ids of the side led by `leader` (itself first), for signalling all of them.
pub fn side_pids(leader: u32) -> Vec<u32> {
    let mut pids: Vec<u32> = side(leader).into_iter().map(|p| p.pid).collect();
    pids.sort_by_key(|&p| p != leader);
    pids
}

/// The first stopped process (state T or t) of the side led by `leader`.
pub fn stopped_process(leader: u32) -> Option<StoppedProcess> {
    side(leader)
        .into_iter()
        .find(|p| matches!(p.state, 'T' | 't'))
        .map(|p| StoppedProcess {
            pid: p.pid,
            rank: mpi_rank(p.pid),
        })
}

/// The MPI rank of process `pid` from OpenMPI's `OMPI_COMM_WORLD_RANK` in its environment.
fn mpi_rank(pid: u32) -> Option<u32> {
    let env = std::fs::read(format!("/proc/{pid}/environ")).ok()?;
    env.split(|b| *b == 0).find_map(|v| {
        std::str::from_utf8(v)
            .ok()?
            .strip_prefix("OMPI_COMM_WORLD_RANK=")?
            .parse()
            .ok()
    })
}

/// Tracks how long a side has had a stopped process, across scans.
#[derive(Default)]
pub struct HangWatch {
    /// The stopped process of the last scan and since when it has been seen stopped.
    seen: Option<(StoppedProcess, Instant)>,
}

impl HangWatch {
    /// Scans the side led by `leader`; returns its stopped process once it has been stopped
    /// for [`STOPPED_LIMIT`] (the same process at every scan since).
    pub fn scan(&mut self, leader: u32) -> Option<StoppedProcess> {
        let now = stopped_process(leader);
        self.seen = match (now, self.seen) {
            (Some(p), Some((q, since))) if p == q => Some((q, since)),
            (Some(p), _) => Some((p, Instant::now())),
            (None, _) => None,
        };
        self.seen
            .filter(|(_, since)| since.elapsed() >= STOPPED_LIMIT)
            .map(|(p, _)| p)
    }
}

/// What one process of a side is doing (for the report of a stalled pair).
#[derive(Debug, Clone)]
pub struct ProcessState {
    /// Its process id.
    pub pid: u32,
    /// Its MPI rank, for a rank under mpirun.
    pub rank: Option<u32>,
    /// Its command name (/proc/PID/comm).
    pub name: String,
    /// Its state letter (R running, S sleeping, D in uninterruptible wait, T stopped, ...).
    pub state: char,
    /// User and system CPU time so far, in clock ticks.
    pub cpu_ticks: u64,
    /// The kernel function it sleeps in (/proc/PID/wchan; "0" or empty while running).
    pub wchan: String,
}

/// The processes of the side led by `leader` and what each is doing now.
pub fn side_states(leader: u32) -> Vec<ProcessState> {
    side(leader)
        .into_iter()
        .map(|p| {
            let read = |what: &str| {
                std::fs::read_to_string(format!("/proc/{}/{what}", p.pid))
                    .unwrap_or_default()
                    .trim()
                    .to_string()
            };
            ProcessState {
                pid: p.pid,
                rank: mpi_rank(p.pid),
                name: read("comm"),
                state: p.state,
                cpu_ticks: p.cpu_ticks,
                wchan: read("wchan"),
            }
        })
        .collect()
}
