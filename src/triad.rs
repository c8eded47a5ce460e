//! The machine's stream bandwidth, measured as STREAM's triad does (a[i] = b[i] + s c[i] over
//! arrays far larger than the caches, on the benchmark's own threads, the best of several
//! passes): the limit a step bound by memory bandwidth would reach. Counted as STREAM counts it,
//! 24 bytes per element (two reads, one write); the write-allocate read of `a` the hardware
//! also makes is not counted, so the figure is STREAM's, comparable with published ones.

use rayon::prelude::*;
use std::time::Instant;

/// Elements per array: 3 x 64 MiB, far beyond any L3 of this class of machine.
const ELEMENTS: usize = 1 << 23;
/// Timed passes (the best is kept, as STREAM keeps it).
const PASSES: usize = 8;

/// Triad bandwidth on `pool`'s threads, bytes per second.
pub fn triad_bytes_per_s(pool: &rayon::ThreadPool) -> f64 {
    pool.install(|| {
        let chunk = ELEMENTS
            .div_ceil(4 * rayon::current_num_threads())
            .max(4096);
        let b: Vec<f64> = (0..ELEMENTS).into_par_iter().map(|i| i as f64).collect();
        let c: Vec<f64> = (0..ELEMENTS)
            .into_par_iter()
            .map(|i| 0.5 * i as f64)
            .collect();
        let mut a = vec![0.0f64; ELEMENTS];
        let scalar = 3.0;
        let mut best = f64::INFINITY;
        for _ in 0..PASSES {
            let t0 = Instant::now();
            a.par_chunks_mut(chunk)
                .zip(b.par_chunks(chunk).zip(c.par_chunks(chunk)))
                .for_each(|(a, (b, c))| {
                    for ((a, b), c) in a.iter_mut().zip(b).zip(c) {
                        *a = b + scalar * c;
                    }
                });
            best = best.min(t0.elapsed().as_secs_f64());
        }
        // the result is used, so the passes cannot be optimised away
        std::hint::black_box(&a);
        24.0 * ELEMENTS as f64 / best
    })
}
