//! The image handed to a visual operation.

use sain_types::RgbImage;

/// A colour image plus the id of the observation it came from.
///
/// Real backends look only at `rgb` (they may use `frame_id` as a cache key); the built-in
/// perception backend uses `frame_id` to find the world's ground truth of that frame, the way a
/// simulator's semantic sensor would. Agents pass [`sain_types::Observation::frame_id`] along,
/// nothing more.
#[derive(Debug, Clone, Copy)]
pub struct FrameRef<'a> {
    /// The colour image.
    pub rgb: &'a RgbImage,
    /// Id of the rendered frame ([`sain_types::Observation::frame_id`]).
    pub frame_id: u64,
}

impl<'a> FrameRef<'a> {
    /// Pairs an image with its frame id.
    pub fn new(rgb: &'a RgbImage, frame_id: u64) -> Self {
        Self { rgb, frame_id }
    }

    /// The image and frame id of an observation.
    pub fn of(observation: &'a sain_types::Observation) -> Self {
        Self {
            rgb: &observation.rgb,
            frame_id: observation.frame_id,
        }
    }

    /// Image width, pixels.
    pub fn width_px(&self) -> u32 {
        self.rgb.width_px()
    }

    /// Image height, pixels.
    pub fn height_px(&self) -> u32 {
        self.rgb.height_px()
    }
}
