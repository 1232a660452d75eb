//! The agent loop: reset with the instruction, then one action (or question) per observation.

use std::collections::BTreeMap;

use glam::DVec2;
use sain_models::ops::{
    AnswerToFactsRequest, ImageTextScoreRequest, RoomLabelRequest, RoomRelevanceRequest,
};
use sain_models::{CandidateLabel, FrameRef, ModelSet};
use sain_types::{Action, Observation, Pose2, QuestionKind};

use super::candidates::{CandidateTracker, PerceptionFrame, PerceptionReport};
use super::config::{AgentConfig, ConfigError, Policy};
use super::dialogue::{label_of_yes_no, AwaitingAnswer, DialogueState, QuestionMarker};
use super::exploration::Exploration;
use super::motion::{Motion, MoveStep};
use super::trace::{AnswerEffect, GoalTrace, Phase, QuestionTrace, StepTrace};
use crate::control::approach::{confirmed_step, pending_waypoint};
use crate::control::controller::turn_towards_yaw;
use crate::control::{ConfirmedStep, ControlError};
use crate::maps::{
    DepthFrame, MapError, NodeKind, ObjectId, ObjectMap, ObstacleMap, RoomId, RoomLabel, RoomMap,
    TopologicalGraph, ValueMap,
};
use crate::route::heading::{
    agrees_with, heading_path, stated_heading, StatedHeading, HEADING_PATH_ID,
};
use crate::route::{ground_route_answer, RouteContext, RouteMemory};
use crate::scoring::{
    score_frontiers, FrontierPriors, FrontierRanking, HistoryField, RoomMask, RouteMask,
};
use sain_models::builtin::lexicon::Lexicon;

/// Why the agent could not go on.
#[derive(Debug, thiserror::Error)]
pub enum AgentError {
    /// A setting is out of range.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A map refused the observation (wrong image sizes, non-finite pose, ...).
    #[error("observation at step {step_index}: {source}")]
    Map {
        /// The observation's step index.
        step_index: u32,
        /// The map's error.
        source: MapError,
    },
    /// A controller setting was refused.
    #[error(transparent)]
    Control(#[from] ControlError),
    /// `step` was called before `reset`.
    #[error("step called before reset")]
    NotReset,
    /// An instruction or an answer is longer than the agent reads.
    #[error("{what} is {chars} characters, more than {limit_name} ({max})")]
    TextTooLong {
        /// Which text ("the instruction", "the answer at step 12").
        what: String,
        /// Its length, characters.
        chars: usize,
        /// The bound's name.
        limit_name: &'static str,
        /// The bound, characters.
        max: usize,
    },
}

/// Longest instruction the agent reads, characters (an instruction names one category).
pub const MAX_INSTRUCTION_CHARS: usize = 1_000;

/// Longest answer the agent reads, characters (an oracle's answer is a sentence or two).
pub const MAX_ANSWER_CHARS: usize = 10_000;

/// Fails with [`AgentError::TextTooLong`] when `text` has more than `max` characters.
fn check_length(
    text: &str,
    max: usize,
    limit_name: &'static str,
    what: impl FnOnce() -> String,
) -> Result<(), AgentError> {
    // Bytes bound characters from above: only long texts need counting.
    if text.len() <= max {
        return Ok(());
    }
    let chars = text.chars().count();
    if chars <= max {
        return Ok(());
    }
    Err(AgentError::TextTooLong {
        what: what(),
        chars,
        limit_name,
        max,
    })
}

/// One step's output.
#[derive(Debug, Clone)]
pub struct AgentStep {
    /// The action (or ASK with a question).
    pub action: Action,
    /// What the agent saw and decided.
    pub trace: StepTrace,
}

/// The structured maps, for pictures and inspection.
pub struct AgentMaps {
    /// Obstacle and explored map with frontiers.
    pub obstacles: ObstacleMap,
    /// Value map V.
    pub value: ValueMap,
    /// Graph map G (rebuilt every few steps).
    pub graph: Option<TopologicalGraph>,
    /// Room map R.
    pub rooms: RoomMap,
    /// Route sessions.
    pub route: RouteMemory,
    /// Route mask M_route.
    pub route_mask: RouteMask,
    /// History field H_t.
    pub history: HistoryField,
}

/// What a pending candidate visit is doing.
#[derive(Debug, Clone, Copy, PartialEq)]
struct PendingVisit {
    candidate: ObjectId,
    waypoint_in_odom_m: DVec2,
    facing_yaw_rad: f64,
    started_at_step: u32,
}

/// Progress towards the current frontier goal.
#[derive(Debug, Clone, Copy, PartialEq)]
struct GoalProgress {
    goal_in_odom_m: DVec2,
    best_distance_m: f64,
    best_at_step: u32,
}

struct Episode {
    maps: AgentMaps,
    candidates: CandidateTracker,
    dialogue: DialogueState,
    motion: Motion,
    exploration: Exploration,
    spin_left: u32,
    last_frame_id: Option<u64>,
    last_action: Option<(Action, Pose2)>,
    steps_since_refresh: u32,
    room_votes: BTreeMap<RoomId, (Vec<f64>, u32)>,
    room_relevance: Option<Vec<(String, f64)>>,
    pending_visit: Option<PendingVisit>,
    goal_progress: Option<GoalProgress>,
    approach_target: Option<ObjectId>,
    approach_failures: u32,
    route_started_step: u32,
    trajectory_in_odom_m: Vec<DVec2>,
    start_question_tried: bool,
    stopped: bool,
}

/// The SAIN agent (and, by policy, the FBE and VLFM baselines).
///
/// Call [`SainAgent::reset`] with the instruction, then [`SainAgent::step`] with every
/// observation. After an ASK the next observation carries the answer.
pub struct SainAgent {
    config: AgentConfig,
    models: ModelSet,
    episode: Option<Episode>,
}

impl SainAgent {
    /// An agent with `config` using `models`; errors if a setting is out of range.
    pub fn new(config: AgentConfig, models: ModelSet) -> Result<Self, AgentError> {
        config.validate()?;
        Ok(Self {
            config,
            models,
            episode: None,
        })
    }

