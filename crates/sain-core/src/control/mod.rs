//! Target-oriented execution: A* on the navigable grid, a controller that turns a path into
//! FORWARD and TURN actions, stuck detection with recovery, and the approach to candidates
//! (the stop rule for a confirmed candidate, the verification waypoint for a pending one).
//!
//! Everything is in the odometry frame and free of I/O. Per step the agent builds a
//! [`PlannerGrid`] from the obstacle map (and its [`BlockedOverlay`]), plans with the
//! [`Planner`] when its goal changes or its path is blocked, follows the path with the
//! [`PathFollower`], and feeds every action and the resulting pose to the
//! [`StuckDetector`], which asks for a [`Recovery`] when the base stops making progress.
//!
//! ```
//! use glam::DVec2;
//! use sain_core::control::{CellClass, ControlConfig, PlannerGrid, PathFollower, PlanGoal, Planner};
//! use sain_core::{Grid, GridGeometry};
//! use sain_types::Pose2;
//!
//! let g = GridGeometry::new(0.05, DVec2::ZERO, 100, 100).unwrap();
//! let nav = PlannerGrid::new(Grid::filled(g, CellClass::Free));
//! let config = ControlConfig::default();
//! let mut planner = Planner::new(config.planner).unwrap();
//! let path = planner
//!     .plan(&nav, DVec2::new(0.5, 0.5), PlanGoal::Point { point_in_odom_m: DVec2::new(4.0, 0.5), radius_m: 0.0 })
//!     .unwrap();
//! assert_eq!(path.waypoints_in_odom_m.len(), 1);
//! let mut follower = PathFollower::new(config.controller).unwrap();
//! follower.set_path(&path.waypoints_in_odom_m);
//! // Facing +y, the goal lies to the right: turn right (clockwise).
//! let first = follower.next_action(&Pose2::new(DVec2::new(0.5, 0.5), std::f64::consts::FRAC_PI_2));
//! assert_eq!(first, sain_core::control::FollowStep::Act(sain_types::Action::TurnRight));
//! ```

pub mod approach;
pub mod config;
pub mod controller;
pub mod error;
pub mod overlay;
pub mod planner;
pub mod planner_grid;
pub mod stuck;
#[cfg(test)]
mod testkit;

pub use approach::{
    confirmed_step, nearest_floor_point, pending_waypoint, ConfirmedStep, PendingWaypoint,
    StopReason,
};
pub use config::{ApproachConfig, ControlConfig, ControllerConfig, PlannerConfig, StuckConfig};
pub use controller::{
    action_towards, heading_error_rad, turn_towards_yaw, FollowStep, PathFollower,
};
pub use error::ControlError;
pub use overlay::BlockedOverlay;
pub use planner::{line_of_sight, string_pull, PlanGoal, PlannedPath, Planner};
pub use planner_grid::{CellClass, ClearanceGrid, PlannerGrid};
pub use stuck::{
    freer_side, mark_blocked_ahead, Recovery, StuckDetector, StuckEvent, StuckReason, TurnSide,
};

#[cfg(test)]
mod tests {
    use super::testkit::apply_in;
    use super::*;
    use crate::maps::{CellIndex, Grid, GridGeometry};
    use glam::DVec2;
    use sain_types::Pose2;

    /// An 8 m x 6 m room with a wall from the floor edge up to y = 4 m at x in [3.4, 3.6].
    fn world() -> PlannerGrid {
        let g = GridGeometry::new(0.05, DVec2::ZERO, 160, 120).unwrap();
        let mut nav = PlannerGrid::new(Grid::filled(g, CellClass::Free));
        for i in 0..g.cell_count() {
            let c = g.cell_of_linear(i);
            let p = g.odom_from_cell(c);
            // The wall inflated by the 0.1 m agent radius.
            if p.x > 3.3 && p.x < 3.7 && p.y < 4.1 {
                nav.set(c, CellClass::Blocked);
            }
        }
        nav
    }

    /// Plans, follows, and replans on new obstacles and collisions; recovers when stuck.
    /// Returns the final pose, the actions and the collisions.
    fn run(
        known: &mut PlannerGrid,
        truth: &PlannerGrid,
        start: Pose2,
        goal: DVec2,
        reveal_m: f64,
    ) -> (Pose2, usize, usize) {
        let config = ControlConfig::default();
        let mut planner = Planner::new(config.planner).unwrap();
        let mut follower = PathFollower::new(config.controller).unwrap();
        let mut detector = StuckDetector::new(config.stuck).unwrap();
        let mut pose = start;
        let mut actions = 0;
        let mut replan = true;
        let mut recovery: Option<Recovery> = None;
        let mut collisions = 0;
        while actions < 400 {
            // "See" the true cells within reveal_m.
            if reveal_m > 0.0 {
                let g = *truth.geometry();
                let r = (reveal_m / g.resolution_m) as i64;
                let c = truth.cell_of(pose.position_m).unwrap();
                for y in c.y as i64 - r..=c.y as i64 + r {
                    for x in c.x as i64 - r..=c.x as i64 + r {
                        if x >= 0 && y >= 0 {
                            let cell = CellIndex::new(x as u32, y as u32);
                            let was = known.class(cell);
                            let now = truth.class(cell);
                            if was != now && g.linear_index(cell).is_some() {
                                known.set(cell, now);
                                if now == CellClass::Blocked {
                                    replan = true;
                                }
                            }
                        }
                    }
                }
            }
            if replan {
                let path = planner
                    .plan(
                        known,
                        pose.position_m,
                        PlanGoal::Point {
                            point_in_odom_m: goal,
                            radius_m: 0.0,
                        },
                    )
                    .unwrap();
                follower.set_path(&path.waypoints_in_odom_m);
                replan = false;
            }
            let action = match recovery.as_mut().and_then(|r| r.next_action()) {
                Some(a) => a,
                None => {
                    if recovery.take().is_some() {
                        replan = true;
                        continue;
                    }
                    match follower.next_action(&pose) {
                        FollowStep::Act(a) => a,
                        FollowStep::Arrived => break,
                    }
                }
            };
            let after = apply_in(truth, &pose, &action);
            match detector.update(&action, &pose, &after) {
                StuckEvent::Clear => {}
                StuckEvent::Collision {
                    blocked_ahead_in_odom_m,
                } => {
                    // The caller-owned overlay, applied to the known grid.
                    let mut overlay = BlockedOverlay::new(*known.geometry());
                    overlay.mark_disc(blocked_ahead_in_odom_m, config.stuck.block_radius_m);
                    for c in overlay.cells() {
                        known.set(c, CellClass::Blocked);
                    }
                    collisions += 1;
                    replan = true;
                }
                StuckEvent::Stuck(_) => {
                    let side = freer_side(known, &pose, 1.0, true);
                    recovery = Some(Recovery::new(
                        &config.stuck,
                        config.controller.turn_deg,
                        side,
                    ));
                }
            }
            pose = after;
            actions += 1;
        }
        (pose, actions, collisions)
    }

