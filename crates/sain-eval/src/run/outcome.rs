//! From the world's episode log to the metrics.

use sain_sim::world::EpisodeLog;
use serde::Serialize;

use crate::report::metrics::{
    episode_metrics, EpisodeMetrics, EpisodeTrace, MetricsError, QuestionCounts, SuccessConfig,
};

/// The metrics' view of an episode log: distances, path length, steps, STOP and questions
/// by kind (questions refused over the cap are not counted).
pub fn trace_from_log(log: &EpisodeLog) -> EpisodeTrace {
    let mut questions = QuestionCounts::default();
    for turn in &log.dialogue {
        if let Some(kind) = turn.kind {
            questions.add(kind);
        }
    }
    EpisodeTrace {
        start_distance_m: log.start_distance_m,
        distance_to_goal_m: log.distance_to_goal_m.clone(),
        path_length_m: log.path_length_m,
        steps: log.steps,
        called_stop: log.called_stop,
        questions,
    }
}

/// One scored episode with the facts a reader wants beside the metrics.
#[derive(Debug, Clone, Serialize)]
pub struct ScoredEpisode {
    /// The episode's id.
    pub episode_id: String,
    /// The metrics.
    #[serde(flatten)]
    pub metrics: EpisodeMetrics,
    /// Geodesic start distance, metres.
    pub start_distance_m: f64,
    /// Distance walked, metres.
    pub path_length_m: f64,
    /// Steps whose forward motion was blocked.
    pub collisions: u32,
}

/// Scores an episode log.
pub fn score_log(
    episode_id: &str,
    log: &EpisodeLog,
    config: &SuccessConfig,
) -> Result<ScoredEpisode, MetricsError> {
    let metrics = episode_metrics(&trace_from_log(log), config)?;
    Ok(ScoredEpisode {
        episode_id: episode_id.to_string(),
        metrics,
        start_distance_m: log.start_distance_m,
        path_length_m: log.path_length_m,
        collisions: log.collisions,
    })
}
