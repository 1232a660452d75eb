//! Object map O: object-centric point clouds with candidate labels.
//!
//! Each detection (a boolean mask over the depth image with a category) is back-projected
//! into the odometry frame, voxel-downsampled, and associated with an existing candidate of
//! the same category when enough of its points lie within `association_distance_m` of that
//! candidate's points; otherwise it starts a new candidate. The radius queries run on a
//! dense voxel grid over the detection's bounding box grown by the radius, loaded once per
//! detection with the nearby candidates' points (an R*-tree over those points answers the
//! same queries when the box is too large for a dense grid). Every candidate has its own stable id, a candidate label (unverified, pending,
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

impl ObjectMapConfig {
    /// Checks every value; the error names the field.
    pub fn validate(&self) -> Result<(), MapError> {
        let bad =
            |field: &'static str, reason: String| Err(MapError::InvalidConfig { field, reason });
        if !(self.voxel_size_m > 1e-4 && self.voxel_size_m.is_finite()) {
            return bad(
                "voxel_size_m",
                format!("must be above 0.0001, got {}", self.voxel_size_m),
            );
        }
        if !(self.association_distance_m > 0.0
            && self.association_distance_m <= 100.0 * self.voxel_size_m)
        {
            return bad(
                "association_distance_m",
                format!(
                    "must be positive and at most 100 voxels, got {}",
                    self.association_distance_m
                ),
            );
        }
        if !(0.0..=1.0).contains(&self.min_association_fraction) {
            return bad(
                "min_association_fraction",
                format!("must be in [0, 1], got {}", self.min_association_fraction),
            );
        }
        if self.pixel_stride == 0 || self.pixel_stride > 64 {
            return bad(
                "pixel_stride",
                format!("must be in 1..=64, got {}", self.pixel_stride),
            );
        }
        if !(self.min_depth_m >= 0.0
            && self.max_depth_m > self.min_depth_m
            && self.max_depth_m.is_finite())
        {
            return bad(
                "max_depth_m",
                format!(
                    "need 0 <= min_depth_m < max_depth_m, got {}..{}",
                    self.min_depth_m, self.max_depth_m
                ),
            );
        }
        if self.depth_outlier_m.is_nan() || self.depth_outlier_m <= 0.0 {
            return bad(
                "depth_outlier_m",
                format!("must be positive, got {}", self.depth_outlier_m),
            );
        }
        Ok(())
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
    /// The voxel of each point (same order as `points_in_odom_m`).
    voxel_keys: Vec<[i64; 3]>,
    /// Smallest and largest voxel key over all points, per axis.
    key_min: [i64; 3],
    key_max: [i64; 3],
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

/// Largest dense association grid, voxels (16 MB of heads); a larger box uses an R*-tree.
const MAX_DENSE_VOXELS: usize = 4 << 20;

/// No entry / no voxel.
const NONE: u32 = u32::MAX;

/// Reusable buffers of the association.
#[derive(Debug, Clone, Default)]
struct Scratch {
    /// Per dense voxel: its first entry in `entries`, or [`NONE`].
    heads: Vec<u32>,
    /// `(next entry of the same voxel, candidate id, point)`.
    entries: Vec<(u32, u32, DVec3)>,
    /// Per dense voxel: the epoch a detection point was last kept there.
    kept: Vec<u32>,
    epoch: u32,
    /// The detection's voxel keys and centres (one per sample kept; duplicates included).
    samples: Vec<([i64; 3], DVec3)>,
    /// Integer offsets within the association radius.
    offsets: Vec<[i64; 3]>,
    offsets_for: Option<(u64, u64)>,
}

/// A dense box of voxels: keys `lo..=hi` per axis.
#[derive(Debug, Clone, Copy)]
struct VoxelBox {
    lo: [i64; 3],
    dims: [usize; 3],
}

impl VoxelBox {
    fn new(lo: [i64; 3], hi: [i64; 3]) -> Option<Self> {
        let mut dims = [0usize; 3];
        for a in 0..3 {
            let span = hi[a].checked_sub(lo[a])?.checked_add(1)?;
            dims[a] = usize::try_from(span).ok()?;
        }
        let n = dims[0].checked_mul(dims[1])?.checked_mul(dims[2])?;
        (n <= MAX_DENSE_VOXELS).then_some(Self { lo, dims })
    }

    fn len(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    fn index(&self, key: [i64; 3]) -> Option<usize> {
        let mut i = 0usize;
        for a in (0..3).rev() {
            let d = usize::try_from(key[a].checked_sub(self.lo[a])?).ok()?;
            if d >= self.dims[a] {
                return None;
            }
            i = i * self.dims[a] + d;
        }
        Some(i)
    }
}

/// The object map.
#[derive(Debug, Clone)]
pub struct ObjectMap {
    config: ObjectMapConfig,
    candidates: Vec<ObjectCandidate>,
    scratch: Scratch,
    /// Use the R*-tree association even for small boxes (tests compare both).
    force_tree: bool,
}

impl ObjectMap {
    /// An empty object map.
    pub fn new(config: ObjectMapConfig) -> Result<Self, MapError> {
        config.validate()?;
        Ok(Self {
            config,
            candidates: Vec::new(),
            scratch: Scratch::default(),
            force_tree: false,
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

    /// The candidate with a point nearest to `point_in_odom_m`, within `max_distance_m`
    /// (ties: the lowest id).
    pub fn nearest_candidate(
        &self,
        point_in_odom_m: DVec3,
        max_distance_m: f64,
    ) -> Option<ObjectId> {
        let mut best: Option<(f64, u32)> = None;
        for c in &self.candidates {
            for p in &c.points_in_odom_m {
                let d2 = p.distance_squared(point_in_odom_m);
                if best.is_none_or(|(bd, _)| d2 < bd) {
                    best = Some((d2, c.id.0));
                }
            }
        }
        let (d2, id) = best?;
        (d2.sqrt() <= max_distance_m).then_some(ObjectId(id))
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
        let mut closest = f64::INFINITY;
        let mut sample_points = std::mem::take(&mut self.scratch.samples);
        sample_points.clear();
        let (mut lo, mut hi) = ([i64::MAX; 3], [i64::MIN; 3]);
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
            for ((l, h), k) in lo.iter_mut().zip(hi.iter_mut()).zip(key) {
                *l = (*l).min(k);
                *h = (*h).max(k);
            }
            let centre = DVec3::new(
                key[0] as f64 + 0.5,
                key[1] as f64 + 0.5,
                key[2] as f64 + 0.5,
            ) * vox;
            sample_points.push((key, centre));
        }
        if sample_points.is_empty() {
            self.scratch.samples = sample_points;
            return Ok(None);
        }
        let reach = self.association_reach_voxels();
        let grown = (
            lo.map(|k| k.saturating_sub(reach)),
            hi.map(|k| k.saturating_add(reach)),
        );
        let dense = if self.force_tree {
            None
        } else {
            VoxelBox::new(grown.0, grown.1)
        };
        let association = match dense {
            Some(b) => self.associate_dense(&sample_points, b, det.category),
            None => self.associate_tree(&sample_points, grown, det.category),
        };
        self.scratch.samples = sample_points;
        let Association {
            points,
            votes,
            existing,
        } = association;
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
                    voxel_keys: Vec::new(),
                    key_min: [i64::MAX; 3],
                    key_max: [i64::MIN; 3],
                });
                id
            }
        };
        let Some(c) = self.candidates.get_mut(id as usize) else {
            return Ok(None);
        };
        for (n, (key, p)) in points.into_iter().enumerate() {
            // `existing[n]`: the candidates that already hold this voxel.
            let already = existing.get(n).is_some_and(|owners| owners.contains(&id));
            if !already {
                c.points_in_odom_m.push(p);
                c.voxel_keys.push(key);
                for ((lo, hi), k) in c.key_min.iter_mut().zip(c.key_max.iter_mut()).zip(key) {
                    *lo = (*lo).min(k);
                    *hi = (*hi).max(k);
                }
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

    /// The association radius in whole voxels, rounded up (every voxel centre within the
    /// radius of a voxel centre lies within this many voxels along each axis).
    fn association_reach_voxels(&self) -> i64 {
        let r = (self.config.association_distance_m / self.config.voxel_size_m).ceil();
        if r.is_finite() && r < 1e6 {
            r as i64 + 1
        } else {
            1_000_000
        }
    }

    /// Candidates of `category` whose points' bounding box meets the key box `lo..=hi`.
    fn nearby_candidates<'s>(
        &'s self,
        category: &'s str,
        lo: [i64; 3],
        hi: [i64; 3],
    ) -> impl Iterator<Item = &'s ObjectCandidate> + 's {
        self.candidates.iter().filter(move |c| {
            c.category == category && (0..3).all(|a| c.key_min[a] <= hi[a] && c.key_max[a] >= lo[a])
        })
    }

    /// Association on a dense voxel grid over `b`: loads the nearby candidates' points, keeps
    /// one point per detection voxel (first seen first) and counts, per candidate, the kept
    /// points with one of its points within the association distance.
    fn associate_dense(
        &mut self,
        samples: &[([i64; 3], DVec3)],
        b: VoxelBox,
        category: &str,
    ) -> Association {
        let d2 = self.config.association_distance_m.powi(2);
        let vox = self.config.voxel_size_m;
        let mut s = std::mem::take(&mut self.scratch);
        // Integer offsets whose centres may lie within the radius (a small margin over the
        // exact bound; the float distance below decides).
        let key = (d2.to_bits(), vox.to_bits());
        if s.offsets_for != Some(key) {
            let reach = self.association_reach_voxels();
            let limit = d2 / (vox * vox) * (1.0 + 1e-9) + 1e-6;
            s.offsets.clear();
            for dz in -reach..=reach {
                for dy in -reach..=reach {
                    for dx in -reach..=reach {
                        if ((dx * dx + dy * dy + dz * dz) as f64) <= limit {
                            s.offsets.push([dx, dy, dz]);
                        }
                    }
                }
            }
            s.offsets_for = Some(key);
        }
        let n = b.len();
        s.heads.clear();
        s.heads.resize(n, NONE);
        s.entries.clear();
        if s.kept.len() < n {
            s.kept.resize(n, 0);
        }
        s.epoch = s.epoch.wrapping_add(1);
        if s.epoch == 0 {
            s.kept.iter_mut().for_each(|k| *k = 0);
            s.epoch = 1;
        }
        let hi = [
            b.lo[0] + b.dims[0] as i64 - 1,
            b.lo[1] + b.dims[1] as i64 - 1,
            b.lo[2] + b.dims[2] as i64 - 1,
        ];
        for c in self.nearby_candidates(category, b.lo, hi) {
            for (k, p) in c.voxel_keys.iter().zip(&c.points_in_odom_m) {
                if let Some(i) = b.index(*k) {
                    if let Some(h) = s.heads.get_mut(i) {
                        s.entries.push((*h, c.id.0, *p));
                        *h = (s.entries.len() - 1) as u32;
                    }
                }
            }
        }
        let mut out = Association::default();
        let mut hit: Vec<u32> = Vec::new();
        for &(k, p) in samples {
            let Some(i) = b.index(k) else {
                continue;
            };
            match s.kept.get_mut(i) {
                Some(e) if *e != s.epoch => *e = s.epoch,
                _ => continue,
            }
            hit.clear();
            let mut owners: Vec<u32> = Vec::new();
            for o in &s.offsets {
                let q = [k[0] + o[0], k[1] + o[1], k[2] + o[2]];
                let Some(j) = b.index(q) else {
                    continue;
                };
                let mut e = s.heads.get(j).copied().unwrap_or(NONE);
                while let Some(&(next, id, point)) = s.entries.get(e as usize) {
                    if *o == [0, 0, 0] {
                        owners.push(id);
                    }
                    if point.distance_squared(p) <= d2 && !hit.contains(&id) {
                        hit.push(id);
                    }
                    e = next;
                }
            }
            out.count(&hit);
            out.points.push((k, p));
            out.existing.push(owners);
        }
        self.scratch = s;
        out
    }

    /// The same association with an R*-tree over the nearby candidates' points, one radius
    /// query per kept point (for boxes too large for a dense grid).
    fn associate_tree(
        &self,
        samples: &[([i64; 3], DVec3)],
        grown: ([i64; 3], [i64; 3]),
        category: &str,
    ) -> Association {
        let d2 = self.config.association_distance_m.powi(2);
        let mut points: Vec<TreePoint> = Vec::new();
        let mut owners_of: std::collections::HashMap<[i64; 3], Vec<u32>> = Default::default();
        for c in self.nearby_candidates(category, grown.0, grown.1) {
            for (k, p) in c.voxel_keys.iter().zip(&c.points_in_odom_m) {
                points.push(GeomWithData::new([p.x, p.y, p.z], c.id.0));
                owners_of.entry(*k).or_default().push(c.id.0);
            }
        }
        let tree = RTree::bulk_load(points);
        let mut keys: HashSet<[i64; 3]> = HashSet::new();
        let mut out = Association::default();
        let mut hit: Vec<u32> = Vec::new();
        for &(k, p) in samples {
            if !keys.insert(k) {
                continue;
            }
            hit.clear();
            for q in tree.locate_within_distance([p.x, p.y, p.z], d2) {
                if !hit.contains(&q.data) {
                    hit.push(q.data);
                }
            }
            out.count(&hit);
            out.points.push((k, p));
            out.existing
                .push(owners_of.get(&k).cloned().unwrap_or_default());
        }
        out
    }
}

/// What the association of one detection found.
#[derive(Debug, Clone, Default)]
struct Association {
    /// One point per voxel of the detection, first seen first: key and centre.
    points: Vec<([i64; 3], DVec3)>,
    /// `(candidate id, points with one of its points within the distance)`, in the order the
    /// candidates were first hit.
    votes: Vec<(u32, usize)>,
    /// Per point: the candidates that already hold its voxel.
    existing: Vec<Vec<u32>>,
}

impl Association {
    fn count(&mut self, hit: &[u32]) {
        for &id in hit {
            match self.votes.iter_mut().find(|v| v.0 == id) {
                Some(v) => v.1 += 1,
                None => self.votes.push((id, 1)),
            }
        }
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
    fn dense_association_equals_the_radius_query_per_point() {
        // Noisy masks: each box's pixels plus a bleed of every pixel within 3 columns of
        // them (onto the walls and floor behind) and a sprinkle of false pixels, seen from
        // poses around the room; both boxes are called "box" so that they compete.
        let k = CameraIntrinsics::from_hfov(160, 120, 79f64.to_radians());
        let poses = [
            Pose2::new(DVec2::ZERO, 0.0),
            Pose2::new(DVec2::new(1.0, 1.5), -0.9),
            Pose2::new(DVec2::new(0.5, 0.0), 0.8),
            Pose2::new(DVec2::new(0.0, 1.0), 1.4),
            Pose2::new(DVec2::new(1.0, -0.5), 0.2),
            Pose2::new(DVec2::new(-1.0, 1.0), 1.2),
        ];
        let mut dense = ObjectMap::new(ObjectMapConfig::default()).unwrap();
        let mut tree = ObjectMap::new(ObjectMapConfig::default()).unwrap();
        tree.force_tree = true;
        let mut frame_id = 0;
        for (n, pose) in poses.iter().enumerate() {
            let t = pose.world_from_camera(1.25);
            let (depth, hits) = scene().render(&k, &t, 10.0);
            for box_index in [4, 5] {
                let w = k.width_px as usize;
                let core: Vec<bool> = hits.iter().map(|h| *h == Hit::Box(box_index)).collect();
                let mask: Vec<bool> = (0..core.len())
                    .map(|i| {
                        let (u, v) = (i % w, i / w);
                        let lo = u.saturating_sub(3);
                        let bleed = (lo..=(u + 3).min(w - 1)).any(|x| core[v * w + x]);
                        bleed || (i * 7919 + n * 104_729) % 997 == 0
                    })
                    .collect();
                let det = Detection {
                    mask: &mask,
                    depth_m: &depth,
                    intrinsics: &k,
                    odom_from_camera: &t,
                    category: "box",
                    frame_id,
                };
                let a = dense.integrate(&det).unwrap();
                let b = tree.integrate(&det).unwrap();
                assert_eq!(a, b, "frame {frame_id}");
                frame_id += 1;
            }
        }
        assert_eq!(dense.candidates(), tree.candidates());
        assert!(dense.candidates().len() >= 2);
        assert!(dense
            .candidates()
            .iter()
            .any(|c| c.history.frames_seen.len() >= 3));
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
