//! The part of the floor one depth frame saw: a cone of horizontal rays with occlusion.

use glam::DVec2;

use super::{CellIndex, CellRect, GridGeometry};

/// What one frame saw, as a fan of horizontal rays from the camera, each cut at the first
/// obstacle (or at the farthest point the column saw).
///
/// Ray `k` covers image columns `[k * column_stride, (k + 1) * column_stride)`. A cell is
/// *visible* when its centre projects into the image horizontally and lies no farther from
/// the camera than its ray's range. The camera is assumed to have little roll.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameView {
    pub(crate) frame_id: u64,
    pub(crate) geometry: GridGeometry,
    pub(crate) camera_in_odom_m: DVec2,
    pub(crate) camera_cell: CellIndex,
    pub(crate) forward_in_odom: DVec2,
    pub(crate) right_in_odom: DVec2,
    pub(crate) fx_px: f64,
    pub(crate) cx_px: f64,
    pub(crate) width_px: u32,
    pub(crate) column_stride: u32,
    pub(crate) ranges_m: Vec<f32>,
    pub(crate) confidences: Vec<f32>,
    pub(crate) rect: CellRect,
    /// The visible cells (row-major indices of `geometry`), in row-major order.
    pub(crate) visible_cells: Vec<u32>,
    /// The ray of each visible cell.
    pub(crate) visible_rays: Vec<u32>,
    /// Per row holding visible cells: `(row, end)`, the row's cells being
    /// `visible_cells[previous end..end]`.
    pub(crate) visible_rows: Vec<(u32, u32)>,
}

impl FrameView {
    /// An empty view (sees nothing) on a grid.
    pub(crate) fn empty(geometry: GridGeometry) -> Self {
        Self {
            frame_id: 0,
            geometry,
            camera_in_odom_m: DVec2::ZERO,
            camera_cell: CellIndex::new(0, 0),
            forward_in_odom: DVec2::X,
            right_in_odom: DVec2::NEG_Y,
            fx_px: 1.0,
            cx_px: 0.0,
            width_px: 0,
            column_stride: 1,
            ranges_m: Vec::new(),
            confidences: Vec::new(),
            rect: CellRect {
                x0: 0,
                y0: 0,
                x1: 0,
                y1: 0,
            },
            visible_cells: Vec::new(),
            visible_rays: Vec::new(),
            visible_rows: Vec::new(),
        }
    }

    /// Id of the frame this view came from.
    pub fn frame_id(&self) -> u64 {
        self.frame_id
    }

    /// The grid the view was computed on.
    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// Camera position on the floor plane of the odometry frame, metres.
    pub fn camera_in_odom_m(&self) -> DVec2 {
        self.camera_in_odom_m
    }

    /// The cell under the camera.
    pub fn camera_cell(&self) -> CellIndex {
        self.camera_cell
    }

    /// Unit vector of the optical axis projected on the floor, odometry frame.
    pub fn forward_in_odom(&self) -> DVec2 {
        self.forward_in_odom
    }

    /// Range of each ray on the floor plane, metres.
    pub fn ranges_m(&self) -> &[f32] {
        &self.ranges_m
    }

    /// VLFM confidence of each ray: `cos(theta / (hfov / 2) * pi / 2)^2`, with `theta` the
    /// horizontal angle of the ray's centre from the optical axis.
    pub fn confidences(&self) -> &[f32] {
        &self.confidences
    }

    /// Bounding rectangle of all visible cells.
    pub fn rect(&self) -> CellRect {
        self.rect
    }

    /// Number of visible cells.
    pub fn visible_cell_count(&self) -> usize {
        self.visible_cells.len()
    }

    /// Recomputes the bounding rectangle and the visible cells from the camera, axes and
    /// ranges.
    pub(crate) fn update_visibility(&mut self) {
        self.update_rect();
        self.collect_visible_cells();
    }

