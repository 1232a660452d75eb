//! The room mask `M_room(x) = 1 + beta_room 1[x in R*]` for the target-relevant room R*.

use glam::DVec2;

use super::neighbourhood::disc_mean;
use crate::maps::{Grid, GridGeometry, RoomMap};

/// The room mask over the maps' grid, reading membership from a room's region mask (which
/// may be coarser than the map: a map cell is in R* when its centre falls in a region cell).
#[derive(Debug, Clone, Copy)]
pub struct RoomMask<'a> {
    map_geometry: GridGeometry,
    region: &'a Grid<bool>,
    beta_room: f64,
}

impl<'a> RoomMask<'a> {
    /// The mask of a region (`true` = in R*) on the maps' grid, with bonus `beta_room`.
    ///
    /// ```
    /// use glam::DVec2;
    /// use sain_core::{Grid, GridGeometry};
    /// use sain_core::scoring::RoomMask;
    /// let map = GridGeometry::new(0.05, DVec2::ZERO, 100, 100).unwrap();
    /// let region = Grid::filled(GridGeometry::new(0.1, DVec2::ZERO, 10, 10).unwrap(), true);
    /// let mask = RoomMask::new(map, &region, 0.25);
    /// assert_eq!(mask.value_at_odom(DVec2::new(0.5, 0.5)), 1.25);
    /// assert_eq!(mask.value_at_odom(DVec2::new(2.0, 0.5)), 1.0);
    /// ```
    pub fn new(map_geometry: GridGeometry, region: &'a Grid<bool>, beta_room: f64) -> Self {
        Self {
            map_geometry,
            region,
            beta_room: if beta_room.is_finite() {
                beta_room
            } else {
                0.0
            },
        }
    }

    /// The mask of the room map's selected target room R*, or `None` when none is selected.
    pub fn of_target_room(
        map_geometry: GridGeometry,
        rooms: &'a RoomMap,
        beta_room: f64,
    ) -> Option<Self> {
        let room = rooms.room(rooms.target_room()?)?;
        Some(Self::new(map_geometry, &room.mask, beta_room))
    }

    /// Whether an odometry-frame point lies in R*.
    pub fn contains(&self, point_in_odom_m: DVec2) -> bool {
        self.region
            .at_odom(point_in_odom_m)
            .copied()
            .unwrap_or(false)
    }

    /// `M_room` at a point.
    pub fn value_at_odom(&self, point_in_odom_m: DVec2) -> f64 {
        if self.contains(point_in_odom_m) {
            1.0 + self.beta_room
        } else {
            1.0
        }
    }

    /// Mean of `M_room` over the map cells within `radius_m` of a point:
    /// `1 + beta_room * (fraction of the disc in R*)`; `None` when no cell is on the map.
    pub fn mean_around(&self, centre_in_odom_m: DVec2, radius_m: f64) -> Option<f64> {
        disc_mean(&self.map_geometry, centre_in_odom_m, radius_m, |c| {
            self.value_at_odom(self.map_geometry.odom_from_cell(c))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::maps::CellIndex;

    fn region() -> Grid<bool> {
        // R* = x in [1, 2) m of a 0.1 m region grid over [0, 3) x [0, 1) m.
        let g = GridGeometry::new(0.1, DVec2::ZERO, 30, 10).unwrap();
        let mut m = Grid::filled(g, false);
        for y in 0..10 {
            for x in 10..20 {
                *m.get_mut(CellIndex::new(x, y)).unwrap() = true;
            }
        }
        m
    }

    #[test]
    fn bonus_inside_and_one_outside() {
        let map = GridGeometry::new(0.05, DVec2::new(-1.0, -1.0), 100, 60).unwrap();
        let r = region();
        let mask = RoomMask::new(map, &r, 0.25);
        assert_eq!(mask.value_at_odom(DVec2::new(1.5, 0.5)), 1.25);
        assert_eq!(mask.value_at_odom(DVec2::new(0.5, 0.5)), 1.0);
        assert_eq!(mask.value_at_odom(DVec2::new(1.5, 1.5)), 1.0); // off the region grid
        assert_eq!(mask.value_at_odom(DVec2::new(f64::NAN, 0.0)), 1.0);
        // A disc straddling the room's edge at x = 1 m: half of it inside.
        let m = mask.mean_around(DVec2::new(1.0, 0.5), 0.3).unwrap();
        assert!((m - 1.125).abs() < 0.02, "{m}");
        assert_eq!(mask.mean_around(DVec2::new(1.5, 0.5), 0.2), Some(1.25));
        assert_eq!(mask.mean_around(DVec2::new(40.0, 0.5), 0.2), None);
    }
}
