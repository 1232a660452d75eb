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
pub struct PlannerGrid {
    cells: Grid<CellClass>,
}

impl PlannerGrid {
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
    /// grown by `margin_m` (see [`PlannerGrid::from_obstacle_map`]).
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
    pub fn dilated(&self, radius_m: f64) -> PlannerGrid {
        if !(radius_m.is_finite() && radius_m > 0.0) {
            return self.clone();
        }
        let g = *self.geometry();
        let near = near_blocked_full(self, radius_m);
        let data = self
            .as_slice()
            .iter()
            .zip(&near)
            .map(|(c, &n)| if n { CellClass::Blocked } else { *c })
            .collect();
        match Grid::from_raw(g, data) {
            Ok(cells) => PlannerGrid { cells },
            Err(_) => self.clone(),
        }
    }

    /// The classes, row-major.
    pub fn as_slice(&self) -> &[CellClass] {
        self.cells.as_slice()
    }
}

/// The planning grid with its blocked cells grown by a clearance radius (as
/// [`PlannerGrid::dilated`]), kept up to date from one planning grid to the next: only the cells
/// near a cell whose blocked state changed (or near the window's new or lost edges) are
/// re-tested, against the blocked cells under a fixed set of offsets.
#[derive(Debug, Clone, Default)]
pub struct ClearanceGrid {
    radius_m: f64,
    /// Offsets whose 3-4 chamfer length is within the radius (symmetric, includes `(0, 0)`).
    offsets: Vec<(i64, i64)>,
    /// Largest `|dx|` or `|dy|` of the offsets.
    reach: i64,
    /// The last planning grid, and per cell whether a blocked cell lies within the radius.
    last: Option<(PlannerGrid, Vec<bool>)>,
    /// The last grown grid.
    wide: Option<PlannerGrid>,
    /// Cells to re-test (stamped with `epoch`).
    stamps: Vec<u32>,
    epoch: u32,
    queue: Vec<usize>,
}

impl ClearanceGrid {
    /// The grid `nav` with every cell within `radius_m` of a blocked cell (or of the grid's
    /// edge) blocked; equal to `nav.dilated(radius_m)`.
    pub fn update(&mut self, nav: &PlannerGrid, radius_m: f64) -> &PlannerGrid {
        if !(radius_m.is_finite() && radius_m > 0.0) {
            self.last = None;
            return self.wide.insert(nav.clone());
        }
        let g = *nav.geometry();
        if self.radius_m != radius_m
            || self
                .last
                .as_ref()
                .is_some_and(|(l, _)| l.geometry().resolution_m != g.resolution_m)
        {
            self.set_radius(radius_m, g.resolution_m);
        }
        let near = match self.last.take() {
            Some((old, old_near)) => self
                .update_near(&old, old_near, nav)
                .unwrap_or_else(|| near_blocked_full(nav, radius_m)),
            None => near_blocked_full(nav, radius_m),
        };
        let data = nav
            .as_slice()
            .iter()
            .zip(&near)
            .map(|(c, &n)| if n { CellClass::Blocked } else { *c })
            .collect();
        let wide = match Grid::from_raw(g, data) {
            Ok(cells) => PlannerGrid { cells },
            Err(_) => nav.dilated(radius_m),
        };
        self.last = Some((nav.clone(), near));
        self.wide.insert(wide)
    }

    fn set_radius(&mut self, radius_m: f64, resolution_m: f64) {
        self.radius_m = radius_m;
        let limit = radius_m / resolution_m * CHAMFER_UNITS_PER_CELL as f64;
        let r = (radius_m / resolution_m).ceil().min(1.0e4) as i64;
        self.offsets.clear();
        for dy in -r..=r {
            for dx in -r..=r {
                let (a, b) = (dx.abs().max(dy.abs()), dx.abs().min(dy.abs()));
                let chamfer = 3 * (a - b) + 4 * b;
                if (chamfer as f64) <= limit {
                    self.offsets.push((dx, dy));
                }
            }
        }
        self.reach = self
            .offsets
            .iter()
            .map(|&(dx, dy)| dx.abs().max(dy.abs()))
            .max()
            .unwrap_or(0);
        self.last = None;
    }

