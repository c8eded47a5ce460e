//! Dominant frequency of a pressure signal (the bubbling frequency of a fluidized bed): the
//! signal is resampled to a uniform step, split into Hann-windowed half-overlapping segments
//! (Welch's method), each zero-padded and transformed with rustfft, the power spectra
//! averaged, and the peak inside a band refined by a parabola through the three largest bins
//! of the log power.

use rustfft::{num_complex::Complex, FftPlanner};

/// Welch estimate of a signal's power spectrum.
pub struct Spectrum {
    /// Frequencies of the bins (Hz).
    pub freq: Vec<f64>,
    /// Averaged power per bin (arbitrary units).
    pub power: Vec<f64>,
    /// Segments averaged.
    pub segments: usize,
}

/// Linear interpolation of (t, v) samples (t increasing) at uniform times t0 + i dt.
fn resample(s: &[(f64, f64)], t0: f64, t1: f64, dt: f64) -> Vec<f64> {
    let n = ((t1 - t0) / dt).floor() as usize;
    let mut k = 0;
    (0..n)
        .map(|i| {
            let t = t0 + i as f64 * dt;
            while k + 2 < s.len() && s[k + 1].0 < t {
                k += 1;
            }
            let (a, b) = (s[k], s[k + 1]);
            let w = ((t - a.0) / (b.0 - a.0)).clamp(0.0, 1.0);
            a.1 + w * (b.1 - a.1)
        })
        .collect()
}

/// Welch power spectrum of `s` over [t0, t1] (s), resampled at `dt` (s), segments of
/// `segment` seconds overlapping by half, each zero-padded to 8x its length.
pub fn welch(s: &[(f64, f64)], t0: f64, t1: f64, dt: f64, segment: f64) -> Spectrum {
    let x = resample(s, t0, t1, dt);
    let len = (segment / dt).round() as usize;
    assert!(
        len >= 8 && len <= x.len(),
        "segment {segment} s does not fit [{t0}, {t1}]"
    );
    let padded = 8 * len;
    let fft = FftPlanner::<f64>::new().plan_fft_forward(padded);
    let hann: Vec<f64> = (0..len)
        .map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / (len - 1) as f64).cos())
        .collect();
    let mut power = vec![0.0; padded / 2];
    let mut segments = 0;
    let mut start = 0;
    while start + len <= x.len() {
        let seg = &x[start..start + len];
        let mean = seg.iter().sum::<f64>() / len as f64;
        let mut buf: Vec<Complex<f64>> = (0..padded)
            .map(|i| {
                let v = if i < len {
                    (seg[i] - mean) * hann[i]
                } else {
                    0.0
                };
                Complex::new(v, 0.0)
            })
            .collect();
        fft.process(&mut buf);
        for (p, c) in power.iter_mut().zip(&buf) {
            *p += c.norm_sqr();
        }
        segments += 1;
        start += len / 2;
    }
    let df = 1.0 / (padded as f64 * dt);
    Spectrum {
        freq: (0..padded / 2).map(|i| i as f64 * df).collect(),
        power: power.iter().map(|p| p / segments as f64).collect(),
        segments,
    }
}

impl Spectrum {
    /// Frequency (Hz) of the largest power in [f_lo, f_hi], refined by a parabola through the
    /// log power of the peak bin and its neighbours.
    pub fn peak(&self, f_lo: f64, f_hi: f64) -> f64 {
        let (k, _) = self
            .freq
            .iter()
            .zip(&self.power)
            .enumerate()
            .filter(|(_, (f, _))| **f >= f_lo && **f <= f_hi)
            .map(|(i, (_, p))| (i, *p))
            .fold((0, f64::MIN), |a, b| if b.1 > a.1 { b } else { a });
        assert!(k > 0 && k + 1 < self.power.len(), "no peak inside the band");
        let (a, b, c) = (
            self.power[k - 1].ln(),
            self.power[k].ln(),
            self.power[k + 1].ln(),
        );
        let shift = 0.5 * (a - c) / (a - 2.0 * b + c);
        self.freq[k] + shift.clamp(-0.5, 0.5) * (self.freq[1] - self.freq[0])
    }

    /// Power-weighted mean frequency (Hz) over [f_lo, f_hi].
    pub fn centroid(&self, f_lo: f64, f_hi: f64) -> f64 {
        let (mut num, mut den) = (0.0, 0.0);
        for (f, p) in self.freq.iter().zip(&self.power) {
            if *f >= f_lo && *f <= f_hi {
                num += f * p;
                den += p;
            }
        }
        num / den
    }
}
