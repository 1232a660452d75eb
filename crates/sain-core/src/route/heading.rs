//! The answer's first heading, and a straight path along it for answers that no graph path
//! fits (the graph covers explored space only, so "walk straight ahead into the kitchen" may
//! point where no edge leads yet).

use glam::DVec2;
use sain_models::builtin::lexicon::Lexicon;
use sain_models::builtin::route::{parse_cues, Heading, RouteCue};
use sain_types::Pose2;

use super::proposals::{BranchId, PathEnd, PathId, PathProposal};

/// Turn of a heading class without a stated angle, radians (CCW positive).
fn default_turn_rad(heading: Heading) -> f64 {
    match heading {
        Heading::Straight => 0.0,
        Heading::Left => std::f64::consts::FRAC_PI_2,
        Heading::Right => -std::f64::consts::FRAC_PI_2,
        Heading::Around => std::f64::consts::PI,
    }
}

/// The first movement of a route answer as a turn from the current view (radians, CCW
/// positive), or `None` when the answer states no direction.
pub fn stated_first_turn_rad(lexicon: &Lexicon, answer: &str) -> Option<f64> {
    parse_cues(lexicon, answer)
        .into_iter()
        .find_map(|cue| match cue {
            RouteCue::Turn { heading, angle_rad } => {
                Some(angle_rad.unwrap_or_else(|| default_turn_rad(heading)))
            }
            RouteCue::Straight => Some(0.0),
            _ => None,
        })
}

/// The walking distance a route answer states (the sum of its distances), metres.
pub fn stated_length_m(lexicon: &Lexicon, answer: &str) -> Option<f64> {
    let total: f64 = parse_cues(lexicon, answer)
        .into_iter()
        .filter_map(|cue| match cue {
            RouteCue::Distance { metres } if metres.is_finite() && metres > 0.0 => Some(metres),
            _ => None,
        })
        .sum();
    (total > 0.0).then_some(total)
}

/// Whether a path's initial turn falls in the same heading class as the stated turn.
pub fn agrees_with(stated_turn_rad: f64, path_turn_rad: f64) -> bool {
    Heading::of_angle(stated_turn_rad) == Heading::of_angle(path_turn_rad)
}

/// A straight path from the agent along `turn_rad` from its view, `length_m` long.
pub fn heading_path(pose: &Pose2, turn_rad: f64, length_m: f64) -> PathProposal {
    let dir = DVec2::from_angle(pose.yaw_rad + turn_rad);
    let end = pose.position_m + dir * length_m;
    PathProposal {
        id: PathId(u32::MAX),
        first_branch: BranchId(u32::MAX),
        nodes: Vec::new(),
        polyline_in_odom_m: vec![pose.position_m, end],
        length_m,
        turns: Vec::new(),
        end: PathEnd::LengthLimit,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_turns_are_read_in_order() {
        let l = Lexicon::new();
        let t =
            stated_first_turn_rad(&l, "Turn left about 70 degrees, then walk 2 meters").unwrap();
        assert!((t - 70f64.to_radians()).abs() < 1e-6, "{t}");
        let t = stated_first_turn_rad(&l, "Walk straight ahead about 3.5 meters into the kitchen")
            .unwrap();
        assert_eq!(t, 0.0);
        let t = stated_first_turn_rad(&l, "Turn around and go into the kitchen").unwrap();
        assert!(t.abs() > 2.5);
        assert!(stated_first_turn_rad(&l, "It is in the kitchen").is_none());
        let d = stated_length_m(
            &l,
            "Walk 2 meters, then turn right and walk about 1.5 meters",
        )
        .unwrap();
        assert!((d - 3.5).abs() < 1e-9, "{d}");
    }

    #[test]
    fn a_heading_path_points_along_the_turn() {
        let pose = Pose2::new(DVec2::new(1.0, 1.0), 0.0);
        let p = heading_path(&pose, std::f64::consts::FRAC_PI_2, 3.0);
        let end = p.end_in_odom_m().unwrap();
        assert!((end - DVec2::new(1.0, 4.0)).length() < 1e-9);
        assert!(agrees_with(0.1, -0.2));
        assert!(!agrees_with(0.0, 1.5));
    }
}
