//! One call of a model operation by name, with its request as JSON (`sain models call`),
//! and a check of every operation of the configured backends on an episode's start view
//! (`sain models check`): sample requests, request checking, the calls and their one-line
//! summaries.

use std::collections::{BTreeMap, BTreeSet};
use std::sync::Arc;
use std::time::Instant;

use serde::de::DeserializeOwned;
use serde_json::{json, Value};
use thiserror::Error;

use sain_core::agent::AgentConfig;
use sain_models::{
    AnswerToFactsRequest, Attribute, BinaryMask, CandidateDescription, CostMeter, DescribeRequest,
    DetectionRequest, Detections, Fact, FrameRef, ImageTextScoreRequest, JudgeRequest,
    MarkedRegion, ModelError, ModelSet, Operation, PathCues, PathDescription, Perception, PixelBox,
    QuestionRequest, RefineRequest, RefinedEvidence, RegionVerificationRequest, RoomLabelRequest,
    RoomRelevanceRequest, RouteIntentRequest, RouteMatchRequest, Segmentation, SegmentationRequest,
    SimilarityRequest, TargetFacts, TriplesRequest, VerificationTriples, Vlm,
};
use sain_perception_sim::{FrameTruth, SimPerception};
use sain_sim::episode::Episode;
use sain_sim::world::{EpisodeWorld, WorldConfig, WorldError};
use sain_sim::RoomType;
use sain_types::{QuestionKind, RgbImage};

use crate::run::model_set::{ModelSetError, ModelSource, ModelsConfig};
use crate::run::oracle::{OracleKind, OracleSettings, OracleSource, OracleSourceError};

