//! The free-jet figure of docs/jets.md: mean centreline velocity U_c/U_j against x/D of each
//! resolution (the CSVs of `fluid_jet`) with the turbulent round free jet's references.

use crate::ladder_figure::colour;
use crate::plot::{draw_error, ensure_font, titled_chart, white_canvas, PlotError, FONT_FAMILY};
use plotters::prelude::*;
use std::path::Path;

/// One curve: its legend and its (x/D, U_c/U_j) points.
#[derive(Debug, Clone, PartialEq)]
pub struct JetCurve {
    /// Legend text.
    pub label: String,
    /// Points (x/D, U_c/U_j).
    pub points: Vec<(f64, f64)>,
}

/// Writes the PNG (1000 x 650 pixels): `runs` as solid lines with markers, `references` as
/// dashed lines, x/D from 0 to the largest x of any curve, U_c/U_j from 0 to 1.1.
///
/// # Errors
/// [`PlotError`] when the font is missing or plotters fails to draw or write the file.
pub fn draw_jet(path: &Path, runs: &[JetCurve], references: &[JetCurve]) -> Result<(), PlotError> {
    ensure_font()?;
    let err = draw_error(path);
    let x_hi = runs
        .iter()
        .chain(references)
        .flat_map(|c| c.points.iter().map(|p| p.0))
        .fold(1.0f64, f64::max);
    let root = white_canvas(path, (1000, 650))?;
    let mut chart = titled_chart(
        &root,
        "Jet into still gas: mean centreline velocity (native side)",
    )
    .y_label_area_size(60)
    .build_cartesian_2d(0.0..x_hi, 0.0..1.1)
    .map_err(&err)?;
    chart
        .configure_mesh()
        .x_desc("x / D")
        .y_desc("U_c / U_j")
        .label_style((FONT_FAMILY, 14))
        .draw()
        .map_err(&err)?;
    for (k, r) in references.iter().enumerate() {
        let c = RGBColor(90 + 60 * k as u8, 90 + 60 * k as u8, 90 + 60 * k as u8);
        chart
            .draw_series(DashedLineSeries::new(
                r.points.iter().copied(),
                8,
                6,
                c.stroke_width(2),
            ))
            .map_err(&err)?
            .label(r.label.clone())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    for (k, r) in runs.iter().enumerate() {
        let c = colour(k);
        chart
            .draw_series(LineSeries::new(r.points.iter().copied(), c.stroke_width(2)))
            .map_err(&err)?
            .label(r.label.clone())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], c.stroke_width(2)));
        chart
            .draw_series(r.points.iter().map(|&p| Circle::new(p, 3, c.filled())))
            .map_err(&err)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT_FAMILY, 14))
        .draw()
        .map_err(&err)?;
    root.present().map_err(&err)?;
    Ok(())
}
