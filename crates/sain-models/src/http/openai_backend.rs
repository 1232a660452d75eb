//! The OpenAI-compatible backend: [`Vlm`] and [`Language`] over one chat-completions
//! server, with the prompts of [`super::prompts`].
//!
//! Calls and latency are counted by wrapping the backend in [`crate::Counted`]; the tokens
//! the server reports are added to the same [`CostMeter`] when one is attached with
//! [`OpenAiBackend::with_meter`]. An answer from the run's request cache counts the tokens of
//! the answer it repeats: the server was asked once, but a record must not depend on which
//! episode of a parallel run asked first (`--jobs N` gives the records of `--jobs 1`).
//!
//! Every server failure is a [`ModelError`]; nothing here panics on any answer.

use std::collections::BTreeMap;
use std::sync::Arc;

use serde::de::DeserializeOwned;
use serde::Deserialize;
use serde_json::Value;

use crate::cost::CostMeter;
use crate::error::ModelError;
use crate::ops::*;
use crate::types::{Attribute, Fact, FrameRef, TargetFacts};

use super::error::HttpError;
use super::image_encoding::{mark_region, EncodedImages};
use super::json_extract::{parse_json_answer, strip_reasoning};
use super::logprobs::{answer_logprobs, answer_position, generated_answer};
use super::openai::{
    ChatMessage, ChatOptions, ChatOutcome, ChatRole, ContentPart, OpenAiClient, OpenAiConfig,
};
use super::prompts;

/// A [`Vlm`] and [`Language`] backend over an OpenAI-compatible server. Clones share the
/// client and the encoded images (a marked region verified and then described is encoded
/// once).
#[derive(Debug, Clone)]
pub struct OpenAiBackend {
    client: OpenAiClient,
    meter: Option<Arc<CostMeter>>,
    images: EncodedImages,
}

impl OpenAiBackend {
    /// A backend after validating `config` (reads the API key variable now).
    pub fn new(config: OpenAiConfig) -> Result<Self, ModelError> {
        Ok(Self {
            client: OpenAiClient::new(config)?,
            meter: None,
            images: EncodedImages::default(),
        })
    }

    /// Reports server token counts to `meter` (pair it with [`crate::Counted`]).
    pub fn with_meter(mut self, meter: Arc<CostMeter>) -> Self {
        self.meter = Some(meter);
        self
    }

    /// This backend recording to, or replaying from, `tape`.
    pub fn with_tape(mut self, tape: crate::http::tape::ModelTape) -> Self {
        self.client = self.client.with_tape(tape);
        self
    }

    /// The chat client.
    pub fn client(&self) -> &OpenAiClient {
        &self.client
    }

    fn config(&self) -> &OpenAiConfig {
        self.client.config()
    }

    fn send(
        &self,
        operation: Operation,
        messages: &[ChatMessage],
        options: &ChatOptions,
    ) -> Result<ChatOutcome, ModelError> {
        let outcome = self.client.chat(messages, options)?;
        if let (Some(meter), Some(usage)) = (&self.meter, outcome.usage) {
            meter.record_tokens(operation, usage);
        }
        Ok(outcome)
    }

    fn json_call<T: DeserializeOwned>(
        &self,
        operation: Operation,
        user: ChatMessage,
        schema: Value,
        what: &str,
    ) -> Result<T, ModelError> {
        let messages = [ChatMessage::system(prompts::SYSTEM), user];
        let options = ChatOptions {
            max_tokens: self.config().max_tokens,
            top_logprobs: None,
            json_schema: Some((operation.name(), schema)),
        };
        let outcome = self.send(operation, &messages, &options)?;
        Ok(parse_json_answer(&outcome.text, what)?)
    }

    fn image_message(
        &self,
        frame: FrameRef<'_>,
        region: Option<&MarkedRegion>,
        text: String,
    ) -> Result<ChatMessage, ModelError> {
        let config = self.config();
        let marked;
        let image = match region {
            Some(region) => {
                marked = mark_region(
                    frame.rgb,
                    region,
                    config.mark_colour_rgb,
                    config.mark_thickness_px,
                );
                &marked
            }
            None => frame.rgb,
        };
        Ok(ChatMessage {
            role: ChatRole::User,
            parts: vec![
                ContentPart::ImageUrl(self.images.data_url(image, config.image_encoding)?),
                ContentPart::Text(text),
            ],
        })
    }

