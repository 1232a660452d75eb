//! Axis-aligned boxes in image pixels.

use serde::{Deserialize, Serialize};

/// An axis-aligned box in image pixel coordinates (`u` right, `v` down, origin at the top-left
/// corner of the top-left pixel). `min` is inclusive, `max` exclusive, so a box covering the
/// single pixel `(3, 4)` is `[3, 4, 4, 5]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PixelBox {
    /// Left edge, pixels.
    pub u_min_px: f32,
    /// Top edge, pixels.
    pub v_min_px: f32,
    /// Right edge, pixels.
    pub u_max_px: f32,
    /// Bottom edge, pixels.
    pub v_max_px: f32,
}

impl PixelBox {
    /// A box from its edges; swaps them if given in the wrong order.
    pub fn new(u_min_px: f32, v_min_px: f32, u_max_px: f32, v_max_px: f32) -> Self {
        Self {
            u_min_px: u_min_px.min(u_max_px),
            v_min_px: v_min_px.min(v_max_px),
            u_max_px: u_max_px.max(u_min_px),
            v_max_px: v_max_px.max(v_min_px),
        }
    }

    /// A box from normalised `[x0, y0, x1, y1]` coordinates in `[0, 1]` (the wire format of
    /// served detectors) and the image size.
    pub fn from_normalised_xyxy(xyxy: [f32; 4], width_px: u32, height_px: u32) -> Self {
        let w = width_px as f32;
        let h = height_px as f32;
        Self::new(xyxy[0] * w, xyxy[1] * h, xyxy[2] * w, xyxy[3] * h)
    }

    /// Normalised `[x0, y0, x1, y1]` for an image of the given size.
    pub fn to_normalised_xyxy(&self, width_px: u32, height_px: u32) -> [f32; 4] {
        let w = (width_px as f32).max(1.0);
        let h = (height_px as f32).max(1.0);
        [
            self.u_min_px / w,
            self.v_min_px / h,
            self.u_max_px / w,
            self.v_max_px / h,
        ]
    }

    /// Width, pixels.
    pub fn width_px(&self) -> f32 {
        (self.u_max_px - self.u_min_px).max(0.0)
    }

    /// Height, pixels.
    pub fn height_px(&self) -> f32 {
        (self.v_max_px - self.v_min_px).max(0.0)
    }

    /// Area, square pixels.
    pub fn area_px2(&self) -> f32 {
        self.width_px() * self.height_px()
    }

    /// The same box clipped to an image of the given size.
    pub fn clipped(&self, width_px: u32, height_px: u32) -> Self {
        let w = width_px as f32;
        let h = height_px as f32;
        Self {
            u_min_px: self.u_min_px.clamp(0.0, w),
            v_min_px: self.v_min_px.clamp(0.0, h),
            u_max_px: self.u_max_px.clamp(0.0, w),
            v_max_px: self.v_max_px.clamp(0.0, h),
        }
    }

    /// Intersection over union with another box, in `[0, 1]` (0 for empty boxes).
    pub fn iou(&self, other: &PixelBox) -> f32 {
        let iw = (self.u_max_px.min(other.u_max_px) - self.u_min_px.max(other.u_min_px)).max(0.0);
        let ih = (self.v_max_px.min(other.v_max_px) - self.v_min_px.max(other.v_min_px)).max(0.0);
        let inter = iw * ih;
        let union = self.area_px2() + other.area_px2() - inter;
        if union > 0.0 {
            inter / union
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalised_round_trip() {
        let b = PixelBox::new(64.0, 48.0, 320.0, 240.0);
        let n = b.to_normalised_xyxy(640, 480);
        assert_eq!(n, [0.1, 0.1, 0.5, 0.5]);
        assert_eq!(PixelBox::from_normalised_xyxy(n, 640, 480), b);
    }

    #[test]
    fn iou_of_half_overlap() {
        let a = PixelBox::new(0.0, 0.0, 2.0, 2.0);
        let b = PixelBox::new(1.0, 0.0, 3.0, 2.0);
        assert!((a.iou(&b) - 1.0 / 3.0).abs() < 1e-6);
        assert_eq!(a.iou(&PixelBox::new(5.0, 5.0, 6.0, 6.0)), 0.0);
    }

    #[test]
    fn new_orders_edges_and_clip_bounds() {
        let b = PixelBox::new(10.0, 9.0, 2.0, 1.0);
        assert_eq!(
            (b.u_min_px, b.v_min_px, b.u_max_px, b.v_max_px),
            (2.0, 1.0, 10.0, 9.0)
        );
        let c = PixelBox::new(-5.0, -5.0, 700.0, 500.0).clipped(640, 480);
        assert_eq!(c.area_px2(), 640.0 * 480.0);
    }
}