/// Why one operation gave no result.
#[derive(Debug, Error)]
pub enum CallError {
    /// The request JSON does not fit the operation.
    #[error("{0}")]
    Input(String),
    /// The backend failed.
    #[error("{0}")]
    Model(#[from] ModelError),
}

/// Why the backends, the start view or the oracle could not be set up.
#[derive(Debug, Error)]
pub enum ModelCallsError {
    /// The configured backends could not be built.
    #[error("cannot build the model backends: {0}")]
    Backends(#[source] ModelSetError),
    /// The episode's models could not be built.
    #[error(transparent)]
    EpisodeModels(ModelSetError),
    /// The episode's world failed.
    #[error(transparent)]
    World(#[from] WorldError),
    /// The oracle could not be set up.
    #[error("cannot set up the oracle: {0}")]
    Oracle(#[source] OracleSourceError),
    /// The world logged no answer to the oracle's question.
    #[error("the world logged no answer")]
    NoAnswer,
}

/// A result as JSON with a one-line summary.
#[derive(Debug, Clone, PartialEq)]
pub struct CallResult {
    /// The operation's result.
    pub json: Value,
    /// What it says, in one line.
    pub summary: String,
}

/// The configured backends, and the built-in perception when it serves a trait.
pub struct Backends {
    /// What the operations call.
    pub models: ModelSet,
    /// The built-in perception, which must see each rendered frame.
    pub sim: Option<Arc<SimPerception>>,
    /// The source the models came from (names the backend of each operation).
    pub source: ModelSource,
    /// Counts the calls of `models`, their failures and fallbacks.
    pub meter: Arc<CostMeter>,
}

/// Builds the configured backends with the library's one builder. The built-in perception
/// needs the episode's house; without an episode its operations fail with a clear message.
pub fn build_backends(
    models: &ModelsConfig,
    world: &WorldConfig,
    episode: Option<&Episode>,
) -> Result<Backends, ModelCallsError> {
    let source = ModelSource::new(models).map_err(ModelCallsError::Backends)?;
    let built = match episode {
        Some(episode) => {
            let episode_world = EpisodeWorld::new(episode, world)?;
            source.for_episode(&episode_world, world.camera, episode)
        }
        None => source.with_perception(None),
    }
    .map_err(ModelCallsError::EpisodeModels)?;
    Ok(Backends {
        models: built.models,
        sim: built.perception,
        source,
        meter: built.meter,
    })
}

/// A failure as a sentence naming the backend `label`.
pub fn failure_message(label: &str, error: &CallError) -> String {
    match error {
        CallError::Model(ModelError::Unreachable { detail }) => {
            format!("{label} is unreachable: {detail}")
        }
        CallError::Model(ModelError::Timeout { after_ms }) => {
            format!("{label} timed out after {after_ms} ms")
        }
        CallError::Model(e) => format!("{label} failed: {e}"),
        CallError::Input(m) => format!("bad input: {m}"),
    }
}

/// The start view of an episode, published to the built-in perception when there is one.
#[derive(Debug, Clone)]
pub struct StartView {
    /// The colour image.
    pub rgb: RgbImage,
    /// Its frame id.
    pub frame_id: u64,
    /// What the sample requests are about: the target if it is in view, else the largest
    /// visible object; its category and visible box.
    pub subject: Option<(String, PixelBox)>,
}

/// Visible pixels the target needs to be the subject of the sample requests.
pub const MIN_SUBJECT_PX: usize = 200;

/// Renders the start view of `episode`, publishing it to `sim` when given.
pub fn render_start_view(
    episode: &Episode,
    world_config: &WorldConfig,
    sim: Option<&SimPerception>,
) -> Result<StartView, WorldError> {
    let mut world = EpisodeWorld::new(episode, world_config)?;
    let observation = world.reset();
    if let Some(sim) = sim {
        sim.publish(FrameTruth::new(
            observation.frame_id,
            world.frame(),
            world.pose_in_world(),
        ));
    }
    let ids = &world.frame().instance_ids;
    let mut counts: BTreeMap<u32, usize> = BTreeMap::new();
    for &id in ids.as_raw().iter().filter(|&&id| id != 0) {
        *counts.entry(id).or_default() += 1;
    }
    let target = episode.target_object_id;
    let largest = counts
        .iter()
        .max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0)))
        .map(|(&id, _)| id);
    let subject_id = match counts.get(&target) {
        Some(&px) if px >= MIN_SUBJECT_PX => Some(target),
        _ => largest,
    };
    let subject = subject_id.and_then(|id| {
        let object = world.house().object(sain_sim::ObjectId(id))?;
        let mask = BinaryMask::from_bits(
            ids.width_px(),
            ids.height_px(),
            ids.as_raw().iter().map(|&i| i == id).collect(),
        )?;
        Some((
            object.annotation.category.name().to_string(),
            mask.bounding_box()?,
        ))
    });
    Ok(StartView {
        rgb: observation.rgb,
        frame_id: observation.frame_id,
        subject,
    })
}

/// The category the sample requests ask about: the view's subject, else the episode's
/// target, else `chair`.
pub fn subject_category(view: Option<&StartView>, episode: Option<&Episode>) -> String {
    match (view.and_then(|v| v.subject.as_ref()), episode) {
        (Some(subject), _) => subject.0.clone(),
        (None, Some(e)) => e.target_category.name().to_string(),
        (None, None) => "chair".to_string(),
    }
}

/// Sample values for every operation's request, updated from earlier results in a check.
pub struct Samples {
    category: String,
    room_names: Vec<String>,
    box_px: PixelBox,
    mask: Option<BinaryMask>,
    image_size_px: (u32, u32),
    answer: String,
    description: String,
    facts: TargetFacts,
    certain_answers: Vec<String>,
    evidence: String,
}

impl Samples {
    /// Samples about `category`, with boxes in `view` (a 640 x 480 image without one).
    pub fn new(category: &str, view: Option<&StartView>) -> Self {
        let image_size_px = view.map_or((640, 480), |v| (v.rgb.width_px(), v.rgb.height_px()));
        let (w, h) = (image_size_px.0 as f32, image_size_px.1 as f32);
        let centre = PixelBox::new(w * 0.3, h * 0.3, w * 0.7, h * 0.7);
        let facts = TargetFacts::for_category(category).with(Fact::new(Attribute::Colour, "white"));
        Self {
            category: category.to_string(),
            room_names: RoomType::ALL.iter().map(|r| r.name().to_string()).collect(),
            box_px: view
                .and_then(|v| v.subject.as_ref())
                .map_or(centre, |s| s.1),
            mask: None,
            image_size_px,
            answer: format!("It is a white {category} in the living room, next to the window."),
            description: format!("A white {category} with a smooth surface, in the living room."),
            certain_answers: vec![format!("The {category} is white.")],
            evidence: format!("A white {category} in the living room."),
            facts,
        }
    }

    fn region(&self) -> MarkedRegion {
        MarkedRegion {
            box_px: self.box_px,
            mask: self.mask.clone().unwrap_or_else(|| {
                BinaryMask::from_box(self.image_size_px.0, self.image_size_px.1, &self.box_px)
            }),
        }
    }

