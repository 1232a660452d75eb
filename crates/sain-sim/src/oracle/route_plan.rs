//! Turning the shortest path to the target into route events: the initial turn, later turns
//! (with a landmark object when one is near the turn point) and room changes.
//!
//! Rules (PROTOCOL.md): only about the first `route_horizon_m` of the path is described; the
//! path is simplified (Douglas-Peucker, [`SIMPLIFY_TOLERANCE_M`]) and thinned to waypoints at
//! least `min_waypoint_spacing_m` apart; the heading to the first waypoint relative to the
//! agent's yaw is "turn around" (>= `turn_around_deg`), "turn left/right about N degrees"
//! (> `initial_turn_min_deg`, rounded to 10) or straight; a heading change at a later waypoint
//! over `landmark_turn_min_deg` (accumulated since the last reported turn, so gentle curves
//! add up) is a turn, described by the nearest object within `landmark_radius_m` of the turn
//! point; entering a room of another id is "enter the <room type>". Left is a positive
//! (counter-clockwise) angle in the world frame.

use glam::DVec2;
use sain_types::Pose2;

use super::config::OracleConfig;
use super::polyline::{
    cumulative_lengths_m, heading_rad, length_m, signed_turn_rad, simplify, space_out, truncate,
};
use crate::catalogue::{Category, Colour, Material, RoomType};
use crate::house::{House, Object, ObjectId, RoomId};

/// Douglas-Peucker tolerance that removes the staircase of grid paths, metres.
pub(crate) const SIMPLIFY_TOLERANCE_M: f64 = 0.2;

/// Spacing of the samples that look for room changes along the path, metres.
const ROOM_SAMPLE_STEP_M: f64 = 0.1;

/// Which way to turn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Side {
    /// Counter-clockwise (positive angle).
    Left,
    /// Clockwise (negative angle).
    Right,
}

impl Side {
    /// The side of a signed angle (positive is left).
    pub(crate) fn of(angle_rad: f64) -> Self {
        if angle_rad > 0.0 {
            Side::Left
        } else {
            Side::Right
        }
    }

    /// "left" or "right".
    pub(crate) fn word(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }
}

/// The first instruction, from the agent's current heading.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum InitialTurn {
    /// Keep the current heading.
    Straight,
    /// Turn by at least `turn_around_deg`.
    Around,
    /// Turn by about this many degrees (a multiple of 10).
    Turn {
        /// Which way.
        side: Side,
        /// Rounded angle, degrees.
        degrees: u32,
    },
}

/// An object named at a turn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Landmark {
    /// Its id.
    pub id: ObjectId,
    /// Its category.
    pub category: Category,
    /// Its colour bin.
    pub colour: Colour,
    /// The sRGB paint of its main surface.
    pub paint_rgb: [u8; 3],
    /// Its material.
    pub material: Material,
}

/// Something that happens along the described path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum RouteEvent {
    /// A turn at a waypoint.
    Turn {
        /// Arc length from the agent, metres.
        at_m: f64,
        /// Which way.
        side: Side,
        /// Whether it is a turn of at least `turn_around_deg`.
        around: bool,
        /// The nearest object to the turn point, if one is within `landmark_radius_m`.
        landmark: Option<Landmark>,
    },
    /// Crossing into another room.
    EnterRoom {
        /// Arc length from the agent, metres.
        at_m: f64,
        /// Type of the room entered.
        room_type: RoomType,
        /// Whether the room left behind has the same type (two bedrooms in a row).
        same_type_as_previous: bool,
    },
}

impl RouteEvent {
    /// Arc length from the agent, metres.
    pub(crate) fn at_m(&self) -> f64 {
        match self {
            RouteEvent::Turn { at_m, .. } | RouteEvent::EnterRoom { at_m, .. } => *at_m,
        }
    }
}

