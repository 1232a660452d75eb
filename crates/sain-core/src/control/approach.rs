//! The approach to a candidate: the stop rule for a confirmed one, the verification
//! waypoint for a pending one.
//!
//! **Stop rule (confirmed).** Let `q` be the candidate's point-cloud point nearest to the
//! base on the floor plane (points projected to `z = 0`) and `d` the base's distance to it.
//! The agent STOPs when `d <= stop_distance_m` (0.8 m), after first turning until `q` lies
//! within `facing_tolerance_deg` of the heading (so the candidate is in view, when
//! `face_before_stop`). It also STOPs when no closer reachable cell exists: when the planner
//! finds no reachable cell within `goal_search_radius_m` of `q`, or the best one is not at
//! least `min_improvement_m` closer to `q` than the base already is. Otherwise it navigates
//! (point-goal navigation) to the reachable cell nearest `q`, re-checking the rule every
//! step, so it stops as soon as it crosses `stop_distance_m`.
//!
//! Why: success needs the agent within 0.25 m of one of the object's view points, which fill
//! the navigable ring within about 1.0 m of the object's footprint at 0.25 m spacing. The
//! nearest cloud point approximates the footprint's boundary on the agent's side (within a
//! voxel); stopping at 0.8 m from it lands inside that ring with 0.2 m to spare, without the
//! risk of an object too large for its centre to be a good reference, and turning to face
//! the object costs a few steps but keeps it in the last frame.
//!
//! **Pending.** The exploration goal becomes the nearest (by path length) known-free cell
//! whose distance to the candidate's nearest cloud point lies in
//! `[pending_min_distance_m, pending_max_distance_m]` (1.0 to 1.5 m), with the yaw that faces
//! that point, so that the next frames see the candidate up close for verification.

use glam::{DVec2, DVec3};
use sain_types::{Action, Pose2};

use super::{
    turn_towards_yaw, ApproachConfig, CellClass, ControlError, PlanGoal, PlannedPath, Planner,
    PlannerGrid,
};
use crate::maps::CellIndex;

