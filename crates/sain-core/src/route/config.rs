//! Settings of route-answer grounding and route sessions.
//!
//! The paper names the events that end a proposal (leaf, branch, length limit, significant
//! turn, depth limit) and the per-branch budget `B`, but gives no values; the defaults below
//! are chosen for indoor houses with graph path nodes about 1 m apart.

use serde::{Deserialize, Serialize};

use super::RouteError;

/// Weights of the four terms of the ranking key `rho` (each term lies in `[0, 1]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RankingWeights {
    /// Weight of the target-length compatibility.
    pub length: f64,
    /// Weight of the turn-count agreement.
    pub turn_count: f64,
    /// Weight of the useful progress.
    pub progress: f64,
    /// Weight of the turn evidence.
    pub turn_evidence: f64,
}

impl Default for RankingWeights {
    fn default() -> Self {
        Self {
            length: 1.0,
            turn_count: 0.5,
            progress: 1.0,
            turn_evidence: 1.0,
        }
    }
}

/// When a straight corridor along the answer's first stated heading replaces the matcher's
/// choice `p*` (an addition to the paper's grounding: the graph map covers explored space
/// only, so "walk straight ahead into the kitchen" may point where no graph edge leads yet).
/// Each time it fires the agent counts it (`StepTrace::heading_fallbacks`, the episode
/// record's `heading_fallbacks`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HeadingFallback {
    /// The paper's grounding: the matcher's choice alone; an answer that cannot be grounded
    /// opens no route session.
    Off,
    /// A corridor along the stated heading only when the answer cannot be grounded to a graph
    /// path (no graph yet, or the matcher failed).
    WhenUngrounded,
    /// As [`HeadingFallback::WhenUngrounded`], and also when the matcher's path starts
    /// another way than the stated heading (its initial turn falls in another heading class).
    #[default]
    WhenMatcherDisagrees,
}

impl HeadingFallback {
    /// Whether a failed grounding falls back to the stated heading.
    pub fn when_ungrounded(self) -> bool {
        self != HeadingFallback::Off
    }

    /// Whether a matcher's path that starts another way is replaced by the stated heading.
    pub fn when_matcher_disagrees(self) -> bool {
        self == HeadingFallback::WhenMatcherDisagrees
    }
}

/// Parameters of proposals, ranking, descriptions and sessions.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RouteConfig {
    /// Maximum number of graph edges in one proposal (the depth limit of the search).
    pub max_depth_edges: usize,
    /// A proposal ends once it is at least this long, metres (the length limit).
    pub max_path_length_m: f64,
    /// A heading change at a node of at least this much is a significant turn, degrees.
    pub significant_turn_deg: f64,
    /// Douglas-Peucker tolerance for finding turns on a path's polyline, metres (removes the
    /// staircase of skeleton cells).
    pub turn_tolerance_m: f64,
    /// Heading changes of the same sign closer than this along a path are one turn, metres
    /// (a corner the skeleton cuts diagonally is one turn).
    pub turn_merge_distance_m: f64,
    /// The terminal direction of a path is the heading of its last this many metres.
    pub heading_window_m: f64,
    /// The initial direction of a path is the direction from the agent to the first path
    /// point at least this far from it, metres.
    pub initial_lookahead_m: f64,
    /// Per-branch budget `B`: how many proposals each outgoing branch keeps (paper's `B`).
    pub per_branch_budget: usize,
    /// The search along one outgoing branch stops after emitting this many proposals (bounds
    /// the work in dense graphs while every branch still gets its own proposals).
    pub max_proposals_per_branch: usize,
    /// Preferred proposal length when the answer states no distance, metres.
    pub default_target_length_m: f64,
    /// Length mismatch at which the length compatibility falls to `1/e`, metres.
    pub length_scale_m: f64,
    /// Weights of the ranking key.
    pub weights: RankingWeights,
    /// Spacing of the samples along a path for its room trace and its useful progress,
    /// metres.
    pub sample_spacing_m: f64,
    /// Length of the history corridor's straight extension beyond the selected path's end,
    /// along its terminal direction, metres.
    pub history_extension_m: f64,
    /// A session completes when the agent is within this distance of the corridor's end,
    /// metres.
    pub completion_radius_m: f64,
    /// When a corridor along the stated heading replaces the matcher's choice.
    pub heading_fallback: HeadingFallback,
}

impl Default for RouteConfig {
    fn default() -> Self {
        Self {
            max_depth_edges: 12,
            max_path_length_m: 8.0,
            significant_turn_deg: 45.0,
            turn_tolerance_m: 0.15,
            turn_merge_distance_m: 1.0,
            heading_window_m: 1.0,
            initial_lookahead_m: 1.0,
            per_branch_budget: 2,
            max_proposals_per_branch: 64,
            default_target_length_m: 5.0,
            length_scale_m: 3.0,
            weights: RankingWeights::default(),
            sample_spacing_m: 0.25,
            history_extension_m: 4.0,
            completion_radius_m: 0.75,
            heading_fallback: HeadingFallback::default(),
        }
    }
}

impl RouteConfig {
    /// The significant-turn threshold, radians.
    pub fn significant_turn_rad(&self) -> f64 {
        self.significant_turn_deg.to_radians()
    }

    /// Checks that every value is usable.
    pub fn validate(&self) -> Result<(), RouteError> {
        let positive = [
            ("max_path_length_m", self.max_path_length_m),
            ("significant_turn_deg", self.significant_turn_deg),
            ("turn_tolerance_m", self.turn_tolerance_m),
            ("heading_window_m", self.heading_window_m),
            ("initial_lookahead_m", self.initial_lookahead_m),
            ("length_scale_m", self.length_scale_m),
            ("sample_spacing_m", self.sample_spacing_m),
        ];
        for (field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(RouteError::InvalidConfig {
                    field,
                    reason: format!("must be a positive number, got {value}"),
                });
            }
        }
        let non_negative = [
            ("default_target_length_m", self.default_target_length_m),
            ("history_extension_m", self.history_extension_m),
            ("turn_merge_distance_m", self.turn_merge_distance_m),
            ("completion_radius_m", self.completion_radius_m),
            ("weights.length", self.weights.length),
            ("weights.turn_count", self.weights.turn_count),
            ("weights.progress", self.weights.progress),
            ("weights.turn_evidence", self.weights.turn_evidence),
        ];
        for (field, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(RouteError::InvalidConfig {
                    field,
                    reason: format!("must be a non-negative number, got {value}"),
                });
            }
        }
        let counts = [
            ("max_depth_edges", self.max_depth_edges),
            ("per_branch_budget", self.per_branch_budget),
            ("max_proposals_per_branch", self.max_proposals_per_branch),
        ];
        for (field, value) in counts {
            if value == 0 {
                return Err(RouteError::InvalidConfig {
                    field,
                    reason: "must be at least 1".to_string(),
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_are_named() {
        RouteConfig::default().validate().unwrap();
        let bad = RouteConfig {
            per_branch_budget: 0,
            ..Default::default()
        };
        assert!(matches!(
            bad.validate(),
            Err(RouteError::InvalidConfig {
                field: "per_branch_budget",
                ..
            })
        ));
        let bad = RouteConfig {
            max_path_length_m: f64::NAN,
            ..Default::default()
        };
        assert!(matches!(
            bad.validate(),
            Err(RouteError::InvalidConfig {
                field: "max_path_length_m",
                ..
            })
        ));
    }
}
