//! Text-only reasoning: facts, verification triples, refinement, similarity, routes, questions.

use std::f64::consts::PI;

use sain_types::QuestionKind;
use serde::{Deserialize, Serialize};

use crate::error::ModelError;
use crate::types::{Attribute, TargetFacts};

/// Input of [`Language::verification_triples`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TriplesRequest {
    /// The candidate description `d_i`.
    pub description: String,
    /// The target facts `F_tar`.
    pub facts: TargetFacts,
}

/// One verification triple `(q, a, u)` of the paper.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VerificationTriple {
    /// The attribute question ("What colour is the candidate?").
    pub question: String,
    /// The candidate-grounded answer ("The candidate is red.").
    pub answer: String,
    /// Whether the description supports the answer with certainty (`u = 1`).
    pub certain: bool,
    /// The attribute asked about, when the backend knows it.
    #[serde(default)]
    pub attribute: Option<Attribute>,
}

/// Output of [`Language::verification_triples`].
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct VerificationTriples {
    /// The triples, one per attribute compared.
    pub triples: Vec<VerificationTriple>,
}

impl VerificationTriples {
    /// The answers of the certain triples: `{a_k | u_k = 1}`.
    pub fn certain_answers(&self) -> Vec<String> {
        self.triples
            .iter()
            .filter(|t| t.certain)
            .map(|t| t.answer.clone())
            .collect()
    }
}

/// Input of [`Language::refine_evidence`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RefineRequest {
    /// The candidate description `d_i`.
    pub description: String,
    /// The certain answers `{a_k | u_k = 1}`.
    pub certain_answers: Vec<String>,
}

/// Output of [`Language::refine_evidence`]: the refined evidence `d~_i`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RefinedEvidence {
    /// The description without ambiguous or weakly supported attributes.
    pub text: String,
}

/// Input of [`Language::similarity`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimilarityRequest {
    /// The refined evidence `d~_i`.
    pub evidence: String,
    /// The target facts `F_tar`.
    pub facts: TargetFacts,
}

/// Output of [`Language::similarity`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimilarityScore {
    /// Similarity `s_i` in `[0, 1]`.
    pub score: f32,
    /// A short reason (may be empty).
    #[serde(default)]
    pub reason: String,
}

/// Structured cues of a candidate path, for backends that can use them beside the text.
///
/// Angles are in the agent's current heading frame, counter-clockwise positive (left turns are
/// positive).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PathCues {
    /// Heading change needed to start along the path, radians, CCW positive, in `[-pi, pi]`.
    pub initial_turn_rad: f64,
    /// Path length, metres.
    pub length_m: f64,
    /// Later significant heading changes along the path, radians, CCW positive, in order.
    #[serde(default)]
    pub turns_rad: Vec<f64>,
    /// Room labels passed through, in order (may repeat the current room first).
    #[serde(default)]
    pub rooms: Vec<String>,
}

/// One candidate path `phi(p_k)` for route matching.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PathDescription {
    /// The path id the matcher must return.
    pub id: u32,
    /// The textual description (initial turn, node sequence, length, room trace).
    pub text: String,
    /// The same content as numbers, when the caller has it.
    #[serde(default)]
    pub cues: Option<PathCues>,
}

/// Input of [`Language::match_route`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RouteMatchRequest {
    /// The oracle's route answer `alpha_t`.
    pub answer: String,
    /// The candidate paths (at least one).
    pub paths: Vec<PathDescription>,
    /// The room the agent is in, when known.
    #[serde(default)]
    pub current_room: Option<String>,
    /// The target category, for room-level plausibility.
    #[serde(default)]
    pub target: Option<String>,
}

/// Output of [`Language::match_route`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RouteMatch {
    /// The selected path id (one of the request's ids).
    pub path_id: u32,
    /// Why this path.
    pub reason: String,
}

/// Heading changes below this are "straight", radians (20 degrees, as the oracle's phrasing).
pub const STRAIGHT_LIMIT_RAD: f64 = 20.0 * PI / 180.0;
/// Heading changes at or above this are "turn around", radians (120 degrees).
pub const AROUND_LIMIT_RAD: f64 = 120.0 * PI / 180.0;