    #[test]
    #[ignore = "timing probe, run by hand"]
    fn timing_probe() {
        // A 20 m x 20 m window with a comb of walls; plans corner to corner.
        let g = GridGeometry::new(0.05, DVec2::ZERO, 400, 400).unwrap();
        let mut nav = PlannerGrid::new(Grid::filled(g, CellClass::Free));
        for k in 1..8u32 {
            for y in 0..360 {
                let y = if k % 2 == 0 { y + 40 } else { y };
                nav.set(CellIndex::new(k * 50, y), CellClass::Blocked);
                nav.set(CellIndex::new(k * 50 + 1, y), CellClass::Blocked);
            }
        }
        let mut p = Planner::new(PlannerConfig::default()).unwrap();
        let mut times = Vec::new();
        for _ in 0..21 {
            let t = std::time::Instant::now();
            let path = p
                .plan(
                    &nav,
                    DVec2::new(0.5, 0.5),
                    PlanGoal::Point {
                        point_in_odom_m: DVec2::new(19.5, 19.5),
                        radius_m: 0.5,
                    },
                )
                .unwrap();
            times.push(t.elapsed().as_secs_f64() * 1e3);
            assert!(path.length_m > 60.0, "{}", path.length_m);
        }
        times.sort_by(f64::total_cmp);
        eprintln!("plan median {:.2} ms", times[10]);
        let mut p0 = Planner::new(PlannerConfig {
            preferred_clearance_m: 0.0,
            ..Default::default()
        })
        .unwrap();
        let mut t0 = Vec::new();
        let mut td = Vec::new();
        for _ in 0..21 {
            let t = std::time::Instant::now();
            let _ = p0
                .plan(
                    &nav,
                    DVec2::new(0.5, 0.5),
                    PlanGoal::Point {
                        point_in_odom_m: DVec2::new(19.5, 19.5),
                        radius_m: 0.5,
                    },
                )
                .unwrap();
            t0.push(t.elapsed().as_secs_f64() * 1e3);
            let t = std::time::Instant::now();
            let w = nav.dilated(0.1);
            td.push(t.elapsed().as_secs_f64() * 1e3);
            assert!(w.as_slice().len() == nav.as_slice().len());
        }
        t0.sort_by(f64::total_cmp);
        td.sort_by(f64::total_cmp);
        eprintln!(
            "plan without clearance median {:.2} ms, dilation median {:.2} ms",
            t0[10], td[10]
        );
    }

    #[test]
    fn reaches_a_goal_5_m_away_around_an_obstacle() {
        let truth = world();
        let start = Pose2::new(DVec2::new(1.0, 1.0), 0.0);
        let goal = DVec2::new(6.0, 1.0);
        let mut known = truth.clone();
        let (end, actions, collisions) = run(&mut known, &truth, start, goal, 0.0);
        assert_eq!(collisions, 0);
        assert!(
            end.position_m.distance(goal) <= 0.2,
            "ended at {}",
            end.position_m
        );
        // Around the wall: about 2 * sqrt(2.5^2 + 3.1^2) = 8 m, 32 FORWARDs, plus turns.
        let path = Planner::new(PlannerConfig::default())
            .unwrap()
            .plan(
                &truth,
                start.position_m,
                PlanGoal::Point {
                    point_in_odom_m: goal,
                    radius_m: 0.0,
                },
            )
            .unwrap();
        assert!(
            path.length_m > 7.5 && path.length_m < 8.5,
            "{}",
            path.length_m
        );
        let bound = (path.length_m / 0.25).ceil() as usize * 5 / 4 + 12;
        assert!(actions <= bound, "{actions} actions > {bound}");
    }

    #[test]
    fn optimistic_planning_through_unknown_space_replans_as_it_sees() {
        let truth = world();
        let g = *truth.geometry();
        let mut known = PlannerGrid::new(Grid::filled(g, CellClass::Unknown));
        let start = Pose2::new(DVec2::new(1.0, 1.0), 0.0);
        let goal = DVec2::new(6.0, 1.0);
        let (end, actions, _) = run(&mut known, &truth, start, goal, 1.0);
        assert!(
            end.position_m.distance(goal) <= 0.2,
            "ended at {} after {actions}",
            end.position_m
        );
        assert!(actions < 120, "{actions}");
        // It went for the straight line first, so it walked more than the optimum.
        assert!(actions > 36);
    }
}
