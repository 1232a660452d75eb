//! Merging the records of several run folders (the shards of one run, or runs of other
//! variants on the same episodes) into one.
//!
//! Every folder must have been made with the same episodes and settings. The merged variant
//! list is the union in order of first appearance. A (variant, episode) recorded in several
//! folders must hold the same result (wall time aside), else the merge is refused.

use std::collections::HashMap;
use std::path::PathBuf;

use sain_sim::episode::Episode;
use thiserror::Error;

use crate::store::manifest::RunManifest;
use crate::store::records::{EpisodeRecord, RecordKey};
use crate::store::run_folder::{RunFolder, RunFolderError};

/// Why folders cannot be merged.
#[derive(Debug, Error)]
pub enum MergeError {
    /// No folder was given.
    #[error("nothing to merge: name at least one run folder")]
    NoInput,
    /// A folder could not be read, or its manifest does not match the first one's.
    #[error(transparent)]
    Folder(#[from] RunFolderError),
    /// Two folders hold different results for the same (variant, episode).
    #[error("variant {variant:?}, episode {episode_id:?} has different results in {first} and {second}; these runs cannot be merged")]
    Disagree {
        /// Variant.
        variant: String,
        /// Episode id.
        episode_id: String,
        /// One folder.
        first: PathBuf,
        /// The other.
        second: PathBuf,
    },
}

/// The result of a merge.
#[derive(Debug, Clone, PartialEq)]
pub struct MergedRun {
    /// The merged manifest (no shard; variants united).
    pub manifest: RunManifest,
    /// The episodes (of the first folder; all are equal).
    pub episodes: Vec<Episode>,
    /// The records in canonical order (variant order, then episode order).
    pub records: Vec<EpisodeRecord>,
    /// Records found in more than one folder with the same result (kept once).
    pub duplicates: usize,
}

/// Merges run folders.
pub fn merge_runs(folders: &[RunFolder]) -> Result<MergedRun, MergeError> {
    let first = folders.first().ok_or(MergeError::NoInput)?;
    let mut manifest = first.read_manifest()?;
    let episodes = first.read_episodes()?;
    let mut variants: Vec<String> = Vec::new();
    let mut by_key: HashMap<RecordKey, (EpisodeRecord, PathBuf)> = HashMap::new();
    let mut duplicates = 0;
    let mut same_preset = true;
    for folder in folders {
        let other = folder.read_manifest()?;
        manifest
            .check_same_work(&other, &folder.manifest_path())
            .map_err(RunFolderError::from)?;
        same_preset &= other.preset == manifest.preset;
        for v in &other.variants {
            if !variants.contains(v) {
                variants.push(v.clone());
            }
        }
        let records = folder.read_records_strict()?;
        crate::store::run_folder::check_belongs(
            &folder.records_path(),
            &records,
            &other.variants,
            &episodes,
        )?;
        for record in records {
            let key = record.key();
            match by_key.get(&key) {
                Some((existing, _)) if existing.same_result(&record) => duplicates += 1,
                Some((_, path)) => {
                    return Err(MergeError::Disagree {
                        variant: key.variant,
                        episode_id: key.episode_id,
                        first: path.clone(),
                        second: folder.records_path(),
                    })
                }
                None => {
                    by_key.insert(key, (record, folder.records_path()));
                }
            }
        }
    }
    let records = canonical_order(
        by_key.into_values().map(|(r, _)| r).collect(),
        &variants,
        &episodes,
    );
    manifest.variants = variants;
    manifest.shard = None;
    if !same_preset {
        manifest.preset = None;
    }
    Ok(MergedRun {
        manifest,
        episodes,
        records,
        duplicates,
    })
}

/// Sorts records by variant (in `variants` order) then episode (in `episodes` order); records
/// of unknown variants or episodes go last, by key.
pub fn canonical_order(
    mut records: Vec<EpisodeRecord>,
    variants: &[String],
    episodes: &[Episode],
) -> Vec<EpisodeRecord> {
    let v_pos: HashMap<&str, usize> = variants
        .iter()
        .enumerate()
        .map(|(i, v)| (v.as_str(), i))
        .collect();
    let e_pos: HashMap<&str, usize> = episodes
        .iter()
        .enumerate()
        .map(|(i, e)| (e.episode_id.as_str(), i))
        .collect();
    records.sort_by_cached_key(|r| {
        (
            v_pos.get(r.variant.as_str()).copied().unwrap_or(usize::MAX),
            e_pos
                .get(r.episode_id.as_str())
                .copied()
                .unwrap_or(usize::MAX),
            r.key(),
        )
    });
    records
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::shard::Shard;
    use crate::store::records::RecordWriter;
    use crate::test_support::{fake_episode, record};

    fn folder(
        root: &std::path::Path,
        name: &str,
        variants: &[&str],
        shard: Option<Shard>,
        settings: u32,
        records: &[EpisodeRecord],
    ) -> RunFolder {
        let episodes: Vec<Episode> = (0..4)
            .map(|i| fake_episode(&format!("e{i}"), 4.0))
            .collect();
        let variants: Vec<String> = variants.iter().map(|v| v.to_string()).collect();
        let manifest = RunManifest::new(
            None,
            "test",
            &episodes,
            &variants,
            shard,
            serde_json::json!({ "s": settings }),
        )
        .unwrap();
        let f = RunFolder::new(&root.join(name));
        f.prepare(&manifest, &episodes, false).unwrap();
        let w = RecordWriter::append_to(&f.records_path()).unwrap();
        for r in records {
            w.append(r).unwrap();
        }
        f
    }

    #[test]
    fn shards_merge_into_the_whole_run_in_canonical_order() {
        let dir = tempfile::tempdir().unwrap();
        let a = folder(
            dir.path(),
            "s1",
            &["x", "y"],
            Shard::new(1, 2).ok(),
            0,
            &[
                record("y", "e2", true),
                record("x", "e0", true),
                record("x", "e2", false),
            ],
        );
        let mut dup = record("x", "e0", true);
        dup.wall_ms = 5;
        let b = folder(
            dir.path(),
            "s2",
            &["x", "y"],
            Shard::new(2, 2).ok(),
            0,
            &[record("x", "e1", true), record("y", "e0", false), dup],
        );
        let merged = merge_runs(&[a, b]).unwrap();
        let keys: Vec<(String, String)> = merged
            .records
            .iter()
            .map(|r| (r.variant.clone(), r.episode_id.clone()))
            .collect();
        let expect = [
            ("x", "e0"),
            ("x", "e1"),
            ("x", "e2"),
            ("y", "e0"),
            ("y", "e2"),
        ];
        assert_eq!(
            keys,
            expect.map(|(v, e)| (v.to_string(), e.to_string())).to_vec()
        );
        assert_eq!(merged.duplicates, 1);
        assert_eq!(merged.manifest.shard, None);
        assert_eq!(merged.manifest.variants, ["x", "y"]);
        assert_eq!(merged.episodes.len(), 4);
    }

    #[test]
    fn variant_lists_are_united() {
        let dir = tempfile::tempdir().unwrap();
        let a = folder(dir.path(), "a", &["x"], None, 0, &[record("x", "e0", true)]);
        let b = folder(
            dir.path(),
            "b",
            &["z", "x"],
            None,
            0,
            &[record("z", "e0", true)],
        );
        let merged = merge_runs(&[a, b]).unwrap();
        assert_eq!(merged.manifest.variants, ["x", "z"]);
        assert_eq!(merged.records.len(), 2);
    }

    #[test]
    fn disagreeing_duplicates_and_other_settings_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let a = folder(dir.path(), "a", &["x"], None, 0, &[record("x", "e0", true)]);
        let b = folder(
            dir.path(),
            "b",
            &["x"],
            None,
            0,
            &[record("x", "e0", false)],
        );
        let msg = merge_runs(&[a.clone(), b]).unwrap_err().to_string();
        assert!(
            msg.contains("different results") && msg.contains("e0"),
            "{msg}"
        );
        let c = folder(dir.path(), "c", &["x"], None, 1, &[]);
        let msg = merge_runs(&[a, c]).unwrap_err().to_string();
        assert!(
            msg.contains("settings") && msg.contains("c/manifest.json"),
            "{msg}"
        );
        assert!(matches!(merge_runs(&[]), Err(MergeError::NoInput)));
    }
}