/// What a route answer will say.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum RoutePlan {
    /// There is no path (the target is unreachable).
    NoPath,
    /// The agent is already at the goal.
    AtGoal,
    /// Instructions for the first part of the path.
    Route {
        /// The first instruction.
        initial: InitialTurn,
        /// Turns and room changes, in order along the path.
        events: Vec<RouteEvent>,
        /// Length of the described part of the path, metres.
        described_m: f64,
        /// Whether the described part ends at the goal.
        reaches_goal: bool,
    },
}

/// Plans the route answer for an agent at `pose` following `path` (world frame; the agent's
/// position is put in front when the path does not start there).
pub(crate) fn plan_route(
    house: &House,
    target: &Object,
    config: &OracleConfig,
    pose: Pose2,
    path: &[DVec2],
    distance_to_target_m: f64,
) -> RoutePlan {
    let Some(first) = path.first() else {
        return RoutePlan::NoPath;
    };
    let mut full: Vec<DVec2> = Vec::with_capacity(path.len() + 1);
    if first.distance(pose.position_m) > 0.01 {
        full.push(pose.position_m);
    }
    full.extend(path.iter().copied().filter(|p| p.is_finite()));
    let total_m = length_m(&full);
    let near_by_distance =
        distance_to_target_m.is_finite() && distance_to_target_m <= config.at_goal_path_m;
    if total_m <= config.at_goal_path_m || near_by_distance {
        return RoutePlan::AtGoal;
    }
    let reaches_goal = total_m <= config.route_horizon_m + 0.5 * config.min_waypoint_spacing_m;
    let described = if reaches_goal {
        full
    } else {
        truncate(&full, config.route_horizon_m)
    };
    let arc_m = cumulative_lengths_m(&described);
    let described_m = arc_m.last().copied().unwrap_or(0.0);
    let kept = simplify(&described, SIMPLIFY_TOLERANCE_M);
    let waypoints = space_out(&described, &kept, config.min_waypoint_spacing_m);
    let points: Vec<DVec2> = waypoints
        .iter()
        .filter_map(|&k| described.get(k).copied())
        .collect();

    let first_heading_rad = match (points.first(), points.get(1)) {
        (Some(a), Some(b)) => heading_rad(*b - *a),
        _ => pose.yaw_rad,
    };
    let initial = initial_turn(config, signed_turn_rad(pose.yaw_rad, first_heading_rad));

    let mut events = Vec::new();
    let mut reference_rad = first_heading_rad;
    for k in 1..points.len().saturating_sub(1) {
        let (Some(here), Some(next), Some(&index)) =
            (points.get(k), points.get(k + 1), waypoints.get(k))
        else {
            continue;
        };
        let outgoing_rad = heading_rad(*next - *here);
        let turn_rad = signed_turn_rad(reference_rad, outgoing_rad);
        if turn_rad.abs() > config.landmark_turn_min_deg.to_radians() {
            events.push(RouteEvent::Turn {
                at_m: arc_m.get(index).copied().unwrap_or(0.0),
                side: Side::of(turn_rad),
                around: turn_rad.abs() >= config.turn_around_deg.to_radians(),
                landmark: nearest_landmark(house, target, *here, config.landmark_radius_m),
            });
            reference_rad = outgoing_rad;
        }
    }
    events.extend(room_changes(house, &described));
    events.sort_by(|a, b| a.at_m().total_cmp(&b.at_m()));
    RoutePlan::Route {
        initial,
        events,
        described_m,
        reaches_goal,
    }
}

/// The first instruction for a signed heading change (positive is left).
pub(crate) fn initial_turn(config: &OracleConfig, turn_rad: f64) -> InitialTurn {
    let abs_deg = turn_rad.abs().to_degrees();
    if abs_deg >= config.turn_around_deg {
        InitialTurn::Around
    } else if abs_deg > config.initial_turn_min_deg {
        InitialTurn::Turn {
            side: Side::of(turn_rad),
            degrees: super::phrasing::rounded_degrees(turn_rad),
        }
    } else {
        InitialTurn::Straight
    }
}

