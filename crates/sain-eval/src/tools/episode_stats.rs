//! The distributions of an episode set's houses and episodes (`sain episode-stats`): house
//! area, extent, rooms, left-out walls, objects, same-category distractors, how the closest
//! distractor differs, how hidden the target is, start distance.

use std::collections::BTreeMap;

use glam::DVec2;
use sain_sim::episode::Episode;
use sain_sim::generator::{generate_house, GeneratorConfig, GeneratorError};
use sain_sim::house::{Annotation, House};
use sain_sim::viewpoints::{object_hidden_share, ViewPointConfig};
use thiserror::Error;

/// Width of a doorway above which it is a left-out wall (open plan or L-shaped room) rather
/// than a door or passage, metres (the widest passage the default generator makes is 2.4 m).
pub const LEFT_OUT_WALL_MIN_WIDTH_M: f64 = 2.4;

/// An episode's house could not be generated.
#[derive(Debug, Error)]
#[error("house {house_seed} of {episode_id}: {source}")]
pub struct HouseGenerationError {
    /// The house's seed.
    pub house_seed: u64,
    /// The first episode in it.
    pub episode_id: String,
    /// The cause.
    pub source: GeneratorError,
}

/// The houses of an episode set by house seed, each generated once (default generator).
pub fn houses_of(episodes: &[Episode]) -> Result<BTreeMap<u64, House>, HouseGenerationError> {
    let config = GeneratorConfig::default();
    let mut houses: BTreeMap<u64, House> = BTreeMap::new();
    for e in episodes {
        if let std::collections::btree_map::Entry::Vacant(slot) = houses.entry(e.house_seed) {
            let house =
                generate_house(e.house_seed, &config).map_err(|source| HouseGenerationError {
                    house_seed: e.house_seed,
                    episode_id: e.episode_id.clone(),
                    source,
                })?;
            slot.insert(house);
        }
    }
    Ok(houses)
}

/// Every measured quantity with its values: one per house or one per episode.
pub fn distributions(
    episodes: &[Episode],
    houses: &BTreeMap<u64, House>,
) -> Vec<(&'static str, Vec<f64>)> {
    let per_house = |f: &dyn Fn(&House) -> f64| houses.values().map(f).collect::<Vec<f64>>();
    vec![
        (
            "house area, m2",
            per_house(&|h| h.rooms.iter().map(|r| r.rect.area_m2()).sum()),
        ),
        (
            "house extent (longer side), m",
            per_house(&|h| h.bounds.size().max_element()),
        ),
        ("rooms per house", per_house(&|h| h.rooms.len() as f64)),
        (
            "walls left out per house",
            per_house(&|h| {
                h.doorways
                    .iter()
                    .filter(|d| {
                        d.lintel_height_m.is_none() && d.width_m > LEFT_OUT_WALL_MIN_WIDTH_M
                    })
                    .count() as f64
            }),
        ),
        ("objects per house", per_house(&|h| h.objects.len() as f64)),
        (
            "same-category distractors per target",
            per_episode(episodes, houses, |h, e| {
                h.objects_of(e.target_category).count().saturating_sub(1) as f64
            }),
        ),
        (
            "attributes the closest distractor differs in",
            per_episode(episodes, houses, closest_distractor_difference),
        ),
        (
            "target hidden from its view points, %",
            per_episode(episodes, houses, |h, e| 100.0 * hidden_share(h, e)),
        ),
        (
            "start distance (geodesic), m",
            episodes.iter().map(|e| e.start_distance_m).collect(),
        ),
    ]
}

/// `f` of every episode whose house is known.
fn per_episode(
    episodes: &[Episode],
    houses: &BTreeMap<u64, House>,
    f: impl Fn(&House, &Episode) -> f64,
) -> Vec<f64> {
    episodes
        .iter()
        .filter_map(|e| houses.get(&e.house_seed).map(|h| f(h, e)))
        .collect()
}

/// Mean over the episode's view points of the share of the target's sample points that other
/// objects or walls hide (see [`object_hidden_share`]).
fn hidden_share(house: &House, episode: &Episode) -> f64 {
    let Some(target) = house.object(episode.target()) else {
        return f64::NAN;
    };
    let height = ViewPointConfig::default().sensor_height_m;
    let shares: Vec<f64> = episode
        .view_points_m
        .iter()
        .map(|&[x, y]| object_hidden_share(house, target, DVec2::new(x, y), height))
        .collect();
    if shares.is_empty() {
        return f64::NAN;
    }
    shares.iter().sum::<f64>() / shares.len() as f64
}

/// Of colour, material, texture, shape, size and room type: how many differ between the
/// target and the same-category distractor most like it.
fn closest_distractor_difference(house: &House, episode: &Episode) -> f64 {
    let Some(target) = house.object(episode.target()) else {
        return f64::NAN;
    };
    house
        .objects_of(episode.target_category)
        .filter(|o| o.id != target.id)
        .map(|o| attribute_differences(&target.annotation, &o.annotation))
        .min()
        .map_or(f64::NAN, |n| n as f64)
}

/// How many of the six attributes differ between two annotations.
fn attribute_differences(a: &Annotation, b: &Annotation) -> usize {
    [
        a.colour != b.colour,
        a.material != b.material,
        a.texture != b.texture,
        a.shape != b.shape,
        a.size != b.size,
        a.room_type != b.room_type,
    ]
    .into_iter()
    .filter(|d| *d)
    .count()
}

/// Order statistics of a sample (NaN values dropped; all NaN for an empty sample).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleSummary {
    /// Smallest value.
    pub min: f64,
    /// Median (nearest rank).
    pub median: f64,
    /// Mean.
    pub mean: f64,
    /// 90th percentile (nearest rank).
    pub p90: f64,
    /// Largest value.
    pub max: f64,
}

impl SampleSummary {
    /// The statistics of `values`.
    pub fn of(mut values: Vec<f64>) -> Self {
        values.retain(|v| v.is_finite());
        values.sort_by(f64::total_cmp);
        let at = |q: f64| -> f64 {
            if values.is_empty() {
                return f64::NAN;
            }
            let i = ((values.len() - 1) as f64 * q).round() as usize;
            values.get(i).copied().unwrap_or(f64::NAN)
        };
        let mean = if values.is_empty() {
            f64::NAN
        } else {
            values.iter().sum::<f64>() / values.len() as f64
        };
        Self {
            min: at(0.0),
            median: at(0.5),
            mean,
            p90: at(0.9),
            max: at(1.0),
        }
    }
}
