//! Metric 2D grids on the floor plane of the odometry frame.
//!
//! Two frames meet here: the **odometry frame** (metres, `x`/`y` on the floor, the episode's
//! start pose at the origin) and the **grid frame** (integer cells; cell `(x, y)` covers
//! `origin + [x, x+1) * resolution` by `origin + [y, y+1) * resolution`). Cell columns `x` grow
//! along odometry `+x`, rows `y` along odometry `+y`; drawings flip rows so that `+y` is up.

use glam::DVec2;
use serde::{Deserialize, Serialize};

use super::MapError;

/// The 8 neighbours of a cell as `(dx, dy)`, clockwise from `(0, -1)` (the order the
/// skeleton's crossing-number tests and the graph's walks rely on).
pub const RING_8: [(i64, i64); 8] = [
    (0, -1),
    (1, -1),
    (1, 0),
    (1, 1),
    (0, 1),
    (-1, 1),
    (-1, 0),
    (-1, -1),
];

/// Largest number of cells one grid may hold (a 400 m square at 0.05 m).
pub const MAX_GRID_CELLS: u64 = 64_000_000;

/// Index of one cell: column `x` along odometry `+x`, row `y` along odometry `+y`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct CellIndex {
    /// Column, cells.
    pub x: u32,
    /// Row, cells.
    pub y: u32,
}

impl CellIndex {
    /// Creates a cell index.
    pub fn new(x: u32, y: u32) -> Self {
        Self { x, y }
    }
}

/// A half-open rectangle of cells `[x0, x1) x [y0, y1)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct CellRect {
    /// First column.
    pub x0: u32,
    /// First row.
    pub y0: u32,
    /// One past the last column.
    pub x1: u32,
    /// One past the last row.
    pub y1: u32,
}

impl CellRect {
    /// The rectangle holding exactly one cell.
    pub fn of_cell(cell: CellIndex) -> Self {
        Self {
            x0: cell.x,
            y0: cell.y,
            x1: cell.x.saturating_add(1),
            y1: cell.y.saturating_add(1),
        }
    }

    /// Whether the rectangle holds no cell.
    pub fn is_empty(&self) -> bool {
        self.x1 <= self.x0 || self.y1 <= self.y0
    }

    /// Width, cells.
    pub fn width_cells(&self) -> u32 {
        self.x1.saturating_sub(self.x0)
    }

    /// Height, cells.
    pub fn height_cells(&self) -> u32 {
        self.y1.saturating_sub(self.y0)
    }

    /// Smallest rectangle holding both.
    pub fn union(&self, other: &CellRect) -> CellRect {
        if self.is_empty() {
            return *other;
        }
        if other.is_empty() {
            return *self;
        }
        CellRect {
            x0: self.x0.min(other.x0),
            y0: self.y0.min(other.y0),
            x1: self.x1.max(other.x1),
            y1: self.y1.max(other.y1),
        }
    }

    /// Grows the rectangle by `margin` cells on every side, clamped to a grid of the given size.
    pub fn expanded(&self, margin: u32, width_cells: u32, height_cells: u32) -> CellRect {
        CellRect {
            x0: self.x0.saturating_sub(margin),
            y0: self.y0.saturating_sub(margin),
            x1: self.x1.saturating_add(margin).min(width_cells),
            y1: self.y1.saturating_add(margin).min(height_cells),
        }
    }

    /// Whether the cell lies inside.
    pub fn contains(&self, cell: CellIndex) -> bool {
        cell.x >= self.x0 && cell.x < self.x1 && cell.y >= self.y0 && cell.y < self.y1
    }
}

/// Where a grid lies in the odometry frame and how fine it is.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GridGeometry {
    /// Side of one square cell, metres.
    pub resolution_m: f64,
    /// Odometry-frame position of the corner of cell `(0, 0)` (smallest x and y), metres.
    pub origin_in_odom_m: DVec2,
    /// Number of columns.
    pub width_cells: u32,
    /// Number of rows.
    pub height_cells: u32,
}

