//! Bed pressure statistics on synthetic records whose answers are known analytically:
//! a sinusoid plus seeded white Gaussian noise, pure sinusoids, piecewise-constant segments,
//! and malformed records.

use approx::assert_relative_eq;
use metrics::pressure::filter::trapezoid5;
use metrics::pressure::segments::t975;
use metrics::pressure::{
    figures, parse_record, pressure_stats, PressureConfig, PressureError, PressureRecord,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use std::f64::consts::PI;

const FS: f64 = 100.0; // the paper's DAQ rate (Hz)
const T: f64 = 30.0; // the paper's record length (s)

/// `dp0 + a sin(2 pi f t) + noise(sigma)` sampled at FS for T seconds.
fn record(dp0: f64, a: f64, f: f64, sigma: f64, seed: u64) -> PressureRecord {
    let n = (FS * T).round() as usize;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let noise = Normal::new(0.0, sigma).unwrap();
    let t: Vec<f64> = (0..n).map(|i| i as f64 / FS).collect();
    let dp = t
        .iter()
        .map(|&t| {
            let e = if sigma > 0.0 {
                noise.sample(&mut rng)
            } else {
                0.0
            };
            dp0 + a * (2.0 * PI * f * t).sin() + e
        })
        .collect();
    PressureRecord { t, dp, fs: FS }
}

/// The five-point trapezoidal kernel (1,2,2,2,1)/8's transfer function, written out here from
/// its definition: `H(w) = sum_j h_j e^{-i w j}` over j = -2..=2, real because h is symmetric:
/// `(2 cos 2w + 4 cos w + 2) / 8`, `w = 2 pi f / Fs`.
fn kernel_gain(f: f64) -> f64 {
    let w = 2.0 * PI * f / FS;
    (2.0 * (2.0 * w).cos() + 4.0 * w.cos() + 2.0) / 8.0
}

#[test]
fn sinusoid_plus_noise_gives_its_mean_std_frequency_and_amplitude() {
    // 1.5 Hz: 9 whole periods per 6 s segment and 45 over the record (a spectral bin), so the
    // sinusoid contributes exactly 0 to each segment mean and exactly A^2/2 to its variance.
    let (dp0, a, f, sigma) = (3563.3, 20.0, 1.5, 5.0);
    let stats = pressure_stats(&record(dp0, a, f, sigma, 7), &PressureConfig::default()).unwrap();
    let n = FS * T;
    assert_eq!(stats.segments, 5);
    // Mean of equal segments' means = mean of all N samples = dp0 + noise mean, whose standard
    // error is sigma/sqrt(N); 4 standard errors (two-sided p ~ 6e-5).
    assert!(approx::abs_diff_eq!(
        stats.dp_mean,
        dp0,
        epsilon = 4.0 * sigma / n.sqrt()
    ));
    // Each segment's sample variance of s_i + e_i has variance (2 sigma^4 + 4 sigma^2 A^2/2)/n
    // (noise variance term and the sinusoid-noise cross term), so the standard deviation S has
    // standard error sqrt(that)/(2S), reduced by sqrt(5) over the segments: 4 standard errors.
    // The expected sample variance is A^2/2 n/(n-1) + sigma^2: the sinusoid's n values have
    // mean exactly 0, so dividing by n-1 inflates their A^2/2 by n/(n-1) (0.17 % here).
    let n_seg = FS * 6.0;
    let s_true = (a * a / 2.0 * n_seg / (n_seg - 1.0) + sigma * sigma).sqrt();
    let se_std = ((2.0 * sigma.powi(4) + 2.0 * sigma * sigma * a * a) / n_seg).sqrt()
        / (2.0 * s_true)
        / 5f64.sqrt();
    assert!(
        approx::abs_diff_eq!(stats.dp_std, s_true, epsilon = 4.0 * se_std),
        "dp_std {} vs {s_true} (4 SE = {})",
        stats.dp_std,
        4.0 * se_std
    );
    // On a bin the peak is that bin exactly (the noise floor 2 sigma/sqrt(N) ~ 0.18 Pa is far
    // below the ~20 Pa line).
    assert_relative_eq!(stats.f_bub, f, max_relative = 1e-12);
    // The peak amplitude is A |H(f)| plus the noise's component in that bin: its amplitude has
    // standard deviation <= 2 sigma |H| / sqrt(N) (4 of them allowed), plus the filter's
    // renormalised ends: 4 samples each off by < 2A, each weighing 2/N in the amplitude.
    let k = stats
        .spectrum
        .frequency
        .iter()
        .position(|&x| (x - f).abs() < 1e-9)
        .unwrap();
    let tol = 4.0 * 2.0 * sigma / n.sqrt() + 4.0 * 2.0 * a * 2.0 / n;
    assert!(approx::abs_diff_eq!(
        stats.spectrum.amplitude[k],
        a * kernel_gain(f),
        epsilon = tol
    ));
}

#[test]
fn off_bin_bubbling_frequency_is_found_within_one_bin() {
    // The paper's f_bub = 1.566 Hz lies between bins of the 24 s record left after discarding
    // 6 s (bin width 1/24 Hz); the peak must be a neighbouring bin.
    let config = PressureConfig {
        discard_s: 6.0,
        ..PressureConfig::default()
    };
    let stats = pressure_stats(&record(3680.6, 30.0, 1.566, 8.0, 11), &config).unwrap();
    assert_eq!(stats.segments, 4);
    assert_eq!(stats.samples, 2400);
    let bin = FS / stats.samples as f64;
    assert!(
        approx::abs_diff_eq!(stats.f_bub, 1.566, epsilon = bin),
        "f_bub = {}",
        stats.f_bub
    );
}

#[test]
fn spectrum_of_a_filtered_tone_reads_the_kernel_gain() {
    // Noise-free tones on bins: 1.5 Hz (A1 = 10 Pa) and 20 Hz (A2 = 10 Pa), where the kernel's
    // gain is ~0.20, so the filter's transfer function is tested, not just its pass band.
    let (a1, a2) = (10.0, 10.0);
    let mut rec = record(0.0, a1, 1.5, 0.0, 0);
    for (x, t) in rec.dp.iter_mut().zip(&rec.t) {
        *x += a2 * (2.0 * PI * 20.0 * t).sin();
    }
    let stats = pressure_stats(&rec, &PressureConfig::default()).unwrap();
    let n = rec.dp.len() as f64;
    for (f, a) in [(1.5, a1), (20.0, a2)] {
        let k = stats
            .spectrum
            .frequency
            .iter()
            .position(|&x| (x - f).abs() < 1e-9)
            .unwrap();
        // renormalised ends only: 4 samples each off by < 2(A1 + A2), each weighing 2/N
        let tol = 4.0 * 2.0 * (a1 + a2) * 2.0 / n;
        assert!(
            approx::abs_diff_eq!(
                stats.spectrum.amplitude[k],
                a * kernel_gain(f),
                epsilon = tol
            ),
            "{f} Hz: {} vs {}",
            stats.spectrum.amplitude[k],
            a * kernel_gain(f)
        );
    }
    // the kernel's zero at Fs/4 = 25 Hz: a tone there is removed (to rounding) away from the ends
    let tone: Vec<f64> = rec
        .t
        .iter()
        .map(|t| (2.0 * PI * 25.0 * t + 0.3).sin())
        .collect();
    let smooth = trapezoid5(&tone);
    assert!(smooth[2..smooth.len() - 2].iter().all(|v| v.abs() < 1e-12));
    // a constant stays constant, ends included (renormalised weights)
    assert!(trapezoid5(&[4.0; 9])
        .iter()
        .all(|&v| (v - 4.0).abs() < 1e-12));
}

#[test]
fn autocorrelation_of_a_sinusoid_is_its_cosine() {
    let f = 1.5;
    let stats = pressure_stats(&record(100.0, 5.0, f, 0.0, 0), &PressureConfig::default()).unwrap();
    let acf = &stats.acf;
    assert_eq!(acf.lag_s.len(), 1001); // lags 0 ..= 10 s at 100 Hz
    assert_relative_eq!(acf.r[0], 1.0, max_relative = 1e-12);
    // Each partial signal spans L >= T - 10 s = 20 s; the incomplete last period changes its
    // mean, variance and cross sum by at most 1/(2 pi f L) relative each; 3 such terms, rounded
    // up to 2/(pi f L).
    let tol = 2.0 / (PI * f * (T - 10.0));
    for (&tau, &r) in acf.lag_s.iter().zip(&acf.r) {
        assert!(
            approx::abs_diff_eq!(r, (2.0 * PI * f * tau).cos(), epsilon = tol),
            "tau {tau}: R {r} vs cos {}",
            (2.0 * PI * f * tau).cos()
        );
    }
}

#[test]
fn confidence_intervals_follow_the_student_t_table() {
    // Independent table values of t_{0.975, dof} (3 decimals): rounding is < 5e-4 absolute.
    for (dof, table) in [(1, 12.706), (4, 2.776), (24, 2.064)] {
        assert!(
            approx::abs_diff_eq!(t975(dof), table, epsilon = 5e-4),
            "dof {dof}: {}",
            t975(dof)
        );
    }
    // Five 6 s segments at 10 Hz: segment j is c_j +- a_j alternately (60 samples), so its mean
    // is c_j and its sample standard deviation a_j sqrt(60/59).
    let c = [10.0, 12.0, 9.0, 11.0, 13.0];
    let a = [1.0, 2.0, 3.0, 4.0, 5.0];
    let fs = 10.0;
    let dp: Vec<f64> = (0..300)
        .map(|i| c[i / 60] + if i % 2 == 0 { a[i / 60] } else { -a[i / 60] })
        .collect();
    let t = (0..300).map(|i| i as f64 / fs).collect();
    let stats = pressure_stats(&PressureRecord { t, dp, fs }, &PressureConfig::default()).unwrap();
    let sd = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / 5.0;
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / 4.0).sqrt()
    };
    let k = (60.0f64 / 59.0).sqrt();
    // exact sums of small integers: 1e-12; the table's 2.776 is rounded to 4 digits: 2e-4
    assert_relative_eq!(stats.dp_mean, 11.0, max_relative = 1e-12);
    assert_relative_eq!(
        stats.dp_mean_ci95,
        2.776 * sd(&c) / 5f64.sqrt(),
        max_relative = 2e-4
    );
    assert_relative_eq!(stats.dp_std, 3.0 * k, max_relative = 1e-12);
    assert_relative_eq!(
        stats.dp_std_ci95,
        2.776 * sd(&a) * k / 5f64.sqrt(),
        max_relative = 2e-4
    );
    // one segment: no degrees of freedom, the half-widths are NaN
    let one = PressureConfig {
        segment_s: 30.0,
        ..PressureConfig::default()
    };
    let t = (0..300).map(|i| i as f64 / fs).collect();
    let dp = vec![1.0; 300];
    let stats = pressure_stats(&PressureRecord { t, dp, fs }, &one).unwrap();
    assert_eq!(stats.segments, 1);
    assert!(stats.dp_mean_ci95.is_nan() && stats.dp_std_ci95.is_nan());
}

