//! Watching the two sides of a coupled run: one progress display for the pair (fluid steps,
//! simulated time, ETA), the first side to stop, the other stopped after a grace period, and
//! SIGINT/SIGTERM passed on to both.

use anyhow::{Context, Result};
use std::io::{Read, Seek, SeekFrom};
use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::{Child, ExitStatus};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use super::chunk::WallLimit;
use super::stall::{sides_activity, Stall, StallWatch};
use super::stopped::{side_pids, stopped_process, HangWatch, StoppedProcess, SCAN_EVERY};

/// Raised by SIGINT or SIGTERM to the launcher.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(_: libc::c_int) {
    INTERRUPTED.store(true, Ordering::SeqCst);
}

/// Installs the launcher's SIGINT/SIGTERM handler (it only raises a flag).
fn catch_signals() {
    // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
    unsafe {
        libc::signal(libc::SIGINT, on_signal as *const () as libc::sighandler_t);
        libc::signal(libc::SIGTERM, on_signal as *const () as libc::sighandler_t);
    }
}

/// Which side.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Which {
    /// The DEM side.
    Dem,
    /// The fluid side.
    Fluid,
}

impl Which {
    /// "dem" or "fluid" (also the log file's stem).
    pub fn name(self) -> &'static str {
        match self {
            Which::Dem => "dem",
            Which::Fluid => "fluid",
        }
    }
}

/// How the pair ended.
pub struct Ending {
    /// The side that stopped first.
    pub first: Which,
    /// The DEM side's exit status.
    pub dem: ExitStatus,
    /// The fluid side's exit status.
    pub fluid: ExitStatus,
    /// Whether the launcher was interrupted (SIGINT/SIGTERM).
    pub interrupted: bool,
    /// The fluid step a chunk (`--wall-hours`) stopped the pair at, after its checkpoint.
    pub chunk_end: Option<u64>,
    /// A side the launcher found stopped (SIGSTOP, a debugger) and killed: while the other side
    /// ran (the process, named, stopped for [`super::stopped::STOPPED_LIMIT`]), or after it
    /// ended.
    pub stopped: Option<(Which, StoppedProcess)>,
    /// A pair that was alive but completed no fluid step for its limit
    /// ([`super::stall::StallWatch`]), with what each side's processes were doing then (DEM,
    /// fluid).
    pub stalled: Option<(Stall, String, String)>,
}

/// An exit status in words: "exit code N" or "killed by signal N (NAME)".
pub fn describe(st: &ExitStatus) -> String {
    if let Some(c) = st.code() {
        return format!("exit code {c}");
    }
    let s = st.signal().unwrap_or(0);
    let name = match s {
        libc::SIGKILL => "SIGKILL",
        libc::SIGTERM => "SIGTERM",
        libc::SIGINT => "SIGINT",
        libc::SIGSEGV => "SIGSEGV",
        libc::SIGBUS => "SIGBUS",
        libc::SIGABRT => "SIGABRT",
        libc::SIGFPE => "SIGFPE",
        _ => "signal",
    };
    format!("killed by signal {s} ({name})")
}

/// The last data row of dem/coupling.csv: (fluid step, simulated time s).
fn last_row(csv: &Path) -> Option<(u64, f64)> {
    let mut f = std::fs::File::open(csv).ok()?;
    let len = f.metadata().ok()?.len();
    f.seek(SeekFrom::Start(len.saturating_sub(4096))).ok()?;
    let mut tail = String::new();
    f.read_to_string(&mut tail).ok()?;
    // The last line may be half written: take the last complete one.
    let complete = tail.rsplit_once('\n')?.0;
    let line = complete.rsplit('\n').next()?;
    let mut cols = line.split(',');
    let step = cols.next()?.parse().ok()?;
    let t = cols.next()?.parse().ok()?;
    Some((step, t))
}