    /// The sample request of an operation, as JSON.
    pub fn request(&self, operation: Operation) -> Value {
        let category = &self.category;
        let value = match operation {
            Operation::ImageTextScore => json!(ImageTextScoreRequest {
                text: format!("a {category}")
            }),
            Operation::Detect => json!(DetectionRequest::phrase(category.clone())),
            Operation::Segment => json!(SegmentationRequest {
                box_px: self.box_px
            }),
            Operation::LabelRoom => json!(RoomLabelRequest {
                room_names: self.room_names.clone()
            }),
            Operation::VerifyRegion => json!(RegionVerificationRequest {
                region: self.region(),
                target: category.clone()
            }),
            Operation::DescribeCandidate => json!(DescribeRequest {
                region: self.region(),
                category: category.clone()
            }),
            Operation::JudgeCandidate => json!(JudgeRequest {
                region: self.region(),
                facts: self.facts.clone()
            }),
            Operation::AnswerToFacts => json!(AnswerToFactsRequest {
                answer: self.answer.clone(),
                question: Some("What does it look like?".into()),
                category: None,
            }),
            Operation::VerificationTriples => json!(TriplesRequest {
                description: self.description.clone(),
                facts: self.facts.clone()
            }),
            Operation::RefineEvidence => json!(RefineRequest {
                description: self.description.clone(),
                certain_answers: self.certain_answers.clone()
            }),
            Operation::Similarity => json!(SimilarityRequest {
                evidence: self.evidence.clone(),
                facts: self.facts.clone()
            }),
            Operation::MatchRoute => json!(RouteMatchRequest {
                answer: "Turn left and go down the hallway to the kitchen.".into(),
                paths: vec![
                    PathDescription {
                        id: 1,
                        text: "turn left 90 degrees, then 5.0 m through hallway into kitchen"
                            .into(),
                        cues: Some(PathCues {
                            initial_turn_rad: std::f64::consts::FRAC_PI_2,
                            length_m: 5.0,
                            turns_rad: Vec::new(),
                            rooms: vec!["hallway".into(), "kitchen".into()],
                        }),
                    },
                    PathDescription {
                        id: 2,
                        text: "turn right 90 degrees, then 3.0 m into bedroom".into(),
                        cues: Some(PathCues {
                            initial_turn_rad: -std::f64::consts::FRAC_PI_2,
                            length_m: 3.0,
                            turns_rad: Vec::new(),
                            rooms: vec!["bedroom".into()],
                        }),
                    },
                ],
                current_room: Some("living room".into()),
                target: Some(category.clone()),
            }),
            Operation::ParseRouteIntent => json!(RouteIntentRequest {
                answer: "Turn left, walk about 3 meters, then turn right into the kitchen.".into(),
                current_room: Some("living room".into()),
            }),
            Operation::PhraseQuestion => json!(QuestionRequest {
                kind: QuestionKind::Information,
                category: category.clone(),
                facts: self.facts.clone(),
                focus: None,
                variant: 0,
            }),
            Operation::RoomRelevance => json!(RoomRelevanceRequest {
                category: category.clone(),
                facts: self.facts.clone(),
                room_names: self.room_names.clone()
            }),
        };
        value
    }

