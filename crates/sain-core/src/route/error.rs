//! Errors of route grounding. Every variant means "no grounding": the agent goes on without
//! a route prior.

use sain_models::ModelError;
use thiserror::Error;

use crate::maps::NodeId;

/// Why a route answer could not be grounded to a path.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RouteError {
    /// A configuration value is out of range.
    #[error("invalid route config field {field}: {reason}")]
    InvalidConfig {
        /// The field.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// The agent pose has a non-finite coordinate or yaw.
    #[error("the agent pose is not finite")]
    NonFinitePose,
    /// The graph has no node to start from.
    #[error("the graph map has no nodes")]
    EmptyGraph,
    /// The search from the start node found no path (an isolated node).
    #[error("no path proposals from graph node {}", start.0)]
    NoProposals {
        /// The start node.
        start: NodeId,
    },
    /// The route matcher failed.
    #[error("route matcher failed: {0}")]
    Matcher(#[from] ModelError),
    /// The matcher returned an id that was not among the candidates.
    #[error("route matcher returned path id {0}, which was not a candidate")]
    UnknownPathId(u32),
}
