//! The ground truth of one rendered frame and what each visible object looks like in it.

use std::collections::BTreeMap;

use glam::DVec2;
use sain_models::PixelBox;
use sain_sim::render::{Frame, InstanceImage};
use sain_sim::{Category, House, ObjectId};
use sain_types::{CameraConfig, DepthImage, Pose2};

use crate::config::VisibilityConfig;
use crate::evidence::evidence;

/// Image area the pixel thresholds of [`VisibilityConfig`] refer to (640 x 480).
pub const REFERENCE_PIXELS: f64 = 640.0 * 480.0;

/// What the semantic sensor saw for one frame: instance ids, depth and the camera pose.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameTruth {
    /// The frame's id ([`sain_types::Observation::frame_id`]).
    pub frame_id: u64,
    /// Per-pixel instance ids.
    pub instance_ids: InstanceImage,
    /// Z-depth, metres.
    pub depth_m: DepthImage,
    /// Base pose in the world frame when the frame was rendered.
    pub pose_in_world: Pose2,
}

impl FrameTruth {
    /// The truth of a rendered frame (for the world's current frame:
    /// `FrameTruth::new(world.frame_id(), world.frame(), world.pose_in_world())`).
    pub fn new(frame_id: u64, frame: &Frame, pose_in_world: Pose2) -> Self {
        Self {
            frame_id,
            instance_ids: frame.instance_ids.clone(),
            depth_m: frame.depth_m.clone(),
            pose_in_world,
        }
    }
}

/// One object as it appears in a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectView {
    /// Its instance id.
    pub id: ObjectId,
    /// Its true category.
    pub category: Category,
    /// Visible pixels.
    pub visible_px: usize,
    /// Tight box around its visible pixels.
    pub box_px: PixelBox,
    /// Median z-depth of its visible pixels, metres.
    pub distance_m: f64,
    /// 1 - visible / expected unoccluded pixels, in `[0, 1]` (truncation at the image border
    /// counts as occlusion).
    pub occluded_fraction: f64,
    /// Evidence strength in `[0, 1]`.
    pub evidence: f64,
}

/// A frame with its per-object views, computed once when the frame is published.
#[derive(Debug, Clone)]
pub struct AnalysedFrame {
    /// The truth.
    pub truth: FrameTruth,
    /// Visible objects, by id.
    pub views: Vec<ObjectView>,
    /// Fraction of the image showing objects.
    pub object_px_fraction: f64,
}

impl AnalysedFrame {
    /// The view of an object, if visible.
    pub fn view(&self, id: ObjectId) -> Option<&ObjectView> {
        self.views.iter().find(|v| v.id == id)
    }

    /// Pixels of each object id (0 = background) inside a predicate over pixels, most first.
    pub fn ids_where(&self, inside: impl FnMut(u32, u32) -> bool) -> Vec<(u32, usize)> {
        let ids = &self.truth.instance_ids;
        self.ids_where_within(
            &PixelBox::new(0.0, 0.0, ids.width_px() as f32, ids.height_px() as f32),
            inside,
        )
    }

    /// Like [`AnalysedFrame::ids_where`], visiting only the pixels of `bounds` (clipped).
    pub fn ids_where_within(
        &self,
        bounds: &PixelBox,
        mut inside: impl FnMut(u32, u32) -> bool,
    ) -> Vec<(u32, usize)> {
        let ids = &self.truth.instance_ids;
        let b = bounds.clipped(ids.width_px(), ids.height_px());
        let (u0, v0) = (b.u_min_px.floor() as u32, b.v_min_px.floor() as u32);
        let (u1, v1) = (b.u_max_px.ceil() as u32, b.v_max_px.ceil() as u32);
        let mut counts: BTreeMap<u32, usize> = BTreeMap::new();
        for v in v0..v1 {
            for u in u0..u1 {
                if let Some(id) = ids.get(u, v) {
                    if inside(u, v) {
                        *counts.entry(id).or_default() += 1;
                    }
                }
            }
        }
        let mut out: Vec<(u32, usize)> = counts.into_iter().collect();
        out.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
        out
    }
}

#[derive(Default)]
struct Accumulator {
    count: usize,
    u_min: u32,
    v_min: u32,
    u_max: u32,
    v_max: u32,
    depths_m: Vec<f32>,
}

