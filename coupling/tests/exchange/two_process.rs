//! Two-process exchange over iceoryx2: a Rust-to-Rust round trip checked element by element,
//! a killed (`kill -9`) or stopped (`SIGSTOP`) peer detected within 5 s with the peer's name and
//! the last completed step, stale resources of a killed peer cleaned at the next start, and
//! grid / version mismatches stopping both sides with both values shown.
//!
//! The expected values are the exact patterns of `coupling::selftest` (no tolerance: exact
//! binary fractions). The peer is the `coupling_peer` binary of this crate.

use coupling::selftest::{dem_value, fluid_value, fraction};
use coupling::{GridSpec, Incoming, Session, SessionConfig};
use std::io::Read;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const PEER: &str = env!("CARGO_BIN_EXE_coupling_peer");

fn run_name(tag: &str) -> String {
    format!("t{}-{tag}", std::process::id())
}

fn peer(side: &str, run: &str, extra: &[&str]) -> Child {
    Command::new(PEER)
        .args(["--side", side, "--run", run])
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start coupling_peer")
}

/// Waits for `child` with a deadline; returns (exit code, stderr, seconds waited).
fn finish(mut child: Child, limit: Duration) -> (Option<i32>, String, f64) {
    let start = Instant::now();
    loop {
        if let Some(st) = child.try_wait().unwrap() {
            let mut err = String::new();
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut err)
                .unwrap();
            return (st.code(), err, start.elapsed().as_secs_f64());
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            let mut err = String::new();
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut err)
                .unwrap();
            panic!("peer still running after {limit:?}; stderr:\n{err}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn cfg(run: &str) -> SessionConfig {
    let mut c = SessionConfig::new(run);
    c.connect_timeout = Duration::from_secs(20);
    c
}

/// Runs the DEM side in this process against a fluid peer for `steps` steps, checking every
/// received value and the fluid fractions.
fn dem_round_trip(run: &str, counts: [usize; 3], steps: u64) {
    let fluid = peer(
        "fluid",
        run,
        &[
            "--steps",
            &steps.to_string(),
            "--counts",
            &format!("{},{},{}", counts[0], counts[1], counts[2]),
        ],
    );
    let spec = GridSpec {
        origin: [0.0; 3],
        dx: 0.01,
        counts,
    };
    let mut s = Session::connect_dem(&cfg(run), &spec).unwrap();
    let n = s.grid().n_cells();
    for i in 0..n {
        assert_eq!(
            s.grid().fluid_fraction()[i],
            fraction(i),
            "fraction of cell {i}"
        );
    }
    let mut seen = 0;
    loop {
        match s.receive().unwrap() {
            Incoming::Step(m) => {
                let k = m.header.step;
                assert_eq!(k, seen);
                assert_eq!(m.header.t, k as f64 * 1e-3);
                assert_eq!(m.header.dt_f, 1e-3);
                let f = m.fluid_fields().unwrap();
                for c in 0..6 {
                    let b = if c < 3 { f.u_g(c) } else { f.grad_p(c - 3) };
                    for (i, v) in b.iter().enumerate() {
                        assert_eq!(*v, fluid_value(k, c, i), "step {k} comp {c} cell {i}");
                    }
                }
                drop(m);
                let mut l = s.loan_step(k, (k + 1) as f64 * 1e-3, 1e-3).unwrap();
                for c in 0..5 {
                    l.append_with(n, |i| dem_value(k, c, i)).unwrap();
                }
                s.send_step(l, k).unwrap();
                seen += 1;
            }
            Incoming::Shutdown { step } => {
                assert_eq!(step, steps - 1);
                s.shutdown().unwrap();
                break;
            }
        }
    }
    assert_eq!(seen, steps);
    let (code, err, _) = finish(fluid, Duration::from_secs(10));
    assert_eq!(code, Some(0), "fluid peer failed:\n{err}");
    assert!(err.contains(&format!("fluid: done {steps} steps")), "{err}");
}

#[test]
fn rust_to_rust_round_trip_element_by_element() {
    let _serial = crate::serial();
    // 3000 cells, 5 steps: every one of the 11 * 3000 * 5 values is checked on its receiver.
    dem_round_trip(&run_name("rt"), [20, 15, 10], 5);
}

#[test]
fn rust_to_rust_both_as_processes() {
    let _serial = crate::serial();
    let run = run_name("procs");
    let dem = peer("dem", &run, &["--steps", "4"]);
    let fluid = peer("fluid", &run, &["--steps", "4"]);
    let (cf, ef, _) = finish(fluid, Duration::from_secs(20));
    let (cd, ed, _) = finish(dem, Duration::from_secs(20));
    assert_eq!(cf, Some(0), "{ef}");
    assert_eq!(cd, Some(0), "{ed}");
    assert!(ed.contains("dem: done 4 steps"), "{ed}");
}

fn wait_for_line(child: &mut Child, needle: &str, limit: Duration) -> String {
    // Reads the child's stderr until `needle` appears (the pipe stays open for later reads).
    let err = child.stderr.as_mut().unwrap();
    let start = Instant::now();
    let mut got = String::new();
    let mut buf = [0u8; 256];
    while !got.contains(needle) {
        assert!(
            start.elapsed() < limit,
            "no '{needle}' within {limit:?}: {got}"
        );
        let k = err.read(&mut buf).unwrap();
        assert!(k > 0, "peer closed stderr before '{needle}': {got}");
        got.push_str(&String::from_utf8_lossy(&buf[..k]));
    }
    got
}

fn kill_and_check_survivor(victim_side: &str, signal: i32, tag: &str) {
    let run = run_name(tag);
    let survivor_side = if victim_side == "fluid" {
        "dem"
    } else {
        "fluid"
    };
    // Slow steps (200 ms) so the victim can be hit mid-run; the survivor uses the default 3 s
    // peer timeout.
    let mut victim = peer(
        victim_side,
        &run,
        &["--steps", "1000", "--step-sleep-ms", "200"],
    );
    let survivor = peer(survivor_side, &run, &["--steps", "1000"]);
    wait_for_line(
        &mut victim,
        if victim_side == "fluid" {
            "fluid: step 2 verified"
        } else {
            "dem: step 2 answered"
        },
        Duration::from_secs(20),
    );
    // SAFETY: plain kill(2) on our own child's pid.
    unsafe { libc::kill(victim.id() as i32, signal) };
    let (code, err, waited) = finish(survivor, Duration::from_secs(15));
    if signal == libc::SIGSTOP {
        unsafe { libc::kill(victim.id() as i32, libc::SIGKILL) };
    }
    let _ = victim.wait();
    assert_eq!(code, Some(1), "survivor must exit non-zero:\n{err}");
    assert!(waited < 5.0, "survivor took {waited:.2} s (limit 5 s)");
    assert!(
        err.contains(&format!("peer '{victim_side}' is dead or not answering")),
        "{err}"
    );
    assert!(err.contains("last completed step: "), "{err}");
    // The last completed step is at least the one the victim reported before dying.
    let last: u64 = err
        .split("last completed step: ")
        .nth(1)
        .unwrap()
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(last >= 2, "{err}");
}

#[test]
fn killed_fluid_is_reported_by_dem_within_5_s() {
    let _serial = crate::serial();
    kill_and_check_survivor("fluid", libc::SIGKILL, "kill-fluid");
}

#[test]
fn killed_dem_is_reported_by_fluid_within_5_s() {
    let _serial = crate::serial();
    kill_and_check_survivor("dem", libc::SIGKILL, "kill-dem");
}

#[test]
fn stopped_fluid_is_reported_by_dem_within_5_s() {
    let _serial = crate::serial();
    kill_and_check_survivor("fluid", libc::SIGSTOP, "stop-fluid");
}

#[test]
fn stale_resources_of_a_killed_pair_are_cleaned_at_next_start() {
    let _serial = crate::serial();
    // Both sides of a run die by kill -9 mid-run, leaving their nodes, ports and shared memory.
    // Each service allows one publisher and one subscriber, so without cleanup the next pair
    // under the same run name could not create its ports.
    let run = run_name("stale");
    let mut dem = peer("dem", &run, &["--steps", "1000", "--step-sleep-ms", "100"]);
    let mut fluid = peer("fluid", &run, &["--steps", "1000"]);
    wait_for_line(&mut dem, "dem: step 1 answered", Duration::from_secs(20));
    let _ = fluid.kill();
    let _ = dem.kill();
    let _ = fluid.wait();
    let _ = dem.wait();
    dem_round_trip(&run, [4, 3, 2], 3);
}

#[test]
fn grid_mismatch_stops_both_sides_showing_both_values() {
    let _serial = crate::serial();
    let run = run_name("grid");
    let dem = peer("dem", &run, &["--counts", "4,3,2"]);
    let fluid = peer("fluid", &run, &["--counts", "4,3,5"]);
    let (cf, ef, _) = finish(fluid, Duration::from_secs(20));
    let (cd, ed, _) = finish(dem, Duration::from_secs(20));
    assert_eq!(cd, Some(1), "{ed}");
    assert_eq!(cf, Some(1), "{ef}");
    for e in [&ed, &ef] {
        assert!(e.contains("[4, 3, 2]") && e.contains("[4, 3, 5]"), "{e}");
    }
}

#[test]
fn grid_spacing_mismatch_is_caught() {
    let _serial = crate::serial();
    let run = run_name("dx");
    let dem = peer("dem", &run, &["--dx", "0.01"]);
    let fluid = peer("fluid", &run, &["--dx", "0.0125"]);
    let (cf, ef, _) = finish(fluid, Duration::from_secs(20));
    let (cd, ed, _) = finish(dem, Duration::from_secs(20));
    assert_eq!((cd, cf), (Some(1), Some(1)), "{ed}\n{ef}");
    for e in [&ed, &ef] {
        assert!(e.contains("0.0125") && e.contains("dx 0.01"), "{e}");
    }
}

#[test]
fn version_mismatch_stops_both_sides_showing_both_values() {
    let _serial = crate::serial();
    let run = run_name("ver");
    let dem = peer("dem", &run, &[]);
    let fluid = peer("fluid", &run, &["--version", "7"]);
    let (cf, ef, _) = finish(fluid, Duration::from_secs(20));
    let (cd, ed, _) = finish(dem, Duration::from_secs(20));
    assert_eq!((cd, cf), (Some(1), Some(1)), "{ed}\n{ef}");
    assert!(
        ed.contains("protocol version") && ed.contains("has 1") && ed.contains("has 7"),
        "{ed}"
    );
    assert!(
        ef.contains("version: 1") && ef.contains("version: 7"),
        "{ef}"
    );
}

#[test]
fn non_finite_field_stops_both_sides_naming_the_cell() {
    let _serial = crate::serial();
    // The peer writes through `append_with` (unchecked, like the C ABI), so the DEM reader
    // scans, finds the NaN in grad p z (block 5) of cell 5 at step 1, and sends ERROR code 5.
    let run = run_name("nan");
    let dem = peer("dem", &run, &[]);
    let fluid = peer("fluid", &run, &["--poison-step", "1"]);
    let (cf, ef, _) = finish(fluid, Duration::from_secs(20));
    let (cd, ed, _) = finish(dem, Duration::from_secs(20));
    assert_eq!((cd, cf), (Some(1), Some(1)), "{ed}\n{ef}");
    assert!(
        ed.contains("step 1: non-finite value NaN from fluid in field block 5 cell 5"),
        "{ed}"
    );
    assert!(ef.contains("NonFinite") && ef.contains("cell 5"), "{ef}");
}
