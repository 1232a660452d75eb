//! Episode records: one JSON line per (variant, episode), appended and flushed to disk as each
//! episode finishes, and read back with damage detection.
//!
//! A record file is JSON Lines. A kill can only damage the line being written, which is the
//! last one: [`read_records`] reports such a line (truncated, or not a valid record) as
//! [`RecordScan::damaged_tail`] so that the caller can cut it off
//! ([`truncate_damaged_tail`]) and run that episode again. A damaged line anywhere else is not
//! the trace of a kill and is an error naming `file:line`.

use std::collections::HashSet;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use sain_sim::episode::{read_bounded_line, BoundedLine, Episode};
use sain_sim::world::DialogueTurn;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::report::metrics::{
    EpisodeMetrics, FailureKind, MetricsError, QuestionCounts, SuccessConfig,
};
use crate::run::batch::EpisodeRun;
use crate::run::outcome::score_log;

/// Version of the record schema written by this build.
pub const RECORD_SCHEMA_VERSION: u32 = 1;

/// Questions of one episode by kind, with their total.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordQuestions {
    /// Information questions.
    pub information: u32,
    /// Route questions.
    pub route: u32,
    /// Disambiguation questions.
    pub disambiguation: u32,
    /// All counted questions.
    pub total: u32,
}

impl From<QuestionCounts> for RecordQuestions {
    fn from(q: QuestionCounts) -> Self {
        Self {
            information: q.information,
            route: q.route,
            disambiguation: q.disambiguation,
            total: q.total(),
        }
    }
}

impl From<RecordQuestions> for QuestionCounts {
    fn from(q: RecordQuestions) -> Self {
        Self {
            information: q.information,
            route: q.route,
            disambiguation: q.disambiguation,
        }
    }
}

/// What one (variant, episode) run gave: the metrics and the facts needed to read them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpisodeRecord {
    /// Must equal [`RECORD_SCHEMA_VERSION`].
    pub schema_version: u32,
    /// Variant name.
    pub variant: String,
    /// Episode id.
    pub episode_id: String,
    /// Seed of the episode's house.
    pub house_seed: u64,
    /// Target category name.
    pub target_category: String,
    /// SR: STOP within the success radius.
    pub success: bool,
    /// SPL of the episode, in `[0, 1]`.
    pub spl: f64,
    /// OS: came within the oracle-success radius.
    pub oracle_success: bool,
    /// NE, metres; `null` when the final position could not reach the goal.
    pub ne_m: Option<f64>,
    /// Counted steps.
    pub steps: u32,
    /// Questions by kind.
    pub questions: RecordQuestions,
    /// Failure kind (`null` for a success): `"WD"`, `"Ambig"`, `"Expl"` or `"ST"`.
    pub failure: Option<FailureKind>,
    /// Whether the episode ended by STOP.
    pub called_stop: bool,
    /// Geodesic start distance, metres.
    pub start_distance_m: f64,
    /// Distance walked, metres.
    pub path_length_m: f64,
    /// Steps whose forward motion was blocked.
    pub collisions: u32,
    /// Model calls the agent made (0 for runners without models).
    pub model_calls: u64,
    /// Times the agent's heading fallback replaced the route matcher's choice (0 for runners
    /// without one; absent in records written before it was counted).
    #[serde(default)]
    pub heading_fallbacks: u32,
    /// Wall time of the run, milliseconds (the only field that differs between repeated runs).
    pub wall_ms: u64,
    /// The question/answer pairs.
    pub dialogue: Vec<DialogueTurn>,
    /// Per model operation: calls, failures (each took the operation's fallback), retries,
    /// tokens in and out, latency. Absent in records written before it existed.
    #[serde(default, skip_serializing_if = "ModelCost::is_empty")]
    pub model_cost: ModelCost,
}

/// The model cost of one episode, per operation (see [`sain_models::OperationCost`]).
pub type ModelCost = sain_models::CostSnapshot;

/// Identifies a record: (variant, episode id).
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct RecordKey {
    /// Variant name.
    pub variant: String,
    /// Episode id.
    pub episode_id: String,
}

