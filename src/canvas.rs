//! An RGB drawing surface over a window of the maps' grid (odometry frame, `+y` up), shared by
//! the commands that draw maps (`sain maps`, `sain run`).
//!
//! Each map cell is `scale` x `scale` pixels. The map occupies the top-left of the picture;
//! [`Canvas::pad`] adds room to the right and below it (for a legend) without moving the map.
//! Shapes take odometry points and sizes in pixels; text uses a 3x5 pixel font.

use std::path::Path;

use anyhow::{Context, Result};
use glam::DVec2;
use sain_core::{CellIndex, GridGeometry};

/// An RGB colour.
pub type Rgb = [u8; 3];

/// An RGB picture of a window of the map, `scale` pixels per cell, `+y` up.
pub struct Canvas {
    geometry: GridGeometry,
    scale: u32,
    width_px: u32,
    height_px: u32,
    rgb: Vec<u8>,
}

impl Canvas {
    /// A black canvas, one pixel per cell.
    pub fn new(geometry: GridGeometry) -> Self {
        Self::scaled(geometry, 1)
    }

    /// A black canvas, `scale` pixels per cell side (at least 1).
    pub fn scaled(geometry: GridGeometry, scale: u32) -> Self {
        let scale = scale.max(1);
        let width_px = geometry.width_cells.saturating_mul(scale);
        let height_px = geometry.height_cells.saturating_mul(scale);
        Self {
            rgb: vec![0; width_px as usize * height_px as usize * 3],
            geometry,
            scale,
            width_px,
            height_px,
        }
    }

    /// A canvas holding an existing picture of the map window (`scale` pixels per cell,
    /// row-major RGB, top row first).
    pub fn from_rgb(geometry: GridGeometry, scale: u32, rgb: Vec<u8>) -> Result<Self> {
        let mut c = Self::scaled(geometry, scale);
        anyhow::ensure!(
            rgb.len() == c.rgb.len(),
            "picture of {} bytes for a {}x{} canvas",
            rgb.len(),
            c.width_px,
            c.height_px
        );
        c.rgb = rgb;
        Ok(c)
    }

    /// Width of the picture, pixels.
    pub fn width(&self) -> u32 {
        self.width_px
    }

    /// Height of the picture, pixels.
    pub fn height(&self) -> u32 {
        self.height_px
    }

    /// Pixels per cell side.
    pub fn scale(&self) -> u32 {
        self.scale
    }

    /// Pixels per metre.
    pub fn pixels_per_m(&self) -> f64 {
        f64::from(self.scale) / self.geometry.resolution_m
    }

    /// Height of the map part, pixels.
    fn map_height_px(&self) -> u32 {
        self.geometry.height_cells.saturating_mul(self.scale)
    }

    /// Odometry position of the centre of the cell under pixel `(px, py)`.
    pub fn odom_of_pixel(&self, px: u32, py: u32) -> DVec2 {
        let row = self
            .geometry
            .height_cells
            .saturating_sub(1)
            .saturating_sub(py / self.scale);
        self.geometry
            .odom_from_cell(CellIndex::new(px / self.scale, row))
    }

    /// Pixel (column, row) holding an odometry point; may lie outside the picture.
    pub fn pixel_of_odom(&self, p: DVec2) -> (i64, i64) {
        let q = (p - self.geometry.origin_in_odom_m) / self.geometry.resolution_m
            * f64::from(self.scale);
        let x = clamp_to_i64(q.x.floor());
        let y = i64::from(self.map_height_px()) - 1 - clamp_to_i64(q.y.floor());
        (x, y)
    }

    /// Sets one pixel; pixels outside the picture are ignored.
    pub fn set_pixel(&mut self, px: i64, py: i64, c: Rgb) {
        if let Some(s) = self.pixel_mut(px, py) {
            s.copy_from_slice(&c);
        }
    }

    /// Mixes `c` into one pixel with weight `alpha` in `[0, 1]`.
    pub fn blend_pixel(&mut self, px: i64, py: i64, c: Rgb, alpha: f64) {
        if let Some(s) = self.pixel_mut(px, py) {
            let old = [s[0], s[1], s[2]];
            s.copy_from_slice(&mix(old, c, alpha));
        }
    }

