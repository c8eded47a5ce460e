//! The `exchange` benchmark: one full fluid-step exchange both ways (fluid -> DEM u_g and
//! grad p, DEM -> fluid eps_g, beta, beta*u_p: 11 n doubles) through the real iceoryx2
//! channel and session code, against copying the same bytes once with `copy_from_slice` in one
//! process.
//!
//! Each side is a thread of this process with its own iceoryx2 node and ports, so the bytes go
//! through the same shared-memory segments as between two processes. What one timed exchange
//! contains: the fluid side copies its 6 n field values into the loaned sample and sends; the
//! DEM side receives and reads every value once (the finiteness check of
//! [`crate::Session::receive`], which is the reader's one pass), copies its 5 n deposited values
//! into its loan and sends; the fluid side receives and reads every value once. So in memory
//! traffic one exchange is one copy plus one read of 11 n doubles; the baseline is one copy.

use crate::error::Result;
use crate::fields::DemFields;
use crate::grid::CouplingGrid;
use crate::session::{GridSpec, Incoming, Session, SessionConfig};
use std::time::{Duration, Instant};

/// Figures of one benchmark run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExchangeFigures {
    /// Grid cells n.
    pub cells: usize,
    /// Timed repetitions (after 2 warm-up exchanges).
    pub repeats: usize,
    /// Bytes exchanged per step both ways, 11 n * 8.
    pub bytes: u64,
    /// Median wall time of one exchange (ms).
    pub exchange_ms: f64,
    /// Fastest exchange (ms).
    pub exchange_min_ms: f64,
    /// Median wall time of copying the same bytes once in one process (ms).
    pub memcpy_ms: f64,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// Grid counts used for `cells` cells: the jet bed's 192 x 384 x 96 for 7,077,888, else a row.
pub fn bench_counts(cells: usize) -> [usize; 3] {
    if cells == 192 * 384 * 96 {
        [192, 384, 96]
    } else {
        [cells, 1, 1]
    }
}

/// Runs the benchmark with `cells` cells and `repeats` timed exchanges.
///
/// # Errors
/// Any transport or session error (e.g. too little /dev/shm for 3 payloads per direction).
pub fn exchange(cells: usize, repeats: usize) -> Result<ExchangeFigures> {
    let repeats = repeats.max(1);
    let counts = bench_counts(cells);
    let n = cells;
    let run = format!("bench-{}", std::process::id());
    let grid = CouplingGrid::all_fluid([0.0; 3], 1e-3, counts)?;
    let mut cfg = SessionConfig::new(&run);
    cfg.connect_timeout = Duration::from_secs(30);
    // Large payloads: first-touch of the shared pages takes a while on the warm-up steps.
    cfg.peer_timeout = Duration::from_secs(30);
    let dem_cfg = cfg.clone();
    let spec = GridSpec {
        origin: [0.0; 3],
        dx: 1e-3,
        counts,
    };
    let dem = std::thread::spawn(move || -> Result<()> {
        let mut s = Session::connect_dem(&dem_cfg, &spec)?;
        let mut f = DemFields::new(n);
        for (i, v) in f.as_mut_slice().iter_mut().enumerate() {
            *v = (i % 1000) as f64 * 1e-3;
        }
        loop {
            match s.receive()? {
                Incoming::Step(m) => {
                    let k = m.header.step;
                    let t = m.header.t + m.header.dt_f;
                    let dt = m.header.dt_f;
                    drop(m);
                    s.send_dem_fields(k, t, dt, &f)?;
                }
                Incoming::Shutdown { .. } => {
                    s.shutdown()?;
                    return Ok(());
                }
            }
        }
    });
    let src: Vec<f64> = (0..6 * n).map(|i| (i % 977) as f64 * 0.5).collect();
    let fluid = (|| -> Result<Vec<f64>> {
        let s = Session::connect_fluid(&cfg, &grid)?;
        let mut s = s;
        let mut times = Vec::with_capacity(repeats);
        for k in 0..(repeats + 2) as u64 {
            let t0 = Instant::now();
            let mut l = s.loan_step(k, k as f64 * 1e-3, 1e-3)?;
            l.append(&src)?;
            s.send_step(l, k)?;
            match s.receive()? {
                Incoming::Step(m) => drop(m),
                Incoming::Shutdown { step } => {
                    return Err(crate::CouplingError::Protocol(format!(
                        "dem shut down after step {step} during the benchmark"
                    )))
                }
            }
            if k >= 2 {
                times.push(t0.elapsed().as_secs_f64() * 1e3);
            }
        }
        s.shutdown()?;
        Ok(times)
    })();
    let dem_result = dem.join().unwrap_or_else(|_| {
        Err(crate::CouplingError::Protocol(
            "dem benchmark thread panicked".into(),
        ))
    });
    let times = fluid?;
    dem_result?;
    drop(src);
    // Baseline: copy the same 11 n doubles once, into an already-touched destination.
    let a: Vec<f64> = (0..11 * n).map(|i| i as f64).collect();
    let mut b = vec![0.0f64; 11 * n];
    b.copy_from_slice(&a);
    let mut mt = Vec::with_capacity(repeats);
    for _ in 0..repeats {
        let t0 = Instant::now();
        b.copy_from_slice(&a);
        std::hint::black_box(&mut b);
        mt.push(t0.elapsed().as_secs_f64() * 1e3);
    }
    Ok(ExchangeFigures {
        cells,
        repeats,
        bytes: 11 * 8 * n as u64,
        exchange_min_ms: times.iter().cloned().fold(f64::INFINITY, f64::min),
        exchange_ms: median(times),
        memcpy_ms: median(mt),
    })
}
