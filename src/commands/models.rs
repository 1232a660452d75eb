//! `sain models check` and `sain models call`: reach the configured model backends, run one
//! call of each operation on a rendered frame, or one operation by hand.

use std::collections::BTreeSet;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use serde::de::DeserializeOwned;
use serde_json::{json, Value};

use sain_models::{
    AnswerToFactsRequest, Attribute, BinaryMask, CandidateDescription, DescribeRequest,
    DetectionRequest, Detections, Fact, FrameRef, ImageTextScoreRequest, JudgeRequest,
    MarkedRegion, ModelError, ModelSet, Operation, PathCues, PathDescription, Perception, PixelBox,
    QuestionRequest, RefineRequest, RefinedEvidence, RegionVerificationRequest, RoomLabelRequest,
    RoomRelevanceRequest, RouteIntentRequest, RouteMatchRequest, Segmentation, SegmentationRequest,
    SimilarityRequest, TargetFacts, TriplesRequest, VerificationTriples, Vlm,
};
use sain_perception_sim::{FrameTruth, SimPerception};
use sain_sim::episode::{generate_episodes, Episode};
use sain_sim::world::EpisodeWorld;
use sain_sim::RoomType;
use sain_types::{QuestionKind, RgbImage};

use crate::config::SainConfig;
use sain_core::agent::AgentConfig;
use sain_eval::model_set::ModelSource;
use sain_eval::oracle::{OracleKind, OracleSource};

/// `sain models ...`.
#[derive(Debug, Subcommand)]
pub enum ModelsCommand {
    /// Reach each configured backend and run one call of every operation on the start view
    /// of an episode; prints operation, backend, ok/error, latency and a short result.
    /// Exits non-zero if any operation failed.
    Check(CheckArgs),
    /// Run one operation by hand and print its JSON result.
    #[command(after_help = CALL_EXAMPLES)]
    Call(CallArgs),
}

const CALL_EXAMPLES: &str = "\
The input is the operation's request as JSON; keys left out take sample values (print them
with --show-input). Image operations run on the start view of --episode; a `region` given as
{\"box_px\": {...}} without a `mask` gets the box as its mask.

Examples:
  sain models call answer-to-facts --input '{\"answer\": \"It is a white rectangular washing machine in the storage room.\"}'
  sain models call answer-to-facts --input '{\"answer\": \"The blue one, next to the bed.\", \"question\": \"What does it look like?\", \"category\": \"chair\"}'
  sain models call similarity --input '{\"evidence\": \"A red wooden chair.\", \"facts\": {\"category\": \"chair\", \"facts\": [{\"attribute\": \"colour\", \"value\": \"red\"}]}}'
  sain models call match-route --input '{\"answer\": \"Turn left.\", \"paths\": [{\"id\": 1, \"text\": \"turn left 90 degrees, 4 m\"}, {\"id\": 2, \"text\": \"turn right 90 degrees, 3 m\"}]}'
  sain models call phrase-question --input '{\"kind\": \"route\", \"category\": \"sofa\"}'
  sain models call detect --input '{\"phrases\": [\"chair\", \"sofa\"]}' --episode 2
  sain models call verify-region --input '{\"region\": {\"box_px\": {\"u_min_px\": 100, \"v_min_px\": 120, \"u_max_px\": 300, \"v_max_px\": 400}}, \"target\": \"chair\"}'

Operations: image_text_score, detect, segment, label_room, verify_region, describe_candidate,
judge_candidate, verification_triples, refine_evidence, similarity, match_route,
answer_to_facts, phrase_question, room_relevance (dashes work too).";

/// Which episode's start view the image operations see.
#[derive(Debug, Args)]
pub struct EpisodeArgs {
    /// Episode file; when it does not exist one episode is generated in memory (seed 0).
    #[arg(long, default_value = "out/episodes.jsonl.gz")]
    pub episodes: PathBuf,
    /// Episode index or id.
    #[arg(long, default_value = "0")]
    pub episode: String,
}

/// Arguments of `sain models check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The episode whose start view is used.
    #[command(flatten)]
    pub scene: EpisodeArgs,
}

