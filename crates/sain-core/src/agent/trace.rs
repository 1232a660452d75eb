//! The typed trace of one agent step: what it saw, decided and why.

use std::fmt;

use glam::DVec2;
use sain_models::{CandidateLabel, GateError, ModelError, ModelErrorKind, Operation, PixelBox};
use sain_types::{Action, QuestionKind};
use serde::{Deserialize, Serialize, Serializer};

use crate::maps::{MapError, ObjectId};

/// What the agent was doing when it chose its action.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// The initial 360 deg spin.
    Spin,
    /// Asking a question.
    Ask,
    /// Heading to a frontier.
    Explore,
    /// Heading to the verification waypoint of a pending candidate.
    VerifyPending,
    /// Point-goal navigation to a confirmed candidate.
    Approach,
    /// Recovering from being stuck.
    Recover,
    /// Going to the best remaining candidate because nothing is left to explore.
    Fallback,
    /// Stopping.
    Stop,
}

/// One detector proposal and what became of it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProposalTrace {
    /// Detector score.
    pub score: f32,
    /// Whether the entropy gate accepted it (`None` without a gate).
    pub gate_accepted: Option<bool>,
    /// Gate entropy, nats.
    pub entropy_nats: Option<f64>,
    /// The candidate it was associated with.
    pub candidate: Option<ObjectId>,
    /// The detector's box, pixels.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub box_px: Option<PixelBox>,
}

/// A verification of a candidate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VerificationTrace {
    /// The candidate.
    pub candidate: ObjectId,
    /// Similarity score in `[0, 1]` (`None` for the direct verdict).
    pub similarity: Option<f32>,
    /// The label it got.
    pub label: CandidateLabel,
    /// The verifier's reason or refined evidence.
    pub reason: String,
}

/// A question asked this step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QuestionTrace {
    /// Kind.
    pub kind: QuestionKind,
    /// Text.
    pub text: String,
    /// The candidate a disambiguation question is about.
    pub candidate: Option<ObjectId>,
}

/// What an answer changed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum AnswerEffect {
    /// New target facts (as one line).
    Facts {
        /// The facts after merging.
        facts: String,
    },
    /// A route answer was grounded to a path.
    Route {
        /// Selected graph path id (`None` for a corridor along the stated heading).
        path_id: Option<u32>,
        /// The matcher's reason.
        reason: String,
        /// Corridor length, metres.
        corridor_length_m: f64,
    },
    /// A route answer could not be grounded.
    RouteUngrounded {
        /// Why.
        reason: String,
    },
    /// A disambiguation answer set a candidate's label.
    Label {
        /// The candidate.
        candidate: ObjectId,
        /// Its new label.
        label: CandidateLabel,
    },
}

/// The goal the agent is steering to.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GoalTrace {
    /// Goal point, odometry frame, metres.
    pub point_in_odom_m: DVec2,
    /// Frontier score `s` (for frontier goals).
    pub score: Option<f64>,
    /// `s_val`, `m_route`, `m_hist`, `m_room` of the chosen frontier.
    pub factors: Option<[f64; 4]>,
    /// The candidate (for candidate goals).
    pub candidate: Option<ObjectId>,
}

/// What failed in a step: one model operation, or a stage built on model output.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FailedOperation {
    /// One model operation.
    Model(Operation),
    /// The similarity verification of a candidate: description, verification triples,
    /// refinement and similarity in turn (the error does not say which of them failed).
    Verification,
    /// Adding a segmented detection to the object map.
    ObjectMap,
}

impl FailedOperation {
    /// The name a [`ModelFailure`]'s text starts with: the operation's snake-case name,
    /// `verification` or `object map`.
    pub fn name(self) -> &'static str {
        match self {
            FailedOperation::Model(operation) => operation.name(),
            FailedOperation::Verification => "verification",
            FailedOperation::ObjectMap => "object map",
        }
    }
}

impl From<Operation> for FailedOperation {
    fn from(operation: Operation) -> Self {
        FailedOperation::Model(operation)
    }
}

impl fmt::Display for FailedOperation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A model call that failed in a step, and how; the step goes on without its result.
///
/// Written in traces as its text, `"{operation}: {message}"`:
///
/// ```
/// use sain_core::agent::trace::ModelFailure;
/// use sain_models::{ModelError, ModelErrorKind, Operation};
/// let failure = ModelFailure::new(Operation::Detect, &ModelError::Timeout { after_ms: 10 });
/// assert_eq!(failure.kind, ModelErrorKind::Timeout);
/// assert_eq!(failure.to_string(), "detect: model server timed out after 10 ms");
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ModelFailure {
    /// What failed.
    pub operation: FailedOperation,
    /// How: the model error's variant.
    pub kind: ModelErrorKind,
    /// The error's own text.
    pub message: String,
}

impl ModelFailure {
    /// A failed model operation (or verification).
    pub fn new(operation: impl Into<FailedOperation>, error: &ModelError) -> Self {
        Self {
            operation: operation.into(),
            kind: error.kind(),
            message: error.to_string(),
        }
    }

    /// Region verification log-probabilities that the entropy gate refused: model output out
    /// of range.
    pub fn gate(error: &GateError) -> Self {
        Self {
            operation: FailedOperation::Model(Operation::VerifyRegion),
            kind: ModelErrorKind::OutOfRange,
            message: error.to_string(),
        }
    }

    /// A detection the object map refused (a mask or depth image of another size than the
    /// frame's): input that cannot be processed.
    pub fn object_map(error: &MapError) -> Self {
        Self {
            operation: FailedOperation::ObjectMap,
            kind: ModelErrorKind::InvalidInput,
            message: error.to_string(),
        }
    }
}

impl fmt::Display for ModelFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.operation, self.message)
    }
}

impl Serialize for ModelFailure {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(self)
    }
}

/// The trace of one step.
///
/// Serialised for trace files and Python (not read back: a [`ModelFailure`] is written as its
/// text).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepTrace {
    /// The observation's counted-step index.
    pub step_index: u32,
    /// Phase.
    pub phase: Phase,
    /// The action returned.
    pub action: Action,
    /// Pose, odometry frame.
    pub position_in_odom_m: DVec2,
    /// Proposals of this frame.
    pub proposals: Vec<ProposalTrace>,
    /// Verifications run this step.
    pub verifications: Vec<VerificationTrace>,
    /// The question asked, if any.
    pub question: Option<QuestionTrace>,
    /// What the answer received this step changed.
    pub answer_effect: Option<AnswerEffect>,
    /// The goal.
    pub goal: Option<GoalTrace>,
    /// Frontiers known this step.
    pub frontier_count: usize,
    /// Model calls that failed this step, with the error.
    pub model_errors: Vec<ModelFailure>,
    /// Times the heading fallback fired this step (0 or 1: a route answer's corridor along
    /// the stated heading instead of the matcher's choice, see
    /// [`crate::route::HeadingFallback`]).
    #[serde(default)]
    pub heading_fallbacks: u32,
}
