//! Corridors: centrelines in the odometry frame that the route and history masks are drawn
//! around.
//!
//! The short-term corridor `C*` is the selected path's polyline. The history corridor
//! `C-bar` is the same polyline extended straight on from its end, along the path's terminal
//! direction, by `history_extension_m`: the direction the route answer pointed keeps its
//! (decaying) weight after the agent has walked the path.

use glam::DVec2;
use serde::{Deserialize, Serialize};

use super::polyline::{distance_to_polyline_m, polyline_length_m};
use super::{PathProposal, RouteConfig};

/// A corridor centreline.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Corridor {
    /// The centreline in the odometry frame, metres, from its start to its end.
    pub centreline_in_odom_m: Vec<DVec2>,
}

impl Corridor {
    /// A corridor along the given points.
    pub fn new(centreline_in_odom_m: Vec<DVec2>) -> Self {
        Self {
            centreline_in_odom_m,
        }
    }

    /// The short-term corridor `C*` of a path: its polyline.
    pub fn of_path(path: &PathProposal) -> Self {
        Self::new(path.polyline_in_odom_m.clone())
    }

    /// The history corridor `C-bar` of a path: its polyline, then `history_extension_m`
    /// straight on along its terminal direction (the heading of its last
    /// `heading_window_m`). Without a terminal direction (a path shorter than a millimetre)
    /// there is no extension.
    pub fn history_of_path(path: &PathProposal, config: &RouteConfig) -> Self {
        let mut points = path.polyline_in_odom_m.clone();
        if let (Some(end), Some(heading)) = (
            path.end_in_odom_m(),
            path.terminal_heading_rad(config.heading_window_m),
        ) {
            if config.history_extension_m > 0.0 {
                let dir = DVec2::from_angle(heading);
                points.push(end + dir * config.history_extension_m);
            }
        }
        Self::new(points)
    }

    /// Whether it has no points.
    pub fn is_empty(&self) -> bool {
        self.centreline_in_odom_m.is_empty()
    }

    /// Length of the centreline, metres.
    pub fn length_m(&self) -> f64 {
        polyline_length_m(&self.centreline_in_odom_m)
    }

    /// Its first point.
    pub fn start_in_odom_m(&self) -> Option<DVec2> {
        self.centreline_in_odom_m.first().copied()
    }

    /// Its last point (the corridor endpoint).
    pub fn end_in_odom_m(&self) -> Option<DVec2> {
        self.centreline_in_odom_m.last().copied()
    }

    /// Distance from a point to the centreline, metres (`None` for an empty corridor).
    pub fn distance_m(&self, point_in_odom_m: DVec2) -> Option<f64> {
        distance_to_polyline_m(&self.centreline_in_odom_m, point_in_odom_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::route::{BranchId, PathEnd, PathId};

    fn l_path() -> PathProposal {
        PathProposal {
            id: PathId(0),
            first_branch: BranchId(0),
            nodes: Vec::new(),
            polyline_in_odom_m: vec![
                DVec2::ZERO,
                DVec2::new(2.0, 0.0),
                DVec2::new(2.0, 1.0),
                DVec2::new(2.0, 3.0),
            ],
            length_m: 5.0,
            turns: Vec::new(),
            end: PathEnd::Leaf,
        }
    }

    #[test]
    fn the_history_corridor_extends_along_the_terminal_direction() {
        let config = RouteConfig {
            history_extension_m: 4.0,
            ..Default::default()
        };
        let path = l_path();
        let short = Corridor::of_path(&path);
        assert_eq!(short.end_in_odom_m(), Some(DVec2::new(2.0, 3.0)));
        assert!((short.length_m() - 5.0).abs() < 1e-12);
        let history = Corridor::history_of_path(&path, &config);
        let end = history.end_in_odom_m().unwrap();
        assert!(end.distance(DVec2::new(2.0, 7.0)) < 1e-9, "{end}");
        assert!((history.length_m() - 9.0).abs() < 1e-9);
        // A point beyond the path's end is near the history corridor only.
        let beyond = DVec2::new(2.0, 6.0);
        assert!(short.distance_m(beyond).unwrap() > 2.9);
        assert!(history.distance_m(beyond).unwrap() < 1e-9);
        // No extension asked: the history corridor is the path.
        let none = RouteConfig {
            history_extension_m: 0.0,
            ..Default::default()
        };
        assert_eq!(Corridor::history_of_path(&path, &none), short);
        assert_eq!(Corridor::default().distance_m(DVec2::ZERO), None);
    }
}
