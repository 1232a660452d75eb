//! Measured quality of the built-in perception by distance band (for `sain perception
//! stats`): detection precision and recall; of the descriptions of true detections, the
//! accuracy of the stated visual attributes, the accuracy of the stated room, and the share
//! of descriptions that state every annotated visual attribute exactly (an exact copy).

use serde::{Deserialize, Serialize};

use sain_models::{
    DetectionRequest, Detections, FrameRef, MarkedRegion, ModelError, Perception,
    SegmentationRequest,
};
use sain_sim::{Annotation, Category, RoomType};

use crate::backend::SimPerception;
use crate::describe::{Perceived, PerceivedObject};
use crate::frame_truth::AnalysedFrame;

/// Upper edges of the distance bands, metres; a last band holds everything farther.
pub const BAND_EDGES_M: [f64; 3] = [2.0, 4.0, 6.0];
/// Minimum IoU for a detection to match a ground-truth box.
pub const MATCH_IOU: f32 = 0.5;
/// Ground-truth instances with fewer visible pixels (at 640x480) are not counted as missed.
pub const MIN_COUNTED_PX: f64 = 50.0;

/// Counts of one distance band.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct BandCounts {
    /// Detections matching a visible instance of the queried category.
    pub true_positives: u64,
    /// Detections matching nothing of the queried category.
    pub false_positives: u64,
    /// Visible instances no detection matched.
    pub false_negatives: u64,
    /// Attributes described and compared with the annotation.
    pub attributes_compared: u64,
    /// Of those, stated correctly.
    pub attributes_correct: u64,
    /// Attributes the description left out or hedged.
    pub attributes_missing: u64,
    /// Descriptions of true detections.
    pub descriptions: u64,
    /// Of those, descriptions stating all five visual attributes (colour, material, shape,
    /// size, texture) plainly and exactly as annotated.
    pub exact_copies: u64,
    /// Descriptions stating a room plainly.
    pub rooms_compared: u64,
    /// Of those, naming the room type the object stands in.
    pub rooms_correct: u64,
}

impl BandCounts {
    /// TP / (TP + FP), or `None` without detections.
    pub fn precision(&self) -> Option<f64> {
        let d = self.true_positives + self.false_positives;
        (d > 0).then(|| self.true_positives as f64 / d as f64)
    }

    /// TP / (TP + FN), or `None` without instances.
    pub fn recall(&self) -> Option<f64> {
        let d = self.true_positives + self.false_negatives;
        (d > 0).then(|| self.true_positives as f64 / d as f64)
    }

    /// Correct / compared attributes, or `None` if none were compared.
    pub fn attribute_accuracy(&self) -> Option<f64> {
        (self.attributes_compared > 0)
            .then(|| self.attributes_correct as f64 / self.attributes_compared as f64)
    }

    /// Correct / stated rooms, or `None` if no room was stated.
    pub fn room_accuracy(&self) -> Option<f64> {
        (self.rooms_compared > 0).then(|| self.rooms_correct as f64 / self.rooms_compared as f64)
    }

    /// Exact copies / descriptions, or `None` without descriptions.
    pub fn exact_copy_share(&self) -> Option<f64> {
        (self.descriptions > 0).then(|| self.exact_copies as f64 / self.descriptions as f64)
    }

    /// Adds another band's counts, field by field.
    pub fn add(&mut self, b: &BandCounts) {
        self.true_positives += b.true_positives;
        self.false_positives += b.false_positives;
        self.false_negatives += b.false_negatives;
        self.attributes_compared += b.attributes_compared;
        self.attributes_correct += b.attributes_correct;
        self.attributes_missing += b.attributes_missing;
        self.descriptions += b.descriptions;
        self.exact_copies += b.exact_copies;
        self.rooms_compared += b.rooms_compared;
        self.rooms_correct += b.rooms_correct;
    }
}

/// Counts per distance band (`bands[i]` covers up to `BAND_EDGES_M[i]`, the last the rest).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PerceptionStats {
    /// One entry per band.
    pub bands: [BandCounts; 4],
}

/// The band index of a distance, metres.
pub fn band_of(distance_m: f64) -> usize {
    BAND_EDGES_M
        .iter()
        .position(|e| distance_m < *e)
        .unwrap_or(BAND_EDGES_M.len())
}

