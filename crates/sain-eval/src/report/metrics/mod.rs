//! The IIGN metrics: SR, SPL, OS, NE, steps, questions by kind, MSP, the failure taxonomy and
//! bootstrap intervals.
//!
//! The world loop records an [`EpisodeTrace`] per episode; [`episode_metrics`] turns it into
//! [`EpisodeMetrics`] under a [`SuccessConfig`]; [`aggregate`] and [`failure_table`] turn a set
//! of those into a row of the paper's tables; [`msp`] and [`bootstrap_ci`] complete the reports.
//!
//! Definitions (distances are geodesic, to the nearest view point of the goal instance):
//! - **SR**: the agent called STOP and the final distance is `< success_distance_m` (0.25 m).
//! - **SPL**: `success * d0 / max(d0, L)`, `d0` the start distance, `L` the distance walked.
//! - **OS**: some recorded distance (after reset, after any counted step, the final one
//!   included) is `< oracle_success_distance_m` (3.0 m).
//! - **NE**: the final distance, metres.
//! - **MSP**: `(SR - SR_baseline) / Avg Q`, the baseline being the no-dialogue variant of the
//!   same method family.
//! - **Failure taxonomy** (WD, Ambig, Expl, ST) over failed episodes: an ordered decision list,
//!   written down with its justification in the [`failure`] module.

mod aggregate;
mod bootstrap;
mod config;
mod distance_serde;
mod episode;
mod error;
pub mod failure;
mod failure_table;
mod msp;
mod oracle_success;
mod questions;
mod spl;
mod success;
mod trace;

pub use aggregate::{aggregate, mean, percent, spl_pct_values, sr_pct_values, AggregateMetrics};
pub use bootstrap::{bootstrap_ci, quantile_sorted};
pub use config::SuccessConfig;
pub use episode::{episode_metrics, EpisodeMetrics};
pub use error::MetricsError;
pub use failure::{classify_failure, FailureFacts, FailureKind, FailureRule, FAILURE_RULES};
pub use failure_table::{failure_table, ByFailureKind, FailureTable};
pub use msp::msp;
pub use oracle_success::oracle_success;
pub use questions::{QuestionAverages, QuestionCounts};
pub use spl::spl;
pub use success::is_success;
pub use trace::EpisodeTrace;
