//! Frontiers: connected segments of explored free cells next to unexplored space.

use glam::DVec2;

use super::{CellIndex, CellRect, Grid, GridGeometry};

/// One frontier segment.
#[derive(Debug, Clone, PartialEq)]
pub struct Frontier {
    /// The segment's cells (8-connected).
    pub cells: Vec<CellIndex>,
    /// The cell of the segment closest to its centroid: where to go to look past it.
    pub waypoint_cell: CellIndex,
    /// Centre of the waypoint cell in the odometry frame, metres.
    pub waypoint_in_odom_m: DVec2,
    /// Mean of the segment's cell centres in the odometry frame, metres.
    pub centroid_in_odom_m: DVec2,
}

impl Frontier {
    /// Number of cells.
    pub fn size_cells(&self) -> usize {
        self.cells.len()
    }
}

/// Reusable buffers for finding frontier segments (no allocation per call once warm).
#[derive(Debug, Clone, Default)]
pub struct FrontierExtractor {
    visited: Vec<u32>,
    epoch: u32,
    stack: Vec<usize>,
    segment: Vec<usize>,
}

impl FrontierExtractor {
    /// Finds the 8-connected segments of cells inside `rect` for which `is_frontier` holds,
    /// keeps those with at least `min_cells` cells and writes them to `out` (cleared first).
    /// `is_frontier` takes row-major indices of `geometry`.
    pub fn extract(
        &mut self,
        geometry: &GridGeometry,
        rect: CellRect,
        min_cells: usize,
        is_frontier: impl Fn(usize) -> bool,
        out: &mut Vec<Frontier>,
    ) {
        out.clear();
        let n = geometry.cell_count();
        if self.visited.len() != n {
            self.visited = vec![0; n];
            self.epoch = 0;
        }
        self.epoch = self.epoch.wrapping_add(1);
        if self.epoch == 0 {
            self.visited.iter_mut().for_each(|v| *v = 0);
            self.epoch = 1;
        }
        let epoch = self.epoch;
        let r = CellRect {
            x0: rect.x0.min(geometry.width_cells),
            y0: rect.y0.min(geometry.height_cells),
            x1: rect.x1.min(geometry.width_cells),
            y1: rect.y1.min(geometry.height_cells),
        };
        let w = geometry.width_cells as usize;
        for y in r.y0..r.y1 {
            for x in r.x0..r.x1 {
                let start = y as usize * w + x as usize;
                if self.visited.get(start) == Some(&epoch) || !is_frontier(start) {
                    continue;
                }
                self.segment.clear();
                self.stack.clear();
                self.stack.push(start);
                if let Some(v) = self.visited.get_mut(start) {
                    *v = epoch;
                }
                while let Some(i) = self.stack.pop() {
                    self.segment.push(i);
                    let (cx, cy) = ((i % w) as i64, (i / w) as i64);
                    for (ox, oy) in NEIGHBOURS_8 {
                        let (nx, ny) = (cx + ox, cy + oy);
                        if nx < r.x0 as i64 || ny < r.y0 as i64 || nx >= r.x1 as i64 {
                            continue;
                        }
                        if ny >= r.y1 as i64 {
                            continue;
                        }
                        let j = ny as usize * w + nx as usize;
                        if let Some(v) = self.visited.get_mut(j) {
                            if *v != epoch && is_frontier(j) {
                                *v = epoch;
                                self.stack.push(j);
                            }
                        }
                    }
                }
                if self.segment.len() >= min_cells.max(1) {
                    out.push(make_frontier(geometry, &self.segment));
                }
            }
        }
    }
}

const NEIGHBOURS_8: [(i64, i64); 8] = [
    (-1, -1),
    (0, -1),
    (1, -1),
    (-1, 0),
    (1, 0),
    (-1, 1),
    (0, 1),
    (1, 1),
];

fn make_frontier(geometry: &GridGeometry, segment: &[usize]) -> Frontier {
    let mut cells: Vec<CellIndex> = segment
        .iter()
        .map(|&i| geometry.cell_of_linear(i))
        .collect();
    cells.sort_unstable_by_key(|c| (c.y, c.x));
    let sum = cells
        .iter()
        .fold(DVec2::ZERO, |s, c| s + geometry.odom_from_cell(*c));
    let centroid = sum / cells.len().max(1) as f64;
    let mut best = cells.first().copied().unwrap_or(CellIndex::new(0, 0));
    let mut best_d = f64::INFINITY;
    for c in &cells {
        let d = geometry.odom_from_cell(*c).distance_squared(centroid);
        if d < best_d {
            best_d = d;
            best = *c;
        }
    }
    Frontier {
        waypoint_cell: best,
        waypoint_in_odom_m: geometry.odom_from_cell(best),
        centroid_in_odom_m: centroid,
        cells,
    }
}

/// Frontier segments of a grid of frontier flags (`true` = frontier cell), at least
/// `min_cells` cells each.
pub fn frontiers_of_mask(mask: &Grid<bool>, min_cells: usize) -> Vec<Frontier> {
    let mut out = Vec::new();
    let data = mask.as_slice();
    FrontierExtractor::default().extract(
        mask.geometry(),
        mask.geometry().full_rect(),
        min_cells,
        |i| data.get(i).copied().unwrap_or(false),
        &mut out,
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_split_and_small_ones_drop() {
        let g = GridGeometry::new(0.1, DVec2::ZERO, 20, 10).unwrap();
        let mut m = Grid::filled(g, false);
        // A diagonal run of 6 cells (8-connected), a straight run of 3, and a lone cell.
        for k in 0..6 {
            *m.get_mut(CellIndex::new(k, k)).unwrap() = true;
        }
        for x in 10..13 {
            *m.get_mut(CellIndex::new(x, 2)).unwrap() = true;
        }
        *m.get_mut(CellIndex::new(18, 8)).unwrap() = true;
        let f = frontiers_of_mask(&m, 3);
        assert_eq!(f.len(), 2);
        let sizes: Vec<usize> = f.iter().map(|f| f.size_cells()).collect();
        assert!(sizes.contains(&6) && sizes.contains(&3));
        let straight = f.iter().find(|f| f.size_cells() == 3).unwrap();
        assert_eq!(straight.waypoint_cell, CellIndex::new(11, 2));
        assert!((straight.waypoint_in_odom_m - DVec2::new(1.15, 0.25)).length() < 1e-9);
    }
}
