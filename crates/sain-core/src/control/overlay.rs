//! A caller-owned overlay of cells found blocked by collisions.
//!
//! The depth map misses some obstacles (thin legs, low ledges, glass). When a FORWARD does
//! not move the base, the cells just ahead are marked here and every later planning grid
//! treats them as blocked. Cells use the obstacle map's grid (same geometry), so the overlay
//! survives planning windows of any size.

use std::collections::BTreeSet;

use glam::DVec2;

use crate::maps::{CellIndex, GridGeometry};

/// Cells blocked by experience, in the cells of one grid geometry.
#[derive(Debug, Clone, PartialEq)]
pub struct BlockedOverlay {
    geometry: GridGeometry,
    cells: BTreeSet<CellIndex>,
}

impl BlockedOverlay {
    /// An empty overlay on the given grid (normally the obstacle map's geometry).
    pub fn new(geometry: GridGeometry) -> Self {
        Self {
            geometry,
            cells: BTreeSet::new(),
        }
    }

    /// The grid the cells refer to.
    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// Whether a cell is blocked.
    pub fn contains(&self, cell: CellIndex) -> bool {
        self.cells.contains(&cell)
    }

    /// Number of blocked cells.
    pub fn len(&self) -> usize {
        self.cells.len()
    }

    /// Whether nothing is blocked.
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }

    /// The blocked cells, in order.
    pub fn cells(&self) -> impl Iterator<Item = CellIndex> + '_ {
        self.cells.iter().copied()
    }

    /// Blocks every cell whose centre lies within `radius_m` of `centre_in_odom_m` (at least
    /// the cell holding the centre). Returns the number of newly blocked cells.
    pub fn mark_disc(&mut self, centre_in_odom_m: DVec2, radius_m: f64) -> usize {
        let g = self.geometry;
        let Some(c) = g.cell_from_odom(centre_in_odom_m) else {
            return 0;
        };
        let mut added = usize::from(self.cells.insert(c));
        if !(radius_m.is_finite() && radius_m > 0.0) {
            return added;
        }
        let r = (radius_m / g.resolution_m).ceil() as i64;
        // The window is clipped to the grid (saturating), so a huge radius neither overflows
        // nor loops over cells off the map.
        let (cx, cy) = (c.x as i64, c.y as i64);
        let (x0, x1) = (cx.saturating_sub(r).max(0), cx.saturating_add(r));
        let (y0, y1) = (cy.saturating_sub(r).max(0), cy.saturating_add(r));
        let x1 = x1.min(g.width_cells as i64 - 1);
        let y1 = y1.min(g.height_cells as i64 - 1);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let cell = CellIndex::new(x as u32, y as u32);
                if g.odom_from_cell(cell).distance(centre_in_odom_m) <= radius_m
                    && self.cells.insert(cell)
                {
                    added += 1;
                }
            }
        }
        added
    }

    /// Forgets every blocked cell.
    pub fn clear(&mut self) {
        self.cells.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn disc_marks_cells_within_radius_only() {
        let g = GridGeometry::centred(0.05, 4.0).unwrap();
        let mut o = BlockedOverlay::new(g);
        assert!(o.is_empty());
        let n = o.mark_disc(DVec2::new(0.5, 0.5), 0.1);
        assert!((9..=16).contains(&n), "{n}");
        assert_eq!(o.mark_disc(DVec2::new(0.5, 0.5), 0.1), 0);
        for c in o.cells() {
            assert!(g.odom_from_cell(c).distance(DVec2::new(0.5, 0.5)) <= 0.1 + 0.036);
        }
        assert!(o.contains(g.cell_from_odom(DVec2::new(0.5, 0.5)).unwrap()));
        assert!(!o.contains(g.cell_from_odom(DVec2::new(0.8, 0.5)).unwrap()));
        assert_eq!(o.mark_disc(DVec2::new(10.0, 0.0), 0.1), 0);
        o.clear();
        assert_eq!(o.len(), 0);
    }

    #[test]
    fn huge_radius_marks_the_whole_grid_without_overflow() {
        // Before clipping the window to the grid this looped over +-i64::MAX offsets
        // (an overflow panic in debug builds, a hang in release).
        let g = GridGeometry::centred(0.5, 4.0).unwrap();
        let mut o = BlockedOverlay::new(g);
        assert_eq!(o.mark_disc(DVec2::new(0.1, -0.3), 1e300), g.cell_count());
        let mut o = BlockedOverlay::new(g);
        assert_eq!(o.mark_disc(DVec2::new(1.9, 1.9), 1e12), g.cell_count());
    }
}
