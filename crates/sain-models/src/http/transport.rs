//! An HTTP JSON client over `ureq` 3: timeouts, retries with seeded jittered backoff, a
//! concurrency limit shared by clones, a cache of identical requests, and an API key
//! read from an environment variable.
//!
//! Every request is a JSON `POST`. Retried: connection failures, timeouts, HTTP 429 and
//! 5xx. Not retried: other 4xx, malformed JSON (the server answered; asking again would
//! give the same). A `Retry-After: <seconds>` header lengthens the wait before the next
//! try, up to the backoff's maximum. Only successful (2xx, valid JSON) responses are cached.
//!
//! Connections are kept alive: a client and its clones share one `ureq` agent, whose pool
//! keeps up to `max_concurrent_requests` idle connections to the server for the next requests.
//!
//! The API key never appears in `Debug` output, in errors or in logs; it is only written
//! into the `Authorization: Bearer ...` header.
//!
//! This is the one place of the crate that reads the wall clock (`Instant`, for the
//! latency it reports) and sleeps (between retries): it is I/O, not model logic.

use std::fmt;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::backoff::BackoffConfig;
use super::cache::{request_key, ResponseCache};
use super::error::{excerpt, HttpError};
use super::semaphore::Semaphore;
use super::tape::{ModelTape, TapeMode, TapedOutcome};

/// Settings shared by every HTTP client of the crate (the server address is separate).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TransportConfig {
    /// Time allowed to open the TCP connection, milliseconds.
    pub connect_timeout_ms: u64,
    /// Time allowed for one whole try (connect, send, wait, read), milliseconds.
    pub total_timeout_ms: u64,
    /// Retries and their waits.
    pub backoff: BackoffConfig,
    /// Requests in flight at once, over this client and all its clones (at least 1).
    pub max_concurrent_requests: usize,
    /// Responses kept for identical requests; 0 turns the cache off.
    pub cache_capacity: usize,
    /// Name of the environment variable holding the API key, sent as a Bearer token.
    /// `None`: no `Authorization` header (local servers usually need none).
    pub api_key_env: Option<String>,
    /// Seed of the RNG that draws the backoff jitter.
    pub retry_seed: u64,
    /// Largest response body accepted, bytes.
    pub max_response_bytes: u64,
    /// Honour `HTTP_PROXY`/`ALL_PROXY`/`NO_PROXY` from the environment. Off by default, so
    /// requests to local model servers never detour through a proxy.
    pub use_env_proxy: bool,
}

impl Default for TransportConfig {
    fn default() -> Self {
        Self {
            connect_timeout_ms: 2_000,
            total_timeout_ms: 120_000,
            backoff: BackoffConfig::default(),
            max_concurrent_requests: 4,
            cache_capacity: 256,
            api_key_env: None,
            retry_seed: 0,
            max_response_bytes: 32 * 1024 * 1024,
            use_env_proxy: false,
        }
    }
}

impl TransportConfig {
    /// Checks timeouts, limits and the backoff.
    pub fn validate(&self) -> Result<(), HttpError> {
        if self.connect_timeout_ms == 0 || self.total_timeout_ms == 0 {
            return Err(HttpError::InvalidConfig("timeouts must be positive".into()));
        }
        if self.max_concurrent_requests == 0 {
            return Err(HttpError::InvalidConfig(
                "max_concurrent_requests must be at least 1".into(),
            ));
        }
        if self.max_response_bytes == 0 {
            return Err(HttpError::InvalidConfig(
                "max_response_bytes must be positive".into(),
            ));
        }
        if let Some(var) = &self.api_key_env {
            if var.trim().is_empty() {
                return Err(HttpError::InvalidConfig("api_key_env is empty".into()));
            }
        }
        self.backoff.validate().map_err(HttpError::InvalidConfig)
    }
}

/// An API key. Its `Debug` output is redacted and it has no `Display` or `Serialize`.
#[derive(Clone, PartialEq, Eq)]
pub struct ApiKey(String);

impl ApiKey {
    /// Reads the key from the environment variable `var`.
    pub fn from_env(var: &str) -> Result<Self, HttpError> {
        match std::env::var(var) {
            Ok(value) if !value.trim().is_empty() => Ok(Self(value.trim().to_owned())),
            _ => Err(HttpError::MissingApiKey {
                var: var.to_owned(),
            }),
        }
    }