    /// The images encoded so far and kept for reuse.
    pub fn encoded_images(&self) -> &EncodedImages {
        &self.images
    }
}

/// A number from a JSON value that may be a number or a numeric string.
fn number(value: &Value) -> Option<f64> {
    match value {
        Value::Number(n) => n.as_f64(),
        Value::String(s) => s.trim().trim_end_matches('%').trim().parse().ok(),
        _ => None,
    }
    .filter(|x: &f64| x.is_finite())
}

/// A truth value from a JSON bool, number or string ("true", "yes", "1", "certain").
fn truthy(value: &Value) -> Option<bool> {
    match value {
        Value::Bool(b) => Some(*b),
        Value::Number(n) => n.as_f64().map(|x| x != 0.0),
        Value::String(s) => match s.trim().to_lowercase().as_str() {
            "true" | "yes" | "1" | "certain" => Some(true),
            "false" | "no" | "0" | "uncertain" => Some(false),
            _ => None,
        },
        _ => None,
    }
}

/// A score in [0, 1]; values in (1, 100] are read as percentages.
fn unit_score(value: &Value) -> Option<f32> {
    let x = number(value)?;
    let x = if x > 1.0 && x <= 100.0 { x / 100.0 } else { x };
    // Out of range is an unusable answer (retried, then the fallback), never clamped.
    (0.0..=1.0).contains(&x).then_some(x as f32)
}

/// How a map of per-room numbers is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ScoreScale {
    /// Non-negative weights, later renormalised (room probabilities).
    Weights,
    /// Scores in [0, 1]; if any exceeds 1 the whole map is read as percentages.
    Unit,
}

/// Values of `scores` for each requested name (case-insensitive), missing ones 0.
/// `None` when no requested name has a number.
fn scores_for(
    names: &[String],
    scores: &BTreeMap<String, Value>,
    scale: ScoreScale,
) -> Option<Vec<f32>> {
    let lowered: BTreeMap<String, &Value> = scores
        .iter()
        .map(|(k, v)| (k.trim().to_lowercase(), v))
        .collect();
    let raw: Vec<Option<f64>> = names
        .iter()
        .map(|name| {
            lowered
                .get(&name.trim().to_lowercase())
                .and_then(|v| number(v))
        })
        .collect();
    if raw.iter().all(Option::is_none) {
        return None;
    }
    let max = raw.iter().flatten().copied().fold(0.0f64, f64::max);
    let divisor = match scale {
        ScoreScale::Weights => 1.0,
        ScoreScale::Unit if max > 1.0 => max.max(100.0),
        ScoreScale::Unit => 1.0,
    };
    Some(
        raw.into_iter()
            .map(|x| {
                let x = x.unwrap_or(0.0).max(0.0) / divisor;
                match scale {
                    ScoreScale::Weights => x as f32,
                    ScoreScale::Unit => x.min(1.0) as f32,
                }
            })
            .collect(),
    )
}

#[derive(Deserialize)]
struct RoomReply {
    probabilities: BTreeMap<String, Value>,
}

#[derive(Deserialize)]
struct JudgeReply {
    verdict: String,
    #[serde(default)]
    reason: String,
}

#[derive(Deserialize)]
struct TripleReply {
    #[serde(default)]
    attribute: Option<String>,
    question: String,
    answer: String,
    certain: Value,
}

#[derive(Deserialize)]
struct TriplesReply {
    triples: Vec<TripleReply>,
}

#[derive(Deserialize)]
struct EvidenceReply {
    evidence: String,
}

#[derive(Deserialize)]
struct SimilarityReply {
    score: Value,
    #[serde(default)]
    reason: String,
}

#[derive(Deserialize)]
struct IntentReply {
    #[serde(default)]
    initial_heading: Value,
    #[serde(default)]
    initial_angle_deg: Value,
    #[serde(default)]
    first_leg_m: Value,
    #[serde(default)]
    distance_m: Value,
    #[serde(default)]
    later_turns: Vec<Value>,
    #[serde(default)]
    rooms: Vec<String>,
    #[serde(default)]
    landmarks: Vec<String>,
}

/// Longest distance a route answer's intent may state, metres (a house is smaller).
const MAX_INTENT_DISTANCE_M: f64 = 1_000.0;