    /// The colour of a pixel, if inside.
    #[cfg(test)]
    pub fn pixel(&self, px: i64, py: i64) -> Option<Rgb> {
        let i = self.offset(px, py)?;
        let s = self.rgb.get(i..i + 3)?;
        Some([s[0], s[1], s[2]])
    }

    fn offset(&self, px: i64, py: i64) -> Option<usize> {
        if px < 0 || py < 0 || px >= i64::from(self.width_px) || py >= i64::from(self.height_px) {
            return None;
        }
        Some((py as usize * self.width_px as usize + px as usize) * 3)
    }

    fn pixel_mut(&mut self, px: i64, py: i64) -> Option<&mut [u8]> {
        let i = self.offset(px, py)?;
        self.rgb.get_mut(i..i + 3)
    }

    /// Paints a square of side `2 r + 1` pixels at an odometry point.
    pub fn dot(&mut self, p: DVec2, r: i64, c: Rgb) {
        let (cx, cy) = self.pixel_of_odom(p);
        self.square_px(cx, cy, r, c);
    }

    /// Paints a square of side `2 r + 1` pixels centred on pixel `(cx, cy)`.
    pub fn square_px(&mut self, cx: i64, cy: i64, r: i64, c: Rgb) {
        for dy in -r..=r {
            for dx in -r..=r {
                self.set_pixel(cx + dx, cy + dy, c);
            }
        }
    }

    /// Paints a disc of radius `r` pixels at an odometry point.
    pub fn disc(&mut self, p: DVec2, r: f64, c: Rgb) {
        let (cx, cy) = self.pixel_of_odom(p);
        let ri = r.ceil().max(0.0) as i64;
        for dy in -ri..=ri {
            for dx in -ri..=ri {
                if ((dx * dx + dy * dy) as f64) <= r * r {
                    self.set_pixel(cx + dx, cy + dy, c);
                }
            }
        }
    }

    /// A segment between two odometry points, `half_width` pixels to either side of its
    /// centreline, mixed in with weight `alpha` (1 paints it opaque). Each pixel is painted
    /// once, so a translucent segment stays even.
    pub fn segment(&mut self, a: DVec2, b: DVec2, half_width: f64, c: Rgb, alpha: f64) {
        let (ax, ay) = self.pixel_of_odom(a);
        let (bx, by) = self.pixel_of_odom(b);
        let (a, b) = (
            DVec2::new(ax as f64, ay as f64),
            DVec2::new(bx as f64, by as f64),
        );
        let h = half_width.max(0.0);
        let pad = h.ceil() as i64 + 1;
        let (x0, x1) = (ax.min(bx) - pad, ax.max(bx) + pad);
        let (y0, y1) = (ay.min(by) - pad, ay.max(by) + pad);
        // Bound the work for points far outside the picture.
        let (x0, x1) = (x0.max(-1), x1.min(i64::from(self.width_px)));
        let (y0, y1) = (y0.max(-1), y1.min(i64::from(self.height_px)));
        for y in y0..=y1 {
            for x in x0..=x1 {
                let p = DVec2::new(x as f64, y as f64);
                if segment_distance(p, a, b) <= h + 0.5 {
                    self.blend_pixel(x, y, c, alpha);
                }
            }
        }
    }

    /// A polyline through odometry points (see [`Canvas::segment`]). Consecutive segments
    /// overlap at their joints; with `alpha < 1` the joints come out a little stronger.
    pub fn polyline(&mut self, points: &[DVec2], half_width: f64, c: Rgb, alpha: f64) {
        for pair in points.windows(2) {
            if let [a, b] = *pair {
                self.segment(a, b, half_width, c, alpha);
            }
        }
    }

    /// Sets every pixel of the map part from a function of the odometry position of its cell
    /// (called once per cell).
    pub fn fill(&mut self, f: impl Fn(DVec2) -> Rgb) {
        let s = i64::from(self.scale);
        for row in 0..self.geometry.height_cells {
            for col in 0..self.geometry.width_cells {
                let c = f(self.geometry.odom_from_cell(CellIndex::new(col, row)));
                let py0 = i64::from(self.geometry.height_cells - 1 - row) * s;
                let px0 = i64::from(col) * s;
                for dy in 0..s {
                    for dx in 0..s {
                        self.set_pixel(px0 + dx, py0 + dy, c);
                    }
                }
            }
        }
    }

