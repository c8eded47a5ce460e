//! The figure a user looks at first after a coupled run: the bed pressure drop against time
//! with the buoyant weight per area drawn on it, and a front view of the beads coloured by
//! their speed.

use crate::plot::{draw_error, ensure_font, PlotError, FONT_FAMILY};
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;
use std::path::Path;

/// One bead as the front view draws it: position across (x) and up (y), m, and speed, m/s.
#[derive(Debug, Clone, Copy)]
pub struct BeadView {
    /// Horizontal position, m.
    pub x: f64,
    /// Vertical position, m.
    pub y: f64,
    /// |u_p|, m/s.
    pub speed: f64,
}

/// What the overview figure shows.
#[derive(Debug, Clone)]
pub struct Overview<'a> {
    /// Title line (run and scene names).
    pub title: String,
    /// (t, dp): the bed pressure drop against time, s and Pa.
    pub pressure_drop: &'a [(f64, f64)],
    /// The buoyant weight of the beads per bed area, Pa (the fluidized bed's reference).
    pub weight_per_area: f64,
    /// Start of the averaging window, s (drawn as a vertical line).
    pub window_start: f64,
    /// The beads at the end of the run.
    pub beads: &'a [BeadView],
    /// Horizontal and vertical extent of the front view, m: ((x0, x1), (y0, y1)).
    pub extent: ((f64, f64), (f64, f64)),
}

/// At most this many beads are drawn: a 7.4M-bead bed is shown by an even sample of them
/// (every k-th bead), which keeps the figure readable and its drawing time in seconds.
pub const MAX_BEADS_DRAWN: usize = 200_000;

/// Writes the two-panel overview PNG (1600 x 800 pixels) to `path`.
///
/// # Errors
/// [`PlotError`] when the font is missing or plotters fails to draw or write the file.
pub fn draw_overview(path: &Path, o: &Overview) -> Result<(), PlotError> {
    ensure_font()?;
    let root = BitMapBackend::new(path, (1600, 800)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| draw_error(path)(x))?;
    let root = root
        .titled(&o.title, (FONT_FAMILY, 24))
        .map_err(|x| draw_error(path)(x))?;
    let (left, right) = root.split_horizontally(1000);
    pressure_panel(&left, o).map_err(|x| draw_error(path)(x))?;
    front_panel(&right, o).map_err(|x| draw_error(path)(x))?;
    root.present().map_err(|x| draw_error(path)(x))?;
    Ok(())
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;
type DrawResult = Result<(), Box<dyn std::error::Error>>;

fn pressure_panel(area: &Area, o: &Overview) -> DrawResult {
    let t1 = o
        .pressure_drop
        .last()
        .map(|p| p.0)
        .unwrap_or(1.0)
        .max(1e-12);
    let t0 = o.pressure_drop.first().map(|p| p.0).unwrap_or(0.0).min(t1);
    let (mut lo, mut hi) = (o.weight_per_area, o.weight_per_area);
    for &(_, dp) in o.pressure_drop.iter().filter(|p| p.1.is_finite()) {
        lo = lo.min(dp);
        hi = hi.max(dp);
    }
    let pad = 0.05 * (hi - lo).max(1e-9 * hi.abs().max(1.0));
    let mut chart = ChartBuilder::on(area)
        .margin(20)
        .caption("bed pressure drop", (FONT_FAMILY, 20))
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(t0..t1, (lo - pad)..(hi + pad))?;
    chart
        .configure_mesh()
        .label_style((FONT_FAMILY, 14))
        .axis_desc_style((FONT_FAMILY, 16))
        .x_desc("t (s)")
        .y_desc("inlet - outlet pressure (Pa)")
        .draw()?;
    chart
        .draw_series(LineSeries::new(o.pressure_drop.iter().copied(), &BLUE))?
        .label("dp, simulated")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE));
    let w = o.weight_per_area;
    chart
        .draw_series(LineSeries::new(vec![(t0, w), (t1, w)], RED.stroke_width(2)))?
        .label("buoyant weight / bed area")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED));
    let ws = o.window_start.clamp(t0, t1);
    chart
        .draw_series(DashedLineSeries::new(
            vec![(ws, lo - pad), (ws, hi + pad)],
            6,
            4,
            BLACK.into(),
        ))?
        .label("start of the averaging window")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerRight)
        .draw()?;
    Ok(())
}

fn front_panel(area: &Area, o: &Overview) -> DrawResult {
    let ((x0, x1), (y0, y1)) = o.extent;
    let vmax = o
        .beads
        .iter()
        .map(|b| b.speed)
        .filter(|s| s.is_finite())
        .fold(0.0_f64, f64::max)
        .max(1e-12);
    // Equal scales on both axes: the chart's plotting width follows from its height.
    let (w, h) = area.dim_in_pixel();
    let plot_h = h.saturating_sub(20 + 20 + 45 + 30) as f64;
    let aspect = ((x1 - x0) / (y1 - y0).max(1e-12)).max(1e-3);
    let chart_w = ((plot_h * aspect) as u32 + 20 + 20 + 60).min(w.saturating_sub(140));
    let (panel, rest) = area.split_horizontally(chart_w);
    let (bar, _) = rest.split_horizontally(140);
    let mut chart = ChartBuilder::on(&panel)
        .margin(20)
        .caption("beads at the end, front view", (FONT_FAMILY, 20))
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(4)
        .label_style((FONT_FAMILY, 14))
        .axis_desc_style((FONT_FAMILY, 16))
        .x_desc("x (m)")
        .y_desc("y (m)")
        .draw()?;
    let stride = o.beads.len().div_ceil(MAX_BEADS_DRAWN).max(1);
    chart.draw_series(o.beads.iter().step_by(stride).map(|b| {
        let c = ViridisRGB::get_color_normalized(b.speed.clamp(0.0, vmax), 0.0, vmax);
        Circle::new((b.x, b.y), 2, c.filled())
    }))?;
    let mut bar_chart = ChartBuilder::on(&bar)
        .margin_top(60)
        .margin_bottom(65)
        .margin_right(10)
        .y_label_area_size(75)
        .build_cartesian_2d(0.0..1.0, 0.0..vmax)?;
    bar_chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .label_style((FONT_FAMILY, 14))
        .axis_desc_style((FONT_FAMILY, 16))
        .y_desc("speed (m/s)")
        .draw()?;
    let steps = 100;
    bar_chart.draw_series((0..steps).map(|i| {
        let (a, b) = (
            vmax * i as f64 / steps as f64,
            vmax * (i + 1) as f64 / steps as f64,
        );
        let c = ViridisRGB::get_color_normalized(0.5 * (a + b), 0.0, vmax);
        Rectangle::new([(0.0, a), (1.0, b)], c.filled())
    }))?;
    Ok(())
}