/// Analyses a frame: per visible object its pixels, box, distance, occlusion and evidence.
pub fn analyse(
    truth: FrameTruth,
    house: &House,
    camera: &CameraConfig,
    visibility: &VisibilityConfig,
) -> AnalysedFrame {
    let ids = &truth.instance_ids;
    let w = ids.width_px().max(1);
    let mut acc: BTreeMap<u32, Accumulator> = BTreeMap::new();
    let depth = truth.depth_m.as_raw_m();
    for (i, &id) in ids.as_raw().iter().enumerate() {
        if id == 0 {
            continue;
        }
        let (u, v) = ((i % w as usize) as u32, (i / w as usize) as u32);
        let a = acc.entry(id).or_insert_with(|| Accumulator {
            u_min: u,
            v_min: v,
            u_max: u,
            v_max: v,
            ..Accumulator::default()
        });
        a.count += 1;
        a.u_min = a.u_min.min(u);
        a.v_min = a.v_min.min(v);
        a.u_max = a.u_max.max(u);
        a.v_max = a.v_max.max(v);
        if let Some(d) = depth.get(i) {
            a.depths_m.push(*d);
        }
    }
    let total_px = (ids.width_px() as usize * ids.height_px() as usize).max(1);
    let object_px: usize = acc.values().map(|a| a.count).sum();
    let intrinsics = camera.intrinsics();
    // Pixel thresholds are for 640x480; scale counts of other image sizes to that.
    let px_scale = REFERENCE_PIXELS / total_px as f64;
    let mut views = Vec::new();
    for (id, mut a) in acc {
        let Some(object) = house.object(ObjectId(id)) else {
            continue;
        };
        let distance_m = median(&mut a.depths_m).max(0.05);
        let expected = expected_pixels(
            object,
            &truth.pose_in_world,
            camera,
            &intrinsics,
            distance_m,
        );
        let occluded_fraction = if expected > 0.0 {
            (1.0 - a.count as f64 / expected).clamp(0.0, 1.0)
        } else {
            0.0
        };
        views.push(ObjectView {
            id: ObjectId(id),
            category: object.annotation.category,
            visible_px: a.count,
            box_px: PixelBox::new(
                a.u_min as f32,
                a.v_min as f32,
                a.u_max as f32 + 1.0,
                a.v_max as f32 + 1.0,
            ),
            distance_m,
            occluded_fraction,
            evidence: evidence(
                visibility,
                a.count as f64 * px_scale,
                distance_m,
                occluded_fraction,
            ),
        });
    }
    AnalysedFrame {
        truth,
        views,
        object_px_fraction: object_px as f64 / total_px as f64,
    }
}

fn median(values: &mut [f32]) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    let mid = values.len() / 2;
    let (_, m, _) = values.select_nth_unstable_by(mid, f32::total_cmp);
    f64::from(*m)
}

