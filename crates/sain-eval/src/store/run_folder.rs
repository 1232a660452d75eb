//! A run folder: its files, and the rules for starting or resuming a run in it.
//!
//! Files: `manifest.json` ([`RunManifest`]), `episodes.jsonl` (the episodes used, so the run
//! can be reproduced from the folder), `records.jsonl` (one line per finished (variant,
//! episode)), and the reports `report.md`, `report.csv`, `report.json`, `budget_plot.png`.
//!
//! Rules: every writer first takes the folder's exclusive lock ([`RunLock`]), so two
//! processes never write one folder. Without `resume`, a folder whose records file is not empty is refused (results are
//! never overwritten). With `resume`, the folder's manifest must match the new run's
//! ([`RunManifest::check_resume`]); a damaged last record line (left by a kill) is cut off and
//! reported, so that its episode is run again. Resuming a folder without a manifest (missing,
//! empty, or not a run folder) is refused, and so is a record of a variant or episode that is
//! not in the run.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use sain_sim::episode::{read_episodes, write_episodes, Episode, EpisodeFileError};
use thiserror::Error;

use crate::config::preset::TablePreset;
use crate::report::plot::{points_from_report, write_plot, PlotError, PlotSpec};
use crate::report::tables::Report;
use crate::run::shard::WorkItem;
use crate::store::manifest::{ManifestError, RunManifest};
use crate::store::records::{
    read_records, truncate_damaged_tail, DamagedTail, EpisodeRecord, RecordError, RecordKey,
};
use crate::store::run_lock::{RunLock, RunLockError};

/// Manifest file name.
pub const MANIFEST_FILE: &str = "manifest.json";
/// Records file name.
pub const RECORDS_FILE: &str = "records.jsonl";
/// Episodes file name.
pub const EPISODES_FILE: &str = "episodes.jsonl";
/// Markdown report file name.
pub const REPORT_MD_FILE: &str = "report.md";
/// CSV report file name.
pub const REPORT_CSV_FILE: &str = "report.csv";
/// JSON report file name.
pub const REPORT_JSON_FILE: &str = "report.json";
/// Plot file name.
pub const PLOT_FILE: &str = "budget_plot.png";
/// The browsable report (tables, plot, every episode).
pub const REPORT_HTML_FILE: &str = "report.html";

