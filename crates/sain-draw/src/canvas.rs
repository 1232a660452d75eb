//! An RGB picture in pixel coordinates (`x` right, `y` down, pixel `(x, y)` covering
//! `[x, x + 1) x [y, y + 1)`), with shapes drawn by `imageproc` and text in the embedded
//! font. Every shape is clipped to the picture; no input makes drawing panic.

use std::path::Path;

use ab_glyph::PxScale;
use image::{GrayImage, Luma, RgbImage};
use imageproc::drawing::{
    draw_filled_circle_mut, draw_filled_rect_mut, draw_hollow_rect_mut, draw_polygon_mut,
    draw_text_mut,
};
use imageproc::point::Point;
use imageproc::rect::Rect;

use crate::colour::{mix, Rgb};
use crate::font;
use crate::DrawError;

/// Largest coordinate handed to `imageproc`, pixels (far beyond any picture, far below
/// `i32::MAX`, so that no arithmetic on it overflows).
const FAR_PX: f64 = 1.0e6;

/// An RGB picture.
#[derive(Debug, Clone, PartialEq)]
pub struct Canvas {
    image: RgbImage,
}

/// A pixel coordinate rounded into the range `imageproc` handles.
fn px(v: f64) -> i32 {
    if v.is_nan() {
        return -(FAR_PX as i32);
    }
    v.round().clamp(-FAR_PX, FAR_PX) as i32
}

impl Canvas {
    /// A `width_px` x `height_px` picture of colour `bg`.
    pub fn new(width_px: u32, height_px: u32, bg: Rgb) -> Self {
        Self {
            image: RgbImage::from_pixel(width_px, height_px, image::Rgb(bg)),
        }
    }

    /// A canvas over an existing image.
    pub fn from_image(image: RgbImage) -> Self {
        Self { image }
    }

    /// A canvas over a row-major RGB buffer (top row first).
    pub fn from_rgb(width_px: u32, height_px: u32, rgb: Vec<u8>) -> Result<Self, DrawError> {
        let expected = width_px as usize * height_px as usize * 3;
        let actual = rgb.len();
        RgbImage::from_raw(width_px, height_px, rgb)
            .filter(|_| actual == expected)
            .map(Self::from_image)
            .ok_or(DrawError::BufferSize {
                width_px,
                height_px,
                expected,
                actual,
            })
    }

    /// Width, pixels.
    pub fn width(&self) -> u32 {
        self.image.width()
    }

    /// Height, pixels.
    pub fn height(&self) -> u32 {
        self.image.height()
    }

    /// The picture.
    pub fn image(&self) -> &RgbImage {
        &self.image
    }

    /// The picture, taken out.
    pub fn into_image(self) -> RgbImage {
        self.image
    }

    /// The colour of pixel `(x, y)`, if inside.
    pub fn pixel(&self, x: i64, y: i64) -> Option<Rgb> {
        let (x, y) = (u32::try_from(x).ok()?, u32::try_from(y).ok()?);
        self.image.get_pixel_checked(x, y).map(|p| p.0)
    }

    /// Sets one pixel; pixels outside are ignored.
    pub fn set_pixel(&mut self, x: i64, y: i64, c: Rgb) {
        if let (Ok(x), Ok(y)) = (u32::try_from(x), u32::try_from(y)) {
            if let Some(p) = self.image.get_pixel_mut_checked(x, y) {
                p.0 = c;
            }
        }
    }

    /// Mixes `c` into one pixel with weight `alpha` in `[0, 1]`.
    pub fn blend_pixel(&mut self, x: i64, y: i64, c: Rgb, alpha: f64) {
        if let (Ok(x), Ok(y)) = (u32::try_from(x), u32::try_from(y)) {
            if let Some(p) = self.image.get_pixel_mut_checked(x, y) {
                p.0 = mix(p.0, c, alpha);
            }
        }
    }

    /// Paints the whole picture.
    pub fn clear(&mut self, c: Rgb) {
        for p in self.image.pixels_mut() {
            p.0 = c;
        }
    }

    /// A filled rectangle of `w` x `h` pixels with its top-left pixel at `(x, y)`.
    pub fn fill_rect(&mut self, x: i64, y: i64, w: i64, h: i64, c: Rgb) {
        if let Some(r) = rect(x, y, w, h) {
            draw_filled_rect_mut(&mut self.image, r, image::Rgb(c));
        }
    }

