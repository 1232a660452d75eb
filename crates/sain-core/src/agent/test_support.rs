//! Test doubles for the agent's unit tests: a model set without vision and plain observations.

use std::sync::Arc;

use glam::DVec2;
use sain_models::testing::Unsupported;
use sain_models::{BuiltinLanguage, ModelSet};
use sain_types::{CameraIntrinsics, DepthImage, Observation, Pose2, RgbImage};

/// The built-in language model without vision.
pub(super) fn language_only() -> ModelSet {
    ModelSet::new(
        Arc::new(Unsupported),
        Arc::new(Unsupported),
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
