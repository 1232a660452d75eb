//! HTTP backends: an OpenAI-compatible chat-completions backend for the [`crate::Vlm`] and
//! [`crate::Language`] operations, and clients of separately served detectors (VLFM's
//! GroundingDINO, MobileSAM and BLIP-2 ITM servers) for [`crate::Perception`].
//!
//! - [`transport`]: the JSON-over-HTTP client every backend uses (timeouts, retries with
//!   seeded jittered [`backoff`], a [`semaphore`] bounding requests in flight, a [`cache`]
//!   of identical requests, the API key from an environment variable, never logged).
//! - [`openai`]: chat completions with image parts and log-probabilities, and what differs
//!   between vLLM, SGLang, Ollama and llama.cpp; [`openai_backend`]: the operations on it,
//!   with the [`prompts`] of the paper; [`logprobs`]: the gate's three log-probabilities
//!   from `top_logprobs`; [`json_extract`]: JSON answers out of model text;
//!   [`image_encoding`]: PNG/JPEG, data URLs, the marked region, and the encoded images kept
//!   so that a frame sent several times in a step is encoded once; [`jpeg`]: the JPEG
//!   encoder (the `image` crate's bytes, faster).
//! - [`detectors`]: the VLFM wire format and [`detectors::ServedDetectors`].
//! - [`config`]: one serde/TOML configuration for all of them.
//! - [`tape`]: record every request and answer to a folder, and replay a run from it
//!   offline with no server.
//!
//! Every failure (server down, slow, HTTP error, malformed JSON, no log-probabilities,
//! unparseable answer) is an [`HttpError`], converted to [`crate::ModelError`] at the trait
//! boundary, so callers can treat it as "unknown" and go on.
//!
//! Cost: wrap a backend in [`crate::Counted`] for calls and latency, and attach the same
//! [`crate::CostMeter`] with [`openai_backend::OpenAiBackend::with_meter`] for tokens.

pub mod backoff;
pub mod cache;
pub mod config;
pub mod detectors;
pub mod error;
pub mod image_encoding;
pub mod jpeg;
pub mod json_extract;
pub mod logprobs;
pub mod openai;
pub mod openai_backend;
pub mod prompts;
pub mod semaphore;
pub mod tape;
pub mod transport;

pub use config::{HttpBackends, HttpBackendsConfig};
pub use detectors::{DetectorServersConfig, ServedDetectors};
pub use error::HttpError;
pub use openai::{JsonMode, OpenAiClient, OpenAiConfig};
pub use openai_backend::OpenAiBackend;
pub use tape::{ModelTape, TapeError, TapeMode};
pub use transport::{JsonClient, JsonReply, TransportConfig};

#[cfg(test)]
mod test_server;
#[cfg(test)]
mod tests;