    /// The settings.
    pub fn config(&self) -> &AgentConfig {
        &self.config
    }

    /// Starts an episode: `instruction` names the target category ("Search for the chair.").
    pub fn reset(&mut self, instruction: &str) -> Result<(), AgentError> {
        check_length(
            instruction,
            MAX_INSTRUCTION_CHARS,
            "MAX_INSTRUCTION_CHARS",
            || "the instruction".to_string(),
        )?;
        let c = &self.config;
        let obstacles = ObstacleMap::new(c.maps.obstacle).map_err(|source| AgentError::Map {
            step_index: 0,
            source,
        })?;
        let geometry = *obstacles.geometry();
        let objects = ObjectMap::new(c.maps.object).map_err(|source| AgentError::Map {
            step_index: 0,
            source,
        })?;
        let category = self
            .models
            .language
            .answer_to_facts(&AnswerToFactsRequest {
                answer: instruction.to_string(),
                question: None,
                category: None,
            })
            .ok()
            .and_then(|f| f.category)
            .or_else(|| last_noun(instruction));
        self.episode = Some(Episode {
            maps: AgentMaps {
                value: ValueMap::new(geometry),
                graph: None,
                rooms: RoomMap::new(c.maps.room),
                route: RouteMemory::new(),
                route_mask: RouteMask::new(geometry),
                history: HistoryField::new(geometry),
                obstacles,
            },
            candidates: CandidateTracker::new(objects),
            dialogue: DialogueState::new(category),
            motion: Motion::new(c.control)?,
            exploration: Exploration::default(),
            spin_left: c.exploration.spin_turns,
            last_frame_id: None,
            last_action: None,
            steps_since_refresh: 0,
            room_votes: BTreeMap::new(),
            room_relevance: None,
            pending_visit: None,
            goal_progress: None,
            approach_target: None,
            approach_failures: 0,
            route_started_step: 0,
            trajectory_in_odom_m: Vec::new(),
            start_question_tried: false,
            stopped: false,
        });
        Ok(())
    }

    /// The maps of the running episode.
    pub fn maps(&self) -> Option<&AgentMaps> {
        self.episode.as_ref().map(|e| &e.maps)
    }

    /// The object map of the running episode.
    pub fn objects(&self) -> Option<&ObjectMap> {
        self.episode.as_ref().map(|e| &e.candidates.objects)
    }

    /// Questions asked in the running episode, with where and their answers.
    pub fn questions(&self) -> &[QuestionMarker] {
        self.episode
            .as_ref()
            .map_or(&[], |e| e.dialogue.markers.as_slice())
    }

    /// The target facts F_tar.
    pub fn facts(&self) -> Option<&sain_models::TargetFacts> {
        self.episode.as_ref().map(|e| &e.dialogue.facts)
    }

    /// Base positions after each processed observation, odometry frame.
    pub fn trajectory_in_odom_m(&self) -> &[DVec2] {
        self.episode
            .as_ref()
            .map_or(&[], |e| e.trajectory_in_odom_m.as_slice())
    }

    /// Questions asked so far, by kind.
    pub fn ledger(&self) -> super::budget::QuestionLedger {
        self.episode
            .as_ref()
            .map(|e| e.dialogue.ledger)
            .unwrap_or_default()
    }

