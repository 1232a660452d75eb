//! A PNG chart of SR and SPL against the questions asked per episode (Avg Q), one point pair
//! per variant with its bootstrap interval as an error bar: the question-budget plot of the
//! budget preset.
//!
//! Drawn by the drawing layer's chart ([`sain_draw::chart`]: `plotters` on its bitmap backend
//! with the embedded font), so it needs no system font and gives the same pixels on every
//! machine.

use std::path::{Path, PathBuf};

use image::RgbImage;
use sain_draw::chart::{draw_chart, ChartPoint, ChartSpec, Marker, Series};
use sain_draw::DrawError;
use thiserror::Error;

use crate::report::tables::Report;

/// One variant on the chart.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotPoint {
    /// Label written beside the points.
    pub label: String,
    /// Questions per episode (x).
    pub avg_questions: f64,
    /// SR, percent.
    pub sr_pct: f64,
    /// SPL, percent.
    pub spl_pct: f64,
    /// Bootstrap interval of SR, percent, if known.
    pub sr_ci_pct: Option<[f64; 2]>,
    /// Bootstrap interval of SPL, percent, if known.
    pub spl_ci_pct: Option<[f64; 2]>,
}

/// Size and captions of the chart.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotSpec {
    /// Title at the top.
    pub title: String,
    /// Caption of the x axis.
    pub x_label: String,
    /// Image width, pixels.
    pub width_px: u32,
    /// Image height, pixels.
    pub height_px: u32,
}

impl Default for PlotSpec {
    fn default() -> Self {
        Self {
            title: "SR and SPL against questions per episode".into(),
            x_label: "Avg Q (questions per episode)".into(),
            width_px: 960,
            height_px: 600,
        }
    }
}

/// Plot errors.
#[derive(Debug, Error)]
pub enum PlotError {
    /// The image is too small to hold the axes.
    #[error("a plot needs at least 400x300 pixels, got {width_px}x{height_px}")]
    TooSmall {
        /// Width asked for.
        width_px: u32,
        /// Height asked for.
        height_px: u32,
    },
    /// The chart could not be drawn.
    #[error("drawing the plot: {message}")]
    Draw {
        /// The cause.
        message: String,
    },
    /// The PNG could not be written.
    #[error("{path}: {message}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        message: String,
    },
}

impl From<DrawError> for PlotError {
    fn from(e: DrawError) -> Self {
        match e {
            DrawError::ChartTooSmall {
                width_px,
                height_px,
                ..
            } => PlotError::TooSmall {
                width_px,
                height_px,
            },
            DrawError::Write { path, message } => PlotError::Write { path, message },
            other => PlotError::Draw {
                message: other.to_string(),
            },
        }
    }
}

/// Colour of the SR series.
pub const SR_COLOUR: [u8; 3] = [31, 119, 180];
/// Colour of the SPL series.
pub const SPL_COLOUR: [u8; 3] = [230, 110, 0];

/// The points of a report: every row with episodes (Avg Q, SR and SPL known), with their
/// bootstrap intervals.
pub fn points_from_report(report: &Report) -> Vec<PlotPoint> {
    report
        .rows
        .iter()
        .filter_map(|r| {
            let m = &r.metrics;
            let label = match &r.budget {
                Some(b) if report.preset.is_some_and(|p| p.shows_budget()) => {
                    format!("{} {b}", r.label)
                }
                _ => r.label.clone(),
            };
            Some(PlotPoint {
                label,
                avg_questions: m.avg_questions?,
                sr_pct: m.sr_pct?,
                spl_pct: m.spl_pct?,
                sr_ci_pct: r.sr_ci_pct,
                spl_ci_pct: r.spl_ci_pct,
            })
        })
        .collect()
}

/// Draws the chart. The y axis is 0-100 %; the x axis runs from 0 to a round number above the
/// largest Avg Q (at least 1).
pub fn render_plot(points: &[PlotPoint], spec: &PlotSpec) -> Result<RgbImage, PlotError> {
    let max_q = points
        .iter()
        .map(|p| p.avg_questions)
        .filter(|q| q.is_finite())
        .fold(0.0_f64, f64::max);
    let span = (max_q * 1.1).max(1.0);
    let x_step = nice_step(span / 5.0);
    let x_max = (span / x_step).ceil() * x_step;
    let sr = points
        .iter()
        .map(|p| ChartPoint {
            x: p.avg_questions,
            y: p.sr_pct,
            interval: p.sr_ci_pct,
            label: Some(p.label.clone()),
        })
        .collect();
    let spl = points
        .iter()
        .map(|p| ChartPoint {
            x: p.avg_questions,
            y: p.spl_pct,
            interval: p.spl_ci_pct,
            label: None,
        })
        .collect();
    let series = [
        Series {
            name: "SR (%)".into(),
            colour: SR_COLOUR,
            marker: Marker::Circle,
            points: sr,
        },
        Series {
            name: "SPL (x 100)".into(),
            colour: SPL_COLOUR,
            marker: Marker::Square,
            points: spl,
        },
    ];
    let chart = ChartSpec {
        title: spec.title.clone(),
        x_label: spec.x_label.clone(),
        y_label: "percent (SR: episodes, SPL: mean x 100); bars: bootstrap CI".into(),
        x_range: [0.0, x_max],
        y_range: [0.0, 100.0],
        width_px: spec.width_px,
        height_px: spec.height_px,
        empty_note: "no episodes recorded".into(),
    };
    Ok(draw_chart(&series, &chart)?)
}

