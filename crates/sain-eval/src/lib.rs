//! Evaluation: IIGN metrics, episode runs, records and reports, by concept:
//!
//! - [`run`]: one agent in one world ([`run::agent_run`]), the parallel batch, run plans and
//!   shards, the episode sets, the model backends, the oracles, the expert reference, scoring;
//! - [`store`]: the per-episode records, the manifest, the run folder and its lock, merging;
//! - [`report`]: the IIGN metrics, the tables, `report.html`, plots, pictures, the timeline;
//! - [`config`]: the one configuration tree and the table presets;
//! - [`tools`]: what the CLI's inspection commands share (renders, statistics, frame
//!   folders, maps from frames, model-call listings).

pub mod config;
pub mod report;
pub mod run;
pub mod store;
#[cfg(test)]
mod test_support;
pub mod tools;

pub use report::metrics::{
    aggregate, bootstrap_ci, episode_metrics, failure_table, msp, AggregateMetrics, EpisodeMetrics,
    EpisodeTrace, FailureKind, FailureTable, MetricsError, QuestionCounts, SuccessConfig,
};