/// Arguments of `sain models call`.
#[derive(Debug, Args)]
pub struct CallArgs {
    /// The operation, e.g. `answer-to-facts`, `detect`, `verify_region`.
    pub operation: String,
    /// The request as JSON (an object; missing keys take sample values).
    #[arg(long, conflicts_with = "input_file")]
    pub input: Option<String>,
    /// A file holding the request as JSON.
    #[arg(long)]
    pub input_file: Option<PathBuf>,
    /// Print the request actually sent (after filling in sample values) before the result.
    #[arg(long)]
    pub show_input: bool,
    /// The episode whose start view image operations use.
    #[command(flatten)]
    pub scene: EpisodeArgs,
}

/// Runs `sain models ...`.
pub fn run(command: &ModelsCommand, config: &SainConfig) -> Result<()> {
    match command {
        ModelsCommand::Check(args) => check(args, config),
        ModelsCommand::Call(args) => call(args, config),
    }
}

/// Why one operation gave no result.
#[derive(Debug)]
enum OpError {
    /// The request JSON does not fit the operation.
    Input(String),
    /// The backend failed.
    Model(ModelError),
}

impl std::fmt::Display for OpError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            OpError::Input(m) => f.write_str(m),
            OpError::Model(e) => write!(f, "{e}"),
        }
    }
}

impl From<ModelError> for OpError {
    fn from(e: ModelError) -> Self {
        OpError::Model(e)
    }
}

/// A result as JSON with a one-line summary.
struct Called {
    json: Value,
    summary: String,
}

/// The configured backends, and the built-in perception when it serves a trait.
struct Backends {
    models: ModelSet,
    sim: Option<Arc<SimPerception>>,
    source: ModelSource,
}

/// Builds the configured backends with the library's one builder. The built-in perception
/// needs the episode's house; without an episode its operations fail with a clear message.
fn build_backends(config: &SainConfig, episode: Option<&Episode>) -> Result<Backends> {
    let source = ModelSource::new(&config.models).context("cannot build the model backends")?;
    let built = match episode {
        Some(episode) => {
            let world = EpisodeWorld::new(episode, &config.world)?;
            source.for_episode(&world, config.world.camera, episode)?
        }
        None => source.with_perception(None)?,
    };
    Ok(Backends {
        models: built.models,
        sim: built.perception,
        source,
    })
}

/// A failure as a sentence naming the backend.
fn failure_message(label: &str, error: &OpError) -> String {
    match error {
        OpError::Model(ModelError::Unreachable { detail }) => {
            format!("{label} is unreachable: {detail}")
        }
        OpError::Model(ModelError::Timeout { after_ms }) => {
            format!("{label} timed out after {after_ms} ms")
        }
        OpError::Model(e) => format!("{label} failed: {e}"),
        OpError::Input(m) => format!("bad input: {m}"),
    }
}

/// The start view of an episode, published to the built-in perception when there is one.
struct View {
    rgb: RgbImage,
    frame_id: u64,
    /// What the sample requests are about: the target if it is in view, else the largest
    /// visible object; its category and visible box.
    subject: Option<(String, PixelBox)>,
}

fn load_episode(args: &EpisodeArgs, config: &SainConfig) -> Result<Episode> {
    if args.episodes.exists() {
        return super::pick_episode(&args.episodes, &args.episode);
    }
    eprintln!(
        "note: {} does not exist; using one episode generated in memory (seed 0)",
        args.episodes.display()
    );
    generate_episodes(1, 0, &config.episodes)
        .context("cannot generate an episode")?
        .into_iter()
        .next()
        .context("the generator made no episode")
}

fn render_view(
    episode: &Episode,
    config: &SainConfig,
    sim: Option<&SimPerception>,
) -> Result<View> {
    let mut world = EpisodeWorld::new(episode, &config.world)?;
    let observation = world.reset();
    if let Some(sim) = sim {
        sim.publish(FrameTruth::new(
            observation.frame_id,
            world.frame(),
            world.pose_in_world(),
        ));
    }
    let ids = &world.frame().instance_ids;
    let mut counts: std::collections::BTreeMap<u32, usize> = std::collections::BTreeMap::new();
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
    Ok(View {
        rgb: observation.rgb,
        frame_id: observation.frame_id,
        subject,
    })
}

/// Visible pixels the target needs to be the subject of the sample requests.
const MIN_SUBJECT_PX: usize = 200;