    /// Takes what later operations can use from a result.
    pub fn learn(&mut self, operation: Operation, result: &Value) {
        match operation {
            Operation::Detect => {
                if let Ok(d) = serde_json::from_value::<Detections>(result.clone()) {
                    if let Some(first) = d.detections.first() {
                        self.box_px = first.box_px;
                    }
                }
            }
            Operation::Segment => {
                if let Ok(s) = serde_json::from_value::<Segmentation>(result.clone()) {
                    if !s.mask.is_empty() {
                        self.mask = Some(s.mask);
                    }
                }
            }
            Operation::DescribeCandidate => {
                if let Ok(d) = serde_json::from_value::<CandidateDescription>(result.clone()) {
                    self.description = d.text;
                }
            }
            Operation::AnswerToFacts => {
                if let Ok(mut f) = serde_json::from_value::<TargetFacts>(result.clone()) {
                    if f.category.is_none() {
                        f.category = Some(self.category.clone());
                    }
                    self.facts = f;
                }
            }
            Operation::VerificationTriples => {
                if let Ok(t) = serde_json::from_value::<VerificationTriples>(result.clone()) {
                    self.certain_answers = t.certain_answers();
                }
            }
            Operation::RefineEvidence => {
                if let Ok(r) = serde_json::from_value::<RefinedEvidence>(result.clone()) {
                    self.evidence = r.text;
                }
            }
            _ => {}
        }
    }
}

/// The order of `models check`: every operation, each after those whose results it uses.
pub const CHECK_ORDER: [Operation; 15] = [
    Operation::ImageTextScore,
    Operation::Detect,
    Operation::Segment,
    Operation::LabelRoom,
    Operation::VerifyRegion,
    Operation::DescribeCandidate,
    Operation::AnswerToFacts,
    Operation::JudgeCandidate,
    Operation::VerificationTriples,
    Operation::RefineEvidence,
    Operation::Similarity,
    Operation::MatchRoute,
    Operation::ParseRouteIntent,
    Operation::PhraseQuestion,
    Operation::RoomRelevance,
];

/// `input` as the request type `T` of `operation`.
fn parse<T: DeserializeOwned>(operation: Operation, input: Value) -> Result<T, CallError> {
    let full = std::any::type_name::<T>();
    let short = full.rsplit("::").next().unwrap_or(full);
    serde_json::from_value(input).map_err(|e| {
        CallError::Input(format!(
            "the input of {operation} is not a valid {short}: {e}"
        ))
    })
}

/// `text` on one line, cut to `max_chars` with `...`.
fn shorten(text: &str, max_chars: usize) -> String {
    let one_line = text.split_whitespace().collect::<Vec<_>>().join(" ");
    if one_line.chars().count() <= max_chars {
        return one_line;
    }
    let cut: String = one_line.chars().take(max_chars.saturating_sub(3)).collect();
    format!("{cut}...")
}

/// A result as JSON with its summary.
fn done<T: serde::Serialize>(result: &T, summary: String) -> Result<CallResult, CallError> {
    let json = serde_json::to_value(result)
        .map_err(|e| CallError::Input(format!("cannot serialise the result: {e}")))?;
    Ok(CallResult { json, summary })
}

/// Runs one operation on `input` (its request as JSON) with the image `frame` (`None`:
/// image operations fail with [`CallError::Input`]); `agent` gives the gate and the
/// similarity thresholds the summary is judged by.
pub fn call_operation(
    operation: Operation,
    models: &ModelSet,
    frame: Option<FrameRef<'_>>,
    input: Value,
    agent: &AgentConfig,
) -> Result<CallResult, CallError> {
    let image = || {
        frame.ok_or_else(|| {
            CallError::Input(format!("{operation} needs an image, and none was rendered"))
        })
    };
    match operation {
        Operation::ImageTextScore => {
            let r = models
                .perception
                .image_text_score(image()?, &parse(operation, input)?)?;
            done(&r, format!("score {:.3}", r.score))
        }
        Operation::Detect => {
            let r = models
                .perception
                .detect(image()?, &parse(operation, input)?)?;
            let boxes: Vec<String> = r
                .detections
                .iter()
                .take(3)
                .map(|d| format!("{} {:.2}", d.phrase, d.score))
                .collect();
            let more = if r.detections.len() > 3 { ", ..." } else { "" };
            let listed = if boxes.is_empty() {
                String::new()
            } else {
                format!(": {}{more}", boxes.join(", "))
            };
            let noun = if r.detections.len() == 1 {
                "box"
            } else {
                "boxes"
            };
            done(&r, format!("{} {noun}{listed}", r.detections.len()))
        }
        Operation::Segment => {
            let r = models
                .perception
                .segment(image()?, &parse(operation, input)?)?;
            done(&r, format!("mask of {} px", r.mask.area_px()))
        }
        Operation::LabelRoom => {
            let r = models.vlm.label_room(image()?, &parse(operation, input)?)?;
            let best = r.best().map_or("no room".to_string(), |b| {
                format!("{} (p = {:.2})", b.room, b.probability)
            });
            done(&r, best)
        }
        Operation::VerifyRegion => {
            let r = models
                .vlm
                .verify_region(image()?, &parse(operation, input)?)?;
            let gate = agent.perception.gate.unwrap_or_default();
            let summary = match sain_models::gate(&r, &gate) {
                Ok(g) => format!(
                    "sampled {:?}, most probable {:?}, p(yes) = {:.2}, H = {:.2} nats: {} by the gate",
                    r.answer,
                    g.answer,
                    g.probabilities.yes,
                    g.entropy_nats,
                    if g.accepted { "accepted" } else { "rejected" }
                ),
                Err(e) => format!("{:?}, rejected by the gate: {e}", r.answer),
            };
            done(&r, summary)
        }
        Operation::DescribeCandidate => {
            let r = models
                .vlm
                .describe_candidate(image()?, &parse(operation, input)?)?;
            done(&r, shorten(&r.text, 60))
        }
        Operation::JudgeCandidate => {
            let r = models
                .vlm
                .judge_candidate(image()?, &parse(operation, input)?)?;
            done(&r, format!("{:?}", r.verdict))
        }
        Operation::AnswerToFacts => {
            let r = models.language.answer_to_facts(&parse(operation, input)?)?;
            done(&r, shorten(&r.to_line(), 60))
        }
        Operation::VerificationTriples => {
            let r = models
                .language
                .verification_triples(&parse(operation, input)?)?;
            let certain = r.triples.iter().filter(|t| t.certain).count();
            done(
                &r,
                format!("{} triples, {certain} certain", r.triples.len()),
            )
        }
        Operation::RefineEvidence => {
            let r = models.language.refine_evidence(&parse(operation, input)?)?;
            done(&r, shorten(&r.text, 60))
        }
        Operation::Similarity => {
            let r = models.language.similarity(&parse(operation, input)?)?;
            let label = agent.perception.verification.label(r.score);
            done(&r, format!("{:.2} ({})", r.score, label.name()))
        }
        Operation::MatchRoute => {
            let r = models.language.match_route(&parse(operation, input)?)?;
            done(
                &r,
                format!("path {}: {}", r.path_id, shorten(&r.reason, 45)),
            )
        }
        Operation::ParseRouteIntent => {
            let r = models
                .language
                .parse_route_intent(&parse(operation, input)?)?;
            done(&r, shorten(&r.summary(), 60))
        }
        Operation::PhraseQuestion => {
            let r = models.language.phrase_question(&parse(operation, input)?)?;
            done(&r, shorten(&r.text, 60))
        }
        Operation::RoomRelevance => {
            let r = models.language.room_relevance(&parse(operation, input)?)?;
            let best = r.best().map_or("no room".to_string(), |b| {
                format!("{} ({:.2})", b.room, b.score)
            });
            done(&r, format!("best {best}"))
        }
    }
}

/// How one call of `sain models check` went.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CheckStatus {
    /// The backend's answer was used.
    Ok,
    /// The operation's fallback ([`Operation::fallback`]) applies instead of the backend's
    /// answer, in the agent as here: the backend answered unusably (malformed, unparseable,
    /// out of range, no log-probabilities, after the output guard's retries), or the output
    /// guard answered with the fallback itself (a phrasing from the template, whatever the
    /// failure).
    Fallback,
    /// No answer: unreachable, timed out, an HTTP error, unsupported, or a bad request.
    Error,
}

