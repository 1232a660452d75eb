//! Shared vocabulary of the SAIN workspace.
//!
//! Frames used across the workspace:
//! - **world / odometry frame**: right-handed, metres, `x` and `y` span the floor plane, `z` points
//!   up, the floor is at `z = 0`. Yaw is measured counter-clockwise from `+x`.
//! - **camera frame** (OpenCV convention): `x` right, `y` down, `z` forward along the optical axis.
//!
//! Transforms are named `a_from_b`: `world_from_camera * point_in_camera = point_in_world`.

pub mod action;
pub mod camera;
pub mod cell_walk;
pub mod colour;
pub mod geometry;
pub mod image;
pub mod observation;
pub mod pose;

pub use action::{Action, QuestionKind};
pub use camera::{CameraConfig, CameraIntrinsics};
pub use colour::LabColour;
pub use image::{DepthImage, ImageError, RgbImage};
pub use observation::Observation;
pub use pose::Pose2;