/// Sample values for every operation's request, updated from earlier results in a check.
struct Samples {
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
    fn new(category: &str, view: Option<&View>) -> Self {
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
    fn input(&self, operation: Operation) -> Value {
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
    fn learn(&mut self, operation: Operation, result: &Value) {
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
const CHECK_ORDER: [Operation; 15] = [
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

fn parse<T: DeserializeOwned>(operation: Operation, input: Value) -> Result<T, OpError> {
    let full = std::any::type_name::<T>();
    let short = full.rsplit("::").next().unwrap_or(full);
    serde_json::from_value(input).map_err(|e| {
        OpError::Input(format!(
            "the input of {operation} is not a valid {short}: {e}"
        ))
    })
}

fn shorten(text: &str, max_chars: usize) -> String {
    let one_line = text.split_whitespace().collect::<Vec<_>>().join(" ");
    if one_line.chars().count() <= max_chars {
        return one_line;
    }
    let cut: String = one_line.chars().take(max_chars.saturating_sub(3)).collect();
    format!("{cut}...")
}

fn done<T: serde::Serialize>(result: &T, summary: String) -> Result<Called, OpError> {
    let json = serde_json::to_value(result)
        .map_err(|e| OpError::Input(format!("cannot serialise the result: {e}")))?;
    Ok(Called { json, summary })
}

/// Runs one operation on `input`.
fn dispatch(
    operation: Operation,
    models: &ModelSet,
    frame: Option<FrameRef<'_>>,
    input: Value,
    agent: &AgentConfig,
) -> Result<Called, OpError> {
    let image = || {
        frame.ok_or_else(|| {
            OpError::Input(format!("{operation} needs an image, and none was rendered"))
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

/// Runs `sain models check`.
pub fn check(args: &CheckArgs, config: &SainConfig) -> Result<()> {
    let episode = load_episode(&args.scene, config)?;
    let backends = build_backends(config, Some(&episode))?;
    let view = render_view(&episode, config, backends.sim.as_deref())?;
    let frame = FrameRef::new(&view.rgb, view.frame_id);
    let subject = view
        .subject
        .as_ref()
        .map_or(episode.target_category.name(), |s| s.0.as_str())
        .to_string();
    let mut samples = Samples::new(&subject, Some(&view));
    outln!(
        "episode {} (target {}), start view {}x{} px; sample requests ask about: {subject}",
        episode.episode_id,
        episode.target_category.name(),
        view.rgb.width_px(),
        view.rgb.height_px()
    );
    outln!(
        "backends: perception = {}, vlm = {}, language = {}",
        config.models.perception.name(),
        config.models.vlm.name(),
        config.models.language.name()
    );
    let rows_header = ["operation", "backend", "status", "latency", "result"];
    let mut rows: Vec<[String; 5]> = Vec::new();
    let mut failures = Vec::new();
    let mut unreachable: BTreeSet<String> = BTreeSet::new();
    for operation in CHECK_ORDER {
        let label = backends.source.backend_label(operation);
        if unreachable.contains(&label) {
            let message = format!("{label} is unreachable (not tried again)");
            rows.push([
                operation.name().into(),
                label,
                "error".into(),
                "-".into(),
                message.clone(),
            ]);
            failures.push(format!("{operation}: {message}"));
            continue;
        }
        let started = Instant::now();
        let result = dispatch(
            operation,
            &backends.models,
            Some(frame),
            samples.input(operation),
            &config.agent,
        );
        let latency = format!("{:.1} ms", started.elapsed().as_secs_f64() * 1e3);
        match result {
            Ok(called) => {
                samples.learn(operation, &called.json);
                rows.push([
                    operation.name().into(),
                    label,
                    "ok".into(),
                    latency,
                    called.summary,
                ]);
            }
            Err(error) => {
                if matches!(error, OpError::Model(ModelError::Unreachable { .. })) {
                    unreachable.insert(label.clone());
                }
                let message = failure_message(&label, &error);
                rows.push([
                    operation.name().into(),
                    label,
                    "error".into(),
                    latency,
                    message.clone(),
                ]);
                failures.push(format!("{operation}: {message}"));
            }
        }
    }
    if let Some(row) = check_oracle(&episode, config)? {
        if row[2] != "ok" {
            failures.push(format!("oracle: {}", row[4]));
        }
        rows.push(row);
    }
    print_table(&rows_header, &rows)?;
    if failures.is_empty() {
        outln!("all {} operations ok", rows.len());
        return Ok(());
    }
    for f in &failures {
        eprintln!("failed: {f}");
    }
    bail!("{} of {} operations failed", failures.len(), rows.len())
}

/// With `[oracle] kind = "http"`: one information question to the LLM oracle through the
/// world, as a row of the check's table (`None` for the other kinds).
fn check_oracle(episode: &Episode, config: &SainConfig) -> Result<Option<[String; 5]>> {
    if config.oracle.kind != OracleKind::Http {
        return Ok(None);
    }
    let oracle = OracleSource::new(&config.oracle, None).context("cannot set up the oracle")?;
    let label = oracle.describe();
    if let Err(error) = oracle.reach() {
        return Ok(Some([
            "oracle".into(),
            label,
            "error".into(),
            "-".into(),
            error.to_string(),
        ]));
    }
    let mut world = EpisodeWorld::new(episode, &config.world)?;
    if let Some(answerer) = oracle.answerer() {
        world.set_answerer(answerer);
    }
    world.reset();
    let started = Instant::now();
    world.step(&sain_types::Action::Ask {
        question: "What colour is it?".into(),
    })?;
    let latency = format!("{:.1} ms", started.elapsed().as_secs_f64() * 1e3);
    let turn = world
        .log()
        .dialogue
        .last()
        .context("the world logged no answer")?;
    Ok(Some(match &turn.fallback {
        None => [
            "oracle".into(),
            label,
            "ok".into(),
            latency,
            format!("\"What colour is it?\" -> {:?}", turn.answer),
        ],
        Some(why) => ["oracle".into(), label, "error".into(), latency, why.clone()],
    }))
}

fn print_table(header: &[&str; 5], rows: &[[String; 5]]) -> Result<()> {
    let mut widths = header.map(|h| h.chars().count());
    for row in rows {
        for (w, cell) in widths.iter_mut().zip(row) {
            *w = (*w).max(cell.chars().count());
        }
    }
    let line = |cells: [&str; 5]| {
        let mut out = String::new();
        for (i, (cell, w)) in cells.iter().zip(widths).enumerate() {
            if i + 1 == cells.len() {
                out.push_str(cell);
            } else {
                out.push_str(&format!("{cell:<w$}  "));
            }
        }
        outln!("{}", out.trim_end());
        anyhow::Ok(())
    };
    line(*header)?;
    for row in rows {
        line([&row[0], &row[1], &row[2], &row[3], &row[4]])?;
    }
    Ok(())
}

/// Fills `region.mask` from `region.box_px` when a request gives a box only.
fn fill_region_mask(input: &mut Value, width_px: u32, height_px: u32) -> Result<(), String> {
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

/// The longest `answer` (and `question`) a request may carry, characters
/// (MAX_ANSWER_CHARS): an oracle's answer is a sentence or two.
pub const MAX_ANSWER_CHARS: usize = 10_000;

/// The largest request file read, bytes (MAX_REQUEST_BYTES).
pub const MAX_REQUEST_BYTES: u64 = 64 << 20;

/// Reads the user's request JSON: an object, or nothing.
fn read_input(args: &CallArgs) -> Result<Option<serde_json::Map<String, Value>>> {
    let (text, origin) = match (&args.input, &args.input_file) {
        (Some(t), _) => (t.clone(), "--input".to_string()),
        (None, Some(p)) => (
            crate::config::read_bounded_text(p, MAX_REQUEST_BYTES, "MAX_REQUEST_BYTES")?,
            p.display().to_string(),
        ),
        (None, None) => return Ok(None),
    };
    let value: Value =
        serde_json::from_str(&text).with_context(|| format!("{origin} is not valid JSON"))?;
    match value {
        Value::Object(map) => {
            for field in ["answer", "question"] {
                if let Some(Value::String(t)) = map.get(field) {
                    let chars = t.chars().count();
                    if chars > MAX_ANSWER_CHARS {
                        bail!("{origin}: `{field}` is {chars} characters, more than MAX_ANSWER_CHARS ({MAX_ANSWER_CHARS})");
                    }
                }
            }
            Ok(Some(map))
        }
        other => bail!("{origin} must be a JSON object (the operation's request), got {other}"),
    }
}

/// Checks that `input` deserialises as the request of `operation`.
fn parse_request(operation: Operation, input: &Value) -> Result<(), String> {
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
fn name_bad_key(operation: Operation, input: &Value, sample: &Value) -> Option<String> {
    let object = input.as_object()?;
    object.keys().find_map(|key| {
        let mut trial = input.clone();
        let replacement = sample.get(key)?.clone();
        trial.as_object_mut()?.insert(key.clone(), replacement);
        parse_request(operation, &trial).ok().map(|()| key.clone())
    })
}

/// Runs `sain models call`.
pub fn call(args: &CallArgs, config: &SainConfig) -> Result<()> {
    let Some(operation) = Operation::from_name(&args.operation) else {
        let names: Vec<&str> = Operation::ALL.iter().map(|o| o.name()).collect();
        bail!(
            "unknown operation {:?}; valid operations: {}",
            args.operation,
            names.join(", ")
        );
    };
    let user = read_input(args)?;
    let (episode, view_needed) = if operation.needs_image() {
        (Some(load_episode(&args.scene, config)?), true)
    } else {
        (None, false)
    };
    let backends = build_backends(config, episode.as_ref())?;
    let view = match (&episode, view_needed) {
        (Some(e), true) => Some(render_view(e, config, backends.sim.as_deref())?),
        _ => None,
    };
    let category = match (&view, &episode) {
        (
            Some(View {
                subject: Some(s), ..
            }),
            _,
        ) => s.0.clone(),
        (_, Some(e)) => e.target_category.name().to_string(),
        _ => "chair".to_string(),
    };
    let samples = Samples::new(&category, view.as_ref());
    let sample = samples.input(operation);
    let mut input = sample.clone();
    if let (Some(user), Some(object)) = (user, input.as_object_mut()) {
        let known: Vec<String> = object.keys().cloned().collect();
        for (key, value) in user {
            if !object.contains_key(&key) {
                bail!(
                    "unknown key {key:?} in the input of {operation}; its keys are: {}",
                    known.join(", ")
                );
            }
            object.insert(key, value);
        }
    }
    if let Some(v) = &view {
        fill_region_mask(&mut input, v.rgb.width_px(), v.rgb.height_px())
            .map_err(anyhow::Error::msg)?;
    }
    if args.show_input {
        eprintln!("{}", serde_json::to_string(&input)?);
    }
    let frame = view.as_ref().map(|v| FrameRef::new(&v.rgb, v.frame_id));
    let label = backends.source.backend_label(operation);
    if let Err(reason) = parse_request(operation, &input) {
        let detail = match name_bad_key(operation, &input, &sample) {
            Some(key) => format!("key {key:?}: {reason}"),
            None => reason,
        };
        bail!("the input of {operation} is not valid: {detail}");
    }
    let called = dispatch(operation, &backends.models, frame, input, &config.agent)
        .map_err(|e| anyhow::anyhow!(failure_message(&label, &e)))?;
    outln!("{}", serde_json::to_string_pretty(&called.json)?);
    Ok(())
}

#[cfg(test)]
mod tests {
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
            let r = dispatch(op, &models, None, samples.input(op), &config);
            if op.needs_image() {
                assert!(matches!(r, Err(OpError::Input(_))), "{op}");
            } else {
                assert!(
                    r.is_ok(),
                    "{op}: {}",
                    r.err().map(|e| e.to_string()).unwrap_or_default()
                );
            }
        }
        let bad = dispatch(
            Operation::Similarity,
            &models,
            None,
            json!({"evidence": 3}),
            &config,
        );
        let text = bad.err().map(|e| e.to_string()).unwrap_or_default();
        assert!(text.contains("SimilarityRequest"), "{text}");
    }

    #[test]
    fn the_wrong_key_is_named() {
        let samples = Samples::new("chair", None);
        let sample = samples.input(Operation::Similarity);
        let mut bad = sample.clone();
        bad["evidence"] = json!(3);
        assert!(parse_request(Operation::Similarity, &bad).is_err());
        assert_eq!(
            name_bad_key(Operation::Similarity, &bad, &sample).as_deref(),
            Some("evidence")
        );
        for op in CHECK_ORDER {
            assert!(parse_request(op, &samples.input(op)).is_ok(), "{op}");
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