impl GridGeometry {
    /// Checks the values and creates the geometry.
    pub fn new(
        resolution_m: f64,
        origin_in_odom_m: DVec2,
        width_cells: u32,
        height_cells: u32,
    ) -> Result<Self, MapError> {
        if !(resolution_m.is_finite() && resolution_m > 1e-4) {
            return Err(MapError::InvalidConfig {
                field: "resolution_m",
                reason: format!("must be a finite number above 1e-4, got {resolution_m}"),
            });
        }
        if !origin_in_odom_m.is_finite() {
            return Err(MapError::InvalidConfig {
                field: "origin_in_odom_m",
                reason: format!("must be finite, got {origin_in_odom_m}"),
            });
        }
        let cells = width_cells as u64 * height_cells as u64;
        if width_cells == 0 || height_cells == 0 || cells > MAX_GRID_CELLS {
            return Err(MapError::InvalidConfig {
                field: "size",
                reason: format!(
                    "a grid needs 1..={MAX_GRID_CELLS} cells, got {width_cells}x{height_cells}"
                ),
            });
        }
        Ok(Self {
            resolution_m,
            origin_in_odom_m,
            width_cells,
            height_cells,
        })
    }

    /// A square grid of side `size_m` centred on the odometry origin.
    ///
    /// ```
    /// use sain_core::GridGeometry;
    /// let g = GridGeometry::centred(0.05, 100.0).unwrap();
    /// assert_eq!(g.width_cells, 2000);
    /// assert_eq!(g.origin_in_odom_m.x, -50.0);
    /// ```
    pub fn centred(resolution_m: f64, size_m: f64) -> Result<Self, MapError> {
        if !(size_m.is_finite() && size_m > 0.0) {
            return Err(MapError::InvalidConfig {
                field: "size_m",
                reason: format!("must be a positive number, got {size_m}"),
            });
        }
        let cells_f = (size_m / resolution_m).ceil();
        if !(cells_f.is_finite() && cells_f >= 1.0 && cells_f <= u32::MAX as f64) {
            return Err(MapError::InvalidConfig {
                field: "size_m",
                reason: format!("{size_m} m at {resolution_m} m per cell is not a usable grid"),
            });
        }
        let cells = cells_f as u32;
        let half_m = cells as f64 * resolution_m / 2.0;
        Self::new(resolution_m, DVec2::splat(-half_m), cells, cells)
    }

    /// Number of cells.
    pub fn cell_count(&self) -> usize {
        self.width_cells as usize * self.height_cells as usize
    }

    /// The cell holding an odometry-frame point, or `None` off the grid.
    pub fn cell_from_odom(&self, point_in_odom_m: DVec2) -> Option<CellIndex> {
        let rel = (point_in_odom_m - self.origin_in_odom_m) / self.resolution_m;
        if !(rel.x >= 0.0 && rel.y >= 0.0) {
            return None;
        }
        let (x, y) = (rel.x.floor(), rel.y.floor());
        if x < self.width_cells as f64 && y < self.height_cells as f64 {
            Some(CellIndex::new(x as u32, y as u32))
        } else {
            None
        }
    }

    /// The odometry-frame position of a cell's centre, metres (also for cells off the grid).
    pub fn odom_from_cell(&self, cell: CellIndex) -> DVec2 {
        self.origin_in_odom_m
            + DVec2::new(cell.x as f64 + 0.5, cell.y as f64 + 0.5) * self.resolution_m
    }

    /// Row-major index of a cell, or `None` off the grid.
    pub fn linear_index(&self, cell: CellIndex) -> Option<usize> {
        if cell.x < self.width_cells && cell.y < self.height_cells {
            Some(cell.y as usize * self.width_cells as usize + cell.x as usize)
        } else {
            None
        }
    }

    /// The cell of a row-major index (not checked against the grid size).
    pub fn cell_of_linear(&self, index: usize) -> CellIndex {
        let w = self.width_cells.max(1) as usize;
        CellIndex::new((index % w) as u32, (index / w) as u32)
    }

    /// The rectangle covering the whole grid.
    pub fn full_rect(&self) -> CellRect {
        CellRect {
            x0: 0,
            y0: 0,
            x1: self.width_cells,
            y1: self.height_cells,
        }
    }

    /// The geometry of a sub-rectangle of this grid (same resolution, shifted origin).
    pub fn window(&self, rect: &CellRect) -> Result<GridGeometry, MapError> {
        let r = CellRect {
            x0: rect.x0.min(self.width_cells),
            y0: rect.y0.min(self.height_cells),
            x1: rect.x1.min(self.width_cells),
            y1: rect.y1.min(self.height_cells),
        };
        GridGeometry::new(
            self.resolution_m,
            self.origin_in_odom_m + DVec2::new(r.x0 as f64, r.y0 as f64) * self.resolution_m,
            r.width_cells(),
            r.height_cells(),
        )
    }

