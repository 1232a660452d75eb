//! A tiny exact depth renderer of axis-aligned boxes over a floor, for tests and benchmarks
//! of the maps (the agent crate may not use the world crate).

use glam::{DAffine3, DVec3};
use sain_types::{CameraIntrinsics, DepthImage};

/// What a pixel's ray hit first.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hit {
    /// Nothing within range.
    Nothing,
    /// The floor (`z = 0`) or the ceiling.
    FloorOrCeiling,
    /// The box with this index.
    Box(usize),
}

/// Axis-aligned boxes in the odometry frame, a floor at `z = 0` and an optional ceiling.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BoxScene {
    /// `(min corner, max corner)` of each box, metres.
    pub boxes: Vec<(DVec3, DVec3)>,
    /// Height of a ceiling plane, metres, if any.
    pub ceiling_height_m: Option<f64>,
}

impl BoxScene {
    /// Four walls (each `thickness_m` thick, `height_m` high) around the floor rectangle
    /// `[x0, x1] x [y0, y1]`.
    pub fn room(x0: f64, y0: f64, x1: f64, y1: f64, thickness_m: f64, height_m: f64) -> Self {
        let t = thickness_m;
        let b = |ax: f64, ay: f64, bx: f64, by: f64| {
            (DVec3::new(ax, ay, 0.0), DVec3::new(bx, by, height_m))
        };
        Self {
            boxes: vec![
                b(x0 - t, y0 - t, x1 + t, y0),
                b(x0 - t, y1, x1 + t, y1 + t),
                b(x0 - t, y0, x0, y1),
                b(x1, y0, x1 + t, y1),
            ],
            ceiling_height_m: Some(height_m),
        }
    }

    /// Adds a box.
    pub fn with_box(mut self, min_m: DVec3, max_m: DVec3) -> Self {
        self.boxes.push((min_m, max_m));
        self
    }

    /// Z-depth (clipped to `max_depth_m`) and first hit of every pixel.
    pub fn render(
        &self,
        intrinsics: &CameraIntrinsics,
        odom_from_camera: &DAffine3,
        max_depth_m: f64,
    ) -> (DepthImage, Vec<Hit>) {
        let (w, h) = (intrinsics.width_px, intrinsics.height_px);
        let mut depth = DepthImage::filled(w, h, max_depth_m as f32);
        let mut hits = vec![Hit::Nothing; w as usize * h as usize];
        let o = odom_from_camera.translation;
        for v in 0..h {
            for u in 0..w {
                let [x, y, z] = intrinsics.ray_direction(u, v);
                // With a camera-frame direction of unit z, the ray parameter is the z-depth.
                let d = odom_from_camera.transform_vector3(DVec3::new(x, y, z));
                let mut best = max_depth_m;
                let mut hit = Hit::Nothing;
                if d.z < 0.0 {
                    let t = -o.z / d.z;
                    if t > 0.0 && t < best {
                        best = t;
                        hit = Hit::FloorOrCeiling;
                    }
                }
                if let Some(c) = self.ceiling_height_m {
                    if d.z > 0.0 {
                        let t = (c - o.z) / d.z;
                        if t > 0.0 && t < best {
                            best = t;
                            hit = Hit::FloorOrCeiling;
                        }
                    }
                }
                for (k, (lo, hi)) in self.boxes.iter().enumerate() {
                    if let Some(t) = ray_box(o, d, *lo, *hi) {
                        if t < best {
                            best = t;
                            hit = Hit::Box(k);
                        }
                    }
                }
                let i = v as usize * w as usize + u as usize;
                if let (Some(px), Some(hp)) = (depth.as_raw_m_mut().get_mut(i), hits.get_mut(i)) {
                    *px = best as f32;
                    *hp = hit;
                }
            }
        }
        (depth, hits)
    }
}

/// Entry parameter of a ray into a box (slab method), if it hits in front of the origin.
fn ray_box(o: DVec3, d: DVec3, lo: DVec3, hi: DVec3) -> Option<f64> {
    let mut t0 = 0.0f64;
    let mut t1 = f64::INFINITY;
    for a in 0..3 {
        let (oa, da, la, ha) = (o[a], d[a], lo[a], hi[a]);
        if da.abs() < 1e-12 {
            if oa < la || oa > ha {
                return None;
            }
        } else {
            let (mut ta, mut tb) = ((la - oa) / da, (ha - oa) / da);
            if ta > tb {
                std::mem::swap(&mut ta, &mut tb);
            }
            t0 = t0.max(ta);
            t1 = t1.min(tb);
            if t0 > t1 {
                return None;
            }
        }
    }
    (t0 > 0.0).then_some(t0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;
    use sain_types::Pose2;

    #[test]
    fn wall_ahead_has_its_distance_on_the_axis() {
        let scene = BoxScene::room(-5.0, -5.0, 3.0, 5.0, 0.1, 2.5);
        let k = CameraIntrinsics::from_hfov(64, 48, 79f64.to_radians());
        let t = Pose2::new(DVec2::ZERO, 0.0).world_from_camera(1.25);
        let (depth, hits) = scene.render(&k, &t, 10.0);
        let centre = depth.get_m(32, 24).unwrap();
        assert!((centre - 3.0).abs() < 1e-4, "{centre}");
        assert_eq!(hits[24 * 64 + 32], Hit::Box(3));
        // The bottom row sees the floor.
        assert_eq!(hits[47 * 64 + 32], Hit::FloorOrCeiling);
    }
}