/// A coarse heading relative to the agent's current view.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Heading {
    /// Keep going ahead.
    Straight,
    /// Turn left (counter-clockwise).
    Left,
    /// Turn right (clockwise).
    Right,
    /// Turn around.
    Around,
}

impl Heading {
    /// The heading class of a heading change (CCW positive), radians.
    pub fn of_angle(turn_rad: f64) -> Heading {
        if turn_rad.abs() >= AROUND_LIMIT_RAD {
            Heading::Around
        } else if turn_rad > STRAIGHT_LIMIT_RAD {
            Heading::Left
        } else if turn_rad < -STRAIGHT_LIMIT_RAD {
            Heading::Right
        } else {
            Heading::Straight
        }
    }

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Heading::Straight => "straight",
            Heading::Left => "left",
            Heading::Right => "right",
            Heading::Around => "around",
        }
    }

    /// Parses a lower-case name ([`Heading::name`]); `None` for anything else.
    pub fn from_name(name: &str) -> Option<Heading> {
        match name.trim().to_ascii_lowercase().as_str() {
            "straight" => Some(Heading::Straight),
            "left" => Some(Heading::Left),
            "right" => Some(Heading::Right),
            "around" => Some(Heading::Around),
            _ => None,
        }
    }

    /// Agreement of two heading classes in `[0, 1]`.
    pub fn agreement(self, other: Heading) -> f64 {
        use Heading::*;
        match (self, other) {
            (a, b) if a == b => 1.0,
            (Left, Straight) | (Straight, Left) | (Right, Straight) | (Straight, Right) => 0.3,
            (Around, Left) | (Left, Around) | (Around, Right) | (Right, Around) => 0.3,
            _ => 0.0,
        }
    }
}

/// Input of [`Language::parse_route_intent`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RouteIntentRequest {
    /// The oracle's route answer `alpha_t`.
    pub answer: String,
    /// The room the agent is in, when known (rooms equal to it are not "rooms to enter").
    #[serde(default)]
    pub current_room: Option<String>,
}

/// What a route answer asks for, read from its text ([`Language::parse_route_intent`]).
///
/// Angles are in the agent's current heading frame, counter-clockwise positive.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RouteIntent {
    /// The first heading: the first turn unless a walk comes before it.
    #[serde(default)]
    pub initial: Option<Heading>,
    /// Signed angle of the first turn, radians, when stated.
    #[serde(default)]
    pub initial_angle_rad: Option<f64>,
    /// Distance of the first leg (after the first turn, up to the next one), metres, when
    /// stated.
    #[serde(default)]
    pub first_leg_m: Option<f64>,
    /// Total stated walking distance, metres.
    #[serde(default)]
    pub distance_m: Option<f64>,
    /// Turn directions after the first heading, in order.
    #[serde(default)]
    pub later_turns: Vec<Heading>,
    /// Rooms to enter, in order.
    #[serde(default)]
    pub rooms: Vec<String>,
    /// Landmarks, in order.
    #[serde(default)]
    pub landmarks: Vec<String>,
}

impl RouteIntent {
    /// Whether the answer gave anything to match on.
    pub fn is_empty(&self) -> bool {
        self.initial.is_none()
            && self.distance_m.is_none()
            && self.rooms.is_empty()
            && self.later_turns.is_empty()
    }

    /// One-line summary for reasons.
    pub fn summary(&self) -> String {
        let mut parts = Vec::new();
        if let Some(h) = self.initial {
            match self.initial_angle_rad {
                Some(a) => parts.push(format!(
                    "first {} about {:.0} deg",
                    h.name(),
                    a.abs().to_degrees()
                )),
                None => parts.push(format!("first {}", h.name())),
            }
        }
        if let Some(d) = self.distance_m {
            parts.push(format!("about {d:.1} m"));
        }
        if !self.later_turns.is_empty() {
            let t: Vec<&str> = self.later_turns.iter().map(|h| h.name()).collect();
            parts.push(format!("then {}", t.join(", ")));
        }
        if !self.rooms.is_empty() {
            parts.push(format!("enter {}", self.rooms.join(", ")));
        }
        if !self.landmarks.is_empty() {
            parts.push(format!("near {}", self.landmarks.join(", ")));
        }
        parts.join("; ")
    }
}

