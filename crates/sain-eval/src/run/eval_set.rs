//! The built-in evaluation sets: fixed, seeded episode sets generated on the fly, so that the
//! benchmark needs no download.
//!
//! - `main`: 500 episodes, 10 per house, over at least 50 houses (the size of the public
//!   IIGN split).
//! - `ci`: 20 episodes, 5 per house, over at least 4 houses: a quick set for tests and CI.
//!
//! Both use the default episode generator with a fixed seed; a run writes the episodes it used
//! into its folder so that it can be reproduced from the folder alone.
//!
//! Generating the main set takes tens of seconds (houses in parallel), so [`EvalSet::episodes`]
//! keeps a copy in a cache directory ([`default_cache_dir`]), keyed by a fingerprint of the
//! set, the generator settings and the crate version, and checked on every load against a
//! freshly generated first house (see [`EvalSet::episodes_cached`]).

use std::fmt;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::str::FromStr;

use sain_sim::episode::generate::{episodes_for_house, house_seed, EpisodeGenerationError};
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

    /// The set's episodes (the same on every call and machine): from the cache in
    /// [`default_cache_dir`] when a valid copy is there, otherwise generated and cached.
    pub fn episodes(self) -> Result<Vec<Episode>, EpisodeGenerationError> {
        self.episodes_cached(default_cache_dir().as_deref())
    }

    /// Generates the set without any cache.
    pub fn generate(self) -> Result<Vec<Episode>, EpisodeGenerationError> {
        generate_episodes(self.episode_count(), self.seed(), &self.generator_config())
    }

    /// The set's episodes, read from `cache_dir` when it holds a copy with this set's
    /// [`EvalSet::cache_key`] whose first house's episodes equal freshly generated ones (so a
    /// changed generator is noticed even without a version change); otherwise generated and
    /// written there. A missing, unreadable or unwritable cache only costs the generation;
    /// `None` never caches.
    pub fn episodes_cached(
        self,
        cache_dir: Option<&Path>,
    ) -> Result<Vec<Episode>, EpisodeGenerationError> {
        let Some(dir) = cache_dir else {
            return self.generate();
        };
        let path = dir.join(format!("{}-{}.jsonl", self.name(), self.cache_key()));
        if let Some(episodes) = read_cache(&path) {
            if episodes.len() == self.episode_count() && self.first_house_matches(&episodes)? {
                return Ok(episodes);
            }
        }
        let episodes = self.generate()?;
        // Best effort: a failed write leaves no partial file behind (write, then rename).
        let _ = write_cache(dir, &path, &episodes);
        Ok(episodes)
    }

    /// Fingerprint of everything the set's episodes depend on besides the generator code:
    /// the set, its seed and size, the generator settings and the crate version (FNV-1a, 64
    /// bit, hex).
    pub fn cache_key(self) -> String {
        let settings = serde_json::to_string(&self.generator_config()).unwrap_or_default();
        let text = format!(
            "{}|{}|{}|{}|{settings}",
            self.name(),
            self.seed(),
            self.episode_count(),
            env!("CARGO_PKG_VERSION")
        );
        let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
        for b in text.bytes() {
            hash ^= u64::from(b);
            hash = hash.wrapping_mul(0x0100_0000_01b3);
        }
        format!("{hash:016x}")
    }

    /// Whether the first house's episodes in `episodes` are the ones the generator makes now.
    fn first_house_matches(self, episodes: &[Episode]) -> Result<bool, EpisodeGenerationError> {
        let config = self.generator_config();
        let fresh = episodes_for_house(
            0,
            house_seed(self.seed(), 0),
            config.episodes_per_house,
            &config,
        )?;
        let n = fresh.len().min(episodes.len());
        Ok(n > 0 && episodes.get(..n) == fresh.get(..n))
    }
}

/// The episode cache directory: `$SAIN_CACHE_DIR`, else `$XDG_CACHE_HOME/sain/episodes`, else
/// `$HOME/.cache/sain/episodes`; `None` when none is set or `SAIN_CACHE_DIR` is empty.
pub fn default_cache_dir() -> Option<PathBuf> {
    if let Some(dir) = std::env::var_os("SAIN_CACHE_DIR") {
        return (!dir.is_empty()).then(|| PathBuf::from(dir));
    }
    let base = std::env::var_os("XDG_CACHE_HOME")
        .filter(|d| !d.is_empty())
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))?;
    Some(base.join("sain").join("episodes"))
}

fn read_cache(path: &Path) -> Option<Vec<Episode>> {
    let file = std::fs::File::open(path).ok()?;
    BufReader::new(file)
        .lines()
        .map(|line| serde_json::from_str(&line.ok()?).ok())
        .collect()
}

fn write_cache(dir: &Path, path: &Path, episodes: &[Episode]) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    {
        let mut out = BufWriter::new(std::fs::File::create(&tmp)?);
        for e in episodes {
            serde_json::to_writer(&mut out, e)?;
            out.write_all(b"\n")?;
        }
        out.flush()?;
    }
    std::fs::rename(&tmp, path)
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
    fn cache_returns_the_generated_set_and_rejects_a_stale_copy() {
        let dir = tempfile::tempdir().unwrap();
        let fresh = EvalSet::Ci.generate().unwrap();
        let first = EvalSet::Ci.episodes_cached(Some(dir.path())).unwrap();
        assert_eq!(first, fresh);
        let path = dir
            .path()
            .join(format!("ci-{}.jsonl", EvalSet::Ci.cache_key()));
        assert!(path.is_file());
        assert_eq!(
            EvalSet::Ci.episodes_cached(Some(dir.path())).unwrap(),
            fresh
        );
        // A cached copy that the generator would not make again is regenerated.
        let mut stale = fresh.clone();
        stale[0].start_yaw_rad += 0.5;
        let text: String = stale
            .iter()
            .map(|e| serde_json::to_string(e).unwrap() + "\n")
            .collect();
        std::fs::write(&path, text).unwrap();
        assert_eq!(
            EvalSet::Ci.episodes_cached(Some(dir.path())).unwrap(),
            fresh
        );
        std::fs::write(&path, "not json\n").unwrap();
        assert_eq!(
            EvalSet::Ci.episodes_cached(Some(dir.path())).unwrap(),
            fresh
        );
        assert_ne!(EvalSet::Ci.cache_key(), EvalSet::Main.cache_key());
    }

    #[test]
    fn ci_set_is_fixed_and_spans_several_houses() {
        let a = EvalSet::Ci.generate().unwrap();
        let b = EvalSet::Ci.generate().unwrap();
        assert_eq!(a, b);
        assert_eq!(a.len(), 20);
        let houses: std::collections::BTreeSet<u64> = a.iter().map(|e| e.house_seed).collect();
        assert!(houses.len() >= 4, "{} houses", houses.len());
        let ids: std::collections::BTreeSet<&str> =
            a.iter().map(|e| e.episode_id.as_str()).collect();
        assert_eq!(ids.len(), 20);
    }
}
