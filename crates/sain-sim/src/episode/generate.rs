//! A seeded episode generator: houses from derived seeds, a target instance of a category that
//! has distractors, its view points, and a start pose within a geodesic distance band.

use glam::DVec2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::{house_fingerprint, instruction_for, Episode, EPISODE_SCHEMA_VERSION};
use crate::generator::{generate_house, target_categories, GeneratorConfig, GeneratorError};
use crate::geodesic::GeodesicField;
use crate::house::{House, ObjectId};
use crate::navigation::{NavError, NavigationConfig, Navigator};
use crate::viewpoints::{view_points, ViewPointConfig};

/// Settings of the episode generator.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EpisodeGeneratorConfig {
    /// Smallest geodesic start distance to the goal's nearest view point, metres.
    pub min_start_distance_m: f64,
    /// Largest geodesic start distance, metres.
    pub max_start_distance_m: f64,
    /// Episodes drawn from each house.
    pub episodes_per_house: usize,
    /// The house generator (episodes always use the default; kept here for documentation and
    /// experiments).
    pub generator: GeneratorConfig,
    /// Agent geometry for navigability.
    pub navigation: NavigationConfig,
    /// View point rules.
    pub view_points: ViewPointConfig,
}

impl Default for EpisodeGeneratorConfig {
    fn default() -> Self {
        Self {
            min_start_distance_m: 3.0,
            max_start_distance_m: 25.0,
            episodes_per_house: 10,
            generator: GeneratorConfig::default(),
            navigation: NavigationConfig::default(),
            view_points: ViewPointConfig::default(),
        }
    }
}

