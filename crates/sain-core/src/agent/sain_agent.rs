//! The agent loop: reset with the instruction, then one action (or question) per observation.

use glam::DVec2;
use sain_models::ops::AnswerToFactsRequest;
use sain_models::{ModelSet, Operation};
use sain_types::{Action, Observation, QuestionKind};

use super::answers::{compile_answer, HeardAnswer};
use super::config::{AgentConfig, ConfigError, Policy};
use super::dialogue::{AwaitingAnswer, QuestionMarker};
use super::episode::Episode;
use super::execution::{choose_action, Executor};
use super::frame_update::integrate_frame;
use super::question_policy::{choose_question, QuestionPlan};
use super::trace::{ModelFailure, Phase, QuestionTrace, StepTrace};
use crate::control::ControlError;
use crate::maps::{
    GraphConfig, MapError, MapPipeline, ObjectId, ObjectMap, ObstacleMap, RoomMap,
    TopologicalGraph, ValueMap,
};
use crate::route::RouteMemory;
use crate::scoring::{HistoryField, RouteMask};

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

impl AgentMaps {
    /// The map pipeline over these maps (the code path `sain maps` times).
    pub fn pipeline<'a>(&'a mut self, graph_config: &'a GraphConfig) -> MapPipeline<'a> {
        MapPipeline {
            obstacles: &mut self.obstacles,
            value: &mut self.value,
            graph: &mut self.graph,
            rooms: &mut self.rooms,
            graph_config,
        }
    }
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
        self.episode = Some(Episode::new(&self.config, category)?);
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

    /// The frontier scores (`s` and its four factors) of the agent's last frontier ranking.
    pub fn frontier_scores(&self) -> &[crate::scoring::FrontierScore] {
        self.episode
            .as_ref()
            .map_or(&[], |e| e.execution.last_frontier_scores.as_slice())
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

    /// Times the heading fallback fired in the running episode (see
    /// [`crate::route::HeadingFallback`]).
    pub fn heading_fallbacks(&self) -> u32 {
        self.episode.as_ref().map_or(0, |e| e.heading_fallbacks)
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
            heading_fallbacks: 0,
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
                ep.execution
                    .motion
                    .observe(&ep.maps.obstacles, &action, &before, &pose);
            }
        }
        // 2. An answer to the last question.
        if let Some(q) = ep.dialogue.awaiting.take() {
            if let Some(answer) = &obs.answer {
                let fallbacks_before = ep.heading_fallbacks;
                ep.dialogue.note_answer(answer);
                let heard = HeardAnswer {
                    question: &q,
                    text: answer,
                    pose,
                    step_index: obs.step_index,
                };
                trace.answer_effect = compile_answer(
                    &mut ep.answer_compiler(),
                    config,
                    models,
                    &heard,
                    &mut trace.model_errors,
                );
                trace.heading_fallbacks = ep.heading_fallbacks - fallbacks_before;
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
            let report = integrate_frame(&mut ep.frame_updater(), config, models, obs)?;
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
                Err(e) => trace
                    .model_errors
                    .push(ModelFailure::new(Operation::PhraseQuestion, &e)),
            }
        }
        // 5. Move.
        let mut executor = Executor {
            state: &mut ep.execution,
            maps: &ep.maps,
            candidates: &mut ep.candidates,
        };
        let (phase, action, goal) = choose_action(&mut executor, config, &pose, obs.step_index);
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
