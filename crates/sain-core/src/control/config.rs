//! Settings of target-oriented execution, with documented defaults.
//!
//! Distances are metres, angles degrees (converted to radians where used). The action
//! geometry (0.25 m forward, 30 deg turns) follows the IIGN action space.

use serde::{Deserialize, Serialize};

use super::ControlError;

/// Settings of the A* planner.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlannerConfig {
    /// Whether unknown (unexplored) cells may be crossed. Exploration plans through unknown
    /// space optimistically and replans as it sees; default `true`.
    pub unknown_traversable: bool,
    /// When the start cell is blocked (the agent slid into an inflated band), the nearest
    /// passable cell within this radius is used as the start of the search, metres.
    pub start_escape_radius_m: f64,
    /// The planning window is the explored rectangle plus the start and the goal, grown by
    /// this margin, metres.
    pub window_margin_m: f64,
    /// Largest number of cell expansions of one search.
    pub max_expansions: usize,
    /// Prefers a path on the grid with blocked cells grown by this margin, so that paths keep
    /// clear of corners that the discrete controller would clip, metres. The plain grid is
    /// searched first (no path there: no path at all); the grown grid's search is then cut
    /// at `clearance_max_detour_ratio` times the plain path's cost, and the plain path is
    /// taken when it finds none within that.
    pub preferred_clearance_m: f64,
    /// The clearance path is taken only when it costs at most this many times the plain
    /// path (at least 1).
    pub clearance_max_detour_ratio: f64,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        Self {
            unknown_traversable: true,
            start_escape_radius_m: 0.5,
            window_margin_m: 2.0,
            max_expansions: 4_000_000,
            preferred_clearance_m: 0.1,
            clearance_max_detour_ratio: 1.5,
        }
    }
}

/// Settings of the path-following controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControllerConfig {
    /// Length of one FORWARD, metres.
    pub step_m: f64,
    /// Angle of one TURN_LEFT / TURN_RIGHT, degrees.
    pub turn_deg: f64,
    /// Turn when the heading error exceeds this, degrees (half a turn step, so that after
    /// one turn the error is within the threshold and the agent never oscillates in place).
    pub turn_threshold_deg: f64,
    /// An intermediate waypoint counts as passed within this distance, metres. Small, so that
    /// the agent does not cut the corners that string-pulled waypoints sit on; above the
    /// 0.13 m within which an aligned FORWARD stops getting closer.
    pub waypoint_radius_m: f64,
    /// The last waypoint counts as reached within this distance, metres. Above half a step,
    /// so that an aligned FORWARD always gets closer while the goal is not reached.
    pub goal_radius_m: f64,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self {
            step_m: 0.25,
            turn_deg: 30.0,
            turn_threshold_deg: 15.0,
            waypoint_radius_m: 0.15,
            goal_radius_m: 0.2,
        }
    }
}

/// Settings of stuck detection and recovery.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StuckConfig {
    /// A FORWARD that moved the base less than this is a collision, metres (a slide along a
    /// wall that still moves is not).
    pub collision_displacement_m: f64,
    /// Stuck when this many of the last `window_forwards` FORWARDs collided.
    pub collisions_to_trigger: usize,
    /// Number of recent FORWARDs watched for progress.
    pub window_forwards: usize,
    /// Stuck when the base moved less than this (net) over the last `window_forwards`
    /// FORWARDs, metres (catches oscillation between two plans).
    pub min_progress_m: f64,
    /// Recovery turns away by this angle, degrees.
    pub recovery_turn_deg: f64,
    /// Recovery then moves this many FORWARDs before the caller replans.
    pub recovery_forwards: usize,
    /// A collision blocks the overlay disc this far ahead of the base, metres.
    pub block_ahead_m: f64,
    /// Radius of the blocked disc, metres.
    pub block_radius_m: f64,
}

