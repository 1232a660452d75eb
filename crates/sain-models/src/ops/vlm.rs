//! Visual questions about a view or a marked region (Qwen-VL and the like).

use serde::{Deserialize, Serialize};

use crate::error::ModelError;
use crate::types::{BinaryMask, FrameRef, PixelBox, TargetFacts};

/// A region of an image marked for the model: the detector box and the segmentation mask (an
/// HTTP backend overlays the mask's contour on the image, as in the paper).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MarkedRegion {
    /// The box, image pixels.
    pub box_px: PixelBox,
    /// The mask, same size as the image.
    pub mask: BinaryMask,
}

/// Input of [`Vlm::label_room`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RoomLabelRequest {
    /// The room names to choose from ("kitchen", "living room", ...).
    pub room_names: Vec<String>,
}

/// One room name with its probability.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RoomProbability {
    /// A room name from the request.
    pub room: String,
    /// Probability in `[0, 1]`.
    pub probability: f32,
}

/// Output of [`Vlm::label_room`]: a distribution over the requested room names.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RoomLabelling {
    /// One entry per requested room name, in request order, probabilities summing to 1.
    pub probabilities: Vec<RoomProbability>,
}

impl RoomLabelling {
    /// The most probable room and its probability (the first one on ties).
    pub fn best(&self) -> Option<&RoomProbability> {
        self.probabilities.iter().fold(None, |best, p| match best {
            Some(b) if b.probability >= p.probability => Some(b),
            _ => Some(p),
        })
    }

    /// The probability of a room name, 0 if absent.
    pub fn probability_of(&self, room: &str) -> f32 {
        self.probabilities
            .iter()
            .find(|p| p.room == room)
            .map_or(0.0, |p| p.probability)
    }
}

/// Input of [`Vlm::verify_region`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RegionVerificationRequest {
    /// The marked proposal.
    pub region: MarkedRegion,
    /// The target category ("chair").
    pub target: String,
}

/// The three answers of the region-verification prompt.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VerifyAnswer {
    /// The region contains the target.
    Yes,
    /// It does not.
    No,
    /// "I don't know".
    Unknown,
}

impl VerifyAnswer {
    /// The three answers, in the order of [`AnswerLogprobs`] fields.
    pub const ALL: [VerifyAnswer; 3] = [VerifyAnswer::Yes, VerifyAnswer::No, VerifyAnswer::Unknown];
}

/// Next-token log-probabilities (natural log) of the three answers.
///
/// Always finite: a backend whose server did not list an answer among its top log-probabilities
/// uses [`AnswerLogprobs::FLOOR`] (or a smaller bound it knows) for it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AnswerLogprobs {
    /// Log-probability of "yes".
    pub yes: f64,
    /// Log-probability of "no".
    pub no: f64,
    /// Log-probability of "I don't know".
    pub unknown: f64,
}

impl AnswerLogprobs {
    /// Stand-in log-probability for an answer the server did not report.
    pub const FLOOR: f64 = -30.0;

    /// The three values, with non-finite ones (NaN, -inf) replaced by [`Self::FLOOR`].
    pub fn new(yes: f64, no: f64, unknown: f64) -> Self {
        let fix = |x: f64| if x.is_finite() { x } else { Self::FLOOR };
        Self {
            yes: fix(yes),
            no: fix(no),
            unknown: fix(unknown),
        }
    }

    /// Equal log-probabilities: the answer of a model that knows nothing.
    pub fn uniform() -> Self {
        let l = -(3.0f64.ln());
        Self::new(l, l, l)
    }

    /// The log-probability of one answer.
    pub fn of(&self, answer: VerifyAnswer) -> f64 {
        match answer {
            VerifyAnswer::Yes => self.yes,
            VerifyAnswer::No => self.no,
            VerifyAnswer::Unknown => self.unknown,
        }
    }

    /// The answer with the highest log-probability (yes, then no, then unknown on ties).
    pub fn argmax(&self) -> VerifyAnswer {
        let mut best = VerifyAnswer::Yes;
        for a in [VerifyAnswer::No, VerifyAnswer::Unknown] {
            if self.of(a) > self.of(best) {
                best = a;
            }
        }
        best
    }
}

