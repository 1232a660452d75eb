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

/// One episode of a set that cannot be run, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeProblem {
    /// 0-based index of the episode in its set.
    pub index: usize,
    /// Its id.
    pub episode_id: String,
    /// What is wrong (the field and the reason, or why its house cannot be built).
    pub message: String,
}

impl std::fmt::Display for EpisodeProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "episode {} ({}): {}",
            self.index, self.episode_id, self.message
        )
    }
}

/// A house and its navigator, or why they could not be built.
type BuiltHouse = Result<(House, Navigator), String>;

/// Checks every episode of a set against the world it names (each house is built once) and
/// returns every problem found, in set order; empty when all fit. Only the house of the
/// latest seed is kept in memory (episode sets list a house's episodes together).
pub fn check_episode_set(
    episodes: &[Episode],
    generator: &crate::generator::GeneratorConfig,
    navigation: &crate::navigation::NavigationConfig,
) -> Vec<EpisodeProblem> {
    let mut current: Option<(u64, BuiltHouse)> = None;
    let mut problems = Vec::new();
    for (index, episode) in episodes.iter().enumerate() {
        if current
            .as_ref()
            .is_some_and(|(seed, _)| *seed != episode.house_seed)
        {
            current = None;
        }
        let (_, world) = current.get_or_insert_with(|| {
            let built = (|| {
                let house = crate::generator::generate_house(episode.house_seed, generator)
                    .map_err(|e| format!("house {}: {e}", episode.house_seed))?;
                let navigator = Navigator::new(&house, navigation.clone())
                    .map_err(|e| format!("navigation in house {}: {e}", episode.house_seed))?;
                Ok((house, navigator))
            })();
            (episode.house_seed, built)
        });
        let message = match world {
            Err(message) => message.clone(),
            Ok((house, navigator)) => match check_episode(episode, house, navigator) {
                Ok(()) => continue,
                Err(e) => e.to_string(),
            },
        };
        problems.push(EpisodeProblem {
            index,
            episode_id: episode.episode_id.clone(),
            message,
        });
    }
    problems
}
