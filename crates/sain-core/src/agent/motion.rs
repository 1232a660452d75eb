//! Motion: planning to a goal point, following the path, stuck detection and recovery.

use glam::DVec2;
use sain_types::{Action, Pose2};

use crate::control::stuck::{freer_side, mark_blocked_ahead};
use crate::control::{
    BlockedOverlay, ControlConfig, ControlError, FollowStep, PathFollower, PlanGoal, PlannedPath,
    Planner, PlannerGrid, Recovery, StuckDetector, StuckEvent,
};
use crate::maps::ObstacleMap;

/// Margin of the planning window around the explored area, metres.
const NAV_MARGIN_M: f64 = 2.0;

/// What a step towards a goal gave.
#[derive(Debug, Clone, PartialEq)]
pub enum MoveStep {
    /// Take this action.
    Act(Action),
    /// The goal is reached.
    Arrived,
    /// No path leads to the goal.
    Unreachable,
}

/// Planner, follower, stuck detector and recovery, with the goal they work on.
pub struct Motion {
    config: ControlConfig,
    planner: Planner,
    follower: PathFollower,
    stuck: StuckDetector,
    overlay: Option<BlockedOverlay>,
    recovery: Option<Recovery>,
    goal: Option<(DVec2, f64)>,
    planned_at_step: u32,
    replan_every_steps: u32,
    last_path_length_m: Option<f64>,
}

impl Motion {
    /// Motion with `config`.
    pub fn new(config: ControlConfig) -> Result<Self, ControlError> {
        Ok(Self {
            planner: Planner::new(config.planner)?,
            follower: PathFollower::new(config.controller)?,
            stuck: StuckDetector::new(config.stuck)?,
            overlay: None,
            recovery: None,
            goal: None,
            planned_at_step: 0,
            replan_every_steps: 8,
            last_path_length_m: None,
            config,
        })
    }

    /// The settings.
    pub fn config(&self) -> &ControlConfig {
        &self.config
    }

    /// The planner (for the approach helpers).
    pub fn planner_mut(&mut self) -> &mut Planner {
        &mut self.planner
    }

    /// The cells marked blocked after collisions.
    pub fn overlay(&self) -> Option<&BlockedOverlay> {
        self.overlay.as_ref()
    }

    /// Feeds the result of the last counted action; starts a recovery when stuck.
    pub fn observe(&mut self, map: &ObstacleMap, action: &Action, before: &Pose2, after: &Pose2) {
        let overlay = self
            .overlay
            .get_or_insert_with(|| BlockedOverlay::new(*map.geometry()));
        match self.stuck.update(action, before, after) {
            StuckEvent::Clear => {}
            StuckEvent::Collision {
                blocked_ahead_in_odom_m,
            } => {
                overlay.mark_disc(blocked_ahead_in_odom_m, self.config.stuck.block_radius_m);
                self.goal = None;
            }
            StuckEvent::Stuck(_) => {
                mark_blocked_ahead(overlay, after, &self.config.stuck);
                let side = match self.planner_grid(map, &[after.position_m]) {
                    Ok(nav) => {
                        freer_side(&nav, after, 1.0, self.config.planner.unknown_traversable)
                    }
                    Err(_) => crate::control::TurnSide::Left,
                };
                self.recovery = Some(Recovery::new(
                    &self.config.stuck,
                    self.config.controller.turn_deg,
                    side,
                ));
                self.stuck.reset();
                self.goal = None;
                self.follower.clear();
            }
        }
    }

    /// The next recovery action, if recovering.
    pub fn recovery_action(&mut self) -> Option<Action> {
        let a = self.recovery.as_mut()?.next_action();
        if a.is_none() {
            self.recovery = None;
        }
        a
    }

    /// Forgets the goal and path.
    pub fn clear_goal(&mut self) {
        self.goal = None;
        self.follower.clear();
    }

    /// Length of the last planned path, metres.
    pub fn last_path_length_m(&self) -> Option<f64> {
        self.last_path_length_m
    }

    /// The navigation grid around the explored area and `points`.
    pub fn planner_grid(
        &self,
        map: &ObstacleMap,
        points: &[DVec2],
    ) -> Result<PlannerGrid, ControlError> {
        PlannerGrid::around(map, points, NAV_MARGIN_M, self.overlay.as_ref())
    }

    /// Follows an already planned path (from the approach helpers) for one step.
    pub fn follow(&mut self, path: &PlannedPath, pose: &Pose2, step_index: u32) -> MoveStep {
        let end = path.end_in_odom_m().unwrap_or(pose.position_m);
        self.follower.set_path(&path.waypoints_in_odom_m);
        self.goal = Some((end, 0.0));
        self.planned_at_step = step_index;
        self.last_path_length_m = Some(path.length_m);
        match self.follower.next_action(pose) {
            FollowStep::Act(a) => MoveStep::Act(a),
            FollowStep::Arrived => MoveStep::Arrived,
        }
    }

    /// One step towards `goal` (within `radius_m`), re-planning when the goal moves, the
    /// path ends, or every few steps as the map grows.
    pub fn step_towards(
        &mut self,
        map: &ObstacleMap,
        pose: &Pose2,
        goal_in_odom_m: DVec2,
        radius_m: f64,
        step_index: u32,
    ) -> MoveStep {
        if pose.position_m.distance(goal_in_odom_m)
            <= radius_m.max(self.config.controller.goal_radius_m)
        {
            return MoveStep::Arrived;
        }
        let moved = self
            .goal
            .is_none_or(|(g, r)| g.distance(goal_in_odom_m) > 0.25 || (r - radius_m).abs() > 1e-9);
        let stale = step_index.saturating_sub(self.planned_at_step) >= self.replan_every_steps;
        if moved || stale || self.follower.is_done() {
            let Ok(nav) = self.planner_grid(map, &[pose.position_m, goal_in_odom_m]) else {
                return MoveStep::Unreachable;
            };
            let goal = PlanGoal::Point {
                point_in_odom_m: goal_in_odom_m,
                radius_m,
            };
            match self.planner.plan(&nav, pose.position_m, goal) {
                Ok(path) => {
                    self.follower.set_path(&path.waypoints_in_odom_m);
                    self.last_path_length_m = Some(path.length_m);
                }
                Err(_) => {
                    self.clear_goal();
                    return MoveStep::Unreachable;
                }
            }
            self.goal = Some((goal_in_odom_m, radius_m));
            self.planned_at_step = step_index;
        }
        match self.follower.next_action(pose) {
            FollowStep::Act(a) => MoveStep::Act(a),
            FollowStep::Arrived => MoveStep::Arrived,
        }
    }
}
