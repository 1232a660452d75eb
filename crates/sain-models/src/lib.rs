//! The model operations SAIN needs, behind traits, with backends.
//!
//! - [`ops`]: the three object-safe traits [`Perception`], [`Vlm`] and [`Language`] and their
//!   typed, serde-serialisable inputs and outputs; [`Operation`] names each method.
//! - [`types`]: frames, pixel boxes, masks and [`TargetFacts`].
//! - [`error`]: [`ModelError`] (its variant as a [`ModelErrorKind`]), and [`ModelResultExt`] to
//!   treat a failure as "unknown".
//! - `testing` (feature `testing`): test doubles of the three traits for other crates' tests.
//!
//! This crate depends on `sain-types` only; the built-in perception that reads the world's
//! ground truth lives in `sain-perception-sim`.

pub mod builtin;
pub mod cost;
pub mod error;
pub mod gate;
pub mod guard;
#[cfg(feature = "http")]
pub mod http;
pub mod ops;
#[cfg(any(test, feature = "testing"))]
pub mod testing;
pub mod types;
pub mod verification;

pub use builtin::BuiltinLanguage;
pub use cost::{CostMeter, CostSnapshot, Counted, OperationCost, TokenUsage};
pub use error::{ModelError, ModelErrorKind, ModelResultExt};
pub use gate::{gate, AnswerProbabilities, GateConfig, GateDecision, GateError};
pub use guard::{GuardConfig, Guarded};
pub use ops::*;
pub use types::{Attribute, BinaryMask, Fact, FrameRef, PixelBox, TargetFacts};
pub use verification::{CandidateLabel, VerificationConfig, VerificationOutcome};
