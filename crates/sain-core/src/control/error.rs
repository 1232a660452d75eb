//! Errors of target-oriented execution.

use thiserror::Error;

/// Everything that can go wrong while planning or approaching a goal.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ControlError {
    /// A configuration value is unusable.
    #[error("invalid control configuration: {field} {reason}")]
    InvalidConfig {
        /// Name of the field.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// The start position lies outside the planning grid.
    #[error("start ({x_m:.2}, {y_m:.2}) m lies outside the planning grid")]
    StartOffGrid {
        /// Odometry-frame x, metres.
        x_m: f64,
        /// Odometry-frame y, metres.
        y_m: f64,
    },
    /// The start cell is blocked and no passable cell lies within the escape radius.
    #[error(
        "start ({x_m:.2}, {y_m:.2}) m is blocked and no passable cell lies within {radius_m:.2} m"
    )]
    StartEnclosed {
        /// Odometry-frame x, metres.
        x_m: f64,
        /// Odometry-frame y, metres.
        y_m: f64,
        /// The escape radius searched, metres.
        radius_m: f64,
    },
    /// The goal lies outside the planning grid.
    #[error("goal ({x_m:.2}, {y_m:.2}) m lies outside the planning grid")]
    GoalOffGrid {
        /// Odometry-frame x, metres.
        x_m: f64,
        /// Odometry-frame y, metres.
        y_m: f64,
    },
    /// The goal cell itself is not passable.
    #[error("goal ({x_m:.2}, {y_m:.2}) m is not a passable cell")]
    GoalBlocked {
        /// Odometry-frame x of the goal cell's centre, metres.
        x_m: f64,
        /// Odometry-frame y of the goal cell's centre, metres.
        y_m: f64,
    },
    /// The search exhausted every reachable cell without reaching the goal.
    #[error("no path: {expanded} reachable cells searched, none is a goal ({goal})")]
    NoPath {
        /// Cells expanded before giving up.
        expanded: usize,
        /// What the goal was.
        goal: String,
    },
    /// The search hit its expansion limit.
    #[error("search stopped after {limit} expansions without reaching the goal")]
    SearchLimit {
        /// The limit.
        limit: usize,
    },
    /// A candidate without points cannot be approached.
    #[error("the candidate has no points")]
    EmptyCandidate,
    /// A pose or point is not finite.
    #[error("non-finite input: {what}")]
    NonFinite {
        /// Which input.
        what: &'static str,
    },
    /// Building the planning grid failed.
    #[error("planning grid: {0}")]
    Map(#[from] crate::maps::MapError),
}
