//! The built-in evaluation sets: fixed, seeded episode sets generated on the fly, so that the
//! benchmark needs no download.
//!
//! - `main`: 500 episodes, 10 per house, over at least 50 houses (the size of the public
//!   IIGN split).
//! - `ci`: 20 episodes, 5 per house, over at least 4 houses: a quick set for tests and CI.
//!
//! Both use the default episode generator with a fixed seed; a run writes the episodes it used
//! into its folder so that it can be reproduced from the folder alone.

use std::fmt;
use std::str::FromStr;

use sain_sim::episode::generate::EpisodeGenerationError;
use sain_sim::episode::{generate_episodes, Episode, EpisodeGeneratorConfig};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// A built-in episode set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EvalSet {
    /// 500 episodes over at least 50 houses.
    Main,
    /// 20 episodes over at least 4 houses.
    Ci,
}

/// A set name that is not built in.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("unknown episode set {name:?}; expected main or ci")]
pub struct UnknownEvalSet {
    /// The name given.
    pub name: String,
}

impl EvalSet {
    /// Both sets.
    pub const ALL: [EvalSet; 2] = [EvalSet::Main, EvalSet::Ci];

    /// The set's name.
    pub fn name(self) -> &'static str {
        match self {
            EvalSet::Main => "main",
            EvalSet::Ci => "ci",
        }
    }

    /// Episodes in the set.
    pub fn episode_count(self) -> usize {
        match self {
            EvalSet::Main => 500,
            EvalSet::Ci => 20,
        }
    }

    /// Episodes drawn from each house.
    pub fn episodes_per_house(self) -> usize {
        match self {
            EvalSet::Main => 10,
            EvalSet::Ci => 5,
        }
    }

    /// The generator seed.
    pub fn seed(self) -> u64 {
        match self {
            EvalSet::Main => 2026,
            EvalSet::Ci => 7,
        }
    }

    /// The generator settings: the defaults with this set's episodes per house.
    pub fn generator_config(self) -> EpisodeGeneratorConfig {
        EpisodeGeneratorConfig {
            episodes_per_house: self.episodes_per_house(),
            ..EpisodeGeneratorConfig::default()
        }
    }

    /// Generates the set (the same episodes on every call and machine).
    pub fn episodes(self) -> Result<Vec<Episode>, EpisodeGenerationError> {
        generate_episodes(self.episode_count(), self.seed(), &self.generator_config())
    }
}

impl fmt::Display for EvalSet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for EvalSet {
    type Err = UnknownEvalSet;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        EvalSet::ALL
            .into_iter()
            .find(|set| set.name() == s)
            .ok_or_else(|| UnknownEvalSet { name: s.into() })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for set in EvalSet::ALL {
            assert_eq!(set.name().parse::<EvalSet>(), Ok(set));
        }
        assert!("full"
            .parse::<EvalSet>()
            .unwrap_err()
            .to_string()
            .contains("full"));
    }

    #[test]
    fn sizes_give_enough_houses() {
        for set in EvalSet::ALL {
            let min_houses = set.episode_count().div_ceil(set.episodes_per_house());
            assert!(min_houses >= if set == EvalSet::Main { 50 } else { 4 });
        }
    }

    #[test]
    fn ci_set_is_fixed_and_spans_several_houses() {
        let a = EvalSet::Ci.episodes().unwrap();
        let b = EvalSet::Ci.episodes().unwrap();
        assert_eq!(a, b);
        assert_eq!(a.len(), 20);
        let houses: std::collections::BTreeSet<u64> = a.iter().map(|e| e.house_seed).collect();
        assert!(houses.len() >= 4, "{} houses", houses.len());
        let ids: std::collections::BTreeSet<&str> =
            a.iter().map(|e| e.episode_id.as_str()).collect();
        assert_eq!(ids.len(), 20);
    }
}