    /// The near-blocked flags of `nav` from those of `old`, or `None` when the grids do not
    /// share their cell alignment or overlap too little for an update to pay.
    fn update_near(
        &mut self,
        old: &PlannerGrid,
        old_near: Vec<bool>,
        nav: &PlannerGrid,
    ) -> Option<Vec<bool>> {
        let (g, og) = (*nav.geometry(), *old.geometry());
        let (dx, dy) = g.offset_of(&og)?;
        let (w, h) = (g.width_cells as i64, g.height_cells as i64);
        let (ow, oh) = (og.width_cells as i64, og.height_cells as i64);
        // The overlap, in new cells.
        let (x0, y0) = (dx.max(0), dy.max(0));
        let (x1, y1) = ((dx + ow).min(w), (dy + oh).min(h));
        if x1 <= x0 || y1 <= y0 || 2 * (x1 - x0) * (y1 - y0) < w * h {
            return None;
        }
        let n = g.cell_count();
        let mut near = vec![false; n];
        if self.stamps.len() < n {
            self.stamps.resize(n, 0);
        }
        self.epoch = self.epoch.wrapping_add(1);
        if self.epoch == 0 {
            self.stamps.iter_mut().for_each(|s| *s = 0);
            self.epoch = 1;
        }
        self.queue.clear();
        let blocked = |c: CellClass| c == CellClass::Blocked;
        let new_cells = nav.as_slice();
        let (old_cells, reach) = (old.as_slice(), self.reach);
        // Every cell whose blocked state differs between the two views (a cell off a grid is
        // blocked in it) marks its offsets' cells for a re-test.
        let mut changed: Vec<(i64, i64)> = Vec::new();
        for y in 0..h {
            let row = (y * w) as usize;
            let Some(new_row) = new_cells.get(row..row + w as usize) else {
                continue;
            };
            let oyc = y - dy;
            let (sx0, sx1) = if oyc >= 0 && oyc < oh {
                (x0, x1)
            } else {
                (0, 0)
            };
            if sx1 > sx0 {
                let old_row = (oyc * ow + (sx0 - dx)) as usize;
                let len = (sx1 - sx0) as usize;
                let (Some(seg_new), Some(seg_old), Some(near_seg), Some(old_near_seg)) = (
                    new_row.get(sx0 as usize..sx1 as usize),
                    old_cells.get(old_row..old_row + len),
                    near.get_mut(row + sx0 as usize..row + sx1 as usize),
                    old_near.get(old_row..old_row + len),
                ) else {
                    continue;
                };
                near_seg.copy_from_slice(old_near_seg);
                if seg_new != seg_old {
                    for (k, (&a, &b)) in seg_new.iter().zip(seg_old).enumerate() {
                        if blocked(a) != blocked(b) {
                            changed.push((sx0 + k as i64, y));
                        }
                    }
                }
            }
            // Cells the old grid did not hold: blocked in its view.
            for x in (0..w).filter(|&x| x < sx0 || x >= sx1) {
                self.queue.push(row + x as usize);
                if new_row.get(x as usize).is_some_and(|&c| !blocked(c)) {
                    changed.push((x, y));
                }
            }
        }
        // Cells of the old grid that the new one lost are blocked now: re-test the cells
        // within reach of the new edges that the old grid extended past.
        let lost = dx < 0 || dy < 0 || dx + ow > w || dy + oh > h;
        if lost {
            for y in 0..h {
                for x in 0..w {
                    let near_edge = x < reach || y < reach || x >= w - reach || y >= h - reach;
                    if near_edge {
                        self.queue.push((y * w + x) as usize);
                    }
                }
            }
        }
        for &(cx, cy) in &changed {
            for &(ox, oy) in &self.offsets {
                let (x, y) = (cx + ox, cy + oy);
                if x >= 0 && y >= 0 && x < w && y < h {
                    self.queue.push((y * w + x) as usize);
                }
            }
        }
        let epoch = self.epoch;
        for k in 0..self.queue.len() {
            let Some(&i) = self.queue.get(k) else {
                continue;
            };
            match self.stamps.get_mut(i) {
                Some(s) if *s != epoch => *s = epoch,
                _ => continue,
            }
            let (x, y) = (i as i64 % w, i as i64 / w);
            let hit = self.offsets.iter().any(|&(ox, oy)| {
                let (nx, ny) = (x + ox, y + oy);
                nx < 0
                    || ny < 0
                    || nx >= w
                    || ny >= h
                    || new_cells
                        .get((ny * w + nx) as usize)
                        .is_none_or(|&c| blocked(c))
            });
            if let Some(v) = near.get_mut(i) {
                *v = hit;
            }
        }
        Some(near)
    }
}

