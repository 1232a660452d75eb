//! One episode, step by step: the built-in world, the built-in models and SAIN-D, with every
//! action and every question and answer printed as it happens.
//!
//! Run with `cargo run --example step_by_step` (the first episode of the built-in `ci` set).

use anyhow::{Context, Result};
use sain_core::agent::{variant_config, SainAgent};
use sain_eval::run::agent_run::{builtin_models, BuiltinModels};
use sain_eval::run::eval_set::EvalSet;
use sain_perception_sim::{FrameTruth, SimPerceptionConfig};
use sain_sim::world::{EpisodeWorld, WorldConfig};
use sain_types::Action;

fn main() -> Result<()> {
    let episodes = EvalSet::Ci.episodes()?;
    let episode = episodes.first().context("the ci set is empty")?;
    println!("{}: {}", episode.episode_id, episode.instruction);

    let config = WorldConfig::default();
    let mut world = EpisodeWorld::new(episode, &config)?;
    let BuiltinModels {
        models, perception, ..
    } = builtin_models(
        &world,
        config.camera,
        episode,
        &SimPerceptionConfig::default(),
    )?;
    let mut agent = SainAgent::new(variant_config("sain-d")?, models)?;
    agent.reset(&episode.instruction)?;

    let mut observation = world.reset();
    let mut published = None;
    while !world.is_done() {
        // The built-in perception reads the world's frame (the agent never does).
        if published != Some(world.frame_id()) {
            perception.publish(FrameTruth::new(
                world.frame_id(),
                world.frame(),
                world.pose_in_world(),
            ));
            published = Some(world.frame_id());
        }
        let step = agent.step(&observation)?;
        match &step.action {
            Action::Ask { question } => {
                println!("step {:>3}  ASK  {question}", observation.step_index)
            }
            action => println!("step {:>3}  {action:?}", observation.step_index),
        }
        observation = world.step(&step.action)?.observation;
        if let Some(answer) = &observation.answer {
            println!("           answer: {answer}");
        }
    }
    let log = world.log();
    println!(
        "done after {} counted steps; {} question(s)",
        log.trajectory.len().saturating_sub(1),
        log.dialogue.len()
    );
    Ok(())
}
