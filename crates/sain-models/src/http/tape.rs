//! Record and replay of model requests: a folder of content-addressed files that makes a
//! run against real model servers reproducible offline, bit for bit, with no server.
//!
//! - **Record** ([`ModelTape::record`]): every request a [`JsonClient`](super::JsonClient)
//!   sends goes to its server as usual; the outcome (the JSON answer, or the error after the
//!   retries) is written to `DIR/<key>.json`, where `<key>` is the SHA-256 of the method, the
//!   URL's path and the request body as canonical JSON. The host and port are not part of
//!   the key, so a tape recorded against `localhost:8000` replays wherever the servers are
//!   configured.
//! - **Replay** ([`ModelTape::replay`]): nothing is sent; each request is answered from its
//!   file, with the recorded try count, so records and cost accounting (calls, retries,
//!   failures, tokens) come out as in the recorded run; measured times (wall time, the
//!   operations' latencies) are the replay's own. A request the tape does not hold is an
//!   [`HttpError::NotInTape`] naming its key and path, and is counted
//!   ([`ModelTape::misses`]), so a caller can refuse to call such a replay identical.
//!
//! The same request may be answered differently over a run (a time-out, then an answer).
//! Each file keeps the distinct outcomes in the order they happened, and replay hands them
//! out in that order, the last one repeating: a deterministic server's file holds one.
//!
//! Files hold the request with long strings (images) replaced by their length and digest,
//! so a tape stays small and readable; the key is computed from the full body.

use std::collections::HashMap;
use std::fmt;
use std::fs;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use serde::{Deserialize, Serialize};
use serde_json::Value;
use sha2::{Digest, Sha256};

use super::cache::canonical_json;
use super::error::HttpError;

/// Version of the file format written by this module.
pub const TAPE_FORMAT: u32 = 1;

/// Strings longer than this (base64 images) are shown in tape files by length and digest.
const SHOWN_STRING_MAX_CHARS: usize = 200;

/// Whether a tape records or replays.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TapeMode {
    /// Requests go to the servers and their outcomes are written.
    Record,
    /// Requests are answered from the files; nothing is sent.
    Replay,
}

/// One outcome of a request, as stored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "result", rename_all = "snake_case")]
pub enum TapedOutcome {
    /// The server's JSON answer.
    Answer {
        /// The parsed body.
        body: Value,
        /// Time from the call to the answer when recorded, retries included, milliseconds.
        latency_ms: f64,
        /// Tries it took.
        attempts: u32,
    },
    /// The error the call ended in, after its retries.
    Error {
        /// The error.
        error: HttpError,
        /// Time the call took when recorded, milliseconds.
        latency_ms: f64,
        /// Tries it took.
        attempts: u32,
    },
}

impl TapedOutcome {
    /// The same result (answer body or error), whatever the timing.
    fn same_result(&self, other: &TapedOutcome) -> bool {
        match (self, other) {
            (Self::Answer { body: a, .. }, Self::Answer { body: b, .. }) => a == b,
            (Self::Error { error: a, .. }, Self::Error { error: b, .. }) => a == b,
            _ => false,
        }
    }

    /// The recorded latency.
    pub fn latency(&self) -> Duration {
        let ms = match self {
            Self::Answer { latency_ms, .. } | Self::Error { latency_ms, .. } => *latency_ms,
        };
        Duration::from_secs_f64(ms.max(0.0) / 1_000.0)
    }
}

/// One tape file: a request and its outcomes in order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TapeFile {
    format: u32,
    method: String,
    /// The URL's path (no scheme, host or port).
    path: String,
    /// The request body, long strings shown by length and digest.
    request: Value,
    outcomes: Vec<TapedOutcome>,
}

/// Why a tape folder cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum TapeError {
    /// The folder could not be created or read.
    #[error("model tape {dir}: {reason}")]
    Folder {
        /// The folder.
        dir: PathBuf,
        /// What went wrong.
        reason: String,
    },
}

struct Entry {
    file: TapeFile,
    /// Replay: outcomes handed out so far.
    served: usize,
}

struct TapeState {
    entries: HashMap<String, Entry>,
    misses: u64,
    first_miss: Option<String>,
    written: u64,
}

