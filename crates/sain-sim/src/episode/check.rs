//! Consistency of an episode with the world it names.

use glam::DVec2;

use super::{house_fingerprint, Episode};
use crate::house::House;
use crate::navigation::Navigator;

/// Something in an episode that does not fit its house.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeInconsistency {
    /// The offending field of the episode record.
    pub field: &'static str,
    /// What is wrong.
    pub message: String,
}

impl std::fmt::Display for EpisodeInconsistency {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "field `{}`: {}", self.field, self.message)
    }
}

impl std::error::Error for EpisodeInconsistency {}

fn inconsistent(field: &'static str, message: String) -> EpisodeInconsistency {
    EpisodeInconsistency { field, message }
}

/// Checks that the episode fits `house` (generated from its seed) and `navigator` (built on
/// that house): same house fingerprint, the target exists with the stated category, the start
/// pose and every view point are navigable.
pub fn check_episode(
    episode: &Episode,
    house: &House,
    navigator: &Navigator,
) -> Result<(), EpisodeInconsistency> {
    let fingerprint = house_fingerprint(house);
    if episode.house_fingerprint != fingerprint {
        return Err(inconsistent(
            "house_fingerprint",
            format!(
                "house seed {} now generates house {fingerprint}, the episode was made for {} \
                 (made by another generator version?)",
                episode.house_seed, episode.house_fingerprint
            ),
        ));
    }
    let Some(target) = house.object(episode.target()) else {
        return Err(inconsistent(
            "target_object_id",
            format!(
                "house {} has no object {} (it has {})",
                episode.house_seed,
                episode.target_object_id,
                house.objects.len()
            ),
        ));
    };
    if target.annotation.category != episode.target_category {
        return Err(inconsistent(
            "target_category",
            format!(
                "object {} is a {}, not a {}",
                episode.target_object_id,
                target.annotation.category.name(),
                episode.target_category.name()
            ),
        ));
    }
    if episode.instruction.trim().is_empty() {
        return Err(inconsistent("instruction", "must not be empty".into()));
    }
    let start = DVec2::from_array(episode.start_position_m);
    if !navigator.is_navigable(start) {
        return Err(inconsistent(
            "start_position_m",
            format!(
                "impossible start pose: ({:.3}, {:.3}) is not navigable for an agent of radius {} m",
                start.x,
                start.y,
                navigator.config().agent_radius_m
            ),
        ));
    }
    for (i, p) in episode.view_points().into_iter().enumerate() {
        if !navigator.is_navigable(p) {
            return Err(inconsistent(
                "view_points_m",
                format!(
                    "view point {i} at ({:.3}, {:.3}) is not navigable",
                    p.x, p.y
                ),
            ));
        }
    }
    Ok(())
}
