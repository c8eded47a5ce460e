//! The paper's autocorrelation coefficient of the bed pressure drop.

/// An autocorrelation function.
#[derive(Debug, Clone, PartialEq)]
pub struct Autocorrelation {
    /// Time lags `tau = k / Fs` (s), k = 0 ..= K.
    pub lag_s: Vec<f64>,
    /// The coefficient at each lag (dimensionless, in [-1, 1]).
    pub r: Vec<f64>,
}

/// The paper's autocorrelation coefficient of `x` (N samples at `fs` Hz) for k = 0 ..= `max_lag`:
///
/// `R(k) = sum_{i=1}^{N-k} (x_i - m-)(x_{i+k} - m+) / ((N-k) s- s+)`
///
/// where `m-`, `s-` are the mean and standard deviation of the first N-k samples (the last k
/// neglected) and `m+`, `s+` those of the last N-k samples (the first k neglected). The standard
/// deviations divide by N-k, as the sum does, so `R(0) = 1` and R(k) is the Pearson correlation
/// of the two partial signals. The lag is `tau = k / Fs` (the paper's "tau = k F_s" is a
/// misprint: it has units of Hz). `max_lag` is clamped to N-2 (two samples at least per partial
/// signal); a partial signal with zero spread gives NaN.
pub fn autocorrelation(x: &[f64], fs: f64, max_lag: usize) -> Autocorrelation {
    let n = x.len();
    let max_lag = max_lag.min(n.saturating_sub(2));
    let (mut lag_s, mut r) = (Vec::new(), Vec::new());
    if n < 2 {
        return Autocorrelation { lag_s, r };
    }
    for k in 0..=max_lag {
        let m = n - k;
        let (a, b) = (&x[..m], &x[k..]);
        let (ma, sa) = mean_std(a);
        let (mb, sb) = mean_std(b);
        let cross: f64 = a.iter().zip(b).map(|(u, v)| (u - ma) * (v - mb)).sum();
        lag_s.push(k as f64 / fs);
        r.push(cross / (m as f64 * sa * sb));
    }
    Autocorrelation { lag_s, r }
}

/// Mean and standard deviation (dividing by the number of samples) of `x`.
fn mean_std(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    (mean, var.sqrt())
}
