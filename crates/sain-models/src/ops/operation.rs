//! The names of the model operations, for cost accounting, errors and the CLI.

use serde::{Deserialize, Serialize};

/// One model operation SAIN calls. Every trait method of [`crate::Perception`],
/// [`crate::Vlm`] and [`crate::Language`] has exactly one variant here.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Operation {
    /// Image-text matching score for the value map ([`crate::Perception::image_text_score`]).
    ImageTextScore,
    /// Open-vocabulary detection ([`crate::Perception::detect`]).
    Detect,
    /// Box-prompted segmentation ([`crate::Perception::segment`]).
    Segment,
    /// Room labelling of a view ([`crate::Vlm::label_room`]).
    LabelRoom,
    /// Yes / no / I-don't-know verification of a marked region ([`crate::Vlm::verify_region`]).
    VerifyRegion,
    /// Description of a masked candidate ([`crate::Vlm::describe_candidate`]).
    DescribeCandidate,
    /// The ablation's direct yes / uncertain / no judgment ([`crate::Vlm::judge_candidate`]).
    JudgeCandidate,
    /// Verification triples from a description and the target facts
    /// ([`crate::Language::verification_triples`]).
    VerificationTriples,
    /// Evidence refinement ([`crate::Language::refine_evidence`]).
    RefineEvidence,
    /// Similarity of evidence and target facts ([`crate::Language::similarity`]).
    Similarity,
    /// Route-answer matching to a candidate path ([`crate::Language::match_route`]).
    MatchRoute,
    /// Reading a route answer's intent ([`crate::Language::parse_route_intent`]).
    ParseRouteIntent,
    /// Oracle answer to target facts ([`crate::Language::answer_to_facts`]).
    AnswerToFacts,
    /// Phrasing a question of a given kind ([`crate::Language::phrase_question`]).
    PhraseQuestion,
    /// Relevance of room types to the target ([`crate::Language::room_relevance`]).
    RoomRelevance,
}

impl Operation {
    /// Every operation, in declaration order.
    pub const ALL: [Operation; 15] = [
        Operation::ImageTextScore,
        Operation::Detect,
        Operation::Segment,
        Operation::LabelRoom,
        Operation::VerifyRegion,
        Operation::DescribeCandidate,
        Operation::JudgeCandidate,
        Operation::VerificationTriples,
        Operation::RefineEvidence,
        Operation::Similarity,
        Operation::MatchRoute,
        Operation::ParseRouteIntent,
        Operation::AnswerToFacts,
        Operation::PhraseQuestion,
        Operation::RoomRelevance,
    ];

    /// Snake-case name, as used on the command line and in records.
    pub fn name(self) -> &'static str {
        match self {
            Operation::ImageTextScore => "image_text_score",
            Operation::Detect => "detect",
            Operation::Segment => "segment",
            Operation::LabelRoom => "label_room",
            Operation::VerifyRegion => "verify_region",
            Operation::DescribeCandidate => "describe_candidate",
            Operation::JudgeCandidate => "judge_candidate",
            Operation::VerificationTriples => "verification_triples",
            Operation::RefineEvidence => "refine_evidence",
            Operation::Similarity => "similarity",
            Operation::MatchRoute => "match_route",
            Operation::ParseRouteIntent => "parse_route_intent",
            Operation::AnswerToFacts => "answer_to_facts",
            Operation::PhraseQuestion => "phrase_question",
            Operation::RoomRelevance => "room_relevance",
        }
    }

    /// Parses a snake-case name (dashes are accepted for underscores).
    pub fn from_name(text: &str) -> Option<Self> {
        let t = text.trim().to_ascii_lowercase().replace('-', "_");
        Self::ALL.iter().copied().find(|op| op.name() == t)
    }

    /// Whether the operation needs an image.
    pub fn needs_image(self) -> bool {
        matches!(
            self,
            Operation::ImageTextScore
                | Operation::Detect
                | Operation::Segment
                | Operation::LabelRoom
                | Operation::VerifyRegion
                | Operation::DescribeCandidate
                | Operation::JudgeCandidate
        )
    }
}

impl std::fmt::Display for Operation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_are_unique() {
        let mut names: Vec<&str> = Operation::ALL.iter().map(|op| op.name()).collect();
        for op in Operation::ALL {
            assert_eq!(Operation::from_name(op.name()), Some(op));
        }
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), Operation::ALL.len());
        assert_eq!(
            Operation::from_name("match-route"),
            Some(Operation::MatchRoute)
        );
        assert_eq!(Operation::from_name("nope"), None);
    }

    #[test]
    fn serde_name_matches_name() {
        for op in Operation::ALL {
            let json = serde_json::to_string(&op).unwrap();
            assert_eq!(json, format!("\"{}\"", op.name()));
        }
    }
}