    /// Recomputes the bounding rectangle from the camera, axes and ranges.
    fn update_rect(&mut self) {
        let g = &self.geometry;
        let mut lo = self.camera_in_odom_m;
        let mut hi = self.camera_in_odom_m;
        let stride = self.column_stride.max(1) as f64;
        for (k, &range_m) in self.ranges_m.iter().enumerate() {
            if range_m <= 0.0 {
                continue;
            }
            for edge in [
                k as f64 * stride,
                ((k + 1) as f64 * stride).min(self.width_px as f64),
            ] {
                let a = (edge - self.cx_px) / self.fx_px;
                let dir = (self.forward_in_odom + self.right_in_odom * a).normalize_or_zero();
                let end = self.camera_in_odom_m + dir * range_m as f64;
                lo = lo.min(end);
                hi = hi.max(end);
            }
        }
        let r = g.resolution_m;
        let to_cell = |p: DVec2| (p - g.origin_in_odom_m) / r;
        let (a, b) = (to_cell(lo), to_cell(hi));
        let clamp_x = |v: f64| v.clamp(0.0, g.width_cells as f64) as u32;
        let clamp_y = |v: f64| v.clamp(0.0, g.height_cells as f64) as u32;
        self.rect = CellRect {
            x0: clamp_x(a.x.floor() - 1.0),
            y0: clamp_y(a.y.floor() - 1.0),
            x1: clamp_x(b.x.floor() + 2.0),
            y1: clamp_y(b.y.floor() + 2.0),
        };
    }

    /// Calls `visit(linear_index, ray)` for every visible cell, in row-major order.
    pub fn for_each_visible_cell(&self, mut visit: impl FnMut(usize, usize)) {
        for (&i, &ray) in self.visible_cells.iter().zip(&self.visible_rays) {
            visit(i as usize, ray as usize);
        }
    }

    /// Calls `visit(row, cells)` for every row holding visible cells, with the row-major
    /// indices of its visible cells, rows in increasing order.
    pub fn for_each_visible_row(&self, mut visit: impl FnMut(u32, &[u32])) {
        let mut start = 0usize;
        for &(y, end) in &self.visible_rows {
            let end = end as usize;
            if let Some(cells) = self.visible_cells.get(start..end) {
                visit(y, cells);
            }
            start = end;
        }
    }

    /// Finds the visible cells: a cell is visible when its centre lies in front of the camera,
    /// projects into the image horizontally and lies within its ray's range. Per row, only
    /// the cells within the longest range of the camera are tested.
    fn collect_visible_cells(&mut self) {
        self.visible_cells.clear();
        self.visible_rays.clear();
        self.visible_rows.clear();
        if self.ranges_m.is_empty() || self.rect.is_empty() {
            return;
        }
        let g = &self.geometry;
        let res = g.resolution_m;
        let (fw, rt) = (self.forward_in_odom, self.right_in_odom);
        let width = g.width_cells as usize;
        let inv_stride = 1.0 / self.column_stride.max(1) as f64;
        let width_px = self.width_px as f64;
        let max_range = self.ranges_m.iter().fold(0.0f32, |a, &b| a.max(b)) as f64;
        let rays = self.ranges_m.len();
        // Where the row's cell centres start, relative to the camera, metres.
        let x0_rel =
            g.origin_in_odom_m.x + (self.rect.x0 as f64 + 0.5) * res - self.camera_in_odom_m.x;
        for y in self.rect.y0..self.rect.y1 {
            let dy = g.origin_in_odom_m.y + (y as f64 + 0.5) * res - self.camera_in_odom_m.y;
            if dy.abs() > max_range {
                continue;
            }
            // Cells farther than the longest range along x cannot be visible.
            let half = (max_range * max_range - dy * dy).max(0.0).sqrt();
            let lo = ((-half - x0_rel) / res).floor().max(0.0) as u32;
            let hi = (((half - x0_rel) / res).ceil() + 1.0).max(0.0) as u32;
            let xa = self.rect.x0.saturating_add(lo).min(self.rect.x1);
            let xb = self.rect.x0.saturating_add(hi).min(self.rect.x1);
            let row = y as usize * width;
            let before = self.visible_cells.len();
            // The forward and lateral offsets are linear along the row.
            let dx0 = x0_rel + (xa - self.rect.x0) as f64 * res;
            let mut fwd = dx0 * fw.x + dy * fw.y;
            let mut lat = dx0 * rt.x + dy * rt.y;
            let (dfwd, dlat) = (fw.x * res, rt.x * res);
            let mut dx = dx0;
            for x in xa..xb {
                if fwd > 0.0 {
                    let u = self.cx_px + self.fx_px * lat / fwd;
                    if u >= 0.0 && u < width_px {
                        let ray = ((u * inv_stride) as usize).min(rays - 1);
                        if let Some(&range_m) = self.ranges_m.get(ray) {
                            let range = range_m as f64;
                            if dx * dx + dy * dy <= range * range {
                                self.visible_cells.push((row + x as usize) as u32);
                                self.visible_rays.push(ray as u32);
                            }
                        }
                    }
                }
                fwd += dfwd;
                lat += dlat;
                dx += res;
            }
            if self.visible_cells.len() > before {
                self.visible_rows.push((y, self.visible_cells.len() as u32));
            }
        }
    }
}

