//! Test doubles for the agent's unit tests: a model set without vision and plain observations.

use std::sync::Arc;

use glam::DVec2;
use sain_models::ops::{
    CandidateDescription, CandidateJudgment, DescribeRequest, DetectionRequest, Detections,
    ImageTextScore, ImageTextScoreRequest, JudgeRequest, RegionVerification,
    RegionVerificationRequest, RoomLabelRequest, RoomLabelling, Segmentation, SegmentationRequest,
};
use sain_models::{BuiltinLanguage, FrameRef, ModelError, ModelSet, Operation, Perception, Vlm};
use sain_types::{CameraIntrinsics, DepthImage, Observation, Pose2, RgbImage};

/// Perception and VLM that support nothing.
pub(super) struct NoVision;

fn unsupported<T>(operation: Operation) -> Result<T, ModelError> {
    Err(ModelError::Unsupported { operation })
}

impl Perception for NoVision {
    fn image_text_score(
        &self,
        _: FrameRef<'_>,
        _: &ImageTextScoreRequest,
    ) -> Result<ImageTextScore, ModelError> {
        unsupported(Operation::ImageTextScore)
    }
    fn detect(&self, _: FrameRef<'_>, _: &DetectionRequest) -> Result<Detections, ModelError> {
        unsupported(Operation::Detect)
    }
    fn segment(
        &self,
        _: FrameRef<'_>,
        _: &SegmentationRequest,
    ) -> Result<Segmentation, ModelError> {
        unsupported(Operation::Segment)
    }
}

impl Vlm for NoVision {
    fn label_room(
        &self,
        _: FrameRef<'_>,
        _: &RoomLabelRequest,
    ) -> Result<RoomLabelling, ModelError> {
        unsupported(Operation::LabelRoom)
    }
    fn verify_region(
        &self,
        _: FrameRef<'_>,
        _: &RegionVerificationRequest,
    ) -> Result<RegionVerification, ModelError> {
        unsupported(Operation::VerifyRegion)
    }
    fn describe_candidate(
        &self,
        _: FrameRef<'_>,
        _: &DescribeRequest,
    ) -> Result<CandidateDescription, ModelError> {
        unsupported(Operation::DescribeCandidate)
    }
    fn judge_candidate(
        &self,
        _: FrameRef<'_>,
        _: &JudgeRequest,
    ) -> Result<CandidateJudgment, ModelError> {
        unsupported(Operation::JudgeCandidate)
    }
}

/// The built-in language model without vision.
pub(super) fn language_only() -> ModelSet {
    ModelSet::new(
        Arc::new(NoVision),
        Arc::new(NoVision),
        Arc::new(BuiltinLanguage::new()),
    )
}

/// An observation at the odometry origin facing +x, with a blank 16x12 frame.
pub(super) fn blank_observation(step_index: u32) -> Observation {
    let k = CameraIntrinsics::from_hfov(16, 12, 79f64.to_radians());
    let pose = Pose2::new(DVec2::ZERO, 0.0);
    Observation {
        rgb: RgbImage::new(16, 12),
        depth_m: DepthImage::filled(16, 12, 0.0),
        intrinsics: k,
        odom_pose: pose,
        odom_from_camera: pose.world_from_camera(1.25),
        answer: None,
        step_index,
        frame_id: u64::from(step_index),
    }
}
