//! Route fallback: which path a route answer opens a session on.
//!
//! The paper's grounding opens a session on the matcher's choice `p*`. The graph map covers
//! explored space only, so "walk straight ahead into the kitchen" may point where no graph
//! edge leads yet. With the answer's first heading at hand, [`choose_route`] decides by the
//! [`HeadingFallback`] setting:
//!
//! 1. grounding failed and no heading, or the fallback is off: no session
//!    ([`RouteChoice::Ungrounded`]);
//! 2. grounding failed with a heading (any setting but `off`): a straight corridor along it;
//! 3. the matcher's path starts another way than the stated heading
//!    (`when_matcher_disagrees` only): a corridor along the heading;
//! 4. otherwise (the path agrees, its start is unknown, or the setting keeps it): the
//!    matcher's path.

use glam::DVec2;
use sain_types::Pose2;

use crate::maps::ObstacleMap;
use crate::route::heading::{agrees_with, heading_path, StatedHeading};
use crate::route::{Grounding, HeadingFallback, PathProposal, RouteConfig, RouteError};

/// The path a route answer opens a session on.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum RouteChoice {
    /// The matcher's path `p*`, with the matcher's reason.
    Matched {
        /// The selected graph path.
        path: PathProposal,
        /// Why.
        reason: String,
    },
    /// A straight corridor along the stated heading.
    AlongHeading {
        /// The answer's first heading.
        heading: StatedHeading,
        /// Why the matcher's choice was not used.
        reason: String,
    },
    /// No session: the answer could not be grounded.
    Ungrounded {
        /// Why.
        reason: String,
    },
}

/// Decides between the matcher's path and a corridor along the stated heading (see the
/// module docs); `stated` is `None` when the answer states no heading.
pub(super) fn choose_route(
    grounding: Result<Grounding, RouteError>,
    stated: Option<StatedHeading>,
    setting: HeadingFallback,
) -> RouteChoice {
    match (grounding, stated) {
        (Ok(g), stated) => {
            let path_turn = g
                .selected_description()
                .and_then(|d| d.cues.as_ref())
                .map(|c| c.initial_turn_rad);
            match (stated, path_turn) {
                (Some(s), Some(t)) if setting.when_matcher_disagrees() && !agrees_with(&s, t) => {
                    RouteChoice::AlongHeading {
                    heading: s,
                    reason: format!(
                        "no graph path starts the stated way ({}, {:.0} deg; the matcher's pick turns {:.0} deg): a corridor along the stated heading",
                        s.heading.name(),
                        s.turn_rad.to_degrees(),
                        t.to_degrees()
                    ),
                    }
                }
                _ => RouteChoice::Matched {
                    path: g.selected,
                    reason: g.reason,
                },
            }
        }
        (Err(e), Some(s)) if setting.when_ungrounded() => RouteChoice::AlongHeading {
            heading: s,
            reason: format!("{e}: a corridor along the stated heading"),
        },
        (Err(e), _) => RouteChoice::Ungrounded {
            reason: e.to_string(),
        },
    }
}

/// The straight path along the stated heading: the stated first leg (else the default
/// target length), clamped to `[1.5 m, max_path_length_m]`, cut at the first obstacle.
pub(super) fn heading_corridor(
    stated: &StatedHeading,
    obstacles: &ObstacleMap,
    pose: &Pose2,
    config: &RouteConfig,
) -> PathProposal {
    let length_m = stated
        .first_leg_m
        .unwrap_or(config.default_target_length_m)
        .clamp(1.5, config.max_path_length_m.max(1.5));
    let length_m = free_length_m(obstacles, pose, stated.turn_rad, length_m);
    heading_path(pose, stated.turn_rad, length_m)
}