impl Default for StuckConfig {
    fn default() -> Self {
        Self {
            collision_displacement_m: 0.05,
            collisions_to_trigger: 3,
            window_forwards: 12,
            min_progress_m: 0.5,
            recovery_turn_deg: 90.0,
            recovery_forwards: 2,
            block_ahead_m: 0.25,
            block_radius_m: 0.1,
        }
    }
}

/// Settings of the approach to a candidate (stop rule and verification waypoint).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ApproachConfig {
    /// STOP at a confirmed candidate when the base is within this floor-plane distance of the
    /// candidate's nearest point, metres. The benchmark's view points fill the ring within
    /// about 1.0 m of the object's footprint at 0.25 m spacing and success needs a view point
    /// within 0.25 m, so stopping at 0.8 m keeps a margin inside that ring.
    pub stop_distance_m: f64,
    /// Before stopping, turn until the nearest point lies within this bearing, degrees (the
    /// camera's half field of view is 39.5 deg), when `face_before_stop`.
    pub facing_tolerance_deg: f64,
    /// Whether to turn towards the candidate before stopping.
    pub face_before_stop: bool,
    /// The planner's goal is the nearest reachable cell within this radius of the nearest
    /// point, metres.
    pub goal_search_radius_m: f64,
    /// STOP also when the best reachable cell is not at least this much closer than the
    /// base is now, metres.
    pub min_improvement_m: f64,
    /// Inner radius of the verification band around a pending candidate, metres.
    pub pending_min_distance_m: f64,
    /// Outer radius of the verification band, metres.
    pub pending_max_distance_m: f64,
}

impl Default for ApproachConfig {
    fn default() -> Self {
        Self {
            stop_distance_m: 0.8,
            facing_tolerance_deg: 30.0,
            face_before_stop: true,
            goal_search_radius_m: 1.5,
            min_improvement_m: 0.1,
            pending_min_distance_m: 1.0,
            pending_max_distance_m: 1.5,
        }
    }
}

/// All settings of target-oriented execution.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControlConfig {
    /// A* planner.
    pub planner: PlannerConfig,
    /// Path follower.
    pub controller: ControllerConfig,
    /// Stuck detection and recovery.
    pub stuck: StuckConfig,
    /// Stop rule and verification waypoint.
    pub approach: ApproachConfig,
}

fn positive(field: &'static str, v: f64) -> Result<(), ControlError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ControlError::InvalidConfig {
            field,
            reason: format!("must be a positive number, got {v}"),
        })
    }
}

fn non_negative(field: &'static str, v: f64) -> Result<(), ControlError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(ControlError::InvalidConfig {
            field,
            reason: format!("must be a number >= 0, got {v}"),
        })
    }
}

impl PlannerConfig {
    /// Checks every value; the error names the field.
    pub fn validate(&self) -> Result<(), ControlError> {
        non_negative("start_escape_radius_m", self.start_escape_radius_m)?;
        non_negative("window_margin_m", self.window_margin_m)?;
        non_negative("preferred_clearance_m", self.preferred_clearance_m)?;
        if !(self.clearance_max_detour_ratio >= 1.0 && self.clearance_max_detour_ratio <= 100.0) {
            return Err(ControlError::InvalidConfig {
                field: "clearance_max_detour_ratio",
                reason: format!(
                    "must be in [1, 100], got {}",
                    self.clearance_max_detour_ratio
                ),
            });
        }
        if self.max_expansions == 0 {
            return Err(ControlError::InvalidConfig {
                field: "max_expansions",
                reason: "must be positive".to_string(),
            });
        }
        Ok(())
    }
}