/// Pixels the object would cover unoccluded at z-distance `distance_m` (its footprint's extent
/// across the line of sight times its height, clipped to the image), pixels.
fn expected_pixels(
    object: &sain_sim::Object,
    pose: &Pose2,
    camera: &CameraConfig,
    intrinsics: &sain_types::CameraIntrinsics,
    distance_m: f64,
) -> f64 {
    let centre = object.centre_m().truncate();
    let sight = (centre - pose.position_m)
        .try_normalize()
        .unwrap_or(DVec2::X);
    let size = (object.bbox_max_m - object.bbox_min_m).truncate();
    let across_m = (size.x * sight.y).abs() + (size.y * sight.x).abs();
    let width_px = (intrinsics.fx_px * across_m / distance_m).min(f64::from(intrinsics.width_px));
    let h = camera.sensor_height_m;
    let row = |z: f64| intrinsics.cy_px - intrinsics.fy_px * (z - h) / distance_m;
    let top = row(object.bbox_max_m.z).clamp(0.0, f64::from(intrinsics.height_px));
    let bottom = row(object.bbox_min_m.z).clamp(0.0, f64::from(intrinsics.height_px));
    (width_px * (bottom - top).max(0.0)).max(0.0)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use sain_sim::builder::fixtures::{annotation, box_solid, empty_room};
    use sain_sim::render::Renderer;
    use sain_sim::{Colour, Rect, RoomId, RoomType};

    /// A small camera for fast tests.
    pub(crate) fn small_camera() -> CameraConfig {
        CameraConfig {
            width_px: 160,
            height_px: 120,
            ..CameraConfig::default()
        }
    }

    /// A 10 m x 4 m living room with a red chair-sized box (id 1) at (2, 3) and a blue
    /// stool-sized box (id 2) at (8, 1).
    pub(crate) fn scene() -> House {
        let mut b = empty_room(10.0, 4.0);
        b.add_object(
            RoomId(0),
            vec![box_solid(
                Rect::from_centre_size(DVec2::new(2.0, 3.0), DVec2::new(0.5, 0.5)),
                0.0,
                0.9,
                Colour::Red,
            )],
            annotation(Category::Chair, RoomType::LivingRoom, Colour::Red),
        );
        b.add_object(
            RoomId(0),
            vec![box_solid(
                Rect::from_centre_size(DVec2::new(8.0, 1.0), DVec2::new(0.5, 0.5)),
                0.0,
                0.9,
                Colour::Blue,
            )],
            annotation(Category::Stool, RoomType::LivingRoom, Colour::Blue),
        );
        b.build()
    }

    /// The frame seen from `(x_m, 2)` with heading `yaw_rad`.
    pub(crate) fn truth_at(house: &House, x_m: f64, yaw_rad: f64, frame_id: u64) -> FrameTruth {
        let camera = small_camera();
        let renderer = Renderer::new(house, camera).unwrap();
        let pose = Pose2::new(DVec2::new(x_m, 2.0), yaw_rad);
        FrameTruth::new(frame_id, &renderer.render(pose), pose)
    }

    /// The frame seen from `(x_m, 2)` with heading `yaw_rad`, with its colour image.
    pub(crate) fn shot_at(
        house: &House,
        x_m: f64,
        yaw_rad: f64,
        frame_id: u64,
    ) -> (FrameTruth, sain_types::RgbImage) {
        let renderer = Renderer::new(house, small_camera()).unwrap();
        let pose = Pose2::new(DVec2::new(x_m, 2.0), yaw_rad);
        let frame = renderer.render(pose);
        (FrameTruth::new(frame_id, &frame, pose), frame.rgb)
    }

    /// The region of object `id` as a perfect segmenter marks it.
    pub(crate) fn object_region(f: &AnalysedFrame, id: ObjectId) -> sain_models::MarkedRegion {
        let ids = &f.truth.instance_ids;
        let mut mask = sain_models::BinaryMask::new(ids.width_px(), ids.height_px());
        for v in 0..ids.height_px() {
            for u in 0..ids.width_px() {
                if ids.get(u, v) == Some(id.0) {
                    mask.set(u, v, true);
                }
            }
        }
        sain_models::MarkedRegion {
            box_px: f
                .view(id)
                .map_or(PixelBox::new(0.0, 0.0, 0.0, 0.0), |v| v.box_px),
            mask,
        }
    }

    #[test]
    fn nearer_objects_have_more_evidence() {
        let house = scene();
        let cfg = VisibilityConfig::default();
        let f = analyse(truth_at(&house, 0.5, 0.0, 1), &house, &small_camera(), &cfg);
        let chair = f.view(ObjectId(1)).unwrap();
        let stool = f.view(ObjectId(2)).unwrap();
        assert!(
            chair.distance_m > 1.0 && chair.distance_m < 1.6,
            "{}",
            chair.distance_m
        );
        assert!(
            stool.distance_m > 6.5 && stool.distance_m < 7.5,
            "{}",
            stool.distance_m
        );
        assert!(chair.visible_px > stool.visible_px);
        assert!(stool.evidence < chair.evidence);
        assert!(chair.occluded_fraction < 0.5, "{}", chair.occluded_fraction);
        assert!(f.object_px_fraction > 0.0);
        let counts = f.ids_where(|u, v| {
            chair.box_px.u_min_px as u32 <= u
                && u < chair.box_px.u_max_px as u32
                && chair.box_px.v_min_px as u32 <= v
                && v < chair.box_px.v_max_px as u32
        });
        assert_eq!(counts.first().map(|c| c.0), Some(1));
    }
}
