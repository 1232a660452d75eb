//! Errors raised when metrics inputs are malformed.

use thiserror::Error;

/// Why an episode trace or a success configuration cannot be scored.
///
/// Every variant names the offending field so that a bad record can be traced back.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MetricsError {
    /// A scalar field that must be finite and non-negative is not.
    #[error("{field} must be finite and non-negative, got {value}")]
    InvalidValue {
        /// Name of the field, as in the struct.
        field: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// A recorded distance to the goal is negative (non-finite means unreachable and is allowed).
    #[error("distance_to_goal_m[{index}] must be non-negative (or NaN/+inf for unreachable), got {value}")]
    NegativeDistance {
        /// Position in `distance_to_goal_m`.
        index: usize,
        /// The rejected value.
        value: f64,
    },
    /// `distance_to_goal_m` does not hold one entry after reset plus one per counted step.
    #[error("distance_to_goal_m has {len} entries, expected steps + 1 = {expected}")]
    TraceLength {
        /// Entries found.
        len: usize,
        /// `steps + 1`.
        expected: usize,
    },
    /// A success configuration threshold is out of range.
    #[error("invalid success config: {field} = {value}: {reason}")]
    InvalidConfig {
        /// Name of the field, as in `SuccessConfig`.
        field: &'static str,
        /// The rejected value.
        value: f64,
        /// What the value must satisfy.
        reason: &'static str,
    },
}