struct TapeInner {
    dir: PathBuf,
    mode: TapeMode,
    state: Mutex<TapeState>,
}

/// A tape folder in record or replay mode, shared by clones (every client of a run).
#[derive(Clone)]
pub struct ModelTape {
    inner: Arc<TapeInner>,
}

impl fmt::Debug for ModelTape {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ModelTape")
            .field("dir", &self.inner.dir)
            .field("mode", &self.inner.mode)
            .finish_non_exhaustive()
    }
}

impl ModelTape {
    /// A tape that records into `dir` (created if missing; files already there are kept and
    /// extended, so a run can be recorded in several sittings).
    pub fn record(dir: &Path) -> Result<Self, TapeError> {
        fs::create_dir_all(dir).map_err(|e| TapeError::Folder {
            dir: dir.to_owned(),
            reason: format!("cannot create it: {e}"),
        })?;
        let tape = Self::new(dir, TapeMode::Record);
        tape.load_all()?;
        Ok(tape)
    }

    /// A tape that replays from `dir`, which must exist and hold at least one tape file.
    pub fn replay(dir: &Path) -> Result<Self, TapeError> {
        let tape = Self::new(dir, TapeMode::Replay);
        let files = tape.load_all()?;
        if files == 0 {
            return Err(TapeError::Folder {
                dir: dir.to_owned(),
                reason: "holds no recorded request (was it made with --record-models?)".into(),
            });
        }
        Ok(tape)
    }

    fn new(dir: &Path, mode: TapeMode) -> Self {
        Self {
            inner: Arc::new(TapeInner {
                dir: dir.to_owned(),
                mode,
                state: Mutex::new(TapeState {
                    entries: HashMap::new(),
                    misses: 0,
                    first_miss: None,
                    written: 0,
                }),
            }),
        }
    }

    /// Reads every tape file of the folder; returns how many.
    fn load_all(&self) -> Result<usize, TapeError> {
        let dir = &self.inner.dir;
        let folder_error = |reason: String| TapeError::Folder {
            dir: dir.clone(),
            reason,
        };
        let listing =
            fs::read_dir(dir).map_err(|e| folder_error(format!("cannot read it: {e}")))?;
        let mut state = self.lock();
        for item in listing {
            let path = item
                .map_err(|e| folder_error(format!("cannot list it: {e}")))?
                .path();
            let Some(key) = tape_key_of_file(&path) else {
                continue;
            };
            let text = fs::read_to_string(&path)
                .map_err(|e| folder_error(format!("cannot read {}: {e}", path.display())))?;
            let file: TapeFile = serde_json::from_str(&text)
                .map_err(|e| folder_error(format!("{} is not a tape file: {e}", path.display())))?;
            if file.format != TAPE_FORMAT {
                return Err(folder_error(format!(
                    "{} has format {}, this build reads format {TAPE_FORMAT}",
                    path.display(),
                    file.format
                )));
            }
            state.entries.insert(key, Entry { file, served: 0 });
        }
        Ok(state.entries.len())
    }

    fn lock(&self) -> MutexGuard<'_, TapeState> {
        self.inner
            .state
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// Record or replay.
    pub fn mode(&self) -> TapeMode {
        self.inner.mode
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.inner.dir
    }

    /// Replay: requests the tape did not hold.
    pub fn misses(&self) -> u64 {
        self.lock().misses
    }

    /// Replay: the first request the tape did not hold ("POST /v1/chat/completions, key ...").
    pub fn first_miss(&self) -> Option<String> {
        self.lock().first_miss.clone()
    }

    /// Record: tape files written so far (each new outcome rewrites its file).
    pub fn writes(&self) -> u64 {
        self.lock().written
    }

    /// Distinct requests held.
    pub fn len(&self) -> usize {
        self.lock().entries.len()
    }

