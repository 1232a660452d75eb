//! Agent motion in a house: FORWARD with sliding along obstacles, TURN_LEFT / TURN_RIGHT.
//!
//! The agent is a disc of `agent_radius_m` on the floor plane and collides with every solid
//! whose height range overlaps its body (`z_min_m < agent_height_m` and `z_max_m > 0`); it
//! must stay inside the rooms of the house. Collision tests are exact (disc against
//! rectangle or circle footprints), with a coarse bucket index for speed.
//!
//! FORWARD moves `forward_step_m` along the heading in sub-steps of at most
//! [`SUB_STEP_M`]. A sub-step that would collide first advances to the contact (bisection on
//! the free fraction), then slides: the component of the remaining motion that points into
//! each contact normal is removed, as Habitat's navmesh does, and the rest is taken as far as
//! it stays free. Every accepted position passes the exact test, so the agent never
//! penetrates, and the sub-step is far shorter than any wall is thick, so it never tunnels.
//! The heading never changes while moving; after sliding past a corner the agent resumes its
//! original direction.

use glam::DVec2;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use sain_types::pose::wrap_angle_rad;
use sain_types::{Action, Pose2};

use crate::house::{House, ObjectId};
use crate::navgrid::{NavGrid, ObstacleIndex};

/// Longest sub-step of a FORWARD motion, metres.
pub const SUB_STEP_M: f64 = 0.01;

/// Distance within which a footprint counts as touching for the sliding normals, metres.
const CONTACT_SKIN_M: f64 = 1e-4;

/// Bisection iterations when advancing to a contact (resolution `SUB_STEP_M / 2^30`).
const BISECTION_STEPS: usize = 30;

/// Errors of navigation, geodesics and view points.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum NavError {
    /// A configuration field is out of range.
    #[error("invalid navigation configuration: `{field}` {reason}")]
    InvalidConfig {
        /// The offending field.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// The house bounds are empty or not finite.
    #[error("house bounds are empty or not finite")]
    EmptyBounds,
    /// The grid would have too many cells.
    #[error("navigation grid would have {cells} cells, more than the limit")]
    GridTooLarge {
        /// Number of cells requested.
        cells: u64,
    },
    /// No geodesic source maps to a free cell.
    #[error("no geodesic source lies on or near a free cell of the navigation grid")]
    NoSourceOnGrid,
    /// The object id is not in the house.
    #[error("unknown object {0:?}")]
    UnknownObject(ObjectId),
}

/// Parameters of the agent's body and motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NavigationConfig {
    /// Radius of the agent's disc, metres.
    pub agent_radius_m: f64,
    /// Height of the agent's body, metres: solids whose `z_min_m` is below it block the body.
    pub agent_height_m: f64,
    /// Length of one FORWARD action, metres.
    pub forward_step_m: f64,
    /// Rotation of one TURN_LEFT / TURN_RIGHT action, degrees.
    pub turn_angle_deg: f64,
    /// Side of a cell of the navigation grid, metres.
    pub grid_cell_m: f64,
}

impl Default for NavigationConfig {
    fn default() -> Self {
        Self {
            agent_radius_m: 0.1,
            agent_height_m: 1.5,
            forward_step_m: 0.25,
            turn_angle_deg: 30.0,
            grid_cell_m: 0.05,
        }
    }
}

/// Checks that `value` is finite and within `(low, high]`.
pub(crate) fn check_range(
    field: &'static str,
    value: f64,
    low_exclusive: f64,
    high: f64,
) -> Result<(), NavError> {
    if value.is_finite() && value > low_exclusive && value <= high {
        Ok(())
    } else {
        Err(NavError::InvalidConfig {
            field,
            reason: format!("must lie in ({low_exclusive}, {high}], got {value}"),
        })
    }
}

