//! What an agent receives after every action.

use glam::DAffine3;

use crate::{CameraIntrinsics, DepthImage, Pose2, RgbImage};

/// One observation: exactly what a robot has, nothing from the world's ground truth.
///
/// Poses are in the **odometry frame**: the episode's start pose is the origin, facing `+x`
/// (the IIGN benchmark's GPS+compass sensors report the pose relative to the start).
#[derive(Debug, Clone)]
pub struct Observation {
    /// Colour image.
    pub rgb: RgbImage,
    /// Z-depth image, metres, clipped to the sensor range.
    pub depth_m: DepthImage,
    /// Camera intrinsics of both images.
    pub intrinsics: CameraIntrinsics,
    /// Base pose in the odometry frame.
    pub odom_pose: Pose2,
    /// Camera pose in the odometry frame (camera frame in OpenCV convention).
    pub odom_from_camera: DAffine3,
    /// The oracle's answer, when the previous action was a question.
    pub answer: Option<String>,
    /// Counted steps taken so far in the episode.
    pub step_index: u32,
    /// Id of the rendered frame, unique within an episode and increasing. Model backends may
    /// use it to key caches; the built-in perception backend uses it to find the world's
    /// ground truth for this frame. Agents pass it along with the images, nothing more.
    pub frame_id: u64,
}
