//! The answer's first heading, and a straight path along it for answers that no graph path
//! fits (the graph covers explored space only, so "walk straight ahead into the kitchen" may
//! point where no edge leads yet).
//!
//! The first heading comes from the answer's intent as the language model reads it
//! ([`sain_models::Language::parse_route_intent`]): the word decides the class ("turn about
//! 20 degrees to your left" is a left turn), the stated angle the direction.

use glam::DVec2;
use sain_models::{Heading, RouteIntent};
use sain_types::Pose2;

use super::proposals::{BranchId, PathEnd, PathId, PathProposal};

/// Path id used for a straight path along the stated heading (not a graph path).
pub const HEADING_PATH_ID: PathId = PathId(u32::MAX);

/// Turn of a heading class without a stated angle, radians (CCW positive).
fn default_turn_rad(heading: Heading) -> f64 {
    match heading {
        Heading::Straight => 0.0,
        Heading::Left => std::f64::consts::FRAC_PI_2,
        Heading::Right => -std::f64::consts::FRAC_PI_2,
        Heading::Around => std::f64::consts::PI,
    }
}

/// The first movement of a route answer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StatedHeading {
    /// Its class, as the words say.
    pub heading: Heading,
    /// The turn from the current view, radians (CCW positive): the stated angle, else the
    /// class's typical turn.
    pub turn_rad: f64,
    /// The distance of the first leg (before any later turn), metres, when stated.
    pub first_leg_m: Option<f64>,
}

/// The first heading of a route answer's intent, or `None` when it states no direction.
pub fn stated_heading(intent: &RouteIntent) -> Option<StatedHeading> {
    let heading = intent.initial?;
    let turn_rad = match intent.initial_angle_rad {
        Some(a) if a.is_finite() && heading != Heading::Straight => a,
        _ => default_turn_rad(heading),
    };
    Some(StatedHeading {
        heading,
        turn_rad,
        first_leg_m: intent.first_leg_m.filter(|d| d.is_finite() && *d > 0.0),
    })
}

/// Whether a path's initial turn falls in the stated heading's class.
pub fn agrees_with(stated: &StatedHeading, path_turn_rad: f64) -> bool {
    Heading::of_angle(path_turn_rad) == stated.heading
}

/// A straight path from the agent along `turn_rad` from its view, `length_m` long.
pub fn heading_path(pose: &Pose2, turn_rad: f64, length_m: f64) -> PathProposal {
    let dir = DVec2::from_angle(pose.yaw_rad + turn_rad);
    let end = pose.position_m + dir * length_m;
    PathProposal {
        id: HEADING_PATH_ID,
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
    use sain_models::{BuiltinLanguage, Language, RouteIntentRequest};

    /// The first heading of `answer` as the built-in language model reads it.
    fn stated(answer: &str) -> Option<StatedHeading> {
        let intent = BuiltinLanguage::new()
            .parse_route_intent(&RouteIntentRequest {
                answer: answer.into(),
                current_room: None,
            })
            .unwrap();
        stated_heading(&intent)
    }

    #[test]
    fn the_first_heading_follows_the_words() {
        let s = stated("Turn left about 70 degrees, then walk 2 meters").unwrap();
        assert_eq!(s.heading, Heading::Left);
        assert!((s.turn_rad - 70f64.to_radians()).abs() < 1e-6, "{s:?}");
        assert_eq!(s.first_leg_m, Some(2.0));
        // A small stated angle keeps the class of the word.
        let s = stated("Turn about 20 degrees to your left, then walk 3 meters").unwrap();
        assert_eq!(s.heading, Heading::Left);
        let s = stated("Walk straight ahead about 3.5 meters into the kitchen").unwrap();
        assert_eq!((s.heading, s.turn_rad), (Heading::Straight, 0.0));
        // Walking first makes the first move straight; the first leg stops at the turn.
        let s = stated("Walk 2 meters, then turn right and walk about 1.5 meters").unwrap();
        assert_eq!(s.heading, Heading::Straight);
        assert_eq!(s.first_leg_m, Some(2.0));
        let s = stated("Turn around and go into the kitchen").unwrap();
        assert_eq!(s.heading, Heading::Around);
        assert!(s.turn_rad.abs() > 2.5);
        assert!(stated("It is in the kitchen").is_none());
    }

    #[test]
    fn a_heading_path_points_along_the_turn() {
        let pose = Pose2::new(DVec2::new(1.0, 1.0), 0.0);
        let p = heading_path(&pose, std::f64::consts::FRAC_PI_2, 3.0);
        let end = p.end_in_odom_m().unwrap();
        assert!((end - DVec2::new(1.0, 4.0)).length() < 1e-9);
        let left = StatedHeading {
            heading: Heading::Left,
            turn_rad: 0.3,
            first_leg_m: None,
        };
        assert!(agrees_with(&left, 1.0));
        assert!(!agrees_with(&left, 0.0));
    }
}