    /// A filled pixel rectangle with its top-left corner at `(x, y)`.
    pub fn rect_px(&mut self, x: i64, y: i64, w: i64, h: i64, c: Rgb) {
        for py in y..y + h {
            for px in x..x + w {
                self.set_pixel(px, py, c);
            }
        }
    }

    /// A one-pixel rectangle outline with its top-left corner at `(x, y)`.
    pub fn frame_px(&mut self, x: i64, y: i64, w: i64, h: i64, c: Rgb) {
        for px in x..x + w {
            self.set_pixel(px, y, c);
            self.set_pixel(px, y + h - 1, c);
        }
        for py in y..y + h {
            self.set_pixel(x, py, c);
            self.set_pixel(x + w - 1, py, c);
        }
    }

    /// Writes `text` in the 3x5 font with its top-left corner at pixel `(x, y)`, `size`
    /// pixels per font pixel. Lower case is drawn as upper case; characters without a glyph
    /// are drawn as spaces. Returns the width drawn, pixels.
    pub fn text_px(&mut self, x: i64, y: i64, text: &str, size: i64, c: Rgb) -> i64 {
        let size = size.max(1);
        let mut left = x;
        for ch in text.chars() {
            let g = glyph(ch.to_ascii_uppercase()).unwrap_or([0; 5]);
            for (row, bits) in g.iter().enumerate() {
                for col in 0..3i64 {
                    if bits >> (2 - col) & 1 == 1 {
                        self.rect_px(left + col * size, y + row as i64 * size, size, size, c);
                    }
                }
            }
            left += 4 * size;
        }
        left - x
    }

    /// Grows the picture to at least `width_px` x `height_px`, filling new pixels with `bg`;
    /// the map keeps its place at the top left.
    pub fn pad(&mut self, width_px: u32, height_px: u32, bg: Rgb) {
        let (w, h) = (width_px.max(self.width_px), height_px.max(self.height_px));
        if (w, h) == (self.width_px, self.height_px) {
            return;
        }
        let mut rgb: Vec<u8> = std::iter::repeat_n(bg, w as usize * h as usize)
            .flatten()
            .collect();
        let old_row = self.width_px as usize * 3;
        for (y, src) in self.rgb.chunks_exact(old_row.max(1)).enumerate() {
            let start = y * w as usize * 3;
            if let Some(dst) = rgb.get_mut(start..start + old_row) {
                dst.copy_from_slice(src);
            }
        }
        self.rgb = rgb;
        self.width_px = w;
        self.height_px = h;
    }

    /// The picture as an image.
    pub fn to_image(&self) -> Result<image::RgbImage> {
        image::RgbImage::from_raw(self.width_px, self.height_px, self.rgb.clone())
            .context("canvas buffer has the wrong size")
    }

    /// Saves the picture as PNG.
    pub fn save(&self, path: &Path) -> Result<()> {
        self.to_image()?
            .save(path)
            .with_context(|| format!("writing {}", path.display()))
    }
}

fn clamp_to_i64(v: f64) -> i64 {
    if v.is_nan() {
        return i64::MIN / 2;
    }
    v.clamp(-1e15, 1e15) as i64
}

/// Distance from `p` to the segment `a`-`b`.
fn segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let len2 = ab.length_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance(a + ab * t)
}

/// `a` mixed with `b`, weight `t` in `[0, 1]` on `b`.
pub fn mix(a: Rgb, b: Rgb, t: f64) -> Rgb {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let m = |x: u8, y: u8| (f64::from(x) + (f64::from(y) - f64::from(x)) * t).round() as u8;
    [m(a[0], b[0]), m(a[1], b[1]), m(a[2], b[2])]
}

/// A distinct colour per id.
pub fn id_colour(id: u32) -> Rgb {
    let mut h = id.wrapping_add(1).wrapping_mul(2_654_435_761);
    h ^= h >> 15;
    [
        (h & 0xff) as u8 | 0x40,
        ((h >> 8) & 0xff) as u8 | 0x40,
        ((h >> 16) & 0xff) as u8 | 0x40,
    ]
}

/// Blue (0) to red (1) through green.
pub fn heat(t: f32) -> Rgb {
    let t = t.clamp(0.0, 1.0);
    let r = (255.0 * (2.0 * t).min(1.0)) as u8;
    let g = (255.0 * (1.0 - (2.0 * t - 1.0).abs())) as u8;
    let b = (255.0 * (1.0 - 2.0 * t).max(0.0)) as u8;
    [r, g, b]
}

