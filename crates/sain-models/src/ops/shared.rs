//! A shared backend (`Arc<T>`) is a backend too, so one instance can be wrapped (for cost
//! accounting) and still be reached by its owner (the built-in perception gets each frame's
//! ground truth published to it).

use std::sync::Arc;

use super::perception::{
    DetectionRequest, Detections, ImageTextScore, ImageTextScoreRequest, Perception, Segmentation,
    SegmentationRequest,
};
use super::vlm::{
    CandidateDescription, CandidateJudgment, DescribeRequest, JudgeRequest, RegionVerification,
    RegionVerificationRequest, RoomLabelRequest, RoomLabelling, Vlm,
};
use crate::error::ModelError;
use crate::types::FrameRef;

impl<T: Perception + ?Sized> Perception for Arc<T> {
    fn image_text_score(
        &self,
        frame: FrameRef<'_>,
        request: &ImageTextScoreRequest,
    ) -> Result<ImageTextScore, ModelError> {
        (**self).image_text_score(frame, request)
    }

    fn detect(
        &self,
        frame: FrameRef<'_>,
        request: &DetectionRequest,
    ) -> Result<Detections, ModelError> {
        (**self).detect(frame, request)
    }

    fn segment(
        &self,
        frame: FrameRef<'_>,
        request: &SegmentationRequest,
    ) -> Result<Segmentation, ModelError> {
        (**self).segment(frame, request)
    }

    fn scores_beside_detection(&self) -> bool {
        (**self).scores_beside_detection()
    }
}

impl<T: Vlm + ?Sized> Vlm for Arc<T> {
    fn label_room(
        &self,
        frame: FrameRef<'_>,
        request: &RoomLabelRequest,
    ) -> Result<RoomLabelling, ModelError> {
        (**self).label_room(frame, request)
    }

    fn verify_region(
        &self,
        frame: FrameRef<'_>,
        request: &RegionVerificationRequest,
    ) -> Result<RegionVerification, ModelError> {
        (**self).verify_region(frame, request)
    }

    fn describe_candidate(
        &self,
        frame: FrameRef<'_>,
        request: &DescribeRequest,
    ) -> Result<CandidateDescription, ModelError> {
        (**self).describe_candidate(frame, request)
    }

    fn judge_candidate(
        &self,
        frame: FrameRef<'_>,
        request: &JudgeRequest,
    ) -> Result<CandidateJudgment, ModelError> {
        (**self).judge_candidate(frame, request)
    }
}
