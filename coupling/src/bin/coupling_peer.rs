//! Test peer for the coupling channel: plays the fluid or the DEM side with the deterministic
//! patterns of `coupling::selftest`, checks every received value exactly, and exits 0 on a clean
//! run, 1 on any error (printing it). Used by the two-process integration tests.
//!
//! `coupling_peer --side fluid|dem --run NAME [--counts NX,NY,NZ] [--dx M] [--origin X,Y,Z]
//!  [--steps K] [--step-sleep-ms MS] [--version V] [--peer-timeout-s S] [--poison-step K]`

use coupling::selftest::{dem_value, fluid_value, fraction};
use coupling::{CouplingGrid, GridSpec, Incoming, Session, SessionConfig};
use std::process::ExitCode;
use std::time::Duration;

struct Args {
    side: String,
    run: String,
    counts: [usize; 3],
    dx: f64,
    origin: [f64; 3],
    steps: u64,
    sleep_ms: u64,
    version: u32,
    peer_timeout_s: f64,
    poison_step: Option<u64>,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        side: String::new(),
        run: String::new(),
        counts: [4, 3, 2],
        dx: 0.01,
        origin: [0.0; 3],
        steps: 3,
        sleep_ms: 0,
        version: coupling::protocol::PROTOCOL_VERSION,
        peer_timeout_s: 3.0,
        poison_step: None,
    };
    let v: Vec<String> = std::env::args().skip(1).collect();
    let triple = |s: &str| -> Result<Vec<f64>, String> {
        let p: Result<Vec<f64>, _> = s.split(',').map(|x| x.parse::<f64>()).collect();
        match p {
            Ok(p) if p.len() == 3 => Ok(p),
            _ => Err(format!("expected three comma-separated numbers, got '{s}'")),
        }
    };
    let mut i = 0;
    while i < v.len() {
        let val = v.get(i + 1).ok_or(format!("{} needs a value", v[i]))?;
        let num = |s: &str| s.parse::<f64>().map_err(|e| format!("{}: {e}", v[i]));
        match v[i].as_str() {
            "--side" => a.side = val.clone(),
            "--run" => a.run = val.clone(),
            "--counts" => {
                let t = triple(val)?;
                a.counts = [t[0] as usize, t[1] as usize, t[2] as usize];
            }
            "--dx" => a.dx = num(val)?,
            "--origin" => {
                let t = triple(val)?;
                a.origin = [t[0], t[1], t[2]];
            }
            "--steps" => a.steps = num(val)? as u64,
            "--step-sleep-ms" => a.sleep_ms = num(val)? as u64,
            "--version" => a.version = num(val)? as u32,
            "--peer-timeout-s" => a.peer_timeout_s = num(val)?,
            "--poison-step" => a.poison_step = Some(num(val)? as u64),
            other => return Err(format!("unknown option {other}")),
        }
        i += 2;
    }
    if a.side != "fluid" && a.side != "dem" {
        return Err("--side must be fluid or dem".into());
    }
    Ok(a)
}

fn run_fluid(a: &Args, cfg: &SessionConfig) -> coupling::Result<()> {
    let n: usize = a.counts.iter().product();
    let grid = CouplingGrid::new(a.origin, a.dx, a.counts, (0..n).map(fraction).collect())?;
    let mut s = Session::connect_fluid(cfg, &grid)?;
    eprintln!("fluid: connected, {n} cells");
    let dt = 1e-3;
    for k in 0..a.steps {
        let mut l = s.loan_step(k, k as f64 * dt, dt)?;
        let poison = a.poison_step == Some(k);
        for c in 0..6 {
            // With --poison-step, cell 5 of grad p z carries a NaN (to test the reader's check).
            l.append_with(n, |i| {
                if poison && c == 5 && i == 5 {
                    f64::NAN
                } else {
                    fluid_value(k, c, i)
                }
            })?;
        }
        s.send_step(l, k)?;
        match s.receive()? {
            Incoming::Step(m) => {
                let p = m.payload();
                for c in 0..5 {
                    for i in 0..n {
                        let want = dem_value(k, c, i);
                        if p[c * n + i] != want {
                            return Err(coupling::CouplingError::Protocol(format!(
                                "fluid: step {k} component {c} cell {i}: got {} want {want}",
                                p[c * n + i]
                            )));
                        }
                    }
                }
            }
            Incoming::Shutdown { step } => {
                return Err(coupling::CouplingError::Protocol(format!(
                    "fluid: dem shut down early after step {step}"
                )))
            }
        }
        eprintln!("fluid: step {k} verified");
        if a.sleep_ms > 0 {
            std::thread::sleep(Duration::from_millis(a.sleep_ms));
        }
    }
    s.shutdown()?;
    eprintln!("fluid: done {} steps", a.steps);
    Ok(())
}

fn run_dem(a: &Args, cfg: &SessionConfig) -> coupling::Result<()> {
    let spec = GridSpec {
        origin: a.origin,
        dx: a.dx,
        counts: a.counts,
    };
    let mut s = Session::connect_dem(cfg, &spec)?;
    let n = s.grid().n_cells();
    for i in 0..n {
        if s.grid().fluid_fraction()[i] != fraction(i) {
            return Err(coupling::CouplingError::Protocol(format!(
                "dem: fluid fraction of cell {i} is {} want {}",
                s.grid().fluid_fraction()[i],
                fraction(i)
            )));
        }
    }
    eprintln!("dem: connected, {n} cells");
    let mut steps = 0;
    loop {
        let k = match s.receive()? {
            Incoming::Step(m) => {
                let k = m.header.step;
                let f = m.fluid_fields()?;
                for c in 0..6 {
                    let block = if c < 3 { f.u_g(c) } else { f.grad_p(c - 3) };
                    for (i, v) in block.iter().enumerate() {
                        let want = fluid_value(k, c, i);
                        if *v != want {
                            return Err(coupling::CouplingError::Protocol(format!(
                                "dem: step {k} component {c} cell {i}: got {v} want {want}"
                            )));
                        }
                    }
                }
                k
            }
            Incoming::Shutdown { step } => {
                s.shutdown()?;
                eprintln!("dem: done {steps} steps (fluid shut down after step {step})");
                return Ok(());
            }
        };
        if a.sleep_ms > 0 {
            std::thread::sleep(Duration::from_millis(a.sleep_ms));
        }
        let mut l = s.loan_step(k, 0.0, 0.0)?;
        for c in 0..5 {
            l.append_with(n, |i| dem_value(k, c, i))?;
        }
        s.send_step(l, k)?;
        steps += 1;
        eprintln!("dem: step {k} answered");
    }
}

fn main() -> ExitCode {
    let a = match parse() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("coupling_peer: {e}");
            return ExitCode::from(2);
        }
    };
    let mut cfg = SessionConfig::new(&a.run);
    cfg.version = a.version;
    cfg.peer_timeout = Duration::from_secs_f64(a.peer_timeout_s);
    cfg.connect_timeout = Duration::from_secs(20);
    let r = if a.side == "fluid" {
        run_fluid(&a, &cfg)
    } else {
        run_dem(&a, &cfg)
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("coupling_peer ({}): error: {e}", a.side);
            ExitCode::from(1)
        }
    }
}
