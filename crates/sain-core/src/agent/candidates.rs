//! Target perception: detector proposals, segmentation, the entropy gate, the object map and
//! instance verification with rejected / pending / confirmed labels.

use std::collections::BTreeMap;

use glam::{DAffine3, DVec2};
use sain_models::ops::{
    DetectionRequest, MarkedRegion, RegionVerificationRequest, SegmentationRequest,
};
use sain_models::verification::{judge_directly, verify_candidate};
use sain_models::{gate, CandidateLabel, FrameRef, ModelSet, Operation, TargetFacts};
use sain_types::{CameraIntrinsics, DepthImage, RgbImage};

use super::config::{PerceptionConfig, Policy, VerifierKind};
use super::trace::{FailedOperation, ModelFailure, ProposalTrace, VerificationTrace};
use crate::control::approach::nearest_floor_point;
use crate::maps::{Detection, ObjectId, ObjectMap};

/// What the agent remembers about a candidate beyond the object map.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CandidateNotes {
    /// Verifications run.
    pub verifications: u32,
    /// Distance at the last verification, metres.
    pub verified_at_m: Option<f64>,
    /// Last similarity score.
    pub similarity: Option<f32>,
    /// Frame id of the last detection.
    pub last_seen_frame: u64,
    /// Distinct frames it was detected in.
    pub frames_seen: usize,
    /// Whether a disambiguation question was asked about it.
    pub asked: bool,
    /// Visits to its verification waypoint that failed (no path, or too slow).
    pub failed_visits: u32,
    /// Whether the agent gave up on resolving it (pending, budget spent, re-observed).
    pub exhausted: bool,
}

/// One frame as the perception pipeline needs it.
pub struct PerceptionFrame<'a> {
    /// RGB.
    pub rgb: &'a RgbImage,
    /// Depth, metres.
    pub depth_m: &'a DepthImage,
    /// Intrinsics.
    pub intrinsics: &'a CameraIntrinsics,
    /// Camera pose, odometry frame.
    pub odom_from_camera: &'a DAffine3,
    /// Frame id.
    pub frame_id: u64,
    /// Base position, odometry frame.
    pub base_in_odom_m: DVec2,
}

/// What one frame's perception produced.
#[derive(Debug, Default)]
pub struct PerceptionReport {
    /// Proposals.
    pub proposals: Vec<ProposalTrace>,
    /// Verifications.
    pub verifications: Vec<VerificationTrace>,
    /// Failed model calls.
    pub errors: Vec<ModelFailure>,
    /// Candidates detected in this frame.
    pub seen: Vec<ObjectId>,
}

/// The perception pipeline state: object map plus per-candidate notes.
pub struct CandidateTracker {
    /// The object map O.
    pub objects: ObjectMap,
    /// Notes per candidate.
    pub notes: BTreeMap<ObjectId, CandidateNotes>,
}

impl CandidateTracker {
    /// An empty tracker.
    pub fn new(objects: ObjectMap) -> Self {
        Self {
            objects,
            notes: BTreeMap::new(),
        }
    }

    /// The floor-plane distance from `base` to a candidate, metres.
    pub fn distance_m(&self, id: ObjectId, base_in_odom_m: DVec2) -> Option<f64> {
        let c = self.objects.get(id)?;
        nearest_floor_point(&c.points_in_odom_m, base_in_odom_m).map(|(_, d)| d)
    }

    /// The label of a candidate.
    pub fn label(&self, id: ObjectId) -> Option<CandidateLabel> {
        self.objects.get(id).map(|c| c.label)
    }

    /// Sets a label (an oracle answer); labels set by the oracle are final.
    pub fn set_label(&mut self, id: ObjectId, label: CandidateLabel) {
        let _ = self.objects.set_label(id, label);
    }

    /// Candidates with `label`, nearest first.
    pub fn with_label(&self, label: CandidateLabel, base_in_odom_m: DVec2) -> Vec<(ObjectId, f64)> {
        let mut v: Vec<(ObjectId, f64)> = self
            .objects
            .candidates()
            .iter()
            .filter(|c| c.label == label)
            .filter_map(|c| Some((c.id, self.distance_m(c.id, base_in_odom_m)?)))
            .collect();
        v.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        v
    }