    /// The pixels whose centres lie in the rectangle `[x0, x1] x [y0, y1]` (pixel units, any
    /// corner order); at least the pixel holding the rectangle's centre.
    pub fn fill_box(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, c: Rgb) {
        let (xa, xb) = (x0.min(x1), x0.max(x1));
        let (ya, yb) = (y0.min(y1), y0.max(y1));
        let (ia, ib) = ((xa - 0.5).ceil(), (xb - 0.5).floor());
        let (ja, jb) = ((ya - 0.5).ceil(), (yb - 0.5).floor());
        if ib < ia || jb < ja {
            let (cx, cy) = ((xa + xb) / 2.0, (ya + yb) / 2.0);
            self.set_pixel(px(cx.floor()).into(), px(cy.floor()).into(), c);
            return;
        }
        let (ia, ja) = (i64::from(px(ia)), i64::from(px(ja)));
        self.fill_rect(
            ia,
            ja,
            i64::from(px(ib)) - ia + 1,
            i64::from(px(jb)) - ja + 1,
            c,
        );
    }

    /// A one-pixel rectangle outline of `w` x `h` pixels with its top-left pixel at `(x, y)`.
    pub fn frame_rect(&mut self, x: i64, y: i64, w: i64, h: i64, c: Rgb) {
        if let Some(r) = rect(x, y, w, h) {
            draw_hollow_rect_mut(&mut self.image, r, image::Rgb(c));
        }
    }

    /// A filled disc of radius `r` pixels centred on `(cx, cy)`; a radius under half a pixel
    /// paints the one pixel holding the centre.
    pub fn disc(&mut self, cx: f64, cy: f64, r: f64, c: Rgb) {
        if !(r.is_finite() && r >= 0.5) {
            self.set_pixel(px(cx.floor()).into(), px(cy.floor()).into(), c);
            return;
        }
        let r = r.min(FAR_PX);
        draw_filled_circle_mut(
            &mut self.image,
            (px(cx.floor()), px(cy.floor())),
            px(r),
            image::Rgb(c),
        );
    }

    /// The pixels whose centres lie between radius `r_inner` and `r_outer` of `(cx, cy)`.
    pub fn ring(&mut self, cx: f64, cy: f64, r_inner: f64, r_outer: f64, c: Rgb) {
        if !(r_outer.is_finite() && cx.is_finite() && cy.is_finite()) {
            return;
        }
        let r_outer = r_outer.clamp(0.0, FAR_PX);
        let r_inner = r_inner.clamp(0.0, r_outer);
        let (w, h) = (f64::from(self.width()), f64::from(self.height()));
        let (x0, x1) = (
            (cx - r_outer).floor().max(0.0),
            (cx + r_outer).ceil().min(w),
        );
        let (y0, y1) = (
            (cy - r_outer).floor().max(0.0),
            (cy + r_outer).ceil().min(h),
        );
        let mut y = y0;
        while y < y1 {
            let mut x = x0;
            while x < x1 {
                let d = (x + 0.5 - cx).hypot(y + 0.5 - cy);
                if d >= r_inner && d <= r_outer {
                    self.set_pixel(x as i64, y as i64, c);
                }
                x += 1.0;
            }
            y += 1.0;
        }
    }

    /// A filled polygon through `points` (pixel units, open or closed path).
    pub fn polygon(&mut self, points: &[(f64, f64)], c: Rgb) {
        let poly = polygon_points(points, (0.0, 0.0));
        match poly.as_slice() {
            [] => {}
            [p] => self.set_pixel(p.x.into(), p.y.into(), c),
            _ => draw_polygon_mut(&mut self.image, &poly, image::Rgb(c)),
        }
    }

