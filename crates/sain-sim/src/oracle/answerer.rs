//! Other answerers than the rules: an LLM, a person at a terminal, or anything a user plugs
//! in. The world calls an [`Answerer`] for each question it accepts (after its question cap
//! and length limit) and keeps the rules oracle as the fallback, so an answerer that fails
//! never ends an episode.

use sain_types::{QuestionKind, RgbImage};

use crate::house::Annotation;

/// What the world tells an answerer about one question. Privileged: the target's
/// annotation is ground truth, for the oracle's side only.
#[derive(Debug, Clone, Copy)]
pub struct OracleBriefing<'a> {
    /// The question as asked.
    pub question: &'a str,
    /// Questions answered before this one in the episode (0 for the first).
    pub question_index: u32,
    /// Counted steps taken before the question.
    pub step_index: u32,
    /// How the rules oracle's classifier reads the question.
    pub kind_by_rules: QuestionKind,
    /// The episode's instruction (e.g. "Search for the chair.").
    pub instruction: &'a str,
    /// The target's annotation (category, room, colour, texture, material, shape, size,
    /// placement, nearby objects, caption).
    pub target: &'a Annotation,
    /// The agent's current RGB view.
    pub view: &'a RgbImage,
    /// Target pixels in the current frame's instance-id image.
    pub target_visible_pixels: usize,
    /// Geodesic distance from the agent to the nearest target view point, metres.
    pub distance_to_target_m: f64,
    /// The rules oracle's route answer from the agent's pose, when the answerer asked for
    /// it ([`Answerer::wants_route_description`]).
    pub route_description: Option<&'a str>,
    /// A seed for the answerer's own random choices, fixed by the episode and the question
    /// index (the same episode gives the same seeds).
    pub choice_seed: u64,
}

/// An answerer's reply.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Reply {
    /// The answer text, and how the answerer understood the question.
    Text {
        /// The kind the answerer gave the question.
        kind: QuestionKind,
        /// The answer.
        text: String,
    },
    /// The answerer classified the question and leaves the answer to the rules oracle (the
    /// public benchmark's oracle words route and disambiguation answers by rule).
    ByRules(QuestionKind),
}

/// Why an answerer gave no answer; the world then answers with the rules oracle and notes
/// the reason in the dialogue turn.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct AnswererError(pub String);

/// Answers the agent's questions in place of the rules oracle.
pub trait Answerer: Send {
    /// A short name for records and messages ("http", "human").
    fn name(&self) -> &str;

    /// Answers one question.
    fn answer(&mut self, briefing: &OracleBriefing) -> Result<Reply, AnswererError>;

    /// True when the answerer needs the rules oracle's route answer in its briefing (as the
    /// public benchmark's NPC, which gives its LLM the path description).
    fn wants_route_description(&self) -> bool {
        false
    }
}
