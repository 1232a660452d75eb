//! Value map V: a target-conditioned exploration prior (VLFM's value map).
//!
//! Each frame's image-text score is written over the cells the frame saw, weighted by
//! VLFM's confidence `cos(theta / (hfov / 2) * pi / 2)^2` (`theta` = horizontal angle from the
//! optical axis), and fused with what the cell held:
//! `v = (c_old v_old + c_new v_new) / (c_old + c_new)`,
//! `c = (c_old^2 + c_new^2) / (c_old + c_new)`.

use glam::DVec2;

use super::{CellIndex, FrameView, Frontier, Grid, GridGeometry, MapError};

/// The value map: a value and a confidence per cell.
#[derive(Debug, Clone)]
pub struct ValueMap {
    geometry: GridGeometry,
    value: Vec<f32>,
    confidence: Vec<f32>,
}

/// Fuses a new observation into a cell; returns `(value, confidence)`.
///
/// ```
/// use sain_core::maps::value::fuse;
/// // An empty cell takes the new value and confidence.
/// assert_eq!(fuse(0.0, 0.0, 0.7, 0.5), (0.7, 0.5));
/// // Equal confidences average the values and keep the confidence.
/// let (v, c) = fuse(0.2, 0.5, 0.6, 0.5);
/// assert!((v - 0.4).abs() < 1e-6 && (c - 0.5).abs() < 1e-6);
/// ```
pub fn fuse(
    value_old: f32,
    confidence_old: f32,
    value_new: f32,
    confidence_new: f32,
) -> (f32, f32) {
    let sum = confidence_old + confidence_new;
    if sum.is_nan() || sum <= 0.0 {
        return (value_old, confidence_old);
    }
    (
        (confidence_old * value_old + confidence_new * value_new) / sum,
        (confidence_old * confidence_old + confidence_new * confidence_new) / sum,
    )
}

impl ValueMap {
    /// An empty map (value and confidence zero everywhere) on a grid.
    pub fn new(geometry: GridGeometry) -> Self {
        Self {
            geometry,
            value: vec![0.0; geometry.cell_count()],
            confidence: vec![0.0; geometry.cell_count()],
        }
    }

    /// Where the map lies.
    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// Writes one frame's score (e.g. a BLIP-2 image-text similarity) over the cells the
    /// frame saw. The view must come from a map on the same grid.
    pub fn integrate(&mut self, view: &FrameView, score: f32) -> Result<(), MapError> {
        if view.geometry() != &self.geometry {
            return Err(MapError::GeometryMismatch {
                what: "the frame view and the value map",
            });
        }
        if !score.is_finite() {
            return Err(MapError::InvalidConfig {
                field: "score",
                reason: format!("must be finite, got {score}"),
            });
        }
        let confidences = view.confidences();
        let (value, confidence) = (&mut self.value, &mut self.confidence);
        view.for_each_visible_cell(|i, ray| {
            let c_new = confidences.get(ray).copied().unwrap_or(0.0);
            if let (Some(v), Some(c)) = (value.get_mut(i), confidence.get_mut(i)) {
                let (nv, nc) = fuse(*v, *c, score, c_new);
                *v = nv;
                *c = nc;
            }
        });
        Ok(())
    }

    /// Value of a cell, or `None` off the map.
    pub fn value(&self, cell: CellIndex) -> Option<f32> {
        self.geometry
            .linear_index(cell)
            .and_then(|i| self.value.get(i).copied())
    }

    /// Confidence of a cell, or `None` off the map.
    pub fn confidence(&self, cell: CellIndex) -> Option<f32> {
        self.geometry
            .linear_index(cell)
            .and_then(|i| self.confidence.get(i).copied())
    }

    /// All values, row-major.
    pub fn values(&self) -> &[f32] {
        &self.value
    }

    /// All confidences, row-major.
    pub fn confidences(&self) -> &[f32] {
        &self.confidence
    }