/// `t,dp` CSV text of `n` samples at 100 Hz, each row written by `row(i, t, dp)`.
fn csv_text(n: usize, row: impl Fn(usize, f64, f64) -> String) -> String {
    let mut s = String::from("t,dp\n");
    for i in 0..n {
        let t = i as f64 / FS;
        s += &row(i, t, 3500.0 + (i % 7) as f64);
        s.push('\n');
    }
    s
}

fn parse(text: &str, fs: Option<f64>) -> Result<PressureRecord, PressureError> {
    parse_record(text.as_bytes(), "test.csv", fs)
}

#[test]
fn a_clean_record_parses_with_its_rate() {
    let rec = parse(&csv_text(50, |_, t, dp| format!("{t},{dp}")), Some(100.0)).unwrap();
    assert_eq!(rec.dp.len(), 50);
    assert_relative_eq!(rec.fs, 100.0, max_relative = 1e-12);
    // without --fs the rate is 1 / median step; decimal times are exact to ~1e-15 relative
    let rec = parse(&csv_text(50, |_, t, dp| format!("{t}, {dp}")), None).unwrap();
    assert_relative_eq!(rec.fs, 100.0, max_relative = 1e-9);
}

#[test]
fn bad_records_are_refused_naming_the_problem() {
    // a missing sample (gap): t jumps from 0.29 to 0.31 at data row 31, file line 32
    let gap = csv_text(60, |i, t, dp| {
        if i >= 30 {
            format!("{},{dp}", (i + 1) as f64 / FS)
        } else {
            format!("{t},{dp}")
        }
    });
    let e = parse(&gap, None).unwrap_err();
    assert!(
        matches!(e, PressureError::NonUniform { line: 32, .. }),
        "{e:?}"
    );
    let msg = e.to_string();
    assert!(msg.contains("line 32") && msg.contains("t = 0.31"), "{msg}");

    let e = parse("time,dp\n0,1\n0.01,2\n", None).unwrap_err();
    assert!(matches!(e, PressureError::Header { .. }), "{e:?}");
    assert!(
        e.to_string().contains("`t,dp`") && e.to_string().contains("time,dp"),
        "{e}"
    );
    let e = parse("t,dp,extra\n0,1,2\n0.01,2,3\n", None).unwrap_err();
    assert!(matches!(e, PressureError::Header { .. }), "{e:?}");

    let nan = csv_text(20, |i, t, dp| {
        if i == 5 {
            format!("{t},NaN")
        } else {
            format!("{t},{dp}")
        }
    });
    let e = parse(&nan, None).unwrap_err();
    assert!(
        matches!(
            e,
            PressureError::NotFinite {
                line: 7,
                column: "dp",
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("line 7"), "{e}");

    let junk = csv_text(20, |i, t, dp| {
        if i == 3 {
            format!("{t},12a")
        } else {
            format!("{t},{dp}")
        }
    });
    let e = parse(&junk, None).unwrap_err();
    assert!(
        matches!(
            e,
            PressureError::Field {
                line: 5,
                column: "dp",
                ..
            }
        ),
        "{e:?}"
    );

    let e = parse(&csv_text(20, |_, t, dp| format!("{t},{dp}")), Some(50.0)).unwrap_err();
    assert!(matches!(e, PressureError::Rate { .. }), "{e:?}");
    assert!(e.to_string().contains("50 Hz"), "{e}");

    // 3 s of data cannot fill one 6 s segment
    let short = parse(&csv_text(300, |_, t, dp| format!("{t},{dp}")), None).unwrap();
    let e = pressure_stats(&short, &PressureConfig::default()).unwrap_err();
    assert!(
        matches!(
            e,
            PressureError::TooShort {
                samples: 300,
                needed: 600,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("one segment"), "{e}");
    // a discard longer than the record leaves nothing
    let long_discard = PressureConfig {
        discard_s: 40.0,
        segment_s: 1.0,
        ..PressureConfig::default()
    };
    assert!(matches!(
        pressure_stats(&short, &long_discard),
        Err(PressureError::TooShort { samples: 0, .. })
    ));
    let bad_segment = PressureConfig {
        segment_s: -1.0,
        ..PressureConfig::default()
    };
    assert!(matches!(
        pressure_stats(&short, &bad_segment),
        Err(PressureError::Config {
            name: "segment_s",
            ..
        })
    ));
}

#[test]
fn figures_are_real_pngs() {
    let stats = pressure_stats(
        &record(3563.3, 20.0, 1.566, 5.0, 3),
        &PressureConfig::default(),
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    type Draw = fn(
        &std::path::Path,
        &metrics::pressure::PressureStats,
    ) -> Result<(), metrics::plot::PlotError>;
    let figures: [(&str, Draw); 2] = [
        ("spectrum.png", figures::spectrum_figure),
        ("acf.png", figures::acf_figure),
    ];
    for (name, draw) in figures {
        let path = dir.path().join(name);
        draw(&path, &stats).unwrap();
        let img = image::open(&path).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (900, 560));
        // drawn, not blank: axes, labels and the curve ink well over 2000 pixels
        let inked = img.pixels().filter(|p| p.0 != [255, 255, 255]).count();
        assert!(inked > 2000, "{name}: {inked} non-white pixels");
    }
}