/// Renders the chart and writes it as PNG (creating the parent folder).
pub fn write_plot(path: &Path, points: &[PlotPoint], spec: &PlotSpec) -> Result<(), PlotError> {
    let img = render_plot(points, spec)?;
    Ok(sain_draw::canvas::save_png(&img, path)?)
}

/// A round step (1, 2 or 5 times a power of ten) at least `raw`.
fn nice_step(raw: f64) -> f64 {
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let magnitude = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * magnitude)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * magnitude)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn points() -> Vec<PlotPoint> {
        vec![
            PlotPoint {
                label: "No Dialogue (0,0,0)".into(),
                avg_questions: 0.0,
                sr_pct: 11.6,
                spl_pct: 1.56,
                sr_ci_pct: Some([8.0, 15.0]),
                spl_ci_pct: Some([0.5, 3.0]),
            },
            PlotPoint {
                label: "Info Only (1,0,0)".into(),
                avg_questions: 1.0,
                sr_pct: 20.6,
                spl_pct: 10.43,
                sr_ci_pct: Some([15.0, 26.0]),
                spl_ci_pct: Some([7.0, 14.0]),
            },
            PlotPoint {
                label: "SAIN-D (1,inf,inf)".into(),
                avg_questions: 4.58,
                sr_pct: 25.4,
                spl_pct: 14.17,
                sr_ci_pct: Some([19.0, 32.0]),
                spl_ci_pct: None,
            },
        ]
    }

    fn count(img: &RgbImage, colour: [u8; 3]) -> usize {
        img.pixels().filter(|p| p.0 == colour).count()
    }

    #[test]
    fn writes_a_png_of_the_asked_size_with_both_series() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("plots/budget_plot.png");
        let spec = PlotSpec::default();
        write_plot(&path, &points(), &spec).expect("plot");
        let bytes = std::fs::read(&path).expect("read");
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        let img = image::open(&path).expect("png").to_rgb8();
        assert_eq!((img.width(), img.height()), (960, 600));
        // Three SR discs plus the legend's, three SPL squares plus the legend's.
        assert!(
            count(&img, SR_COLOUR) >= 4 * 100,
            "{}",
            count(&img, SR_COLOUR)
        );
        assert!(
            count(&img, SPL_COLOUR) >= 4 * 100,
            "{}",
            count(&img, SPL_COLOUR)
        );
        // Text was drawn (dark anti-aliased pixels).
        let dark = img
            .pixels()
            .filter(|p| p.0[0] < 100 && p.0[2] < 100)
            .count();
        assert!(dark > 2000, "{dark}");
    }

    #[test]
    fn intervals_are_drawn_as_error_bars() {
        let spec = PlotSpec::default();
        let with = render_plot(&points(), &spec).expect("plot");
        let without: Vec<PlotPoint> = points()
            .into_iter()
            .map(|p| PlotPoint {
                sr_ci_pct: None,
                spl_ci_pct: None,
                ..p
            })
            .collect();
        let without = render_plot(&without, &spec).expect("plot");
        // SR bars span 7-13 points of a 100-point axis: many more SR pixels with them.
        assert!(count(&with, SR_COLOUR) > count(&without, SR_COLOUR) + 100);
        assert!(count(&with, SPL_COLOUR) > count(&without, SPL_COLOUR) + 20);
        let empty = render_plot(&[], &spec).expect("plot");
        assert!(count(&empty, SR_COLOUR) > 0, "the legend's marker");
    }

    #[test]
    fn too_small_is_an_error_and_nice_steps_are_round() {
        let spec = PlotSpec {
            width_px: 100,
            ..PlotSpec::default()
        };
        assert!(matches!(
            render_plot(&points(), &spec),
            Err(PlotError::TooSmall { .. })
        ));
        assert_eq!(nice_step(0.2), 0.2);
        assert_eq!(nice_step(0.916), 1.0);
        assert_eq!(nice_step(1.8), 2.0);
        assert_eq!(nice_step(3.0), 5.0);
        assert_eq!(nice_step(0.0), 1.0);
    }
}