/// VLFM's confidence of a ray at horizontal angle `angle_rad` from the optical axis:
/// `cos(angle / half_fov * pi / 2)^2`, zero outside the field of view.
///
/// ```
/// use sain_core::maps::view::vlfm_confidence;
/// assert!((vlfm_confidence(0.0, 0.7) - 1.0).abs() < 1e-12);
/// assert!(vlfm_confidence(0.7, 0.7).abs() < 1e-12);
/// assert!((vlfm_confidence(0.35, 0.7) - 0.5).abs() < 1e-12);
/// ```
pub fn vlfm_confidence(angle_rad: f64, half_fov_rad: f64) -> f64 {
    if half_fov_rad.is_nan() || half_fov_rad <= 0.0 || angle_rad.abs() >= half_fov_rad {
        return 0.0;
    }
    let c = (angle_rad / half_fov_rad * std::f64::consts::FRAC_PI_2).cos();
    c * c
}

#[cfg(test)]
mod tests {
    use super::*;

    fn view(range_m: f32) -> FrameView {
        let geometry = GridGeometry::centred(0.1, 20.0).unwrap();
        let mut v = FrameView::empty(geometry);
        v.camera_in_odom_m = DVec2::new(0.05, 0.05);
        v.camera_cell = geometry.cell_from_odom(v.camera_in_odom_m).unwrap();
        v.forward_in_odom = DVec2::X;
        v.right_in_odom = DVec2::NEG_Y;
        // 90 degree field of view: fx = cx.
        v.fx_px = 50.0;
        v.cx_px = 50.0;
        v.width_px = 100;
        v.column_stride = 2;
        v.ranges_m = vec![range_m; 50];
        v.confidences = vec![1.0; 50];
        v.update_visibility();
        v
    }

    #[test]
    fn cone_covers_a_quarter_disc() {
        let v = view(3.0);
        let g = *v.geometry();
        let mut n = 0usize;
        v.for_each_visible_cell(|i, _| {
            let p = g.odom_from_cell(g.cell_of_linear(i)) - v.camera_in_odom_m;
            assert!(p.x > 0.0 && p.y.abs() <= p.x + 1e-9 && p.length() <= 3.0 + 1e-9);
            n += 1;
        });
        // A 90 degree sector of radius 30 cells holds about pi * 900 / 4 cells.
        let expected = std::f64::consts::PI * 900.0 / 4.0;
        assert!(
            (n as f64 - expected).abs() < 0.08 * expected,
            "{n} vs {expected}"
        );
    }

    #[test]
    fn zero_range_sees_nothing() {
        let v = view(0.0);
        let mut n = 0;
        v.for_each_visible_cell(|_, _| n += 1);
        assert_eq!(n, 0);
    }
}
