//! A PNG chart of SR and SPL against the questions asked per episode (Avg Q), one point pair
//! per variant: the question-budget plot of the budget preset.
//!
//! Drawn directly into an RGB image (axes, ticks, grid, labelled points, legend, title) with
//! the pre-rasterised Noto Sans Mono glyphs of `noto-sans-mono-bitmap`, so it needs no system
//! font and gives the same pixels on every machine.

use std::path::{Path, PathBuf};

use image::{Rgb, RgbImage};
use noto_sans_mono_bitmap::{get_raster, get_raster_width, FontWeight, RasterHeight};
use thiserror::Error;

use crate::report::Report;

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
    /// The PNG could not be written.
    #[error("{path}: {message}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        message: String,
    },
}

const WHITE: Rgb<u8> = Rgb([255, 255, 255]);
const BLACK: Rgb<u8> = Rgb([20, 20, 20]);
const GRID: Rgb<u8> = Rgb([225, 225, 225]);
const SR_COLOUR: Rgb<u8> = Rgb([31, 119, 180]);
const SPL_COLOUR: Rgb<u8> = Rgb([230, 110, 0]);

const LEFT_PX: i64 = 80;
const RIGHT_PX: i64 = 30;
const TOP_PX: i64 = 50;
const BOTTOM_PX: i64 = 70;

/// The points of a report: every row with episodes (Avg Q, SR and SPL known).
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
            })
        })
        .collect()
}

/// Draws the chart. The y axis is 0-100 %; the x axis runs from 0 to a round number above the
/// largest Avg Q (at least 1).
pub fn render_plot(points: &[PlotPoint], spec: &PlotSpec) -> Result<RgbImage, PlotError> {
    if spec.width_px < 400 || spec.height_px < 300 {
        return Err(PlotError::TooSmall {
            width_px: spec.width_px,
            height_px: spec.height_px,
        });
    }
    let mut img = RgbImage::from_pixel(spec.width_px, spec.height_px, WHITE);
    let w = i64::from(spec.width_px);
    let h = i64::from(spec.height_px);
    let (x0, x1, y0, y1) = (LEFT_PX, w - RIGHT_PX, h - BOTTOM_PX, TOP_PX);
    let max_q = points
        .iter()
        .map(|p| p.avg_questions)
        .filter(|q| q.is_finite())
        .fold(0.0_f64, f64::max);
    let span = (max_q * 1.1).max(1.0);
    let x_step = nice_step(span / 5.0);
    let x_max = (span / x_step).ceil() * x_step;
    let to_px = |q: f64, pct: f64| -> (i64, i64) {
        let px = x0 as f64 + (q / x_max) * (x1 - x0) as f64;
        let py = y0 as f64 - (pct.clamp(0.0, 100.0) / 100.0) * (y0 - y1) as f64;
        (px.round() as i64, py.round() as i64)
    };

    // Grid, ticks and tick labels.
    for i in 0..=10 {
        let pct = f64::from(i) * 10.0;
        let (_, py) = to_px(0.0, pct);
        line(&mut img, (x0, py), (x1, py), GRID, 1);
        line(&mut img, (x0 - 5, py), (x0, py), BLACK, 1);
        if i % 2 == 0 {
            let text = format!("{pct:.0}");
            let tw = text_width(&text, RasterHeight::Size16);
            text_at(
                &mut img,
                x0 - 8 - tw,
                py - 8,
                &text,
                FontWeight::Regular,
                RasterHeight::Size16,
                BLACK,
            );
        }
    }
    let ticks = (x_max / x_step).round() as i64;
    for i in 0..=ticks {
        let q = i as f64 * x_step;
        let (px, _) = to_px(q, 0.0);
        line(&mut img, (px, y0), (px, y1), GRID, 1);
        line(&mut img, (px, y0), (px, y0 + 5), BLACK, 1);
        let text = trim_number(q);
        let tw = text_width(&text, RasterHeight::Size16);
        text_at(
            &mut img,
            px - tw / 2,
            y0 + 8,
            &text,
            FontWeight::Regular,
            RasterHeight::Size16,
            BLACK,
        );
    }
    // Axes.
    line(&mut img, (x0, y0), (x1, y0), BLACK, 2);
    line(&mut img, (x0, y0), (x0, y1), BLACK, 2);
    // Captions.
    let tw = text_width(&spec.title, RasterHeight::Size20);
    text_at(
        &mut img,
        (w - tw) / 2,
        14,
        &spec.title,
        FontWeight::Bold,
        RasterHeight::Size20,
        BLACK,
    );
    let tw = text_width(&spec.x_label, RasterHeight::Size16);
    text_at(
        &mut img,
        x0 + (x1 - x0 - tw) / 2,
        y0 + 34,
        &spec.x_label,
        FontWeight::Regular,
        RasterHeight::Size16,
        BLACK,
    );
    let y_label = "percent (SR: episodes, SPL: mean x 100)";
    let tw = text_width(y_label, RasterHeight::Size16);
    text_vertical(&mut img, 18, y1 + (y0 - y1 + tw) / 2, y_label, BLACK);

    // Points and their labels (moved down until they do not overlap an earlier label).
    let mut placed: Vec<(i64, i64, i64, i64)> = Vec::new();
    for p in points {
        if !(p.avg_questions.is_finite() && p.sr_pct.is_finite() && p.spl_pct.is_finite()) {
            continue;
        }
        let sr = to_px(p.avg_questions, p.sr_pct);
        let spl = to_px(p.avg_questions, p.spl_pct);
        line(&mut img, sr, spl, GRID, 1);
        disc(&mut img, sr, 6, SR_COLOUR);
        square(&mut img, spl, 5, SPL_COLOUR);
        let lw = text_width(&p.label, RasterHeight::Size16);
        let mut lx = sr.0 + 10;
        if lx + lw > x1 {
            lx = sr.0 - 10 - lw;
        }
        let mut ly = sr.1 - 8;
        while placed
            .iter()
            .any(|&(ax, ay, bx, by)| lx < bx && lx + lw > ax && ly < by && ly + 16 > ay)
        {
            ly += 17;
        }
        placed.push((lx, ly, lx + lw, ly + 16));
        text_at(
            &mut img,
            lx,
            ly,
            &p.label,
            FontWeight::Regular,
            RasterHeight::Size16,
            BLACK,
        );
    }
    if points.is_empty() {
        let text = "no episodes recorded";
        let tw = text_width(text, RasterHeight::Size16);
        text_at(
            &mut img,
            x0 + (x1 - x0 - tw) / 2,
            (y0 + y1) / 2,
            text,
            FontWeight::Regular,
            RasterHeight::Size16,
            BLACK,
        );
    }

    // Legend, top right inside the axes.
    let entries = [("SR (%)", true), ("SPL (x 100)", false)];
    let legend_w = 150;
    let (lx, ly) = (x1 - legend_w - 10, y1 + 10);
    rect_outline(&mut img, (lx, ly), (lx + legend_w, ly + 54), BLACK);
    for (i, (name, is_sr)) in entries.iter().enumerate() {
        let cy = ly + 16 + 22 * i as i64;
        if *is_sr {
            disc(&mut img, (lx + 18, cy), 6, SR_COLOUR);
        } else {
            square(&mut img, (lx + 18, cy), 5, SPL_COLOUR);
        }
        text_at(
            &mut img,
            lx + 34,
            cy - 8,
            name,
            FontWeight::Regular,
            RasterHeight::Size16,
            BLACK,
        );
    }
    Ok(img)
}

