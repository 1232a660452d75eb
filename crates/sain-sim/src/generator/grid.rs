//! A coarse occupancy grid with flood fill, used to keep furnished rooms traversable.

use glam::DVec2;

use crate::geometry::Rect;

/// A grid of square cells over a rectangle; a cell is blocked or free.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Grid {
    origin: DVec2,
    cell_m: f64,
    nx: usize,
    ny: usize,
    blocked: Vec<bool>,
}

impl Grid {
    /// A free grid covering `area` with cells of `cell_m` (at least one cell).
    pub(super) fn new(area: Rect, cell_m: f64) -> Self {
        let size = area.size();
        let nx = ((size.x / cell_m).ceil().max(1.0)) as usize;
        let ny = ((size.y / cell_m).ceil().max(1.0)) as usize;
        Self {
            origin: area.min,
            cell_m,
            nx,
            ny,
            blocked: vec![false; nx * ny],
        }
    }

    /// Number of cells.
    #[cfg(test)]
    pub(super) fn len(&self) -> usize {
        self.blocked.len()
    }

    fn centre(&self, ix: usize, iy: usize) -> DVec2 {
        self.origin + DVec2::new(ix as f64 + 0.5, iy as f64 + 0.5) * self.cell_m
    }

    /// Index range of the cells whose centres may lie in `[lo, hi]` along one axis.
    fn span(&self, lo: f64, hi: f64, origin: f64, n: usize) -> (usize, usize) {
        let a = ((lo - origin) / self.cell_m - 0.5).ceil().max(0.0);
        let b = ((hi - origin) / self.cell_m - 0.5).floor();
        if b < 0.0 || a > b {
            return (1, 0);
        }
        (a as usize, (b as usize).min(n.saturating_sub(1)))
    }

    /// Blocks every cell whose centre lies inside `rect`.
    pub(super) fn block_rect(&mut self, rect: Rect) {
        let (x0, x1) = self.span(rect.min.x, rect.max.x, self.origin.x, self.nx);
        let (y0, y1) = self.span(rect.min.y, rect.max.y, self.origin.y, self.ny);
        for iy in y0..=y1.min(self.ny.saturating_sub(1)) {
            if x0 > x1 {
                break;
            }
            for ix in x0..=x1 {
                if let Some(c) = self.blocked.get_mut(iy * self.nx + ix) {
                    *c = true;
                }
            }
        }
    }

    /// Blocks every cell whose centre lies outside `rect`.
    pub(super) fn block_outside(&mut self, rect: Rect) {
        for iy in 0..self.ny {
            for ix in 0..self.nx {
                if !rect.contains(self.centre(ix, iy)) {
                    if let Some(c) = self.blocked.get_mut(iy * self.nx + ix) {
                        *c = true;
                    }
                }
            }
        }
    }

    /// The cell containing `p`, if inside the grid.
    pub(super) fn cell_of(&self, p: DVec2) -> Option<usize> {
        let q = (p - self.origin) / self.cell_m;
        if q.x < 0.0 || q.y < 0.0 {
            return None;
        }
        let (ix, iy) = (q.x as usize, q.y as usize);
        (ix < self.nx && iy < self.ny).then_some(iy * self.nx + ix)
    }

    /// Whether the cell is free.
    pub(super) fn is_free(&self, cell: usize) -> bool {
        self.blocked.get(cell) == Some(&false)
    }

    /// Number of free cells.
    pub(super) fn free_count(&self) -> usize {
        self.blocked.iter().filter(|b| !**b).count()
    }

    /// The free cells 4-connected to `start` (empty when `start` is blocked).
    pub(super) fn flood(&self, start: usize) -> Vec<bool> {
        let mut reached = vec![false; self.blocked.len()];
        if !self.is_free(start) {
            return reached;
        }
        let mut stack = vec![start];
        if let Some(r) = reached.get_mut(start) {
            *r = true;
        }
        while let Some(c) = stack.pop() {
            let (ix, iy) = (c % self.nx, c / self.nx);
            let mut push = |n: usize| {
                if self.blocked.get(n) == Some(&false) {
                    if let Some(r) = reached.get_mut(n) {
                        if !*r {
                            *r = true;
                            stack.push(n);
                        }
                    }
                }
            };
            if ix > 0 {
                push(c - 1);
            }
            if ix + 1 < self.nx {
                push(c + 1);
            }
            if iy > 0 {
                push(c - self.nx);
            }
            if iy + 1 < self.ny {
                push(c + self.nx);
            }
        }
        reached
    }

    /// Whether any cell with its centre inside `rect` is marked in `reached`.
    pub(super) fn any_reached_in(&self, reached: &[bool], rect: Rect) -> bool {
        let (x0, x1) = self.span(rect.min.x, rect.max.x, self.origin.x, self.nx);
        let (y0, y1) = self.span(rect.min.y, rect.max.y, self.origin.y, self.ny);
        if x0 > x1 || y0 > y1 {
            return false;
        }
        (y0..=y1).any(|iy| (x0..=x1).any(|ix| reached.get(iy * self.nx + ix) == Some(&true)))
    }

    /// A free cell nearest to `p` by index distance, if any.
    pub(super) fn nearest_free(&self, p: DVec2) -> Option<usize> {
        let target = (p - self.origin) / self.cell_m;
        (0..self.blocked.len())
            .filter(|&c| self.is_free(c))
            .min_by(|&a, &b| {
                let da = DVec2::new((a % self.nx) as f64, (a / self.nx) as f64) - target;
                let db = DVec2::new((b % self.nx) as f64, (b / self.nx) as f64) - target;
                da.length_squared().total_cmp(&db.length_squared())
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(n: f64) -> Rect {
        Rect::from_corners(DVec2::ZERO, DVec2::splat(n))
    }

    #[test]
    fn wall_splits_the_grid_and_a_gap_joins_it() {
        let mut g = Grid::new(square(1.0), 0.1);
        assert_eq!(g.len(), 100);
        // A wall at x in [0.4, 0.6] from y = 0 to y = 0.8 leaves a gap at the top.
        g.block_rect(Rect::from_corners(
            DVec2::new(0.4, 0.0),
            DVec2::new(0.6, 0.8),
        ));
        let start = g.cell_of(DVec2::new(0.05, 0.05)).unwrap();
        let goal = g.cell_of(DVec2::new(0.95, 0.05)).unwrap();
        assert!(g.flood(start)[goal]);
        g.block_rect(Rect::from_corners(
            DVec2::new(0.4, 0.7),
            DVec2::new(0.6, 1.0),
        ));
        let reached = g.flood(start);
        assert!(!reached[goal]);
        assert!(g.any_reached_in(&reached, square(0.2)));
        assert!(!g.any_reached_in(
            &reached,
            Rect::from_corners(DVec2::new(0.7, 0.0), DVec2::ONE)
        ));
        assert_eq!(g.free_count(), 100 - 20);
    }

    #[test]
    fn block_outside_keeps_the_inside() {
        let mut g = Grid::new(square(1.0), 0.1);
        g.block_outside(Rect::from_corners(DVec2::splat(0.2), DVec2::splat(0.8)));
        assert_eq!(g.free_count(), 36);
        assert!(g.cell_of(DVec2::splat(1.5)).is_none());
        assert!(g.is_free(g.nearest_free(DVec2::ZERO).unwrap()));
    }
}
