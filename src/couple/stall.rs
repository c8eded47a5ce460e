//! A pair that is alive but makes no progress (a deadlock, a lost message that heartbeats hide,
//! a livelock): neither side dies and neither is stopped, so neither the exit watch nor the
//! stopped-process scan sees it. The launcher watches the fluid steps the DEM side completes
//! (the last row of dem/coupling.csv, flushed every step) and takes the pair as stalled once
//! none has completed for its limit; it then says what each side's processes were doing and
//! stops both.

use std::time::{Duration, Instant};

use super::stopped::side_states;

/// The limit before the first fluid step of this launch completes: the start-up (a bed of
/// millions of beads is built on every DEM rank, OpenFOAM reads its case) took up to 118 s at
/// full scale on 2 loaded cores; an hour leaves room for slower machines and bigger beds.
pub const STARTUP_LIMIT: Duration = Duration::from_secs(3600);

/// The least limit between two completed fluid steps: above a full-scale step's checkpoint
/// write (seconds to tens of seconds) on a loaded machine.
pub const STEP_LIMIT_FLOOR: Duration = Duration::from_secs(120);

/// The limit between two completed fluid steps, in multiples of the longest gap between two
/// steps seen so far (a step that takes 20 times the slowest step before it is not a slow
/// step).
pub const STEP_LIMIT_FACTOR: u32 = 20;

/// The pair's progress as the launcher sees it: the last completed fluid step and since when.
pub struct StallWatch {
    /// A fixed limit between two completed fluid steps (`--stall-timeout`), else the rule of
    /// [`STEP_LIMIT_FLOOR`] and [`STEP_LIMIT_FACTOR`].
    fixed: Option<Duration>,
    /// The last step seen (`None`: not looked yet; `Some(None)`: no row yet).
    step: Option<Option<u64>>,
    /// Whether a step completed since the first look (the rows found then may be a resumed
    /// run's old ones).
    progressed: bool,
    /// When `step` was first seen.
    since: Instant,
    /// The longest gap between two completed steps so far.
    longest: Duration,
}

/// A stalled pair.
#[derive(Debug, Clone)]
pub struct Stall {
    /// The last fluid step completed (None: none in this launch's files).
    pub last_step: Option<u64>,
    /// How long no step has completed.
    pub quiet: Duration,
    /// The limit that was passed.
    pub limit: Duration,
    /// The rule of the limit, in words.
    pub rule: String,
}

impl Stall {
    /// One sentence: what did not happen, for how long, against which limit.
    pub fn describe(&self) -> String {
        let last = match self.last_step {
            Some(k) => format!("after fluid step {k}"),
            None => "since the start".to_string(),
        };
        format!(
            "no fluid step completed for {:.1} s {last} (limit {:.1} s: {}): the pair was alive but stalled, and the launcher stopped both sides",
            self.quiet.as_secs_f64(),
            self.limit.as_secs_f64(),
            self.rule
        )
    }
}

impl StallWatch {
    /// A watch starting now; `fixed` is `--stall-timeout`.
    pub fn new(fixed: Option<Duration>) -> Self {
        StallWatch {
            fixed,
            step: None,
            progressed: false,
            since: Instant::now(),
            longest: Duration::ZERO,
        }
    }

    /// The limit now, and its rule.
    fn limit(&self) -> (Duration, String) {
        if !self.progressed {
            return (
                STARTUP_LIMIT.max(self.fixed.unwrap_or_default()),
                "the start-up's limit, until the first step of this launch".into(),
            );
        }
        match self.fixed {
            Some(f) => (f, "--stall-timeout".into()),
            None => (
                STEP_LIMIT_FLOOR.max(self.longest * STEP_LIMIT_FACTOR),
                format!(
                    "{STEP_LIMIT_FACTOR} x the longest gap between two steps so far ({:.2} s), at least {} s; --stall-timeout sets it",
                    self.longest.as_secs_f64(),
                    STEP_LIMIT_FLOOR.as_secs()
                ),
            ),
        }
    }

