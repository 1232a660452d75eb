//! Driving `SainAgent` with a model set of your own: here the built-in perception and VLM with
//! a language backend that wraps the built-in one and counts (and prints) every question it
//! phrases. Any backend of the `Perception`, `Vlm` or `Language` traits plugs in the same way.
//!
//! Run with `cargo run --example custom_model_set`.

use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::Arc;

use anyhow::{Context, Result};
use sain_core::agent::{variant_config, SainAgent};
use sain_eval::run::agent_run::builtin_models;
use sain_eval::run::eval_set::EvalSet;
use sain_models::{
    AnswerToFactsRequest, PhrasedQuestion, QuestionRequest, RefineRequest, RefinedEvidence,
    RoomRelevance, RoomRelevanceRequest, RouteIntent, RouteIntentRequest, RouteMatch,
    RouteMatchRequest, SimilarityRequest, SimilarityScore, TargetFacts, TriplesRequest,
    VerificationTriples,
};
use sain_models::{Language, ModelError, ModelSet};
use sain_perception_sim::{FrameTruth, SimPerceptionConfig};
use sain_sim::world::{EpisodeWorld, WorldConfig};

/// A language backend that forwards to another and counts the questions it phrases.
struct CountingLanguage {
    inner: Arc<dyn Language>,
    questions: AtomicU32,
}

impl Language for CountingLanguage {
    fn answer_to_facts(&self, r: &AnswerToFactsRequest) -> Result<TargetFacts, ModelError> {
        self.inner.answer_to_facts(r)
    }
    fn verification_triples(&self, r: &TriplesRequest) -> Result<VerificationTriples, ModelError> {
        self.inner.verification_triples(r)
    }
    fn refine_evidence(&self, r: &RefineRequest) -> Result<RefinedEvidence, ModelError> {
        self.inner.refine_evidence(r)
    }
    fn similarity(&self, r: &SimilarityRequest) -> Result<SimilarityScore, ModelError> {
        self.inner.similarity(r)
    }
    fn match_route(&self, r: &RouteMatchRequest) -> Result<RouteMatch, ModelError> {
        self.inner.match_route(r)
    }
    fn parse_route_intent(&self, r: &RouteIntentRequest) -> Result<RouteIntent, ModelError> {
        self.inner.parse_route_intent(r)
    }
    fn phrase_question(&self, r: &QuestionRequest) -> Result<PhrasedQuestion, ModelError> {
        let n = self.questions.fetch_add(1, Ordering::Relaxed) + 1;
        let phrased = self.inner.phrase_question(r)?;
        println!("question {n} phrased: {phrased:?}");
        Ok(phrased)
    }
    fn room_relevance(&self, r: &RoomRelevanceRequest) -> Result<RoomRelevance, ModelError> {
        self.inner.room_relevance(r)
    }
}

fn main() -> Result<()> {
    let episodes = EvalSet::Ci.episodes()?;
    let episode = episodes
        .get(1)
        .context("the ci set has fewer than 2 episodes")?;
    let config = WorldConfig::default();
    let mut world = EpisodeWorld::new(episode, &config)?;
    let builtin = builtin_models(
        &world,
        config.camera,
        episode,
        &SimPerceptionConfig::default(),
    )?;
    let language = Arc::new(CountingLanguage {
        inner: builtin.models.language.clone(),
        questions: AtomicU32::new(0),
    });
    let models = ModelSet::new(
        builtin.models.perception.clone(),
        builtin.models.vlm.clone(),
        language.clone(),
    );
    let mut agent = SainAgent::new(variant_config("sain-d")?, models)?;
    agent.reset(&episode.instruction)?;
    let mut observation = world.reset();
    let mut published = None;
    while !world.is_done() {
        if published != Some(world.frame_id()) {
            builtin.perception.publish(FrameTruth::new(
                world.frame_id(),
                world.frame(),
                world.pose_in_world(),
            ));
            published = Some(world.frame_id());
        }
        let step = agent.step(&observation)?;
        observation = world.step(&step.action)?.observation;
    }
    println!(
        "{}: {} question(s) phrased by the custom backend, {} asked",
        episode.episode_id,
        language.questions.load(Ordering::Relaxed),
        world.log().dialogue.len()
    );
    Ok(())
}