    /// True when the tape holds no request.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Replay: the next recorded outcome of `method url body`, or [`HttpError::NotInTape`].
    pub fn answer(&self, method: &str, url: &str, body: &Value) -> Result<TapedOutcome, HttpError> {
        let path = url_path(url);
        let key = tape_key(method, path, body);
        let mut state = self.lock();
        if let Some(entry) = state.entries.get_mut(&key) {
            let last = entry.file.outcomes.len().saturating_sub(1);
            let index = entry.served.min(last);
            entry.served += 1;
            if let Some(outcome) = entry.file.outcomes.get(index) {
                return Ok(outcome.clone());
            }
        }
        state.misses += 1;
        if state.first_miss.is_none() {
            state.first_miss = Some(format!("{method} {path}, key {key}"));
        }
        Err(HttpError::NotInTape {
            dir: self.inner.dir.display().to_string(),
            path: path.to_owned(),
            key,
        })
    }

    /// Record: stores `outcome` of `method url body` (a repeat of the last stored result
    /// is not stored again). Returns the error of writing the file, if any.
    pub fn store(
        &self,
        method: &str,
        url: &str,
        body: &Value,
        outcome: TapedOutcome,
    ) -> Result<(), TapeError> {
        let path = url_path(url);
        let key = tape_key(method, path, body);
        let mut state = self.lock();
        let entry = state.entries.entry(key.clone()).or_insert_with(|| Entry {
            file: TapeFile {
                format: TAPE_FORMAT,
                method: method.to_owned(),
                path: path.to_owned(),
                request: shown_request(body),
                outcomes: Vec::new(),
            },
            served: 0,
        });
        if entry
            .file
            .outcomes
            .last()
            .is_some_and(|last| last.same_result(&outcome))
        {
            return Ok(());
        }
        entry.file.outcomes.push(outcome);
        let text = serde_json::to_string_pretty(&entry.file).map_err(|e| TapeError::Folder {
            dir: self.inner.dir.clone(),
            reason: format!("cannot encode the tape file of {key}: {e}"),
        })?;
        write_atomically(&self.inner.dir, &key, &text)?;
        state.written += 1;
        Ok(())
    }
}

/// `DIR/<key>.json` written through a temporary file and a rename, so a crash leaves either
/// the old file or the new one.
fn write_atomically(dir: &Path, key: &str, text: &str) -> Result<(), TapeError> {
    let target = dir.join(format!("{key}.json"));
    let temp = dir.join(format!(".{key}.json.tmp"));
    let folder_error = |reason: String| TapeError::Folder {
        dir: dir.to_owned(),
        reason,
    };
    fs::write(&temp, text)
        .map_err(|e| folder_error(format!("cannot write {}: {e}", temp.display())))?;
    fs::rename(&temp, &target)
        .map_err(|e| folder_error(format!("cannot write {}: {e}", target.display())))
}

/// The key of a tape file's name (`<64 hex>.json`), or `None` for any other file.
fn tape_key_of_file(path: &Path) -> Option<String> {
    let name = path.file_name()?.to_str()?;
    let key = name.strip_suffix(".json")?;
    (key.len() == 64 && key.bytes().all(|b| b.is_ascii_hexdigit())).then(|| key.to_owned())
}

/// The path of `url` (everything from the first `/` after the host), `/` when it has none.
pub fn url_path(url: &str) -> &str {
    let after_scheme = url.split_once("://").map_or(url, |(_, rest)| rest);
    after_scheme
        .find('/')
        .and_then(|i| after_scheme.get(i..))
        .unwrap_or("/")
}