    /// One step: integrates the observation (and an answer), then returns an action.
    pub fn step(&mut self, obs: &Observation) -> Result<AgentStep, AgentError> {
        if let Some(answer) = &obs.answer {
            check_length(answer, MAX_ANSWER_CHARS, "MAX_ANSWER_CHARS", || {
                format!("the answer at step {}", obs.step_index)
            })?;
        }
        let config = &self.config;
        let models = &self.models;
        let ep = self.episode.as_mut().ok_or(AgentError::NotReset)?;
        let pose = obs.odom_pose;
        let mut trace = StepTrace {
            step_index: obs.step_index,
            phase: Phase::Explore,
            action: Action::Stop,
            position_in_odom_m: pose.position_m,
            proposals: Vec::new(),
            verifications: Vec::new(),
            question: None,
            answer_effect: None,
            goal: None,
            frontier_count: 0,
            model_errors: Vec::new(),
        };
        if ep.stopped {
            trace.phase = Phase::Stop;
            return Ok(AgentStep {
                action: Action::Stop,
                trace,
            });
        }
        // 1. The result of the last movement.
        if let Some((action, before)) = ep.last_action.take() {
            if action.is_counted_step() {
                ep.motion
                    .observe(&ep.maps.obstacles, &action, &before, &pose);
            }
        }
        // 2. An answer to the last question.
        if let Some(q) = ep.dialogue.awaiting.take() {
            if let Some(answer) = &obs.answer {
                ep.dialogue.note_answer(answer);
                trace.answer_effect =
                    compile_answer(ep, config, models, &q, answer, obs, &mut trace.model_errors);
            }
        }
        // At the episode start the information question comes before any verification.
        let first_info = !ep.start_question_tried
            && config.policy == Policy::Sain
            && ep
                .dialogue
                .ledger
                .can_ask(QuestionKind::Information, &config.dialogue.budget);
        ep.start_question_tried = true;
        // 3. A new frame: maps and candidates.
        let mut seen: Vec<ObjectId> = Vec::new();
        if ep.last_frame_id != Some(obs.frame_id) && !first_info {
            ep.last_frame_id = Some(obs.frame_id);
            ep.trajectory_in_odom_m.push(pose.position_m);
            let report = integrate_frame(ep, config, models, obs)?;
            trace.proposals = report.proposals;
            trace.verifications = report.verifications;
            trace.model_errors.extend(report.errors);
            seen = report.seen;
            if ep.maps.route.update(pose.position_m).is_some() {
                ep.maps.route_mask.clear();
            }
            // A session whose end is never reached expires.
            let expiry = ep.maps.route.active().map(|s| {
                let steps = 2.0 * s.corridor.length_m() / config.control.controller.step_m;
                ep.route_started_step
                    .saturating_add(steps.min(1e6) as u32)
                    .saturating_add(config.dialogue.route_session_slack_steps)
            });
            if expiry.is_some_and(|last| obs.step_index > last) && ep.maps.route.expire() {
                ep.maps.route_mask.clear();
            }
        }
        trace.frontier_count = ep.maps.obstacles.frontiers().len();
        // 4. A question?
        let plan = if first_info {
            Some(QuestionPlan {
                kind: QuestionKind::Information,
                candidate: None,
                node_in_odom_m: None,
            })
        } else {
            choose_question(ep, config, &pose, obs.step_index, &seen)
        };
        if let Some(q) = plan {
            match ep.dialogue.phrase(models.language.as_ref(), q.kind) {
                Ok(text) => {
                    ep.dialogue.ledger.record(q.kind);
                    if q.kind == QuestionKind::Route {
                        ep.dialogue.last_route_step = Some(obs.step_index);
                        if let Some(node) = q.node_in_odom_m {
                            ep.dialogue.queried_nodes_in_odom_m.push(node);
                        }
                    }
                    if let Some(id) = q.candidate {
                        ep.candidates.notes.entry(id).or_default().asked = true;
                    }
                    ep.dialogue.markers.push(QuestionMarker {
                        kind: q.kind,
                        step_index: obs.step_index,
                        position_in_odom_m: pose.position_m,
                        question: text.clone(),
                        answer: None,
                    });
                    ep.dialogue.awaiting = Some(AwaitingAnswer {
                        kind: q.kind,
                        text: text.clone(),
                        candidate: q.candidate,
                    });
                    trace.question = Some(QuestionTrace {
                        kind: q.kind,
                        text: text.clone(),
                        candidate: q.candidate,
                    });
                    trace.phase = Phase::Ask;
                    let action = Action::Ask { question: text };
                    trace.action = action.clone();
                    return Ok(AgentStep { action, trace });
                }
                Err(e) => trace.model_errors.push(format!("phrase_question: {e}")),
            }
        }
        // 5. Move.
        let (phase, action, goal) = choose_action(ep, config, &pose, obs.step_index);
        trace.phase = phase;
        trace.goal = goal;
        trace.action = action.clone();
        if action == Action::Stop {
            ep.stopped = true;
        }
        ep.last_action = Some((action.clone(), pose));
        Ok(AgentStep { action, trace })
    }
}

/// The last alphabetic word of an instruction, as a fallback category ("... the chair.").
fn last_noun(instruction: &str) -> Option<String> {
    instruction
        .split(|c: char| !c.is_alphanumeric())
        .rfind(|w| !w.is_empty())
        .map(str::to_lowercase)
}

/// Integrates a new frame into every map and runs candidate perception.
fn integrate_frame(
    ep: &mut Episode,
    config: &AgentConfig,
    models: &ModelSet,
    obs: &Observation,
) -> Result<PerceptionReport, AgentError> {
    let map_error = |source| AgentError::Map {
        step_index: obs.step_index,
        source,
    };
    ep.maps
        .obstacles
        .integrate(&DepthFrame {
            depth_m: &obs.depth_m,
            intrinsics: &obs.intrinsics,
            odom_from_camera: &obs.odom_from_camera,
            frame_id: obs.frame_id,
        })
        .map_err(map_error)?;
    let image = FrameRef::new(&obs.rgb, obs.frame_id);
    let mut errors = Vec::new();
    if config.policy != Policy::Fbe {
        let category = ep.dialogue.facts.category.as_deref().unwrap_or("object");
        let text = config.perception.value_prompt.replace("{c}", category);
        match models
            .perception
            .image_text_score(image, &ImageTextScoreRequest { text })
        {
            Ok(s) => {
                if let Some(view) = ep.maps.obstacles.last_view() {
                    ep.maps
                        .value
                        .integrate(view, s.score.clamp(0.0, 1.0))
                        .map_err(map_error)?;
                }
            }
            Err(e) => errors.push(format!("image_text_score: {e}")),
        }
    }
    let frame = PerceptionFrame {
        rgb: &obs.rgb,
        depth_m: &obs.depth_m,
        intrinsics: &obs.intrinsics,
        odom_from_camera: &obs.odom_from_camera,
        frame_id: obs.frame_id,
        base_in_odom_m: obs.odom_pose.position_m,
    };
    let mut report = ep.candidates.process(
        &frame,
        models,
        config.policy,
        &ep.dialogue.facts,
        &config.perception,
    );
    report.errors.extend(errors);
    ep.steps_since_refresh += 1;
    if config.policy == Policy::Sain && ep.steps_since_refresh >= config.maps.refresh_every_steps {
        refresh_structure(ep, config, models, obs, &mut report.errors).map_err(map_error)?;
    }
    Ok(report)
}

/// Rebuilds the graph and room maps, labels the room the agent is in and re-selects R*.
fn refresh_structure(
    ep: &mut Episode,
    config: &AgentConfig,
    models: &ModelSet,
    obs: &Observation,
    errors: &mut Vec<String>,
) -> Result<(), MapError> {
    ep.steps_since_refresh = 0;
    let Some(free) = ep.maps.obstacles.navigable_window(2) else {
        return Ok(());
    };
    ep.maps.graph = Some(TopologicalGraph::build(&free, &config.maps.graph));
    ep.maps.rooms.refresh(
        &free,
        ep.maps.obstacles.frontiers(),
        ep.maps.obstacles.coverage(),
        ep.maps.obstacles.geometry(),
    )?;
    // Label the current room from this view (averaged over a few visits).
    let here = obs.odom_pose.position_m;
    if let Some(room) = ep.maps.rooms.room_at(here) {
        let votes = ep
            .room_votes
            .entry(room)
            .or_insert_with(|| (vec![0.0; config.perception.room_names.len()], 0));
        if votes.1 < 3 {
            match models.vlm.label_room(
                FrameRef::new(&obs.rgb, obs.frame_id),
                &RoomLabelRequest {
                    room_names: config.perception.room_names.clone(),
                },
            ) {
                Ok(l) => {
                    for (i, name) in config.perception.room_names.iter().enumerate() {
                        if let Some(v) = votes.0.get_mut(i) {
                            *v += l.probability_of(name) as f64;
                        }
                    }
                    votes.1 += 1;
                    let n = votes.1 as f64;
                    let probabilities: Vec<(String, f64)> = config
                        .perception
                        .room_names
                        .iter()
                        .cloned()
                        .zip(votes.0.iter().map(|v| v / n))
                        .collect();
                    if let Ok(label) = RoomLabel::new(probabilities) {
                        ep.maps.rooms.set_label(room, label)?;
                    }
                }
                Err(e) => errors.push(format!("label_room: {e}")),
            }
        }
    }
    // Room relevance from the target facts (recomputed when the facts change).
    if ep.room_relevance.is_none() {
        if let Some(category) = ep.dialogue.facts.category.clone() {
            match models.language.room_relevance(&RoomRelevanceRequest {
                category,
                facts: ep.dialogue.facts.clone(),
                room_names: config.perception.room_names.clone(),
            }) {
                Ok(r) => {
                    ep.room_relevance = Some(
                        r.scores
                            .into_iter()
                            .map(|s| (s.room, s.score as f64))
                            .collect(),
                    )
                }
                Err(e) => errors.push(format!("room_relevance: {e}")),
            }
        }
    }
    if let Some(relevance) = &ep.room_relevance {
        ep.maps.rooms.select_target_room(|label| {
            relevance
                .iter()
                .map(|(room, score)| label.probability(room) * score)
                .sum()
        });
    }
    Ok(())
}

/// A question the policy wants to ask.
struct QuestionPlan {
    kind: QuestionKind,
    candidate: Option<ObjectId>,
    node_in_odom_m: Option<DVec2>,
}

/// The dialogue policy: information at the start (or when the facts are insufficient),
/// disambiguation for a close, stable, visible pending candidate, route at an unqueried branch
/// node while nothing is confirmed.
fn choose_question(
    ep: &Episode,
    config: &AgentConfig,
    pose: &Pose2,
    step_index: u32,
    seen: &[ObjectId],
) -> Option<QuestionPlan> {
    if config.policy != Policy::Sain || ep.dialogue.awaiting.is_some() {
        return None;
    }
    let d = &config.dialogue;
    let ledger = &ep.dialogue.ledger;
    let can = |kind| ledger.can_ask(kind, &d.budget);
    let here = pose.position_m;
    let confirmed = !ep
        .candidates
        .with_label(CandidateLabel::Confirmed, here)
        .is_empty();
    // Information.
    if can(QuestionKind::Information) && !confirmed {
        let first = ledger.information == 0;
        let insufficient = ep.dialogue.facts.known_attributes().len() < d.min_known_attributes;
        if first || insufficient {
            return Some(QuestionPlan {
                kind: QuestionKind::Information,
                candidate: None,
                node_in_odom_m: None,
            });
        }
    }
    // Disambiguation.
    if can(QuestionKind::Disambiguation) && !confirmed {
        let close = ep
            .candidates
            .with_label(CandidateLabel::Pending, here)
            .into_iter()
            .find(|(id, dist)| {
                let notes = ep.candidates.notes.get(id);
                *dist <= d.disambiguation_range_m
                    && seen.contains(id)
                    && notes
                        .is_some_and(|n| !n.asked && n.frames_seen >= d.disambiguation_min_frames)
            });
        if let Some((id, _)) = close {
            return Some(QuestionPlan {
                kind: QuestionKind::Disambiguation,
                candidate: Some(id),
                node_in_odom_m: None,
            });
        }
    }
    // Route.
    if can(QuestionKind::Route) && !confirmed && ep.spin_left == 0 {
        let gap_ok = ep
            .dialogue
            .last_route_step
            .is_none_or(|s| step_index.saturating_sub(s) >= d.route_min_gap_steps);
        let session_ok = !d.route_waits_for_session_end || ep.maps.route.active().is_none();
        let heading_to_pending = ep.pending_visit.is_some();
        if gap_ok && session_ok && !heading_to_pending {
            let graph = ep.maps.graph.as_ref()?;
            let node = graph.nearest_node_where(here, |n| n.kind == NodeKind::Branch)?;
            let p = graph.node(node)?.position_in_odom_m;
            let unqueried = ep
                .dialogue
                .queried_nodes_in_odom_m
                .iter()
                .all(|q| q.distance(p) > d.queried_node_radius_m);
            if p.distance(here) <= d.branch_radius_m && unqueried {
                return Some(QuestionPlan {
                    kind: QuestionKind::Route,
                    candidate: None,
                    node_in_odom_m: Some(p),
                });
            }
        }
    }
    None
}

/// Turns an answer into state: facts, a route session, or a candidate label.
fn compile_answer(
    ep: &mut Episode,
    config: &AgentConfig,
    models: &ModelSet,
    question: &AwaitingAnswer,
    answer: &str,
    obs: &Observation,
    errors: &mut Vec<String>,
) -> Option<AnswerEffect> {
    let pose = &obs.odom_pose;
    let step_index = obs.step_index;
    match question.kind {
        QuestionKind::Information => {
            if let Err(e) =
                ep.dialogue
                    .compile_information(models.language.as_ref(), &question.text, answer)
            {
                errors.push(format!("answer_to_facts: {e}"));
                return None;
            }
            ep.room_relevance = None;
            Some(AnswerEffect::Facts {
                facts: ep.dialogue.facts.to_line(),
            })
        }
        QuestionKind::Disambiguation => {
            let id = question.candidate?;
            let label = label_of_yes_no(answer)?;
            ep.candidates.set_label(id, label);
            if label == CandidateLabel::Rejected {
                ep.pending_visit = None;
                ep.motion.clear_goal();
            }
            Some(AnswerEffect::Label {
                candidate: id,
                label,
            })
        }
        QuestionKind::Route => {
            let Some(free) = ep.maps.obstacles.navigable_window(2) else {
                return Some(AnswerEffect::RouteUngrounded {
                    reason: "nothing explored yet".into(),
                });
            };
            let graph = TopologicalGraph::build(&free, &config.maps.graph);
            let rooms = &ep.maps.rooms;
            let room_name = |p: DVec2| -> Option<String> {
                let r = rooms.room(rooms.room_at(p)?)?;
                r.label.as_ref()?.best().map(|(n, _)| n.to_string())
            };
            let obstacles = &ep.maps.obstacles;
            let novelty = |p: DVec2| -> f64 { unexplored_fraction(obstacles, p, 1.5) };
            let current_room = room_name(pose.position_m);
            let context = RouteContext {
                rooms: Some(&room_name),
                progress: Some(&novelty),
                current_room: current_room.as_deref(),
                target_category: ep.dialogue.facts.category.as_deref(),
                hints: None,
            };
            let result = ground_route_answer(
                &graph,
                pose,
                answer,
                models.language.as_ref(),
                &context,
                &config.route,
            );
            ep.maps.graph = Some(graph);
            // The answer's first heading decides when no graph path agrees with it.
            let stated = if config.dialogue.heading_fallback {
                stated_heading(&Lexicon::new(), answer)
            } else {
                None
            };
            let along_heading = |s: &StatedHeading| {
                let length_m = s
                    .first_leg_m
                    .unwrap_or(config.route.default_target_length_m)
                    .clamp(1.5, config.route.max_path_length_m.max(1.5));
                let length_m = free_length_m(&ep.maps.obstacles, pose, s.turn_rad, length_m);
                heading_path(pose, s.turn_rad, length_m)
            };
            let (path, reason) = match (result, stated) {
                (Ok(g), stated) => {
                    let path_turn = g
                        .selected_description()
                        .and_then(|d| d.cues.as_ref())
                        .map(|c| c.initial_turn_rad);
                    match (stated, path_turn) {
                        (Some(s), Some(t)) if !agrees_with(&s, t) => (
                            along_heading(&s),
                            format!(
                                "no graph path starts the stated way ({}, {:.0} deg; the matcher's pick turns {:.0} deg): a corridor along the stated heading",
                                s.heading.name(),
                                s.turn_rad.to_degrees(),
                                t.to_degrees()
                            ),
                        ),
                        _ => (g.selected, g.reason),
                    }
                }
                (Err(e), Some(s)) => (
                    along_heading(&s),
                    format!("{e}: a corridor along the stated heading"),
                ),
                (Err(e), None) => {
                    return Some(AnswerEffect::RouteUngrounded {
                        reason: e.to_string(),
                    })
                }
            };
            let path_id = (path.id != HEADING_PATH_ID).then_some(path.id.0);
            let id = ep.maps.route.start(path, &config.route);
            ep.route_started_step = step_index;
            let session = ep.maps.route.sessions().get(id.0 as usize)?;
            let corridor = session.corridor.centreline_in_odom_m.clone();
            let history = session.history_corridor.centreline_in_odom_m.clone();
            ep.maps.route_mask.set_corridor(&corridor, &config.scoring);
            ep.maps.history.add_corridor(&history, &config.scoring);
            ep.exploration.goal = None;
            ep.motion.clear_goal();
            Some(AnswerEffect::Route {
                path_id,
                reason,
                corridor_length_m: session.corridor.length_m(),
            })
        }
    }
}

/// How far a straight line from the agent along `turn_rad` runs before its first obstacle
/// cell, up to `length_m` (at least 1 m), metres.
fn free_length_m(map: &ObstacleMap, pose: &Pose2, turn_rad: f64, length_m: f64) -> f64 {
    let dir = DVec2::from_angle(pose.yaw_rad + turn_rad);
    let g = map.geometry();
    let step = g.resolution_m.max(0.01);
    let mut d = step;
    while d <= length_m {
        if let Some(c) = g.cell_from_odom(pose.position_m + dir * d) {
            if map.is_obstacle(c) {
                return (d - step).max(1.0);
            }
        }
        d += step;
    }
    length_m
}

/// Share of unexplored cells in a square of half-side `radius_m` around a point (sampled
/// every 0.25 m).
fn unexplored_fraction(map: &ObstacleMap, centre_in_odom_m: DVec2, radius_m: f64) -> f64 {
    let g = map.geometry();
    let n = (radius_m / 0.25).round().max(1.0) as i32;
    let (mut total, mut unknown) = (0u32, 0u32);
    for dy in -n..=n {
        for dx in -n..=n {
            let p = centre_in_odom_m + 0.25 * DVec2::new(dx as f64, dy as f64);
            total += 1;
            match g.cell_from_odom(p) {
                Some(c) if map.is_explored(c) => {}
                _ => unknown += 1,
            }
        }
    }
    if total == 0 {
        0.0
    } else {
        unknown as f64 / total as f64
    }
}

fn candidate_goal(point: DVec2, candidate: ObjectId) -> GoalTrace {
    GoalTrace {
        point_in_odom_m: point,
        score: None,
        factors: None,
        candidate: Some(candidate),
    }
}

/// Target-oriented execution and exploration: recovery, the initial spin, approach of a
/// confirmed candidate, the verification waypoint of a pending one, else the frontier goal.
fn choose_action(
    ep: &mut Episode,
    config: &AgentConfig,
    pose: &Pose2,
    step_index: u32,
) -> (Phase, Action, Option<GoalTrace>) {
    if let Some(a) = ep.motion.recovery_action() {
        return (Phase::Recover, a, None);
    }
    if ep.spin_left > 0 {
        ep.spin_left -= 1;
        return (Phase::Spin, Action::TurnLeft, None);
    }
    let here = pose.position_m;
    // Confirmed: point-goal navigation and the stop rule, committed to one candidate.
    if ep
        .approach_target
        .is_some_and(|id| ep.candidates.label(id) != Some(CandidateLabel::Confirmed))
    {
        ep.approach_target = None;
    }
    if ep.approach_target.is_none() {
        ep.approach_target = ep
            .candidates
            .with_label(CandidateLabel::Confirmed, here)
            .first()
            .map(|(id, _)| *id);
        ep.approach_failures = 0;
    }
    if let Some(id) = ep.approach_target {
        if let Some(step) = approach(ep, id, pose, step_index) {
            return (Phase::Approach, step.0, step.1);
        }
    }
    // Pending: the nearest verification waypoint.
    if config.policy == Policy::Sain {
        if let Some(out) = visit_pending(ep, config, pose, step_index) {
            return out;
        }
    }
    // Frontiers: try goals until one can be walked towards.
    let attempts = ep.maps.obstacles.frontiers().len() + 1;
    for _ in 0..attempts {
        let ranking = frontier_ranking(ep, config);
        let goal = ep.exploration.choose(
            config.policy,
            ep.maps.obstacles.frontiers(),
            ranking.as_ref(),
            here,
            step_index,
            &config.exploration,
        );
        let Some(goal) = goal else { break };
        // Give up on a goal the agent has not got closer to for a while.
        let distance = here.distance(goal.point_in_odom_m);
        let progress = match ep.goal_progress {
            Some(p) if p.goal_in_odom_m.distance(goal.point_in_odom_m) < 0.5 => {
                if distance < p.best_distance_m - 0.25 {
                    GoalProgress {
                        goal_in_odom_m: goal.point_in_odom_m,
                        best_distance_m: distance,
                        best_at_step: step_index,
                    }
                } else {
                    p
                }
            }
            _ => GoalProgress {
                goal_in_odom_m: goal.point_in_odom_m,
                best_distance_m: distance,
                best_at_step: step_index,
            },
        };
        ep.goal_progress = Some(progress);
        if step_index.saturating_sub(progress.best_at_step) > config.exploration.no_progress_steps {
            ep.exploration.blacklist_goal();
            ep.goal_progress = None;
            continue;
        }
        let trace = Some(GoalTrace {
            point_in_odom_m: goal.point_in_odom_m,
            score: Some(goal.score),
            factors: goal.factors,
            candidate: None,
        });
        match ep.motion.step_towards(
            &ep.maps.obstacles,
            pose,
            goal.point_in_odom_m,
            config.exploration.frontier_reached_m * 0.5,
            step_index,
        ) {
            MoveStep::Act(a) => return (Phase::Explore, a, trace),
            MoveStep::Arrived | MoveStep::Unreachable => {
                ep.exploration.blacklist_goal();
                ep.goal_progress = None;
                ep.motion.clear_goal();
            }
        }
    }
    // Nothing left to explore: the most similar unresolved candidate, else stop.
    let fallback = ep
        .candidates
        .objects
        .candidates()
        .iter()
        .filter(|c| c.label == CandidateLabel::Pending)
        .max_by(|a, b| {
            let s = |id| {
                ep.candidates
                    .notes
                    .get(&id)
                    .and_then(|n| n.similarity)
                    .unwrap_or(0.0)
            };
            s(a.id).total_cmp(&s(b.id)).then(b.id.cmp(&a.id))
        })
        .map(|c| c.id);
    if let Some(id) = fallback {
        ep.candidates.set_label(id, CandidateLabel::Confirmed);
        ep.approach_target = Some(id);
        ep.approach_failures = 0;
        if let Some(step) = approach(ep, id, pose, step_index) {
            return (Phase::Fallback, step.0, step.1);
        }
    }
    (Phase::Stop, Action::Stop, None)
}

/// Planning failures tolerated during an approach before the agent stops where it is.
const MAX_APPROACH_FAILURES: u32 = 4;

/// One step of the approach to a confirmed candidate; `None` if it has no points.
///
/// Stops within reach (see [`confirmed_step`]) or when no reachable cell is closer; a failed
/// plan turns the agent in place (a new view, a new plan) up to [`MAX_APPROACH_FAILURES`]
/// times before it stops.
fn approach(
    ep: &mut Episode,
    id: ObjectId,
    pose: &Pose2,
    step_index: u32,
) -> Option<(Action, Option<GoalTrace>)> {
    let candidate = ep.candidates.objects.get(id)?;
    let points = candidate.points_in_odom_m.clone();
    let centroid = DVec2::new(
        candidate.centroid_in_odom_m.x,
        candidate.centroid_in_odom_m.y,
    );
    let goal = Some(candidate_goal(centroid, id));
    let approach_config = ep.motion.config().approach;
    let failed = |ep: &mut Episode| {
        ep.approach_failures += 1;
        if ep.approach_failures > MAX_APPROACH_FAILURES {
            Action::Stop
        } else {
            Action::TurnLeft
        }
    };
    let Ok(nav) = ep
        .motion
        .nav_grid(&ep.maps.obstacles, &[pose.position_m, centroid])
    else {
        return Some((failed(ep), goal));
    };
    match confirmed_step(
        ep.motion.planner_mut(),
        &nav,
        pose,
        &points,
        &approach_config,
    ) {
        Ok(ConfirmedStep::Stop(_)) => Some((Action::Stop, goal)),
        Ok(ConfirmedStep::Face(a)) => Some((a, goal)),
        Ok(ConfirmedStep::Navigate(path)) => match ep.motion.follow(&path, pose, step_index) {
            MoveStep::Act(a) => Some((a, goal)),
            // The path's end is reached but the stop rule is not met: look towards it, the
            // next step applies the rule again.
            MoveStep::Arrived => {
                let bearing = (centroid - pose.position_m).to_angle();
                let tolerance = approach_config.facing_tolerance_deg.to_radians();
                match turn_towards_yaw(pose.yaw_rad, bearing, tolerance) {
                    Some(a) => Some((a, goal)),
                    None => Some((failed(ep), goal)),
                }
            }
            MoveStep::Unreachable => Some((failed(ep), goal)),
        },
        Err(_) => Some((failed(ep), goal)),
    }
}

/// Failed attempts to reach a pending candidate's waypoint before the agent gives up on it.
const MAX_VISIT_FAILURES: u32 = 2;

/// Heads to the verification waypoint of the nearest unresolved pending candidate; on
/// arrival faces it, then gives up on it if that view did not resolve it. A waypoint that
/// cannot be planned to, or reached within the step limit, counts as a failed visit.
fn visit_pending(
    ep: &mut Episode,
    config: &AgentConfig,
    pose: &Pose2,
    step_index: u32,
) -> Option<(Phase, Action, Option<GoalTrace>)> {
    let here = pose.position_m;
    // Drop a visit whose candidate is no longer pending.
    if let Some(v) = ep.pending_visit {
        if ep.candidates.label(v.candidate) != Some(CandidateLabel::Pending) {
            ep.pending_visit = None;
        }
    }
    let give_up = |ep: &mut Episode, id: ObjectId, failed: bool| {
        let notes = ep.candidates.notes.entry(id).or_default();
        if failed {
            notes.failed_visits += 1;
            notes.exhausted = notes.failed_visits >= MAX_VISIT_FAILURES;
        } else {
            notes.exhausted = true;
        }
        ep.pending_visit = None;
        ep.motion.clear_goal();
    };
    if ep.pending_visit.is_none() {
        let next = ep
            .candidates
            .with_label(CandidateLabel::Pending, here)
            .into_iter()
            .find(|(id, _)| ep.candidates.notes.get(id).is_none_or(|n| !n.exhausted))?;
        let id = next.0;
        let candidate = ep.candidates.objects.get(id)?;
        let points = candidate.points_in_odom_m.clone();
        let c2 = DVec2::new(
            candidate.centroid_in_odom_m.x,
            candidate.centroid_in_odom_m.y,
        );
        let approach_config = ep.motion.config().approach;
        let nav = ep.motion.nav_grid(&ep.maps.obstacles, &[here, c2]).ok();
        let waypoint = nav.and_then(|nav| {
            pending_waypoint(
                ep.motion.planner_mut(),
                &nav,
                here,
                &points,
                &approach_config,
            )
            .ok()
        });
        match waypoint {
            Some(w) => {
                ep.pending_visit = Some(PendingVisit {
                    candidate: id,
                    waypoint_in_odom_m: w.position_in_odom_m,
                    facing_yaw_rad: w.facing_yaw_rad,
                    started_at_step: step_index,
                });
            }
            None => {
                give_up(ep, id, true);
                return None;
            }
        }
    }
    let v = ep.pending_visit?;
    if step_index.saturating_sub(v.started_at_step) > config.exploration.max_steps_per_visit {
        give_up(ep, v.candidate, true);
        return None;
    }
    let goal = Some(candidate_goal(v.waypoint_in_odom_m, v.candidate));
    match ep.motion.step_towards(
        &ep.maps.obstacles,
        pose,
        v.waypoint_in_odom_m,
        0.2,
        step_index,
    ) {
        MoveStep::Act(a) => Some((Phase::VerifyPending, a, goal)),
        MoveStep::Unreachable => {
            give_up(ep, v.candidate, true);
            None
        }
        MoveStep::Arrived => {
            let tolerance = config.control.approach.facing_tolerance_deg.to_radians();
            if let Some(a) = turn_towards_yaw(pose.yaw_rad, v.facing_yaw_rad, tolerance) {
                return Some((Phase::VerifyPending, a, goal));
            }
            // Seen from the waypoint: if that did not resolve it, give up on it.
            give_up(ep, v.candidate, false);
            None
        }
    }
}

/// Frontier scores for VLFM (value only) and SAIN (value with route, history and room priors).
fn frontier_ranking(ep: &Episode, config: &AgentConfig) -> Option<FrontierRanking> {
    let frontiers = ep.maps.obstacles.frontiers();
    match config.policy {
        Policy::Fbe => None,
        Policy::Vlfm => Some(score_frontiers(
            frontiers,
            &ep.maps.value,
            &FrontierPriors::default(),
            &config.scoring,
        )),
        Policy::Sain => {
            let geometry = *ep.maps.obstacles.geometry();
            let room = RoomMask::of_target_room(geometry, &ep.maps.rooms, config.scoring.beta_room);
            let priors = FrontierPriors {
                route: ep
                    .maps
                    .route_mask
                    .has_corridor()
                    .then_some(&ep.maps.route_mask),
                history: (!ep.maps.history.is_empty()).then_some(&ep.maps.history),
                room: room.as_ref(),
            };
            Some(score_frontiers(
                frontiers,
                &ep.maps.value,
                &priors,
                &config.scoring,
            ))
        }
    }
}
