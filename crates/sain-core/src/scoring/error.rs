//! Errors of frontier scoring.

use thiserror::Error;

/// Everything that can go wrong while configuring the masks and the frontier score.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ScoringError {
    /// A configuration value is unusable.
    #[error("invalid scoring configuration: {field} {reason}")]
    InvalidConfig {
        /// Name of the field.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
}