impl CheckStatus {
    /// The word in the table: `ok`, `fallback` or `error`.
    pub fn name(self) -> &'static str {
        match self {
            CheckStatus::Ok => "ok",
            CheckStatus::Fallback => "fallback",
            CheckStatus::Error => "error",
        }
    }
}

/// One row of `sain models check`: an operation (or `oracle`) and how its call went.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckRow {
    /// The operation's name, or `oracle`.
    pub operation: String,
    /// The backend that served it.
    pub backend: String,
    /// How the call went.
    pub status: CheckStatus,
    /// Wall time of the call, milliseconds (`None`: not tried).
    pub latency_ms: Option<f64>,
    /// The result's summary, why the fallback was taken (and what it does), or why it failed.
    pub result: String,
}

/// The result column of a row whose operation took its fallback because of `reason`.
fn fallback_message(operation: Operation, reason: &str) -> String {
    format!(
        "no usable answer ({reason}); fallback: {}",
        operation.fallback()
    )
}

/// Runs every operation once in [`CHECK_ORDER`] on `frame` with the requests of `samples`
/// (which learn from each result); a backend found unreachable is not tried again. A call
/// whose answer was unusable is a [`CheckStatus::Fallback`] row with the reason, also when the
/// output guard answered it with the fallback itself (a phrasing from the template).
pub fn check_operations(
    backends: &Backends,
    frame: FrameRef<'_>,
    samples: &mut Samples,
    agent: &AgentConfig,
) -> Vec<CheckRow> {
    let mut rows = Vec::new();
    let mut unreachable: BTreeSet<String> = BTreeSet::new();
    for operation in CHECK_ORDER {
        let label = backends.source.backend_label(operation);
        if unreachable.contains(&label) {
            let message = format!("{label} is unreachable (not tried again)");
            rows.push(CheckRow {
                operation: operation.name().into(),
                backend: label,
                status: CheckStatus::Error,
                latency_ms: None,
                result: message,
            });
            continue;
        }
        let fallbacks_before = backends.meter.snapshot().of(operation).fallbacks;
        let started = Instant::now();
        let result = call_operation(
            operation,
            &backends.models,
            Some(frame),
            samples.request(operation),
            agent,
        );
        let latency_ms = Some(started.elapsed().as_secs_f64() * 1e3);
        let fell_back = backends.meter.snapshot().of(operation).fallbacks > fallbacks_before;
        let (status, message) = match result {
            Ok(called) if fell_back => {
                let reason = backends
                    .meter
                    .last_fallback_reason(operation)
                    .unwrap_or_else(|| "not recorded".into());
                let message = format!(
                    "{}: {}",
                    fallback_message(operation, &reason),
                    called.summary
                );
                (CheckStatus::Fallback, message)
            }
            Ok(called) => {
                samples.learn(operation, &called.json);
                (CheckStatus::Ok, called.summary)
            }
            Err(CallError::Model(error)) if error.is_bad_output() => (
                CheckStatus::Fallback,
                fallback_message(operation, &error.to_string()),
            ),
            Err(error) => {
                if matches!(error, CallError::Model(ModelError::Unreachable { .. })) {
                    unreachable.insert(label.clone());
                }
                (CheckStatus::Error, failure_message(&label, &error))
            }
        };
        rows.push(CheckRow {
            operation: operation.name().into(),
            backend: label,
            status,
            latency_ms,
            result: message,
        });
    }
    rows
}

