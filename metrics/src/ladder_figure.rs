//! The fidelity ladder's figure: every variant's relative error per metric against its cost per
//! simulated second (both axes logarithmic), each variant's worst error over the chosen metrics
//! with the Pareto front through them, the reference's cost as a vertical line and the noise
//! floor (the two reference seeds' relative difference per metric) as dashed horizontal lines.

use crate::ladder::{pareto_front, worst_error, LadderRow};
use crate::plot::{draw_error, ensure_font, titled_chart, white_canvas, PlotError, FONT_FAMILY};
use plotters::prelude::*;
use std::path::Path;

/// What the figure shows.
pub struct LadderFigure<'a> {
    /// The rows of `ladder.csv` (the reference's and the second seed's included).
    pub rows: &'a [LadderRow],
    /// The reference variant's name.
    pub reference: &'a str,
    /// The variants on the front (the reference's second seed is not one).
    pub variants: &'a [String],
    /// The metrics whose worst error makes a variant's point (empty: all).
    pub front_metrics: &'a [&'a str],
    /// The noise floor per metric (metric, relative difference of the two reference seeds).
    pub noise_floor: &'a [(String, f64)],
    /// The figure's title.
    pub title: &'a str,
}

/// The colour of metric number `k`: the `k`-th colour of the figures' cycle (matplotlib's tab10 order).
pub fn colour(k: usize) -> RGBColor {
    const C: [RGBColor; 8] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(23, 190, 207),
    ];
    C[k % C.len()]
}

/// Decade bounds around the positive finite values (one decade when there is one value or none).
fn log_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (1e-3, 1.0);
    }
    let lo = 10f64.powf(lo.log10().floor());
    let hi = 10f64.powf(hi.log10().ceil()).max(lo * 10.0);
    (lo, hi)
}

/// Writes the PNG (1000 x 700 pixels) to `path`.
///
/// # Errors
/// [`PlotError`] when the font is missing or plotters fails to draw or write the file.
pub fn draw_ladder(path: &Path, fig: &LadderFigure) -> Result<(), PlotError> {
    ensure_font()?;
    let err = draw_error(path);
    let mut metrics: Vec<&str> = vec![];
    for r in fig.rows {
        if !metrics.contains(&r.metric.as_str()) {
            metrics.push(&r.metric);
        }
    }
    let shown = |r: &&LadderRow| r.variant != fig.reference && r.rel_error > 0.0;
    let (x_lo, x_hi) = log_range(fig.rows.iter().map(|r| r.cost_per_sim_s));
    let (y_lo, y_hi) = log_range(
        fig.rows
            .iter()
            .filter(shown)
            .map(|r| r.rel_error)
            .chain(fig.noise_floor.iter().map(|n| n.1)),
    );
    let root = white_canvas(path, (1000, 700))?;
    let mut chart = titled_chart(&root, fig.title)
        .build_cartesian_2d((x_lo..x_hi).log_scale(), (y_lo..y_hi).log_scale())
        .map_err(&err)?;
    chart
        .configure_mesh()
        .x_desc("cost: wall seconds per simulated second")
        .y_desc("relative error against the reference")
        .x_label_formatter(&|x| format!("{x:.1e}"))
        .y_label_formatter(&|y| format!("{y:.0e}"))
        .label_style((FONT_FAMILY, 14))
        .draw()
        .map_err(&err)?;
    if let Some(r) = fig.rows.iter().find(|r| r.variant == fig.reference) {
        let c = r.cost_per_sim_s;
        chart
            .draw_series(LineSeries::new(
                [(c, y_lo), (c, y_hi)],
                RGBColor(110, 110, 110).stroke_width(3),
            ))
            .map_err(&err)?
            .label(format!("reference {} cost", fig.reference))
            .legend(|(x, y)| {
                PathElement::new(
                    [(x, y), (x + 20, y)],
                    RGBColor(110, 110, 110).stroke_width(3),
                )
            });
    }
    for (k, m) in metrics.iter().enumerate() {
        let c = colour(k);
        let pts: Vec<(f64, f64)> = fig
            .rows
            .iter()
            .filter(shown)
            .filter(|r| r.metric == *m && r.rel_error.is_finite())
            .map(|r| (r.cost_per_sim_s, r.rel_error))
            .collect();
        chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, 4, c.filled())))
            .map_err(&err)?
            .label(*m)
            .legend(move |(x, y)| Circle::new((x + 10, y), 4, c.filled()));
        if let Some((_, floor)) = fig.noise_floor.iter().find(|n| n.0 == *m) {
            if floor.is_finite() && *floor > 0.0 {
                chart
                    .draw_series(DashedLineSeries::new(
                        [(x_lo, *floor), (x_hi, *floor)],
                        8,
                        6,
                        c.stroke_width(1),
                    ))
                    .map_err(&err)?;
            }
        }
    }
    let worst: Vec<(f64, f64)> = fig
        .variants
        .iter()
        .map(|v| {
            let cost = fig
                .rows
                .iter()
                .find(|r| &r.variant == v)
                .map_or(f64::NAN, |r| r.cost_per_sim_s);
            (cost, worst_error(fig.rows, v, fig.front_metrics))
        })
        .filter(|p| p.1 > 0.0)
        .collect();
    let front: Vec<(f64, f64)> = pareto_front(&worst).iter().map(|&i| worst[i]).collect();
    chart
        .draw_series(LineSeries::new(front.clone(), BLACK.stroke_width(2)))
        .map_err(&err)?
        .label("Pareto front of the worst error (dashed: noise floor per metric)")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    chart
        .draw_series(worst.iter().map(|&p| {
            Rectangle::new(
                [(p.0 / 1.04, p.1 / 1.06), (p.0 * 1.04, p.1 * 1.06)],
                BLACK.stroke_width(2),
            )
        }))
        .map_err(&err)?;
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font((FONT_FAMILY, 13))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(&err)?;
    root.present().map_err(&err)?;
    Ok(())
}
