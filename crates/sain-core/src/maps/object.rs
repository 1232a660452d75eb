//! Object map O: object-centric point clouds with candidate labels.
//!
//! Each detection (a boolean mask over the depth image with a category) is back-projected
//! into the odometry frame, voxel-downsampled, and associated with an existing candidate of
//! the same category when enough of its points lie within `association_distance_m` of that
//! candidate's points (nearest neighbours in an R*-tree); otherwise it starts a new
//! candidate. Every candidate has its own stable id, a candidate label (unverified, pending,
//! confirmed, rejected) and its observation history.

use std::collections::HashSet;

use glam::{DAffine3, DVec3};
use rstar::primitives::GeomWithData;
use rstar::RTree;
use sain_types::{CameraIntrinsics, DepthImage};
use serde::{Deserialize, Serialize};

use super::MapError;

/// Where a candidate stands in verification (defined with the verification in `sain-models`,
/// re-exported here).
pub use sain_models::verification::CandidateLabel;

/// Settings of the object map.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ObjectMapConfig {
    /// Side of the voxels point clouds are downsampled to, metres.
    pub voxel_size_m: f64,
    /// A new point matches a candidate when one of its points is this close, metres.
    pub association_distance_m: f64,
    /// A detection joins a candidate when at least this fraction of its points match it.
    pub min_association_fraction: f64,
    /// Only every `pixel_stride`-th row and column of the mask is back-projected.
    pub pixel_stride: u32,
    /// Depth readings at or below this are invalid, metres.
    pub min_depth_m: f64,
    /// Depth readings at or beyond this are "no return", metres.
    pub max_depth_m: f64,
    /// Mask pixels deeper than the mask's median depth by more than this are dropped
    /// (masks bleed onto the background at object edges), metres.
    pub depth_outlier_m: f64,
}

impl Default for ObjectMapConfig {
    fn default() -> Self {
        Self {
            voxel_size_m: 0.05,
            association_distance_m: 0.15,
            min_association_fraction: 0.1,
            pixel_stride: 2,
            min_depth_m: 0.05,
            max_depth_m: 10.0,
            depth_outlier_m: 0.75,
        }
    }
}

/// Stable id of an object candidate (its index in [`ObjectMap::candidates`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct ObjectId(pub u32);

/// How a candidate has been observed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObservationHistory {
    /// The frame where its mask was largest.
    pub best_view_frame_id: u64,
    /// That mask's area, pixels.
    pub best_view_mask_area_px: u32,
    /// Smallest camera-to-object distance over all observations (nearest point), metres.
    pub closest_distance_m: f64,
    /// The frame of that closest observation.
    pub closest_frame_id: u64,
    /// Every frame it was detected in, in order.
    pub frames_seen: Vec<u64>,
}

/// One object instance candidate.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectCandidate {
    /// Stable id.
    pub id: ObjectId,
    /// Detector category ("chair").
    pub category: String,
    /// Verification state.
    pub label: CandidateLabel,
    /// Voxel-downsampled points in the odometry frame, metres.
    pub points_in_odom_m: Vec<DVec3>,
    /// Mean of the points, odometry frame, metres.
    pub centroid_in_odom_m: DVec3,
    /// Observation history.
    pub history: ObservationHistory,
    voxels: HashSet<[i64; 3]>,
}

/// One detection: a mask over a depth frame, with the detector's category.
#[derive(Debug, Clone, Copy)]
pub struct Detection<'a> {
    /// `true` for the object's pixels, row-major, one per depth pixel.
    pub mask: &'a [bool],
    /// Z-depth image, metres.
    pub depth_m: &'a DepthImage,
    /// Intrinsics of the depth image.
    pub intrinsics: &'a CameraIntrinsics,
    /// Camera pose in the odometry frame.
    pub odom_from_camera: &'a DAffine3,
    /// Detector category.
    pub category: &'a str,
    /// Id of the frame.
    pub frame_id: u64,
}

type TreePoint = GeomWithData<[f64; 3], u32>;

/// The object map.
#[derive(Debug, Clone)]
pub struct ObjectMap {
    config: ObjectMapConfig,
    candidates: Vec<ObjectCandidate>,
    tree: RTree<TreePoint>,
}