/// A label for band `i` ("0-2 m", ..., "6+ m").
pub fn band_label(i: usize) -> String {
    let lower = if i == 0 {
        0.0
    } else {
        BAND_EDGES_M.get(i - 1).copied().unwrap_or(0.0)
    };
    match BAND_EDGES_M.get(i) {
        Some(upper) => format!("{lower:.0}-{upper:.0} m"),
        None => format!("{lower:.0}+ m"),
    }
}

impl PerceptionStats {
    fn band_mut(&mut self, distance_m: f64) -> Option<&mut BandCounts> {
        self.bands.get_mut(band_of(distance_m))
    }

    /// Matches detections of `query` against the frame's visible instances of `query` (greedy
    /// by score, IoU at least [`MATCH_IOU`]) and counts TP / FP / FN by the instance's distance
    /// (a false positive by the distance of the object under the box, else the last band).
    /// Returns the matched instance ids in detection order (`None` for false positives).
    pub fn record_detections(
        &mut self,
        frame: &AnalysedFrame,
        query: Category,
        detections: &Detections,
    ) -> Vec<Option<sain_sim::ObjectId>> {
        let px_scale = crate::frame_truth::REFERENCE_PIXELS
            / (f64::from(frame.truth.instance_ids.width_px())
                * f64::from(frame.truth.instance_ids.height_px()))
            .max(1.0);
        let truth: Vec<_> = frame.views.iter().filter(|v| v.category == query).collect();
        let mut used = vec![false; truth.len()];
        let mut matched = Vec::new();
        for det in &detections.detections {
            let best = truth
                .iter()
                .enumerate()
                .filter(|(i, _)| !used.get(*i).copied().unwrap_or(true))
                .map(|(i, v)| (i, v.box_px.iou(&det.box_px)))
                .filter(|(_, iou)| *iou >= MATCH_IOU)
                .max_by(|a, b| a.1.total_cmp(&b.1));
            match best.and_then(|(i, _)| truth.get(i).map(|v| (i, v))) {
                Some((i, v)) => {
                    if let Some(u) = used.get_mut(i) {
                        *u = true;
                    }
                    if let Some(b) = self.band_mut(v.distance_m) {
                        b.true_positives += 1;
                    }
                    matched.push(Some(v.id));
                }
                None => {
                    let under = frame
                        .views
                        .iter()
                        .filter(|v| v.box_px.iou(&det.box_px) > 0.3)
                        .map(|v| v.distance_m)
                        .next()
                        .unwrap_or(f64::INFINITY);
                    if let Some(b) = self.band_mut(under) {
                        b.false_positives += 1;
                    }
                    matched.push(None);
                }
            }
        }
        for (i, v) in truth.iter().enumerate() {
            if !used.get(i).copied().unwrap_or(true)
                && v.visible_px as f64 * px_scale >= MIN_COUNTED_PX
            {
                if let Some(b) = self.band_mut(v.distance_m) {
                    b.false_negatives += 1;
                }
            }
        }
        matched
    }

    /// Compares what a description states (colour, material, shape, size, texture; room) with
    /// the annotation and the true room type, at the object's distance.
    pub fn record_description(
        &mut self,
        distance_m: f64,
        perceived: &PerceivedObject,
        annotation: &Annotation,
        true_room: Option<RoomType>,
    ) {
        let Some(band) = self.band_mut(distance_m) else {
            return;
        };
        // A colour is right when it is the name this backend gives the object's paint.
        let paint_name =
            crate::colour::name_of(sain_types::LabColour::from_srgb8(annotation.paint_rgb()));
        let checks: [Option<bool>; 5] = [
            stated_equal(&perceived.colour, &paint_name),
            stated_equal(&perceived.material, &annotation.material),
            stated_equal(&perceived.shape, &annotation.shape),
            stated_equal(&perceived.size, &annotation.size),
            stated_equal(&perceived.texture, &annotation.texture),
        ];
        band.descriptions += 1;
        for check in checks {
            match check {
                Some(correct) => {
                    band.attributes_compared += 1;
                    band.attributes_correct += u64::from(correct);
                }
                None => band.attributes_missing += 1,
            }
        }
        if checks.iter().all(|c| *c == Some(true)) {
            band.exact_copies += 1;
        }
        if let (Perceived::Stated(room), Some(truth)) = (&perceived.room, true_room) {
            band.rooms_compared += 1;
            band.rooms_correct += u64::from(*room == truth);
        }
    }