    /// Integer offset of `other`'s cell `(0, 0)` in this grid's cells, when both grids share
    /// resolution and cell alignment.
    pub fn offset_of(&self, other: &GridGeometry) -> Option<(i64, i64)> {
        if (self.resolution_m - other.resolution_m).abs() > 1e-9 * self.resolution_m {
            return None;
        }
        let d = (other.origin_in_odom_m - self.origin_in_odom_m) / self.resolution_m;
        let (dx, dy) = (d.x.round(), d.y.round());
        if (d.x - dx).abs() > 1e-6 || (d.y - dy).abs() > 1e-6 {
            return None;
        }
        Some((dx as i64, dy as i64))
    }

    /// The error for a pose outside this grid.
    pub fn off_map_error(&self, point_in_odom_m: DVec2) -> MapError {
        let max = self.origin_in_odom_m
            + DVec2::new(self.width_cells as f64, self.height_cells as f64) * self.resolution_m;
        MapError::PoseOffMap {
            x_m: point_in_odom_m.x,
            y_m: point_in_odom_m.y,
            min_x_m: self.origin_in_odom_m.x,
            max_x_m: max.x,
            min_y_m: self.origin_in_odom_m.y,
            max_y_m: max.y,
        }
    }
}

/// A dense row-major grid of values with its geometry.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid<T> {
    geometry: GridGeometry,
    data: Vec<T>,
}

impl<T: Clone> Grid<T> {
    /// A grid filled with `value`.
    pub fn filled(geometry: GridGeometry, value: T) -> Self {
        Self {
            data: vec![value; geometry.cell_count()],
            geometry,
        }
    }
}

impl<T> Grid<T> {
    /// Wraps a row-major buffer of `width * height` values.
    pub fn from_raw(geometry: GridGeometry, data: Vec<T>) -> Result<Self, MapError> {
        if data.len() != geometry.cell_count() {
            return Err(MapError::GridSizeMismatch {
                width_cells: geometry.width_cells,
                height_cells: geometry.height_cells,
                expected: geometry.cell_count(),
                actual: data.len(),
            });
        }
        Ok(Self { geometry, data })
    }

    /// Where the grid lies.
    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// Number of columns.
    pub fn width_cells(&self) -> u32 {
        self.geometry.width_cells
    }

    /// Number of rows.
    pub fn height_cells(&self) -> u32 {
        self.geometry.height_cells
    }

    /// The value of a cell, or `None` off the grid.
    pub fn get(&self, cell: CellIndex) -> Option<&T> {
        self.geometry
            .linear_index(cell)
            .and_then(|i| self.data.get(i))
    }

    /// The value at signed cell coordinates, or `None` off the grid.
    pub fn get_signed(&self, x: i64, y: i64) -> Option<&T> {
        if x < 0 || y < 0 || x >= self.geometry.width_cells as i64 {
            return None;
        }
        let i = y as usize * self.geometry.width_cells as usize + x as usize;
        if y >= self.geometry.height_cells as i64 {
            return None;
        }
        self.data.get(i)
    }

    /// The value of a cell, mutable, or `None` off the grid.
    pub fn get_mut(&mut self, cell: CellIndex) -> Option<&mut T> {
        self.geometry
            .linear_index(cell)
            .and_then(|i| self.data.get_mut(i))
    }

    /// The value at an odometry-frame point, or `None` off the grid.
    pub fn at_odom(&self, point_in_odom_m: DVec2) -> Option<&T> {
        self.geometry
            .cell_from_odom(point_in_odom_m)
            .and_then(|c| self.get(c))
    }

    /// Row-major values.
    pub fn as_slice(&self) -> &[T] {
        &self.data
    }

    /// Row-major values, mutable.
    pub fn as_mut_slice(&mut self) -> &mut [T] {
        &mut self.data
    }

    /// Consumes the grid, returning its values.
    pub fn into_raw(self) -> Vec<T> {
        self.data
    }
}

