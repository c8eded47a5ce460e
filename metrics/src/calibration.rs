//! The drag-calibration fit: a straight line `U_mf = a + b p` through the minimum fluidization
//! velocities (m/s) that coupled runs measured at a few values p of a drag model's tuning
//! parameter (the paper: Wen-Yu's artificial sphericity, Syamlal-O'Brien's c1), and the
//! parameter at which the line meets the measured U_mf.
//!
//! Fit: ordinary least squares on the design matrix `X = [1, p]`, solved by nalgebra's SVD.
//! With `s^2 = RSS / (n - 2)` the parameter covariance is `s^2 (X^T X)^-1`, i.e.
//! `se(b) = s / sqrt(Sxx)`, `se(a) = s sqrt(1/n + pbar^2 / Sxx)`,
//! `cov(a, b) = -s^2 pbar / Sxx` with `Sxx = sum (p - pbar)^2`.
//!
//! Inversion at a target `U*` (m/s, with its own standard error `se(U*)`, 0 for an exact
//! target): `p* = (U* - a) / b`. First-order propagation (delta method) with
//! `dp*/da = -1/b`, `dp*/db = -p*/b`, `dp*/dU* = 1/b` gives
//!
//! `se(p*)^2 = [var(a) + p*^2 var(b) + 2 p* cov(a, b) + se(U*)^2] / b^2
//!           = [s^2 (1/n + (p* - pbar)^2 / Sxx) + se(U*)^2] / b^2`.

use crate::plot::{draw_error, ensure_font, titled_chart, white_canvas, PlotError, FONT_FAMILY};
use nalgebra::{DMatrix, DVector};
use plotters::prelude::*;
use std::path::Path;

/// Why a calibration fit or inversion is impossible.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CalibrationError {
    /// Fewer than three points (a line with a residual standard error needs n - 2 >= 1).
    #[error("the calibration fit needs at least 3 (param, U_mf) points, got {0}")]
    TooFewPoints(usize),
    /// The two columns differ in length.
    #[error("{params} params but {umf} U_mf values: one U_mf per param is needed")]
    LengthMismatch {
        /// Number of params.
        params: usize,
        /// Number of U_mf values.
        umf: usize,
    },
    /// A value is NaN or infinite.
    #[error("{column}[{index}] = {value} is not finite")]
    NotFinite {
        /// `param` or `umf`.
        column: &'static str,
        /// Its index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// All params are equal: the slope is undetermined.
    #[error("all params equal {0}: the slope of U_mf against param is undetermined (need at least two distinct params)")]
    DegenerateParams(f64),
    /// The fitted slope is zero (to rounding): the line never reaches the target.
    #[error(
        "the fitted slope is 0: U_mf does not depend on the param, no param reaches U_mf = {0} m/s"
    )]
    ZeroSlope(f64),
}

/// A fitted line `U_mf = intercept + slope * param` with its standard errors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearFit {
    /// a (m/s).
    pub intercept: f64,
    /// b (m/s per unit of param).
    pub slope: f64,
    /// Standard error of a (m/s).
    pub intercept_se: f64,
    /// Standard error of b (m/s per unit of param).
    pub slope_se: f64,
    /// Covariance of a and b ((m/s)^2 per unit of param).
    pub cov_intercept_slope: f64,
    /// Residual standard error `s = sqrt(RSS / (n - 2))` (m/s).
    pub residual_se: f64,
    /// Number of points.
    pub n: usize,
    /// Mean of the params.
    pub param_mean: f64,
    /// `Sxx = sum (param - mean)^2`.
    pub sxx: f64,
}

/// The param at which the fitted line reaches a target U_mf.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inversion {
    /// `p* = (U* - a) / b`.
    pub param: f64,
    /// Its standard error by first-order propagation (module documentation).
    pub param_se: f64,
}