/// A heading from a reply field: `None` for JSON null or an empty string, an error for
/// anything that is not one of the four names.
fn heading_of(value: &Value, what: &str) -> Result<Option<Heading>, HttpError> {
    match value {
        Value::Null => Ok(None),
        Value::String(s) if s.trim().is_empty() => Ok(None),
        Value::String(s) => Heading::from_name(s)
            .map(Some)
            .ok_or_else(|| HttpError::unparseable(what, s)),
        other => Err(HttpError::unparseable(what, &other.to_string())),
    }
}

/// An optional distance from a reply field: null is `None`; a non-number, a negative or an
/// implausibly large one is an error.
fn distance_of(value: &Value, what: &str) -> Result<Option<f64>, HttpError> {
    if value.is_null() {
        return Ok(None);
    }
    match number(value) {
        Some(d) if (0.0..=MAX_INTENT_DISTANCE_M).contains(&d) => Ok(Some(d)),
        _ => Err(HttpError::unparseable(what, &value.to_string())),
    }
}

/// Reads the model's intent reply into a [`RouteIntent`]; malformed fields are errors (the
/// agent then goes on without an intent).
fn intent_of(reply: IntentReply, current_room: Option<&str>) -> Result<RouteIntent, HttpError> {
    let initial = heading_of(&reply.initial_heading, "an initial heading")?;
    let initial_angle_rad = if reply.initial_angle_deg.is_null() {
        None
    } else {
        let deg = number(&reply.initial_angle_deg)
            .filter(|d| d.abs() <= 360.0)
            .ok_or_else(|| {
                HttpError::unparseable(
                    "an initial angle in degrees",
                    &reply.initial_angle_deg.to_string(),
                )
            })?;
        // The heading's word decides the sign, as the built-in reading does.
        let rad = deg.to_radians();
        Some(match initial {
            Some(Heading::Right) => -rad.abs(),
            Some(Heading::Left) => rad.abs(),
            _ => rad,
        })
    };
    let mut later_turns = Vec::new();
    for turn in &reply.later_turns {
        match heading_of(turn, "a later turn")? {
            Some(Heading::Straight) | None => {}
            Some(h) => later_turns.push(h),
        }
    }
    let current = current_room.map(|r| r.trim().to_lowercase());
    let mut rooms: Vec<String> = Vec::new();
    for room in reply.rooms {
        let room = room.trim().to_lowercase();
        if !room.is_empty() && Some(&room) != current.as_ref() && !rooms.contains(&room) {
            rooms.push(room);
        }
    }
    Ok(RouteIntent {
        initial,
        initial_angle_rad,
        first_leg_m: distance_of(&reply.first_leg_m, "a first-leg distance in metres")?,
        distance_m: distance_of(&reply.distance_m, "a distance in metres")?,
        later_turns,
        rooms,
        landmarks: reply
            .landmarks
            .into_iter()
            .map(|l| l.trim().to_lowercase())
            .filter(|l| !l.is_empty())
            .collect(),
    })
}

#[derive(Deserialize)]
struct RouteReply {
    path_id: Value,
    #[serde(default)]
    reason: String,
}

#[derive(Deserialize)]
struct FactReply {
    attribute: String,
    value: String,
    #[serde(default)]
    negated: Option<Value>,
}

#[derive(Deserialize)]
struct FactsReply {
    #[serde(default)]
    category: Option<String>,
    facts: Vec<FactReply>,
    #[serde(default)]
    notes: Vec<String>,
}

#[derive(Deserialize)]
struct QuestionReply {
    question: String,
}

#[derive(Deserialize)]
struct RelevanceReply {
    scores: BTreeMap<String, Value>,
}

/// Reads a path id given as a number, a numeric string or text like "path 3".
fn path_id(value: &Value) -> Option<u32> {
    match value {
        Value::Number(n) => n.as_u64().and_then(|x| u32::try_from(x).ok()),
        Value::String(s) => s
            .split(|c: char| !c.is_ascii_digit())
            .find(|part| !part.is_empty())
            .and_then(|digits| digits.parse().ok()),
        _ => None,
    }
}

fn require_names(names: &[String], what: &str) -> Result<(), ModelError> {
    if names.is_empty() {
        Err(ModelError::invalid_input(format!(
            "no {what} to choose from"
        )))
    } else {
        Ok(())
    }
}