    /// A polyline through `points` (pixel units), `half_width` pixels to either side of its
    /// centreline with round joints, mixed in with weight `alpha` (1 paints it opaque). Each
    /// pixel is painted once, so a translucent line stays even where segments meet.
    pub fn polyline(&mut self, points: &[(f64, f64)], half_width: f64, c: Rgb, alpha: f64) {
        let finite: Vec<(f64, f64)> = points
            .iter()
            .copied()
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .collect();
        if finite.is_empty() {
            return;
        }
        let hw = if half_width.is_finite() {
            half_width.clamp(0.0, FAR_PX)
        } else {
            0.0
        };
        // The coverage mask over the line's bounding box, clipped to the picture.
        let pad = hw.ceil() + 2.0;
        let fold = |f: fn(f64, f64) -> f64, init: f64, pick: fn(&(f64, f64)) -> f64| {
            finite.iter().map(pick).fold(init, f)
        };
        let x0 = (fold(f64::min, f64::INFINITY, |p| p.0) - pad)
            .floor()
            .max(0.0);
        let y0 = (fold(f64::min, f64::INFINITY, |p| p.1) - pad)
            .floor()
            .max(0.0);
        let x1 = (fold(f64::max, f64::NEG_INFINITY, |p| p.0) + pad)
            .ceil()
            .min(f64::from(self.width()));
        let y1 = (fold(f64::max, f64::NEG_INFINITY, |p| p.1) + pad)
            .ceil()
            .min(f64::from(self.height()));
        if x1 <= x0 || y1 <= y0 {
            return;
        }
        let mut mask = GrayImage::new((x1 - x0) as u32, (y1 - y0) as u32);
        let on = Luma([255u8]);
        let origin = (x0, y0);
        for pair in finite.windows(2) {
            if let [a, b] = *pair {
                let (dx, dy) = (b.0 - a.0, b.1 - a.1);
                let len = dx.hypot(dy);
                if len > 0.0 {
                    let (nx, ny) = (-dy / len * hw, dx / len * hw);
                    let quad = [
                        (a.0 + nx, a.1 + ny),
                        (b.0 + nx, b.1 + ny),
                        (b.0 - nx, b.1 - ny),
                        (a.0 - nx, a.1 - ny),
                    ];
                    let poly = polygon_points(&quad, origin);
                    if poly.len() >= 2 {
                        draw_polygon_mut(&mut mask, &poly, on);
                    }
                }
            }
        }
        for &(x, y) in &finite {
            let (mx, my) = (px((x - x0).floor()), px((y - y0).floor()));
            if hw >= 0.5 {
                draw_filled_circle_mut(&mut mask, (mx, my), px(hw), on);
            } else if let (Ok(mx), Ok(my)) = (u32::try_from(mx), u32::try_from(my)) {
                if let Some(p) = mask.get_pixel_mut_checked(mx, my) {
                    *p = on;
                }
            }
        }
        for (mx, my, m) in mask.enumerate_pixels() {
            if m.0[0] > 0 {
                self.blend_pixel(
                    i64::from(mx) + x0 as i64,
                    i64::from(my) + y0 as i64,
                    c,
                    alpha,
                );
            }
        }
    }

    /// Writes `text` at `size_px` pixels (line height) with its top-left corner at
    /// `(x, y)`; returns the width written, pixels.
    pub fn text(&mut self, x: i64, y: i64, text: &str, size_px: f32, c: Rgb) -> u32 {
        let Some(f) = font::font() else {
            return 0;
        };
        if !(size_px.is_finite() && size_px > 0.0) || text.is_empty() {
            return 0;
        }
        let (x, y) = (px(x as f64), px(y as f64));
        draw_text_mut(
            &mut self.image,
            image::Rgb(c),
            x,
            y,
            PxScale::from(size_px),
            f,
            text,
        );
        font::text_size(text, size_px).0
    }

    /// Grows the picture to at least `width_px` x `height_px`, filling new pixels with `bg`;
    /// what is drawn keeps its place at the top left.
    pub fn pad(&mut self, width_px: u32, height_px: u32, bg: Rgb) {
        let (w, h) = (width_px.max(self.width()), height_px.max(self.height()));
        if (w, h) == (self.width(), self.height()) {
            return;
        }
        let mut grown = RgbImage::from_pixel(w, h, image::Rgb(bg));
        for (x, y, p) in self.image.enumerate_pixels() {
            grown.put_pixel(x, y, *p);
        }
        self.image = grown;
    }

    /// Writes the picture as PNG.
    pub fn save_png(&self, path: &Path) -> Result<(), DrawError> {
        save_png(&self.image, path)
    }
}

/// Writes an RGB image as PNG, creating the parent folder.
pub fn save_png(image: &RgbImage, path: &Path) -> Result<(), DrawError> {
    let err = |message: String| DrawError::Write {
        path: path.to_path_buf(),
        message,
    };
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|e| err(e.to_string()))?;
    }
    image
        .save_with_format(path, image::ImageFormat::Png)
        .map_err(|e| err(e.to_string()))
}

/// An `imageproc` rectangle, when `w` and `h` are positive.
fn rect(x: i64, y: i64, w: i64, h: i64) -> Option<Rect> {
    let w = u32::try_from(w.min(FAR_PX as i64))
        .ok()
        .filter(|w| *w > 0)?;
    let h = u32::try_from(h.min(FAR_PX as i64))
        .ok()
        .filter(|h| *h > 0)?;
    Some(Rect::at(px(x as f64), px(y as f64)).of_size(w, h))
}

