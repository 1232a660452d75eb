//! Path descriptions `phi(p_k)`: initial turn, node sequence, length and room trace, as text
//! for a language model and as [`PathCues`] for matchers that read numbers.
//!
//! The initial turn is the heading change from the agent's yaw to the path's start direction
//! (the chord over its first `initial_lookahead_m`, so the skeleton's staircase and a short
//! kink at the start node do not count). Its class uses the route
//! matcher's limits ([`Heading::of_angle`]: straight within 20 deg, around from 120 deg). The
//! room trace samples the path every `sample_spacing_m` through a [`RoomLookup`] and drops
//! repeats.
//!
//! The text reads like a route answer, one clause per cue, e.g.
//! `path 3: initial turn left 88 deg; go about 4.2 m; then right 90 deg at node 9; rooms
//! hallway -> kitchen; nodes 4 (branch) -> 5 -> 9 (branch) -> 11 (leaf); ends at a dead end`.

use glam::DVec2;
use sain_models::Heading;
use sain_models::{PathCues, PathDescription};
use sain_types::Pose2;

use super::polyline::{resample, start_heading_rad, wrap_angle_rad};
use super::{PathProposal, RouteConfig};
use crate::maps::{NodeKind, RoomMap};

/// Room names at points of the odometry frame (the room map's labels, or a caller's table).
///
/// Implemented for [`RoomMap`] (the most probable label of the room holding the point) and
/// for closures `Fn(DVec2) -> Option<String>`.
pub trait RoomLookup {
    /// The name of the room holding a point, if known.
    fn room_label_at(&self, point_in_odom_m: DVec2) -> Option<String>;
}

impl<F: Fn(DVec2) -> Option<String>> RoomLookup for F {
    fn room_label_at(&self, point_in_odom_m: DVec2) -> Option<String> {
        self(point_in_odom_m)
    }
}

impl RoomLookup for RoomMap {
    fn room_label_at(&self, point_in_odom_m: DVec2) -> Option<String> {
        let room = self.room(self.room_at(point_in_odom_m)?)?;
        let (name, _) = room.label.as_ref()?.best()?;
        Some(name.to_string())
    }
}

/// The heading change from the agent's yaw to the start of the path, radians, CCW positive,
/// in `(-pi, pi]` (0 for a path shorter than a millimetre).
///
/// The path's start direction is the chord from its start node to the point `lookahead_m`
/// along it. It does not depend on where the agent stands relative to the start node (the
/// nearest node may lie a little behind, ahead or beside the agent), only on its yaw.
pub fn initial_turn_rad(path: &PathProposal, agent_pose_odom: &Pose2, lookahead_m: f64) -> f64 {
    match start_heading_rad(&path.polyline_in_odom_m, lookahead_m) {
        Some(h) => wrap_angle_rad(h - agent_pose_odom.yaw_rad),
        None => 0.0,
    }
}

/// The rooms along the path, in order, consecutive repeats removed.
pub fn room_trace(path: &PathProposal, rooms: &dyn RoomLookup, spacing_m: f64) -> Vec<String> {
    let mut trace: Vec<String> = Vec::new();
    for p in resample(&path.polyline_in_odom_m, spacing_m) {
        if let Some(name) = rooms.room_label_at(p) {
            if trace.last() != Some(&name) {
                trace.push(name);
            }
        }
    }
    trace
}

/// The phrase of a heading change ("left 88 deg", "straight ahead (5 deg)", "around 170
/// deg"), with the matcher's classes.
pub fn turn_phrase(angle_rad: f64) -> String {
    let deg = angle_rad.abs().to_degrees();
    match Heading::of_angle(angle_rad) {
        Heading::Straight => format!("straight ahead ({deg:.0} deg)"),
        Heading::Around => format!("around {deg:.0} deg"),
        h => format!("{} {deg:.0} deg", h.name()),
    }
}

fn node_kind_suffix(kind: NodeKind) -> &'static str {
    match kind {
        NodeKind::Leaf => " (leaf)",
        NodeKind::Branch => " (branch)",
        NodeKind::Path => "",
    }
}

