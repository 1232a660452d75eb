//! Point charts with vertical error bars, drawn with `plotters` on its bitmap backend in the
//! embedded font: a title, axis captions, a grid, one marker per point, its interval as an
//! error bar, labels beside the points placed so that they do not overlap, and a legend.

use image::RgbImage;
use plotters::backend::BitMapBackend;
use plotters::coord::Shift;
use plotters::element::ErrorBar;
use plotters::prelude::*;

use crate::colour::Rgb;
use crate::font::{register_for_charts, CHART_FAMILY};
use crate::labels::{place_labels, LabelBox};
use crate::DrawError;

/// Smallest chart, pixels.
pub const MIN_SIZE_PX: (u32, u32) = (400, 300);

/// The marker of a series.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    /// A filled circle.
    Circle,
    /// A filled square.
    Square,
}

/// One point of a series.
#[derive(Debug, Clone, PartialEq)]
pub struct ChartPoint {
    /// Position on the x axis.
    pub x: f64,
    /// Position on the y axis.
    pub y: f64,
    /// The interval `[low, high]` around `y` drawn as an error bar, if known.
    pub interval: Option<[f64; 2]>,
    /// Text written beside the point, if any.
    pub label: Option<String>,
}

/// A named set of points drawn alike.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Name in the legend.
    pub name: String,
    /// Colour of markers and error bars.
    pub colour: Rgb,
    /// Marker shape.
    pub marker: Marker,
    /// The points.
    pub points: Vec<ChartPoint>,
}

/// Size, captions and axis ranges of a chart.
#[derive(Debug, Clone, PartialEq)]
pub struct ChartSpec {
    /// Title at the top.
    pub title: String,
    /// Caption of the x axis.
    pub x_label: String,
    /// Caption of the y axis.
    pub y_label: String,
    /// The x axis range.
    pub x_range: [f64; 2],
    /// The y axis range.
    pub y_range: [f64; 2],
    /// Width, pixels.
    pub width_px: u32,
    /// Height, pixels.
    pub height_px: u32,
    /// Text shown in the middle when no series has a point.
    pub empty_note: String,
}

fn chart_error<E: std::fmt::Debug>(e: E) -> DrawError {
    DrawError::Chart(format!("{e:?}"))
}

/// A range with finite ends, `lo < hi`.
fn sane_range(r: [f64; 2]) -> (f64, f64) {
    let [lo, hi] = r;
    if lo.is_finite() && hi.is_finite() && hi > lo {
        (lo, hi)
    } else {
        (0.0, 1.0)
    }
}

/// Draws the chart.
pub fn draw_chart(series: &[Series], spec: &ChartSpec) -> Result<RgbImage, DrawError> {
    let (w, h) = (spec.width_px, spec.height_px);
    if w < MIN_SIZE_PX.0 || h < MIN_SIZE_PX.1 || w > 16_384 || h > 16_384 {
        return Err(DrawError::ChartTooSmall {
            width_px: w,
            height_px: h,
            min_width_px: MIN_SIZE_PX.0,
            min_height_px: MIN_SIZE_PX.1,
        });
    }
    if !register_for_charts() {
        return Err(DrawError::Chart("the embedded font does not parse".into()));
    }
    let mut buf = vec![255u8; w as usize * h as usize * 3];
    {
        let backend =
            BitMapBackend::with_buffer_and_format(&mut buf, (w, h)).map_err(chart_error)?;
        let root = backend.into_drawing_area();
        draw_into(&root, series, spec)?;
        root.present().map_err(chart_error)?;
    }
    RgbImage::from_raw(w, h, buf).ok_or(DrawError::BufferSize {
        width_px: w,
        height_px: h,
        expected: w as usize * h as usize * 3,
        actual: 0,
    })
}