impl ObjectMap {
    /// An empty object map.
    pub fn new(config: ObjectMapConfig) -> Result<Self, MapError> {
        let bad =
            |field: &'static str, reason: String| Err(MapError::InvalidConfig { field, reason });
        if !(config.voxel_size_m > 1e-4 && config.voxel_size_m.is_finite()) {
            return bad(
                "voxel_size_m",
                format!("must be positive, got {}", config.voxel_size_m),
            );
        }
        if config.association_distance_m.is_nan() || config.association_distance_m <= 0.0 {
            return bad(
                "association_distance_m",
                format!("must be positive, got {}", config.association_distance_m),
            );
        }
        if !(0.0..=1.0).contains(&config.min_association_fraction) {
            return bad(
                "min_association_fraction",
                format!("must be in [0, 1], got {}", config.min_association_fraction),
            );
        }
        if config.pixel_stride == 0 {
            return bad("pixel_stride", "must be positive".to_string());
        }
        Ok(Self {
            config,
            candidates: Vec::new(),
            tree: RTree::new(),
        })
    }

    /// All candidates, by id.
    pub fn candidates(&self) -> &[ObjectCandidate] {
        &self.candidates
    }

    /// One candidate.
    pub fn get(&self, id: ObjectId) -> Option<&ObjectCandidate> {
        self.candidates.get(id.0 as usize)
    }

    /// Sets a candidate's verification state.
    pub fn set_label(&mut self, id: ObjectId, label: CandidateLabel) -> Result<(), MapError> {
        let c = self
            .candidates
            .get_mut(id.0 as usize)
            .ok_or(MapError::UnknownObject(id.0))?;
        c.label = label;
        Ok(())
    }

    /// The candidate with a point nearest to `point_in_odom_m`, within `max_distance_m`.
    pub fn nearest_candidate(
        &self,
        point_in_odom_m: DVec3,
        max_distance_m: f64,
    ) -> Option<ObjectId> {
        let p = self.tree.nearest_neighbor([
            point_in_odom_m.x,
            point_in_odom_m.y,
            point_in_odom_m.z,
        ])?;
        let d = DVec3::from_array(*p.geom()).distance(point_in_odom_m);
        (d <= max_distance_m).then_some(ObjectId(p.data))
    }

