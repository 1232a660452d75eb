//! A picture of a window of a map grid (odometry frame, `+y` up): each cell is `scale` x
//! `scale` pixels, the map at the top left, room to the right and below for a legend
//! ([`MapCanvas::pad`]). Shapes take odometry points and sizes in pixels and are drawn by the
//! drawing layer ([`sain_draw::Canvas`]).

use std::path::Path;

use glam::DVec2;
use sain_core::{CellIndex, GridGeometry};
use sain_draw::{Canvas, DrawError, Rgb};

/// An RGB picture of a window of the map, `scale` pixels per cell, `+y` up.
#[derive(Debug, Clone)]
pub struct MapCanvas {
    geometry: GridGeometry,
    scale: u32,
    canvas: Canvas,
}

impl MapCanvas {
    /// A black canvas, one pixel per cell.
    pub fn new(geometry: GridGeometry) -> Self {
        Self::scaled(geometry, 1)
    }

    /// A black canvas, `scale` pixels per cell side (at least 1).
    pub fn scaled(geometry: GridGeometry, scale: u32) -> Self {
        let scale = scale.max(1);
        Self {
            canvas: Canvas::new(
                geometry.width_cells.saturating_mul(scale),
                geometry.height_cells.saturating_mul(scale),
                [0, 0, 0],
            ),
            geometry,
            scale,
        }
    }

    /// A canvas holding an existing picture of the map window (`scale` pixels per cell,
    /// row-major RGB, top row first).
    pub fn from_rgb(geometry: GridGeometry, scale: u32, rgb: Vec<u8>) -> Result<Self, DrawError> {
        let scale = scale.max(1);
        let canvas = Canvas::from_rgb(
            geometry.width_cells.saturating_mul(scale),
            geometry.height_cells.saturating_mul(scale),
            rgb,
        )?;
        Ok(Self {
            geometry,
            scale,
            canvas,
        })
    }

    /// The drawing surface, for shapes in pixel coordinates.
    pub fn canvas(&mut self) -> &mut Canvas {
        &mut self.canvas
    }

    /// Width of the picture, pixels.
    pub fn width(&self) -> u32 {
        self.canvas.width()
    }

    /// Height of the picture, pixels.
    pub fn height(&self) -> u32 {
        self.canvas.height()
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

    /// Pixel coordinates (continuous, `x` right, `y` down) of an odometry point.
    pub fn pixel_point_of_odom(&self, p: DVec2) -> (f64, f64) {
        let q = (p - self.geometry.origin_in_odom_m) / self.geometry.resolution_m
            * f64::from(self.scale);
        (q.x, f64::from(self.map_height_px()) - q.y)
    }

    /// Pixel (column, row) holding an odometry point; may lie outside the picture.
    pub fn pixel_of_odom(&self, p: DVec2) -> (i64, i64) {
        let (x, y) = self.pixel_point_of_odom(p);
        (clamp_to_i64(x.floor()), clamp_to_i64(y.floor()))
    }

    /// Sets one pixel; pixels outside the picture are ignored.
    pub fn set_pixel(&mut self, px: i64, py: i64, c: Rgb) {
        self.canvas.set_pixel(px, py, c);
    }

    /// Mixes `c` into one pixel with weight `alpha` in `[0, 1]`.
    pub fn blend_pixel(&mut self, px: i64, py: i64, c: Rgb, alpha: f64) {
        self.canvas.blend_pixel(px, py, c, alpha);
    }

    /// The colour of a pixel, if inside.
    pub fn pixel(&self, px: i64, py: i64) -> Option<Rgb> {
        self.canvas.pixel(px, py)
    }

    /// Paints a square of side `2 r + 1` pixels at an odometry point.
    pub fn dot(&mut self, p: DVec2, r: i64, c: Rgb) {
        let (cx, cy) = self.pixel_of_odom(p);
        self.square_px(cx, cy, r, c);
    }

    /// Paints a square of side `2 r + 1` pixels centred on pixel `(cx, cy)`.
    pub fn square_px(&mut self, cx: i64, cy: i64, r: i64, c: Rgb) {
        let r = r.max(0);
        self.canvas.fill_rect(
            cx.saturating_sub(r),
            cy.saturating_sub(r),
            2 * r + 1,
            2 * r + 1,
            c,
        );
    }

    /// Paints a disc of radius `r` pixels at an odometry point.
    pub fn disc(&mut self, p: DVec2, r: f64, c: Rgb) {
        let (x, y) = self.pixel_point_of_odom(p);
        self.canvas.disc(x, y, r, c);
    }

    /// A segment between two odometry points, `half_width` pixels to either side of its
    /// centreline, mixed in with weight `alpha` (1 paints it opaque).
    pub fn segment(&mut self, a: DVec2, b: DVec2, half_width: f64, c: Rgb, alpha: f64) {
        self.polyline(&[a, b], half_width, c, alpha);
    }

    /// A polyline through odometry points, each pixel painted once (so a translucent line
    /// stays even at its joints).
    pub fn polyline(&mut self, points: &[DVec2], half_width: f64, c: Rgb, alpha: f64) {
        let pts: Vec<(f64, f64)> = points
            .iter()
            .map(|p| self.pixel_point_of_odom(*p))
            .collect();
        self.canvas.polyline(&pts, half_width, c, alpha);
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
                if s == 1 {
                    self.canvas.set_pixel(px0, py0, c);
                } else {
                    self.canvas.fill_rect(px0, py0, s, s, c);
                }
            }
        }
    }

    /// A filled pixel rectangle with its top-left corner at `(x, y)`.
    pub fn rect_px(&mut self, x: i64, y: i64, w: i64, h: i64, c: Rgb) {
        self.canvas.fill_rect(x, y, w, h, c);
    }

    /// A one-pixel rectangle outline with its top-left corner at `(x, y)`.
    pub fn frame_px(&mut self, x: i64, y: i64, w: i64, h: i64, c: Rgb) {
        self.canvas.frame_rect(x, y, w, h, c);
    }

    /// Writes `text` at `size_px` pixels (line height) with its top-left corner at pixel
    /// `(x, y)`; returns the width written, pixels.
    pub fn text_px(&mut self, x: i64, y: i64, text: &str, size_px: f32, c: Rgb) -> i64 {
        i64::from(self.canvas.text(x, y, text, size_px, c))
    }

    /// Grows the picture to at least `width_px` x `height_px`, filling new pixels with `bg`;
    /// the map keeps its place at the top left.
    pub fn pad(&mut self, width_px: u32, height_px: u32, bg: Rgb) {
        self.canvas.pad(width_px, height_px, bg);
    }

    /// The picture as an image.
    pub fn to_image(&self) -> image::RgbImage {
        self.canvas.image().clone()
    }

    /// Saves the picture as PNG.
    pub fn save(&self, path: &Path) -> Result<(), DrawError> {
        self.canvas.save_png(path)
    }
}