/// Input of [`Language::answer_to_facts`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AnswerToFactsRequest {
    /// The oracle's answer.
    pub answer: String,
    /// The question that was asked, when known.
    #[serde(default)]
    pub question: Option<String>,
    /// The target category, when known.
    #[serde(default)]
    pub category: Option<String>,
}

/// Input of [`Language::phrase_question`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QuestionRequest {
    /// Which kind of question.
    pub kind: QuestionKind,
    /// The target category ("chair").
    pub category: String,
    /// What is known already (information questions ask about what is missing).
    #[serde(default)]
    pub facts: TargetFacts,
    /// For information questions: the attribute to ask about, if the caller chose one.
    #[serde(default)]
    pub focus: Option<Attribute>,
    /// Picks among equivalent phrasings, so repeated questions vary deterministically.
    #[serde(default)]
    pub variant: u32,
}

/// Output of [`Language::phrase_question`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhrasedQuestion {
    /// The question text.
    pub text: String,
}

/// Input of [`Language::room_relevance`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RoomRelevanceRequest {
    /// The target category.
    pub category: String,
    /// The target facts (a known room dominates commonsense).
    #[serde(default)]
    pub facts: TargetFacts,
    /// The room names to score.
    pub room_names: Vec<String>,
}

/// One room's relevance to the target.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RoomScore {
    /// A room name from the request.
    pub room: String,
    /// Relevance in `[0, 1]`: how likely the target is in such a room.
    pub score: f32,
}

/// Output of [`Language::room_relevance`].
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RoomRelevance {
    /// One entry per requested room, in request order.
    pub scores: Vec<RoomScore>,
}

impl RoomRelevance {
    /// The most relevant room (the first one on ties).
    pub fn best(&self) -> Option<&RoomScore> {
        self.scores.iter().fold(None, |best, s| match best {
            Some(b) if b.score >= s.score => Some(b),
            _ => Some(s),
        })
    }
}

/// Text-only reasoning of a language model.
///
/// Object-safe; implementations are shared (`&self`, `Send + Sync`).
pub trait Language: Send + Sync {
    /// Turns an oracle answer into target facts.
    fn answer_to_facts(&self, request: &AnswerToFactsRequest) -> Result<TargetFacts, ModelError>;

    /// Builds verification triples from a candidate description and the target facts.
    fn verification_triples(
        &self,
        request: &TriplesRequest,
    ) -> Result<VerificationTriples, ModelError>;

    /// Refines a description with the certain answers, dropping unsupported attributes.
    fn refine_evidence(&self, request: &RefineRequest) -> Result<RefinedEvidence, ModelError>;

    /// Scores refined evidence against the target facts, in `[0, 1]`.
    fn similarity(&self, request: &SimilarityRequest) -> Result<SimilarityScore, ModelError>;

    /// Picks the candidate path that a route answer describes.
    fn match_route(&self, request: &RouteMatchRequest) -> Result<RouteMatch, ModelError>;

    /// Reads what a route answer asks for: first heading and its angle, distances, later
    /// turns, rooms, landmarks. The agent ranks path proposals by it and reads the stated
    /// heading from it; an error means "no intent".
    fn parse_route_intent(&self, request: &RouteIntentRequest) -> Result<RouteIntent, ModelError>;

    /// Phrases a question of the requested kind.
    fn phrase_question(&self, request: &QuestionRequest) -> Result<PhrasedQuestion, ModelError>;

    /// Scores how likely the target is in each kind of room (commonsense plus facts).
    fn room_relevance(&self, request: &RoomRelevanceRequest) -> Result<RoomRelevance, ModelError>;
}