impl Vlm for OpenAiBackend {
    fn label_room(
        &self,
        frame: FrameRef<'_>,
        request: &RoomLabelRequest,
    ) -> Result<RoomLabelling, ModelError> {
        require_names(&request.room_names, "room names")?;
        let user = self.image_message(frame, None, prompts::label_room(&request.room_names))?;
        let reply: RoomReply = self.json_call(
            Operation::LabelRoom,
            user,
            prompts::label_room_schema(&request.room_names),
            "room probabilities",
        )?;
        let scores = scores_for(
            &request.room_names,
            &reply.probabilities,
            ScoreScale::Weights,
        )
        .ok_or_else(|| {
            HttpError::unparseable(
                "a probability for a requested room",
                &format!("{:?}", reply.probabilities),
            )
        })?;
        let total: f32 = scores.iter().sum();
        if total <= 0.0 {
            return Err(HttpError::unparseable(
                "room probabilities that are not all zero",
                "all zero",
            )
            .into());
        }
        Ok(RoomLabelling {
            probabilities: request
                .room_names
                .iter()
                .zip(scores)
                .map(|(room, p)| RoomProbability {
                    room: room.clone(),
                    probability: p / total,
                })
                .collect(),
        })
    }

    fn verify_region(
        &self,
        frame: FrameRef<'_>,
        request: &RegionVerificationRequest,
    ) -> Result<RegionVerification, ModelError> {
        let user = self.image_message(
            frame,
            Some(&request.region),
            prompts::verify_region(&request.target),
        )?;
        let options = ChatOptions {
            max_tokens: self.config().verify_max_tokens,
            top_logprobs: Some(self.config().top_logprobs),
            json_schema: None,
        };
        let outcome = self.send(
            Operation::VerifyRegion,
            &[ChatMessage::system(prompts::SYSTEM), user],
            &options,
        )?;
        let position = answer_position(&outcome.positions).ok_or_else(|| {
            HttpError::unparseable("a yes / no / I don't know answer token", &outcome.text)
        })?;
        let logprobs = answer_logprobs(position)?;
        Ok(RegionVerification {
            answer: generated_answer(position, &logprobs),
            logprobs,
        })
    }

    fn describe_candidate(
        &self,
        frame: FrameRef<'_>,
        request: &DescribeRequest,
    ) -> Result<CandidateDescription, ModelError> {
        let user = self.image_message(
            frame,
            Some(&request.region),
            prompts::describe_candidate(&request.category),
        )?;
        let options = ChatOptions {
            max_tokens: self.config().max_tokens,
            top_logprobs: None,
            json_schema: None,
        };
        let outcome = self.send(
            Operation::DescribeCandidate,
            &[ChatMessage::system(prompts::SYSTEM), user],
            &options,
        )?;
        let text = strip_reasoning(&outcome.text).trim().to_owned();
        if text.is_empty() {
            return Err(HttpError::unparseable("a candidate description", &outcome.text).into());
        }
        Ok(CandidateDescription { text })
    }

    fn judge_candidate(
        &self,
        frame: FrameRef<'_>,
        request: &JudgeRequest,
    ) -> Result<CandidateJudgment, ModelError> {
        let user = self.image_message(
            frame,
            Some(&request.region),
            prompts::judge_candidate(&request.facts),
        )?;
        let reply: JudgeReply = self.json_call(
            Operation::JudgeCandidate,
            user,
            prompts::judge_candidate_schema(),
            "a yes / uncertain / no verdict",
        )?;
        let verdict = match reply
            .verdict
            .trim()
            .to_lowercase()
            .trim_matches(|c: char| !c.is_alphabetic())
        {
            "yes" => JudgeVerdict::Yes,
            "no" => JudgeVerdict::No,
            "uncertain" | "unknown" | "unsure" | "maybe" => JudgeVerdict::Uncertain,
            other => {
                return Err(HttpError::unparseable("a yes / uncertain / no verdict", other).into())
            }
        };
        Ok(CandidateJudgment {
            verdict,
            reason: reply.reason,
        })
    }
}