impl EpisodeRecord {
    /// Scores a run of `variant` on `episode` into a record.
    pub fn from_run(
        variant: &str,
        episode: &Episode,
        run: &EpisodeRun,
        wall_ms: u64,
        config: &SuccessConfig,
    ) -> Result<Self, MetricsError> {
        let scored = score_log(&episode.episode_id, &run.log, config)?;
        let m = scored.metrics;
        Ok(Self {
            schema_version: RECORD_SCHEMA_VERSION,
            variant: variant.to_string(),
            episode_id: episode.episode_id.clone(),
            house_seed: episode.house_seed,
            target_category: episode.target_category.name().to_string(),
            success: m.success,
            spl: m.spl,
            oracle_success: m.oracle_success,
            ne_m: m.ne_m.is_finite().then_some(m.ne_m),
            steps: m.steps,
            questions: m.questions.into(),
            failure: m.failure,
            called_stop: run.log.called_stop,
            start_distance_m: scored.start_distance_m,
            path_length_m: scored.path_length_m,
            collisions: scored.collisions,
            model_calls: run.model_calls,
            heading_fallbacks: run.heading_fallbacks,
            wall_ms,
            dialogue: run.log.dialogue.clone(),
            model_cost: run.model_cost.clone(),
        })
    }

    /// The record's key.
    pub fn key(&self) -> RecordKey {
        RecordKey {
            variant: self.variant.clone(),
            episode_id: self.episode_id.clone(),
        }
    }

    /// The metrics, as the aggregation functions take them (an unreachable NE is `+inf`).
    pub fn metrics(&self) -> EpisodeMetrics {
        EpisodeMetrics {
            success: self.success,
            spl: self.spl,
            oracle_success: self.oracle_success,
            ne_m: self.ne_m.unwrap_or(f64::INFINITY),
            steps: self.steps,
            questions: self.questions.into(),
            failure: self.failure,
        }
    }

    /// Whether two records hold the same result, ignoring the wall time and model latencies.
    pub fn same_result(&self, other: &EpisodeRecord) -> bool {
        self.without_timings() == other.without_timings()
    }

    /// The record with every measured time (wall time, model latencies) set to zero: what
    /// repeated runs of deterministic backends agree on.
    pub fn without_timings(&self) -> EpisodeRecord {
        let mut r = self.clone();
        r.wall_ms = 0;
        let costs = r.model_cost.per_operation.values_mut();
        for cost in costs.chain(r.model_cost.per_question_kind.values_mut()) {
            cost.total_latency_ms = 0.0;
            cost.max_latency_ms = 0.0;
        }
        r
    }

    /// The record as one JSON line, without the newline.
    pub fn to_line(&self) -> Result<String, RecordError> {
        serde_json::to_string(self).map_err(|e| RecordError::Serialize {
            message: e.to_string(),
        })
    }
}

/// Errors of record files; every one names the file, and the line where that applies.
#[derive(Debug, Error)]
pub enum RecordError {
    /// The file could not be opened, read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A line before the last one is not a valid record (not the trace of a kill).
    #[error("{path}:{line}: damaged record (not the last line, so not left by a kill; fix or remove the line by hand): {reason}")]
    DamagedLine {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// A line is longer than [`MAX_RECORD_LINE_BYTES`].
    #[error("{path}:{line}: the line is longer than {max_bytes} bytes (MAX_RECORD_LINE_BYTES); not a records file")]
    LineTooLong {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// The bound.
        max_bytes: usize,
    },
    /// Two lines hold the same (variant, episode).
    #[error("{path}:{line}: duplicate record for variant {variant:?}, episode {episode_id:?} (first at line {first_line})")]
    Duplicate {
        /// The file.
        path: PathBuf,
        /// 1-based line number of the second record.
        line: usize,
        /// 1-based line number of the first record.
        first_line: usize,
        /// Variant.
        variant: String,
        /// Episode id.
        episode_id: String,
    },
    /// A record could not be serialised.
    #[error("cannot serialise a record: {message}")]
    Serialize {
        /// The cause.
        message: String,
    },
    /// The record writer's lock was poisoned by a panicking thread.
    #[error("{path}: the record writer is unusable after a panic in another thread")]
    Poisoned {
        /// The file.
        path: PathBuf,
    },
}

/// A damaged last line: where it starts and why it is damaged.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DamagedTail {
    /// 1-based line number.
    pub line: usize,
    /// Byte offset of the start of the line (the file length after truncation).
    pub offset_bytes: u64,
    /// What is wrong with it.
    pub reason: String,
}