    /// Takes the last completed step now (`step`, from dem/coupling.csv); the stall once no
    /// step has completed for the limit.
    pub fn check(&mut self, step: Option<u64>) -> Option<Stall> {
        let now = Instant::now();
        if self.step != Some(step) {
            if self.step.is_some() {
                if self.progressed {
                    self.longest = self.longest.max(now - self.since);
                }
                self.progressed = true;
            }
            self.step = Some(step);
            self.since = now;
            return None;
        }
        let (limit, rule) = self.limit();
        let quiet = now - self.since;
        (quiet > limit).then_some(Stall {
            last_step: step,
            quiet,
            limit,
            rule,
        })
    }
}

/// What the processes of the sides led by `leaders` are doing, both sampled over the same
/// `window`: per process its id, MPI rank, name, state, CPU share over the window and the
/// kernel function it sleeps in (`/proc/PID/wchan`), e.g. "process 812 (fluid_native) S, 0 %
/// CPU, in hrtimer_nanosleep". A side at 0 % waits (on its peer, a lock, a message); near
/// 100 % per process it spins (a busy-polling MPI wait, a loop that does not end).
pub fn sides_activity<const N: usize>(leaders: [u32; N], window: Duration) -> [String; N] {
    let before = leaders.map(side_states);
    std::thread::sleep(window);
    let ticks = clock_ticks_per_second();
    std::array::from_fn(|k| {
        let lines: Vec<String> = side_states(leaders[k])
            .iter()
            .map(|p| {
                let cpu0 = before[k]
                    .iter()
                    .find(|q| q.pid == p.pid)
                    .map_or(p.cpu_ticks, |q| q.cpu_ticks);
                let share =
                    (p.cpu_ticks.saturating_sub(cpu0)) as f64 / ticks / window.as_secs_f64();
                let rank = p.rank.map(|r| format!(", rank {r}")).unwrap_or_default();
                format!(
                    "process {}{rank} ({}) {}, {:.0} % CPU, in {}",
                    p.pid,
                    p.name,
                    p.state,
                    100.0 * share,
                    if p.wchan.is_empty() || p.wchan == "0" {
                        "-"
                    } else {
                        &p.wchan
                    }
                )
            })
            .collect();
        match lines.is_empty() {
            true => "no process left".into(),
            false => lines.join("; "),
        }
    })
}

/// The kernel's clock ticks per second (the unit of /proc/PID/stat's CPU times).
fn clock_ticks_per_second() -> f64 {
    // SAFETY: sysconf has no preconditions.
    let t = unsafe { libc::sysconf(libc::_SC_CLK_TCK) };
    if t > 0 {
        t as f64
    } else {
        100.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pair_stalls_only_past_its_limit() {
        let mut w = StallWatch::new(Some(Duration::from_millis(40)));
        assert!(w.check(None).is_none());
        // no row yet: the start-up's limit (an hour), not --stall-timeout
        std::thread::sleep(Duration::from_millis(60));
        assert!(w.check(None).is_none());
        assert!(w.check(Some(0)).is_none());
        assert!(w.check(Some(1)).is_none());
        std::thread::sleep(Duration::from_millis(20));
        assert!(w.check(Some(1)).is_none(), "within the limit");
        std::thread::sleep(Duration::from_millis(30));
        let s = w.check(Some(1)).expect("past the limit");
        assert_eq!(s.last_step, Some(1));
        assert!(s.quiet > s.limit && s.describe().contains("after fluid step 1"));
    }

    #[test]
    fn the_default_limit_follows_the_slowest_step() {
        let mut w = StallWatch::new(None);
        w.check(Some(4));
        std::thread::sleep(Duration::from_millis(30));
        w.check(Some(5));
        let (limit, rule) = w.limit();
        assert_eq!(limit, STEP_LIMIT_FLOOR, "{rule}");
        w.longest = Duration::from_secs(10);
        assert_eq!(w.limit().0, Duration::from_secs(200));
    }

    #[test]
    fn this_process_is_described() {
        let me = std::process::id();
        let [text] = sides_activity([me], Duration::from_millis(50));
        assert!(text.contains(&format!("process {me} (")), "{text}");
    }
}
