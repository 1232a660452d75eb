//! How well the built-in perception does (`sain perception stats`): precision, recall,
//! attribute accuracy, room accuracy and exact-copy share by distance band, measured against
//! the world's ground truth on frames along a tour of each episode (a 360-degree spin, then
//! the shortest path towards the goal). Deterministic for a seed.

use std::sync::Arc;

use serde::Serialize;
use thiserror::Error;

use sain_models::{FrameRef, ModelError};
use sain_perception_sim::config::ConfigError;
use sain_perception_sim::stats::{band_label, measure_frame, BandCounts, PerceptionStats};
use sain_perception_sim::{FrameTruth, SimPerception, SimPerceptionConfig};
use sain_sim::episode::Episode;
use sain_sim::world::{EpisodeWorld, WorldConfig, WorldError};
use sain_sim::Category;

use crate::tools::frames_tour::spin_then_goal_action;

/// Why the perception could not be measured.
#[derive(Debug, Error)]
pub enum PerceptionStatsError {
    /// An episode's world failed.
    #[error(transparent)]
    World(#[from] WorldError),
    /// The built-in perception's settings are not valid.
    #[error("invalid [models.builtin_perception] settings: {0}")]
    Config(#[source] ConfigError),
    /// The built-in perception failed on a frame.
    #[error(transparent)]
    Frame(#[from] ModelError),
    /// A frame could not be measured.
    #[error("measuring episode {episode_id}: {source}")]
    Measure {
        /// The episode.
        episode_id: String,
        /// The cause.
        source: ModelError,
    },
}

/// One band of the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BandReport {
    /// The distance band, e.g. `0-2 m`, or `all`.
    pub band: String,
    /// What was counted in it.
    pub counts: BandCounts,
    /// True detections among detections.
    pub precision: Option<f64>,
    /// Detected instances among visible ones.
    pub recall: Option<f64>,
    /// Correct attributes among those stated.
    pub attribute_accuracy: Option<f64>,
    /// Correct rooms among those stated.
    pub room_accuracy: Option<f64>,
    /// Descriptions stating every visual attribute exactly.
    pub exact_copy_share: Option<f64>,
}

/// The report (also written as JSON).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PerceptionStatsReport {
    /// Episodes measured.
    pub episodes: usize,
    /// Frames measured.
    pub frames: usize,
    /// Detector queries made.
    pub detector_queries: usize,
    /// Seed of the perception's noise.
    pub seed: u64,
    /// Per distance band.
    pub bands: Vec<BandReport>,
    /// Over all bands.
    pub total: BandReport,
}

/// The report of one band from its counts.
pub fn band_report(band: String, counts: BandCounts) -> BandReport {
    BandReport {
        band,
        precision: counts.precision(),
        recall: counts.recall(),
        attribute_accuracy: counts.attribute_accuracy(),
        room_accuracy: counts.room_accuracy(),
        exact_copy_share: counts.exact_copy_share(),
        counts,
    }
}

/// Measures the built-in perception with `perception_config` on up to `frames_per_episode`
/// frames along the tour of each of `episodes`, querying the target and every category in
/// view.
pub fn measure_perception(
    episodes: &[Episode],
    world_config: &WorldConfig,
    perception_config: &SimPerceptionConfig,
    frames_per_episode: usize,
) -> Result<PerceptionStatsReport, PerceptionStatsError> {
    let mut total = PerceptionStats::default();
    let (mut frames, mut queries, mut used) = (0usize, 0usize, 0usize);
    for episode in episodes {
        used += 1;
        let mut world = EpisodeWorld::new(episode, world_config)?;
        let backend = SimPerception::new(
            Arc::clone(world.house()),
            world_config.camera,
            perception_config.clone(),
        )
        .map_err(PerceptionStatsError::Config)?;
        let mut observation = world.reset();
        for step in 0..frames_per_episode {
            backend.publish(FrameTruth::new(
                observation.frame_id,
                world.frame(),
                world.pose_in_world(),
            ));
            frames += 1;
            // Query the target and every category in view, so misses, look-alikes and
            // attribute mistakes of all visible objects are counted.
            let mut categories: Vec<Category> = backend
                .frame(observation.frame_id)?
                .views
                .iter()
                .map(|v| v.category)
                .collect();
            categories.push(episode.target_category);
            categories.sort_by_key(|c| c.name());
            categories.dedup();
            for category in categories {
                measure_frame(
                    &backend,
                    FrameRef::new(&observation.rgb, observation.frame_id),
                    category,
                    &mut total,
                )
                .map_err(|source| PerceptionStatsError::Measure {
                    episode_id: episode.episode_id.clone(),
                    source,
                })?;
                queries += 1;
            }
            if step + 1 == frames_per_episode || world.is_done() {
                break;
            }
            let Some(action) = spin_then_goal_action(&world, step) else {
                break;
            };
            observation = world.step(&action)?.observation;
        }
    }
    let all = total.total();
    Ok(PerceptionStatsReport {
        episodes: used,
        frames,
        detector_queries: queries,
        seed: perception_config.seed,
        bands: total
            .bands
            .iter()
            .enumerate()
            .map(|(i, b)| band_report(band_label(i), *b))
            .collect(),
        total: band_report("all".into(), all),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn band_reports_hold_the_shares() {
        let c = BandCounts {
            descriptions: 4,
            exact_copies: 1,
            rooms_compared: 2,
            rooms_correct: 1,
            ..BandCounts::default()
        };
        let r = band_report("all".into(), c);
        assert_eq!(r.exact_copy_share, Some(0.25));
        assert_eq!(r.room_accuracy, Some(0.5));
    }
}