impl ControllerConfig {
    /// Checks every value; the error names the field.
    pub fn validate(&self) -> Result<(), ControlError> {
        positive("step_m", self.step_m)?;
        positive("turn_deg", self.turn_deg)?;
        positive("turn_threshold_deg", self.turn_threshold_deg)?;
        if self.turn_threshold_deg < self.turn_deg / 2.0 {
            return Err(ControlError::InvalidConfig {
                field: "turn_threshold_deg",
                reason: format!(
                    "must be at least half of turn_deg ({} < {}), or the agent turns back and forth",
                    self.turn_threshold_deg,
                    self.turn_deg / 2.0
                ),
            });
        }
        positive("waypoint_radius_m", self.waypoint_radius_m)?;
        if self.waypoint_radius_m <= self.step_m / 2.0 {
            return Err(ControlError::InvalidConfig {
                field: "waypoint_radius_m",
                reason: format!(
                    "must exceed half a step ({} <= {})",
                    self.waypoint_radius_m,
                    self.step_m / 2.0
                ),
            });
        }
        positive("goal_radius_m", self.goal_radius_m)?;
        if self.goal_radius_m <= self.step_m / 2.0 {
            return Err(ControlError::InvalidConfig {
                field: "goal_radius_m",
                reason: format!(
                    "must exceed half a step ({} <= {}), or a FORWARD can overshoot forever",
                    self.goal_radius_m,
                    self.step_m / 2.0
                ),
            });
        }
        Ok(())
    }

    /// The turn step, radians.
    pub fn turn_rad(&self) -> f64 {
        self.turn_deg.to_radians()
    }

    /// The turn threshold, radians.
    pub fn turn_threshold_rad(&self) -> f64 {
        self.turn_threshold_deg.to_radians()
    }
}

impl StuckConfig {
    /// Checks every value; the error names the field.
    pub fn validate(&self) -> Result<(), ControlError> {
        non_negative("collision_displacement_m", self.collision_displacement_m)?;
        non_negative("min_progress_m", self.min_progress_m)?;
        non_negative("recovery_turn_deg", self.recovery_turn_deg)?;
        non_negative("block_ahead_m", self.block_ahead_m)?;
        non_negative("block_radius_m", self.block_radius_m)?;
        if self.window_forwards == 0 || self.collisions_to_trigger == 0 {
            return Err(ControlError::InvalidConfig {
                field: "window_forwards",
                reason: "window_forwards and collisions_to_trigger must be positive".to_string(),
            });
        }
        Ok(())
    }
}

impl ApproachConfig {
    /// Checks every value; the error names the field.
    pub fn validate(&self) -> Result<(), ControlError> {
        positive("stop_distance_m", self.stop_distance_m)?;
        positive("facing_tolerance_deg", self.facing_tolerance_deg)?;
        positive("goal_search_radius_m", self.goal_search_radius_m)?;
        non_negative("min_improvement_m", self.min_improvement_m)?;
        non_negative("pending_min_distance_m", self.pending_min_distance_m)?;
        if !(self.pending_max_distance_m.is_finite()
            && self.pending_max_distance_m > self.pending_min_distance_m)
        {
            return Err(ControlError::InvalidConfig {
                field: "pending_max_distance_m",
                reason: format!(
                    "must exceed pending_min_distance_m ({} <= {})",
                    self.pending_max_distance_m, self.pending_min_distance_m
                ),
            });
        }
        Ok(())
    }
}

impl ControlConfig {
    /// Checks every section.
    pub fn validate(&self) -> Result<(), ControlError> {
        self.planner.validate()?;
        self.controller.validate()?;
        self.stuck.validate()?;
        self.approach.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_are_named() {
        ControlConfig::default().validate().unwrap();
        let mut c = ControlConfig::default();
        c.controller.turn_threshold_deg = 10.0;
        let e = c.validate().unwrap_err();
        assert!(e.to_string().contains("turn_threshold_deg"), "{e}");
        let mut c = ControlConfig::default();
        c.approach.pending_max_distance_m = 0.5;
        assert!(c.validate().is_err());
        let mut c = ControlConfig::default();
        c.controller.goal_radius_m = 0.1;
        assert!(c.validate().is_err());
    }
}