/// A coarser grid whose cells are `factor` x `factor` cells of `grid`: a coarse cell is `true`
/// only when every fine cell it covers is `true` (fine cells off `grid` count as `false`).
/// The coarse origin is snapped to a multiple of the coarse cell size in the odometry frame,
/// so that coarse grids made from different windows of one map share cell alignment.
pub fn downsample_all(grid: &Grid<bool>, factor: u32) -> Result<Grid<bool>, MapError> {
    let g = grid.geometry();
    if factor <= 1 {
        return Ok(grid.clone());
    }
    let f = factor as i64;
    let coarse_res = g.resolution_m * factor as f64;
    let snapped = (g.origin_in_odom_m / coarse_res).floor() * coarse_res;
    let shift = ((g.origin_in_odom_m - snapped) / g.resolution_m).round();
    let (sx, sy) = (shift.x as i64, shift.y as i64);
    let cw = ((g.width_cells as i64 + sx + f - 1) / f).max(1) as u32;
    let ch = ((g.height_cells as i64 + sy + f - 1) / f).max(1) as u32;
    let cg = GridGeometry::new(coarse_res, snapped, cw, ch)?;
    let mut out = vec![true; cg.cell_count()];
    let (w, h) = (g.width_cells as i64, g.height_cells as i64);
    let data = grid.as_slice();
    // Coarse cells touching the border of the fine grid cover cells off it.
    for cy in 0..ch as i64 {
        for cx in 0..cw as i64 {
            let (x0, y0) = (cx * f - sx, cy * f - sy);
            if x0 < 0 || y0 < 0 || x0 + f > w || y0 + f > h {
                if let Some(o) = out.get_mut((cy * cw as i64 + cx) as usize) {
                    *o = false;
                }
            }
        }
    }
    for y in 0..h {
        let cy = (y + sy) / f;
        let row = y as usize * w as usize;
        for x in 0..w {
            if !data.get(row + x as usize).copied().unwrap_or(false) {
                let cx = (x + sx) / f;
                if let Some(o) = out.get_mut((cy * cw as i64 + cx) as usize) {
                    *o = false;
                }
            }
        }
    }
    Grid::from_raw(cg, out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn downsampling_keeps_alignment_and_is_conservative() {
        let map = GridGeometry::centred(0.05, 10.0).unwrap();
        for x0 in [10u32, 11] {
            let g = map
                .window(&CellRect {
                    x0,
                    y0: 20,
                    x1: x0 + 20,
                    y1: 30,
                })
                .unwrap();
            let mut fine = Grid::filled(g, true);
            *fine.get_mut(CellIndex::new(5, 5)).unwrap() = false;
            let coarse = downsample_all(&fine, 2).unwrap();
            assert!((coarse.geometry().resolution_m - 0.1).abs() < 1e-12);
            let o = coarse.geometry().origin_in_odom_m / 0.1;
            assert!((o - o.round()).length() < 1e-9, "origin {o}");
            // The blocked fine cell blocks its coarse cell; cells far inside stay free.
            let p = g.odom_from_cell(CellIndex::new(5, 5));
            assert_eq!(coarse.at_odom(p), Some(&false));
            let q = g.odom_from_cell(CellIndex::new(12, 5));
            assert_eq!(coarse.at_odom(q), Some(&true));
        }
    }

    #[test]
    fn odom_and_cell_round_trip() {
        let g = GridGeometry::centred(0.05, 10.0).unwrap();
        assert_eq!(g.width_cells, 200);
        let c = g.cell_from_odom(DVec2::new(0.01, -0.01)).unwrap();
        assert_eq!(c, CellIndex::new(100, 99));
        let p = g.odom_from_cell(c);
        assert!((p - DVec2::new(0.025, -0.025)).length() < 1e-12);
        assert_eq!(g.cell_from_odom(DVec2::new(5.0, 0.0)), None);
        assert_eq!(g.cell_from_odom(DVec2::new(-5.01, 0.0)), None);
        assert_eq!(g.cell_from_odom(DVec2::new(f64::NAN, 0.0)), None);
        assert!(g.cell_from_odom(DVec2::new(-5.0, 4.999)).is_some());
    }

    #[test]
    fn window_shares_cell_alignment() {
        let g = GridGeometry::centred(0.05, 10.0).unwrap();
        let w = g
            .window(&CellRect {
                x0: 10,
                y0: 20,
                x1: 30,
                y1: 25,
            })
            .unwrap();
        assert_eq!((w.width_cells, w.height_cells), (20, 5));
        assert_eq!(g.offset_of(&w), Some((10, 20)));
        let p = w.odom_from_cell(CellIndex::new(0, 0));
        assert_eq!(g.cell_from_odom(p), Some(CellIndex::new(10, 20)));
    }

    #[test]
    fn bad_geometry_is_an_error() {
        assert!(GridGeometry::centred(0.0, 10.0).is_err());
        assert!(GridGeometry::centred(0.05, -1.0).is_err());
        assert!(GridGeometry::centred(0.001, 1.0e5).is_err());
        let g = GridGeometry::centred(0.05, 1.0).unwrap();
        assert!(Grid::from_raw(g, vec![0u8; 3]).is_err());
    }
}
