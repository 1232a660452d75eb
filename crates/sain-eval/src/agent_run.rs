//! Runs one episode of an agent variant in the built-in world with the built-in models.
//!
//! This is where agent, models and world meet: each new frame's ground truth is published to
//! the built-in perception (which alone may read it), the agent gets only the observation,
//! and every model call is counted.

use std::sync::Arc;

use sain_core::agent::{
    preset_config, AgentConfig, AgentError, QuestionMarker, SainAgent, StepTrace,
};
use sain_models::{BuiltinLanguage, CostMeter, Counted, ModelSet};
use sain_perception_sim::{FrameTruth, SimPerception, SimPerceptionConfig};
use sain_sim::episode::Episode;
use sain_sim::world::{EpisodeLog, EpisodeWorld, WorldConfig, WorldError};
use sain_types::CameraConfig;

/// Why an agent episode could not run.
#[derive(Debug, thiserror::Error)]
pub enum AgentRunError {
    /// Unknown variant name.
    #[error(transparent)]
    UnknownVariant(#[from] sain_core::agent::UnknownPreset),
    /// The world refused the episode or an action.
    #[error("world: {0}")]
    World(#[from] WorldError),
    /// The agent failed.
    #[error("agent: {0}")]
    Agent(#[from] AgentError),
    /// The built-in perception settings are out of range.
    #[error("built-in perception settings: {0}")]
    Perception(String),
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
}

/// The outcome of one agent episode.
pub struct AgentRun {
    /// The world's log (what the metrics are computed from).
    pub log: EpisodeLog,
    /// Model calls made.
    pub model_calls: u64,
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
    let mut config = perception.clone();
    config.seed ^= episode.house_seed.rotate_left(17);
    let sim = Arc::new(
        SimPerception::new(Arc::clone(world.house()), camera, config)
            .map_err(|e| AgentRunError::Perception(e.to_string()))?,
    );
    let meter = Arc::new(CostMeter::new());
    let models = ModelSet::new(
        Arc::new(Counted::new(Arc::clone(&sim), Arc::clone(&meter))),
        Arc::new(Counted::new(Arc::clone(&sim), Arc::clone(&meter))),
        Arc::new(Counted::new(BuiltinLanguage::new(), Arc::clone(&meter))),
    );
    Ok(BuiltinModels {
        models,
        perception: sim,
        meter,
    })
}

/// Runs `episode` with the preset called `variant`.
pub fn run_variant(
    episode: &Episode,
    variant: &str,
    world: &WorldConfig,
    options: &RunOptions,
) -> Result<AgentRun, AgentRunError> {
    run_agent(episode, preset_config(variant)?, world, options)
}

/// Runs `episode` with an agent built from `config`. A question cap of the world (the public
/// evaluator's 5) becomes the agent's cap on all questions too, so it plans within it.
pub fn run_agent(
    episode: &Episode,
    mut config: AgentConfig,
    world_config: &WorldConfig,
    options: &RunOptions,
) -> Result<AgentRun, AgentRunError> {
    if let Some(cap) = world_config.max_questions {
        let total = &mut config.dialogue.budget.total;
        *total = Some(total.map_or(cap, |t| t.min(cap)));
    }
    let mut world = EpisodeWorld::new(episode, world_config)?;
    let BuiltinModels {
        models,
        perception: sim,
        meter,
    } = builtin_models(&world, world_config.camera, episode, &options.perception)?;
    let mut agent = SainAgent::new(config, models)?;
    agent.reset(&episode.instruction)?;
    let mut observation = world.reset();
    let mut published = None;
    let mut traces = Vec::new();
    let mut questions_in_a_row = 0;
    while !world.is_done() {
        if published != Some(world.frame_id()) {
            sim.publish(FrameTruth::new(
                world.frame_id(),
                world.frame(),
                world.pose_in_world(),
            ));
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
        if options.keep_traces {
            traces.push(step.trace);
        }
        observation = outcome.observation;
    }
    Ok(AgentRun {
        log: world.log().clone(),
        model_calls: meter.snapshot().total().calls,
        heading_fallbacks: agent.heading_fallbacks(),
        traces,
        questions: agent.questions().to_vec(),
        agent,
    })
}

/// [`run_variant`] with the built-in perception's default settings, as the benchmark's runner:
/// the world's log and the model-call count.
pub fn run_agent_episode(
    episode: &Episode,
    variant: &str,
    world: &WorldConfig,
) -> Result<crate::batch::EpisodeRun, crate::batch::RunError> {
    let run =
        run_variant(episode, variant, world, &RunOptions::default()).map_err(|e| match e {
            AgentRunError::World(source) => crate::batch::RunError::World {
                variant: variant.to_string(),
                episode_id: episode.episode_id.clone(),
                source,
            },
            other => crate::batch::RunError::failed(variant, episode, other.to_string()),
        })?;
    Ok(crate::batch::EpisodeRun {
        log: run.log,
        model_calls: run.model_calls,
        heading_fallbacks: run.heading_fallbacks,
    })
}