/// The valid records of a file and, if any, its damaged last line.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RecordScan {
    /// The records, in file order.
    pub records: Vec<EpisodeRecord>,
    /// The damaged last line, left by a kill during a write.
    pub damaged_tail: Option<DamagedTail>,
}

/// Parses one line into a record, checking the schema version and the question total.
pub fn parse_record_line(line: &str) -> Result<EpisodeRecord, String> {
    let value: serde_json::Value =
        serde_json::from_str(line).map_err(|e| format!("not valid JSON: {e}"))?;
    match value.get("schema_version").and_then(|v| v.as_u64()) {
        Some(v) if v == u64::from(RECORD_SCHEMA_VERSION) => {}
        Some(v) => {
            return Err(format!(
            "record schema version {v} is not supported (this build reads {RECORD_SCHEMA_VERSION})"
        ))
        }
        None => return Err("field `schema_version` missing or not an integer".into()),
    }
    let record: EpisodeRecord =
        serde_json::from_value(value).map_err(|e| format!("not a record: {e}"))?;
    let q = record.questions;
    let sum = q
        .information
        .checked_add(q.route)
        .and_then(|s| s.checked_add(q.disambiguation));
    if sum != Some(q.total) {
        return Err(format!(
            "questions.total is {} but the kinds sum to {}",
            q.total,
            sum.map_or_else(|| "more than u32::MAX".to_string(), |s| s.to_string())
        ));
    }
    Ok(record)
}

/// The longest line a records file may hold, bytes (a record with its dialogue takes a few
/// KB); a longer line is an error, so that reading a wrong file (a link to `/dev/zero`) fails
/// fast instead of filling memory.
pub const MAX_RECORD_LINE_BYTES: usize = 4 << 20;

/// Reads a record file. A missing file reads as empty. The last line is reported as damaged
/// (not an error) when it lacks its newline or does not parse; any other bad line (a blank one
/// included: the writer never writes one), a line longer than [`MAX_RECORD_LINE_BYTES`] and
/// any duplicate (variant, episode) is an error naming `file:line`.
pub fn read_records(path: &Path) -> Result<RecordScan, RecordError> {
    let io = |source| RecordError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = match File::open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(RecordScan::default()),
        Err(source) => return Err(io(source)),
    };
    let mut reader = std::io::BufReader::new(file);
    let mut scan = RecordScan::default();
    let mut seen: std::collections::HashMap<RecordKey, usize> = Default::default();
    let mut offset = 0u64;
    let mut line_no = 0usize;
    let mut buf = Vec::new();
    // A failure of the previous line, kept until we know whether that line was the last.
    let mut pending: Option<(usize, u64, String)> = None;
    loop {
        line_no += 1;
        let (terminated, bytes_read) =
            match read_bounded_line(&mut reader, MAX_RECORD_LINE_BYTES, &mut buf).map_err(io)? {
                BoundedLine::End => break,
                BoundedLine::TooLong => {
                    return Err(RecordError::LineTooLong {
                        path: path.to_path_buf(),
                        line: line_no,
                        max_bytes: MAX_RECORD_LINE_BYTES,
                    })
                }
                BoundedLine::Line {
                    terminated,
                    bytes_read,
                } => (terminated, bytes_read),
            };
        if let Some((line, _, reason)) = pending.take() {
            // A bad line followed by another one is not the trace of a kill.
            return Err(RecordError::DamagedLine {
                path: path.to_path_buf(),
                line,
                reason,
            });
        }
        let parsed = std::str::from_utf8(&buf)
            .map_err(|e| format!("not UTF-8 (invalid byte at column {})", e.valid_up_to() + 1))
            .and_then(|text| {
                if text.trim().is_empty() {
                    Err("blank line (records are never blank; remove it)".to_string())
                } else {
                    parse_record_line(text)
                }
            })
            .and_then(|record| {
                if terminated {
                    Ok(record)
                } else {
                    Err("the line has no newline: its write was cut off".into())
                }
            });
        match parsed {
            Ok(record) => {
                let key = record.key();
                if let Some(&first_line) = seen.get(&key) {
                    return Err(RecordError::Duplicate {
                        path: path.to_path_buf(),
                        line: line_no,
                        first_line,
                        variant: key.variant,
                        episode_id: key.episode_id,
                    });
                }
                seen.insert(key, line_no);
                scan.records.push(record);
            }
            Err(reason) => pending = Some((line_no, offset, reason)),
        }
        offset += bytes_read as u64;
    }
    if let Some((line, offset_bytes, reason)) = pending {
        scan.damaged_tail = Some(DamagedTail {
            line,
            offset_bytes,
            reason,
        });
    }
    Ok(scan)
}

