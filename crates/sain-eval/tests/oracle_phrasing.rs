//! The agent is not tuned to the oracle's words: SAIN-D with the built-in models succeeds
//! about as often when the oracle speaks with its test-only phrasing table (other synonyms,
//! other sentence frames) as with its default one, on a fixed set of episodes.

#![allow(clippy::unwrap_used, clippy::expect_used)] // An integration test may unwrap.

use sain_eval::run::agent_run::{run_variant, RunOptions};
use sain_eval::run::eval_set::EvalSet;
use sain_eval::run::outcome::score_log;
use sain_eval::SuccessConfig;
use sain_sim::oracle::Phrasing;
use sain_sim::world::WorldConfig;

/// Episodes of the CI set the check runs (the first ones, so the set is fixed).
const EPISODES: usize = 16;

/// The largest allowed difference in successful episodes out of [`EPISODES`] (3 of 16, about
/// 19 points of SR: a handful of episodes flip between seeds of wording alone).
const TOLERANCE_EPISODES: usize = 3;

fn successes(phrasing: Phrasing) -> (usize, Vec<String>) {
    let mut world = WorldConfig::default();
    world.oracle.phrasing = phrasing;
    let episodes = EvalSet::Ci.episodes().unwrap();
    let mut count = 0;
    let mut first_answers = Vec::new();
    for e in episodes.iter().take(EPISODES) {
        let run = run_variant(e, "sain-d", &world, &RunOptions::default()).unwrap();
        let scored = score_log(&e.episode_id, &run.log, &SuccessConfig::default()).unwrap();
        count += usize::from(scored.metrics.success);
        if let Some(turn) = run.log.dialogue.first() {
            first_answers.push(turn.answer.clone());
        }
    }
    (count, first_answers)
}

#[test]
fn success_rate_hardly_depends_on_the_oracles_phrasing_table() {
    // The two tables' runs are independent: one thread each.
    let ((default, default_answers), (alternate, alternate_answers)) = std::thread::scope(|s| {
        let alternate = s.spawn(|| successes(Phrasing::TestAlternate));
        let default = successes(Phrasing::Default);
        (default, alternate.join().unwrap())
    });
    println!(
        "SAIN-D successes of {EPISODES}: default phrasing {default}, test-alternate {alternate}"
    );
    // The two tables really word the answers differently.
    let same = default_answers
        .iter()
        .zip(&alternate_answers)
        .filter(|(a, b)| a == b)
        .count();
    assert!(
        same * 2 < default_answers.len(),
        "{same} identical first answers"
    );
    assert!(default > 0 && alternate > 0, "{default} / {alternate}");
    assert!(
        default.abs_diff(alternate) <= TOLERANCE_EPISODES,
        "SR differs by {} episodes of {EPISODES} (default {default}, alternate {alternate})",
        default.abs_diff(alternate)
    );
}