/// Renders the chart and writes it as PNG (creating the parent folder).
pub fn write_plot(path: &Path, points: &[PlotPoint], spec: &PlotSpec) -> Result<(), PlotError> {
    let img = render_plot(points, spec)?;
    let err = |message: String| PlotError::Write {
        path: path.to_path_buf(),
        message,
    };
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|e| err(e.to_string()))?;
    }
    img.save_with_format(path, image::ImageFormat::Png)
        .map_err(|e| err(e.to_string()))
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

fn trim_number(v: f64) -> String {
    let text = format!("{v:.2}");
    text.trim_end_matches('0').trim_end_matches('.').to_string()
}

fn set(img: &mut RgbImage, x: i64, y: i64, colour: Rgb<u8>) {
    if let (Ok(x), Ok(y)) = (u32::try_from(x), u32::try_from(y)) {
        if let Some(p) = img.get_pixel_mut_checked(x, y) {
            *p = colour;
        }
    }
}

fn blend(img: &mut RgbImage, x: i64, y: i64, colour: Rgb<u8>, alpha: u8) {
    if let (Ok(x), Ok(y)) = (u32::try_from(x), u32::try_from(y)) {
        if let Some(p) = img.get_pixel_mut_checked(x, y) {
            let a = u16::from(alpha);
            for c in 0..3 {
                let old = u16::from(p.0[c]);
                let new = u16::from(colour.0[c]);
                p.0[c] = ((new * a + old * (255 - a)) / 255) as u8;
            }
        }
    }
}

/// A straight line of `thickness` pixels (Bresenham, squares stamped along it).
fn line(img: &mut RgbImage, from: (i64, i64), to: (i64, i64), colour: Rgb<u8>, thickness: i64) {
    let (mut x, mut y) = from;
    let (dx, dy) = ((to.0 - x).abs(), -(to.1 - y).abs());
    let (sx, sy) = (if x < to.0 { 1 } else { -1 }, if y < to.1 { 1 } else { -1 });
    let mut err = dx + dy;
    let half = (thickness - 1) / 2;
    loop {
        for ox in -half..=(thickness - 1 - half) {
            for oy in -half..=(thickness - 1 - half) {
                set(img, x + ox, y + oy, colour);
            }
        }
        if (x, y) == to {
            break;
        }
        let e2 = 2 * err;
        if e2 >= dy {
            err += dy;
            x += sx;
        }
        if e2 <= dx {
            err += dx;
            y += sy;
        }
    }
}

