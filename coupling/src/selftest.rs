//! Deterministic field patterns for checking a two-process exchange element by element: the
//! test peer (`coupling_peer`), the C++ test program and the integration tests all compute them
//! from the same few integer operations, so any value can be checked exactly (no tolerance:
//! every pattern value is a small integer times a power of two, exactly representable).

/// Fluid fraction of cell `i` in the test grid: 0 (covered) for every 7th cell, else one of
/// 0.25, 0.5, 0.75, 1.
pub fn fraction(i: usize) -> f64 {
    if i % 7 == 3 {
        0.0
    } else {
        ((i % 4) + 1) as f64 * 0.25
    }
}

/// Value of fluid-side component `c` (0..6) at cell `i` in step `k`.
pub fn fluid_value(k: u64, c: usize, i: usize) -> f64 {
    (k as f64) * 1024.0 + (c as f64) * 128.0 + ((i % 4096) as f64) * 0.03125
}

/// Value of DEM-side component `c` (0..5) at cell `i` in step `k`.
pub fn dem_value(k: u64, c: usize, i: usize) -> f64 {
    -(k as f64) * 512.0 - (c as f64) * 64.0 + ((i % 2048) as f64) * 0.0625
}
