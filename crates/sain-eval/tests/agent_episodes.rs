//! End-to-end behaviour of the agent in the built-in world: it finds targets, route answers
//! point the way, an oracle "no" is final, and budgets hold.

#![allow(clippy::unwrap_used, clippy::expect_used)] // An integration test may unwrap.

use glam::DVec2;
use sain_core::agent::trace::AnswerEffect;
use sain_core::agent::{variant_config, QuestionBudget};
use sain_eval::run::agent_run::{run_agent, run_variant, AgentRun, RunOptions};
use sain_eval::run::outcome::score_log;
use sain_eval::SuccessConfig;
use sain_models::CandidateLabel;
use sain_sim::episode::generate::{generate_episodes, EpisodeGeneratorConfig};
use sain_sim::episode::Episode;
use sain_sim::geodesic::GeodesicField;
use sain_sim::world::{EpisodeWorld, WorldConfig};
use sain_types::QuestionKind;

fn simple_world() -> (WorldConfig, EpisodeGeneratorConfig) {
    let mut world = WorldConfig::default();
    world.generator.min_rooms = 3;
    world.generator.max_rooms = 4;
    // Simple: no goal stands partly hidden behind other furniture.
    world.generator.partly_hidden_probability = 0.0;
    let episodes = EpisodeGeneratorConfig {
        generator: world.generator.clone(),
        ..Default::default()
    };
    (world, episodes)
}

fn traced() -> RunOptions {
    RunOptions {
        keep_traces: true,
        ..Default::default()
    }
}

/// A point of the episode's odometry frame in the world frame.
fn world_of_odom(episode: &Episode, p: DVec2) -> DVec2 {
    let start = episode.start_pose();
    start.position_m + DVec2::from_angle(start.yaw_rad).rotate(p)
}

#[test]
fn sain_d_finds_the_target_in_simple_houses() {
    let (world, gen) = simple_world();
    let episodes = generate_episodes(4, 11, &gen).unwrap();
    let mut successes = 0;
    for e in &episodes {
        let run = run_variant(e, "sain-d", &world, &RunOptions::default()).unwrap();
        let scored = score_log(&e.episode_id, &run.log, &SuccessConfig::default()).unwrap();
        successes += scored.metrics.success as usize;
        // It asked its information question first.
        assert_eq!(
            run.log.dialogue.first().and_then(|t| t.kind),
            Some(QuestionKind::Information),
            "{}",
            e.episode_id
        );
    }
    assert!(successes >= 3, "{successes} of 4 episodes succeeded");
}

#[test]
fn route_answers_select_paths_towards_the_target() {
    let (world, gen) = simple_world();
    let mut config = variant_config("info-route").unwrap();
    config.dialogue.budget = QuestionBudget::new(Some(1), None, Some(0));
    let (mut towards, mut total) = (0, 0);
    for e in generate_episodes(8, 21, &gen).unwrap() {
        let probe = EpisodeWorld::new(&e, &world).unwrap();
        let field =
            GeodesicField::from_sources(probe.navigator().grid(), &e.view_points()).unwrap();
        let run = run_agent(&e, config.clone(), &world, &traced()).unwrap();
        let maps = run.agent.maps().unwrap();
        for session in maps.route.sessions() {
            let line = &session.path.polyline_in_odom_m;
            let (Some(a), Some(b)) = (line.first(), line.last()) else {
                continue;
            };
            let da = field.distance_m(world_of_odom(&e, *a));
            let db = field.distance_m(world_of_odom(&e, *b));
            if let (Some(da), Some(db)) = (da, db) {
                total += 1;
                towards += (db < da) as usize;
            }
        }
        if total >= 8 {
            break;
        }
    }
    assert!(total >= 4, "only {total} route answers were grounded");
    assert!(
        towards * 10 >= total * 7,
        "{towards} of {total} selected paths lead towards the target"
    );
}