/// The content address of a request: SHA-256 (hex) of `method path` and the canonical body.
pub fn tape_key(method: &str, path: &str, body: &Value) -> String {
    let mut hasher = Sha256::new();
    hasher.update(method.as_bytes());
    hasher.update(b" ");
    hasher.update(path.as_bytes());
    hasher.update(b"\n");
    hasher.update(canonical_json(body).as_bytes());
    hex(&hasher.finalize())
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// `body` with strings longer than [`SHOWN_STRING_MAX_CHARS`] replaced by
/// `"<N chars, sha256 0123456789abcdef>"`.
fn shown_request(body: &Value) -> Value {
    match body {
        Value::String(s) if s.chars().count() > SHOWN_STRING_MAX_CHARS => {
            let digest = hex(&Sha256::digest(s.as_bytes()));
            let short = digest.get(..16).unwrap_or(&digest);
            Value::String(format!("<{} chars, sha256 {short}>", s.chars().count()))
        }
        Value::Array(items) => Value::Array(items.iter().map(shown_request).collect()),
        Value::Object(map) => Value::Object(
            map.iter()
                .map(|(k, v)| (k.clone(), shown_request(v)))
                .collect(),
        ),
        other => other.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn answer(text: &str) -> TapedOutcome {
        TapedOutcome::Answer {
            body: json!({ "text": text }),
            latency_ms: 12.5,
            attempts: 1,
        }
    }

    #[test]
    fn keys_ignore_host_and_key_order_but_not_the_body() {
        let a = json!({"model": "m", "messages": [1, 2]});
        let b = json!({"messages": [1, 2], "model": "m"});
        let c = json!({"messages": [2, 1], "model": "m"});
        let k = |url, body| tape_key("POST", url_path(url), body);
        assert_eq!(
            k("http://127.0.0.1:8000/v1/chat/completions", &a),
            k("https://gpu-box:9/v1/chat/completions", &b)
        );
        assert_ne!(
            k("http://h/v1/chat/completions", &a),
            k("http://h/v1/chat/completions", &c)
        );
        assert_ne!(k("http://h/gdino", &a), k("http://h/mobile_sam", &a));
        assert_eq!(url_path("http://host:1"), "/");
    }

    #[test]
    fn replay_answers_what_was_recorded_in_order_and_counts_misses() {
        let dir = tempfile::tempdir().unwrap();
        let body = json!({"q": "x".repeat(500)});
        let recorder = ModelTape::record(dir.path()).unwrap();
        let timeout = TapedOutcome::Error {
            error: HttpError::Timeout {
                url: "http://a:1/p".into(),
                phase: "global".into(),
                after_ms: 5,
            },
            latency_ms: 5.0,
            attempts: 3,
        };
        recorder
            .store("POST", "http://a:1/p", &body, timeout.clone())
            .unwrap();
        recorder
            .store("POST", "http://a:1/p", &body, answer("yes"))
            .unwrap();
        // The same answer again is not stored twice.
        recorder
            .store("POST", "http://a:1/p", &body, answer("yes"))
            .unwrap();
        assert_eq!(recorder.writes(), 2);
        // The image-sized string is not in the file, its digest is.
        let file = fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().path())
            .find(|p| tape_key_of_file(p).is_some())
            .unwrap();
        let text = fs::read_to_string(file).unwrap();
        assert!(!text.contains(&"x".repeat(300)) && text.contains("500 chars, sha256"));

        let player = ModelTape::replay(dir.path()).unwrap();
        let at = "http://elsewhere:2/p";
        assert_eq!(player.answer("POST", at, &body).unwrap(), timeout);
        assert_eq!(player.answer("POST", at, &body).unwrap(), answer("yes"));
        assert_eq!(player.answer("POST", at, &body).unwrap(), answer("yes"));
        assert_eq!(player.misses(), 0);
        let miss = player
            .answer("POST", at, &json!({"q": "other"}))
            .unwrap_err();
        assert!(matches!(miss, HttpError::NotInTape { ref path, .. } if path == "/p"));
        assert!(miss.to_string().contains("--record-models"), "{miss}");
        assert_eq!(player.misses(), 1);
        assert!(player.first_miss().unwrap().starts_with("POST /p, key "));
    }

    #[test]
    fn empty_missing_and_corrupt_folders_are_errors_that_name_them() {
        let dir = tempfile::tempdir().unwrap();
        let empty = ModelTape::replay(dir.path()).unwrap_err().to_string();
        assert!(empty.contains("no recorded request"), "{empty}");
        let missing = dir.path().join("nope");
        let err = ModelTape::replay(&missing).unwrap_err().to_string();
        assert!(err.contains("nope") && err.contains("cannot read"), "{err}");
        fs::write(
            dir.path().join(format!("{}.json", "a".repeat(64))),
            "{not json",
        )
        .unwrap();
        let err = ModelTape::replay(dir.path()).unwrap_err().to_string();
        assert!(err.contains("is not a tape file"), "{err}");
        // Other files in the folder are not tape files and are left alone.
        let other = tempfile::tempdir().unwrap();
        fs::write(other.path().join("README.md"), "notes").unwrap();
        assert!(ModelTape::record(other.path()).unwrap().is_empty());
    }
}
