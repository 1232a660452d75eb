//! Path following: a waypoint path into FORWARD / TURN_LEFT / TURN_RIGHT actions.
//!
//! The rule is deterministic: drop waypoints once within reach (intermediate ones within
//! `waypoint_radius_m`, the last within `goal_radius_m`), then turn towards the next one when
//! the heading error exceeds `turn_threshold_deg` (left for a positive, counter-clockwise
//! error), else go forward. With a threshold of half a turn step, one turn always brings the
//! error within the threshold, so the agent never turns back and forth; with an aligned
//! heading each FORWARD gets closer while the distance exceeds half a step.

use std::collections::VecDeque;

use glam::DVec2;
use sain_types::pose::wrap_angle_rad;
use sain_types::{Action, Pose2};

use super::{ControlError, ControllerConfig};

/// Signed angle from the heading to the direction of `target_in_odom_m`, radians in
/// `(-pi, pi]`; positive means the target lies to the left (counter-clockwise). Zero when
/// the target is at the base.
pub fn heading_error_rad(pose: &Pose2, target_in_odom_m: DVec2) -> f64 {
    let d = target_in_odom_m - pose.position_m;
    if d.length_squared() < 1e-18 {
        return 0.0;
    }
    wrap_angle_rad(d.y.atan2(d.x) - pose.yaw_rad)
}

/// The action towards a target: a turn when the heading error exceeds the threshold, else
/// FORWARD.
///
/// ```
/// use glam::DVec2;
/// use sain_core::control::action_towards;
/// use sain_types::{Action, Pose2};
/// let pose = Pose2::new(DVec2::ZERO, 0.0);
/// assert_eq!(action_towards(&pose, DVec2::new(0.0, 2.0), 0.26), Action::TurnLeft);
/// assert_eq!(action_towards(&pose, DVec2::new(2.0, 0.1), 0.26), Action::Forward);
/// ```
pub fn action_towards(pose: &Pose2, target_in_odom_m: DVec2, turn_threshold_rad: f64) -> Action {
    let e = heading_error_rad(pose, target_in_odom_m);
    if e > turn_threshold_rad {
        Action::TurnLeft
    } else if e < -turn_threshold_rad {
        Action::TurnRight
    } else {
        Action::Forward
    }
}

/// The turn towards a yaw, or `None` when within `tolerance_rad` of it.
pub fn turn_towards_yaw(yaw_rad: f64, target_yaw_rad: f64, tolerance_rad: f64) -> Option<Action> {
    let e = wrap_angle_rad(target_yaw_rad - yaw_rad);
    if e > tolerance_rad {
        Some(Action::TurnLeft)
    } else if e < -tolerance_rad {
        Some(Action::TurnRight)
    } else {
        None
    }
}

/// What the follower wants next.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FollowStep {
    /// Take this action.
    Act(Action),
    /// The last waypoint is reached (or there was none).
    Arrived,
}

/// Follows a waypoint path.
#[derive(Debug, Clone, PartialEq)]
pub struct PathFollower {
    config: ControllerConfig,
    waypoints: VecDeque<DVec2>,
}

impl PathFollower {
    /// A follower with no path.
    pub fn new(config: ControllerConfig) -> Result<Self, ControlError> {
        config.validate()?;
        Ok(Self {
            config,
            waypoints: VecDeque::new(),
        })
    }

    /// The settings.
    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    /// Replaces the path (points to visit in order, odometry frame, metres).
    pub fn set_path(&mut self, waypoints_in_odom_m: &[DVec2]) {
        self.waypoints = waypoints_in_odom_m.iter().copied().collect();
    }

    /// Forgets the path.
    pub fn clear(&mut self) {
        self.waypoints.clear();
    }

    /// The waypoints still to visit.
    pub fn remaining(&self) -> impl Iterator<Item = &DVec2> {
        self.waypoints.iter()
    }

    /// Whether no waypoint is left.
    pub fn is_done(&self) -> bool {
        self.waypoints.is_empty()
    }