/// The question [`check_oracle`] asks.
pub const ORACLE_CHECK_QUESTION: &str = "What colour is it?";

/// With `[oracle] kind = "http"`: one information question to the LLM oracle through the
/// world of `episode`, as a row of the check (`None` for the other kinds).
pub fn check_oracle(
    episode: &Episode,
    world_config: &WorldConfig,
    oracle_settings: &OracleSettings,
) -> Result<Option<CheckRow>, ModelCallsError> {
    if oracle_settings.kind != OracleKind::Http {
        return Ok(None);
    }
    let oracle = OracleSource::new(oracle_settings, None).map_err(ModelCallsError::Oracle)?;
    let label = oracle.describe();
    let row = |status, latency_ms, result| CheckRow {
        operation: "oracle".into(),
        backend: label.clone(),
        status,
        latency_ms,
        result,
    };
    if let Err(error) = oracle.reach() {
        return Ok(Some(row(CheckStatus::Error, None, error.to_string())));
    }
    let mut world = EpisodeWorld::new(episode, world_config)?;
    if let Some(answerer) = oracle.answerer() {
        world.set_answerer(answerer);
    }
    world.reset();
    let started = Instant::now();
    world.step(&sain_types::Action::Ask {
        question: ORACLE_CHECK_QUESTION.into(),
    })?;
    let latency_ms = Some(started.elapsed().as_secs_f64() * 1e3);
    let turn = world
        .log()
        .dialogue
        .last()
        .ok_or(ModelCallsError::NoAnswer)?;
    Ok(Some(match &turn.fallback {
        None => row(
            CheckStatus::Ok,
            latency_ms,
            format!("\"{ORACLE_CHECK_QUESTION}\" -> {:?}", turn.answer),
        ),
        Some(why) => row(
            CheckStatus::Fallback,
            latency_ms,
            format!("{why}; fallback: the rules oracle answers"),
        ),
    }))
}

/// The request of `operation`: the `sample` with the keys of `user` put in; a key the
/// sample lacks is an error listing the valid ones.
pub fn merge_request(
    operation: Operation,
    sample: &Value,
    user: Option<serde_json::Map<String, Value>>,
) -> Result<Value, CallError> {
    let mut input = sample.clone();
    if let (Some(user), Some(object)) = (user, input.as_object_mut()) {
        let known: Vec<String> = object.keys().cloned().collect();
        for (key, value) in user {
            if !object.contains_key(&key) {
                return Err(CallError::Input(format!(
                    "unknown key {key:?} in the input of {operation}; its keys are: {}",
                    known.join(", ")
                )));
            }
            object.insert(key, value);
        }
    }
    Ok(input)
}

