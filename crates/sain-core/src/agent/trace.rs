//! The typed trace of one agent step: what it saw, decided and why.

use glam::DVec2;
use sain_models::{CandidateLabel, PixelBox};
use sain_types::{Action, QuestionKind};
use serde::{Deserialize, Serialize};

use crate::maps::ObjectId;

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

/// The trace of one step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
    pub model_errors: Vec<String>,
    /// Times the heading fallback fired this step (0 or 1: a route answer's corridor along
    /// the stated heading instead of the matcher's choice, see
    /// [`crate::route::HeadingFallback`]).
    #[serde(default)]
    pub heading_fallbacks: u32,
}