impl Language for OpenAiBackend {
    fn answer_to_facts(&self, request: &AnswerToFactsRequest) -> Result<TargetFacts, ModelError> {
        let text = prompts::answer_to_facts(
            &request.answer,
            request.question.as_deref(),
            request.category.as_deref(),
        );
        let reply: FactsReply = self.json_call(
            Operation::AnswerToFacts,
            ChatMessage::user(text),
            prompts::answer_to_facts_schema(),
            "target facts",
        )?;
        let category = request.category.clone().or(reply
            .category
            .filter(|c| !c.trim().is_empty())
            .map(|c| c.trim().to_lowercase()));
        let mut facts = TargetFacts {
            category,
            ..TargetFacts::default()
        };
        for fact in reply.facts {
            let value = fact.value.trim();
            if value.is_empty() {
                continue;
            }
            let negated = fact.negated.as_ref().and_then(truthy).unwrap_or(false);
            match Attribute::from_name(&fact.attribute) {
                Some(attribute) if negated => facts.insert(Fact::not(attribute, value)),
                Some(attribute) => facts.insert(Fact::new(attribute, value)),
                None => facts.add_note(format!("{}: {value}", fact.attribute.trim())),
            }
        }
        for note in reply.notes {
            facts.add_note(note);
        }
        Ok(facts)
    }

    fn verification_triples(
        &self,
        request: &TriplesRequest,
    ) -> Result<VerificationTriples, ModelError> {
        let reply: TriplesReply = self.json_call(
            Operation::VerificationTriples,
            ChatMessage::user(prompts::verification_triples(
                &request.description,
                &request.facts,
            )),
            prompts::verification_triples_schema(),
            "verification triples",
        )?;
        Ok(VerificationTriples {
            triples: reply
                .triples
                .into_iter()
                .map(|t| VerificationTriple {
                    question: t.question,
                    answer: t.answer,
                    // Anything but a clear "certain" counts as uncertain: it is then dropped.
                    certain: truthy(&t.certain).unwrap_or(false),
                    attribute: t.attribute.as_deref().and_then(Attribute::from_name),
                })
                .collect(),
        })
    }

    fn refine_evidence(&self, request: &RefineRequest) -> Result<RefinedEvidence, ModelError> {
        let reply: EvidenceReply = self.json_call(
            Operation::RefineEvidence,
            ChatMessage::user(prompts::refine_evidence(
                &request.description,
                &request.certain_answers,
            )),
            prompts::refine_evidence_schema(),
            "refined evidence",
        )?;
        Ok(RefinedEvidence {
            text: reply.evidence.trim().to_owned(),
        })
    }

    fn similarity(&self, request: &SimilarityRequest) -> Result<SimilarityScore, ModelError> {
        let reply: SimilarityReply = self.json_call(
            Operation::Similarity,
            ChatMessage::user(prompts::similarity(&request.evidence, &request.facts)),
            prompts::similarity_schema(),
            "a similarity score",
        )?;
        let score = unit_score(&reply.score).ok_or_else(|| {
            HttpError::unparseable("a similarity score in [0, 1]", &reply.score.to_string())
        })?;
        Ok(SimilarityScore {
            score,
            reason: reply.reason,
        })
    }

    fn match_route(&self, request: &RouteMatchRequest) -> Result<RouteMatch, ModelError> {
        if request.paths.is_empty() {
            return Err(ModelError::invalid_input(
                "route matching needs at least one path",
            ));
        }
        let text = prompts::match_route(
            &request.answer,
            &request.paths,
            request.current_room.as_deref(),
            request.target.as_deref(),
        );
        let reply: RouteReply = self.json_call(
            Operation::MatchRoute,
            ChatMessage::user(text),
            prompts::match_route_schema(&request.paths),
            "a path id",
        )?;
        let id = path_id(&reply.path_id)
            .filter(|id| request.paths.iter().any(|p| p.id == *id))
            .ok_or_else(|| {
                HttpError::unparseable("one of the candidate path ids", &reply.path_id.to_string())
            })?;
        Ok(RouteMatch {
            path_id: id,
            reason: reply.reason,
        })
    }

    fn parse_route_intent(&self, request: &RouteIntentRequest) -> Result<RouteIntent, ModelError> {
        let reply: IntentReply = self.json_call(
            Operation::ParseRouteIntent,
            ChatMessage::user(prompts::parse_route_intent(
                &request.answer,
                request.current_room.as_deref(),
            )),
            prompts::parse_route_intent_schema(),
            "a route intent",
        )?;
        Ok(intent_of(reply, request.current_room.as_deref())?)
    }