/// Fits `U_mf = a + b param` by least squares.
///
/// # Errors
/// [`CalibrationError`] for fewer than 3 points, unequal lengths, non-finite values or all
/// params equal.
pub fn fit_line(params: &[f64], umf: &[f64]) -> Result<LinearFit, CalibrationError> {
    if params.len() != umf.len() {
        return Err(CalibrationError::LengthMismatch {
            params: params.len(),
            umf: umf.len(),
        });
    }
    let n = params.len();
    if n < 3 {
        return Err(CalibrationError::TooFewPoints(n));
    }
    for (column, values) in [("param", params), ("umf", umf)] {
        if let Some((index, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(CalibrationError::NotFinite {
                column,
                index,
                value,
            });
        }
    }
    let param_mean = params.iter().sum::<f64>() / n as f64;
    let sxx: f64 = params.iter().map(|p| (p - param_mean).powi(2)).sum();
    if params.iter().all(|&p| p == params[0]) || sxx == 0.0 {
        return Err(CalibrationError::DegenerateParams(params[0]));
    }
    let x = DMatrix::from_fn(n, 2, |i, j| if j == 0 { 1.0 } else { params[i] });
    let y = DVector::from_column_slice(umf);
    let svd = x.clone().svd(true, true);
    let beta = svd
        .solve(&y, 0.0)
        .expect("SVD with both factors computed solves");
    let rss = (&x * &beta - &y).norm_squared();
    let s2 = rss / (n - 2) as f64;
    // (X^T X)^-1 = V diag(1/sigma^2) V^T
    let v_t = svd.v_t.as_ref().expect("V^T was computed");
    let inv_sigma2 = DMatrix::from_diagonal(&svd.singular_values.map(|s| 1.0 / (s * s)));
    let xtx_inv = v_t.transpose() * inv_sigma2 * v_t;
    Ok(LinearFit {
        intercept: beta[0],
        slope: beta[1],
        intercept_se: (s2 * xtx_inv[(0, 0)]).sqrt(),
        slope_se: (s2 * xtx_inv[(1, 1)]).sqrt(),
        cov_intercept_slope: s2 * xtx_inv[(0, 1)],
        residual_se: s2.sqrt(),
        n,
        param_mean,
        sxx,
    })
}

impl LinearFit {
    /// The fitted U_mf (m/s) at `param`.
    pub fn predict(&self, param: f64) -> f64 {
        self.intercept + self.slope * param
    }

    /// The param at which the line reaches `target` U_mf (m/s), whose own standard error is
    /// `target_se` (m/s; 0 for an exact target), with its propagated standard error.
    ///
    /// # Errors
    /// [`CalibrationError::ZeroSlope`] when the slope is zero to rounding: the line's change
    /// over the params' spread, `|b| sqrt(Sxx)`, is at most 1e-12 of the mean fitted U_mf.
    pub fn invert(&self, target: f64, target_se: f64) -> Result<Inversion, CalibrationError> {
        let spread = self.slope.abs() * self.sxx.sqrt();
        if spread <= 1e-12 * self.predict(self.param_mean).abs() || spread == 0.0 {
            return Err(CalibrationError::ZeroSlope(target));
        }
        let b = self.slope;
        let param = (target - self.intercept) / b;
        let var = self.intercept_se.powi(2)
            + param * param * self.slope_se.powi(2)
            + 2.0 * param * self.cov_intercept_slope
            + target_se * target_se;
        Ok(Inversion {
            param,
            param_se: var.max(0.0).sqrt() / b.abs(),
        })
    }
}

/// What the calibration figure shows.
#[derive(Debug, Clone, Copy)]
pub struct CalibrationFigure<'a> {
    /// The params of the runs.
    pub params: &'a [f64],
    /// Their measured U_mf (m/s).
    pub umf: &'a [f64],
    /// The fit through them.
    pub fit: &'a LinearFit,
    /// The measured U_mf to calibrate to (m/s): a horizontal line.
    pub target: f64,
    /// Half-width of the measurement's band (m/s): dashed lines at target +- this.
    pub band_half_width: f64,
    /// The param's axis label, with its unit (e.g. "sphericity Psi (-)").
    pub param_label: &'a str,
    /// The figure's title.
    pub title: &'a str,
}

/// Draws the calibration figure to the PNG `path`: the points, the fitted line, the target
/// U_mf as a horizontal line with dashed lines at target +- band half-width, and a marker at the
/// calibrated param where the line meets the target.
///
/// # Errors
/// [`PlotError`] when the font is missing or plotters cannot draw or write the file.
pub fn calibration_figure(path: &Path, fig: &CalibrationFigure) -> Result<(), PlotError> {
    ensure_font()?;
    let err = draw_error(path);
    let p_star = fig.fit.invert(fig.target, 0.0).ok().map(|i| i.param);
    let xs = fig.params.iter().copied().chain(p_star);
    let (x_lo, x_hi) = padded_range(xs);
    let band = fig.band_half_width.abs();
    let ys = fig.umf.iter().copied().chain([
        fig.target - band,
        fig.target + band,
        fig.fit.predict(x_lo),
        fig.fit.predict(x_hi),
    ]);
    let (y_lo, y_hi) = padded_range(ys);
    let root = white_canvas(path, (800, 600))?;
    let mut chart = titled_chart(&root, fig.title)
        .build_cartesian_2d(x_lo..x_hi, y_lo..y_hi)
        .map_err(&err)?;
    chart
        .configure_mesh()
        .x_desc(fig.param_label)
        .y_desc("minimum fluidization velocity U_mf (m/s)")
        .label_style((FONT_FAMILY, 14))
        .draw()
        .map_err(&err)?;
    let grey = RGBColor(90, 90, 90);
    chart
        .draw_series(LineSeries::new(
            [(x_lo, fig.target), (x_hi, fig.target)],
            BLACK.stroke_width(2),
        ))
        .map_err(&err)?;
    for y in [fig.target - band, fig.target + band] {
        chart
            .draw_series(DashedLineSeries::new(
                [(x_lo, y), (x_hi, y)],
                8,
                6,
                grey.stroke_width(1),
            ))
            .map_err(&err)?;
    }
    chart
        .draw_series(LineSeries::new(
            [(x_lo, fig.fit.predict(x_lo)), (x_hi, fig.fit.predict(x_hi))],
            BLUE.stroke_width(2),
        ))
        .map_err(&err)?;
    chart
        .draw_series(
            fig.params
                .iter()
                .zip(fig.umf)
                .map(|(&p, &u)| Circle::new((p, u), 5, BLUE.filled())),
        )
        .map_err(&err)?;
    if let Some(p) = p_star {
        chart
            .draw_series([EmptyElement::at((p, fig.target))
                + Cross::new((0, 0), 7, RED.stroke_width(2))
                + Text::new(
                    format!("calibrated: {p:.4}"),
                    (10, 10),
                    (FONT_FAMILY, 15).into_font().color(&RED),
                )])
            .map_err(&err)?;
    }
    root.present().map_err(&err)?;
    Ok(())
}

/// The range of `values` padded by 8 % each side (a unit range around a single value).
fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(v), h.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo {
        0.08 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1.0)
    };
    (lo - pad, hi + pad)
}