impl NavigationConfig {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), NavError> {
        check_range("agent_radius_m", self.agent_radius_m, 0.0, 2.0)?;
        check_range("agent_height_m", self.agent_height_m, 0.0, 10.0)?;
        check_range("forward_step_m", self.forward_step_m, 0.0, 5.0)?;
        check_range("turn_angle_deg", self.turn_angle_deg, 0.0, 180.0)?;
        check_range("grid_cell_m", self.grid_cell_m, 0.0, 1.0)?;
        Ok(())
    }
}

/// Outcome of one action.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepResult {
    /// The pose after the action.
    pub pose: Pose2,
    /// Whether a FORWARD fell short of its full step because of an obstacle.
    pub collided: bool,
    /// Straight-line distance between the start and end positions, metres.
    pub distance_moved_m: f64,
}

/// Moves the agent in one house. Owns copies of the obstacles and the grid.
#[derive(Debug, Clone)]
pub struct Navigator {
    config: NavigationConfig,
    obstacles: ObstacleIndex,
    grid: NavGrid,
}

impl Navigator {
    /// Builds the obstacle index and the navigation grid of `house`.
    pub fn new(house: &House, config: NavigationConfig) -> Result<Self, NavError> {
        config.validate()?;
        NavGrid::dimensions(house.bounds, config.grid_cell_m)?;
        let obstacles = ObstacleIndex::new(house, config.agent_radius_m, config.agent_height_m);
        let grid = NavGrid::from_obstacles(house.bounds, &obstacles, config.grid_cell_m)?;
        Ok(Self {
            config,
            obstacles,
            grid,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &NavigationConfig {
        &self.config
    }

    /// The configuration-space grid.
    pub fn grid(&self) -> &NavGrid {
        &self.grid
    }

    /// The exact obstacle set.
    pub fn obstacles(&self) -> &ObstacleIndex {
        &self.obstacles
    }

    /// Exact test: the agent disc at `p_m` is inside the house and overlaps no blocking solid.
    pub fn is_navigable(&self, p_m: DVec2) -> bool {
        self.obstacles.is_navigable(p_m)
    }

    /// Applies one action. FORWARD moves with sliding; TURN_LEFT rotates counter-clockwise
    /// (+yaw), TURN_RIGHT clockwise; STOP and ASK leave the pose unchanged.
    pub fn step(&self, pose: Pose2, action: &Action) -> StepResult {
        let turn_rad = self.config.turn_angle_deg.to_radians();
        let unchanged = StepResult {
            pose,
            collided: false,
            distance_moved_m: 0.0,
        };
        match action {
            Action::Stop | Action::Ask { .. } => unchanged,
            Action::TurnLeft => StepResult {
                pose: Pose2::new(pose.position_m, wrap_angle_rad(pose.yaw_rad + turn_rad)),
                ..unchanged
            },
            Action::TurnRight => StepResult {
                pose: Pose2::new(pose.position_m, wrap_angle_rad(pose.yaw_rad - turn_rad)),
                ..unchanged
            },
            Action::Forward => {
                let end = self.slide(pose.position_m, pose.heading(), self.config.forward_step_m);
                let moved = (end - pose.position_m).length();
                StepResult {
                    pose: Pose2::new(end, pose.yaw_rad),
                    collided: moved < self.config.forward_step_m - 1e-6,
                    distance_moved_m: moved,
                }
            }
        }
    }

    /// Moves from `start` up to `length_m` along the unit `direction`, sliding along
    /// obstacles. Returns the end position (the start itself if it is not navigable).
    pub fn slide(&self, start: DVec2, direction: DVec2, length_m: f64) -> DVec2 {
        if !self.is_navigable(start)
            || !direction.is_finite()
            || length_m.is_nan()
            || length_m <= 0.0
        {
            return start;
        }
        let n = (length_m / SUB_STEP_M).ceil().clamp(1.0, 1e6) as usize;
        let sub = direction.normalize_or_zero() * (length_m / n as f64);
        let mut p = start;
        for _ in 0..n {
            p = self.sub_step(p, sub);
        }
        p
    }

    /// One sub-step from the navigable `p` by `v`.
    fn sub_step(&self, p: DVec2, v: DVec2) -> DVec2 {
        let target = p + v;
        if self.is_navigable(target) {
            return target;
        }
        let t = self.free_fraction(p, v);
        let q = p + v * t;
        let mut rest = v * (1.0 - t);
        for _ in 0..3 {
            let mut changed = false;
            for n in self.obstacles.contact_normals(q, CONTACT_SKIN_M) {
                let into = rest.dot(n);
                if into < 0.0 {
                    rest -= n * into;
                    changed = true;
                }
            }
            if rest.length_squared() < 1e-24 {
                return q;
            }
            if self.is_navigable(q + rest) {
                return q + rest;
            }
            if !changed {
                break;
            }
        }
        let s = self.free_fraction(q, rest);
        q + rest * s
    }

    /// The largest `t` in `[0, 1]` (to bisection resolution) with `p + t v` navigable, given
    /// that `p` is navigable.
    fn free_fraction(&self, p: DVec2, v: DVec2) -> f64 {
        if self.is_navigable(p + v) {
            return 1.0;
        }
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..BISECTION_STEPS {
            let mid = 0.5 * (lo + hi);
            if self.is_navigable(p + v * mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builder::fixtures;
    use crate::catalogue::{Category, Colour, RoomType};
    use crate::geometry::{Footprint, Prism, Rect};
    use crate::house::{RoomId, Solid, SolidOwner};
    use proptest::prelude::*;
    use std::f64::consts::PI;

    fn nav(house: &House) -> Navigator {
        Navigator::new(house, NavigationConfig::default()).unwrap()
    }

    #[test]
    fn config_validation_names_the_field() {
        let bad = NavigationConfig {
            grid_cell_m: 0.0,
            ..NavigationConfig::default()
        };
        match bad.validate() {
            Err(NavError::InvalidConfig { field, .. }) => assert_eq!(field, "grid_cell_m"),
            other => panic!("{other:?}"),
        }
        let bad = NavigationConfig {
            agent_radius_m: f64::NAN,
            ..NavigationConfig::default()
        };
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .contains("agent_radius_m"));
        assert!(NavigationConfig::default().validate().is_ok());
        let parsed: Result<NavigationConfig, _> =
            serde_json::from_str(r#"{"agent_radius_m": 0.2, "speed": 1}"#);
        assert!(parsed.is_err());
        let parsed: NavigationConfig = serde_json::from_str(r#"{"agent_radius_m": 0.2}"#).unwrap();
        assert_eq!(parsed.agent_radius_m, 0.2);
        assert_eq!(parsed.forward_step_m, 0.25);
    }

    #[test]
    fn forward_in_open_space_moves_a_full_step() {
        let house = fixtures::empty_room(4.0, 4.0).build();
        let n = nav(&house);
        let pose = Pose2::new(DVec2::new(2.0, 2.0), PI / 3.0);
        let r = n.step(pose, &Action::Forward);
        assert!(!r.collided);
        assert!((r.distance_moved_m - 0.25).abs() < 1e-9);
        let expected = DVec2::new(2.0, 2.0) + 0.25 * DVec2::new((PI / 3.0).cos(), (PI / 3.0).sin());
        assert!((r.pose.position_m - expected).length() < 1e-9);
        assert_eq!(r.pose.yaw_rad, pose.yaw_rad);
    }

    #[test]
    fn turning_leaves_position_unchanged() {
        let house = fixtures::empty_room(4.0, 4.0).build();
        let n = nav(&house);
        let pose = Pose2::new(DVec2::new(1.0, 2.0), 0.2);
        let l = n.step(pose, &Action::TurnLeft);
        assert_eq!(l.pose.position_m, pose.position_m);
        assert!((l.pose.yaw_rad - (0.2 + PI / 6.0)).abs() < 1e-12);
        let r = n.step(pose, &Action::TurnRight);
        assert_eq!(r.pose.position_m, pose.position_m);
        assert!((r.pose.yaw_rad - (0.2 - PI / 6.0)).abs() < 1e-12);
        for a in [
            Action::Stop,
            Action::Ask {
                question: "where?".into(),
            },
        ] {
            let s = n.step(pose, &a);
            assert_eq!(s.pose, pose);
            assert!(!s.collided);
        }
        // Twelve left turns come back to the start heading.
        let mut p = pose;
        for _ in 0..12 {
            p = n.step(p, &Action::TurnLeft).pose;
        }
        assert!(wrap_angle_rad(p.yaw_rad - pose.yaw_rad).abs() < 1e-9);
    }

    #[test]
    fn sliding_along_a_wall_at_45_degrees() {
        // Wall x = 0, inner face at x = 0.05; the disc centre cannot go below x = 0.15.
        let house = fixtures::empty_room(4.0, 4.0).build();
        let n = nav(&house);
        let mut pose = Pose2::new(DVec2::new(0.4, 1.0), 0.75 * PI);
        let mut collided_once = false;
        for _ in 0..6 {
            let before = pose.position_m;
            let r = n.step(pose, &Action::Forward);
            pose = r.pose;
            assert!(n.is_navigable(pose.position_m));
            assert!(pose.position_m.y > before.y + 0.1, "y must keep growing");
            collided_once |= r.collided;
        }
        assert!(collided_once);
        assert!(
            (pose.position_m.x - 0.15).abs() < 1e-6,
            "x = {}",
            pose.position_m.x
        );
        // In contact, each step slides by the tangential part 0.25 cos 45.
        let r = n.step(pose, &Action::Forward);
        assert!(r.collided);
        assert!((r.pose.position_m.y - pose.position_m.y - 0.25 / 2f64.sqrt()).abs() < 1e-3);
        assert!((r.pose.position_m.x - 0.15).abs() < 1e-6);
    }

    #[test]
    fn forward_into_a_corner_stops() {
        let house = fixtures::empty_room(4.0, 4.0).build();
        let n = nav(&house);
        let mut pose = Pose2::new(DVec2::new(0.6, 0.6), -0.75 * PI);
        for _ in 0..6 {
            pose = n.step(pose, &Action::Forward).pose;
        }
        assert!(
            (pose.position_m - DVec2::splat(0.15)).length() < 1e-3,
            "{pose:?}"
        );
        let r = n.step(pose, &Action::Forward);
        assert!(r.collided);
        assert!(r.distance_moved_m < 1e-3);
        // Straight into a wall: no motion at all once in contact.
        let head_on = Pose2::new(DVec2::new(2.0, 0.15), -PI / 2.0);
        let r = n.step(head_on, &Action::Forward);
        assert!(r.collided && r.distance_moved_m < 1e-9);
    }

    #[test]
    fn slides_around_a_round_obstacle_and_passes_under_a_high_one() {
        let mut b = fixtures::empty_room(4.0, 4.0);
        let round = Solid {
            prism: Prism {
                footprint: Footprint::Circle {
                    centre: DVec2::new(2.0, 2.0),
                    radius_m: 0.3,
                },
                z_min_m: 0.0,
                z_max_m: 1.0,
            },
            rgb: [0, 0, 0],
            texture: crate::catalogue::Texture::Smooth,
            owner: SolidOwner::Wall,
        };
        let high = fixtures::box_solid(
            Rect::from_corners(DVec2::new(0.0, 3.0), DVec2::new(4.0, 3.2)),
            1.8,
            2.5,
            Colour::White,
        );
        let ann = fixtures::annotation(Category::Table, RoomType::LivingRoom, Colour::Red);
        b.add_object(RoomId(0), vec![round, high], ann);
        let house = b.build();
        let n = nav(&house);
        // Slightly off-centre approach: slides around the disc, never closer than 0.4.
        let mut pose = Pose2::new(DVec2::new(0.5, 2.05), 0.0);
        for _ in 0..12 {
            pose = n.step(pose, &Action::Forward).pose;
            assert!((pose.position_m - DVec2::new(2.0, 2.0)).length() >= 0.4 - 1e-9);
        }
        assert!(pose.position_m.x > 2.0, "got past the disc: {pose:?}");
        // The high shelf does not block.
        let under = n.step(Pose2::new(DVec2::new(1.0, 2.9), PI / 2.0), &Action::Forward);
        assert!(!under.collided);
    }

    #[test]
    fn passes_through_a_doorway_and_not_through_the_wall() {
        let house = fixtures::two_rooms(4.0).build();
        let n = nav(&house);
        let mut pose = Pose2::new(DVec2::new(3.0, 2.0), 0.0);
        for _ in 0..8 {
            pose = n.step(pose, &Action::Forward).pose;
        }
        assert!((pose.position_m - DVec2::new(5.0, 2.0)).length() < 1e-9);
        let mut pose = Pose2::new(DVec2::new(3.0, 1.0), 0.0);
        for _ in 0..8 {
            pose = n.step(pose, &Action::Forward).pose;
        }
        assert!((pose.position_m.x - (4.0 - 0.15)).abs() < 1e-6);
        assert!(!n.is_navigable(DVec2::new(-0.5, 1.0)));
    }

    #[test]
    fn never_tunnels_through_a_thin_wall_even_with_long_steps() {
        let mut house = fixtures::empty_room(4.0, 4.0).build();
        // A 1 cm thick full-height partition at x = 2.
        house.walls.push(fixtures::box_solid(
            Rect::from_corners(DVec2::new(1.995, 0.0), DVec2::new(2.005, 4.0)),
            0.0,
            2.5,
            Colour::White,
        ));
        let config = NavigationConfig {
            forward_step_m: 1.0,
            ..NavigationConfig::default()
        };
        let n = Navigator::new(&house, config).unwrap();
        let mut pose = Pose2::new(DVec2::new(1.0, 2.0), 0.05);
        for _ in 0..5 {
            let r = n.step(pose, &Action::Forward);
            assert!(n.is_navigable(r.pose.position_m));
            pose = r.pose;
        }
        assert!(pose.position_m.x < 2.0 - 0.1 + 1e-9, "{pose:?}");
        assert!(pose.position_m.x > 1.89, "{pose:?}");
    }

    fn action_strategy() -> impl Strategy<Value = Action> {
        prop_oneof![
            6 => Just(Action::Forward),
            2 => Just(Action::TurnLeft),
            2 => Just(Action::TurnRight),
            1 => Just(Action::Stop),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn random_actions_never_penetrate(
            start_x in 0.3f64..7.7,
            start_y in 0.3f64..3.7,
            yaw in -PI..PI,
            actions in proptest::collection::vec(action_strategy(), 1..80),
        ) {
            let mut b = fixtures::two_rooms(4.0);
            let ann = fixtures::annotation(Category::Cabinet, RoomType::LivingRoom, Colour::Red);
            b.add_object(RoomId(0), vec![fixtures::box_solid(
                Rect::from_centre_size(DVec2::new(2.0, 2.0), DVec2::new(0.6, 1.0)), 0.0, 1.0, Colour::Red)], ann.clone());
            b.add_object(RoomId(1), vec![fixtures::box_solid(
                Rect::from_centre_size(DVec2::new(6.0, 1.0), DVec2::new(0.4, 0.4)), 0.0, 1.0, Colour::Red)], ann);
            let house = b.build();
            let n = nav(&house);
            let start = DVec2::new(start_x, start_y);
            prop_assume!(n.is_navigable(start));
            let mut pose = Pose2::new(start, yaw);
            for a in &actions {
                let r = n.step(pose, a);
                prop_assert!(n.is_navigable(r.pose.position_m), "{:?} -> {:?}", pose, r.pose);
                prop_assert!(r.distance_moved_m <= 0.25 + 1e-9);
                pose = r.pose;
            }
        }
    }
}