    /// Runs detection, segmentation, the gate, association and verification on a frame.
    pub fn process(
        &mut self,
        frame: &PerceptionFrame<'_>,
        models: &ModelSet,
        policy: Policy,
        facts: &TargetFacts,
        config: &PerceptionConfig,
    ) -> PerceptionReport {
        let mut report = PerceptionReport::default();
        let Some(category) = facts.category.clone() else {
            return report;
        };
        let image = FrameRef::new(frame.rgb, frame.frame_id);
        let mut request = DetectionRequest::phrase(category.clone());
        request.min_score = Some(config.min_detection_score);
        let detections = match models.perception.detect(image, &request) {
            Ok(d) => d.detections,
            Err(e) => {
                report.errors.push(ModelFailure::new(Operation::Detect, &e));
                return report;
            }
        };
        for det in detections {
            if det.score < config.min_detection_score {
                continue;
            }
            let mask = match models
                .perception
                .segment(image, &SegmentationRequest { box_px: det.box_px })
            {
                Ok(s) => s.mask,
                Err(e) => {
                    report
                        .errors
                        .push(ModelFailure::new(Operation::Segment, &e));
                    continue;
                }
            };
            if mask.area_px() < config.min_mask_area_px {
                continue;
            }
            let region = MarkedRegion {
                box_px: det.box_px,
                mask,
            };
            let mut trace = ProposalTrace {
                score: det.score,
                gate_accepted: None,
                entropy_nats: None,
                candidate: None,
                box_px: Some(det.box_px),
            };
            if let Some(gate_config) = &config.gate {
                let answer = match models.vlm.verify_region(
                    image,
                    &RegionVerificationRequest {
                        region: region.clone(),
                        target: category.clone(),
                    },
                ) {
                    Ok(a) => a,
                    Err(e) => {
                        report
                            .errors
                            .push(ModelFailure::new(Operation::VerifyRegion, &e));
                        sain_models::ops::RegionVerification::unknown()
                    }
                };
                let decision = match gate(&answer, gate_config) {
                    Ok(decision) => decision,
                    Err(e) => {
                        // Not a probability distribution: the region stays unverified.
                        report.errors.push(ModelFailure::gate(&e));
                        trace.gate_accepted = Some(false);
                        report.proposals.push(trace);
                        continue;
                    }
                };
                trace.gate_accepted = Some(decision.accepted);
                trace.entropy_nats = Some(decision.entropy_nats);
                if !decision.accepted {
                    report.proposals.push(trace);
                    continue;
                }
            }
            let id = match self.objects.integrate(&Detection {
                mask: region.mask.bits(),
                depth_m: frame.depth_m,
                intrinsics: frame.intrinsics,
                odom_from_camera: frame.odom_from_camera,
                category: &category,
                frame_id: frame.frame_id,
            }) {
                Ok(Some(id)) => id,
                Ok(None) => {
                    report.proposals.push(trace);
                    continue;
                }
                Err(e) => {
                    report.errors.push(ModelFailure::object_map(&e));
                    report.proposals.push(trace);
                    continue;
                }
            };
            trace.candidate = Some(id);
            report.proposals.push(trace);
            let distance = self.distance_m(id, frame.base_in_odom_m);
            let notes = self.notes.entry(id).or_default();
            if notes.last_seen_frame != frame.frame_id || notes.frames_seen == 0 {
                notes.frames_seen += 1;
                notes.last_seen_frame = frame.frame_id;
            }
            if !report.seen.contains(&id) {
                report.seen.push(id);
            }
            match policy {
                Policy::Fbe | Policy::Vlfm => {
                    // The baselines stop at the first detection of the category.
                    self.set_label(id, CandidateLabel::Confirmed);
                }
                Policy::Sain => {
                    if self.needs_verification(id, distance, config) {
                        if let Some(v) = self.verify(
                            id,
                            image,
                            &region,
                            &category,
                            facts,
                            distance,
                            models,
                            config,
                            &mut report.errors,
                        ) {
                            report.verifications.push(v);
                        }
                    }
                }
            }
        }
        report
    }

    fn needs_verification(
        &self,
        id: ObjectId,
        distance_m: Option<f64>,
        config: &PerceptionConfig,
    ) -> bool {
        let (Some(label), Some(notes)) = (self.label(id), self.notes.get(&id)) else {
            return false;
        };
        if notes.verifications >= config.max_verifications {
            return false;
        }
        match label {
            CandidateLabel::Unverified => true,
            CandidateLabel::Pending => match (notes.verified_at_m, distance_m) {
                (Some(then), Some(now)) => now < then - config.reverify_closer_m,
                _ => false,
            },
            CandidateLabel::Confirmed | CandidateLabel::Rejected => false,
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn verify(
        &mut self,
        id: ObjectId,
        image: FrameRef<'_>,
        region: &MarkedRegion,
        category: &str,
        facts: &TargetFacts,
        distance_m: Option<f64>,
        models: &ModelSet,
        config: &PerceptionConfig,
        errors: &mut Vec<ModelFailure>,
    ) -> Option<VerificationTrace> {
        let (label, similarity, reason) = match config.verifier {
            VerifierKind::Similarity => match verify_candidate(
                models.vlm.as_ref(),
                models.language.as_ref(),
                image,
                region,
                category,
                facts,
                &config.verification,
            ) {
                Ok(o) => (o.label, Some(o.similarity), o.refined_evidence),
                Err(e) => {
                    errors.push(ModelFailure::new(FailedOperation::Verification, &e));
                    return None;
                }
            },
            VerifierKind::Direct => match judge_directly(models.vlm.as_ref(), image, region, facts)
            {
                Ok((label, judgment)) => (label, None, format!("{:?}", judgment.verdict)),
                Err(e) => {
                    errors.push(ModelFailure::new(Operation::JudgeCandidate, &e));
                    return None;
                }
            },
        };
        self.set_label(id, label);
        let notes = self.notes.entry(id).or_default();
        notes.verifications += 1;
        notes.verified_at_m = distance_m;
        notes.similarity = similarity;
        Some(VerificationTrace {
            candidate: id,
            similarity,
            label,
            reason,
        })
    }
}
