//! The planning grid: free, unknown and blocked cells of a window of the obstacle map.
//!
//! A cell is **blocked** when the obstacle map inflated it (within the agent radius of an
//! obstacle, so the base centre may not go there) or a caller-owned [`BlockedOverlay`]
//! marks it, **free** when it was explored and is not blocked, and **unknown** otherwise.
//! Whether unknown cells may be crossed is the planner's choice. Cells off the grid are
//! blocked. The grid has its own geometry (a window of the map, same resolution and cell
//! alignment); every position in and out of it is in the odometry frame.

use glam::DVec2;

use super::{BlockedOverlay, ControlError};
use crate::maps::distance::{chamfer_distance, CHAMFER_UNITS_PER_CELL};
use crate::maps::obstacle::cell_flags::{EXPLORED, INFLATED};
use crate::maps::{CellIndex, CellRect, Grid, GridGeometry, ObstacleMap};

/// What the planner knows about one cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CellClass {
    /// Explored and outside every inflated obstacle.
    Free,
    /// Not explored yet.
    Unknown,
    /// Inflated obstacle, or marked blocked by a collision.
    Blocked,
}

/// A planning grid in the odometry frame.
#[derive(Debug, Clone, PartialEq)]
pub struct NavGrid {
    cells: Grid<CellClass>,
}

impl NavGrid {
    /// Wraps a grid of cell classes.
    pub fn new(cells: Grid<CellClass>) -> Self {
        Self { cells }
    }

    /// A fully known grid: `true` is free, `false` blocked.
    pub fn from_free_mask(free: &Grid<bool>) -> Self {
        let data = free
            .as_slice()
            .iter()
            .map(|&f| {
                if f {
                    CellClass::Free
                } else {
                    CellClass::Blocked
                }
            })
            .collect();
        Self {
            cells: Grid::from_raw(*free.geometry(), data)
                .unwrap_or_else(|_| Grid::filled(*free.geometry(), CellClass::Blocked)),
        }
    }

    /// The cells of `rect` of the obstacle map (clamped to the map), with the overlay's cells
    /// blocked when it shares the map's cell alignment.
    pub fn from_obstacle_map(
        map: &ObstacleMap,
        rect: CellRect,
        overlay: Option<&BlockedOverlay>,
    ) -> Result<Self, ControlError> {
        let mg = *map.geometry();
        let geometry = mg.window(&rect)?;
        let (ox, oy) = mg.offset_of(&geometry).unwrap_or((0, 0));
        let flags = map.flags();
        let mw = mg.width_cells as usize;
        let mut data = Vec::with_capacity(geometry.cell_count());
        for y in 0..geometry.height_cells as i64 {
            let row = (y + oy) as usize * mw;
            for x in 0..geometry.width_cells as i64 {
                let f = flags
                    .get(row + (x + ox) as usize)
                    .copied()
                    .unwrap_or(INFLATED);
                data.push(if f & INFLATED != 0 {
                    CellClass::Blocked
                } else if f & EXPLORED != 0 {
                    CellClass::Free
                } else {
                    CellClass::Unknown
                });
            }
        }
        let mut cells = Grid::from_raw(geometry, data)?;
        if let Some(o) = overlay {
            if let Some((dx, dy)) = geometry.offset_of(o.geometry()) {
                for c in o.cells() {
                    let (x, y) = (c.x as i64 + dx, c.y as i64 + dy);
                    if x >= 0 && y >= 0 {
                        if let Some(v) = cells.get_mut(CellIndex::new(x as u32, y as u32)) {
                            *v = CellClass::Blocked;
                        }
                    }
                }
            }
        }
        Ok(Self { cells })
    }

    /// The window of the obstacle map covering the explored rectangle and every given point,
    /// grown by `margin_m` (see [`NavGrid::from_obstacle_map`]).
    pub fn around(
        map: &ObstacleMap,
        points_in_odom_m: &[DVec2],
        margin_m: f64,
        overlay: Option<&BlockedOverlay>,
    ) -> Result<Self, ControlError> {
        let g = map.geometry();
        let mut rect = map.explored_rect();
        for p in points_in_odom_m {
            if let Some(c) = g.cell_from_odom(*p) {
                let r = CellRect::of_cell(c);
                rect = Some(rect.map_or(r, |a| a.union(&r)));
            }
        }
        let margin = if margin_m.is_finite() && margin_m > 0.0 {
            (margin_m / g.resolution_m).ceil().min(u32::MAX as f64) as u32
        } else {
            0
        };
        let rect = rect
            .unwrap_or_else(|| {
                CellRect::of_cell(CellIndex::new(g.width_cells / 2, g.height_cells / 2))
            })
            .expanded(margin, g.width_cells, g.height_cells);
        Self::from_obstacle_map(map, rect, overlay)
    }

