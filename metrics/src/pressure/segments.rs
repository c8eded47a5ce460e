//! Segment statistics of the bed pressure drop: per-segment mean and standard deviation, and
//! their means over the segments with Student-t 95 % confidence half-widths.

use statrs::distribution::{ContinuousCDF, StudentsT};

/// Mean and standard deviation (Pa) of one segment of the record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentStats {
    /// The segment's mean (Pa).
    pub mean: f64,
    /// The segment's sample standard deviation (Pa; divides by n-1, as MATLAB's `std`).
    pub std: f64,
}

/// Cuts `x` into consecutive segments of `len` samples (a shorter tail is dropped) and returns
/// each segment's mean and sample standard deviation. `len` must be at least 2.
pub fn segment_stats(x: &[f64], len: usize) -> Vec<SegmentStats> {
    assert!(len >= 2, "a segment needs at least two samples, got {len}");
    x.chunks_exact(len)
        .map(|s| {
            let (mean, std) = sample_mean_std(s);
            SegmentStats { mean, std }
        })
        .collect()
}

/// The mean of `values` and its Student-t 95 % confidence half-width
/// `t_{0.975, n-1} s / sqrt(n)` (s: the sample standard deviation of the values). The
/// half-width is NaN for a single value (no degrees of freedom); both are NaN for none.
pub fn mean_ci95(values: &[f64]) -> (f64, f64) {
    let n = values.len();
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let (mean, s) = sample_mean_std(values);
    if n < 2 {
        return (mean, f64::NAN);
    }
    (mean, t975(n - 1) * s / (n as f64).sqrt())
}

/// The 0.975 quantile of Student's t distribution with `dof` degrees of freedom (dof >= 1).
pub fn t975(dof: usize) -> f64 {
    StudentsT::new(0.0, 1.0, dof as f64)
        .expect("a standard Student-t with dof >= 1 is valid")
        .inverse_cdf(0.975)
}

/// Mean and sample standard deviation (n-1; NaN for a single value) of `x`.
fn sample_mean_std(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}
