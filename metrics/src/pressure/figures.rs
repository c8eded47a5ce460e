//! The bed pressure figures: the amplitude spectrum with its peak marked, and the
//! autocorrelation with a vertical line at the bubbling period `1 / f_bub`.

use super::PressureStats;
use crate::plot::{draw_error, ensure_font, titled_chart, white_canvas, PlotError, FONT_FAMILY};
use plotters::prelude::*;
use std::path::Path;

/// Figure size (pixels).
const SIZE: (u32, u32) = (900, 560);

/// Draws the single-sided amplitude spectrum (|P| in Pa against f in Hz, 0 to Fs/2) to the PNG
/// `path`, with the bubbling-frequency peak marked and labelled.
///
/// # Errors
/// [`PlotError`] when the font is missing or plotters cannot draw or write the file.
pub fn spectrum_figure(path: &Path, stats: &PressureStats) -> Result<(), PlotError> {
    ensure_font()?;
    let err = draw_error(path);
    let s = &stats.spectrum;
    let f_max = s.frequency.last().copied().unwrap_or(1.0).max(1e-9);
    let a_max = s.amplitude.iter().copied().fold(0.0, f64::max).max(1e-12) * 1.15;
    let root = white_canvas(path, SIZE)?;
    let mut chart = titled_chart(
        &root,
        "Single-sided amplitude spectrum of the bed pressure drop (filtered)",
    )
    .build_cartesian_2d(0.0..f_max, 0.0..a_max)
    .map_err(&err)?;
    chart
        .configure_mesh()
        .x_desc("frequency f (Hz)")
        .y_desc("amplitude |P| (Pa)")
        .label_style((FONT_FAMILY, 14))
        .draw()
        .map_err(&err)?;
    chart
        .draw_series(LineSeries::new(
            s.frequency.iter().copied().zip(s.amplitude.iter().copied()),
            &BLACK,
        ))
        .map_err(&err)?;
    if let Some(k) = s.frequency.iter().position(|&f| f == stats.f_bub) {
        let peak = (s.frequency[k], s.amplitude[k]);
        chart
            .draw_series([EmptyElement::at(peak)
                + Circle::new((0, 0), 6, RED.stroke_width(2))
                + Text::new(
                    format!("f_bub = {:.3} Hz", peak.0),
                    (10, -10),
                    (FONT_FAMILY, 15).into_font().color(&RED),
                )])
            .map_err(&err)?;
    }
    root.present().map_err(&err)?;
    Ok(())
}

/// Draws the autocorrelation R (dimensionless) against the lag tau (s) to the PNG `path`, with a
/// grey vertical line at the bubbling period `1 / f_bub` (when finite and within the lags).
///
/// # Errors
/// [`PlotError`] when the font is missing or plotters cannot draw or write the file.
pub fn acf_figure(path: &Path, stats: &PressureStats) -> Result<(), PlotError> {
    ensure_font()?;
    let err = draw_error(path);
    let a = &stats.acf;
    let lag_max = a.lag_s.last().copied().unwrap_or(1.0).max(1e-9);
    let root = white_canvas(path, SIZE)?;
    let mut chart = titled_chart(&root, "Autocorrelation of the bed pressure drop")
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..lag_max, -1.05..1.05)
        .map_err(&err)?;
    chart
        .configure_mesh()
        .x_desc("time lag tau (s)")
        .y_desc("autocorrelation R (-)")
        .label_style((FONT_FAMILY, 14))
        .draw()
        .map_err(&err)?;
    let tau_bub = 1.0 / stats.f_bub;
    if tau_bub.is_finite() && tau_bub <= lag_max {
        chart
            .draw_series(LineSeries::new(
                [(tau_bub, -1.05), (tau_bub, 1.05)],
                RGBColor(150, 150, 150).stroke_width(2),
            ))
            .map_err(&err)?
            .label(format!("1 / f_bub = {tau_bub:.3} s"))
            .legend(|(x, y)| {
                PathElement::new(
                    [(x, y), (x + 20, y)],
                    RGBColor(150, 150, 150).stroke_width(2),
                )
            });
    }
    chart
        .draw_series(LineSeries::new(
            a.lag_s
                .iter()
                .copied()
                .zip(a.r.iter().copied())
                .filter(|p| p.1.is_finite()),
            &BLACK,
        ))
        .map_err(&err)?;
    chart
        .configure_series_labels()
        .label_font((FONT_FAMILY, 14))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(&err)?;
    root.present().map_err(&err)?;
    Ok(())
}