    /// Drops reached waypoints and returns the next action from this pose.
    pub fn next_action(&mut self, pose: &Pose2) -> FollowStep {
        let p = pose.position_m;
        while let Some(&w) = self.waypoints.front() {
            let radius = if self.waypoints.len() > 1 {
                self.config.waypoint_radius_m
            } else {
                self.config.goal_radius_m
            };
            if w.distance(p) <= radius {
                self.waypoints.pop_front();
            } else {
                break;
            }
        }
        match self.waypoints.front() {
            None => FollowStep::Arrived,
            Some(&w) => FollowStep::Act(action_towards(pose, w, self.config.turn_threshold_rad())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::testkit::apply;

    fn follower() -> PathFollower {
        PathFollower::new(ControllerConfig::default()).unwrap()
    }

    #[test]
    fn turns_the_right_way_and_goes_forward_when_aligned() {
        let pose = Pose2::new(DVec2::new(1.0, 1.0), 0.3);
        let mut f = follower();
        // Left of the heading: positive error, TURN_LEFT.
        let left = pose.position_m + 2.0 * DVec2::new((0.3f64 + 1.0).cos(), (0.3f64 + 1.0).sin());
        assert!(heading_error_rad(&pose, left) > 0.9);
        f.set_path(&[left]);
        assert_eq!(f.next_action(&pose), FollowStep::Act(Action::TurnLeft));
        let right = pose.position_m + 2.0 * DVec2::new((0.3f64 - 1.0).cos(), (0.3f64 - 1.0).sin());
        f.set_path(&[right]);
        assert_eq!(f.next_action(&pose), FollowStep::Act(Action::TurnRight));
        let ahead = pose.position_m + 2.0 * pose.heading() + DVec2::new(0.0, 0.05);
        f.set_path(&[ahead]);
        assert_eq!(f.next_action(&pose), FollowStep::Act(Action::Forward));
        // Behind, across the +-pi wrap: the shorter way round.
        let p = Pose2::new(DVec2::ZERO, 3.0);
        let e = heading_error_rad(&p, 2.0 * DVec2::new((-3.0f64).cos(), (-3.0f64).sin()));
        assert!((e - (std::f64::consts::TAU - 6.0)).abs() < 1e-9, "{e}");
        assert_eq!(turn_towards_yaw(3.0, -3.0, 0.1), Some(Action::TurnLeft));
        assert_eq!(turn_towards_yaw(0.0, 0.05, 0.1), None);
    }

    #[test]
    fn pops_waypoints_and_arrives() {
        let mut f = follower();
        f.set_path(&[DVec2::new(0.1, 0.0), DVec2::new(1.0, 0.0)]);
        let pose = Pose2::new(DVec2::ZERO, 0.0);
        assert_eq!(f.next_action(&pose), FollowStep::Act(Action::Forward));
        assert_eq!(
            f.remaining().count(),
            1,
            "the first is within the waypoint radius"
        );
        let mut pose = pose;
        let mut steps = 0;
        while let FollowStep::Act(a) = f.next_action(&pose) {
            pose = apply(&pose, &a);
            steps += 1;
            assert!(steps < 20);
        }
        assert!(pose.position_m.distance(DVec2::new(1.0, 0.0)) <= 0.2);
        assert_eq!(steps, 4, "1 m at 0.25 m per step, arriving within 0.2 m");
        assert!(f.is_done());
        assert_eq!(f.next_action(&pose), FollowStep::Arrived);
    }

    #[test]
    fn never_turns_back_and_forth() {
        // From any heading, at most 6 turns in a row and the goal is reached.
        for k in 0..12 {
            let mut pose = Pose2::new(DVec2::ZERO, k as f64 * 0.55);
            let mut f = follower();
            f.set_path(&[DVec2::new(2.0, 1.3)]);
            let (mut turns, mut steps) = (0, 0);
            while let FollowStep::Act(a) = f.next_action(&pose) {
                if a == Action::Forward {
                    turns = 0;
                } else {
                    turns += 1;
                    assert!(turns <= 6);
                }
                pose = apply(&pose, &a);
                steps += 1;
                assert!(steps < 40, "{k}");
            }
            assert!(pose.position_m.distance(DVec2::new(2.0, 1.3)) <= 0.2);
        }
    }
}