    /// Mean value over the cells whose centres lie within `radius_m` of `centre_in_odom_m`
    /// (cells never seen count as zero); 0 when no cell of the disc is on the map.
    pub fn mean_value_around(&self, centre_in_odom_m: DVec2, radius_m: f64) -> f32 {
        let g = &self.geometry;
        let r_cells = (radius_m.max(0.0) / g.resolution_m).ceil() as i64;
        let c = (centre_in_odom_m - g.origin_in_odom_m) / g.resolution_m;
        let (cx, cy) = (c.x.floor() as i64, c.y.floor() as i64);
        let r2 = radius_m * radius_m;
        let (mut sum, mut n) = (0.0f64, 0u32);
        // Saturating: a far-off or non-finite centre gives an empty window, never an overflow.
        let y0 = cy.saturating_sub(r_cells).max(0);
        let y1 = cy.saturating_add(r_cells).min(g.height_cells as i64 - 1);
        let x0 = cx.saturating_sub(r_cells).max(0);
        let x1 = cx.saturating_add(r_cells).min(g.width_cells as i64 - 1);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let cell = CellIndex::new(x as u32, y as u32);
                if g.odom_from_cell(cell).distance_squared(centre_in_odom_m) > r2 + 1e-12 {
                    continue;
                }
                if let Some(v) = self.value(cell) {
                    sum += v as f64;
                    n += 1;
                }
            }
        }
        if n == 0 {
            0.0
        } else {
            (sum / n as f64) as f32
        }
    }

    /// The paper's basic frontier value `s_val(xi) = Mean(V(N(xi)))`, with `N(xi)` the disc
    /// of `radius_m` around the frontier's waypoint.
    pub fn frontier_value(&self, frontier: &Frontier, radius_m: f64) -> f32 {
        self.mean_value_around(frontier.waypoint_in_odom_m, radius_m)
    }

    /// The values over a window of another grid with the same cell alignment (for drawing).
    pub fn window(&self, geometry: &GridGeometry) -> Option<Grid<f32>> {
        let (ox, oy) = self.geometry.offset_of(geometry)?;
        let mut data = Vec::with_capacity(geometry.cell_count());
        for y in 0..geometry.height_cells as i64 {
            for x in 0..geometry.width_cells as i64 {
                let (gx, gy) = (x + ox, y + oy);
                let v = if gx >= 0 && gy >= 0 {
                    self.value(CellIndex::new(gx as u32, gy as u32))
                        .unwrap_or(0.0)
                } else {
                    0.0
                };
                data.push(v);
            }
        }
        Grid::from_raw(*geometry, data).ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::maps::synthetic::BoxScene;
    use crate::maps::{DepthFrame, ObstacleMap, ObstacleMapConfig};
    use sain_types::{CameraIntrinsics, Pose2};

    fn view_of(map: &mut ObstacleMap, pose: Pose2) -> FrameView {
        let scene = BoxScene::room(-4.0, -4.0, 4.0, 4.0, 0.2, 2.5);
        let k = CameraIntrinsics::from_hfov(160, 120, 79f64.to_radians());
        let t = pose.world_from_camera(1.25);
        let (depth, _) = scene.render(&k, &t, 10.0);
        map.integrate(&DepthFrame {
            depth_m: &depth,
            intrinsics: &k,
            odom_from_camera: &t,
            frame_id: 0,
        })
        .unwrap();
        map.last_view().unwrap().clone()
    }

    fn setup() -> (ObstacleMap, ValueMap) {
        let map = ObstacleMap::new(ObstacleMapConfig {
            size_m: 20.0,
            ..Default::default()
        })
        .unwrap();
        let value = ValueMap::new(*map.geometry());
        (map, value)
    }

    #[test]
    fn confidence_peaks_on_the_optical_axis() {
        let (mut map, mut value) = setup();
        let view = view_of(&mut map, Pose2::new(DVec2::ZERO, 0.0));
        value.integrate(&view, 0.8).unwrap();
        let g = *value.geometry();
        let on_axis = g.cell_from_odom(DVec2::new(2.0, 0.0)).unwrap();
        let off_axis = g.cell_from_odom(DVec2::new(2.0, 1.3)).unwrap();
        let behind = g.cell_from_odom(DVec2::new(-2.0, 0.0)).unwrap();
        assert!((value.value(on_axis).unwrap() - 0.8).abs() < 1e-6);
        let c_on = value.confidence(on_axis).unwrap();
        let c_off = value.confidence(off_axis).unwrap();
        assert!(c_on > 0.99 && c_off > 0.0 && c_off < 0.5, "{c_on} {c_off}");
        assert_eq!(value.confidence(behind), Some(0.0));
    }

    #[test]
    fn fusion_favours_the_confident_view() {
        let (mut map, mut value) = setup();
        let g = *value.geometry();
        let probe = g.cell_from_odom(DVec2::new(2.0, 1.2)).unwrap();
        // Seen off-axis with score 0.2, then straight on with score 1.0.
        let v1 = view_of(&mut map, Pose2::new(DVec2::ZERO, 0.0));
        value.integrate(&v1, 0.2).unwrap();
        let c1 = value.confidence(probe).unwrap();
        let v2 = view_of(&mut map, Pose2::new(DVec2::ZERO, (1.2f64 / 2.0).atan()));
        value.integrate(&v2, 1.0).unwrap();
        let v = value.value(probe).unwrap();
        assert!(c1 < 0.6);
        assert!(v > 0.6 && v < 1.0, "fused value {v}");
    }

    #[test]
    fn frontier_value_is_the_neighbourhood_mean() {
        let g = GridGeometry::new(0.1, DVec2::ZERO, 10, 10).unwrap();
        let mut value = ValueMap::new(g);
        for x in 0..5 {
            for y in 0..10 {
                let i = g.linear_index(CellIndex::new(x, y)).unwrap();
                value.value[i] = 1.0;
            }
        }
        // A disc straddling the boundary x = 0.5 m: half ones, half zeros.
        let m = value.mean_value_around(DVec2::new(0.5, 0.5), 0.2);
        assert!((m - 0.5).abs() < 1e-6, "{m}");
        assert_eq!(value.mean_value_around(DVec2::new(0.25, 0.5), 0.1), 1.0);
        assert_eq!(value.mean_value_around(DVec2::new(50.0, 50.0), 0.1), 0.0);
    }

    #[test]
    fn far_or_non_finite_centres_give_zero_not_a_panic() {
        let (_, value) = setup();
        for c in [
            DVec2::splat(1e300),
            DVec2::splat(-1e300),
            DVec2::new(f64::NAN, 0.0),
            DVec2::new(f64::INFINITY, f64::NEG_INFINITY),
        ] {
            assert_eq!(value.mean_value_around(c, 0.5), 0.0);
            assert!(value
                .mean_value_around(DVec2::ZERO, f64::INFINITY)
                .is_finite());
        }
    }

    #[test]
    fn views_of_another_grid_are_refused() {
        let (mut map, _) = setup();
        let view = view_of(&mut map, Pose2::new(DVec2::ZERO, 0.0));
        let mut other = ValueMap::new(GridGeometry::centred(0.05, 10.0).unwrap());
        assert!(other.integrate(&view, 0.5).is_err());
    }
}