/// Per cell of `nav`, whether a blocked cell (or the grid's edge) lies within `radius_m`
/// (3-4 chamfer distance), from one distance transform.
fn near_blocked_full(nav: &PlannerGrid, radius_m: f64) -> Vec<bool> {
    let g = *nav.geometry();
    let open: Vec<bool> = nav
        .as_slice()
        .iter()
        .map(|c| *c != CellClass::Blocked)
        .collect();
    let Ok(open) = Grid::from_raw(g, open) else {
        return vec![true; g.cell_count()];
    };
    let d = chamfer_distance(&open);
    let limit = radius_m / g.resolution_m * CHAMFER_UNITS_PER_CELL as f64;
    d.as_slice()
        .iter()
        .map(|&du| (du as f64) <= limit)
        .collect()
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
        let nav = PlannerGrid::around(&map, &[], 0.5, Some(&overlay)).unwrap();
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

    #[test]
    fn clearance_grid_updates_equal_a_fresh_dilation() {
        // A sequence of windows of one map (growing, shifting, shrinking) with obstacles
        // added and removed: every update equals `dilated` of the same grid.
        let base = GridGeometry::new(0.05, DVec2::ZERO, 200, 200).unwrap();
        let mut cells = Grid::filled(base, CellClass::Unknown);
        let mut rng = 12345u64;
        let mut next = move || {
            rng = rng
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (rng >> 33) as u32
        };
        let mut clearance = ClearanceGrid::default();
        let windows = [
            (50, 50, 100, 100),
            (50, 50, 100, 100),
            (45, 50, 110, 100),
            (40, 40, 130, 120),
            (60, 40, 130, 120),
            (60, 40, 130, 120),
            (10, 10, 190, 190),
            (12, 10, 190, 190),
        ];
        for (step, &(x0, y0, x1, y1)) in windows.iter().enumerate() {
            for _ in 0..300 {
                let c = CellIndex::new(next() % 200, next() % 200);
                let class = match next() % 4 {
                    0 => CellClass::Blocked,
                    1 => CellClass::Unknown,
                    _ => CellClass::Free,
                };
                if let Some(v) = cells.get_mut(c) {
                    *v = class;
                }
            }
            let rect = CellRect { x0, y0, x1, y1 };
            let g = base.window(&rect).unwrap();
            let data = (y0..y1)
                .flat_map(|y| (x0..x1).map(move |x| CellIndex::new(x, y)))
                .map(|c| *cells.get(c).unwrap())
                .collect();
            let nav = PlannerGrid::new(Grid::from_raw(g, data).unwrap());
            for radius_m in [0.1, 0.1] {
                let expected = nav.dilated(radius_m);
                assert_eq!(clearance.update(&nav, radius_m), &expected, "step {step}");
            }
        }
        // Another radius, then no radius.
        let nav = PlannerGrid::new(Grid::filled(base, CellClass::Free));
        assert_eq!(clearance.update(&nav, 0.23), &nav.dilated(0.23));
        assert_eq!(clearance.update(&nav, 0.0), &nav);
    }
}