    /// Where the grid lies.
    pub fn geometry(&self) -> &GridGeometry {
        self.cells.geometry()
    }

    /// The class of a cell (blocked off the grid).
    pub fn class(&self, cell: CellIndex) -> CellClass {
        self.cells.get(cell).copied().unwrap_or(CellClass::Blocked)
    }

    /// The class at signed cell coordinates (blocked off the grid).
    pub fn class_signed(&self, x: i64, y: i64) -> CellClass {
        self.cells
            .get_signed(x, y)
            .copied()
            .unwrap_or(CellClass::Blocked)
    }

    /// Whether the base centre may enter the cell at signed coordinates.
    pub fn passable_signed(&self, x: i64, y: i64, unknown_traversable: bool) -> bool {
        match self.class_signed(x, y) {
            CellClass::Free => true,
            CellClass::Unknown => unknown_traversable,
            CellClass::Blocked => false,
        }
    }

    /// Whether the base centre may enter the cell.
    pub fn passable(&self, cell: CellIndex, unknown_traversable: bool) -> bool {
        self.passable_signed(cell.x as i64, cell.y as i64, unknown_traversable)
    }

    /// The cell holding an odometry-frame point, or `None` off the grid.
    pub fn cell_of(&self, point_in_odom_m: DVec2) -> Option<CellIndex> {
        self.geometry().cell_from_odom(point_in_odom_m)
    }

    /// The odometry-frame centre of a cell, metres.
    pub fn centre_of(&self, cell: CellIndex) -> DVec2 {
        self.geometry().odom_from_cell(cell)
    }

    /// Sets a cell's class (ignored off the grid).
    pub fn set(&mut self, cell: CellIndex, class: CellClass) {
        if let Some(v) = self.cells.get_mut(cell) {
            *v = class;
        }
    }

    /// A copy with every cell within `radius_m` of a blocked cell blocked too (3-4 chamfer
    /// distance, so the margin is exact along the axes and up to 8 % short diagonally).
    pub fn dilated(&self, radius_m: f64) -> NavGrid {
        if !(radius_m.is_finite() && radius_m > 0.0) {
            return self.clone();
        }
        let g = *self.geometry();
        let open: Vec<bool> = self
            .as_slice()
            .iter()
            .map(|c| *c != CellClass::Blocked)
            .collect();
        let Ok(open) = Grid::from_raw(g, open) else {
            return self.clone();
        };
        let d = chamfer_distance(&open);
        let limit = radius_m / g.resolution_m * CHAMFER_UNITS_PER_CELL as f64;
        let data = self
            .as_slice()
            .iter()
            .zip(d.as_slice())
            .map(|(c, &du)| {
                if (du as f64) <= limit {
                    CellClass::Blocked
                } else {
                    *c
                }
            })
            .collect();
        match Grid::from_raw(g, data) {
            Ok(cells) => NavGrid { cells },
            Err(_) => self.clone(),
        }
    }

    /// The classes, row-major.
    pub fn as_slice(&self) -> &[CellClass] {
        self.cells.as_slice()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::maps::ObstacleMapConfig;

    #[test]
    fn obstacle_map_window_classes_and_overlay() {
        let mut map = ObstacleMap::new(ObstacleMapConfig {
            size_m: 10.0,
            ..Default::default()
        })
        .unwrap();
        let g = *map.geometry();
        let free: Vec<CellIndex> = (90..110)
            .flat_map(|y| (90..110).map(move |x| CellIndex::new(x, y)))
            .collect();
        map.paint(free, false);
        map.paint([CellIndex::new(100, 100)], true);
        let mut overlay = BlockedOverlay::new(g);
        overlay.mark_disc(g.odom_from_cell(CellIndex::new(93, 93)), 0.0);
        let nav = NavGrid::around(&map, &[], 0.5, Some(&overlay)).unwrap();
        let at = |c: CellIndex| nav.class(nav.cell_of(g.odom_from_cell(c)).unwrap());
        assert_eq!(at(CellIndex::new(95, 95)), CellClass::Free);
        assert_eq!(at(CellIndex::new(100, 100)), CellClass::Blocked);
        // Inflated by the 0.1 m agent radius (2 cells).
        assert_eq!(at(CellIndex::new(102, 100)), CellClass::Blocked);
        assert_eq!(at(CellIndex::new(103, 100)), CellClass::Free);
        assert_eq!(at(CellIndex::new(93, 93)), CellClass::Blocked);
        assert_eq!(at(CellIndex::new(85, 100)), CellClass::Unknown);
        assert_eq!(nav.geometry().width_cells, 20 + 2 * 10);
        assert!(!nav.passable_signed(-1, 0, true));
        assert!(nav.passable(
            nav.cell_of(g.odom_from_cell(CellIndex::new(85, 100)))
                .unwrap(),
            true
        ));
    }
}