    fn bearer(&self) -> String {
        format!("Bearer {}", self.0)
    }

    /// `text` with every occurrence of the key replaced by [`REDACTED`].
    ///
    /// Servers that echo the request (headers included) in an error body would otherwise put
    /// the key into error messages, logs and records.
    pub fn redact(&self, text: &str) -> String {
        if self.0.is_empty() {
            return text.to_owned();
        }
        text.replace(&self.0, REDACTED)
    }
}

/// What a redacted secret is replaced with in every message.
pub const REDACTED: &str = "<redacted>";

impl fmt::Debug for ApiKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("ApiKey(<redacted>)")
    }
}

/// A successful JSON response.
#[derive(Debug, Clone, PartialEq)]
pub struct JsonReply {
    /// The parsed body.
    pub body: Value,
    /// Time from the call to the answer, retries and waits included.
    pub latency: Duration,
    /// Tries sent to the server (0 when answered from the cache).
    pub attempts: u32,
    /// True when the answer came from the cache.
    pub cached: bool,
}

/// Counters of one client and its clones.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct TransportStats {
    /// Calls of [`JsonClient::post_json`].
    pub calls: u64,
    /// Tries sent over the network.
    pub attempts: u64,
    /// Calls answered from the cache.
    pub cache_hits: u64,
    /// Calls that ended in an error.
    pub failures: u64,
}

/// An HTTP JSON client for one server; clones share permits, cache, RNG and counters.
#[derive(Clone)]
pub struct JsonClient {
    base_url: String,
    agent: ureq::Agent,
    config: TransportConfig,
    api_key: Option<ApiKey>,
    semaphore: Semaphore,
    cache: ResponseCache,
    rng: Arc<Mutex<ChaCha8Rng>>,
    stats: Arc<Mutex<TransportStats>>,
    tape: Option<ModelTape>,
}

impl fmt::Debug for JsonClient {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("JsonClient")
            .field("base_url", &self.base_url)
            .field("config", &self.config)
            .field("api_key", &self.api_key)
            .field("tape", &self.tape)
            .finish_non_exhaustive()
    }
}

