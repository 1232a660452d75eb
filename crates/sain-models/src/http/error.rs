//! Typed errors of the HTTP clients.
//!
//! Every failure a server can cause (down, slow, HTTP error, malformed JSON, no
//! log-probabilities, an answer that cannot be parsed) is one variant here, so a caller
//! can treat it as "unknown" and go on. No variant carries the API key.

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::error::ModelError;

/// Longest server text kept inside an error, bytes (longer text is cut at a char boundary).
pub const ERROR_EXCERPT_MAX_BYTES: usize = 300;

/// What went wrong talking to a model server.
#[derive(Debug, Clone, Error, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", content = "detail", rename_all = "snake_case")]
pub enum HttpError {
    /// Nothing answered at the address (connection refused, host not found, reset).
    #[error("server at {url} is unreachable: {reason}")]
    Unreachable {
        /// The URL that was called.
        url: String,
        /// The transport's reason.
        reason: String,
    },
    /// The server did not answer within the configured time.
    #[error("server at {url} timed out after {after_ms} ms ({phase})")]
    Timeout {
        /// The URL that was called.
        url: String,
        /// Which timeout fired (connect, global, ...).
        phase: String,
        /// The limit that was exceeded, milliseconds.
        after_ms: u64,
    },
    /// The server answered with a non-success HTTP status.
    #[error("server at {url} answered HTTP {status}: {body_excerpt}")]
    Status {
        /// The URL that was called.
        url: String,
        /// HTTP status code.
        status: u16,
        /// The start of the response body.
        body_excerpt: String,
    },
    /// The response body is not the JSON the wire format promises.
    #[error("malformed response from {url}: {reason}")]
    MalformedResponse {
        /// The URL that was called.
        url: String,
        /// What was wrong.
        reason: String,
    },
    /// The server returned no token log-probabilities although they were requested.
    #[error("server returned no log-probabilities (does it support `logprobs`/`top_logprobs`?)")]
    NoLogprobs,
    /// The model's answer text could not be parsed into the expected output.
    #[error("unparseable model answer ({reason}): {text_excerpt}")]
    Unparseable {
        /// What the parser expected.
        reason: String,
        /// The start of the answer text.
        text_excerpt: String,
    },
    /// The configuration is invalid.
    #[error("invalid HTTP client configuration: {0}")]
    InvalidConfig(String),
    /// The environment variable that should hold the API key is not set.
    #[error("environment variable {var} (the API key) is not set")]
    MissingApiKey {
        /// Name of the variable.
        var: String,
    },
    /// An input (image, mask) could not be encoded for the wire.
    #[error("could not encode request: {0}")]
    Encode(String),
    /// Record: the model tape could not be written.
    #[error("cannot record to the model tape: {0}")]
    Tape(String),
    /// Replay: the model tape holds no answer to this request (the run being replayed never
    /// sent it, or a prompt or setting changed since it was recorded).
    #[error("model tape {dir} holds no answer to the request to {path} (key {key}); record it again with --record-models")]
    NotInTape {
        /// The tape folder.
        dir: String,
        /// The URL path of the request.
        path: String,
        /// The request's content address.
        key: String,
    },
}

impl HttpError {
    /// True for failures worth another try: unreachable, timeout, HTTP 429 and 5xx.
    pub fn is_retryable(&self) -> bool {
        match self {
            Self::Unreachable { .. } | Self::Timeout { .. } => true,
            Self::Status { status, .. } => *status == 429 || (500..600).contains(status),
            _ => false,
        }
    }

    /// An [`HttpError::Unparseable`] with the text cut to [`ERROR_EXCERPT_MAX_BYTES`].
    pub fn unparseable(reason: impl Into<String>, text: &str) -> Self {
        Self::Unparseable {
            reason: reason.into(),
            text_excerpt: excerpt(text),
        }
    }
}

/// The start of `text`, at most [`ERROR_EXCERPT_MAX_BYTES`] bytes, cut at a char boundary.
pub fn excerpt(text: &str) -> String {
    if text.len() <= ERROR_EXCERPT_MAX_BYTES {
        return text.to_owned();
    }
    let mut end = ERROR_EXCERPT_MAX_BYTES;
    while end > 0 && !text.is_char_boundary(end) {
        end -= 1;
    }
    let mut cut = text.get(..end).unwrap_or_default().to_owned();
    cut.push_str("...");
    cut
}

impl From<HttpError> for ModelError {
    fn from(error: HttpError) -> Self {
        match error {
            HttpError::Unreachable { url, reason } => ModelError::Unreachable {
                detail: format!("{url}: {reason}"),
            },
            HttpError::Timeout { after_ms, .. } => ModelError::Timeout { after_ms },
            HttpError::Status {
                status,
                body_excerpt,
                ..
            } => ModelError::Http {
                status,
                detail: body_excerpt,
            },
            HttpError::MalformedResponse { url, reason } => ModelError::MalformedResponse {
                detail: format!("{url}: {reason}"),
            },
            HttpError::NoLogprobs => ModelError::NoLogprobs {
                detail: "the response has no `logprobs.content` with `top_logprobs`".into(),
            },
            HttpError::Unparseable {
                reason,
                text_excerpt,
            } => ModelError::Unparseable {
                what: reason,
                text: text_excerpt,
            },
            other @ HttpError::NotInTape { .. } => ModelError::Unreachable {
                detail: other.to_string(),
            },
            other @ (HttpError::Tape(_)
            | HttpError::InvalidConfig(_)
            | HttpError::MissingApiKey { .. }
            | HttpError::Encode(_)) => ModelError::InvalidInput {
                detail: other.to_string(),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn retryable_covers_transport_429_and_5xx_only() {
        let status = |status| HttpError::Status {
            url: "u".into(),
            status,
            body_excerpt: String::new(),
        };
        assert!(status(500).is_retryable());
        assert!(status(503).is_retryable());
        assert!(status(429).is_retryable());
        assert!(!status(400).is_retryable());
        assert!(!status(404).is_retryable());
        assert!(HttpError::Timeout {
            url: "u".into(),
            phase: "global".into(),
            after_ms: 1,
        }
        .is_retryable());
        assert!(!HttpError::NoLogprobs.is_retryable());
    }

    #[test]
    fn converts_to_model_error_without_losing_the_kind() {
        let timeout = HttpError::Timeout {
            url: "u".into(),
            phase: "global".into(),
            after_ms: 250,
        };
        assert_eq!(
            ModelError::from(timeout),
            ModelError::Timeout { after_ms: 250 }
        );
        let status = HttpError::Status {
            url: "u".into(),
            status: 400,
            body_excerpt: "bad".into(),
        };
        assert_eq!(
            ModelError::from(status),
            ModelError::Http {
                status: 400,
                detail: "bad".into()
            }
        );
        assert!(matches!(
            ModelError::from(HttpError::NoLogprobs),
            ModelError::NoLogprobs { .. }
        ));
        assert!(matches!(
            ModelError::from(HttpError::unparseable("a path id", "blah")),
            ModelError::Unparseable { .. }
        ));
    }

    #[test]
    fn excerpt_cuts_long_multibyte_text_at_a_char_boundary() {
        let text = "é".repeat(400);
        let cut = excerpt(&text);
        assert!(cut.len() <= ERROR_EXCERPT_MAX_BYTES + 3);
        assert!(cut.ends_with("..."));
        assert_eq!(excerpt("short"), "short");
    }
}
