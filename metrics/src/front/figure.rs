//! The Froude map as a PNG: every window a filled cell coloured by Fr (grey: never occupied),
//! a colour bar, the Fr = threshold isoline, the penetration row y = 8 cm, the camera frame's
//! bottom (dashed) and the penetration points; axes in cm.

use super::froude::{FrontMap, TimeAverage};
use super::isoline::isoline;
use crate::plot::{draw_error, ensure_font, PlotError, FONT_FAMILY};
use plotters::prelude::*;
use std::path::Path;

/// Figure size, px.
const SIZE: (u32, u32) = (980, 820);
/// Width of the map's panel, px (the rest is the colour bar).
const MAP_PANEL: u32 = 830;

/// Cell bounds along one axis: midpoints between centres, the outer ones at 0 and `extent`.
fn bounds(c: &[f64], extent: f64) -> Vec<f64> {
    let mut b = Vec::with_capacity(c.len() + 1);
    b.push(0.0);
    b.extend(c.windows(2).map(|w| 0.5 * (w[0] + w[1])));
    b.push(extent);
    b
}

/// The colour of Fr on the 0..`top` scale.
fn colour(fr: f64, top: f64) -> RGBColor {
    ViridisRGB::get_color_normalized(fr.clamp(0.0, top), 0.0, top)
}

/// Draws `map` into the PNG `path`.
///
/// # Errors
/// [`PlotError`] when the font is missing or plotters fails.
pub fn draw_front_map(map: &FrontMap, path: &Path) -> Result<(), PlotError> {
    ensure_font()?;
    let e = draw_error(path);
    let s = &map.settings;
    let cm = 100.0;
    let (w, h) = (s.bed_width, s.grid().height());
    let finite = map.fr.iter().copied().filter(|v| v.is_finite());
    let top = finite.fold(2.0 * s.threshold, f64::max);

    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(&e)?;
    let (left, right) = root.split_horizontally(MAP_PANEL);
    let averaged = match s.time_average {
        TimeAverage::Components => "|<u>|",
        TimeAverage::Magnitude => "<|u|>",
    };
    let caption = format!(
        "Fr = {averaged} / sqrt(g d_p), z <= {} d_p, {} frames; P_jL = {}, P_jR = {}",
        s.depth,
        map.frames,
        cm_text(map.penetration_left.value()),
        cm_text(map.penetration_right.value())
    );
    let mut chart = ChartBuilder::on(&left)
        .caption(caption, (FONT_FAMILY, 17))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..w * cm, 0.0..h * cm)
        .map_err(&e)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x (cm), from the left wall")
        .y_desc("y (cm), from the distributor")
        .label_style((FONT_FAMILY, 14))
        .draw()
        .map_err(&e)?;

    let (bx, by) = (bounds(&map.x, w), bounds(&map.y, h));
    let nx = map.x.len();
    let cells = (0..map.y.len()).flat_map(|j| (0..nx).map(move |i| (i, j)));
    chart
        .draw_series(cells.map(|(i, j)| {
            let fr = map.at(i, j);
            let fill = if fr.is_finite() {
                colour(fr, top)
            } else {
                RGBColor(200, 200, 200)
            };
            Rectangle::new(
                [(bx[i] * cm, by[j] * cm), (bx[i + 1] * cm, by[j + 1] * cm)],
                fill.filled(),
            )
        }))
        .map_err(&e)?;

    let segments = isoline(&map.fr, &map.x, &map.y, s.threshold);
    let iso = ShapeStyle::from(&BLACK).stroke_width(2);
    chart
        .draw_series(segments.iter().map(|seg| {
            PathElement::new(
                vec![
                    (seg[0].0 * cm, seg[0].1 * cm),
                    (seg[1].0 * cm, seg[1].1 * cm),
                ],
                iso,
            )
        }))
        .map_err(&e)?
        .label(format!("Fr = {}", s.threshold))
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], iso));

    let yj = s.penetration_elevation * cm;
    let red = ShapeStyle::from(&RED).stroke_width(2);
    chart
        .draw_series(LineSeries::new(vec![(0.0, yj), (w * cm, yj)], red))
        .map_err(&e)?
        .label(format!("y = {} cm", yj))
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], red));

    let yb = s.frame_bottom * cm;
    let dashed = ShapeStyle::from(&BLACK).stroke_width(2);
    chart
        .draw_series(DashedLineSeries::new(
            vec![(0.0, yb), (w * cm, yb)],
            8,
            6,
            dashed,
        ))
        .map_err(&e)?
        .label(format!("frame bottom y = {:.4} cm", yb))
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 8, y)], dashed));

    let points: Vec<(f64, f64)> = [
        map.penetration_left.value(),
        map.penetration_right.value().map(|p| w - p),
    ]
    .into_iter()
    .flatten()
    .map(|x| (x * cm, yj))
    .collect();
    chart
        .draw_series(points.iter().map(|&p| Circle::new(p, 7, WHITE.filled())))
        .map_err(&e)?;
    chart
        .draw_series(
            points
                .iter()
                .map(|&p| Circle::new(p, 7, ShapeStyle::from(&BLACK).stroke_width(2))),
        )
        .map_err(&e)?
        .label("P_jL, P_jR")
        .legend(|(x, y)| Circle::new((x + 10, y), 5, ShapeStyle::from(&BLACK).stroke_width(2)));

    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT_FAMILY, 13))
        .draw()
        .map_err(&e)?;

    colour_bar(&right, top, &e)?;
    root.present().map_err(&e)?;
    Ok(())
}

/// The colour bar, 0..`top` in Fr.
fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    top: f64,
    e: &impl Fn(DrawingAreaErrorKind<DB::ErrorType>) -> PlotError,
) -> Result<(), PlotError> {
    let mut bar = ChartBuilder::on(area)
        .margin_top(50)
        .margin_bottom(57)
        .margin_right(40)
        .y_label_area_size(45)
        .build_cartesian_2d(0.0..1.0, 0.0..top)
        .map_err(e)?;
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc("Fr")
        .label_style((FONT_FAMILY, 14))
        .draw()
        .map_err(e)?;
    let steps = 200;
    bar.draw_series((0..steps).map(|k| {
        let (a, b) = (
            top * k as f64 / steps as f64,
            top * (k + 1) as f64 / steps as f64,
        );
        Rectangle::new([(0.0, a), (1.0, b)], colour(0.5 * (a + b), top).filled())
    }))
    .map_err(e)?;
    Ok(())
}

fn cm_text(v: Option<f64>) -> String {
    v.map_or("- (none)".to_string(), |x| format!("{:.2} cm", 100.0 * x))
}