thread_local! {
    /// Set while [`bypassing_cache`] runs on this thread.
    static CACHE_BYPASS: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Runs `f` with this thread's requests skipping the cache lookup (their replies still
/// replace the cached entry), so that a retry of an unusable answer asks the server again.
pub fn bypassing_cache<T>(f: impl FnOnce() -> T) -> T {
    let before = CACHE_BYPASS.with(|b| b.replace(true));
    let out = f();
    CACHE_BYPASS.with(|b| b.set(before));
    out
}

/// Joins a base URL and a path with exactly one slash (an empty path keeps the base).
pub fn join_url(base_url: &str, path: &str) -> String {
    let base = base_url.trim_end_matches('/');
    let path = path.trim_start_matches('/');
    if path.is_empty() {
        base.to_owned()
    } else {
        format!("{base}/{path}")
    }
}

/// Checks that `url` is an absolute http(s) URL with a host.
pub fn validate_url(url: &str) -> Result<(), HttpError> {
    let rest = url
        .strip_prefix("http://")
        .or_else(|| url.strip_prefix("https://"))
        .ok_or_else(|| {
            HttpError::InvalidConfig(format!("URL {url:?} must start with http:// or https://"))
        })?;
    if rest.is_empty() || rest.starts_with('/') {
        return Err(HttpError::InvalidConfig(format!("URL {url:?} has no host")));
    }
    Ok(())
}

fn map_ureq_error(url: &str, error: ureq::Error, config: &TransportConfig) -> HttpError {
    match error {
        ureq::Error::Timeout(phase) => HttpError::Timeout {
            url: url.to_owned(),
            phase: format!("{phase:?}").to_lowercase(),
            after_ms: if matches!(phase, ureq::Timeout::Connect) {
                config.connect_timeout_ms
            } else {
                config.total_timeout_ms
            },
        },
        ureq::Error::Io(io)
            if matches!(
                io.kind(),
                std::io::ErrorKind::TimedOut | std::io::ErrorKind::WouldBlock
            ) =>
        {
            HttpError::Timeout {
                url: url.to_owned(),
                phase: "io".into(),
                after_ms: config.total_timeout_ms,
            }
        }
        ureq::Error::Io(io) => HttpError::Unreachable {
            url: url.to_owned(),
            reason: io.to_string(),
        },
        ureq::Error::ConnectionFailed => HttpError::Unreachable {
            url: url.to_owned(),
            reason: "connection failed".into(),
        },
        ureq::Error::HostNotFound => HttpError::Unreachable {
            url: url.to_owned(),
            reason: "host not found".into(),
        },
        ureq::Error::StatusCode(status) => HttpError::Status {
            url: url.to_owned(),
            status,
            body_excerpt: String::new(),
        },
        ureq::Error::BadUri(reason) => {
            HttpError::InvalidConfig(format!("bad URL {url:?}: {reason}"))
        }
        ureq::Error::BodyExceedsLimit(limit) => HttpError::MalformedResponse {
            url: url.to_owned(),
            reason: format!("response body exceeds {limit} bytes"),
        },
        other => HttpError::MalformedResponse {
            url: url.to_owned(),
            reason: other.to_string(),
        },
    }
}

impl JsonClient {
    /// A client for the server at `base_url` (e.g. `http://127.0.0.1:8000/v1`).
    ///
    /// Reads the API key now when `config.api_key_env` names a variable, and fails with
    /// [`HttpError::MissingApiKey`] if that variable is unset or empty.
    pub fn new(base_url: &str, config: &TransportConfig) -> Result<Self, HttpError> {
        config.validate()?;
        validate_url(base_url)?;
        let api_key = match &config.api_key_env {
            Some(var) => Some(ApiKey::from_env(var)?),
            None => None,
        };
        let mut builder = ureq::Agent::config_builder()
            .http_status_as_error(false)
            .timeout_connect(Some(Duration::from_millis(config.connect_timeout_ms)))
            .timeout_global(Some(Duration::from_millis(config.total_timeout_ms)))
            .max_idle_connections_per_host(config.max_concurrent_requests.max(1));
        if !config.use_env_proxy {
            builder = builder.proxy(None);
        }
        let agent = ureq::Agent::new_with_config(builder.build());
        Ok(Self {
            base_url: base_url.trim_end_matches('/').to_owned(),
            agent,
            config: config.clone(),
            api_key,
            semaphore: Semaphore::new(config.max_concurrent_requests),
            cache: ResponseCache::new(config.cache_capacity),
            rng: Arc::new(Mutex::new(ChaCha8Rng::seed_from_u64(config.retry_seed))),
            stats: Arc::new(Mutex::new(TransportStats::default())),
            tape: None,
        })
    }

    /// This client recording to, or replaying from, `tape` (see [`super::tape`]). Replay
    /// sends nothing: every request is answered from the tape, after the cache.
    pub fn with_tape(mut self, tape: ModelTape) -> Self {
        self.tape = Some(tape);
        self
    }

    /// The tape in use, if any.
    pub fn tape(&self) -> Option<&ModelTape> {
        self.tape.as_ref()
    }

    /// The server's base URL (no trailing slash).
    pub fn base_url(&self) -> &str {
        &self.base_url
    }

    /// The settings in force.
    pub fn config(&self) -> &TransportConfig {
        &self.config
    }

    /// True when an API key was found and will be sent.
    pub fn has_api_key(&self) -> bool {
        self.api_key.is_some()
    }

    /// The counters so far (shared by clones).
    pub fn stats(&self) -> TransportStats {
        *self
            .stats
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    fn count(&self, update: impl FnOnce(&mut TransportStats)) {
        let mut stats = self
            .stats
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        update(&mut stats);
    }

    /// POSTs `body` as JSON to `path` under the base URL and parses the JSON answer,
    /// with the cache, the concurrency limit and the retries.
    pub fn post_json(&self, path: &str, body: &Value) -> Result<JsonReply, HttpError> {
        let started = Instant::now();
        self.count(|s| s.calls += 1);
        let url = join_url(&self.base_url, path);
        let key = (self.config.cache_capacity > 0).then(|| request_key("POST", &url, body));
        let bypass = CACHE_BYPASS.with(std::cell::Cell::get);
        if let Some(hit) = key
            .as_deref()
            .filter(|_| !bypass)
            .and_then(|k| self.cache.get(k))
        {
            self.count(|s| s.cache_hits += 1);
            return Ok(JsonReply {
                body: hit,
                latency: started.elapsed(),
                attempts: 0,
                cached: true,
            });
        }
        let (outcome, attempts, latency) = match &self.tape {
            Some(tape) if tape.mode() == TapeMode::Replay => {
                let replayed = tape.answer("POST", &url, body).inspect_err(|_| {
                    self.count(|s| s.failures += 1);
                })?;
                let latency = replayed.latency();
                match replayed {
                    TapedOutcome::Answer { body, attempts, .. } => (Ok(body), attempts, latency),
                    TapedOutcome::Error {
                        error, attempts, ..
                    } => (Err(error), attempts, latency),
                }
            }
            _ => {
                let (outcome, attempts) = self.send_with_retries(&url, body)?;
                let latency = started.elapsed();
                if let Some(tape) = &self.tape {
                    let taped = match &outcome {
                        Ok(value) => TapedOutcome::Answer {
                            body: value.clone(),
                            latency_ms: latency.as_secs_f64() * 1_000.0,
                            attempts,
                        },
                        Err(error) => TapedOutcome::Error {
                            error: error.clone(),
                            latency_ms: latency.as_secs_f64() * 1_000.0,
                            attempts,
                        },
                    };
                    tape.store("POST", &url, body, taped)
                        .map_err(|e| HttpError::Tape(e.to_string()))?;
                }
                (outcome, attempts, latency)
            }
        };
        match outcome {
            Ok(value) => {
                if let Some(key) = key {
                    self.cache.insert(key, value.clone());
                }
                Ok(JsonReply {
                    body: value,
                    latency,
                    attempts,
                    cached: false,
                })
            }
            Err(error) => {
                self.count(|s| s.failures += 1);
                Err(error)
            }
        }
    }

    /// Sends `body` to `url` with the retries; returns the last outcome and the tries made.
    fn send_with_retries(
        &self,
        url: &str,
        body: &Value,
    ) -> Result<(Result<Value, HttpError>, u32), HttpError> {
        let bytes = serde_json::to_vec(body).map_err(|e| HttpError::Encode(e.to_string()))?;
        let mut attempts = 0u32;
        let outcome = loop {
            attempts += 1;
            let result = {
                let _permit = self.semaphore.acquire();
                self.count(|s| s.attempts += 1);
                self.attempt(url, &bytes)
            };
            match result {
                Ok(value) => break Ok(value),
                Err((error, retry_after))
                    if error.is_retryable() && attempts <= self.config.backoff.max_retries =>
                {
                    let backoff = {
                        let mut rng = self
                            .rng
                            .lock()
                            .unwrap_or_else(|poisoned| poisoned.into_inner());
                        self.config.backoff.delay(attempts - 1, &mut *rng)
                    };
                    // A server's Retry-After lengthens the wait, up to the configured maximum.
                    let cap = Duration::from_millis(self.config.backoff.max_delay_ms);
                    let wait = retry_after.map_or(backoff, |r| backoff.max(r.min(cap)));
                    std::thread::sleep(wait);
                }
                Err((error, _)) => break Err(error),
            }
        };
        Ok((outcome, attempts))
    }

    /// Reaches the server once (a GET of the base URL, no retries, no API key): any HTTP
    /// answer, whatever its status, proves the server is there; a refused connection, an
    /// unknown host or a time-out is the error.
    pub fn reach(&self) -> Result<(), HttpError> {
        self.reach_url(&self.base_url)
    }

    /// [`Self::reach`] for another URL served by the same settings.
    /// A client replaying a tape reaches nothing and always succeeds.
    pub fn reach_url(&self, url: &str) -> Result<(), HttpError> {
        if self
            .tape
            .as_ref()
            .is_some_and(|t| t.mode() == TapeMode::Replay)
        {
            return Ok(());
        }
        let _permit = self.semaphore.acquire();
        match self.agent.get(url).call() {
            Ok(_) => Ok(()),
            Err(e) => Err(map_ureq_error(url, e, &self.config)),
        }
    }

    /// `text` with the API key (if any) redacted.
    fn redact<'t>(&self, text: &'t str) -> std::borrow::Cow<'t, str> {
        match &self.api_key {
            Some(key) if text.contains(key.0.as_str()) => key.redact(text).into(),
            _ => text.into(),
        }
    }

    /// One try. On failure also returns the server's `Retry-After` wait, if it sent one.
    fn attempt(&self, url: &str, bytes: &[u8]) -> Result<Value, (HttpError, Option<Duration>)> {
        let mut request = self
            .agent
            .post(url)
            .header("Content-Type", "application/json")
            .header("Accept", "application/json");
        if let Some(key) = &self.api_key {
            request = request.header("Authorization", key.bearer());
        }
        let mut response = request
            .send(bytes)
            .map_err(|e| (map_ureq_error(url, e, &self.config), None))?;
        let status = response.status().as_u16();
        let retry_after = response
            .headers()
            .get("retry-after")
            .and_then(|v| v.to_str().ok())
            .and_then(parse_retry_after);
        let bytes = response
            .body_mut()
            .with_config()
            .limit(self.config.max_response_bytes)
            .read_to_vec()
            .map_err(|e| (map_ureq_error(url, e, &self.config), None))?;
        if !(200..300).contains(&status) {
            return Err((
                HttpError::Status {
                    url: url.to_owned(),
                    status,
                    body_excerpt: excerpt(&self.redact(&String::from_utf8_lossy(&bytes))),
                },
                retry_after,
            ));
        }
        let text = String::from_utf8(bytes)
            .map(|text| {
                // Copied only when a key was redacted.
                let redacted = match self.redact(&text) {
                    std::borrow::Cow::Owned(redacted) => Some(redacted),
                    std::borrow::Cow::Borrowed(_) => None,
                };
                redacted.unwrap_or(text)
            })
            .map_err(|e| {
                let error = HttpError::MalformedResponse {
                    url: url.to_owned(),
                    reason: format!("response body is not UTF-8 ({e})"),
                };
                (error, None)
            })?;
        serde_json::from_str(&text).map_err(|e| {
            let error = HttpError::MalformedResponse {
                url: url.to_owned(),
                reason: format!("invalid JSON ({e}): {}", excerpt(&text)),
            };
            (error, None)
        })
    }
}