/// Progress of the pair: an indicatif bar on a terminal, otherwise a line when it changed and
/// at most every 5 s (logs of tests and batch jobs).
struct Display {
    bar: Option<indicatif::ProgressBar>,
    shown: Option<u64>,
    last_line: Instant,
}

impl Display {
    fn new(total_steps: u64, first_step: u64) -> Self {
        let bar = std::io::IsTerminal::is_terminal(&std::io::stderr()).then(|| {
            let b = indicatif::ProgressBar::new(total_steps);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{bar:30} {pos}/{len} fluid steps  {msg}  ETA {eta}",
                )
                .expect("a valid progress template"),
            );
            b.set_position(first_step);
            b.reset_eta();
            b
        });
        Display {
            bar,
            shown: None,
            last_line: Instant::now(),
        }
    }

    /// Shows `row`, the last row of dem/coupling.csv (fluid step, simulated time s).
    fn update(&mut self, row: Option<(u64, f64)>) {
        let Some((step, t)) = row else {
            return;
        };
        if let Some(b) = &self.bar {
            b.set_position(step);
            b.set_message(format!("t = {t:.6} s"));
        } else if self.shown != Some(step) && self.last_line.elapsed() >= Duration::from_secs(5) {
            println!("   fluid step {step}, t = {t:.6} s");
            self.shown = Some(step);
            self.last_line = Instant::now();
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.abandon();
        }
    }
}

/// Sends `sig` to a child that has not been reaped.
fn signal(child: &Child, sig: libc::c_int) {
    // SAFETY: kill(2) on our own child's pid; the pid is not reused before we wait on it.
    unsafe {
        libc::kill(child.id() as libc::pid_t, sig);
    }
}

/// Sends `sig` to every process of the side `child` leads: its process group and every
/// descendant (mpirun's ranks are in groups of their own), all found before the first signal
/// (once mpirun dies, its ranks are no longer its descendants).
fn signal_side(child: &Child, sig: libc::c_int) {
    let pids = side_pids(child.id());
    // SAFETY: killpg(2) on the group our own child leads, kill(2) on the processes found in
    // it and under it just now.
    unsafe {
        libc::killpg(child.id() as libc::pid_t, sig);
        for pid in pids {
            libc::kill(pid as libc::pid_t, sig);
        }
    }
}