/// Integer polygon corners relative to `origin`: consecutive repeats and a closing repeat of
/// the first point removed (`imageproc` refuses a closed path).
fn polygon_points(points: &[(f64, f64)], origin: (f64, f64)) -> Vec<Point<i32>> {
    let mut out: Vec<Point<i32>> = Vec::with_capacity(points.len());
    for &(x, y) in points {
        if !(x.is_finite() && y.is_finite()) {
            continue;
        }
        // The corner's pixel: pixel k covers [k, k + 1).
        let p = Point::new(px((x - origin.0).floor()), px((y - origin.1).floor()));
        if out.last() != Some(&p) {
            out.push(p);
        }
    }
    while out.len() > 1 && out.first() == out.last() {
        out.pop();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const W: Rgb = [255, 255, 255];
    const R: Rgb = [255, 0, 0];

    fn count(c: &Canvas, colour: Rgb) -> usize {
        c.image().pixels().filter(|p| p.0 == colour).count()
    }

    #[test]
    fn rectangles_boxes_and_discs_cover_what_they_say() {
        let mut c = Canvas::new(40, 30, W);
        c.fill_rect(2, 3, 4, 5, R);
        assert_eq!(count(&c, R), 20);
        assert_eq!(c.pixel(2, 3), Some(R));
        assert_eq!(c.pixel(6, 3), Some(W));
        c.clear(W);
        c.fill_rect(-5, -5, 0, 10, R);
        c.fill_rect(100, 100, 10, 10, R);
        assert_eq!(count(&c, R), 0);
        // A box of pixel centres: [1, 4] holds the centres 1.5, 2.5, 3.5.
        c.fill_box(1.0, 1.0, 4.0, 2.0, R);
        assert_eq!(count(&c, R), 3);
        c.clear(W);
        // A box thinner than a pixel still shows.
        c.fill_box(10.2, 10.2, 10.3, 10.3, R);
        assert_eq!(c.pixel(10, 10), Some(R));
        c.clear(W);
        c.disc(20.0, 15.0, 5.0, R);
        let n = count(&c, R);
        assert!((60..=100).contains(&n), "{n}");
        c.frame_rect(0, 0, 40, 30, [0, 0, 0]);
        assert_eq!(count(&c, [0, 0, 0]), 2 * 40 + 2 * 28);
        assert_eq!(c.pixel(-1, 0), None);
    }

    #[test]
    fn polylines_are_even_when_translucent_and_clip_safely() {
        let mut c = Canvas::new(60, 40, W);
        c.polyline(&[(5.0, 20.0), (30.0, 20.0), (55.0, 20.0)], 2.0, R, 0.5);
        let half = mix(W, R, 0.5);
        // Painted once: the joint has the same colour as the middle of a segment.
        assert_eq!(c.pixel(30, 20), Some(half));
        assert_eq!(c.pixel(15, 20), Some(half));
        assert_eq!(c.pixel(15, 10), Some(W));
        assert!(c.image().pixels().all(|p| p.0 == W || p.0 == half));
        // Far away, non-finite and single points are harmless.
        c.polyline(&[(-1e30, 5.0), (1e30, 5.0)], 1.0, R, 1.0);
        c.polyline(&[(f64::NAN, 1.0), (3.0, 3.0)], f64::INFINITY, R, 1.0);
        c.polyline(&[], 1.0, R, 1.0);
        c.polygon(&[(1.0, 1.0), (1.0, 1.0)], R);
        c.polygon(&[(1.0, 1.0), (9.0, 1.0), (9.0, 9.0), (1.0, 1.0)], R);
        assert_eq!(c.pixel(7, 3), Some(R));
    }

    #[test]
    fn text_pad_ring_and_buffers() {
        let mut c = Canvas::new(120, 30, W);
        let w = c.text(2, 2, "Kitchen", 18.0, [0, 0, 0]);
        assert!(w > 40, "{w}");
        assert!(count(&c, [0, 0, 0]) > 20);
        assert_eq!(c.text(2, 2, "x", f32::NAN, R), 0);
        c.pad(150, 40, R);
        assert_eq!((c.width(), c.height()), (150, 40));
        assert_eq!(c.pixel(149, 39), Some(R));
        assert_eq!(c.pixel(0, 0), Some(W));
        let mut c = Canvas::new(30, 30, W);
        c.ring(15.0, 15.0, 5.0, 7.0, R);
        assert_eq!(c.pixel(15, 15), Some(W));
        assert_eq!(c.pixel(21, 15), Some(R));
        assert!(Canvas::from_rgb(2, 2, vec![0; 12]).is_ok());
        assert!(matches!(
            Canvas::from_rgb(2, 2, vec![0; 11]),
            Err(DrawError::BufferSize { expected: 12, .. })
        ));
    }
}