    /// Adds one detection. Returns the candidate it was assigned to, or `None` when the mask
    /// held no valid depth.
    pub fn integrate(&mut self, det: &Detection<'_>) -> Result<Option<ObjectId>, MapError> {
        let k = det.intrinsics;
        let depth = det.depth_m;
        if depth.width_px() != k.width_px || depth.height_px() != k.height_px {
            return Err(MapError::ImageSizeMismatch {
                depth_width_px: depth.width_px(),
                depth_height_px: depth.height_px(),
                width_px: k.width_px,
                height_px: k.height_px,
            });
        }
        let n_px = depth.as_raw_m().len();
        if det.mask.len() != n_px {
            return Err(MapError::MaskSizeMismatch {
                expected: n_px,
                actual: det.mask.len(),
            });
        }
        let mask_area = det.mask.iter().filter(|&&m| m).count() as u32;
        let (w, h) = (k.width_px as usize, k.height_px as usize);
        let stride = self.config.pixel_stride as usize;
        let no_return = self.config.max_depth_m - 1e-3;
        let mut samples: Vec<(usize, usize, f64)> = Vec::new();
        for v in (0..h).step_by(stride) {
            for u in (0..w).step_by(stride) {
                let i = v * w + u;
                if det.mask.get(i) != Some(&true) {
                    continue;
                }
                let z = depth.as_raw_m().get(i).copied().unwrap_or(0.0) as f64;
                if z > self.config.min_depth_m && z < no_return {
                    samples.push((u, v, z));
                }
            }
        }
        if samples.is_empty() {
            return Ok(None);
        }
        let mut zs: Vec<f64> = samples.iter().map(|s| s.2).collect();
        zs.sort_by(|a, b| a.total_cmp(b));
        let median = zs.get(zs.len() / 2).copied().unwrap_or(0.0);
        let t = det.odom_from_camera;
        let cam = t.translation;
        let vox = self.config.voxel_size_m;
        let mut keys: HashSet<[i64; 3]> = HashSet::new();
        let mut points: Vec<([i64; 3], DVec3)> = Vec::new();
        let mut closest = f64::INFINITY;
        for &(u, v, z) in &samples {
            if z > median + self.config.depth_outlier_m {
                continue;
            }
            let [x, y, zc] = k.back_project(u as u32, v as u32, z);
            let p = t.transform_point3(DVec3::new(x, y, zc));
            if !p.is_finite() {
                continue;
            }
            closest = closest.min(p.distance(cam));
            let key = [
                (p.x / vox).floor() as i64,
                (p.y / vox).floor() as i64,
                (p.z / vox).floor() as i64,
            ];
            if keys.insert(key) {
                let centre = DVec3::new(
                    key[0] as f64 + 0.5,
                    key[1] as f64 + 0.5,
                    key[2] as f64 + 0.5,
                ) * vox;
                points.push((key, centre));
            }
        }
        if points.is_empty() {
            return Ok(None);
        }
        // Association by nearest neighbours.
        let d2 = self.config.association_distance_m.powi(2);
        let mut votes: Vec<(u32, usize)> = Vec::new();
        let mut hit: Vec<u32> = Vec::new();
        for (_, p) in &points {
            hit.clear();
            for q in self.tree.locate_within_distance([p.x, p.y, p.z], d2) {
                let same = self
                    .candidates
                    .get(q.data as usize)
                    .is_some_and(|c| c.category == det.category);
                if same && !hit.contains(&q.data) {
                    hit.push(q.data);
                }
            }
            for &id in &hit {
                match votes.iter_mut().find(|v| v.0 == id) {
                    Some(v) => v.1 += 1,
                    None => votes.push((id, 1)),
                }
            }
        }
        let needed =
            ((self.config.min_association_fraction * points.len() as f64).ceil() as usize).max(1);
        let best = votes
            .iter()
            .filter(|v| v.1 >= needed)
            .max_by(|a, b| a.1.cmp(&b.1).then(b.0.cmp(&a.0)))
            .map(|v| v.0);
        let id = match best {
            Some(id) => id,
            None => {
                let id = self.candidates.len() as u32;
                self.candidates.push(ObjectCandidate {
                    id: ObjectId(id),
                    category: det.category.to_string(),
                    label: CandidateLabel::Unverified,
                    points_in_odom_m: Vec::new(),
                    centroid_in_odom_m: DVec3::ZERO,
                    history: ObservationHistory {
                        best_view_frame_id: det.frame_id,
                        best_view_mask_area_px: 0,
                        closest_distance_m: f64::INFINITY,
                        closest_frame_id: det.frame_id,
                        frames_seen: Vec::new(),
                    },
                    voxels: HashSet::new(),
                });
                id
            }
        };
        let Some(c) = self.candidates.get_mut(id as usize) else {
            return Ok(None);
        };
        for (key, p) in points {
            if c.voxels.insert(key) {
                c.points_in_odom_m.push(p);
                self.tree.insert(GeomWithData::new([p.x, p.y, p.z], id));
            }
        }
        let sum = c.points_in_odom_m.iter().fold(DVec3::ZERO, |s, p| s + *p);
        c.centroid_in_odom_m = sum / c.points_in_odom_m.len().max(1) as f64;
        let hist = &mut c.history;
        if mask_area > hist.best_view_mask_area_px {
            hist.best_view_mask_area_px = mask_area;
            hist.best_view_frame_id = det.frame_id;
        }
        if closest < hist.closest_distance_m {
            hist.closest_distance_m = closest;
            hist.closest_frame_id = det.frame_id;
        }
        if hist.frames_seen.last() != Some(&det.frame_id) {
            hist.frames_seen.push(det.frame_id);
        }
        Ok(Some(ObjectId(id)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::maps::synthetic::{BoxScene, Hit};
    use glam::DVec2;
    use sain_types::Pose2;

    fn scene() -> BoxScene {
        BoxScene::room(-5.0, -5.0, 5.0, 5.0, 0.2, 2.5)
            .with_box(DVec3::new(2.0, -0.3, 0.0), DVec3::new(2.6, 0.3, 0.8))
            .with_box(DVec3::new(-0.3, 3.0, 0.0), DVec3::new(0.3, 3.6, 0.8))
    }

    fn detect(
        map: &mut ObjectMap,
        pose: Pose2,
        box_index: usize,
        category: &str,
        frame_id: u64,
    ) -> Option<ObjectId> {
        let k = CameraIntrinsics::from_hfov(160, 120, 79f64.to_radians());
        let t = pose.world_from_camera(1.25);
        let (depth, hits) = scene().render(&k, &t, 10.0);
        let mask: Vec<bool> = hits.iter().map(|h| *h == Hit::Box(box_index)).collect();
        map.integrate(&Detection {
            mask: &mask,
            depth_m: &depth,
            intrinsics: &k,
            odom_from_camera: &t,
            category,
            frame_id,
        })
        .unwrap()
    }

    #[test]
    fn a_box_seen_from_two_poses_is_one_object() {
        let mut map = ObjectMap::new(ObjectMapConfig::default()).unwrap();
        let a = detect(&mut map, Pose2::new(DVec2::ZERO, 0.0), 4, "box", 1).unwrap();
        let b = detect(
            &mut map,
            Pose2::new(DVec2::new(1.0, 1.5), -0.9),
            4,
            "box",
            2,
        )
        .unwrap();
        assert_eq!(a, b);
        assert_eq!(map.candidates().len(), 1);
        let c = map.get(a).unwrap();
        assert_eq!(c.history.frames_seen, vec![1, 2]);
        assert_eq!(c.label, CandidateLabel::Unverified);
        // The centroid lies on the box's visible faces: inside its footprint, grown a voxel.
        let p = c.centroid_in_odom_m;
        assert!(
            p.x > 1.9 && p.x < 2.7 && p.y.abs() < 0.4 && p.z < 0.85,
            "{p}"
        );
        // The second pose is closer (about 1.6 m to the box's corner versus 2 m).
        assert_eq!(c.history.closest_frame_id, 2);
        assert!(c.history.closest_distance_m < 2.0);
        // Every point belongs to the box surface (within a voxel).
        for q in &c.points_in_odom_m {
            assert!(
                q.x > 1.94 && q.x < 2.66 && q.y.abs() < 0.36 && q.z < 0.86,
                "{q}"
            );
        }
    }

    #[test]
    fn separate_boxes_and_categories_are_separate_candidates() {
        let mut map = ObjectMap::new(ObjectMapConfig::default()).unwrap();
        let a = detect(&mut map, Pose2::new(DVec2::ZERO, 0.0), 4, "box", 1).unwrap();
        let b = detect(&mut map, Pose2::new(DVec2::ZERO, 1.57), 5, "box", 2).unwrap();
        let c = detect(&mut map, Pose2::new(DVec2::ZERO, 0.0), 4, "crate", 3).unwrap();
        assert_ne!(a, b);
        assert_ne!(a, c);
        assert_eq!(map.candidates().len(), 3);
        map.set_label(b, CandidateLabel::Confirmed).unwrap();
        assert_eq!(map.get(b).unwrap().label, CandidateLabel::Confirmed);
        assert!(map
            .set_label(ObjectId(42), CandidateLabel::Rejected)
            .is_err());
        let near = map.nearest_candidate(DVec3::new(0.0, 3.0, 0.4), 0.2);
        assert_eq!(near, Some(b));
        assert_eq!(
            map.nearest_candidate(DVec3::new(-4.0, -4.0, 0.4), 0.2),
            None
        );
    }

    #[test]
    fn empty_or_wrong_masks() {
        let mut map = ObjectMap::new(ObjectMapConfig::default()).unwrap();
        // Box 5 is behind the camera: empty mask.
        assert_eq!(
            detect(&mut map, Pose2::new(DVec2::ZERO, -1.57), 5, "box", 1),
            None
        );
        let k = CameraIntrinsics::from_hfov(16, 12, 1.2);
        let depth = DepthImage::filled(16, 12, 1.0);
        let t = DAffine3::IDENTITY;
        let err = map.integrate(&Detection {
            mask: &[true; 5],
            depth_m: &depth,
            intrinsics: &k,
            odom_from_camera: &t,
            category: "box",
            frame_id: 0,
        });
        assert!(matches!(
            err,
            Err(MapError::MaskSizeMismatch {
                expected: 192,
                actual: 5
            })
        ));
    }
}