/// Waits for both sides, showing progress from `csv` (dem/coupling.csv). When one side stops,
/// the other gets a grace period to finish (600 s after a clean end: it may be writing a
/// full-scale bed's final outputs; 10 s after a failure: the protocol's liveness window is
/// 5 s), then SIGTERM and, 2 s later, SIGKILL (which also ends a stopped process).
/// With a wall `limit` (a chunk), the pair is stopped like an interruption once the limit's
/// checkpoint is reached ([`WallLimit::reached`]). A pair that completes no fluid step for
/// the `stall` watch's limit is described (each side's processes over 1 s) and stopped.
pub fn watch(
    mut dem: Child,
    mut fluid: Child,
    csv: &Path,
    (total_steps, first_step): (u64, u64),
    mut limit: Option<WallLimit>,
    mut stall: StallWatch,
) -> Result<Ending> {
    catch_signals();
    let mut display = Display::new(total_steps, first_step);
    let (mut dem_st, mut fluid_st) = (None, None);
    let mut chunk_end = None;
    // a side with a process stopped for STOPPED_LIMIT hangs (a stopped rank holds up its
    // whole side): it is taken as failed, named, and the pair is stopped
    let (mut dem_hang, mut fluid_hang) = (HangWatch::default(), HangWatch::default());
    let mut hung: Option<(Which, StoppedProcess)> = None;
    let mut stalled: Option<Stall> = None;
    let mut scanned = Instant::now();
    while dem_st.is_none()
        && fluid_st.is_none()
        && chunk_end.is_none()
        && hung.is_none()
        && stalled.is_none()
        && !INTERRUPTED.load(Ordering::SeqCst)
    {
        // past a wall limit the chunk's end is watched closely: a fast run must not pass
        // many checkpoints, or end, between the one the chunk stops at and the stop
        let nap = match limit.as_ref().is_some_and(WallLimit::past) {
            true => 20,
            false => 100,
        };
        std::thread::sleep(Duration::from_millis(nap));
        dem_st = dem.try_wait().context("waiting for the DEM side")?;
        fluid_st = fluid.try_wait().context("waiting for the fluid side")?;
        let row = last_row(csv);
        display.update(row);
        if let Some(l) = limit.as_mut() {
            chunk_end = l.reached(row.map(|r| r.0));
        }
        stalled = stall.check(row.map(|r| r.0));
        if scanned.elapsed() >= SCAN_EVERY {
            scanned = Instant::now();
            hung = dem_hang
                .scan(dem.id())
                .map(|p| (Which::Dem, p))
                .or_else(|| fluid_hang.scan(fluid.id()).map(|p| (Which::Fluid, p)));
        }
    }
    display.finish();
    // what each side was doing, before they are stopped
    let stalled = stalled.map(|s| {
        let [d, f] = sides_activity([dem.id(), fluid.id()], Duration::from_secs(1));
        (s, d, f)
    });
    let first = match (hung, dem_st) {
        (Some((side, _)), _) => side,
        (None, Some(_)) => Which::Dem,
        (None, None) => Which::Fluid,
    };
    let clean =
        hung.is_none() && stalled.is_none() && dem_st.or(fluid_st).is_some_and(|s| s.success());
    let grace = if INTERRUPTED.load(Ordering::SeqCst) || chunk_end.is_some() || stalled.is_some() {
        for c in [&dem, &fluid] {
            signal(c, libc::SIGTERM);
        }
        Duration::from_secs(5)
    } else if clean {
        Duration::from_secs(600)
    } else {
        Duration::from_secs(10)
    };
    let t0 = Instant::now();
    let mut told = false;
    let mut stopped = hung;
    while stopped.is_none() && (dem_st.is_none() || fluid_st.is_none()) {
        if t0.elapsed() > grace {
            break;
        }
        // A stopped side never ends by itself: once the other has ended, kill it at once.
        if dem_st.is_none() {
            if let Some(p) = stopped_process(dem.id()) {
                stopped = Some((Which::Dem, p));
                break;
            }
        }
        if fluid_st.is_none() {
            if let Some(p) = stopped_process(fluid.id()) {
                stopped = Some((Which::Fluid, p));
                break;
            }
        }
        if clean && !told && t0.elapsed() > Duration::from_secs(10) {
            println!(
                "   the {} side has finished; waiting for the other to write its final outputs",
                first.name()
            );
            told = true;
        }
        std::thread::sleep(Duration::from_millis(50));
        dem_st = dem_st.or(dem.try_wait()?);
        fluid_st = fluid_st.or(fluid.try_wait()?);
    }
    let dem_st = stop(&mut dem, dem_st)?;
    let fluid_st = stop(&mut fluid, fluid_st)?;
    Ok(Ending {
        first,
        dem: dem_st,
        fluid: fluid_st,
        interrupted: INTERRUPTED.load(Ordering::SeqCst),
        chunk_end,
        stopped,
        stalled,
    })
}

/// The child's status, stopping it first (SIGTERM, then SIGKILL after 2 s) if it still runs.
fn stop(child: &mut Child, status: Option<ExitStatus>) -> Result<ExitStatus> {
    if let Some(s) = status {
        return Ok(s);
    }
    if stopped_process(child.id()).is_some() {
        signal_side(child, libc::SIGKILL);
        return Ok(child.wait()?);
    }
    signal(child, libc::SIGTERM);
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(2) {
        if let Some(s) = child.try_wait()? {
            return Ok(s);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    signal_side(child, libc::SIGKILL);
    Ok(child.wait()?)
}
