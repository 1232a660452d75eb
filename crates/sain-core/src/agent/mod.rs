//! The agent: the loop that turns observations and oracle answers into actions.
//!
//! [`SainAgent`] runs SAIN and, by [`Policy`], the FBE and VLFM baselines:
//!
//! 1. Every new frame updates the obstacle/explored map and frontiers, the value map V (from
//!    the image-text score), and the object map O through [`candidates`]: detector proposals,
//!    segmentation, the entropy gate on the VLM's yes/no/I-don't-know answer, association,
//!    and verification into rejected / pending / confirmed. Every few steps the graph map G
//!    and the room map R are rebuilt, the current room is labelled, and the target-relevant
//!    room R* is re-selected from the target facts.
//! 2. The [`dialogue`] policy asks, within the [`budget`]: an information question at the
//!    start (and again while the facts are insufficient), a disambiguation question for a
//!    pending candidate that is visible, within 3 m and seen in at least two frames, and a
//!    route question at an unqueried branch node while nothing is confirmed. Answers become
//!    state: target facts F_tar, a route session with corridor and history corridor (the
//!    route mask and history field), or a confirmed / rejected label (an oracle "no" is final).
//! 3. The action: a recovery when stuck; the initial 360 deg spin; the approach of a
//!    confirmed candidate (stop rule: within 0.8 m of its nearest point on the floor plane,
//!    facing it, or when no reachable cell is closer); the verification waypoint of the
//!    nearest pending candidate; else the frontier goal (FBE: nearest; VLFM: highest value;
//!    SAIN: `s = s_val * m_route * m_hist * m_room`). With nothing left to explore it goes to
//!    the most similar pending candidate, else stops.
//!
//! The baselines stop at the first detection of the category: every detector proposal that
//! lands in the object map is confirmed.

mod answers;
pub mod budget;
pub mod candidates;
pub mod config;
pub mod dialogue;
mod episode;
mod execution;
pub mod exploration;
mod frame_update;
pub mod motion;
mod question_policy;
mod route_fallback;
pub mod sain_agent;
#[cfg(test)]
mod test_support;
pub mod trace;
pub mod variants;

pub use budget::{QuestionBudget, QuestionLedger};
pub use config::{AgentConfig, ConfigError, Policy, VerifierKind};
pub use dialogue::QuestionMarker;
pub use sain_agent::{
    AgentError, AgentMaps, AgentStep, SainAgent, MAX_ANSWER_CHARS, MAX_INSTRUCTION_CHARS,
};
pub use trace::{FailedOperation, ModelFailure, Phase, StepTrace};
pub use variants::{
    apply_variant, find_variant, variant_config, UnknownVariant, Variant, VARIANTS,
};