    /// Adds another set of counts.
    pub fn merge(&mut self, other: &PerceptionStats) {
        for (a, b) in self.bands.iter_mut().zip(&other.bands) {
            a.add(b);
        }
    }

    /// Every band added up.
    pub fn total(&self) -> BandCounts {
        let mut all = BandCounts::default();
        for b in &self.bands {
            all.add(b);
        }
        all
    }
}

/// `Some(correct)` for a plainly stated value, `None` when hedged or left out.
fn stated_equal<T: PartialEq>(perceived: &Perceived<T>, truth: &T) -> Option<bool> {
    match perceived {
        Perceived::Stated(v) => Some(v == truth),
        Perceived::Hedged(_) | Perceived::Omitted => None,
    }
}

/// Measures one published frame: detects `query`, counts detections, and for every true
/// positive segments and compares what the description states with the annotation.
pub fn measure_frame(
    backend: &SimPerception,
    frame: FrameRef<'_>,
    query: Category,
    stats: &mut PerceptionStats,
) -> Result<(), ModelError> {
    let f = backend.frame(frame.frame_id)?;
    let detections = backend.detect(frame, &DetectionRequest::phrase(query.name()))?;
    let matched = stats.record_detections(&f, query, &detections);
    for (det, id) in detections.detections.iter().zip(matched) {
        let Some(view) = id.and_then(|id| f.view(id)) else {
            continue;
        };
        let Some(object) = backend.house().object(view.id) else {
            continue;
        };
        let mask = backend
            .segment(frame, &SegmentationRequest { box_px: det.box_px })?
            .mask;
        let region = MarkedRegion {
            box_px: det.box_px,
            mask,
        };
        let Some(perceived) = backend.perceive_region(frame, &region, query.name())? else {
            continue;
        };
        let true_room = backend.house().room(object.room).map(|r| r.room_type);
        stats.record_description(view.distance_m, &perceived, &object.annotation, true_room);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame_truth::tests::{scene, shot_at, small_camera};
    use crate::SimPerceptionConfig;
    use std::sync::Arc;

    #[test]
    fn bands_and_labels() {
        assert_eq!(band_of(0.5), 0);
        assert_eq!(band_of(2.0), 1);
        assert_eq!(band_of(5.9), 2);
        assert_eq!(band_of(60.0), 3);
        assert_eq!(band_of(f64::INFINITY), 3);
        assert_eq!(band_label(0), "0-2 m");
        assert_eq!(band_label(3), "6+ m");
    }

    #[test]
    fn clean_perception_is_perfect_and_noisy_is_not() {
        let house = Arc::new(scene());
        let mut clean = PerceptionStats::default();
        let mut noisy = PerceptionStats::default();
        let b_clean = SimPerception::new(
            house.clone(),
            small_camera(),
            SimPerceptionConfig::oracle_like(),
        )
        .unwrap();
        let b_noisy = SimPerception::new(
            house.clone(),
            small_camera(),
            SimPerceptionConfig::default(),
        )
        .unwrap();
        for k in 0..30u64 {
            let x = 0.5 + (k % 3) as f64;
            let (t, rgb) = shot_at(&house, x, 0.0, k);
            b_clean.publish(t.clone());
            b_noisy.publish(t);
            let frame = FrameRef::new(&rgb, k);
            measure_frame(&b_clean, frame, Category::Chair, &mut clean).unwrap();
            measure_frame(&b_noisy, frame, Category::Chair, &mut noisy).unwrap();
        }
        let near = clean.bands[0];
        assert_eq!(near.recall(), Some(1.0));
        assert_eq!(near.precision(), Some(1.0));
        assert_eq!(near.attribute_accuracy(), Some(1.0));
        let total = |s: &PerceptionStats| {
            s.bands
                .iter()
                .map(|b| b.false_positives + b.false_negatives)
                .sum::<u64>()
        };
        assert_eq!(total(&clean), 0);
        assert!(total(&noisy) > 0, "{noisy:?}");
    }
}
