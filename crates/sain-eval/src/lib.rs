//! Evaluation: IIGN metrics, episode runs, records and reports.

pub mod agent_run;
pub mod metrics;
pub mod outcome;

pub use metrics::{
    aggregate, bootstrap_ci, episode_metrics, failure_table, msp, AggregateMetrics, EpisodeMetrics,
    EpisodeTrace, FailureKind, FailureTable, MetricsError, QuestionCounts, SuccessConfig,
};