/// The candidate point nearest to `base_in_odom_m` on the floor plane, with its distance
/// (metres), or `None` without points. Non-finite points are skipped.
pub fn nearest_floor_point(
    points_in_odom_m: &[DVec3],
    base_in_odom_m: DVec2,
) -> Option<(DVec2, f64)> {
    points_in_odom_m
        .iter()
        .filter(|p| p.is_finite())
        .map(|p| {
            let q = DVec2::new(p.x, p.y);
            (q, q.distance(base_in_odom_m))
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
}

/// Why the approach ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StopReason {
    /// The base is within the stop distance of the candidate.
    WithinReach {
        /// Floor-plane distance to the nearest point, metres.
        distance_m: f64,
    },
    /// No reachable cell is meaningfully closer.
    NoCloserCell {
        /// Floor-plane distance to the nearest point, metres.
        distance_m: f64,
    },
}

/// The next thing to do at a confirmed candidate.
#[derive(Debug, Clone, PartialEq)]
pub enum ConfirmedStep {
    /// Issue STOP.
    Stop(StopReason),
    /// Turn to bring the candidate into view before stopping.
    Face(Action),
    /// Follow this path (re-check every step).
    Navigate(PlannedPath),
}

/// Applies the stop rule at a confirmed candidate (see the module docs).
pub fn confirmed_step(
    planner: &mut Planner,
    nav: &PlannerGrid,
    pose: &Pose2,
    points_in_odom_m: &[DVec3],
    config: &ApproachConfig,
) -> Result<ConfirmedStep, ControlError> {
    if !(pose.position_m.is_finite() && pose.yaw_rad.is_finite()) {
        return Err(ControlError::NonFinite { what: "pose" });
    }
    let (q, d) = nearest_floor_point(points_in_odom_m, pose.position_m)
        .ok_or(ControlError::EmptyCandidate)?;
    if d <= config.stop_distance_m {
        if config.face_before_stop && d > 1e-6 {
            let bearing = (q - pose.position_m).to_angle();
            if let Some(a) = turn_towards_yaw(
                pose.yaw_rad,
                bearing,
                config.facing_tolerance_deg.to_radians(),
            ) {
                return Ok(ConfirmedStep::Face(a));
            }
        }
        return Ok(ConfirmedStep::Stop(StopReason::WithinReach {
            distance_m: d,
        }));
    }
    let goal = PlanGoal::Point {
        point_in_odom_m: q,
        radius_m: config.goal_search_radius_m,
    };
    match planner.plan(nav, pose.position_m, goal) {
        Ok(path) => {
            let end = path.end_in_odom_m().unwrap_or(pose.position_m);
            if end.distance(q) > d - config.min_improvement_m {
                Ok(ConfirmedStep::Stop(StopReason::NoCloserCell {
                    distance_m: d,
                }))
            } else {
                Ok(ConfirmedStep::Navigate(path))
            }
        }
        Err(ControlError::NoPath { .. }) | Err(ControlError::GoalOffGrid { .. }) => {
            Ok(ConfirmedStep::Stop(StopReason::NoCloserCell {
                distance_m: d,
            }))
        }
        Err(e) => Err(e),
    }
}

/// A verification waypoint near a pending candidate.
#[derive(Debug, Clone, PartialEq)]
pub struct PendingWaypoint {
    /// The waypoint (a free cell's centre), odometry frame, metres.
    pub position_in_odom_m: DVec2,
    /// Its cell in the planning grid.
    pub cell: CellIndex,
    /// The yaw that faces the candidate's nearest point from there, radians.
    pub facing_yaw_rad: f64,
    /// Floor-plane distance from the waypoint to the candidate's nearest point, metres.
    pub distance_to_candidate_m: f64,
    /// The path there from the start.
    pub path: PlannedPath,
}

/// The nearest (by path length) known-free cell in the verification band around a pending
/// candidate, with the path to it. Fails with [`ControlError::NoPath`] when no band cell is
/// reachable.
pub fn pending_waypoint(
    planner: &mut Planner,
    nav: &PlannerGrid,
    start_in_odom_m: DVec2,
    points_in_odom_m: &[DVec3],
    config: &ApproachConfig,
) -> Result<PendingWaypoint, ControlError> {
    let g = *nav.geometry();
    let res = g.resolution_m;
    // Distinct floor cells of the cloud, as centres.
    let mut floor: Vec<DVec2> = points_in_odom_m
        .iter()
        .filter(|p| p.is_finite())
        .map(|p| DVec2::new(p.x, p.y))
        .map(|q| (q / res).floor() * res + DVec2::splat(res / 2.0))
        .collect();
    floor.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    floor.dedup();
    if floor.is_empty() {
        return Err(ControlError::EmptyCandidate);
    }
    let (lo, hi) = (config.pending_min_distance_m, config.pending_max_distance_m);
    // The band, precomputed over the cloud's box grown by the outer radius.
    let (mut min, mut max) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    for q in &floor {
        min = min.min(*q);
        max = max.max(*q);
    }
    let to_cell = |v: f64| (v / res).floor() as i64;
    let origin = g.origin_in_odom_m;
    let x0 = to_cell(min.x - hi - origin.x).max(0);
    let y0 = to_cell(min.y - hi - origin.y).max(0);
    let x1 = to_cell(max.x + hi - origin.x).min(g.width_cells as i64 - 1);
    let y1 = to_cell(max.y + hi - origin.y).min(g.height_cells as i64 - 1);
    let bw = (x1 - x0 + 1).max(0) as usize;
    let bh = (y1 - y0 + 1).max(0) as usize;
    let mut band = vec![false; bw * bh];
    for by in 0..bh {
        for bx in 0..bw {
            let cell = CellIndex::new((x0 + bx as i64) as u32, (y0 + by as i64) as u32);
            if nav.class(cell) != CellClass::Free {
                continue;
            }
            let c = nav.centre_of(cell);
            let d = floor
                .iter()
                .map(|q| q.distance(c))
                .fold(f64::INFINITY, f64::min);
            if let Some(b) = band.get_mut(by * bw + bx) {
                *b = d >= lo && d <= hi;
            }
        }
    }
    let in_band = |cell: CellIndex| {
        let (bx, by) = (cell.x as i64 - x0, cell.y as i64 - y0);
        bx >= 0
            && by >= 0
            && (bx as usize) < bw
            && (by as usize) < bh
            && band
                .get(by as usize * bw + bx as usize)
                .copied()
                .unwrap_or(false)
    };
    let path = planner.plan_to_any(nav, start_in_odom_m, in_band)?;
    let cell = path.goal_cell;
    let position_in_odom_m = nav.centre_of(cell);
    let (q, distance_to_candidate_m) = nearest_floor_point(points_in_odom_m, position_in_odom_m)
        .ok_or(ControlError::EmptyCandidate)?;
    Ok(PendingWaypoint {
        position_in_odom_m,
        cell,
        facing_yaw_rad: (q - position_in_odom_m).to_angle(),
        distance_to_candidate_m,
        path,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::testkit::apply_in;
    use crate::control::{ControllerConfig, FollowStep, PathFollower, PlannerConfig};
    use crate::maps::{Grid, GridGeometry};

    /// An 8 m x 8 m known room with a 0.5 m box at x in [6.0, 6.5], y in [3.75, 4.25],
    /// inflated by 0.1 m; returns the grid and the box's surface points at 0.4 m height.
    fn room_with_box() -> (PlannerGrid, Vec<DVec3>) {
        let g = GridGeometry::new(0.05, DVec2::ZERO, 160, 160).unwrap();
        let mut nav = PlannerGrid::new(Grid::filled(g, CellClass::Free));
        for i in 0..g.cell_count() {
            let c = g.cell_of_linear(i);
            let p = g.odom_from_cell(c);
            let dx = (5.9 - p.x).max(p.x - 6.6).max(0.0);
            let dy = (3.65 - p.y).max(p.y - 4.35).max(0.0);
            let border = c.x < 2 || c.y < 2 || c.x >= 158 || c.y >= 158;
            if (dx == 0.0 && dy == 0.0) || border {
                nav.set(c, CellClass::Blocked);
            }
        }
        let mut points = Vec::new();
        for k in 0..=10 {
            let t = k as f64 * 0.05;
            for (x, y) in [
                (6.0 + t, 3.75),
                (6.0 + t, 4.25),
                (6.0, 3.75 + t),
                (6.5, 3.75 + t),
            ] {
                points.push(DVec3::new(x, y, 0.4));
            }
        }
        (nav, points)
    }

    fn planner() -> Planner {
        Planner::new(PlannerConfig::default()).unwrap()
    }

    #[test]
    fn confirmed_approach_stops_within_reach_and_not_before() {
        let (nav, points) = room_with_box();
        let config = ApproachConfig::default();
        for start in [
            Pose2::new(DVec2::new(1.0, 4.0), std::f64::consts::FRAC_PI_2),
            Pose2::new(DVec2::new(1.2, 0.8), 0.0),
            Pose2::new(DVec2::new(6.2, 7.3), -2.0),
        ] {
            let mut planner = planner();
            let mut follower = PathFollower::new(ControllerConfig::default()).unwrap();
            let mut pose = start;
            let mut stopped = None;
            for _ in 0..200 {
                let (_, d) = nearest_floor_point(&points, pose.position_m).unwrap();
                let action =
                    match confirmed_step(&mut planner, &nav, &pose, &points, &config).unwrap() {
                        ConfirmedStep::Stop(r) => {
                            stopped = Some((r, d, pose));
                            break;
                        }
                        ConfirmedStep::Face(a) => {
                            assert!(d <= config.stop_distance_m);
                            a
                        }
                        ConfirmedStep::Navigate(path) => {
                            assert!(d > config.stop_distance_m, "navigating at {d} m");
                            follower.set_path(&path.waypoints_in_odom_m);
                            match follower.next_action(&pose) {
                                FollowStep::Act(a) => a,
                                FollowStep::Arrived => panic!("arrived without stopping"),
                            }
                        }
                    };
                pose = apply_in(&nav, &pose, &action);
            }
            let (reason, d, at) = stopped.expect("never stopped");
            assert!(
                matches!(reason, StopReason::WithinReach { .. }),
                "{reason:?}"
            );
            assert!(d <= config.stop_distance_m, "{d}");
            assert!(d > config.stop_distance_m - 0.26, "stopped late, at {d} m");
            // Facing the candidate.
            let (q, _) = nearest_floor_point(&points, at.position_m).unwrap();
            let e = sain_types::pose::wrap_angle_rad((q - at.position_m).to_angle() - at.yaw_rad);
            assert!(
                e.abs() <= config.facing_tolerance_deg.to_radians() + 1e-9,
                "{e}"
            );
        }
    }

    #[test]
    fn unreachable_candidate_stops_when_no_closer_cell_exists() {
        let (mut nav, points) = room_with_box();
        // Fence the box off with a ring of blocked cells 1.5 m around it.
        let g = *nav.geometry();
        for i in 0..g.cell_count() {
            let c = g.cell_of_linear(i);
            let d = g.odom_from_cell(c).distance(DVec2::new(6.25, 4.0));
            if (1.9..2.1).contains(&d) {
                nav.set(c, CellClass::Blocked);
            }
        }
        let pose = Pose2::new(DVec2::new(1.0, 4.0), 0.0);
        let step = confirmed_step(
            &mut planner(),
            &nav,
            &pose,
            &points,
            &ApproachConfig::default(),
        )
        .unwrap();
        assert!(
            matches!(step, ConfirmedStep::Stop(StopReason::NoCloserCell { distance_m }) if distance_m > 4.0)
        );
        assert!(matches!(
            confirmed_step(&mut planner(), &nav, &pose, &[], &ApproachConfig::default()),
            Err(ControlError::EmptyCandidate)
        ));
    }

    #[test]
    fn pending_waypoint_is_free_and_in_the_band() {
        let (mut nav, points) = room_with_box();
        let config = ApproachConfig::default();
        let start = DVec2::new(1.0, 4.0);
        let w = pending_waypoint(&mut planner(), &nav, start, &points, &config).unwrap();
        assert_eq!(nav.class(w.cell), CellClass::Free);
        let tol = 0.75 * 0.05;
        assert!(
            w.distance_to_candidate_m >= config.pending_min_distance_m - tol
                && w.distance_to_candidate_m <= config.pending_max_distance_m + tol,
            "{}",
            w.distance_to_candidate_m
        );
        // Nearest by path: on the start's side, at the band's outer edge.
        assert!(w.position_in_odom_m.x < 6.0, "{}", w.position_in_odom_m);
        assert!(w.distance_to_candidate_m > config.pending_max_distance_m - 0.1);
        // Facing the box.
        let (q, _) = nearest_floor_point(&points, w.position_in_odom_m).unwrap();
        assert!((q - w.position_in_odom_m).to_angle() == w.facing_yaw_rad);
        assert!(w.facing_yaw_rad.abs() < 0.8);
        // When the band is unknown, no waypoint.
        let g = *nav.geometry();
        for i in 0..g.cell_count() {
            let c = g.cell_of_linear(i);
            if nav.class(c) == CellClass::Free
                && g.odom_from_cell(c).distance(DVec2::new(6.25, 4.0)) < 2.5
            {
                nav.set(c, CellClass::Unknown);
            }
        }
        assert!(matches!(
            pending_waypoint(&mut planner(), &nav, start, &points, &config),
            Err(ControlError::NoPath { .. })
        ));
    }
}