/// Errors of run folders.
#[derive(Debug, Error)]
pub enum RunFolderError {
    /// A file or folder could not be created, read or written.
    #[error("{path}: {source}")]
    Io {
        /// The path.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The folder already holds records and `resume` was not asked for.
    #[error("{path} already holds {records} record(s); pass --resume to continue that run, or choose another --out folder (results are never overwritten)")]
    NotEmpty {
        /// The records file.
        path: PathBuf,
        /// Records found (a damaged last line counts as one).
        records: usize,
    },
    /// Records exist but no manifest says what made them.
    #[error("{path} is missing, so the records beside it cannot be resumed safely; choose another --out folder")]
    NoManifest {
        /// The missing manifest.
        path: PathBuf,
    },
    /// `--resume` was asked for a folder that holds no run.
    #[error(
        "{dir} holds no run to resume (no {MANIFEST_FILE}); drop --resume to start a new run there"
    )]
    NothingToResume {
        /// The folder.
        dir: PathBuf,
    },
    /// A folder given to read (merge) is not a run folder.
    #[error("{dir} is not a run folder ({why})")]
    NotARunFolder {
        /// The folder.
        dir: PathBuf,
        /// What is missing.
        why: String,
    },
    /// A record names a variant or an episode that is not in the run.
    #[error("{path}:{line}: the record of variant {variant:?}, episode {episode_id:?} does not belong to this run (its {what} is not in {MANIFEST_FILE}); remove the line or use the folder it came from")]
    ForeignRecord {
        /// The records file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// Variant.
        variant: String,
        /// Episode id.
        episode_id: String,
        /// `variant` or `episode`.
        what: &'static str,
    },
    /// The folder is locked by another process, or cannot be locked.
    #[error(transparent)]
    Lock(#[from] RunLockError),
    /// A manifest problem (including settings that differ on resume).
    #[error(transparent)]
    Manifest(#[from] ManifestError),
    /// A records problem.
    #[error(transparent)]
    Records(#[from] RecordError),
    /// An episodes file problem.
    #[error(transparent)]
    Episodes(#[from] EpisodeFileError),
    /// The plot could not be written.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// The last record line is damaged where no repair is allowed (merge inputs).
    #[error("{path}:{line}: damaged last record ({reason}); run `sain eval --resume` in that folder first")]
    DamagedTail {
        /// The records file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// The report could not be serialised.
    #[error("cannot serialise the report: {0}")]
    Report(String),
}

/// What [`RunFolder::prepare`] found, and the folder's lock (held until this is dropped).
#[derive(Debug)]
pub struct PreparedRun {
    /// The folder's exclusive lock; keep it while writing.
    pub lock: RunLock,
    /// The records already in the folder (empty for a new run).
    pub records: Vec<EpisodeRecord>,
    /// The damaged last line that was cut off, if any.
    pub repaired_tail: Option<DamagedTail>,
}

/// A run folder.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunFolder {
    dir: PathBuf,
}

impl RunFolder {
    /// The folder at `dir` (nothing is touched yet).
    pub fn new(dir: &Path) -> Self {
        Self {
            dir: dir.to_path_buf(),
        }
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// `manifest.json`.
    pub fn manifest_path(&self) -> PathBuf {
        self.dir.join(MANIFEST_FILE)
    }

    /// `records.jsonl`.
    pub fn records_path(&self) -> PathBuf {
        self.dir.join(RECORDS_FILE)
    }

    /// `episodes.jsonl`.
    pub fn episodes_path(&self) -> PathBuf {
        self.dir.join(EPISODES_FILE)
    }

    /// Creates the folder (if needed) for a run of `manifest` on `episodes`, applying the
    /// rules of the module docs, and writes the manifest and the episodes file.
    pub fn prepare(
        &self,
        manifest: &RunManifest,
        episodes: &[Episode],
        resume: bool,
    ) -> Result<PreparedRun, RunFolderError> {
        std::fs::create_dir_all(&self.dir).map_err(|source| RunFolderError::Io {
            path: self.dir.clone(),
            source,
        })?;
        let lock = RunLock::acquire(&self.dir)?;
        let records_path = self.records_path();
        let scan = read_records(&records_path)?;
        let found = scan.records.len() + usize::from(scan.damaged_tail.is_some());
        let manifest_path = self.manifest_path();
        if resume && found == 0 && !manifest_path.exists() {
            return Err(RunFolderError::NothingToResume {
                dir: self.dir.clone(),
            });
        }
        if !resume && found > 0 {
            return Err(RunFolderError::NotEmpty {
                path: records_path,
                records: found,
            });
        }
        if resume && found > 0 {
            if !manifest_path.exists() {
                return Err(RunFolderError::NoManifest {
                    path: manifest_path,
                });
            }
            RunManifest::read(&manifest_path)?.check_resume(manifest, &manifest_path)?;
        }
        check_belongs(&records_path, &scan.records, &manifest.variants, episodes)?;
        if let Some(tail) = &scan.damaged_tail {
            truncate_damaged_tail(&records_path, tail)?;
        }
        manifest.write(&manifest_path)?;
        // Beside and renamed over, like the manifest: a kill never leaves a cut episodes file.
        let episodes_path = self.episodes_path();
        let temp = self.dir.join(format!("{EPISODES_FILE}.tmp"));
        write_episodes(&temp, episodes)?;
        std::fs::rename(&temp, &episodes_path).map_err(|source| RunFolderError::Io {
            path: episodes_path,
            source,
        })?;
        Ok(PreparedRun {
            lock,
            records: scan.records,
            repaired_tail: scan.damaged_tail,
        })
    }

    /// Reads the manifest; a missing folder or manifest is [`RunFolderError::NotARunFolder`].
    pub fn read_manifest(&self) -> Result<RunManifest, RunFolderError> {
        if !self.dir.is_dir() {
            return Err(RunFolderError::NotARunFolder {
                dir: self.dir.clone(),
                why: "no such folder".into(),
            });
        }
        let path = self.manifest_path();
        if !path.exists() {
            return Err(RunFolderError::NotARunFolder {
                dir: self.dir.clone(),
                why: format!("it has no {MANIFEST_FILE}"),
            });
        }
        Ok(RunManifest::read(&path)?)
    }

    /// Reads the episodes file.
    pub fn read_episodes(&self) -> Result<Vec<Episode>, RunFolderError> {
        Ok(read_episodes(&self.episodes_path())?)
    }

    /// Reads the records, refusing a damaged last line (for merging finished runs).
    pub fn read_records_strict(&self) -> Result<Vec<EpisodeRecord>, RunFolderError> {
        let path = self.records_path();
        let scan = read_records(&path)?;
        if let Some(tail) = scan.damaged_tail {
            return Err(RunFolderError::DamagedTail {
                path,
                line: tail.line,
                reason: tail.reason,
            });
        }
        Ok(scan.records)
    }

    /// Reads the records as they are (a damaged last line is left out).
    pub fn read_records(&self) -> Result<Vec<EpisodeRecord>, RunFolderError> {
        Ok(read_records(&self.records_path())?.records)
    }

    /// Writes `report.md`, `report.csv`, `report.json`, `budget_plot.png` and `report.html`;
    /// returns their paths.
    pub fn write_reports(&self, report: &Report) -> Result<Vec<PathBuf>, RunFolderError> {
        // Each report is written beside and renamed over: a failed write (a full disk) leaves
        // the previous report whole, never an empty one.
        let write = |name: &str, text: &str| -> Result<PathBuf, RunFolderError> {
            let path = self.dir.join(name);
            let temp = self.dir.join(format!("{name}.tmp"));
            let io = |source| RunFolderError::Io {
                path: path.clone(),
                source,
            };
            if let Err(e) = std::fs::write(&temp, text) {
                let _ = std::fs::remove_file(&temp);
                return Err(io(e));
            }
            std::fs::rename(&temp, &path).map_err(io)?;
            Ok(path)
        };
        let json = report
            .json()
            .map_err(|e| RunFolderError::Report(e.to_string()))?;
        let mut paths = vec![
            write(REPORT_MD_FILE, &report.markdown())?,
            write(REPORT_CSV_FILE, &report.csv())?,
            write(REPORT_JSON_FILE, &(json + "\n"))?,
        ];
        let plot_path = self.dir.join(PLOT_FILE);
        let title = match report.preset {
            Some(TablePreset::Budget | TablePreset::Failures) => {
                "SR and SPL against the question budget (Avg Q)".to_string()
            }
            Some(p) => format!("SR and SPL against Avg Q ({p} preset)"),
            None => "SR and SPL against Avg Q".to_string(),
        };
        let spec = PlotSpec {
            title,
            ..PlotSpec::default()
        };
        write_plot(&plot_path, &points_from_report(report), &spec)?;
        paths.push(plot_path);
        let records = self.read_records()?;
        let html = crate::report::report_html::report_html_of_folder(report, &records, &self.dir);
        paths.push(write(REPORT_HTML_FILE, &html)?);
        Ok(paths)
    }
}

/// Checks that every record (record `i` is on line `i + 1`: the reader allows no blank line)
/// names one of `variants` and one of `episodes`.
pub fn check_belongs(
    path: &Path,
    records: &[EpisodeRecord],
    variants: &[String],
    episodes: &[Episode],
) -> Result<(), RunFolderError> {
    let ids: HashSet<&str> = episodes.iter().map(|e| e.episode_id.as_str()).collect();
    for (i, r) in records.iter().enumerate() {
        let what = if !variants.contains(&r.variant) {
            "variant"
        } else if !ids.contains(r.episode_id.as_str()) {
            "episode"
        } else {
            continue;
        };
        return Err(RunFolderError::ForeignRecord {
            path: path.to_path_buf(),
            line: i + 1,
            variant: r.variant.clone(),
            episode_id: r.episode_id.clone(),
            what,
        });
    }
    Ok(())
}

/// The items of `items` that have no record in `done`, in order.
pub fn pending_items(
    items: &[WorkItem],
    variants: &[String],
    episodes: &[Episode],
    done: &HashSet<RecordKey>,
) -> Vec<WorkItem> {
    items
        .iter()
        .filter(
            |item| match (variants.get(item.variant), episodes.get(item.episode)) {
                (Some(variant), Some(episode)) => !done.contains(&RecordKey {
                    variant: variant.clone(),
                    episode_id: episode.episode_id.clone(),
                }),
                _ => false,
            },
        )
        .copied()
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::shard::work_items;
    use crate::store::records::{record_keys, RecordWriter};
    use crate::test_support::{fake_episode, record};

    fn setup(variants: &[&str], n: usize) -> (Vec<Episode>, Vec<String>, RunManifest) {
        let episodes: Vec<Episode> = (0..n)
            .map(|i| fake_episode(&format!("e{i}"), 4.0))
            .collect();
        let variants: Vec<String> = variants.iter().map(|v| v.to_string()).collect();
        let manifest = RunManifest::new(
            None,
            "test",
            &episodes,
            &variants,
            None,
            serde_json::json!({}),
        )
        .unwrap();
        (episodes, variants, manifest)
    }

    #[test]
    fn a_new_folder_gets_manifest_and_episodes() {
        let dir = tempfile::tempdir().unwrap();
        let folder = RunFolder::new(&dir.path().join("run"));
        let (episodes, _, manifest) = setup(&["a"], 3);
        let prepared = folder.prepare(&manifest, &episodes, false).unwrap();
        assert!(prepared.records.is_empty());
        assert_eq!(folder.read_manifest().unwrap(), manifest);
        assert_eq!(folder.read_episodes().unwrap(), episodes);
    }

    #[test]
    fn existing_records_need_resume_and_matching_settings() {
        let dir = tempfile::tempdir().unwrap();
        let folder = RunFolder::new(dir.path());
        let (episodes, _, manifest) = setup(&["a"], 3);
        folder.prepare(&manifest, &episodes, false).unwrap();
        RecordWriter::append_to(&folder.records_path())
            .unwrap()
            .append(&record("a", "e0", true))
            .unwrap();
        let msg = folder
            .prepare(&manifest, &episodes, false)
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("--resume") && msg.contains("another --out"),
            "{msg}"
        );
        let (_, _, other) = setup(&["a", "b"], 3);
        let msg = folder
            .prepare(&other, &episodes, true)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("variants"), "{msg}");
        let prepared = folder.prepare(&manifest, &episodes, true).unwrap();
        assert_eq!(prepared.records.len(), 1);
        // The records were kept.
        assert_eq!(folder.read_records().unwrap().len(), 1);
    }

    #[test]
    fn resume_cuts_a_damaged_tail_and_skips_done_pairs() {
        let dir = tempfile::tempdir().unwrap();
        let folder = RunFolder::new(dir.path());
        let (episodes, variants, manifest) = setup(&["a", "b"], 3);
        folder.prepare(&manifest, &episodes, false).unwrap();
        let writer = RecordWriter::append_to(&folder.records_path()).unwrap();
        writer.append(&record("a", "e0", true)).unwrap();
        writer.append(&record("b", "e2", false)).unwrap();
        drop(writer);
        let mut bytes = std::fs::read(folder.records_path()).unwrap();
        let half = record("a", "e1", true).to_line().unwrap();
        bytes.extend_from_slice(&half.as_bytes()[..half.len() / 2]);
        std::fs::write(folder.records_path(), &bytes).unwrap();
        assert!(folder.read_records_strict().is_err());

        let prepared = folder.prepare(&manifest, &episodes, true).unwrap();
        assert_eq!(prepared.repaired_tail.unwrap().line, 3);
        let done = record_keys(&prepared.records);
        let pending = pending_items(&work_items(2, 3), &variants, &episodes, &done);
        let names: Vec<(usize, usize)> = pending.iter().map(|i| (i.variant, i.episode)).collect();
        assert_eq!(names, [(0, 1), (0, 2), (1, 0), (1, 1)]);
        assert_eq!(folder.read_records_strict().unwrap().len(), 2);
    }

    #[test]
    fn resume_without_manifest_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let folder = RunFolder::new(dir.path());
        let (episodes, _, manifest) = setup(&["a"], 1);
        RecordWriter::append_to(&folder.records_path())
            .unwrap()
            .append(&record("a", "e0", true))
            .unwrap();
        assert!(matches!(
            folder.prepare(&manifest, &episodes, true),
            Err(RunFolderError::NoManifest { .. })
        ));
    }

    #[test]
    fn resume_of_a_missing_or_empty_folder_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let (episodes, _, manifest) = setup(&["a"], 1);
        for folder in [dir.path().join("missing"), dir.path().to_path_buf()] {
            let err = RunFolder::new(&folder)
                .prepare(&manifest, &episodes, true)
                .unwrap_err();
            assert!(
                matches!(err, RunFolderError::NothingToResume { .. }),
                "{err}"
            );
            assert!(err.to_string().contains("drop --resume"), "{err}");
        }
    }

    #[test]
    fn a_second_writer_is_refused_while_the_first_holds_the_folder() {
        let dir = tempfile::tempdir().unwrap();
        let folder = RunFolder::new(dir.path());
        let (episodes, _, manifest) = setup(&["a"], 1);
        let first = folder.prepare(&manifest, &episodes, false).unwrap();
        let msg = folder
            .prepare(&manifest, &episodes, true)
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("in use") && msg.contains(&format!("pid {}", std::process::id())),
            "{msg}"
        );
        drop(first);
        folder.prepare(&manifest, &episodes, true).unwrap();
    }

    #[test]
    fn records_of_another_run_are_refused_on_resume() {
        let dir = tempfile::tempdir().unwrap();
        let folder = RunFolder::new(dir.path());
        let (episodes, _, manifest) = setup(&["a"], 2);
        drop(folder.prepare(&manifest, &episodes, false).unwrap());
        let w = RecordWriter::append_to(&folder.records_path()).unwrap();
        w.append(&record("a", "e0", true)).unwrap();
        w.append(&record("a", "e9", true)).unwrap();
        drop(w);
        let msg = folder
            .prepare(&manifest, &episodes, true)
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("records.jsonl:2") && msg.contains("e9") && msg.contains("episode"),
            "{msg}"
        );
    }

    #[test]
    fn reports_are_written() {
        let dir = tempfile::tempdir().unwrap();
        let folder = RunFolder::new(dir.path());
        let records = vec![record("a", "e0", true), record("a", "e1", false)];
        let report = crate::report::tables::build_report(
            &records,
            &["a".to_string()],
            &["e0".to_string(), "e1".to_string()],
            None,
            &crate::report::tables::ReportOptions::default(),
        );
        let paths = folder.write_reports(&report).unwrap();
        assert_eq!(paths.len(), 5);
        assert!(paths.contains(&dir.path().join(REPORT_HTML_FILE)));
        for p in &paths {
            assert!(std::fs::metadata(p).unwrap().len() > 0, "{}", p.display());
        }
        let md = std::fs::read_to_string(dir.path().join(REPORT_MD_FILE)).unwrap();
        assert!(md.contains("| a | 50.0 |"), "{md}");
    }
}