/// How far a straight line from the agent along `turn_rad` runs before its first obstacle
/// cell, up to `length_m` (at least 1 m), metres.
fn free_length_m(map: &ObstacleMap, pose: &Pose2, turn_rad: f64, length_m: f64) -> f64 {
    let dir = DVec2::from_angle(pose.yaw_rad + turn_rad);
    let g = map.geometry();
    let step = g.resolution_m.max(0.01);
    let mut d = step;
    while d <= length_m {
        if let Some(c) = g.cell_from_odom(pose.position_m + dir * d) {
            if map.is_obstacle(c) {
                return (d - step).max(1.0);
            }
        }
        d += step;
    }
    length_m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::maps::{NodeId, ObstacleMapConfig};
    use crate::route::heading::HEADING_PATH_ID;
    use crate::route::{BranchId, PathEnd, PathId, RouteHints};
    use sain_models::Heading;
    use sain_models::{PathCues, PathDescription};
    use std::f64::consts::FRAC_PI_2;

    const DEFAULT: HeadingFallback = HeadingFallback::WhenMatcherDisagrees;

    /// A grounding whose selected path (id 3) starts with `initial_turn_rad`, or with unknown
    /// cues when `None`.
    fn grounding(initial_turn_rad: Option<f64>) -> Grounding {
        let path = PathProposal {
            id: PathId(3),
            first_branch: BranchId(0),
            nodes: Vec::new(),
            polyline_in_odom_m: vec![DVec2::ZERO, DVec2::new(2.0, 0.0)],
            length_m: 2.0,
            turns: Vec::new(),
            end: PathEnd::Leaf,
        };
        Grounding {
            start_node: NodeId(0),
            hints: RouteHints::default(),
            proposals: Vec::new(),
            shortlist: vec![PathId(3)],
            descriptions: vec![PathDescription {
                id: 3,
                text: "a path".into(),
                cues: initial_turn_rad.map(|t| PathCues {
                    initial_turn_rad: t,
                    length_m: 2.0,
                    ..PathCues::default()
                }),
            }],
            selected: path,
            reason: "the matcher's reason".into(),
        }
    }

    fn left() -> StatedHeading {
        StatedHeading {
            heading: Heading::Left,
            turn_rad: FRAC_PI_2,
            first_leg_m: Some(2.0),
        }
    }

    #[test]
    fn a_failed_grounding_without_a_heading_opens_no_session() {
        let choice = choose_route(Err(RouteError::EmptyGraph), None, DEFAULT);
        assert!(
            matches!(choice, RouteChoice::Ungrounded { .. }),
            "{choice:?}"
        );
    }

    #[test]
    fn a_failed_grounding_with_a_heading_goes_along_it() {
        match choose_route(Err(RouteError::EmptyGraph), Some(left()), DEFAULT) {
            RouteChoice::AlongHeading { heading, reason } => {
                assert_eq!(heading, left());
                assert!(reason.contains("along the stated heading"), "{reason}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_matcher_pick_that_starts_another_way_is_replaced_by_the_heading() {
        // The matcher's path goes straight; the answer says left.
        let choice = choose_route(Ok(grounding(Some(0.0))), Some(left()), DEFAULT);
        assert!(
            matches!(choice, RouteChoice::AlongHeading { .. }),
            "{choice:?}"
        );
    }

    #[test]
    fn a_matcher_pick_that_agrees_is_kept() {
        match choose_route(Ok(grounding(Some(1.2))), Some(left()), DEFAULT) {
            RouteChoice::Matched { path, reason } => {
                assert_eq!(path.id, PathId(3));
                assert_eq!(reason, "the matcher's reason");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn without_a_heading_or_a_known_start_the_matcher_decides() {
        for (g, stated) in [
            (grounding(Some(0.0)), None),
            (grounding(None), Some(left())),
        ] {
            let choice = choose_route(Ok(g), stated, DEFAULT);
            assert!(matches!(choice, RouteChoice::Matched { .. }), "{choice:?}");
        }
    }

    #[test]
    fn off_keeps_the_matchers_choice_and_opens_nothing_for_a_failed_grounding() {
        let off = HeadingFallback::Off;
        let choice = choose_route(Ok(grounding(Some(0.0))), Some(left()), off);
        assert!(matches!(choice, RouteChoice::Matched { .. }), "{choice:?}");
        let choice = choose_route(Err(RouteError::EmptyGraph), Some(left()), off);
        assert!(
            matches!(choice, RouteChoice::Ungrounded { .. }),
            "{choice:?}"
        );
    }

    #[test]
    fn when_ungrounded_falls_back_only_for_a_failed_grounding() {
        let setting = HeadingFallback::WhenUngrounded;
        let choice = choose_route(Ok(grounding(Some(0.0))), Some(left()), setting);
        assert!(matches!(choice, RouteChoice::Matched { .. }), "{choice:?}");
        let choice = choose_route(Err(RouteError::EmptyGraph), Some(left()), setting);
        assert!(
            matches!(choice, RouteChoice::AlongHeading { .. }),
            "{choice:?}"
        );
    }

    #[test]
    fn the_heading_corridor_runs_the_stated_first_leg_of_at_least_1_5_m() {
        let map = ObstacleMap::new(ObstacleMapConfig {
            size_m: 10.0,
            ..Default::default()
        })
        .unwrap();
        let pose = Pose2::new(DVec2::ZERO, 0.0);
        let config = RouteConfig::default();
        // Nothing seen: the stated first leg, at least 1.5 m.
        let short = StatedHeading {
            first_leg_m: Some(0.5),
            ..left()
        };
        let p = heading_corridor(&short, &map, &pose, &config);
        assert_eq!(p.id, HEADING_PATH_ID);
        assert!((p.length_m - 1.5).abs() < 1e-9, "{}", p.length_m);
        let end = p.end_in_odom_m().unwrap();
        assert!(end.x.abs() < 1e-9 && (end.y - 1.5).abs() < 1e-9, "{end:?}");
        let p = heading_corridor(&left(), &map, &pose, &config);
        assert!((p.length_m - 2.0).abs() < 1e-9, "{}", p.length_m);
    }
}