/// Checks `input` as the request of `operation`, naming the wrong key when putting the
/// `sample`'s value there makes it valid.
pub fn validate_request(
    operation: Operation,
    input: &Value,
    sample: &Value,
) -> Result<(), CallError> {
    parse_request(operation, input).map_err(|reason| {
        let detail = match name_bad_key(operation, input, sample) {
            Some(key) => format!("key {key:?}: {reason}"),
            None => reason,
        };
        CallError::Input(format!("the input of {operation} is not valid: {detail}"))
    })
}

/// Fills `region.mask` from `region.box_px` when a request gives a box only.
pub fn fill_region_mask(input: &mut Value, width_px: u32, height_px: u32) -> Result<(), String> {
    let Some(region) = input.get_mut("region").and_then(Value::as_object_mut) else {
        return Ok(());
    };
    if region.contains_key("mask") {
        return Ok(());
    }
    let box_value = region
        .get("box_px")
        .cloned()
        .ok_or("`region` needs a `box_px` (and optionally a `mask`)")?;
    let box_px: PixelBox = serde_json::from_value(box_value)
        .map_err(|e| format!("`region.box_px` is not a valid PixelBox: {e}"))?;
    let mask = BinaryMask::from_box(width_px, height_px, &box_px);
    region.insert(
        "mask".into(),
        serde_json::to_value(mask).map_err(|e| e.to_string())?,
    );
    Ok(())
}

/// Checks that `input` deserialises as the request of `operation`.
pub fn parse_request(operation: Operation, input: &Value) -> Result<(), String> {
    fn is<T: DeserializeOwned>(input: &Value) -> Result<(), String> {
        serde_json::from_value::<T>(input.clone())
            .map(|_| ())
            .map_err(|e| e.to_string())
    }
    match operation {
        Operation::ImageTextScore => is::<ImageTextScoreRequest>(input),
        Operation::Detect => is::<DetectionRequest>(input),
        Operation::Segment => is::<SegmentationRequest>(input),
        Operation::LabelRoom => is::<RoomLabelRequest>(input),
        Operation::VerifyRegion => is::<RegionVerificationRequest>(input),
        Operation::DescribeCandidate => is::<DescribeRequest>(input),
        Operation::JudgeCandidate => is::<JudgeRequest>(input),
        Operation::AnswerToFacts => is::<AnswerToFactsRequest>(input),
        Operation::VerificationTriples => is::<TriplesRequest>(input),
        Operation::RefineEvidence => is::<RefineRequest>(input),
        Operation::Similarity => is::<SimilarityRequest>(input),
        Operation::MatchRoute => is::<RouteMatchRequest>(input),
        Operation::ParseRouteIntent => is::<RouteIntentRequest>(input),
        Operation::PhraseQuestion => is::<QuestionRequest>(input),
        Operation::RoomRelevance => is::<RoomRelevanceRequest>(input),
    }
}

/// The first top-level key whose sample value makes an invalid `input` valid (the key that is
/// wrong), if there is one.
pub fn name_bad_key(operation: Operation, input: &Value, sample: &Value) -> Option<String> {
    let object = input.as_object()?;
    object.keys().find_map(|key| {
        let mut trial = input.clone();
        let replacement = sample.get(key)?.clone();
        trial.as_object_mut()?.insert(key.clone(), replacement);
        parse_request(operation, &trial).ok().map(|()| key.clone())
    })
}

#[cfg(test)]
mod tests {
    use sain_models::testing::FakeModels;
    use sain_models::Language;

    use super::*;

    #[test]
    fn every_operation_is_checked_once() {
        let mut ops = CHECK_ORDER.to_vec();
        ops.sort();
        ops.dedup();
        assert_eq!(ops.len(), Operation::ALL.len());
    }

    #[test]
    fn sample_inputs_parse_as_their_requests() {
        let samples = Samples::new("chair", None);
        let models = ModelSource::builtin().with_perception(None).unwrap().models;
        let config = AgentConfig::default();
        for op in CHECK_ORDER {
            let r = call_operation(op, &models, None, samples.request(op), &config);
            if op.needs_image() {
                assert!(matches!(r, Err(CallError::Input(_))), "{op}");
            } else {
                assert!(
                    r.is_ok(),
                    "{op}: {}",
                    r.err().map(|e| e.to_string()).unwrap_or_default()
                );
            }
        }
        let bad = call_operation(
            Operation::Similarity,
            &models,
            None,
            json!({"evidence": 3}),
            &config,
        );
        let text = bad.err().map(|e| e.to_string()).unwrap_or_default();
        assert!(text.contains("SimilarityRequest"), "{text}");
    }

