//! The drag-calibration line fit against the textbook least-squares formulas: an exact line,
//! seeded noisy lines (Monte Carlo spread against the analytic standard errors), the inversion
//! at a target U_mf, bad input and the figure.

use approx::assert_relative_eq;
use metrics::calibration::{calibration_figure, fit_line, CalibrationError, CalibrationFigure};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// Params like a sphericity scan: 8 values from 0.9 to 1.25.
fn params() -> Vec<f64> {
    (0..8).map(|i| 0.9 + 0.05 * i as f64).collect()
}

/// `Sxx = sum (p - mean)^2`, written out here.
fn sxx(p: &[f64]) -> f64 {
    let m = p.iter().sum::<f64>() / p.len() as f64;
    p.iter().map(|x| (x - m).powi(2)).sum()
}

#[test]
fn an_exact_line_is_fitted_exactly() {
    let (a, b) = (0.2, 0.3);
    let p = params();
    let u: Vec<f64> = p.iter().map(|x| a + b * x).collect();
    let fit = fit_line(&p, &u).unwrap();
    // data with no noise: only rounding of O(1) numbers remains
    assert!(
        approx::abs_diff_eq!(fit.intercept, a, epsilon = 1e-12),
        "{}",
        fit.intercept
    );
    assert!(
        approx::abs_diff_eq!(fit.slope, b, epsilon = 1e-12),
        "{}",
        fit.slope
    );
    assert!(fit.residual_se < 1e-12 && fit.slope_se < 1e-12 && fit.intercept_se < 1e-12);
    // the param of U_mf = 0.5325: (0.5325 - a) / b, exact for an exact line
    let inv = fit.invert(0.5325, 0.0).unwrap();
    assert!(approx::abs_diff_eq!(
        inv.param,
        (0.5325 - a) / b,
        epsilon = 1e-12
    ));
    assert!(inv.param_se < 1e-10);
}

#[test]
fn noisy_lines_recover_the_line_with_the_analytic_standard_errors() {
    let (a, b, sigma) = (0.2, 0.3, 0.004);
    let p = params();
    let n = p.len() as f64;
    let pbar = p.iter().sum::<f64>() / n;
    let sxx = sxx(&p);
    let target = 0.5325;
    let p_star = (target - a) / b;
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let noise = Normal::new(0.0, sigma).unwrap();
    let trials = 4000;
    let (mut slopes, mut intercepts, mut inverted) = (Vec::new(), Vec::new(), Vec::new());
    for trial in 0..trials {
        let u: Vec<f64> = p
            .iter()
            .map(|x| a + b * x + noise.sample(&mut rng))
            .collect();
        let fit = fit_line(&p, &u).unwrap();
        // the reported standard errors are the textbook ones built from this fit's residuals:
        // s = sqrt(RSS/(n-2)), se(b) = s/sqrt(Sxx), se(a) = s sqrt(1/n + pbar^2/Sxx)
        // (same quantities, different arithmetic: 1e-9 relative)
        let rss: f64 = p
            .iter()
            .zip(&u)
            .map(|(x, y)| (y - fit.intercept - fit.slope * x).powi(2))
            .sum();
        let s = (rss / (n - 2.0)).sqrt();
        assert_relative_eq!(fit.slope_se, s / sxx.sqrt(), max_relative = 1e-9);
        assert_relative_eq!(
            fit.intercept_se,
            s * (1.0 / n + pbar * pbar / sxx).sqrt(),
            max_relative = 1e-9
        );
        let inv = fit.invert(target, 0.0).unwrap();
        let se_formula = s / fit.slope.abs() * (1.0 / n + (inv.param - pbar).powi(2) / sxx).sqrt();
        assert_relative_eq!(inv.param_se, se_formula, max_relative = 1e-9);
        if trial == 0 {
            // one draw: within 4 of its own standard errors of the truth
            assert!(approx::abs_diff_eq!(
                fit.slope,
                b,
                epsilon = 4.0 * fit.slope_se
            ));
            assert!(approx::abs_diff_eq!(
                fit.intercept,
                a,
                epsilon = 4.0 * fit.intercept_se
            ));
            assert!(approx::abs_diff_eq!(
                inv.param,
                p_star,
                epsilon = 4.0 * inv.param_se
            ));
        }
        slopes.push(fit.slope);
        intercepts.push(fit.intercept);
        inverted.push(inv.param);
    }
    let mean_sd = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        let sd = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt();
        (m, sd)
    };
    // Over M trials, a mean is within 4 sd/sqrt(M) of its expectation and a standard deviation
    // within 4/sqrt(2(M-1)) (relative) of the true one (normal errors).
    let m = trials as f64;
    let sd_tol = 4.0 / (2.0 * (m - 1.0)).sqrt();
    let se_b = sigma / sxx.sqrt();
    let se_a = sigma * (1.0 / n + pbar * pbar / sxx).sqrt();
    let (mb, sdb) = mean_sd(&slopes);
    let (ma, sda) = mean_sd(&intercepts);
    assert!(
        approx::abs_diff_eq!(mb, b, epsilon = 4.0 * se_b / m.sqrt()),
        "slope mean {mb}"
    );
    assert!(
        approx::abs_diff_eq!(ma, a, epsilon = 4.0 * se_a / m.sqrt()),
        "intercept mean {ma}"
    );
    assert_relative_eq!(sdb, se_b, max_relative = sd_tol);
    assert_relative_eq!(sda, se_a, max_relative = sd_tol);
    // The inverted param p* = pbar + (U* - ybar)/b_hat against the delta-method formula at the
    // true line. Second order, E[1/b_hat] = (1 + (se_b/b)^2)/b biases the mean by
    // (p* - pbar)(se_b/b)^2 and the spread by ~ (se_b/b)^2 relative (se_b/b ~ 0.04 here):
    // both allowed twice over on top of the sampling tolerances.
    let rel2 = (se_b / b).powi(2);
    let se_p = sigma / b * (1.0 / n + (p_star - pbar).powi(2) / sxx).sqrt();
    let (mp, sdp) = mean_sd(&inverted);
    assert!(approx::abs_diff_eq!(
        mp,
        p_star,
        epsilon = 4.0 * se_p / m.sqrt() + 2.0 * (p_star - pbar).abs() * rel2
    ));
    assert_relative_eq!(sdp, se_p, max_relative = sd_tol + 2.0 * rel2);
}