fn clamp_to_i64(v: f64) -> i64 {
    if v.is_nan() {
        return i64::MIN / 2;
    }
    v.clamp(-1e15, 1e15) as i64
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geometry(w: u32, h: u32) -> GridGeometry {
        GridGeometry::new(0.05, DVec2::new(-1.0, -2.0), w, h).expect("geometry")
    }

    #[test]
    fn pixels_and_odometry_points_agree_at_any_scale() {
        for scale in [1, 3, 4] {
            let c = MapCanvas::scaled(geometry(20, 10), scale);
            assert_eq!((c.width(), c.height()), (20 * scale, 10 * scale));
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
        let mut c = MapCanvas::scaled(g, 2);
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
        assert_eq!(c.pixel(12, 0), None);
        // 0.035 m from the map's corner: pixel 1.4 from the left and from the bottom.
        c.dot(corner + DVec2::splat(0.01), 0, [0, 255, 0]);
        assert_eq!(c.pixel(1, 4), Some([0, 255, 0]));
        assert_eq!(c.pixel(0, 5), Some([255, 0, 0]));
        assert!(c.save(Path::new("/nonexistent-dir/\0/x.png")).is_err());
    }

    #[test]
    fn an_existing_picture_is_kept_and_checked() {
        let g = geometry(3, 2);
        let rgb: Vec<u8> = (0..18).collect();
        let c = MapCanvas::from_rgb(g, 1, rgb.clone()).expect("canvas");
        assert_eq!(c.pixel(1, 0), Some([3, 4, 5]));
        assert_eq!(c.to_image().into_raw(), rgb);
        assert!(MapCanvas::from_rgb(g, 2, rgb).is_err());
    }

    #[test]
    fn segments_cover_their_line_and_blend() {
        let g = geometry(40, 40);
        let mut c = MapCanvas::scaled(g, 1);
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
    fn text_is_drawn_in_the_font() {
        let mut c = MapCanvas::scaled(geometry(60, 20), 1);
        let w = c.text_px(0, 0, "I1 kitchen", 14.0, [255, 255, 255]);
        assert!(w > 30, "{w}");
        assert!(c.to_image().pixels().any(|p| p.0 == [255, 255, 255]));
    }
}
