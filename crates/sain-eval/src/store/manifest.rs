//! The manifest of a run folder: which episodes, variants, shard and settings made its records,
//! so that `--resume` and `merge` can refuse records made under other settings.

use std::path::{Path, PathBuf};

use sain_sim::episode::Episode;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::config::preset::TablePreset;
use crate::run::shard::Shard;

/// Version of the manifest schema written by this build.
pub const MANIFEST_SCHEMA_VERSION: u32 = 1;

/// The largest manifest file read, bytes (one takes a few KB).
pub const MAX_MANIFEST_BYTES: u64 = 16 << 20;

/// The episode set of a run.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpisodeSetInfo {
    /// Where the episodes came from (`set:main`, `file:<path>`), for readers; not compared.
    pub source: String,
    /// Episodes in the run (after `--limit`).
    pub count: usize,
    /// [`fingerprint_json`] of the episode list: equal fingerprints, equal episodes.
    pub fingerprint: String,
}

/// What made a run folder's records.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunManifest {
    /// Must equal [`MANIFEST_SCHEMA_VERSION`].
    pub schema_version: u32,
    /// The table layout of the reports (`None`: a plain list of variants).
    pub preset: Option<TablePreset>,
    /// The episode set.
    pub episodes: EpisodeSetInfo,
    /// The variants, in report order.
    pub variants: Vec<String>,
    /// The shard of the work this folder holds (`None`: all of it).
    pub shard: Option<Shard>,
    /// [`fingerprint_json`] of `settings`.
    pub settings_fingerprint: String,
    /// Every setting that can change a record (world, models, success thresholds), as JSON.
    pub settings: serde_json::Value,
}

/// Manifest errors; each names the file.
#[derive(Debug, Error)]
pub enum ManifestError {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is not a valid manifest.
    #[error("{path}: not a valid run manifest: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The manifest or settings could not be serialised.
    #[error("cannot serialise the run manifest: {message}")]
    Serialize {
        /// The cause.
        message: String,
    },
    /// Two manifests disagree on a setting that changes records.
    #[error("{path}: made with other settings: {field} is {recorded} there but {now} here")]
    Mismatch {
        /// The manifest file of the existing run.
        path: PathBuf,
        /// The setting.
        field: &'static str,
        /// Its value in the existing run.
        recorded: String,
        /// Its value now.
        now: String,
    },
}

/// FNV-1a (64 bit) of a value's JSON serialisation, as 16 hex digits.
pub fn fingerprint_json<T: Serialize + ?Sized>(value: &T) -> Result<String, ManifestError> {
    let bytes = serde_json::to_vec(value).map_err(|e| ManifestError::Serialize {
        message: e.to_string(),
    })?;
    Ok(fnv1a_hex(&bytes))
}

/// FNV-1a (64 bit) of bytes, as 16 hex digits.
pub fn fnv1a_hex(bytes: &[u8]) -> String {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        hash ^= u64::from(*b);
        hash = hash.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{hash:016x}")
}

impl RunManifest {
    /// The manifest of a run of `variants` on `episodes` (from `source`) with `settings`.
    pub fn new(
        preset: Option<TablePreset>,
        source: &str,
        episodes: &[Episode],
        variants: &[String],
        shard: Option<Shard>,
        settings: serde_json::Value,
    ) -> Result<Self, ManifestError> {
        Ok(Self {
            schema_version: MANIFEST_SCHEMA_VERSION,
            preset,
            episodes: EpisodeSetInfo {
                source: source.to_string(),
                count: episodes.len(),
                fingerprint: fingerprint_json(episodes)?,
            },
            variants: variants.to_vec(),
            shard,
            settings_fingerprint: fingerprint_json(&settings)?,
            settings,
        })
    }

    /// Reads a manifest file.
    pub fn read(path: &Path) -> Result<Self, ManifestError> {
        let io = |source| ManifestError::Io {
            path: path.to_path_buf(),
            source,
        };
        let file = std::fs::File::open(path).map_err(io)?;
        let mut text = String::new();
        std::io::Read::read_to_string(
            &mut std::io::Read::take(file, MAX_MANIFEST_BYTES + 1),
            &mut text,
        )
        .map_err(io)?;
        if text.len() as u64 > MAX_MANIFEST_BYTES {
            return Err(ManifestError::Invalid {
                path: path.to_path_buf(),
                message: format!(
                    "longer than {MAX_MANIFEST_BYTES} bytes (MAX_MANIFEST_BYTES); not a run manifest"
                ),
            });
        }
        let manifest: RunManifest =
            serde_json::from_str(&text).map_err(|e| ManifestError::Invalid {
                path: path.to_path_buf(),
                message: e.to_string(),
            })?;
        if manifest.schema_version != MANIFEST_SCHEMA_VERSION {
            return Err(ManifestError::Invalid {
                path: path.to_path_buf(),
                message: format!(
                    "schema version {} is not supported (this build reads {MANIFEST_SCHEMA_VERSION})",
                    manifest.schema_version
                ),
            });
        }
        Ok(manifest)
    }

    /// Writes the manifest as pretty JSON.
    pub fn write(&self, path: &Path) -> Result<(), ManifestError> {
        let text = serde_json::to_string_pretty(self).map_err(|e| ManifestError::Serialize {
            message: e.to_string(),
        })?;
        // Written beside and renamed over, so that a kill mid-write never leaves a cut
        // manifest (the rename is atomic).
        let io = |source| ManifestError::Io {
            path: path.to_path_buf(),
            source,
        };
        let mut temp = path.as_os_str().to_owned();
        temp.push(".tmp");
        let temp = PathBuf::from(temp);
        std::fs::write(&temp, text + "\n").map_err(io)?;
        std::fs::rename(&temp, path).map_err(io)
    }

