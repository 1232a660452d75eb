//! What an agent can do in one step.

use serde::{Deserialize, Serialize};

/// One agent action, as in the IIGN action space.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "action", rename_all = "snake_case")]
pub enum Action {
    /// End the episode; success is judged at this pose.
    Stop,
    /// Move forward by the world's step length (0.25 m by default), sliding along obstacles.
    Forward,
    /// Rotate counter-clockwise by the world's turn angle (30 deg by default).
    TurnLeft,
    /// Rotate clockwise by the world's turn angle (30 deg by default).
    TurnRight,
    /// Ask the oracle a free-form question. Does not move the agent and is not a counted step.
    Ask {
        /// The question, in natural language.
        question: String,
    },
}

impl Action {
    /// Whether this action counts as a step (every action but `Ask`).
    pub fn is_counted_step(&self) -> bool {
        !matches!(self, Action::Ask { .. })
    }
}

/// The three kinds of question an IIGN oracle distinguishes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum QuestionKind {
    /// About the target's attributes ("What colour is it?").
    Information,
    /// About where to go ("Which way should I go?").
    Route,
    /// About whether a seen candidate is the target ("Is this the chair?").
    Disambiguation,
}

impl QuestionKind {
    /// All kinds, in a fixed order.
    pub const ALL: [QuestionKind; 3] = [
        QuestionKind::Information,
        QuestionKind::Route,
        QuestionKind::Disambiguation,
    ];

    /// Lower-case name used in records and reports.
    pub fn name(self) -> &'static str {
        match self {
            QuestionKind::Information => "information",
            QuestionKind::Route => "route",
            QuestionKind::Disambiguation => "disambiguation",
        }
    }
}