/// The first run among seeded episodes in which the oracle said "no" to a candidate.
fn run_with_a_rejection(world: &WorldConfig, gen: &EpisodeGeneratorConfig) -> Option<AgentRun> {
    let config = variant_config("info-disamb").unwrap();
    for e in generate_episodes(12, 5, gen).unwrap() {
        let run = run_agent(&e, config.clone(), world, &traced()).unwrap();
        let rejected = run.traces.iter().any(|t| {
            matches!(
                t.answer_effect,
                Some(AnswerEffect::Label {
                    label: CandidateLabel::Rejected,
                    ..
                })
            )
        });
        if rejected {
            return Some(run);
        }
    }
    None
}

#[test]
fn a_no_to_a_disambiguation_question_leaves_that_candidate_for_good() {
    let world = WorldConfig::default();
    let gen = EpisodeGeneratorConfig::default();
    let run = run_with_a_rejection(&world, &gen).expect("no episode had a rejected candidate");
    let (at, id) = run
        .traces
        .iter()
        .enumerate()
        .find_map(|(i, t)| match t.answer_effect {
            Some(AnswerEffect::Label {
                candidate,
                label: CandidateLabel::Rejected,
            }) => Some((i, candidate)),
            _ => None,
        })
        .unwrap();
    for t in &run.traces[at..] {
        assert!(
            t.goal.is_none_or(|g| g.candidate != Some(id)),
            "step {} still heads to the rejected candidate",
            t.step_index
        );
        assert!(t.question.as_ref().is_none_or(|q| q.candidate != Some(id)));
        assert!(t.verifications.iter().all(|v| v.candidate != id));
    }
    let label = run.agent.objects().unwrap().get(id).unwrap().label;
    assert_eq!(label, CandidateLabel::Rejected);
}

#[test]
fn budgets_are_never_exceeded() {
    let (mut world, gen) = simple_world();
    let episodes = generate_episodes(3, 31, &gen).unwrap();
    let cases = [
        ("info-route", QuestionBudget::new(Some(1), Some(3), Some(0))),
        ("balanced", QuestionBudget::new(Some(1), Some(1), Some(1))),
        ("sain-d0", QuestionBudget::none()),
    ];
    for (variant, budget) in cases {
        for e in &episodes {
            let run = run_variant(e, variant, &world, &RunOptions::default()).unwrap();
            for kind in QuestionKind::ALL {
                let asked = run.log.questions_of(kind);
                assert!(
                    budget.limit(kind).is_none_or(|n| asked <= n),
                    "{variant} {} asked {asked} {kind:?} questions",
                    e.episode_id
                );
            }
        }
    }
    // The public evaluator's cap: the agent itself stops at 5 (the world is not asked to).
    world.max_questions = None;
    let mut config = variant_config("sain-d").unwrap();
    config.dialogue.budget = QuestionBudget::new(None, None, None).with_public_cap();
    config.dialogue.min_known_attributes = usize::MAX; // the facts are never "sufficient"
    for e in &episodes {
        let run = run_agent(e, config.clone(), &world, &RunOptions::default()).unwrap();
        assert_eq!(run.log.dialogue.len(), 5, "{}", e.episode_id);
        assert!(run.log.dialogue.iter().all(|t| t.kind.is_some()));
    }
}

#[test]
fn the_worlds_question_cap_becomes_the_agents() {
    let (mut world, gen) = simple_world();
    world.max_questions = Some(2);
    let mut config = variant_config("sain-d").unwrap();
    config.dialogue.budget = QuestionBudget::new(None, None, None);
    config.dialogue.min_known_attributes = usize::MAX; // would ask on and on
    for e in generate_episodes(2, 41, &gen).unwrap() {
        let run = run_agent(&e, config.clone(), &world, &RunOptions::default()).unwrap();
        // Never refused by the world: the agent stopped asking at the cap.
        assert!(run.log.dialogue.len() <= 2, "{}", run.log.dialogue.len());
        assert!(run.log.dialogue.iter().all(|t| t.kind.is_some()));
    }
}