    fn phrase_question(&self, request: &QuestionRequest) -> Result<PhrasedQuestion, ModelError> {
        let text = prompts::phrase_question(
            request.kind,
            &request.category,
            &request.facts,
            request.focus,
            request.variant,
        );
        let reply: QuestionReply = self.json_call(
            Operation::PhraseQuestion,
            ChatMessage::user(text),
            prompts::phrase_question_schema(),
            "a question",
        )?;
        let question = reply.question.trim().trim_matches('"').trim().to_owned();
        if question.is_empty() {
            return Err(HttpError::unparseable("a non-empty question", &reply.question).into());
        }
        Ok(PhrasedQuestion { text: question })
    }

    fn room_relevance(&self, request: &RoomRelevanceRequest) -> Result<RoomRelevance, ModelError> {
        require_names(&request.room_names, "room names")?;
        let reply: RelevanceReply = self.json_call(
            Operation::RoomRelevance,
            ChatMessage::user(prompts::room_relevance(
                &request.category,
                &request.facts,
                &request.room_names,
            )),
            prompts::room_relevance_schema(&request.room_names),
            "room relevance scores",
        )?;
        let scores =
            scores_for(&request.room_names, &reply.scores, ScoreScale::Unit).ok_or_else(|| {
                HttpError::unparseable(
                    "a score for a requested room",
                    &format!("{:?}", reply.scores),
                )
            })?;
        Ok(RoomRelevance {
            scores: request
                .room_names
                .iter()
                .zip(scores)
                .map(|(room, score)| RoomScore {
                    room: room.clone(),
                    score,
                })
                .collect(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn intent_reply(value: Value) -> IntentReply {
        serde_json::from_value(value).unwrap()
    }

    #[test]
    fn intent_replies_are_checked_field_by_field() {
        // A right turn's angle is negative whatever sign the model wrote.
        let right = intent_of(
            intent_reply(json!({"initial_heading": "right", "initial_angle_deg": 45})),
            None,
        )
        .unwrap();
        assert_eq!(right.initial, Some(Heading::Right));
        assert!((right.initial_angle_rad.unwrap() + 45f64.to_radians()).abs() < 1e-9);
        // Nothing stated: an empty intent.
        let empty = intent_of(intent_reply(json!({"initial_heading": null})), None).unwrap();
        assert!(empty.is_empty());
        // Out-of-range or unreadable fields are errors.
        for bad in [
            json!({"initial_heading": 3}),
            json!({"initial_heading": "left", "initial_angle_deg": "lots"}),
            json!({"initial_heading": "left", "initial_angle_deg": 720}),
            json!({"distance_m": -2}),
            json!({"first_leg_m": 1e9}),
            json!({"later_turns": ["backflip"]}),
        ] {
            assert!(intent_of(intent_reply(bad.clone()), None).is_err(), "{bad}");
        }
    }

    #[test]
    fn lenient_readers() {
        assert_eq!(number(&json!("0.5")), Some(0.5));
        assert_eq!(number(&json!("85%")), Some(85.0));
        assert_eq!(number(&json!(null)), None);
        assert_eq!(unit_score(&json!(85)), Some(0.85));
        assert_eq!(unit_score(&json!(-3)), None);
        assert_eq!(unit_score(&json!(500)), None);
        assert_eq!(truthy(&json!("Yes")), Some(true));
        assert_eq!(truthy(&json!(0)), Some(false));
        assert_eq!(truthy(&json!("perhaps")), None);
        assert_eq!(path_id(&json!(3)), Some(3));
        assert_eq!(path_id(&json!("path 12")), Some(12));
        assert_eq!(path_id(&json!("none")), None);
        assert_eq!(path_id(&json!(-1)), None);
    }

    #[test]
    fn scores_match_names_case_insensitively_and_scale() {
        let names = vec!["Kitchen".to_owned(), "bedroom".to_owned()];
        let mut scores = BTreeMap::new();
        scores.insert("kitchen ".to_owned(), json!(0.8));
        assert_eq!(
            scores_for(&names, &scores, ScoreScale::Unit),
            Some(vec![0.8, 0.0])
        );
        scores.insert("BEDROOM".to_owned(), json!(40));
        assert_eq!(
            scores_for(&names, &scores, ScoreScale::Unit),
            Some(vec![0.008, 0.4])
        );
        assert_eq!(
            scores_for(&names, &scores, ScoreScale::Weights),
            Some(vec![0.8, 40.0])
        );
        let mut other = BTreeMap::new();
        other.insert("garage".to_owned(), json!(1.0));
        assert_eq!(scores_for(&names, &other, ScoreScale::Unit), None);
    }
}