    /// The built-in language, but its phrasing is not JSON and its room relevance is out of
    /// range: two unusable answers.
    fn unusable_answers() -> FakeModels {
        let builtin = sain_models::BuiltinLanguage::new();
        FakeModels::new()
            .with_language_base(sain_models::BuiltinLanguage::new())
            .with_phrase_question(|_| {
                Err(ModelError::MalformedResponse {
                    detail: "no JSON object in \"Sorry.\"".into(),
                })
            })
            .with_room_relevance(move |r| {
                let mut relevance = builtin.room_relevance(r)?;
                if let Some(first) = relevance.scores.first_mut() {
                    first.score = 1.7;
                }
                Ok(relevance)
            })
    }

    #[test]
    fn unusable_answers_are_fallback_rows_with_their_reason_and_counted() {
        let source = ModelSource::builtin();
        let built = source.with_perception(None).unwrap();
        let meter = Arc::clone(&built.meter);
        let guard = sain_models::GuardConfig {
            max_retries: 1,
            initial_delay_ms: 1,
            max_delay_ms: 1,
        };
        let language = sain_models::Counted::new(
            sain_models::Guarded::new(unusable_answers(), guard, Some(Arc::clone(&meter))),
            Arc::clone(&meter),
        );
        let backends = Backends {
            models: ModelSet::new(
                Arc::clone(&built.models.perception),
                Arc::clone(&built.models.vlm),
                Arc::new(language),
            ),
            sim: None,
            source,
            meter: Arc::clone(&meter),
        };
        let image = RgbImage::new(64, 48);
        let mut samples = Samples::new("chair", None);
        let rows = check_operations(
            &backends,
            FrameRef::new(&image, 0),
            &mut samples,
            &AgentConfig::default(),
        );
        let row = |op: Operation| {
            rows.iter()
                .find(|r| r.operation == op.name())
                .cloned()
                .unwrap()
        };
        // The guard answered with the template: a question, but the fallback's.
        let phrase = row(Operation::PhraseQuestion);
        assert_eq!(phrase.status, CheckStatus::Fallback, "{phrase:?}");
        assert!(
            phrase.result.contains("no JSON object"),
            "{}",
            phrase.result
        );
        assert!(
            phrase.result.contains(Operation::PhraseQuestion.fallback()),
            "{}",
            phrase.result
        );
        // Out of range after the retry: an error, for which the agent takes the fallback.
        let rooms = row(Operation::RoomRelevance);
        assert_eq!(rooms.status, CheckStatus::Fallback, "{rooms:?}");
        assert!(rooms.result.contains("1.7"), "{}", rooms.result);
        assert!(rooms.result.contains(Operation::RoomRelevance.fallback()));
        assert_eq!(row(Operation::Similarity).status, CheckStatus::Ok);
        // No world for the built-in perception: an error, not a fallback.
        assert_eq!(row(Operation::Detect).status, CheckStatus::Error);
        let cost = meter.snapshot();
        assert_eq!(cost.of(Operation::PhraseQuestion).fallbacks, 1);
        assert_eq!(cost.of(Operation::RoomRelevance).fallbacks, 1);
        assert_eq!(cost.of(Operation::Similarity).fallbacks, 0);
    }

    #[test]
    fn the_wrong_key_is_named() {
        let samples = Samples::new("chair", None);
        let sample = samples.request(Operation::Similarity);
        let mut bad = sample.clone();
        bad["evidence"] = json!(3);
        assert!(parse_request(Operation::Similarity, &bad).is_err());
        assert_eq!(
            name_bad_key(Operation::Similarity, &bad, &sample).as_deref(),
            Some("evidence")
        );
        for op in CHECK_ORDER {
            assert!(parse_request(op, &samples.request(op)).is_ok(), "{op}");
        }
    }

    #[test]
    fn box_only_regions_get_a_mask() {
        let mut v = json!({"region": {"box_px": {"u_min_px": 1.0, "v_min_px": 1.0, "u_max_px": 3.0, "v_max_px": 2.0}}});
        fill_region_mask(&mut v, 4, 4).unwrap();
        let region: MarkedRegion = serde_json::from_value(v["region"].clone()).unwrap();
        assert_eq!(region.mask.area_px(), 2);
        let mut bad = json!({"region": {}});
        assert!(fill_region_mask(&mut bad, 4, 4).is_err());
    }
}
