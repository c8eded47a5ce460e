//! The paper's single-sided amplitude spectrum of the bed pressure drop,
//! `|P| = 2 |FFT(DP - mean(DP))| / (Fs T)`, and its peak, the bubbling frequency.

use rustfft::{num_complex::Complex, FftPlanner};

/// A single-sided amplitude spectrum.
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum {
    /// Frequencies `k Fs / N` (Hz), k = 0 ..= N/2.
    pub frequency: Vec<f64>,
    /// Amplitude at each frequency (the signal's unit, Pa for the pressure drop).
    pub amplitude: Vec<f64>,
}

/// The single-sided amplitude spectrum of `x` sampled at `fs` (Hz): the mean of `x` is removed,
/// then `|P_k| = 2 |X_k| / N` for k = 0 ..= N/2 with `X = FFT(x)` (unnormalised, as MATLAB's
/// `fft`) and `N = Fs T` the number of samples. As in the paper the factor 2 is applied at every
/// bin (so a sinusoid of amplitude A on a bin reads A; the Nyquist bin, when N is even, reads
/// twice its two-sided value).
pub fn amplitude_spectrum(x: &[f64], fs: f64) -> Spectrum {
    let n = x.len();
    if n == 0 {
        return Spectrum {
            frequency: Vec::new(),
            amplitude: Vec::new(),
        };
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    let mut buf: Vec<Complex<f64>> = x.iter().map(|&v| Complex::new(v - mean, 0.0)).collect();
    FftPlanner::new().plan_fft_forward(n).process(&mut buf);
    let bins = n / 2 + 1;
    Spectrum {
        frequency: (0..bins).map(|k| k as f64 * fs / n as f64).collect(),
        amplitude: buf[..bins]
            .iter()
            .map(|c| 2.0 * c.norm() / n as f64)
            .collect(),
    }
}

/// The frequency (Hz) of the spectrum's largest amplitude among the bins with `f > 0` and
/// `f >= f_min` (Hz); `None` when no bin qualifies. The bin at f = 0 is always excluded (it is
/// zero after the mean removal); `f_min` is an optional further lower cut-off (0 for none).
pub fn peak_frequency(spectrum: &Spectrum, f_min: f64) -> Option<f64> {
    spectrum
        .frequency
        .iter()
        .zip(&spectrum.amplitude)
        .filter(|(&f, _)| f > 0.0 && f >= f_min)
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map(|(&f, _)| f)
}
