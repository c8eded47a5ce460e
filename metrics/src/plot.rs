//! What every figure of the study needs before it draws text: a registered font; and the white
//! canvas and titled chart the single-panel figures start from.
//!
//! plotters draws text through ab_glyph here (no system font lookup at build or run time);
//! the font is Debian's DejaVu Sans (package `fonts-dejavu-core`, installed by
//! `scripts/setup_plotting.sh`), read once per process.

use std::path::Path;
use std::sync::OnceLock;

/// Where Debian's `fonts-dejavu-core` puts the sans-serif face used for every figure.
pub const FONT_PATH: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

/// The family name figures ask plotters for (`("sans-serif", size).into_font()`).
pub const FONT_FAMILY: &str = "sans-serif";

/// Why a figure could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The font file is missing or unreadable.
    #[error("cannot read the figure font {path}: {source} (install Debian's fonts-dejavu-core: scripts/setup_plotting.sh)")]
    Font {
        /// The font's path.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The font file is not a font ab_glyph can read.
    #[error("{path} is not a TrueType font ab_glyph can read")]
    InvalidFont {
        /// The font's path.
        path: String,
    },
    /// plotters failed while drawing or writing the PNG.
    #[error("drawing {figure}: {message}")]
    Draw {
        /// The figure's file.
        figure: String,
        /// plotters' message.
        message: String,
    },
}

/// Registers the figure font with plotters once per process; later calls return the first
/// call's outcome.
///
/// # Errors
/// [`PlotError::Font`] when [`FONT_PATH`] cannot be read, [`PlotError::InvalidFont`] when it is
/// no font.
pub fn ensure_font() -> Result<(), PlotError> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    let outcome = DONE.get_or_init(|| register(Path::new(FONT_PATH)).map_err(|e| e.to_string()));
    match outcome {
        Ok(()) => Ok(()),
        Err(_) => register(Path::new(FONT_PATH)),
    }
}

fn register(path: &Path) -> Result<(), PlotError> {
    let bytes = std::fs::read(path).map_err(|source| PlotError::Font {
        path: path.display().to_string(),
        source,
    })?;
    // plotters keeps a 'static reference to the font data: one font per process, leaked once.
    let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
    plotters::style::register_font(FONT_FAMILY, plotters::style::FontStyle::Normal, bytes).map_err(
        |_| PlotError::InvalidFont {
            path: path.display().to_string(),
        },
    )
}

/// Turns any plotters error into a [`PlotError::Draw`] naming the figure.
pub fn draw_error<E: std::fmt::Display>(figure: &Path) -> impl Fn(E) -> PlotError + '_ {
    move |e| PlotError::Draw {
        figure: figure.display().to_string(),
        message: e.to_string(),
    }
}

/// The drawing area of a PNG figure.
pub type Canvas<'a> =
    plotters::drawing::DrawingArea<plotters::backend::BitMapBackend<'a>, plotters::coord::Shift>;

/// A white canvas of `size` pixels (width, height) that writes the PNG `path` when presented.
///
/// # Errors
/// [`PlotError::Draw`] when plotters cannot fill it.
pub fn white_canvas(path: &Path, size: (u32, u32)) -> Result<Canvas<'_>, PlotError> {
    use plotters::prelude::*;
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(draw_error(path))?;
    Ok(root)
}

/// The chart every single-panel figure starts from: `title` at 20 px, a 15 px margin, 45 px
/// below the x axis and 70 px left of the y axis for the labels.
pub fn titled_chart<'a, 'b>(
    root: &'a Canvas<'b>,
    title: &str,
) -> plotters::chart::ChartBuilder<'a, 'b, plotters::backend::BitMapBackend<'b>> {
    let mut chart = plotters::chart::ChartBuilder::on(root);
    chart
        .caption(title, (FONT_FAMILY, 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70);
    chart
}
