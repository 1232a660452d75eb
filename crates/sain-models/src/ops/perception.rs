//! Detection, segmentation and image-text matching (GroundingDINO, MobileSAM, BLIP-2 ITM).

use serde::{Deserialize, Serialize};

use crate::error::ModelError;
use crate::types::{BinaryMask, FrameRef, PixelBox};

/// Input of [`Perception::image_text_score`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ImageTextScoreRequest {
    /// The text to match against the whole image ("Seems like there is a chair ahead.").
    pub text: String,
}

/// Output of [`Perception::image_text_score`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ImageTextScore {
    /// Matching score; higher means the image fits the text better. BLIP-2 ITM cosine scores
    /// lie roughly in `[0, 0.5]`; the built-in backend returns values in `[0, 1]`.
    pub score: f32,
}

/// Input of [`Perception::detect`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DetectionRequest {
    /// Phrases to detect ("chair"); GroundingDINO gets them as a caption `"chair . table ."`.
    pub phrases: Vec<String>,
    /// Drop boxes scoring below this, in `[0, 1]`; `None` uses the backend's default.
    #[serde(default)]
    pub min_score: Option<f32>,
}

impl DetectionRequest {
    /// A request for one phrase with the backend's default threshold.
    pub fn phrase(phrase: impl Into<String>) -> Self {
        Self {
            phrases: vec![phrase.into()],
            min_score: None,
        }
    }
}

/// One detected box.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Detection {
    /// The box, image pixels.
    pub box_px: PixelBox,
    /// Detector confidence in `[0, 1]`.
    pub score: f32,
    /// The phrase the box was matched to (one of the requested phrases, as the detector says it).
    pub phrase: String,
}

/// Output of [`Perception::detect`].
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Detections {
    /// The boxes, highest score first.
    pub detections: Vec<Detection>,
}

/// Input of [`Perception::segment`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SegmentationRequest {
    /// The box prompt, image pixels.
    pub box_px: PixelBox,
}

/// Output of [`Perception::segment`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Segmentation {
    /// The mask, same size as the image.
    pub mask: BinaryMask,
}

/// Open-vocabulary perception on single images.
///
/// Object-safe; implementations are shared (`&self`, `Send + Sync`) and keep counters behind
/// interior mutability.
pub trait Perception: Send + Sync {
    /// Scores how well the whole image matches a text (value map).
    fn image_text_score(
        &self,
        frame: FrameRef<'_>,
        request: &ImageTextScoreRequest,
    ) -> Result<ImageTextScore, ModelError>;

    /// Detects boxes for the requested phrases.
    fn detect(
        &self,
        frame: FrameRef<'_>,
        request: &DetectionRequest,
    ) -> Result<Detections, ModelError>;

    /// Segments the object inside a box prompt.
    fn segment(
        &self,
        frame: FrameRef<'_>,
        request: &SegmentationRequest,
    ) -> Result<Segmentation, ModelError>;

    /// Whether the agent should ask for a frame's image-text score on a thread of its own
    /// while it runs detection and segmentation on the same frame: true for backends whose
    /// calls wait on separate servers that can work at the same time (the served detectors).
    /// The default, false, keeps every call of a step on the agent's thread, one after
    /// another.
    fn scores_beside_detection(&self) -> bool {
        false
    }
}