/// The object nearest to `point` (floor distance to its parts) within `radius_m`, other than
/// the target and objects of the target's category (naming a look-alike would mislead).
pub(crate) fn nearest_landmark(
    house: &House,
    target: &Object,
    point: DVec2,
    radius_m: f64,
) -> Option<Landmark> {
    house
        .objects
        .iter()
        .filter(|o| o.id != target.id && o.annotation.category != target.annotation.category)
        .map(|o| (o, o.floor_distance_to(point)))
        .filter(|(_, d)| *d <= radius_m)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(o, _)| Landmark {
            id: o.id,
            category: o.annotation.category,
            colour: o.annotation.colour,
            paint_rgb: o.annotation.paint_rgb(),
            material: o.annotation.material,
        })
}

/// Room changes along `path`, sampled every [`ROOM_SAMPLE_STEP_M`]. A change counts once the
/// new room is seen on two consecutive samples (or at the path's end), so a path grazing a
/// wall line does not flicker; it is placed at the first of those samples.
pub(crate) fn room_changes(house: &House, path: &[DVec2]) -> Vec<RouteEvent> {
    let samples = sample_along(path, ROOM_SAMPLE_STEP_M);
    let mut events = Vec::new();
    let mut current: Option<RoomId> = None;
    let mut pending: Option<(RoomId, f64, usize)> = None;
    let last = samples.len().saturating_sub(1);
    for (k, (s_m, p)) in samples.iter().enumerate() {
        let Some(room) = house.room_at(*p) else {
            continue;
        };
        let Some(cur) = current else {
            current = Some(room.id);
            continue;
        };
        if room.id == cur {
            pending = None;
            continue;
        }
        let (candidate, start_m, seen) = match pending {
            Some((id, start, n)) if id == room.id => (id, start, n + 1),
            _ => (room.id, *s_m, 1),
        };
        if seen >= 2 || k == last {
            let previous_type = house.room(cur).map(|r| r.room_type);
            events.push(RouteEvent::EnterRoom {
                at_m: start_m,
                room_type: room.room_type,
                same_type_as_previous: previous_type == Some(room.room_type),
            });
            current = Some(candidate);
            pending = None;
        } else {
            pending = Some((candidate, start_m, seen));
        }
    }
    events
}

