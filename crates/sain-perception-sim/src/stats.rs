//! Measured quality of the built-in perception: detection precision and recall, and attribute
//! accuracy of descriptions, by distance band (for `sain perception stats`).

use serde::{Deserialize, Serialize};

use sain_models::{
    Attribute, BuiltinLanguage, DescribeRequest, DetectionRequest, Detections, FrameRef,
    MarkedRegion, ModelError, Perception, SegmentationRequest, Vlm,
};
use sain_sim::{Annotation, Category};
use sain_types::RgbImage;

use crate::backend::SimPerception;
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

    /// Compares the facts read from a description with the annotation (colour, material,
    /// shape, size, texture, room) at the object's distance.
    pub fn record_attributes(
        &mut self,
        distance_m: f64,
        described: &sain_models::TargetFacts,
        annotation: &Annotation,
        room_name: &str,
    ) {
        let truth: [(Attribute, &str); 6] = [
            (Attribute::Colour, annotation.colour.name()),
            (Attribute::Material, annotation.material.name()),
            (Attribute::Shape, annotation.shape.name()),
            (Attribute::Size, annotation.size.name()),
            (Attribute::Texture, annotation.texture.name()),
            (Attribute::Room, room_name),
        ];
        let Some(band) = self.band_mut(distance_m) else {
            return;
        };
        for (attribute, value) in truth {
            let said: Vec<&str> = described.values(attribute).collect();
            if said.is_empty() {
                band.attributes_missing += 1;
            } else {
                band.attributes_compared += 1;
                if said.contains(&value) {
                    band.attributes_correct += 1;
                }
            }
        }
    }

    /// Adds another set of counts.
    pub fn merge(&mut self, other: &PerceptionStats) {
        for (a, b) in self.bands.iter_mut().zip(&other.bands) {
            a.true_positives += b.true_positives;
            a.false_positives += b.false_positives;
            a.false_negatives += b.false_negatives;
            a.attributes_compared += b.attributes_compared;
            a.attributes_correct += b.attributes_correct;
            a.attributes_missing += b.attributes_missing;
        }
    }
}

/// Measures one published frame: detects `query`, counts detections, and for every true
/// positive segments, describes (hedged attributes count as missing) and compares attributes.
pub fn measure_frame(
    backend: &SimPerception,
    language: &BuiltinLanguage,
    frame_id: u64,
    query: Category,
    stats: &mut PerceptionStats,
) -> Result<(), ModelError> {
    let f = backend.frame(frame_id)?;
    let image = RgbImage::new(
        f.truth.instance_ids.width_px(),
        f.truth.instance_ids.height_px(),
    );
    let frame = FrameRef::new(&image, frame_id);
    let detections = backend.detect(frame, &DetectionRequest::phrase(query.name()))?;
    let matched = stats.record_detections(&f, query, &detections);
    for (det, id) in detections.detections.iter().zip(matched) {
        let Some(view) = id.and_then(|id| f.view(id)) else {
            continue;
        };
        let Some(object) = backend_house_object(backend, view.id) else {
            continue;
        };
        let mask = backend
            .segment(frame, &SegmentationRequest { box_px: det.box_px })?
            .mask;
        let description = backend.describe_candidate(
            frame,
            &DescribeRequest {
                region: MarkedRegion {
                    box_px: det.box_px,
                    mask,
                },
                category: query.name().to_string(),
            },
        )?;
        let mentions = sain_models::builtin::mentions::find_mentions(
            language.lexicon(),
            &description.text,
            None,
        );
        let certain = sain_models::builtin::mentions::facts_from_mentions(&mentions, None, false);
        let room = backend_room_name(backend, object.room);
        stats.record_attributes(view.distance_m, &certain, &object.annotation, &room);
    }
    Ok(())
}

fn backend_house_object(
    backend: &SimPerception,
    id: sain_sim::ObjectId,
) -> Option<sain_sim::Object> {
    backend.house().object(id).cloned()
}

fn backend_room_name(backend: &SimPerception, room: sain_sim::RoomId) -> String {
    backend
        .house()
        .room(room)
        .map(|r| r.room_type.name().to_string())
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame_truth::tests::{scene, small_camera, truth_at};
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
        let lang = BuiltinLanguage::new();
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
            let t = truth_at(&house, x, 0.0, k);
            b_clean.publish(t.clone());
            b_noisy.publish(t);
            measure_frame(&b_clean, &lang, k, Category::Chair, &mut clean).unwrap();
            measure_frame(&b_noisy, &lang, k, Category::Chair, &mut noisy).unwrap();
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
