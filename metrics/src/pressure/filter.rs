//! The paper's "very simple, sliding five-point trapezoidal filter", applied to the bed pressure
//! drop before its spectrum.
//!
//! Reading: the weights (1, 2, 2, 2, 1) / 8 on samples i-2 ..= i+2, i.e. the trapezoid rule
//! over the four intervals of the five-point window divided by the window's length (equally, a
//! trapezoid-shaped moving-average kernel). Its transfer function is
//! `H(f) = (1 + 2 cos w + cos 2w) / 4 = cos w (1 + cos w) / 2` with `w = 2 pi f / Fs`: zeros at
//! `f = Fs/4` and `f = Fs/2`. At the paper's Fs = 100 Hz that is a zero at 25 Hz, which is
//! what the paper reports ("distinct minima in the power spectra between 20 and 30 Hz"); the
//! other five-point readings put their first zero elsewhere (box (1,1,1,1,1)/5: 20 and 40 Hz;
//! triangle (1,2,3,2,1)/9: 33.3 Hz).
//!
//! Ends: the kernel stays centred; at the first and last two samples the weights that fall
//! outside the record are dropped and the remaining ones renormalised to sum to one (so a
//! constant stays constant and the output has the input's length).

/// The filter's weights on samples i-2, i-1, i, i+1, i+2 (sum 1).
pub const TRAPEZOID5: [f64; 5] = [0.125, 0.25, 0.25, 0.25, 0.125];

/// The filter's gain at frequency `f` (Hz) for sampling rate `fs` (Hz), away from the ends:
/// `(1 + 2 cos w + cos 2w) / 4`, `w = 2 pi f / fs` (real: the kernel is symmetric).
pub fn trapezoid5_gain(f: f64, fs: f64) -> f64 {
    let w = 2.0 * std::f64::consts::PI * f / fs;
    (1.0 + 2.0 * w.cos() + (2.0 * w).cos()) / 4.0
}

/// Applies the sliding five-point trapezoidal filter to `x` (any unit; same unit out).
pub fn trapezoid5(x: &[f64]) -> Vec<f64> {
    let n = x.len() as isize;
    (0..n)
        .map(|i| {
            let (mut sum, mut weight) = (0.0, 0.0);
            for (j, w) in TRAPEZOID5.iter().enumerate() {
                let k = i + j as isize - 2;
                if (0..n).contains(&k) {
                    sum += w * x[k as usize];
                    weight += w;
                }
            }
            sum / weight
        })
        .collect()
}