fn disc(img: &mut RgbImage, centre: (i64, i64), radius: i64, colour: Rgb<u8>) {
    for y in -radius..=radius {
        for x in -radius..=radius {
            if x * x + y * y <= radius * radius {
                set(img, centre.0 + x, centre.1 + y, colour);
            }
        }
    }
}

fn square(img: &mut RgbImage, centre: (i64, i64), half: i64, colour: Rgb<u8>) {
    for y in -half..=half {
        for x in -half..=half {
            set(img, centre.0 + x, centre.1 + y, colour);
        }
    }
}

fn rect_outline(img: &mut RgbImage, a: (i64, i64), b: (i64, i64), colour: Rgb<u8>) {
    line(img, a, (b.0, a.1), colour, 1);
    line(img, (b.0, a.1), b, colour, 1);
    line(img, b, (a.0, b.1), colour, 1);
    line(img, (a.0, b.1), a, colour, 1);
}

fn text_width(text: &str, size: RasterHeight) -> i64 {
    (text.chars().count() * get_raster_width(FontWeight::Regular, size)) as i64
}

/// Writes `text` with its top-left corner at `(x, y)`; unknown characters print as `?`.
fn text_at(
    img: &mut RgbImage,
    x: i64,
    y: i64,
    text: &str,
    weight: FontWeight,
    size: RasterHeight,
    colour: Rgb<u8>,
) {
    let advance = get_raster_width(weight, size) as i64;
    for (i, c) in text.chars().enumerate() {
        let Some(glyph) = get_raster(c, weight, size).or_else(|| get_raster('?', weight, size))
        else {
            continue;
        };
        for (gy, row) in glyph.rows().enumerate() {
            for (gx, &alpha) in row.iter().enumerate() {
                if alpha > 0 {
                    blend(
                        img,
                        x + i as i64 * advance + gx as i64,
                        y + gy as i64,
                        colour,
                        alpha,
                    );
                }
            }
        }
    }
}

/// Writes `text` reading bottom to top, starting at `(x, y)` (the bottom-left corner).
fn text_vertical(img: &mut RgbImage, x: i64, y: i64, text: &str, colour: Rgb<u8>) {
    let (weight, size) = (FontWeight::Regular, RasterHeight::Size16);
    let advance = get_raster_width(weight, size) as i64;
    for (i, c) in text.chars().enumerate() {
        let Some(glyph) = get_raster(c, weight, size).or_else(|| get_raster('?', weight, size))
        else {
            continue;
        };
        for (gy, row) in glyph.rows().enumerate() {
            for (gx, &alpha) in row.iter().enumerate() {
                if alpha > 0 {
                    let along = i as i64 * advance + gx as i64;
                    blend(img, x + gy as i64, y - along, colour, alpha);
                }
            }
        }
    }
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
            },
            PlotPoint {
                label: "Info Only (1,0,0)".into(),
                avg_questions: 1.0,
                sr_pct: 20.6,
                spl_pct: 10.43,
            },
            PlotPoint {
                label: "SAIN-D (1,inf,inf)".into(),
                avg_questions: 4.58,
                sr_pct: 25.4,
                spl_pct: 14.17,
            },
        ]
    }

    fn count(img: &RgbImage, colour: Rgb<u8>) -> usize {
        img.pixels().filter(|p| **p == colour).count()
    }

    #[test]
    fn writes_a_png_of_the_asked_size_with_both_series() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("plots/budget_plot.png");
        let spec = PlotSpec::default();
        write_plot(&path, &points(), &spec).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        let img = image::open(&path).unwrap().to_rgb8();
        assert_eq!((img.width(), img.height()), (960, 600));
        // Three SR discs plus the legend's, three SPL squares plus the legend's.
        let disc_px = 113; // pixels of a radius-6 disc
        assert!(
            count(&img, SR_COLOUR) >= 3 * disc_px,
            "{}",
            count(&img, SR_COLOUR)
        );
        assert!(count(&img, SPL_COLOUR) >= 4 * 121);
        // Text was drawn (dark anti-aliased pixels beyond the axes).
        let dark = img
            .pixels()
            .filter(|p| p.0[0] < 100 && p.0[2] < 100)
            .count();
        assert!(dark > 2000, "{dark}");
    }

    #[test]
    fn points_land_where_their_values_say() {
        let spec = PlotSpec::default();
        let img = render_plot(&points()[..1], &spec).unwrap();
        // SR 11.6 % at Avg Q 0: x = left margin, y = 530 - 0.116 * 480.
        let y = (530.0 - 0.116 * 480.0_f64).round() as u32;
        assert_eq!(*img.get_pixel(LEFT_PX as u32 + 3, y), SR_COLOUR);
        let empty = render_plot(&[], &spec).unwrap();
        assert_eq!(count(&empty, SR_COLOUR), 113);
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
        assert_eq!(trim_number(2.5), "2.5");
        assert_eq!(trim_number(4.0), "4");
    }
}