/// The description `phi(p)` of one proposal, with its id, text and cues.
pub fn describe_path(
    path: &PathProposal,
    agent_pose_odom: &Pose2,
    rooms: Option<&dyn RoomLookup>,
    config: &RouteConfig,
) -> PathDescription {
    let initial = initial_turn_rad(path, agent_pose_odom, config.initial_lookahead_m);
    let trace = rooms
        .map(|r| room_trace(path, r, config.sample_spacing_m))
        .unwrap_or_default();
    let mut clauses = vec![
        format!("path {}: initial turn {}", path.id.0, turn_phrase(initial)),
        format!("go about {:.1} m", path.length_m),
    ];
    for turn in &path.turns {
        clauses.push(format!(
            "then {} at node {}",
            turn_phrase(turn.angle_rad),
            turn.node.0
        ));
    }
    if !trace.is_empty() {
        clauses.push(format!("rooms {}", trace.join(" -> ")));
    }
    let nodes: Vec<String> = path
        .nodes
        .iter()
        .map(|n| format!("{}{}", n.id.0, node_kind_suffix(n.kind)))
        .collect();
    clauses.push(format!("nodes {}", nodes.join(" -> ")));
    clauses.push(format!("ends at {}", path.end.phrase()));
    PathDescription {
        id: path.id.0,
        text: clauses.join("; "),
        cues: Some(PathCues {
            initial_turn_rad: initial,
            length_m: path.length_m,
            turns_rad: path.turn_angles_rad(),
            rooms: trace,
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::route::proposals::tests::{branch_node, t_junction};
    use crate::route::propose_paths;
    use sain_models::{BuiltinLanguage, Language, RouteIntentRequest};
    use std::f64::consts::{FRAC_PI_2, PI};

    #[test]
    fn turn_phrases_use_the_matcher_classes() {
        assert_eq!(turn_phrase(FRAC_PI_2), "left 90 deg");
        assert_eq!(turn_phrase(-FRAC_PI_2), "right 90 deg");
        assert_eq!(turn_phrase(0.1), "straight ahead (6 deg)");
        assert_eq!(turn_phrase(-3.0), "around 172 deg");
    }

    #[test]
    fn a_path_turning_left_is_described_as_left() {
        // At the junction of a T facing -y (towards the bar): the +x arm is on the left, the
        // -x arm on the right and the stem behind.
        let graph = t_junction();
        let start = branch_node(&graph);
        let pose = Pose2::new(graph.node(start).unwrap().position_in_odom_m, -FRAC_PI_2);
        let config = RouteConfig::default();
        let paths = propose_paths(&graph, start, &config).unwrap();
        let rooms = |p: DVec2| Some(if p.y > 2.0 { "bedroom" } else { "hallway" }.to_string());
        let language = BuiltinLanguage::new();
        let mut seen = Vec::new();
        for p in &paths {
            let d = describe_path(p, &pose, Some(&rooms), &config);
            let cues = d.cues.clone().unwrap();
            let end = p.end_in_odom_m().unwrap();
            let expected = if end.x > 5.0 {
                Heading::Left
            } else if end.x < 1.5 {
                Heading::Right
            } else {
                Heading::Around
            };
            assert_eq!(
                Heading::of_angle(cues.initial_turn_rad),
                expected,
                "{}",
                d.text
            );
            assert!(
                d.text.starts_with(&format!(
                    "path {}: initial turn {}",
                    p.id.0,
                    expected.name()
                )),
                "{}",
                d.text
            );
            match expected {
                Heading::Left => assert!((cues.initial_turn_rad - FRAC_PI_2).abs() < 0.3),
                Heading::Right => assert!((cues.initial_turn_rad + FRAC_PI_2).abs() < 0.3),
                _ => assert!(cues.initial_turn_rad.abs() > PI - 0.3),
            }
            assert!(d.text.contains(&format!("go about {:.1} m", p.length_m)));
            assert!(d.text.contains("(branch) -> "), "{}", d.text);
            assert!(d.text.ends_with("(leaf); ends at a dead end"), "{}", d.text);
            // The room trace: the stem reaches the bedroom, the arms stay in the hallway.
            let want_rooms: Vec<String> = if expected == Heading::Around {
                vec!["hallway".into(), "bedroom".into()]
            } else {
                vec!["hallway".into()]
            };
            assert_eq!(cues.rooms, want_rooms);
            assert!(d
                .text
                .contains(&format!("rooms {}", want_rooms.join(" -> "))));
            // The text alone gives the matcher the same initial class.
            let read = language
                .parse_route_intent(&RouteIntentRequest {
                    answer: d.text.clone(),
                    current_room: None,
                })
                .unwrap();
            assert_eq!(read.initial, Some(expected), "{}", d.text);
            seen.push(expected);
        }
        seen.sort_by_key(|h| h.name());
        assert_eq!(seen, vec![Heading::Around, Heading::Left, Heading::Right]);
    }

    #[test]
    fn the_initial_turn_does_not_depend_on_the_offset_to_the_start_node() {
        let graph = t_junction();
        let start = graph.nearest_node(DVec2::new(1.5, 0.75)).unwrap();
        let config = RouteConfig::default();
        let paths = propose_paths(&graph, start, &config).unwrap();
        let west = paths
            .iter()
            .find(|p| p.end == crate::route::PathEnd::Leaf && p.end_in_odom_m().unwrap().x < 1.0)
            .unwrap();
        let east = paths
            .iter()
            .find(|p| p.end_in_odom_m().unwrap().x > 5.0)
            .unwrap();
        // Facing +x, from on the node, 0.8 m ahead of it or 0.8 m beside it.
        let node = graph.node(start).unwrap().position_in_odom_m;
        for offset in [DVec2::ZERO, DVec2::new(0.8, 0.0), DVec2::new(0.0, 0.8)] {
            let pose = Pose2::new(node + offset, 0.0);
            let w = initial_turn_rad(west, &pose, config.initial_lookahead_m);
            let e = initial_turn_rad(east, &pose, config.initial_lookahead_m);
            assert_eq!(Heading::of_angle(w), Heading::Around, "{w}");
            assert_eq!(Heading::of_angle(e), Heading::Straight, "{e}");
        }
        // Turning the agent turns the description.
        let pose = Pose2::new(node, FRAC_PI_2);
        let e = initial_turn_rad(east, &pose, config.initial_lookahead_m);
        assert_eq!(Heading::of_angle(e), Heading::Right, "{e}");
    }

    #[test]
    fn the_room_map_gives_the_room_trace() {
        use crate::maps::{CoverageHistory, RoomLabel, RoomMapConfig, TopologicalGraph};
        use crate::route::proposals::tests::free;
        use crate::GraphConfig;
        // Two 4 m rooms joined by a door at x = 4.35 m.
        let img = free(
            180,
            90,
            &[(5, 5, 85, 85), (89, 5, 169, 85), (85, 38, 89, 52)],
        );
        let geometry = *img.geometry();
        let mut rooms = RoomMap::new(RoomMapConfig::default());
        rooms
            .refresh(&img, &[], &CoverageHistory::new(&geometry, 8), &geometry)
            .unwrap();
        let west = rooms.room_at(DVec2::new(2.0, 2.2)).unwrap();
        let east = rooms.room_at(DVec2::new(6.5, 2.2)).unwrap();
        assert_ne!(west, east);
        let label = |name: &str| RoomLabel::new(vec![(name.into(), 0.9), ("other".into(), 0.1)]);
        rooms
            .set_label(west, label("living room").unwrap())
            .unwrap();
        rooms.set_label(east, label("kitchen").unwrap()).unwrap();
        assert_eq!(
            rooms.room_label_at(DVec2::new(6.5, 2.2)).as_deref(),
            Some("kitchen")
        );
        assert_eq!(rooms.room_label_at(DVec2::new(50.0, 0.0)), None);
        // A path from the west room through the door into the east room.
        let graph = TopologicalGraph::build(&img, &GraphConfig::default());
        let start = graph.nearest_node(DVec2::new(2.0, 2.2)).unwrap();
        let config = RouteConfig::default();
        let paths = propose_paths(&graph, start, &config).unwrap();
        let through = paths
            .iter()
            .find(|p| p.end_in_odom_m().unwrap().x > 5.5)
            .expect("a path into the east room");
        let trace = room_trace(through, &rooms, config.sample_spacing_m);
        assert_eq!(
            trace,
            vec!["living room".to_string(), "kitchen".to_string()]
        );
    }

    #[test]
    fn later_turns_are_described_and_carried() {
        let graph = t_junction();
        // From the west arm facing +x, the stem path goes straight and then turns left.
        let start = graph.nearest_node(DVec2::new(1.5, 0.75)).unwrap();
        let pose = Pose2::new(DVec2::new(1.5, 0.75), 0.0);
        let config = RouteConfig::default();
        let paths = propose_paths(&graph, start, &config).unwrap();
        let stem = paths
            .iter()
            .find(|p| p.end_in_odom_m().unwrap().y > 4.0)
            .unwrap();
        let d = describe_path(stem, &pose, None, &config);
        let cues = d.cues.as_ref().unwrap();
        assert_eq!(Heading::of_angle(cues.initial_turn_rad), Heading::Straight);
        assert_eq!(cues.turns_rad.len(), 1);
        assert!(cues.turns_rad[0] > 1.0);
        assert!(d.text.contains("; then left "), "{}", d.text);
        assert!(cues.rooms.is_empty() && !d.text.contains("rooms"));
        let read = BuiltinLanguage::new()
            .parse_route_intent(&RouteIntentRequest {
                answer: d.text,
                current_room: None,
            })
            .unwrap();
        assert_eq!(read.later_turns, vec![Heading::Left]);
    }
}