#[test]
fn the_target_uncertainty_adds_in_quadrature() {
    let p = params();
    let u: Vec<f64> = p.iter().map(|x| 0.2 + 0.3 * x).collect();
    let fit = fit_line(&p, &u).unwrap();
    // exact line: only the target's own standard error remains, divided by |b|
    let inv = fit.invert(0.5325, 0.0254).unwrap();
    assert!(approx::abs_diff_eq!(
        inv.param_se,
        0.0254 / 0.3,
        epsilon = 1e-10
    ));
}

#[test]
fn bad_input_is_refused() {
    assert_eq!(
        fit_line(&[0.4, 0.5], &[0.5, 0.6]),
        Err(CalibrationError::TooFewPoints(2))
    );
    assert_eq!(
        fit_line(&[0.5, 0.5, 0.5], &[0.5, 0.6, 0.7]),
        Err(CalibrationError::DegenerateParams(0.5))
    );
    assert!(matches!(
        fit_line(&[0.4, 0.5, 0.6], &[0.5, f64::NAN, 0.7]),
        Err(CalibrationError::NotFinite {
            column: "umf",
            index: 1,
            ..
        })
    ));
    assert!(matches!(
        fit_line(&[0.4, 0.5, 0.6], &[0.5, 0.6]),
        Err(CalibrationError::LengthMismatch { .. })
    ));
    let flat = fit_line(&[0.4, 0.5, 0.6], &[0.5, 0.5, 0.5]).unwrap();
    assert!(matches!(
        flat.invert(0.5325, 0.0),
        Err(CalibrationError::ZeroSlope(_))
    ));
    let msg = CalibrationError::TooFewPoints(2).to_string();
    assert!(msg.contains("at least 3") && msg.contains("got 2"), "{msg}");
}

#[test]
fn the_figure_is_a_real_png() {
    let p = [1.0, 1.1, 1.2, 1.3];
    let u = [0.47, 0.51, 0.555, 0.59];
    let fit = fit_line(&p, &u).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("calibration.png");
    let fig = CalibrationFigure {
        params: &p,
        umf: &u,
        fit: &fit,
        target: 0.5325,
        band_half_width: 0.0254,
        param_label: "sphericity Psi (-)",
        title: "Wen-Yu drag calibration",
    };
    calibration_figure(&path, &fig).unwrap();
    let img = image::open(&path).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (800, 600));
    // drawn, not blank: axes, labels, points and lines ink well over 2000 pixels
    let inked = img.pixels().filter(|p| p.0 != [255, 255, 255]).count();
    assert!(inked > 2000, "{inked} non-white pixels");
}
