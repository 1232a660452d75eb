//! Dialogue state: target facts F_tar, the question ledger, the question awaiting its answer,
//! queried branch nodes, and the parsing of yes/no answers.

use glam::DVec2;
use sain_models::ops::{AnswerToFactsRequest, QuestionRequest};
use sain_models::{CandidateLabel, Language, ModelError, TargetFacts};
use sain_types::QuestionKind;
use serde::{Deserialize, Serialize};

use super::budget::QuestionLedger;
use crate::maps::ObjectId;

/// A question sent to the oracle, waiting for its answer.
#[derive(Debug, Clone, PartialEq)]
pub struct AwaitingAnswer {
    /// Kind.
    pub kind: QuestionKind,
    /// Text.
    pub text: String,
    /// The candidate a disambiguation question is about.
    pub candidate: Option<ObjectId>,
}

/// Where a question was asked, for pictures and records.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QuestionMarker {
    /// Kind.
    pub kind: QuestionKind,
    /// Counted steps before it.
    pub step_index: u32,
    /// Base position, odometry frame, metres.
    pub position_in_odom_m: DVec2,
    /// The question.
    pub question: String,
    /// The answer, once received.
    pub answer: Option<String>,
}

/// The dialogue state of an episode.
#[derive(Debug, Clone, Default)]
pub struct DialogueState {
    /// Persistent target facts F_tar.
    pub facts: TargetFacts,
    /// Questions asked, by kind.
    pub ledger: QuestionLedger,
    /// The question waiting for its answer.
    pub awaiting: Option<AwaitingAnswer>,
    /// Positions of branch nodes a route question was asked at, odometry frame.
    pub queried_nodes_in_odom_m: Vec<DVec2>,
    /// Counted step of the last route question.
    pub last_route_step: Option<u32>,
    /// Every question, in order.
    pub markers: Vec<QuestionMarker>,
}

impl DialogueState {
    /// A fresh state for an instruction about `category` (or none when it names none).
    pub fn new(category: Option<String>) -> Self {
        Self {
            facts: TargetFacts {
                category,
                ..TargetFacts::default()
            },
            ..Self::default()
        }
    }

    /// Phrases a question with the language model; wordings rotate with the count asked.
    pub fn phrase(
        &self,
        language: &dyn Language,
        kind: QuestionKind,
    ) -> Result<String, ModelError> {
        let category = self
            .facts
            .category
            .clone()
            .unwrap_or_else(|| "object".to_string());
        language
            .phrase_question(&QuestionRequest {
                kind,
                category,
                facts: self.facts.clone(),
                focus: None,
                variant: self.ledger.asked(kind),
            })
            .map(|q| q.text)
    }

    /// Merges an information answer into F_tar.
    pub fn compile_information(
        &mut self,
        language: &dyn Language,
        question: &str,
        answer: &str,
    ) -> Result<(), ModelError> {
        let facts = language.answer_to_facts(&AnswerToFactsRequest {
            answer: answer.to_string(),
            question: Some(question.to_string()),
            category: self.facts.category.clone(),
        })?;
        let category = self.facts.category.clone();
        self.facts.merge(&facts);
        if category.is_some() {
            self.facts.category = category;
        }
        Ok(())
    }

    /// Notes the answer on the last marker.
    pub fn note_answer(&mut self, answer: &str) {
        if let Some(m) = self.markers.last_mut() {
            m.answer = Some(answer.to_string());
        }
    }
}

/// The label a yes/no disambiguation answer gives: "yes..." confirms, "no..." rejects,
/// anything else leaves the candidate as it is (`None`).
pub fn label_of_yes_no(answer: &str) -> Option<CandidateLabel> {
    let first: String = answer
        .trim()
        .chars()
        .take_while(|c| c.is_alphabetic())
        .collect::<String>()
        .to_lowercase();
    match first.as_str() {
        "yes" | "yeah" | "yep" | "correct" | "right" => Some(CandidateLabel::Confirmed),
        "no" | "nope" | "not" | "wrong" => Some(CandidateLabel::Rejected),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yes_confirms_no_rejects_other_answers_leave_the_label() {
        assert_eq!(
            label_of_yes_no("Yes, that is it."),
            Some(CandidateLabel::Confirmed)
        );
        assert_eq!(
            label_of_yes_no(" no, keep looking"),
            Some(CandidateLabel::Rejected)
        );
        assert_eq!(label_of_yes_no("No."), Some(CandidateLabel::Rejected));
        assert_eq!(label_of_yes_no("Maybe, I cannot see it"), None);
        assert_eq!(label_of_yes_no("Nothing to say"), None);
        assert_eq!(label_of_yes_no(""), None);
    }

    #[test]
    fn information_answers_merge_into_the_facts() {
        let language = sain_models::BuiltinLanguage::new();
        let mut d = DialogueState::new(Some("chair".into()));
        d.compile_information(
            &language,
            "What does the chair look like?",
            "It is a red wooden chair in the kitchen.",
        )
        .unwrap();
        assert_eq!(d.facts.category.as_deref(), Some("chair"));
        assert!(d.facts.known_attributes().len() >= 2, "{:?}", d.facts);
    }
}