fn draw_into(
    root: &DrawingArea<BitMapBackend<'_>, Shift>,
    series: &[Series],
    spec: &ChartSpec,
) -> Result<(), DrawError> {
    root.fill(&WHITE).map_err(chart_error)?;
    let (x_lo, x_hi) = sane_range(spec.x_range);
    let (y_lo, y_hi) = sane_range(spec.y_range);
    let ink = RGBColor(20, 20, 20);
    let mut chart = ChartBuilder::on(root)
        .caption(
            &spec.title,
            (CHART_FAMILY, 22).into_font().style(FontStyle::Bold),
        )
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(64)
        .build_cartesian_2d(x_lo..x_hi, y_lo..y_hi)
        .map_err(chart_error)?;
    chart
        .configure_mesh()
        .x_desc(&spec.x_label)
        .y_desc(&spec.y_label)
        .label_style((CHART_FAMILY, 15).into_font().color(&ink))
        .axis_desc_style((CHART_FAMILY, 16).into_font().color(&ink))
        .light_line_style(RGBColor(240, 240, 240))
        .bold_line_style(RGBColor(220, 220, 220))
        .draw()
        .map_err(chart_error)?;

    let finite = |p: &&ChartPoint| p.x.is_finite() && p.y.is_finite();
    for s in series {
        let colour = RGBColor(s.colour[0], s.colour[1], s.colour[2]);
        let bars = s.points.iter().filter(finite).filter_map(|p| {
            let [lo, hi] = p.interval?;
            (lo.is_finite() && hi.is_finite())
                .then(|| ErrorBar::new_vertical(p.x, lo, p.y, hi, colour.stroke_width(2), 12))
        });
        chart.draw_series(bars).map_err(chart_error)?;
        let pts: Vec<(f64, f64)> = s.points.iter().filter(finite).map(|p| (p.x, p.y)).collect();
        let drawn = match s.marker {
            Marker::Circle => chart.draw_series(
                pts.iter()
                    .map(|&(x, y)| Circle::new((x, y), 6, colour.filled())),
            ),
            Marker::Square => chart.draw_series(pts.iter().map(|&(x, y)| {
                EmptyElement::at((x, y)) + Rectangle::new([(-5, -5), (5, 5)], colour.filled())
            })),
        }
        .map_err(chart_error)?;
        let marker = s.marker;
        drawn
            .label(&s.name)
            .legend(move |(x, y)| -> DynElement<'static, _, _> {
                match marker {
                    Marker::Circle => Circle::new((x + 10, y), 6, colour.filled()).into_dyn(),
                    Marker::Square => {
                        Rectangle::new([(x + 5, y - 5), (x + 15, y + 5)], colour.filled())
                            .into_dyn()
                    }
                }
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.9))
        .border_style(ink)
        .label_font((CHART_FAMILY, 15).into_font().color(&ink))
        .draw()
        .map_err(chart_error)?;

    // Point labels: to the right of their points, moved where they would overlap.
    let label_px = 15.0;
    let font = (CHART_FAMILY, label_px).into_font().color(&ink);
    let mut texts: Vec<&str> = Vec::new();
    let mut wanted: Vec<LabelBox> = Vec::new();
    let mut markers: Vec<LabelBox> = Vec::new();
    for s in series {
        for p in s.points.iter().filter(finite) {
            let (px, py) = chart.backend_coord(&(p.x, p.y));
            let (px, py) = (f64::from(px), f64::from(py));
            markers.push(LabelBox::centred(px, py, 14.0, 14.0));
            if let Some(label) = &p.label {
                let (tw, th) = crate::font::text_size(label, label_px as f32);
                let (tw, th) = (f64::from(tw), f64::from(th));
                wanted.push(LabelBox {
                    x: px + 10.0,
                    y: py - th / 2.0,
                    w: tw,
                    h: th,
                });
                texts.push(label);
            }
        }
    }
    let placed = place_labels(
        &wanted,
        f64::from(spec.width_px),
        f64::from(spec.height_px),
        &markers,
    );
    for (text, b) in texts.iter().zip(&placed) {
        root.draw(&Text::new(
            *text,
            (b.x.round() as i32, b.y.round() as i32),
            font.clone(),
        ))
        .map_err(chart_error)?;
    }
    if series.iter().all(|s| !s.points.iter().any(|p| finite(&p))) {
        let (tw, _) = crate::font::text_size(&spec.empty_note, 16.0);
        let x = (i64::from(spec.width_px) - i64::from(tw)) / 2;
        let y = i64::from(spec.height_px) / 2;
        root.draw(&Text::new(
            spec.empty_note.as_str(),
            (x as i32, y as i32),
            (CHART_FAMILY, 16).into_font().color(&ink),
        ))
        .map_err(chart_error)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> ChartSpec {
        ChartSpec {
            title: "SR and SPL".into(),
            x_label: "Avg Q".into(),
            y_label: "percent".into(),
            x_range: [0.0, 4.0],
            y_range: [0.0, 100.0],
            width_px: 640,
            height_px: 400,
            empty_note: "nothing".into(),
        }
    }

    fn count(img: &RgbImage, c: Rgb) -> usize {
        img.pixels().filter(|p| p.0 == c).count()
    }

    #[test]
    fn points_and_error_bars_are_drawn_in_their_colours() {
        let blue = [31, 119, 180];
        let point = |interval| ChartPoint {
            x: 2.0,
            y: 50.0,
            interval,
            label: Some("SAIN-D".into()),
        };
        let with_bars = [Series {
            name: "SR".into(),
            colour: blue,
            marker: Marker::Circle,
            points: vec![point(Some([20.0, 80.0]))],
        }];
        let without = [Series {
            points: vec![point(None)],
            ..with_bars[0].clone()
        }];
        let a = draw_chart(&with_bars, &spec()).expect("chart");
        let b = draw_chart(&without, &spec()).expect("chart");
        assert_eq!((a.width(), a.height()), (640, 400));
        // The bar adds pixels of the series colour; text is drawn (dark pixels).
        assert!(
            count(&a, blue) > count(&b, blue) + 50,
            "{} {}",
            count(&a, blue),
            count(&b, blue)
        );
        assert!(a.pixels().filter(|p| p.0.iter().all(|c| *c < 60)).count() > 200);
        // Same input, same pixels.
        assert_eq!(a, draw_chart(&with_bars, &spec()).expect("chart"));
    }

    #[test]
    fn small_or_empty_charts() {
        let tiny = ChartSpec {
            width_px: 100,
            ..spec()
        };
        assert!(matches!(
            draw_chart(&[], &tiny),
            Err(DrawError::ChartTooSmall { .. })
        ));
        let bad = ChartSpec {
            x_range: [f64::NAN, 1.0],
            ..spec()
        };
        assert!(draw_chart(&[], &bad).is_ok());
    }
}
