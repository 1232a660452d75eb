//! Hand-made episodes and records shared by the unit tests of this crate.

use sain_sim::catalogue::Category;
use sain_sim::episode::{Episode, EPISODE_SCHEMA_VERSION};
use sain_sim::world::DialogueTurn;

use crate::report::metrics::FailureKind;
use crate::store::records::{EpisodeRecord, RecordQuestions, RECORD_SCHEMA_VERSION};

/// An episode that only needs to be named (no world is built from it).
pub(crate) fn fake_episode(id: &str, start_distance_m: f64) -> Episode {
    Episode {
        schema_version: EPISODE_SCHEMA_VERSION,
        episode_id: id.into(),
        house_seed: 1,
        house_fingerprint: "0".into(),
        start_position_m: [0.0, 0.0],
        start_yaw_rad: 0.0,
        target_object_id: 1,
        target_category: Category::Chair,
        instruction: "Search for the chair.".into(),
        start_distance_m,
        view_points_m: vec![[1.0, 1.0]],
    }
}

/// A record: success with SPL 0.73 and no failure, or an exploration failure.
pub(crate) fn record(variant: &str, episode_id: &str, success: bool) -> EpisodeRecord {
    EpisodeRecord {
        schema_version: RECORD_SCHEMA_VERSION,
        variant: variant.into(),
        episode_id: episode_id.into(),
        house_seed: 12_345_678_901_234_567_890,
        target_category: "chair".into(),
        success,
        spl: if success { 0.731_234_567_8 } else { 0.0 },
        oracle_success: success,
        ne_m: Some(if success { 0.1 } else { 4.2 }),
        steps: 17,
        questions: RecordQuestions {
            information: 1,
            route: 2,
            disambiguation: 0,
            total: 3,
        },
        failure: (!success).then_some(FailureKind::Exploration),
        called_stop: success,
        start_distance_m: 5.5,
        path_length_m: 6.25,
        collisions: 2,
        model_calls: 40,
        heading_fallbacks: 1,
        wall_ms: 123,
        dialogue: vec![DialogueTurn {
            step_index: 3,
            question: "What colour is it?".into(),
            kind: Some(sain_types::QuestionKind::Information),
            answer: "It is red.".into(),
            fallback: None,
        }],
        model_cost: Default::default(),
    }
}
