//! The agent refuses an instruction or an answer longer than its bounds with an error that
//! names the bound, and reads texts up to the bound.

#![allow(clippy::unwrap_used, clippy::expect_used)] // An integration test may unwrap.

use sain_core::agent::{
    variant_config, AgentError, SainAgent, MAX_ANSWER_CHARS, MAX_INSTRUCTION_CHARS,
};
use sain_eval::run::agent_run::builtin_models;
use sain_perception_sim::SimPerceptionConfig;
use sain_sim::episode::generate::{generate_episodes, EpisodeGeneratorConfig};
use sain_sim::world::{EpisodeWorld, WorldConfig};

#[test]
fn overlong_instructions_and_answers_are_errors_naming_the_bound() {
    let mut world_config = WorldConfig::default();
    world_config.generator.min_rooms = 3;
    world_config.generator.max_rooms = 4;
    let generator = EpisodeGeneratorConfig {
        generator: world_config.generator.clone(),
        ..Default::default()
    };
    let episode = generate_episodes(1, 3, &generator).unwrap().remove(0);
    let mut world = EpisodeWorld::new(&episode, &world_config).unwrap();
    let models = builtin_models(
        &world,
        world_config.camera,
        &episode,
        &SimPerceptionConfig::default(),
    )
    .unwrap()
    .models;
    let mut agent = SainAgent::new(variant_config("sain-d").unwrap(), models).unwrap();

    let long_instruction = format!("Search for the {}.", "very ".repeat(MAX_INSTRUCTION_CHARS));
    let error = agent.reset(&long_instruction).unwrap_err();
    assert!(
        matches!(
            error,
            AgentError::TextTooLong {
                limit_name: "MAX_INSTRUCTION_CHARS",
                ..
            }
        ),
        "{error}"
    );
    assert!(error.to_string().contains("the instruction"), "{error}");

    agent.reset(&episode.instruction).unwrap();
    let mut observation = world.reset();
    // Multi-byte text at the bound is read; one character more is refused.
    observation.answer = Some("é".repeat(MAX_ANSWER_CHARS));
    agent.step(&observation).unwrap();
    observation.answer = Some("é".repeat(MAX_ANSWER_CHARS + 1));
    let error = agent.step(&observation).unwrap_err();
    assert!(error.to_string().contains("MAX_ANSWER_CHARS"), "{error}");
}
