//! Runs one episode of an agent variant in the built-in world with a configured model set.
//!
//! This is where agent, models and world meet: each new frame's ground truth is published to
//! the built-in perception (which alone may read it), the agent gets only the observation,
//! and every model call is counted.

use std::sync::{Arc, Mutex};

use sain_core::agent::{
    apply_variant, variant_config, AgentConfig, AgentError, QuestionMarker, SainAgent, StepTrace,
};
use sain_models::{CostMeter, CostSnapshot, ModelSet};
use sain_perception_sim::{SimPerception, SimPerceptionConfig};

use crate::run::model_set::{ModelSetError, ModelSource};
use sain_sim::episode::Episode;
use sain_sim::world::{EpisodeLog, EpisodeWorld, WorldConfig, WorldError};
use sain_types::CameraConfig;

/// Why an agent episode could not run.
#[derive(Debug, thiserror::Error)]
pub enum AgentRunError {
    /// Unknown variant name.
    #[error(transparent)]
    UnknownVariant(#[from] sain_core::agent::UnknownVariant),
    /// The world refused the episode or an action.
    #[error("world: {0}")]
    World(#[from] WorldError),
    /// The agent failed.
    #[error("agent: {0}")]
    Agent(#[from] AgentError),
    /// The built-in perception settings are out of range.
    #[error("built-in perception settings: {0}")]
    Perception(String),
    /// The model set could not be built.
    #[error("models: {0}")]
    Models(#[from] ModelSetError),
    /// The agent asked questions without ever acting.
    #[error("the agent asked {0} questions in a row without acting")]
    EndlessQuestions(u32),
}

/// What to keep from a run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Built-in perception settings (its seed is mixed with the episode's house seed).
    pub perception: SimPerceptionConfig,
    /// Keep every step's trace.
    pub keep_traces: bool,
    /// Who answers the questions (the world's rules by default).
    pub oracle: crate::run::oracle::OracleSource,
}

/// The outcome of one agent episode.
pub struct AgentRun {
    /// The world's log (what the metrics are computed from).
    pub log: EpisodeLog,
    /// Model calls made.
    pub model_calls: u64,
    /// Calls, failures, retries, tokens and latency per model operation.
    pub model_cost: CostSnapshot,
    /// Times the heading fallback fired.
    pub heading_fallbacks: u32,
    /// Per-step traces (when asked for).
    pub traces: Vec<StepTrace>,
    /// The questions with where they were asked.
    pub questions: Vec<QuestionMarker>,
    /// The agent at the end, with its maps.
    pub agent: SainAgent,
}

/// Consecutive questions allowed without a counted action.
const MAX_QUESTIONS_IN_A_ROW: u32 = 50;

/// The built-in models for one episode, every call counted.
pub struct BuiltinModels {
    /// What the agent calls.
    pub models: ModelSet,
    /// The built-in perception, to publish each new frame's ground truth to.
    pub perception: Arc<SimPerception>,
    /// Counts (and times) every model call.
    pub meter: Arc<CostMeter>,
}

/// The built-in perception and language for `episode` in `world`, wrapped for cost accounting;
/// the perception's seed is mixed with the episode's house seed.
pub fn builtin_models(
    world: &EpisodeWorld,
    camera: CameraConfig,
    episode: &Episode,
    perception: &SimPerceptionConfig,
) -> Result<BuiltinModels, AgentRunError> {
    let built = ModelSource::builtin_with(perception).for_episode(world, camera, episode)?;
    let Some(sim) = built.perception else {
        return Err(AgentRunError::Perception(
            "the built-in model set has no built-in perception".into(),
        ));
    };
    Ok(BuiltinModels {
        models: built.models,
        perception: sim,
        meter: built.meter,
    })
}

/// Runs `episode` with the preset called `variant` over the default agent settings and the
/// built-in models.
pub fn run_variant(
    episode: &Episode,
    variant: &str,
    world: &WorldConfig,
    options: &RunOptions,
) -> Result<AgentRun, AgentRunError> {
    run_variant_watched(episode, variant, world, options, &mut |_| {})
}

/// [`run_variant`], calling `watch` after every step (for videos and timelines).
pub fn run_variant_watched(
    episode: &Episode,
    variant: &str,
    world: &WorldConfig,
    options: &RunOptions,
    watch: &mut dyn FnMut(&StepView),
) -> Result<AgentRun, AgentRunError> {
    let source = ModelSource::builtin_with(&options.perception);
    run_agent_watched(
        episode,
        variant_config(variant)?,
        world,
        &source,
        options,
        watch,
    )
}

/// Runs `episode` with an agent built from `config` and the built-in models.
pub fn run_agent(
    episode: &Episode,
    config: AgentConfig,
    world_config: &WorldConfig,
    options: &RunOptions,
) -> Result<AgentRun, AgentRunError> {
    let source = ModelSource::builtin_with(&options.perception);
    run_agent_with(episode, config, world_config, &source, options)
}

/// Runs `episode` with an agent built from `config` and the models of `source`. A question
/// cap of the world (the public evaluator's 5) becomes the agent's cap on all questions too,
/// so it plans within it; an LLM or human oracle ([`RunOptions::oracle`]) keeps the public
/// cap when the world has none ([`crate::run::oracle::OracleKind::capped_world`]). A model
/// failure never ends the episode: each failed call takes its operation's fallback and is
/// counted in [`AgentRun::model_cost`]; an oracle failure is answered by the rules.
pub fn run_agent_with(
    episode: &Episode,
    config: AgentConfig,
    world_config: &WorldConfig,
    source: &ModelSource,
    options: &RunOptions,
) -> Result<AgentRun, AgentRunError> {
    run_agent_watched(episode, config, world_config, source, options, &mut |_| {})
}

/// What a watcher of [`run_agent_watched`] sees after each agent step.
pub struct StepView<'a> {
    /// The agent after the step (its maps, candidates, frontier scores).
    pub agent: &'a SainAgent,
    /// The observation the agent stepped on.
    pub observation: &'a sain_types::Observation,
    /// The step's trace.
    pub trace: &'a StepTrace,
    /// The world's log after the action (its last dialogue turn answers a question asked
    /// in this step).
    pub log: &'a EpisodeLog,
}

/// [`run_agent_with`], calling `watch` after every step (for videos and live views).
pub fn run_agent_watched(
    episode: &Episode,
    mut config: AgentConfig,
    world_config: &WorldConfig,
    source: &ModelSource,
    options: &RunOptions,
    watch: &mut dyn FnMut(&StepView),
) -> Result<AgentRun, AgentRunError> {
    let world_config = &options.oracle.kind().capped_world(world_config);
    if let Some(cap) = world_config.max_questions {
        let total = &mut config.dialogue.budget.total;
        *total = Some(total.map_or(cap, |t| t.min(cap)));
    }
    let mut world = EpisodeWorld::new(episode, world_config)?;
    if let Some(answerer) = options.oracle.answerer() {
        world.set_answerer(answerer);
    }
    let built = source.for_episode(&world, world_config.camera, episode)?;
    let mut agent = SainAgent::new(config, built.models.clone())?;
    agent.reset(&episode.instruction)?;
    let mut observation = world.reset();
    let mut published = None;
    let mut traces = Vec::new();
    let mut questions_in_a_row = 0;
    while !world.is_done() {
        if published != Some(world.frame_id()) {
            built.publish(&world);
            published = Some(world.frame_id());
        }
        let step = agent.step(&observation)?;
        if step.action.is_counted_step() {
            questions_in_a_row = 0;
        } else {
            questions_in_a_row += 1;
            if questions_in_a_row > MAX_QUESTIONS_IN_A_ROW {
                return Err(AgentRunError::EndlessQuestions(questions_in_a_row));
            }
        }
        let outcome = world.step(&step.action)?;
        watch(&StepView {
            agent: &agent,
            observation: &observation,
            trace: &step.trace,
            log: world.log(),
        });
        if options.keep_traces {
            traces.push(step.trace);
        }
        observation = outcome.observation;
    }
    let model_cost = built.meter.snapshot();
    Ok(AgentRun {
        log: world.log().clone(),
        model_calls: model_cost.total().calls,
        model_cost,
        heading_fallbacks: agent.heading_fallbacks(),
        traces,
        questions: agent.questions().to_vec(),
        agent,
    })
}

/// [`run_variant`] with the built-in perception's default settings, as the benchmark's runner:
/// the world's log and the model cost.
pub fn run_agent_episode(
    episode: &Episode,
    variant: &str,
    world: &WorldConfig,
) -> Result<crate::run::batch::EpisodeRun, crate::run::batch::RunError> {
    let run = run_variant(episode, variant, world, &RunOptions::default())
        .map_err(|e| run_error(variant, episode, e))?;
    Ok(crate::run::batch::EpisodeRun {
        log: run.log,
        model_calls: run.model_calls,
        model_cost: run.model_cost,
        heading_fallbacks: run.heading_fallbacks,
    })
}

fn run_error(
    variant: &str,
    episode: &Episode,
    error: AgentRunError,
) -> crate::run::batch::RunError {
    match error {
        AgentRunError::World(source) => crate::run::batch::RunError::World {
            variant: variant.to_string(),
            episode_id: episode.episode_id.clone(),
            source,
        },
        other => crate::run::batch::RunError::failed(variant, episode, other.to_string()),
    }
}

/// Model calls and failures of a run so far, against the failure limit.
#[derive(Debug, Default)]
struct FailureTally {
    calls: u64,
    failures: u64,
}

/// The benchmark's runner of agent variants: each preset applied over the configured agent,
/// the models of one [`ModelSource`] shared by every worker, and the run's failure limit.
pub struct AgentRunner {
    world: WorldConfig,
    agent: AgentConfig,
    source: ModelSource,
    options: RunOptions,
    tally: Mutex<FailureTally>,
}

impl AgentRunner {
    /// A runner of presets over `agent` in `world` with the models of `source`.
    pub fn new(world: WorldConfig, agent: AgentConfig, source: ModelSource) -> Self {
        Self {
            world,
            agent,
            source,
            options: RunOptions::default(),
            tally: Mutex::new(FailureTally::default()),
        }
    }

    /// This runner with `oracle` answering the questions.
    pub fn with_oracle(mut self, oracle: crate::run::oracle::OracleSource) -> Self {
        self.options.oracle = oracle;
        self
    }

    /// The model source.
    pub fn source(&self) -> &ModelSource {
        &self.source
    }

    fn tally(&self) -> std::sync::MutexGuard<'_, FailureTally> {
        self.tally
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// Fails once the run's failure share passed `[models.failure].max_failure_share`.
    fn check_failure_limit(&self) -> Result<(), (u64, u64, f64)> {
        let policy = self.source.config().failure;
        let tally = self.tally();
        if tally.calls == 0 || tally.calls < policy.min_calls_for_limit {
            return Ok(());
        }
        let share = tally.failures as f64 / tally.calls as f64;
        if share > policy.max_failure_share {
            return Err((tally.failures, tally.calls, share));
        }
        Ok(())
    }
}

impl crate::run::batch::EpisodeRunner for AgentRunner {
    fn run(
        &self,
        episode: &Episode,
        variant: &str,
    ) -> Result<crate::run::batch::EpisodeRun, crate::run::batch::RunError> {
        if let Err((failures, calls, share)) = self.check_failure_limit() {
            return Err(crate::run::batch::RunError::FailureLimit {
                variant: variant.to_string(),
                episode_id: episode.episode_id.clone(),
                failures,
                calls,
                share,
                limit: self.source.config().failure.max_failure_share,
            });
        }
        let config = apply_variant(variant, &self.agent)
            .map_err(|e| run_error(variant, episode, e.into()))?;
        let run = run_agent_with(episode, config, &self.world, &self.source, &self.options)
            .map_err(|e| run_error(variant, episode, e))?;
        let total = run.model_cost.total();
        {
            let mut tally = self.tally();
            tally.calls += total.calls;
            tally.failures += total.failures;
        }
        Ok(crate::run::batch::EpisodeRun {
            log: run.log,
            model_calls: run.model_calls,
            model_cost: run.model_cost,
            heading_fallbacks: run.heading_fallbacks,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::eval_set::EvalSet;
    use sain_core::maps::MapSet;
    use sain_core::DepthFrame;

    #[test]
    fn the_agent_and_the_map_pipeline_build_the_same_obstacle_map() {
        let episode = &EvalSet::Ci.generate().unwrap()[1];
        let config = variant_config("sain-d").unwrap();
        let maps = &config.maps;
        let mut pipeline = MapSet::new(maps.obstacle, maps.object, maps.graph, maps.room).unwrap();
        let world = WorldConfig {
            max_steps: 60,
            ..WorldConfig::default()
        };
        let mut compared = 0;
        let mut mismatch = None;
        run_variant_watched(
            episode,
            "sain-d",
            &world,
            &RunOptions::default(),
            &mut |view| {
                let obs = view.observation;
                let agent = view.agent.maps().unwrap();
                // The frames the agent integrated (it asks its first question before any).
                if agent.obstacles.frame_count() == pipeline.obstacles.frame_count() {
                    return;
                }
                pipeline
                    .integrate_frame(
                        &DepthFrame {
                            depth_m: &obs.depth_m,
                            intrinsics: &obs.intrinsics,
                            odom_from_camera: &obs.odom_from_camera,
                            frame_id: obs.frame_id,
                        },
                        None,
                    )
                    .unwrap();
                if agent.obstacles.flags() != pipeline.obstacles.flags()
                    || agent.obstacles.frontiers() != pipeline.obstacles.frontiers()
                {
                    mismatch.get_or_insert(obs.frame_id);
                }
                compared += 1;
            },
        )
        .unwrap();
        assert!(compared > 30, "{compared} frames");
        assert_eq!(mismatch, None, "first differing frame");
    }
}
