//! The study table's bar chart for one condition: P_jL and P_jR (cm) in the left panel and the
//! mean Fr in the right, one bar per row of the table (experiment with its 95 % CI as an error
//! bar, the paper's MFIX-Exa variants, ours); a missing value has no bar.

use crate::plot::{draw_error, ensure_font, PlotError, FONT_FAMILY};
use crate::reference::Condition;
use crate::study_table::{Metric, Row, Source, StudyTable};
use plotters::prelude::*;
use std::path::Path;

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;
type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// Writes the condition's bar chart PNG (1400 x 700 pixels) to `path`.
///
/// # Errors
/// [`PlotError`] when the font is missing or plotters fails to draw or write the file.
pub fn draw_study_chart(
    path: &Path,
    table: &StudyTable,
    condition: Condition,
) -> Result<(), PlotError> {
    ensure_font()?;
    let rows: Vec<&Row> = table.condition(condition).collect();
    let root = BitMapBackend::new(path, (1400, 700)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| draw_error(path)(x))?;
    let title = format!(
        "Table 4, {} fluidization: experiment, MFIX-Exa, ours",
        condition.name()
    );
    let root = root
        .titled(&title, (FONT_FAMILY, 24))
        .map_err(|x| draw_error(path)(x))?;
    let (left, right) = root.split_horizontally(860);
    let penetrations = Panel {
        caption: "jet penetration at y = 8 cm",
        y_desc: "P_j (cm)",
        metrics: &[Metric::PenetrationLeft, Metric::PenetrationRight],
        labels: &["P_jL", "P_jR"],
        scale: 100.0,
    };
    let froude = Panel {
        caption: "mean front-face Froude number",
        y_desc: "mean Fr (-)",
        metrics: &[Metric::FrMean],
        labels: &["mean Fr"],
        scale: 1.0,
    };
    panel(&left, &rows, &penetrations, true).map_err(|x| draw_error(path)(x))?;
    panel(&right, &rows, &froude, false).map_err(|x| draw_error(path)(x))?;
    root.present().map_err(|x| draw_error(path)(x))?;
    Ok(())
}

struct Panel<'a> {
    caption: &'a str,
    y_desc: &'a str,
    metrics: &'a [Metric],
    labels: &'a [&'a str],
    /// Factor from SI to the axis unit.
    scale: f64,
}

/// The bar colour of a row: black for the experiment, blues for MFIX-Exa, reds for ours.
fn colour(row: &Row, k: usize) -> RGBColor {
    const BLUES: [RGBColor; 4] = [
        RGBColor(31, 119, 180),
        RGBColor(107, 174, 214),
        RGBColor(8, 69, 148),
        RGBColor(158, 202, 225),
    ];
    const REDS: [RGBColor; 4] = [
        RGBColor(214, 39, 40),
        RGBColor(252, 146, 114),
        RGBColor(165, 15, 21),
        RGBColor(251, 106, 74),
    ];
    match row.source {
        Source::Experiment => RGBColor(60, 60, 60),
        Source::MfixExa => BLUES[k % 4],
        Source::Ours => REDS[k % 4],
    }
}

fn label(row: &Row) -> String {
    match row.variant {
        Some(v) => format!("{} {}", row.source.name(), v.name()),
        None => row.source.name().to_string(),
    }
}

fn panel(area: &Area, rows: &[&Row], p: &Panel, legend: bool) -> DrawResult {
    let top = rows
        .iter()
        .flat_map(|r| {
            p.metrics.iter().filter_map(|m| {
                let i = *m as usize;
                r.values[i].map(|v| (v + r.ci95[i].unwrap_or(0.0)) * p.scale)
            })
        })
        .fold(0.0_f64, f64::max);
    // head room above the tallest bar; the left panel's legend sits in it
    let room = if legend { 1.6 } else { 1.15 };
    let y_max = if top > 0.0 { room * top } else { 1.0 };
    let n_cat = p.metrics.len();
    let labels = p.labels;
    let mut chart = ChartBuilder::on(area)
        .margin(20)
        .caption(p.caption, (FONT_FAMILY, 20))
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..n_cat as f64, 0.0..y_max)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(2 * n_cat + 1)
        .x_label_formatter(&|x| {
            let k = x.floor();
            if (x - k - 0.5).abs() < 1e-6 && (k as usize) < labels.len() {
                labels[k as usize].to_string()
            } else {
                String::new()
            }
        })
        .y_desc(p.y_desc)
        .label_style((FONT_FAMILY, 16))
        .draw()?;
    let n = rows.len().max(1) as f64;
    let width = 0.8 / n;
    let mut blue_red = [0usize; 2];
    for (j, row) in rows.iter().enumerate() {
        let k = match row.source {
            Source::Experiment => 0,
            Source::MfixExa => {
                blue_red[0] += 1;
                blue_red[0] - 1
            }
            Source::Ours => {
                blue_red[1] += 1;
                blue_red[1] - 1
            }
        };
        let c = colour(row, k);
        let mut bars = Vec::new();
        let mut whiskers = Vec::new();
        for (cat, m) in p.metrics.iter().enumerate() {
            let i = *m as usize;
            let Some(v) = row.values[i] else { continue };
            let x0 = cat as f64 + 0.1 + j as f64 * width;
            let x1 = x0 + 0.9 * width;
            let v = v * p.scale;
            bars.push(Rectangle::new([(x0, 0.0), (x1, v)], c.filled()));
            if let Some(ci) = row.ci95[i] {
                let (xm, lo, hi) = (0.5 * (x0 + x1), v - ci * p.scale, v + ci * p.scale);
                let cap = 0.25 * (x1 - x0);
                for pts in [
                    vec![(xm, lo), (xm, hi)],
                    vec![(xm - cap, lo), (xm + cap, lo)],
                    vec![(xm - cap, hi), (xm + cap, hi)],
                ] {
                    whiskers.push(PathElement::new(pts, BLACK.stroke_width(2)));
                }
            }
        }
        let series = chart.draw_series(bars)?;
        if legend {
            series
                .label(label(row))
                .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 14, y + 6)], c.filled()));
        }
        chart.draw_series(whiskers)?;
    }
    if legend {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT_FAMILY, 14))
            .draw()?;
    }
    Ok(())
}
