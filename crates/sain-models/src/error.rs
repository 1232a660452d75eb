//! The one error type of every model operation, and how callers fall back to "unknown".

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::ops::Operation;

/// Why a model operation gave no usable result.
///
/// Every backend maps its failures onto these variants; nothing in this crate panics on a bad
/// server. Callers that can go on without the result use [`ModelResultExt`] to treat the error
/// as "unknown".
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    /// The server could not be reached (connection refused, DNS failure, reset).
    #[error("model server unreachable: {detail}")]
    Unreachable {
        /// What the transport reported (never contains the API key).
        detail: String,
    },
    /// The server did not answer in time.
    #[error("model server timed out after {after_ms} ms")]
    Timeout {
        /// How long the client waited, milliseconds.
        after_ms: u64,
    },
    /// The server answered with an HTTP error status.
    #[error("model server answered HTTP {status}: {detail}")]
    Http {
        /// The HTTP status code.
        status: u16,
        /// Start of the response body or the reason phrase.
        detail: String,
    },
    /// The response was not the JSON (or wire format) the client expects.
    #[error("malformed model response: {detail}")]
    MalformedResponse {
        /// What was wrong.
        detail: String,
    },
    /// The server returned no log-probabilities where the operation needs them (the entropy
    /// gate). Usually a server flag: vLLM `--max-logprobs`, or a server without `logprobs`.
    #[error("model server returned no log-probabilities: {detail}")]
    NoLogprobs {
        /// What was missing.
        detail: String,
    },
    /// The model answered, but the answer could not be read as the expected thing.
    #[error("could not read {what} from the model's answer {text:?}")]
    Unparseable {
        /// What was expected ("a path id", "yes/no/unknown", ...).
        what: String,
        /// The answer text (possibly shortened).
        text: String,
    },
    /// The backend does not implement this operation.
    #[error("operation {operation} is not supported by this backend")]
    Unsupported {
        /// The operation asked for.
        operation: Operation,
    },
    /// The model answered in the expected format, but a value is outside its range (a score
    /// outside `[0, 1]`, a box outside the image, a mask of another size, a path id that was
    /// not offered, a positive log-probability).
    #[error("model output out of range: {what}")]
    OutOfRange {
        /// Which value and why ("detection 2 score 1.4 is outside [0, 1]").
        what: String,
    },
    /// The input cannot be processed (empty path list, mask of the wrong size, ...).
    #[error("invalid input: {detail}")]
    InvalidInput {
        /// What was wrong.
        detail: String,
    },
}

/// The variant of a [`ModelError`], without its details: what callers branch on and
/// records count.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelErrorKind {
    /// [`ModelError::Unreachable`].
    Unreachable,
    /// [`ModelError::Timeout`].
    Timeout,
    /// [`ModelError::Http`].
    Http,
    /// [`ModelError::MalformedResponse`].
    MalformedResponse,
    /// [`ModelError::NoLogprobs`].
    NoLogprobs,
    /// [`ModelError::Unparseable`].
    Unparseable,
    /// [`ModelError::Unsupported`].
    Unsupported,
    /// [`ModelError::OutOfRange`].
    OutOfRange,
    /// [`ModelError::InvalidInput`].
    InvalidInput,
}

impl ModelError {
    /// The variant, without its details.
    ///
    /// ```
    /// use sain_models::{ModelError, ModelErrorKind};
    /// assert_eq!(ModelError::Timeout { after_ms: 10 }.kind(), ModelErrorKind::Timeout);
    /// ```
    pub fn kind(&self) -> ModelErrorKind {
        match self {
            ModelError::Unreachable { .. } => ModelErrorKind::Unreachable,
            ModelError::Timeout { .. } => ModelErrorKind::Timeout,
            ModelError::Http { .. } => ModelErrorKind::Http,
            ModelError::MalformedResponse { .. } => ModelErrorKind::MalformedResponse,
            ModelError::NoLogprobs { .. } => ModelErrorKind::NoLogprobs,
            ModelError::Unparseable { .. } => ModelErrorKind::Unparseable,
            ModelError::Unsupported { .. } => ModelErrorKind::Unsupported,
            ModelError::OutOfRange { .. } => ModelErrorKind::OutOfRange,
            ModelError::InvalidInput { .. } => ModelErrorKind::InvalidInput,
        }
    }

