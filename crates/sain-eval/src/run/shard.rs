//! Work items of a run and their deterministic split into shards (`--shard k/n`) so that a
//! cluster job array can share one run (`--shard auto` reads the task's shard from the
//! scheduler: [`crate::run::shard_env`]).

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Deserializer, Serialize, Serializer};
use thiserror::Error;

/// One unit of work: a variant (index into the run's variant list) on an episode (index into
/// the run's episode list).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct WorkItem {
    /// Index of the variant.
    pub variant: usize,
    /// Index of the episode.
    pub episode: usize,
}

/// All work of a run in its canonical order: variant-major, then episode order.
pub fn work_items(variants: usize, episodes: usize) -> Vec<WorkItem> {
    (0..variants)
        .flat_map(|variant| (0..episodes).map(move |episode| WorkItem { variant, episode }))
        .collect()
}

/// Shard `index` of `count` (1-based, `1 <= index <= count`), written `k/n`.
///
/// Shard `k/n` takes the items whose position in the canonical order is `k - 1` modulo `n`:
/// the `n` shards partition the work exactly, each gets every variant in near-equal parts, and
/// the split depends on nothing but the run's variant and episode lists.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Shard {
    index: usize,
    count: usize,
}

/// Why a shard specification is not valid.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ShardError {
    /// Not of the form `k/n` with two positive integers.
    #[error("bad shard {given:?}: expected k/n with whole numbers, e.g. 2/4 (or, on the command line, auto)")]
    Syntax {
        /// The text given.
        given: String,
    },
    /// `k` is 0 or larger than `n`.
    #[error("bad shard {index}/{count}: k must be between 1 and n (shards are numbered from 1)")]
    OutOfRange {
        /// `k`.
        index: usize,
        /// `n`.
        count: usize,
    },
}

impl Shard {
    /// Shard `index` of `count`, 1-based.
    pub fn new(index: usize, count: usize) -> Result<Self, ShardError> {
        if count == 0 || index == 0 || index > count {
            return Err(ShardError::OutOfRange { index, count });
        }
        Ok(Self { index, count })
    }

    /// `k`, 1-based.
    pub fn index(&self) -> usize {
        self.index
    }

    /// `n`.
    pub fn count(&self) -> usize {
        self.count
    }

    /// Whether the item at `position` of the canonical order belongs to this shard.
    pub fn contains(&self, position: usize) -> bool {
        position % self.count == self.index - 1
    }

    /// The items of this shard, keeping their order.
    pub fn select(&self, items: &[WorkItem]) -> Vec<WorkItem> {
        items
            .iter()
            .enumerate()
            .filter(|(position, _)| self.contains(*position))
            .map(|(_, item)| *item)
            .collect()
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = ShardError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let syntax = || ShardError::Syntax { given: s.into() };
        let (k, n) = s.trim().split_once('/').ok_or_else(syntax)?;
        let k = k.trim().parse::<usize>().map_err(|_| syntax())?;
        let n = n.trim().parse::<usize>().map_err(|_| syntax())?;
        Shard::new(k, n)
    }
}

impl Serialize for Shard {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for Shard {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let text = String::deserialize(deserializer)?;
        text.parse().map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_prints_k_of_n() {
        let s: Shard = "2/4".parse().unwrap();
        assert_eq!((s.index(), s.count()), (2, 4));
        assert_eq!(s.to_string(), "2/4");
        assert_eq!(
            " 1 / 1 ".parse::<Shard>().unwrap(),
            Shard::new(1, 1).unwrap()
        );
        let json = serde_json::to_string(&s).unwrap();
        assert_eq!(json, "\"2/4\"");
        assert_eq!(serde_json::from_str::<Shard>(&json).unwrap(), s);
    }

    #[test]
    fn bad_shards_are_errors() {
        for bad in ["", "2", "a/4", "2/b", "2/4/1", "-1/4"] {
            assert!(
                matches!(bad.parse::<Shard>(), Err(ShardError::Syntax { .. })),
                "{bad}"
            );
        }
        for bad in ["0/4", "5/4", "1/0"] {
            assert!(
                matches!(bad.parse::<Shard>(), Err(ShardError::OutOfRange { .. })),
                "{bad}"
            );
        }
        assert!(serde_json::from_str::<Shard>("\"3/2\"").is_err());
    }

    #[test]
    fn work_items_are_variant_major() {
        let items = work_items(2, 3);
        assert_eq!(items.len(), 6);
        assert_eq!(
            items[0],
            WorkItem {
                variant: 0,
                episode: 0
            }
        );
        assert_eq!(
            items[2],
            WorkItem {
                variant: 0,
                episode: 2
            }
        );
        assert_eq!(
            items[3],
            WorkItem {
                variant: 1,
                episode: 0
            }
        );
        assert!(work_items(0, 5).is_empty());
    }

    #[test]
    fn shards_partition_the_work_exactly() {
        for (variants, episodes) in [(1, 1), (3, 7), (5, 20), (2, 0)] {
            let items = work_items(variants, episodes);
            for n in 1..=6 {
                let mut seen: Vec<WorkItem> = Vec::new();
                let mut sizes = Vec::new();
                for k in 1..=n {
                    let part = Shard::new(k, n).unwrap().select(&items);
                    sizes.push(part.len());
                    seen.extend(part);
                }
                seen.sort();
                assert_eq!(seen, items, "{variants}x{episodes} in {n} shards");
                let (min, max) = (sizes.iter().min(), sizes.iter().max());
                assert!(max.unwrap() - min.unwrap() <= 1, "balanced: {sizes:?}");
            }
        }
    }

    #[test]
    fn each_shard_gets_every_variant() {
        let items = work_items(3, 10);
        for k in 1..=4 {
            let part = Shard::new(k, 4).unwrap().select(&items);
            for v in 0..3 {
                assert!(part.iter().any(|i| i.variant == v), "shard {k} variant {v}");
            }
        }
    }
}