    /// Checks that `now` may add records to the run of this manifest (read from `path`): same
    /// episodes, variants, shard and settings. The source and preset may differ.
    pub fn check_resume(&self, now: &RunManifest, path: &Path) -> Result<(), ManifestError> {
        self.check_same_work(now, path)?;
        if self.variants != now.variants {
            return Err(self.mismatch(path, "variants", &self.variants, &now.variants));
        }
        if self.shard != now.shard {
            let show = |s: &Option<Shard>| s.map_or_else(|| "none".to_string(), |s| s.to_string());
            return Err(ManifestError::Mismatch {
                path: path.to_path_buf(),
                field: "shard",
                recorded: show(&self.shard),
                now: show(&now.shard),
            });
        }
        Ok(())
    }

    /// Checks that the records of `other` can be merged with this run's (read from `path`):
    /// same episodes and settings; variants and shards may differ.
    pub fn check_same_work(&self, other: &RunManifest, path: &Path) -> Result<(), ManifestError> {
        if self.episodes.fingerprint != other.episodes.fingerprint
            || self.episodes.count != other.episodes.count
        {
            return Err(ManifestError::Mismatch {
                path: path.to_path_buf(),
                field: "episodes",
                recorded: format!(
                    "{} episodes from {} (fingerprint {})",
                    self.episodes.count, self.episodes.source, self.episodes.fingerprint
                ),
                now: format!(
                    "{} episodes from {} (fingerprint {})",
                    other.episodes.count, other.episodes.source, other.episodes.fingerprint
                ),
            });
        }
        if self.settings_fingerprint != other.settings_fingerprint {
            return Err(ManifestError::Mismatch {
                path: path.to_path_buf(),
                field: "settings (world, models or success thresholds)",
                recorded: format!("fingerprint {}", self.settings_fingerprint),
                now: format!("fingerprint {}", other.settings_fingerprint),
            });
        }
        Ok(())
    }

    fn mismatch(
        &self,
        path: &Path,
        field: &'static str,
        recorded: &[String],
        now: &[String],
    ) -> ManifestError {
        ManifestError::Mismatch {
            path: path.to_path_buf(),
            field,
            recorded: format!("[{}]", recorded.join(", ")),
            now: format!("[{}]", now.join(", ")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::fake_episode;

    fn manifest(ids: &[&str], variants: &[&str], shard: Option<Shard>, world: u32) -> RunManifest {
        let episodes: Vec<Episode> = ids.iter().map(|id| fake_episode(id, 4.0)).collect();
        let variants: Vec<String> = variants.iter().map(|v| v.to_string()).collect();
        RunManifest::new(
            Some(TablePreset::Main),
            "set:ci",
            &episodes,
            &variants,
            shard,
            serde_json::json!({ "world": { "max_steps": world } }),
        )
        .unwrap()
    }

    #[test]
    fn fnv_matches_known_values() {
        assert_eq!(fnv1a_hex(b""), "cbf29ce484222325");
        assert_eq!(fnv1a_hex(b"a"), "af63dc4c8601ec8c");
    }

    #[test]
    fn write_read_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("manifest.json");
        let m = manifest(&["e1", "e2"], &["expert"], Shard::new(2, 3).ok(), 500);
        m.write(&path).unwrap();
        assert_eq!(RunManifest::read(&path).unwrap(), m);
        std::fs::write(&path, "{}").unwrap();
        let msg = RunManifest::read(&path).unwrap_err().to_string();
        assert!(
            msg.contains("manifest.json") && msg.contains("not a valid"),
            "{msg}"
        );
    }

    #[test]
    fn resume_accepts_the_same_run_and_names_what_differs() {
        let p = Path::new("run/manifest.json");
        let base = manifest(&["e1", "e2"], &["a", "b"], None, 500);
        let mut other_source = base.clone();
        other_source.episodes.source = "file:run/episodes.jsonl".into();
        base.check_resume(&other_source, p).unwrap();

        let field = |now: &RunManifest| match base.check_resume(now, p) {
            Err(ManifestError::Mismatch { field, .. }) => field,
            other => panic!("expected a mismatch, got {other:?}"),
        };
        assert_eq!(
            field(&manifest(&["e1"], &["a", "b"], None, 500)),
            "episodes"
        );
        assert_eq!(
            field(&manifest(&["e1", "e3"], &["a", "b"], None, 500)),
            "episodes"
        );
        assert_eq!(
            field(&manifest(&["e1", "e2"], &["b", "a"], None, 500)),
            "variants"
        );
        assert_eq!(
            field(&manifest(
                &["e1", "e2"],
                &["a", "b"],
                Shard::new(1, 2).ok(),
                500
            )),
            "shard"
        );
        assert!(field(&manifest(&["e1", "e2"], &["a", "b"], None, 400)).starts_with("settings"));
        let msg = base
            .check_resume(&manifest(&["e1", "e2"], &["a"], None, 500), p)
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("run/manifest.json") && msg.contains("[a, b]"),
            "{msg}"
        );
    }

    #[test]
    fn merge_check_ignores_variants_and_shards() {
        let p = Path::new("m.json");
        let a = manifest(&["e1"], &["a"], Shard::new(1, 2).ok(), 500);
        let b = manifest(&["e1"], &["b"], Shard::new(2, 2).ok(), 500);
        a.check_same_work(&b, p).unwrap();
        assert!(a
            .check_same_work(&manifest(&["e1"], &["a"], None, 1), p)
            .is_err());
    }
}
