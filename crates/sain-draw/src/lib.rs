//! The drawing layer of SAIN: every picture of the workspace (the world's plan, the agent's
//! maps, the evaluation's charts) is drawn with these pieces.
//!
//! - [`Canvas`]: an RGB picture in pixel coordinates with shapes from `imageproc` (rectangles,
//!   discs, polygons, thick translucent polylines) and text in the one embedded font.
//! - [`font`]: that font, DejaVu Sans (Bitstream Vera licence, `fonts/DejaVuSans-LICENSE.txt`),
//!   compiled in so that pictures render the same on every machine, headless or not.
//! - [`labels`]: placement of text labels so that they do not overlap.
//! - [`chart`]: point charts with error bars (`plotters`, bitmap backend, same font).
//! - [`colour`]: colours and colour ramps.
//!
//! Nothing here knows about houses, maps or episodes; the crates that own those draw them.

pub mod canvas;
pub mod chart;
pub mod colour;
pub mod font;
pub mod labels;

pub use canvas::Canvas;
pub use colour::Rgb;

use std::path::PathBuf;

/// Errors of the drawing layer.
#[derive(Debug, thiserror::Error)]
pub enum DrawError {
    /// A raw pixel buffer does not match the picture size it came with.
    #[error("a {width_px}x{height_px} RGB picture needs {expected} bytes, got {actual}")]
    BufferSize {
        /// Width, pixels.
        width_px: u32,
        /// Height, pixels.
        height_px: u32,
        /// Bytes expected (`3 * width * height`).
        expected: usize,
        /// Bytes given.
        actual: usize,
    },
    /// A chart is too small to hold its axes.
    #[error(
        "a chart needs at least {min_width_px}x{min_height_px} pixels, got {width_px}x{height_px}"
    )]
    ChartTooSmall {
        /// Width asked for.
        width_px: u32,
        /// Height asked for.
        height_px: u32,
        /// Smallest width.
        min_width_px: u32,
        /// Smallest height.
        min_height_px: u32,
    },
    /// The chart library failed while drawing.
    #[error("drawing the chart: {0}")]
    Chart(String),
    /// A picture could not be written.
    #[error("writing {path}: {message}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        message: String,
    },
}