/// Why episodes could not be generated.
#[derive(Debug, Error)]
pub enum EpisodeGenerationError {
    /// A configuration value is unusable.
    #[error("episode generator config: {0}")]
    Config(String),
    /// The house generator failed.
    #[error("house generation: {0}")]
    House(#[from] GeneratorError),
    /// Navigation set-up failed.
    #[error("navigation: {0}")]
    Navigation(#[from] NavError),
    /// Too few houses allowed any episode with these settings.
    #[error("only {made} of {wanted} episodes could be made after trying {houses} houses; widen the start distance band")]
    TooFew {
        /// Episodes made.
        made: usize,
        /// Episodes asked for.
        wanted: usize,
        /// Houses tried.
        houses: usize,
    },
}

impl EpisodeGeneratorConfig {
    /// Checks every value; the error names the field.
    pub fn validate(&self) -> Result<(), EpisodeGenerationError> {
        let bad = |m: String| Err(EpisodeGenerationError::Config(m));
        if !(self.min_start_distance_m >= 0.0 && self.min_start_distance_m.is_finite()) {
            return bad(format!(
                "min_start_distance_m must be >= 0, got {}",
                self.min_start_distance_m
            ));
        }
        if self
            .max_start_distance_m
            .partial_cmp(&self.min_start_distance_m)
            != Some(std::cmp::Ordering::Greater)
        {
            return bad(format!(
                "max_start_distance_m ({}) must exceed min_start_distance_m ({})",
                self.max_start_distance_m, self.min_start_distance_m
            ));
        }
        if self.episodes_per_house == 0 {
            return bad("episodes_per_house must be at least 1".into());
        }
        self.generator.validate()?;
        self.navigation.validate()?;
        self.view_points.validate()?;
        Ok(())
    }
}

/// The seed of the `index`-th house of a set generated with `seed` (SplitMix64 of both).
pub fn house_seed(seed: u64, index: u64) -> u64 {
    let mut z = seed ^ index.wrapping_mul(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Generates `count` episodes from `seed`: house `i` has seed [`house_seed`]`(seed, i)` and
/// gives up to `episodes_per_house` episodes; the houses' episodes in house order, cut after
/// `count`. Houses are generated in parallel (rayon) in batches; each house's episodes depend
/// only on its seed, so the result is the same for any thread count. Same inputs, same
/// episodes.
pub fn generate_episodes(
    count: usize,
    seed: u64,
    config: &EpisodeGeneratorConfig,
) -> Result<Vec<Episode>, EpisodeGenerationError> {
    use rayon::prelude::*;
    config.validate()?;
    let mut episodes = Vec::with_capacity(count);
    let max_houses = count * 4 + 16;
    let mut house_index = 0usize;
    while episodes.len() < count && house_index < max_houses {
        let missing = count - episodes.len();
        let batch = missing
            .div_ceil(config.episodes_per_house)
            .min(max_houses - house_index);
        let made: Vec<Vec<Episode>> = (house_index..house_index + batch)
            .into_par_iter()
            .map(|index| {
                let hs = house_seed(seed, index as u64);
                episodes_for_house(index, hs, config.episodes_per_house, config)
            })
            .collect::<Result<_, _>>()?;
        for house in made {
            let room = count - episodes.len();
            episodes.extend(house.into_iter().take(room));
        }
        house_index += batch;
    }
    if episodes.len() < count {
        return Err(EpisodeGenerationError::TooFew {
            made: episodes.len(),
            wanted: count,
            houses: house_index,
        });
    }
    Ok(episodes)
}

/// Up to `wanted` episodes in the house generated from `house_seed`.
pub fn episodes_for_house(
    house_index: usize,
    house_seed: u64,
    wanted: usize,
    config: &EpisodeGeneratorConfig,
) -> Result<Vec<Episode>, EpisodeGenerationError> {
    let house = generate_house(house_seed, &config.generator)?;
    let navigator = Navigator::new(&house, config.navigation.clone())?;
    let fingerprint = house_fingerprint(&house);
    let mut rng = ChaCha8Rng::seed_from_u64(house_seed ^ 0x5a17_e915_0de5);
    // Candidate goals: every instance of a category that has distractors and view points.
    let mut goals: Vec<(ObjectId, Vec<DVec2>)> = Vec::new();
    for category in target_categories(&house) {
        for object in house.objects_of(category) {
            let vps = view_points(&house, &navigator, object.id, &config.view_points)?;
            if !vps.is_empty() {
                goals.push((object.id, vps));
            }
        }
    }
    let mut episodes = Vec::new();
    let mut attempts = 0;
    while episodes.len() < wanted && !goals.is_empty() && attempts < wanted * 4 {
        attempts += 1;
        let pick = rng.random_range(0..goals.len());
        let (target, vps) = goals.swap_remove(pick);
        let Some(episode) = episode_for_goal(
            &house,
            &navigator,
            &fingerprint,
            target,
            &vps,
            config,
            &mut rng,
        )?
        else {
            continue;
        };
        let mut episode = episode;
        episode.episode_id = format!("h{house_index:04}-e{:02}", episodes.len());
        episodes.push(episode);
    }
    Ok(episodes)
}

fn episode_for_goal(
    house: &House,
    navigator: &Navigator,
    fingerprint: &str,
    target: ObjectId,
    vps: &[DVec2],
    config: &EpisodeGeneratorConfig,
    rng: &mut ChaCha8Rng,
) -> Result<Option<Episode>, EpisodeGenerationError> {
    let Some(object) = house.object(target) else {
        return Ok(None);
    };
    let field = match GeodesicField::from_sources(navigator.grid(), vps) {
        Ok(f) => f,
        Err(_) => return Ok(None),
    };
    let grid = navigator.grid();
    let mut candidates = Vec::new();
    for row in 0..grid.height_cells() {
        for col in 0..grid.width_cells() {
            if !grid.is_free((col, row)) {
                continue;
            }
            let p = grid.cell_centre_m((col, row));
            if let Some(d) = field.distance_m(p) {
                if d >= config.min_start_distance_m && d <= config.max_start_distance_m {
                    candidates.push((p, d));
                }
            }
        }
    }
    for _ in 0..16 {
        if candidates.is_empty() {
            return Ok(None);
        }
        let (p, d) = candidates[rng.random_range(0..candidates.len())];
        if !navigator.is_navigable(p) {
            continue;
        }
        let yaw = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        return Ok(Some(Episode {
            schema_version: EPISODE_SCHEMA_VERSION,
            episode_id: String::new(),
            house_seed: house.seed,
            house_fingerprint: fingerprint.to_string(),
            start_position_m: p.to_array(),
            start_yaw_rad: yaw,
            target_object_id: target.0,
            target_category: object.annotation.category,
            instruction: instruction_for(object.annotation.category),
            start_distance_m: d,
            view_points_m: vps.iter().map(|v| v.to_array()).collect(),
        }));
    }
    Ok(None)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::episode::check_episode;

    fn small_config() -> EpisodeGeneratorConfig {
        EpisodeGeneratorConfig {
            episodes_per_house: 3,
            ..Default::default()
        }
    }

    #[test]
    fn same_seed_same_episodes_and_all_consistent() {
        let config = small_config();
        let a = generate_episodes(6, 11, &config).unwrap();
        let b = generate_episodes(6, 11, &config).unwrap();
        assert_eq!(a, b);
        let c = generate_episodes(6, 12, &config).unwrap();
        assert_ne!(a, c);
        assert_eq!(a.len(), 6);
        let ids: std::collections::HashSet<_> = a.iter().map(|e| &e.episode_id).collect();
        assert_eq!(ids.len(), 6);
        for e in &a {
            assert!(
                e.start_distance_m >= 3.0 && e.start_distance_m <= 25.0,
                "{e:?}"
            );
            assert_eq!(e.instruction, instruction_for(e.target_category));
            let house = generate_house(e.house_seed, &config.generator).unwrap();
            let nav = Navigator::new(&house, config.navigation.clone()).unwrap();
            check_episode(e, &house, &nav).unwrap();
            // The target has a same-category distractor.
            assert!(house.objects_of(e.target_category).count() >= 2);
            // The stated start distance is the geodesic one.
            let field = GeodesicField::from_sources(nav.grid(), &e.view_points()).unwrap();
            let d = field.distance_m(e.start_pose().position_m).unwrap();
            assert!((d - e.start_distance_m).abs() < 1e-9);
        }
    }

    #[test]
    fn distance_band_is_respected() {
        let config = EpisodeGeneratorConfig {
            min_start_distance_m: 5.0,
            max_start_distance_m: 7.0,
            ..small_config()
        };
        for e in generate_episodes(4, 5, &config).unwrap() {
            assert!(
                (5.0..=7.0).contains(&e.start_distance_m),
                "{}",
                e.start_distance_m
            );
        }
    }

    #[test]
    fn bad_config_is_named() {
        let config = EpisodeGeneratorConfig {
            max_start_distance_m: 1.0,
            ..Default::default()
        };
        let msg = generate_episodes(1, 0, &config).unwrap_err().to_string();
        assert!(msg.contains("max_start_distance_m"), "{msg}");
        let config = EpisodeGeneratorConfig {
            episodes_per_house: 0,
            ..Default::default()
        };
        assert!(config
            .validate()
            .unwrap_err()
            .to_string()
            .contains("episodes_per_house"));
    }

    #[test]
    fn impossible_band_reports_too_few() {
        // Small houses: every house the generator tries (20 for one episode) is generated and
        // searched before it gives up.
        let mut config = EpisodeGeneratorConfig {
            min_start_distance_m: 500.0,
            max_start_distance_m: 600.0,
            ..small_config()
        };
        config.generator.min_rooms = 3;
        config.generator.max_rooms = 3;
        let err = generate_episodes(1, 0, &config).unwrap_err();
        assert!(
            matches!(err, EpisodeGenerationError::TooFew { made: 0, .. }),
            "{err}"
        );
    }
}