/// Points every `step_m` along the path with their arc length, plus the end point.
fn sample_along(path: &[DVec2], step_m: f64) -> Vec<(f64, DVec2)> {
    let arc = cumulative_lengths_m(path);
    let total = arc.last().copied().unwrap_or(0.0);
    let mut out = Vec::new();
    if path.is_empty() || step_m <= 0.0 {
        return out;
    }
    // At most this many samples, whatever the path length.
    const MAX_SAMPLES: f64 = 10_000.0;
    let step_m = step_m.max(total / MAX_SAMPLES);
    let mut segment = 0usize;
    let count = (total / step_m).floor() as usize;
    for k in 0..=count {
        let s = k as f64 * step_m;
        while arc.get(segment + 1).is_some_and(|&end| end < s) {
            segment += 1;
        }
        let (Some(&a), Some(&sa)) = (path.get(segment), arc.get(segment)) else {
            break;
        };
        let p = match (path.get(segment + 1), arc.get(segment + 1)) {
            (Some(&b), Some(&sb)) if sb > sa => a.lerp(b, ((s - sa) / (sb - sa)).clamp(0.0, 1.0)),
            _ => a,
        };
        out.push((s, p));
    }
    if let Some(end) = path.last() {
        if out.last().is_none_or(|(s, _)| total - s > 1e-9) {
            out.push((total, *end));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::oracle::test_scenes::two_chairs;
    use std::f64::consts::{FRAC_PI_2, PI};

    fn v(x: f64, y: f64) -> DVec2 {
        DVec2::new(x, y)
    }

    fn plan(pose: Pose2, path: &[DVec2]) -> RoutePlan {
        let (house, target, _) = two_chairs();
        let t = house.object(target).unwrap().clone();
        plan_route(
            &house,
            &t,
            &OracleConfig::default(),
            pose,
            path,
            f64::INFINITY,
        )
    }

    #[test]
    fn initial_turns_follow_the_thresholds() {
        let c = OracleConfig::default();
        assert_eq!(initial_turn(&c, 0.2), InitialTurn::Straight);
        assert_eq!(
            initial_turn(&c, 0.5),
            InitialTurn::Turn {
                side: Side::Left,
                degrees: 30
            }
        );
        assert_eq!(
            initial_turn(&c, -FRAC_PI_2),
            InitialTurn::Turn {
                side: Side::Right,
                degrees: 90
            }
        );
        assert_eq!(initial_turn(&c, 2.2), InitialTurn::Around);
        assert_eq!(initial_turn(&c, -PI), InitialTurn::Around);
    }

    #[test]
    fn l_shaped_path_turns_left_in_the_world_frame() {
        // Facing +x in the living room; the path goes 2 m along +x, then 2 m along +y.
        let pose = Pose2::new(v(0.5, 0.5), 0.0);
        let path = [v(0.5, 0.5), v(2.5, 0.5), v(2.5, 2.5)];
        let RoutePlan::Route {
            initial,
            events,
            reaches_goal,
            ..
        } = plan(pose, &path)
        else {
            panic!("expected a route");
        };
        assert_eq!(initial, InitialTurn::Straight);
        assert!(reaches_goal);
        assert_eq!(events.len(), 1, "{events:?}");
        match events[0] {
            RouteEvent::Turn {
                at_m, side, around, ..
            } => {
                assert_eq!(side, Side::Left);
                assert!(!around);
                assert!((at_m - 2.0).abs() < 1e-9);
            }
            other => panic!("expected a turn, got {other:?}"),
        }
        // The mirror image (facing +y, path along +y then +x) turns right.
        let pose = Pose2::new(v(0.5, 0.5), FRAC_PI_2);
        let path = [v(0.5, 0.5), v(0.5, 2.5), v(2.5, 2.5)];
        let RoutePlan::Route { events, .. } = plan(pose, &path) else {
            panic!("expected a route");
        };
        assert!(matches!(
            events.as_slice(),
            [RouteEvent::Turn {
                side: Side::Right,
                ..
            }]
        ));
    }

    #[test]
    fn grid_staircase_is_not_a_series_of_turns() {
        // A diagonal drawn as 10 cm grid steps, 3 m long, facing along it.
        let mut path = vec![v(0.5, 0.5)];
        for k in 1..=15 {
            let base = v(0.5 + 0.1 * k as f64, 0.5 + 0.1 * (k - 1) as f64);
            path.push(base);
            path.push(base + v(0.0, 0.1));
        }
        let pose = Pose2::new(v(0.5, 0.5), std::f64::consts::FRAC_PI_4);
        let RoutePlan::Route {
            initial, events, ..
        } = plan(pose, &path)
        else {
            panic!("expected a route");
        };
        assert_eq!(initial, InitialTurn::Straight);
        assert!(events.is_empty(), "{events:?}");
    }

    #[test]
    fn gentle_bends_accumulate_into_a_turn() {
        // Three bends of 30 degrees each, 1.2 m apart: none alone is a turn, together they are.
        let mut path = vec![v(0.3, 0.3)];
        let mut heading = 0.0f64;
        for _ in 0..4 {
            let last = *path.last().unwrap();
            path.push(last + 1.2 * DVec2::new(heading.cos(), heading.sin()));
            heading += 30f64.to_radians();
        }
        let pose = Pose2::new(v(0.3, 0.3), 0.0);
        let RoutePlan::Route { events, .. } = plan(pose, &path) else {
            panic!("expected a route");
        };
        let turns: Vec<_> = events
            .iter()
            .filter(|e| matches!(e, RouteEvent::Turn { .. }))
            .collect();
        assert_eq!(turns.len(), 1, "{events:?}");
        assert!(matches!(
            turns[0],
            RouteEvent::Turn {
                side: Side::Left,
                ..
            }
        ));
    }

    #[test]
    fn horizon_truncates_long_paths() {
        let pose = Pose2::new(v(0.2, 2.0), 0.0);
        let path = [v(0.2, 2.0), v(7.8, 2.0)];
        let RoutePlan::Route {
            described_m,
            reaches_goal,
            ..
        } = plan(pose, &path)
        else {
            panic!("expected a route");
        };
        assert!((described_m - 4.0).abs() < 1e-9);
        assert!(!reaches_goal);
    }

    #[test]
    fn room_changes_are_found_once() {
        let (house, _, _) = two_chairs();
        // Along y = 2 through the doorway at x = 4, and along the wall line itself for a bit.
        let events = room_changes(&house, &[v(2.0, 2.0), v(6.0, 2.0)]);
        assert_eq!(events.len(), 1, "{events:?}");
        match events[0] {
            RouteEvent::EnterRoom {
                at_m,
                room_type,
                same_type_as_previous,
            } => {
                assert_eq!(room_type, RoomType::Kitchen);
                assert!(!same_type_as_previous);
                assert!((at_m - 2.0).abs() <= 0.15, "{at_m}");
            }
            other => panic!("expected a room change, got {other:?}"),
        }
        let back = room_changes(&house, &[v(6.0, 2.0), v(2.0, 2.0)]);
        assert!(matches!(
            back.as_slice(),
            [RouteEvent::EnterRoom {
                room_type: RoomType::LivingRoom,
                ..
            }]
        ));
        assert!(room_changes(&house, &[v(1.0, 1.0), v(3.0, 3.0)]).is_empty());
    }

    #[test]
    fn landmarks_are_the_nearest_non_target_objects_within_the_radius() {
        let (house, target, _) = two_chairs();
        let t = house.object(target).unwrap();
        // Next to the green sofa (and the target chair, which must not be named).
        let lm = nearest_landmark(&house, t, v(6.5, 1.0), 1.5).unwrap();
        assert_eq!(lm.category, Category::Sofa);
        assert_eq!(lm.colour, Colour::Green);
        // The blue chair is a look-alike of the target: never a landmark.
        assert!(nearest_landmark(&house, t, v(2.0, 2.9), 0.5).is_none());
        // Nothing within 0.3 m of the room centre.
        assert!(nearest_landmark(&house, t, v(2.0, 1.5), 0.3).is_none());
    }

    #[test]
    fn short_or_missing_paths() {
        let pose = Pose2::new(v(6.0, 1.0), 0.0);
        assert_eq!(plan(pose, &[]), RoutePlan::NoPath);
        assert_eq!(plan(pose, &[v(6.0, 1.0)]), RoutePlan::AtGoal);
        assert_eq!(plan(pose, &[v(6.0, 1.0), v(6.3, 1.0)]), RoutePlan::AtGoal);
        // A path that does not start at the agent gets the agent's position in front.
        let RoutePlan::Route { described_m, .. } = plan(pose, &[v(7.0, 1.0), v(7.0, 3.0)]) else {
            panic!("expected a route");
        };
        assert!((described_m - 3.0).abs() < 1e-9);
    }

    #[test]
    fn sampling_covers_the_path_and_its_end() {
        let s = sample_along(&[v(0.0, 0.0), v(0.25, 0.0)], 0.1);
        let arcs: Vec<f64> = s.iter().map(|(a, _)| *a).collect();
        assert_eq!(arcs.len(), 4);
        assert!((arcs[3] - 0.25).abs() < 1e-12);
        assert!((s[2].1 - v(0.2, 0.0)).length() < 1e-12);
        assert!(sample_along(&[], 0.1).is_empty());
    }
}