/// 3x5 glyphs, one row of three bits per byte (bit 2 = left column).
fn glyph(c: char) -> Option<[u8; 5]> {
    let g = match c {
        'A' => [2, 5, 7, 5, 5],
        'B' => [6, 5, 6, 5, 6],
        'C' => [3, 4, 4, 4, 3],
        'D' => [6, 5, 5, 5, 6],
        'E' => [7, 4, 6, 4, 7],
        'F' => [7, 4, 6, 4, 4],
        'G' => [3, 4, 5, 5, 3],
        'H' => [5, 5, 7, 5, 5],
        'I' => [7, 2, 2, 2, 7],
        'J' => [1, 1, 1, 5, 2],
        'K' => [5, 5, 6, 5, 5],
        'L' => [4, 4, 4, 4, 7],
        'M' => [5, 7, 7, 5, 5],
        'N' => [6, 5, 5, 5, 5],
        'O' => [2, 5, 5, 5, 2],
        'P' => [6, 5, 6, 4, 4],
        'Q' => [2, 5, 5, 6, 3],
        'R' => [6, 5, 6, 5, 5],
        'S' => [3, 4, 2, 1, 6],
        'T' => [7, 2, 2, 2, 2],
        'U' => [5, 5, 5, 5, 7],
        'V' => [5, 5, 5, 5, 2],
        'W' => [5, 5, 7, 7, 5],
        'X' => [5, 5, 2, 5, 5],
        'Y' => [5, 5, 2, 2, 2],
        'Z' => [7, 1, 2, 4, 7],
        '0' => [7, 5, 5, 5, 7],
        '1' => [2, 6, 2, 2, 7],
        '2' => [6, 1, 2, 4, 7],
        '3' => [6, 1, 2, 1, 6],
        '4' => [5, 5, 7, 1, 1],
        '5' => [7, 4, 6, 1, 6],
        '6' => [3, 4, 7, 5, 7],
        '7' => [7, 1, 2, 2, 2],
        '8' => [7, 5, 7, 5, 7],
        '9' => [7, 5, 7, 1, 6],
        '-' => [0, 0, 7, 0, 0],
        '+' => [0, 2, 7, 2, 0],
        '.' => [0, 0, 0, 0, 2],
        ',' => [0, 0, 0, 2, 4],
        ':' => [0, 2, 0, 2, 0],
        '/' => [1, 1, 2, 4, 4],
        '(' => [1, 2, 2, 2, 1],
        ')' => [4, 2, 2, 2, 4],
        '=' => [0, 7, 0, 7, 0],
        '_' => [0, 0, 0, 0, 7],
        '>' => [4, 2, 1, 2, 4],
        '<' => [1, 2, 4, 2, 1],
        '%' => [5, 1, 2, 4, 5],
        '*' => [0, 5, 2, 5, 0],
        '#' => [5, 7, 5, 7, 5],
        ' ' => [0, 0, 0, 0, 0],
        _ => return None,
    };
    Some(g)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geometry(w: u32, h: u32) -> GridGeometry {
        GridGeometry::new(0.05, DVec2::new(-1.0, -2.0), w, h).unwrap()
    }

    #[test]
    fn pixels_and_odometry_points_agree_at_any_scale() {
        for scale in [1, 3, 4] {
            let c = Canvas::scaled(geometry(20, 10), scale);
            assert_eq!((c.width(), c.height()), (20 * scale, 10 * scale));
            // The centre of the cell (2, 7) maps to a pixel whose cell centre is that point.
            let p = geometry(20, 10).odom_from_cell(CellIndex::new(2, 7));
            let (x, y) = c.pixel_of_odom(p);
            assert!(x >= 0 && y >= 0);
            assert_eq!(c.odom_of_pixel(x as u32, y as u32), p);
            // +y is up: row 7 of 10 lies in the top half of the picture.
            assert!(y < i64::from(c.height()) / 2, "y {y}");
        }
    }

    #[test]
    fn fill_paints_whole_cells_and_pad_keeps_the_map() {
        let g = geometry(4, 3);
        let mut c = Canvas::scaled(g, 2);
        let corner = g.odom_from_cell(CellIndex::new(0, 0));
        c.fill(|p| {
            if p == corner {
                [255, 0, 0]
            } else {
                [0, 0, 255]
            }
        });
        // Cell (0, 0) is the bottom-left 2x2 block.
        for (x, y) in [(0, 4), (1, 4), (0, 5), (1, 5)] {
            assert_eq!(c.pixel(x, y), Some([255, 0, 0]));
        }
        assert_eq!(c.pixel(2, 5), Some([0, 0, 255]));
        c.pad(12, 9, [9, 9, 9]);
        assert_eq!((c.width(), c.height()), (12, 9));
        assert_eq!(c.pixel(0, 5), Some([255, 0, 0]));
        assert_eq!(c.pixel(7, 5), Some([0, 0, 255]));
        assert_eq!(c.pixel(8, 0), Some([9, 9, 9]));
        assert_eq!(c.pixel(0, 8), Some([9, 9, 9]));
        assert_eq!(c.pixel(12, 0), None);
        // Shapes still land on the map after padding.
        // 0.035 m from the map's corner: pixel 1.4 from the left and from the bottom.
        c.dot(corner + DVec2::splat(0.01), 0, [0, 255, 0]);
        assert_eq!(c.pixel(1, 4), Some([0, 255, 0]));
        assert_eq!(c.pixel(0, 5), Some([255, 0, 0]));
        assert!(c.save(Path::new("/nonexistent-dir/x.png")).is_err());
    }

    #[test]
    fn an_existing_picture_is_kept_and_checked() {
        let g = geometry(3, 2);
        let rgb: Vec<u8> = (0..18).collect();
        let c = Canvas::from_rgb(g, 1, rgb.clone()).unwrap();
        assert_eq!(c.pixel(1, 0), Some([3, 4, 5]));
        assert_eq!(c.to_image().unwrap().into_raw(), rgb);
        assert!(Canvas::from_rgb(g, 2, rgb).is_err());
    }

    #[test]
    fn segments_cover_their_line_and_blend() {
        let g = geometry(40, 40);
        let mut c = Canvas::scaled(g, 1);
        c.fill(|_| [0, 0, 0]);
        let a = g.odom_from_cell(CellIndex::new(5, 20));
        let b = g.odom_from_cell(CellIndex::new(35, 20));
        c.segment(a, b, 1.0, [200, 100, 50], 0.5);
        let (x, y) = c.pixel_of_odom((a + b) / 2.0);
        assert_eq!(c.pixel(x, y), Some([100, 50, 25]));
        assert_eq!(c.pixel(x, y + 1), Some([100, 50, 25]));
        assert_eq!(c.pixel(x, y + 3), Some([0, 0, 0]));
        // Endpoints far outside do not panic and draw the visible part.
        let far = DVec2::new(1e12, a.y);
        c.segment(a, far, 0.0, [255, 255, 255], 1.0);
        assert_eq!(c.pixel(39, y), Some([255, 255, 255]));
        c.segment(a, DVec2::new(f64::NAN, 0.0), 1.0, [1, 1, 1], 1.0);
    }

    #[test]
    fn text_draws_known_glyphs_and_skips_unknown_ones() {
        let mut c = Canvas::scaled(geometry(30, 10), 1);
        let w = c.text_px(0, 0, "I1", 1, [255, 255, 255]);
        assert_eq!(w, 8);
        // 'I' top row is full, '1' top row is the middle pixel only.
        assert_eq!(c.pixel(0, 0), Some([255, 255, 255]));
        assert_eq!(c.pixel(2, 0), Some([255, 255, 255]));
        assert_eq!(c.pixel(4, 0), Some([0, 0, 0]));
        assert_eq!(c.pixel(5, 0), Some([255, 255, 255]));
        let before = c.to_image().unwrap();
        assert_eq!(c.text_px(10, 0, "~", 2, [255, 0, 0]), 8);
        assert_eq!(c.to_image().unwrap(), before);
        for ch in "abc xyz 0123456789-.:/()*#".chars() {
            assert!(glyph(ch.to_ascii_uppercase()).is_some(), "{ch}");
        }
    }

    #[test]
    fn colours() {
        assert_eq!(mix([0, 0, 0], [200, 100, 50], 0.5), [100, 50, 25]);
        assert_eq!(mix([10, 10, 10], [200, 100, 50], f64::NAN), [10, 10, 10]);
        assert_eq!(heat(0.0), [0, 0, 255]);
        assert_eq!(heat(1.0), [255, 0, 0]);
        assert_ne!(id_colour(1), id_colour(2));
    }
}