    /// Builds [`ModelError::InvalidInput`].
    pub fn invalid_input(detail: impl Into<String>) -> Self {
        ModelError::InvalidInput {
            detail: detail.into(),
        }
    }

    /// Builds [`ModelError::Unparseable`], shortening the text to at most 200 characters.
    pub fn unparseable(what: impl Into<String>, text: &str) -> Self {
        ModelError::Unparseable {
            what: what.into(),
            text: text.chars().take(200).collect(),
        }
    }

    /// Whether the server answered but its output was unusable (malformed, unparseable,
    /// without log-probabilities, or out of range): what the output guard retries.
    pub fn is_bad_output(&self) -> bool {
        matches!(
            self,
            ModelError::MalformedResponse { .. }
                | ModelError::NoLogprobs { .. }
                | ModelError::Unparseable { .. }
                | ModelError::OutOfRange { .. }
        )
    }

    /// Whether retrying the same request may succeed: transport failures, timeouts, HTTP 408,
    /// 429 and 5xx. Parse failures and invalid input are not retried.
    pub fn is_retryable(&self) -> bool {
        match self {
            ModelError::Unreachable { .. } | ModelError::Timeout { .. } => true,
            ModelError::Http { status, .. } => {
                *status == 408 || *status == 429 || (500..600).contains(status)
            }
            _ => false,
        }
    }
}

/// Lets callers treat a failed model call as "unknown" and go on.
///
/// ```
/// use sain_models::{ModelError, ModelResultExt};
/// let failed: Result<f32, ModelError> = Err(ModelError::Timeout { after_ms: 10 });
/// assert_eq!(failed.clone().known(), None);
/// assert_eq!(failed.known_or(0.5), 0.5);
/// ```
pub trait ModelResultExt<T> {
    /// The value, or `None` ("unknown") when the operation failed.
    fn known(self) -> Option<T>;
    /// The value, or `unknown` when the operation failed.
    fn known_or(self, unknown: T) -> T;
    /// The value and no error, or the fallback `unknown` and the error (to record it).
    fn known_or_report(self, unknown: T) -> (T, Option<ModelError>);
}

impl<T> ModelResultExt<T> for Result<T, ModelError> {
    fn known(self) -> Option<T> {
        self.ok()
    }

    fn known_or(self, unknown: T) -> T {
        self.unwrap_or(unknown)
    }

    fn known_or_report(self, unknown: T) -> (T, Option<ModelError>) {
        match self {
            Ok(value) => (value, None),
            Err(error) => (unknown, Some(error)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn retryable_classification() {
        assert!(ModelError::Timeout { after_ms: 1 }.is_retryable());
        assert!(ModelError::Http {
            status: 503,
            detail: String::new()
        }
        .is_retryable());
        assert!(ModelError::Http {
            status: 429,
            detail: String::new()
        }
        .is_retryable());
        assert!(!ModelError::Http {
            status: 404,
            detail: String::new()
        }
        .is_retryable());
        assert!(!ModelError::unparseable("a path id", "hmm").is_retryable());
    }

    #[test]
    fn unparseable_shortens_text() {
        let long = "x".repeat(500);
        match ModelError::unparseable("thing", &long) {
            ModelError::Unparseable { text, .. } => assert_eq!(text.len(), 200),
            other => panic!("unexpected {other:?}"),
        }
    }

    #[test]
    fn known_or_report_keeps_the_error() {
        let r: Result<u8, ModelError> = Err(ModelError::invalid_input("empty"));
        let (v, e) = r.known_or_report(7);
        assert_eq!(v, 7);
        assert_eq!(e, Some(ModelError::invalid_input("empty")));
        let ok: Result<u8, ModelError> = Ok(3);
        assert_eq!(ok.known_or_report(7), (3, None));
    }
}