/// Cuts a damaged last line off the file (its episode is then simply not recorded).
pub fn truncate_damaged_tail(path: &Path, tail: &DamagedTail) -> Result<(), RecordError> {
    let io = |source| RecordError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = OpenOptions::new().write(true).open(path).map_err(io)?;
    file.set_len(tail.offset_bytes).map_err(io)?;
    file.sync_all().map_err(io)
}

/// The keys of a set of records.
pub fn record_keys(records: &[EpisodeRecord]) -> HashSet<RecordKey> {
    records.iter().map(EpisodeRecord::key).collect()
}

/// Appends records to a file, one line each, flushed and synced to disk before `append`
/// returns, from any number of threads.
#[derive(Debug)]
pub struct RecordWriter {
    path: PathBuf,
    file: Mutex<File>,
}

impl RecordWriter {
    /// Opens `path` for appending, creating it if needed.
    pub fn append_to(path: &Path) -> Result<Self, RecordError> {
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(|source| RecordError::Io {
                path: path.to_path_buf(),
                source,
            })?;
        Ok(Self {
            path: path.to_path_buf(),
            file: Mutex::new(file),
        })
    }

    /// The file written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes one record as a line and syncs it.
    pub fn append(&self, record: &EpisodeRecord) -> Result<(), RecordError> {
        let mut line = record.to_line()?;
        line.push('\n');
        let mut file = self.file.lock().map_err(|_| RecordError::Poisoned {
            path: self.path.clone(),
        })?;
        let io = |source| RecordError::Io {
            path: self.path.clone(),
            source,
        };
        file.write_all(line.as_bytes()).map_err(io)?;
        file.flush().map_err(io)?;
        file.sync_data().map_err(io)
    }
}