/// Output of [`Vlm::verify_region`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RegionVerification {
    /// The discrete answer the model gave (its generated token).
    pub answer: VerifyAnswer,
    /// The next-token log-probabilities of the three answers, read for the entropy gate.
    pub logprobs: AnswerLogprobs,
}

impl RegionVerification {
    /// What a caller uses when the call failed: "I don't know" with uniform log-probabilities
    /// (the gate rejects it).
    pub fn unknown() -> Self {
        Self {
            answer: VerifyAnswer::Unknown,
            logprobs: AnswerLogprobs::uniform(),
        }
    }
}

/// Input of [`Vlm::describe_candidate`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DescribeRequest {
    /// The marked candidate.
    pub region: MarkedRegion,
    /// Its category ("chair").
    pub category: String,
}

/// Output of [`Vlm::describe_candidate`]: the descriptive context `d_i` of the paper.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CandidateDescription {
    /// Free text: colour, material, shape, size, texture, room, nearby objects, placement.
    pub text: String,
}

/// Input of [`Vlm::judge_candidate`] (the similarity-verifier ablation).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JudgeRequest {
    /// The marked candidate.
    pub region: MarkedRegion,
    /// The target facts known so far (category included).
    pub facts: TargetFacts,
}

/// The three answers of the ablation's direct prompt.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JudgeVerdict {
    /// The candidate is the target.
    Yes,
    /// Cannot tell.
    Uncertain,
    /// The candidate is not the target.
    No,
}

/// Output of [`Vlm::judge_candidate`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CandidateJudgment {
    /// The verdict.
    pub verdict: JudgeVerdict,
    /// The model's short reason (may be empty).
    #[serde(default)]
    pub reason: String,
}

/// Visual questions to a vision-language model.
///
/// Object-safe; implementations are shared (`&self`, `Send + Sync`).
pub trait Vlm: Send + Sync {
    /// Labels the room shown in a view with probabilities over the requested room names.
    fn label_room(
        &self,
        frame: FrameRef<'_>,
        request: &RoomLabelRequest,
    ) -> Result<RoomLabelling, ModelError>;

    /// Asks whether the marked region contains the target: yes / no / I don't know, with the
    /// three next-token log-probabilities.
    fn verify_region(
        &self,
        frame: FrameRef<'_>,
        request: &RegionVerificationRequest,
    ) -> Result<RegionVerification, ModelError>;

    /// Describes the marked candidate (colour, material, shape, size, room, surroundings).
    fn describe_candidate(
        &self,
        frame: FrameRef<'_>,
        request: &DescribeRequest,
    ) -> Result<CandidateDescription, ModelError>;

    /// The ablation's direct judgment: is the marked candidate the target, given the facts?
    fn judge_candidate(
        &self,
        frame: FrameRef<'_>,
        request: &JudgeRequest,
    ) -> Result<CandidateJudgment, ModelError>;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn logprobs_floor_and_argmax() {
        let l = AnswerLogprobs::new(f64::NEG_INFINITY, -0.1, f64::NAN);
        assert_eq!(l.yes, AnswerLogprobs::FLOOR);
        assert_eq!(l.unknown, AnswerLogprobs::FLOOR);
        assert_eq!(l.argmax(), VerifyAnswer::No);
        assert_eq!(AnswerLogprobs::uniform().argmax(), VerifyAnswer::Yes);
        let json = serde_json::to_string(&l).unwrap();
        assert_eq!(serde_json::from_str::<AnswerLogprobs>(&json).unwrap(), l);
    }

    #[test]
    fn room_labelling_best() {
        let r = RoomLabelling {
            probabilities: vec![
                RoomProbability {
                    room: "kitchen".into(),
                    probability: 0.2,
                },
                RoomProbability {
                    room: "bedroom".into(),
                    probability: 0.7,
                },
                RoomProbability {
                    room: "office".into(),
                    probability: 0.1,
                },
            ],
        };
        assert_eq!(r.best().map(|p| p.room.as_str()), Some("bedroom"));
        assert_eq!(r.probability_of("office"), 0.1);
        assert_eq!(r.probability_of("garage"), 0.0);
        assert!(RoomLabelling::default().best().is_none());
    }
}