/// A `Retry-After` value in whole seconds (the HTTP-date form is ignored).
pub fn parse_retry_after(value: &str) -> Option<Duration> {
    value.trim().parse::<u64>().ok().map(Duration::from_secs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn retry_after_seconds_are_parsed() {
        assert_eq!(parse_retry_after(" 3 "), Some(Duration::from_secs(3)));
        assert_eq!(parse_retry_after("Wed, 21 Oct 2015 07:28:00 GMT"), None);
    }

    #[test]
    fn join_url_uses_one_slash() {
        assert_eq!(
            join_url("http://h:1/v1/", "/chat/completions"),
            "http://h:1/v1/chat/completions"
        );
        assert_eq!(join_url("http://h:1/gdino", ""), "http://h:1/gdino");
    }

    #[test]
    fn validate_url_needs_scheme_and_host() {
        assert!(validate_url("http://127.0.0.1:8000/v1").is_ok());
        assert!(validate_url("https://example.org").is_ok());
        assert!(validate_url("127.0.0.1:8000").is_err());
        assert!(validate_url("http://").is_err());
        assert!(validate_url("ftp://host").is_err());
    }

    #[test]
    fn config_validation_rejects_zero_limits() {
        let good = TransportConfig::default();
        assert!(good.validate().is_ok());
        let bad = TransportConfig {
            max_concurrent_requests: 0,
            ..TransportConfig::default()
        };
        assert!(matches!(bad.validate(), Err(HttpError::InvalidConfig(_))));
        let bad = TransportConfig {
            total_timeout_ms: 0,
            ..TransportConfig::default()
        };
        assert!(bad.validate().is_err());
    }

    #[test]
    fn config_rejects_unknown_fields() {
        let parsed: Result<TransportConfig, _> =
            serde_json::from_str(r#"{"connect_timeout_ms": 5, "colour": 1}"#);
        assert!(parsed.is_err());
        let parsed: TransportConfig = serde_json::from_str(r#"{"connect_timeout_ms": 5}"#).unwrap();
        assert_eq!(parsed.connect_timeout_ms, 5);
        assert_eq!(
            parsed.cache_capacity,
            TransportConfig::default().cache_capacity
        );
    }

    #[test]
    fn missing_api_key_variable_is_an_error() {
        let config = TransportConfig {
            api_key_env: Some("SAIN_HTTP_TEST_SURELY_UNSET_KEY".into()),
            ..TransportConfig::default()
        };
        let error = JsonClient::new("http://127.0.0.1:9", &config).unwrap_err();
        assert_eq!(
            error,
            HttpError::MissingApiKey {
                var: "SAIN_HTTP_TEST_SURELY_UNSET_KEY".into()
            }
        );
    }
}