/// Writes records to a new file (replacing it), in the given order.
pub fn write_records(path: &Path, records: &[EpisodeRecord]) -> Result<(), RecordError> {
    let io = |source| RecordError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut text = String::new();
    for r in records {
        text.push_str(&r.to_line()?);
        text.push('\n');
    }
    std::fs::write(path, text).map_err(io)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::record;

    fn write_lines(path: &Path, records: &[EpisodeRecord]) {
        let w = RecordWriter::append_to(path).unwrap();
        for r in records {
            w.append(r).unwrap();
        }
    }

    #[test]
    fn round_trip_is_exact_including_unreachable_ne() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("records.jsonl");
        let mut unreachable = record("sain-d", "e2", false);
        unreachable.ne_m = None;
        let records = vec![record("sain-d", "e1", true), unreachable];
        write_lines(&path, &records);
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.lines().count(), 2);
        assert!(text.contains("\"ne_m\":null") && text.contains("\"failure\":\"Expl\""));
        let scan = read_records(&path).unwrap();
        assert_eq!(scan.records, records);
        assert_eq!(scan.damaged_tail, None);
        assert_eq!(scan.records[1].metrics().ne_m, f64::INFINITY);
    }

    #[test]
    fn missing_file_reads_as_empty() {
        let scan = read_records(Path::new("/nonexistent/records.jsonl")).unwrap();
        assert!(scan.records.is_empty() && scan.damaged_tail.is_none());
    }

    #[test]
    fn truncated_last_line_is_detected_and_cut_off() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("records.jsonl");
        let records = vec![record("a", "e1", true), record("a", "e2", false)];
        write_lines(&path, &records);
        let full = std::fs::read(&path).unwrap();
        let first_len = full.iter().position(|&b| b == b'\n').unwrap() + 1;
        // A kill in the middle of the second write.
        std::fs::write(&path, &full[..first_len + 30]).unwrap();
        let scan = read_records(&path).unwrap();
        assert_eq!(scan.records, records[..1]);
        let tail = scan.damaged_tail.clone().unwrap();
        assert_eq!(tail.line, 2);
        assert_eq!(tail.offset_bytes, first_len as u64);
        truncate_damaged_tail(&path, &tail).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), &full[..first_len]);
        let again = read_records(&path).unwrap();
        assert_eq!(again.records, records[..1]);
        assert_eq!(again.damaged_tail, None);
        // Appending after the cut gives a clean file again.
        write_lines(&path, &records[1..]);
        assert_eq!(read_records(&path).unwrap().records, records);
    }

    #[test]
    fn a_complete_json_without_newline_is_still_a_damaged_tail() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("records.jsonl");
        let line = record("a", "e1", true).to_line().unwrap();
        std::fs::write(&path, &line).unwrap();
        let scan = read_records(&path).unwrap();
        assert!(scan.records.is_empty());
        assert!(scan.damaged_tail.unwrap().reason.contains("newline"));
    }

    #[test]
    fn an_unparseable_terminated_last_line_is_a_damaged_tail() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("records.jsonl");
        let good = record("a", "e1", true).to_line().unwrap();
        std::fs::write(&path, format!("{good}\n{{\"schema_version\":1,\"vari\n")).unwrap();
        let scan = read_records(&path).unwrap();
        assert_eq!(scan.records.len(), 1);
        assert_eq!(scan.damaged_tail.unwrap().line, 2);
    }

    #[test]
    fn damage_in_the_middle_is_an_error_naming_file_and_line() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("records.jsonl");
        let a = record("a", "e1", true).to_line().unwrap();
        let c = record("a", "e3", true).to_line().unwrap();
        std::fs::write(&path, format!("{a}\n{}\n{c}\n", &a[..40])).unwrap();
        let err = read_records(&path).unwrap_err();
        let msg = err.to_string();
        assert!(
            matches!(err, RecordError::DamagedLine { line: 2, .. }),
            "{msg}"
        );
        assert!(msg.contains("records.jsonl:2"), "{msg}");
    }

    #[test]
    fn duplicates_and_bad_totals_are_rejected() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("records.jsonl");
        write_lines(&path, &[record("a", "e1", true), record("a", "e1", false)]);
        let msg = read_records(&path).unwrap_err().to_string();
        assert!(
            msg.contains(":2") && msg.contains("duplicate") && msg.contains("line 1"),
            "{msg}"
        );

        let bad_total = record("a", "e1", true)
            .to_line()
            .unwrap()
            .replace("\"total\":3", "\"total\":4");
        assert!(parse_record_line(&bad_total).unwrap_err().contains("total"));
        let other_version = record("a", "e1", true)
            .to_line()
            .unwrap()
            .replace("\"schema_version\":1", "\"schema_version\":7");
        assert!(parse_record_line(&other_version).unwrap_err().contains("7"));
    }

    #[test]
    fn blank_lines_are_damage_and_long_lines_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("records.jsonl");
        let a = record("a", "e1", true).to_line().unwrap();
        let b = record("a", "e2", true).to_line().unwrap();
        std::fs::write(&path, format!("{a}\n\n{b}\n")).unwrap();
        let msg = read_records(&path).unwrap_err().to_string();
        assert!(
            msg.contains("records.jsonl:2") && msg.contains("blank"),
            "{msg}"
        );
        std::fs::write(&path, vec![b'{'; MAX_RECORD_LINE_BYTES + 1]).unwrap();
        assert!(matches!(
            read_records(&path),
            Err(RecordError::LineTooLong { line: 1, .. })
        ));
    }

    #[cfg(unix)]
    #[test]
    fn a_link_to_dev_zero_fails_fast() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("records.jsonl");
        std::os::unix::fs::symlink("/dev/zero", &path).unwrap();
        let started = std::time::Instant::now();
        assert!(matches!(
            read_records(&path),
            Err(RecordError::LineTooLong { .. })
        ));
        assert!(started.elapsed().as_secs() < 5);
    }

    #[test]
    fn same_result_ignores_only_wall_time() {
        let a = record("a", "e1", true);
        let mut b = a.clone();
        b.wall_ms = 99_999;
        assert!(a.same_result(&b));
        b.steps += 1;
        assert!(!a.same_result(&b));
    }

    #[test]
    fn writer_appends_from_many_threads_without_interleaving() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("records.jsonl");
        let writer = RecordWriter::append_to(&path).unwrap();
        std::thread::scope(|s| {
            for t in 0..4 {
                let writer = &writer;
                s.spawn(move || {
                    for i in 0..10 {
                        writer
                            .append(&record(&format!("v{t}"), &format!("e{i}"), true))
                            .unwrap();
                    }
                });
            }
        });
        let scan = read_records(&path).unwrap();
        assert_eq!(scan.records.len(), 40);
        assert_eq!(record_keys(&scan.records).len(), 40);
    }
}
