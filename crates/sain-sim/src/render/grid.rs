//! A uniform 2D grid over the solids' footprints, walked cell by cell along a ray.

use std::ops::ControlFlow;

use glam::DVec2;

use crate::geometry::Rect;

/// Most cells a grid may have; coarser cells are used for larger scenes.
const MAX_CELLS: usize = 1 << 20;

/// A uniform grid of cells, each listing the items whose bounding rectangle touches it
/// (compressed rows: `offsets[c]..offsets[c + 1]` index `items`).
#[derive(Debug, Clone)]
pub(crate) struct UniformGrid {
    origin_m: DVec2,
    cell_m: f64,
    nx: usize,
    ny: usize,
    offsets: Vec<u32>,
    items: Vec<u32>,
}

impl UniformGrid {
    /// Builds a grid of about `cell_m` cells over the item bounds (item `i` is `bounds[i]`).
    pub fn build(bounds: &[Rect], cell_m: f64) -> Self {
        let mut lo = DVec2::splat(f64::INFINITY);
        let mut hi = DVec2::splat(f64::NEG_INFINITY);
        for b in bounds
            .iter()
            .filter(|b| b.min.is_finite() && b.max.is_finite())
        {
            lo = lo.min(b.min);
            hi = hi.max(b.max);
        }
        if !(lo.x <= hi.x && lo.y <= hi.y) {
            lo = DVec2::ZERO;
            hi = DVec2::ONE;
        }
        let margin = 1e-6;
        lo -= DVec2::splat(margin);
        hi += DVec2::splat(margin);
        let extent = hi - lo;
        let mut cell = if cell_m > 0.0 && cell_m.is_finite() {
            cell_m
        } else {
            0.3
        };
        loop {
            let nx = (extent.x / cell).ceil().max(1.0) as usize;
            let ny = (extent.y / cell).ceil().max(1.0) as usize;
            if nx.saturating_mul(ny) <= MAX_CELLS {
                break;
            }
            cell *= 2.0;
        }
        let nx = (extent.x / cell).ceil().max(1.0) as usize;
        let ny = (extent.y / cell).ceil().max(1.0) as usize;
        let mut grid = Self {
            origin_m: lo,
            cell_m: cell,
            nx,
            ny,
            offsets: vec![0; nx * ny + 1],
            items: Vec::new(),
        };
        // Two passes: count, then fill.
        let mut counts = vec![0u32; nx * ny];
        for b in bounds {
            grid.for_cells_of(b, |c| {
                if let Some(n) = counts.get_mut(c) {
                    *n += 1;
                }
            });
        }
        let mut total = 0u32;
        for (c, n) in counts.iter().enumerate() {
            if let Some(o) = grid.offsets.get_mut(c) {
                *o = total;
            }
            total += n;
        }
        if let Some(o) = grid.offsets.last_mut() {
            *o = total;
        }
        grid.items = vec![0; total as usize];
        let mut fill = grid.offsets.clone();
        for (i, b) in bounds.iter().enumerate() {
            let mut slots = Vec::new();
            grid.for_cells_of(b, |c| slots.push(c));
            for c in slots {
                if let Some(pos) = fill.get_mut(c) {
                    if let Some(slot) = grid.items.get_mut(*pos as usize) {
                        *slot = i as u32;
                    }
                    *pos += 1;
                }
            }
        }
        grid
    }

    /// Calls `f` with the index of every cell the closed rectangle `b` touches.
    fn for_cells_of(&self, b: &Rect, mut f: impl FnMut(usize)) {
        if !(b.min.is_finite() && b.max.is_finite()) {
            return;
        }
        let eps = 1e-9;
        let (x0, y0) = self.cell_coords(b.min - DVec2::splat(eps));
        let (x1, y1) = self.cell_coords(b.max + DVec2::splat(eps));
        for y in y0..=y1 {
            for x in x0..=x1 {
                f(y * self.nx + x);
            }
        }
    }

    /// The cell containing `p`, clamped into the grid.
    fn cell_coords(&self, p: DVec2) -> (usize, usize) {
        let q = (p - self.origin_m) / self.cell_m;
        let x = q.x.floor().clamp(0.0, (self.nx - 1) as f64) as usize;
        let y = q.y.floor().clamp(0.0, (self.ny - 1) as f64) as usize;
        (x, y)
    }

    /// The items listed in cell `(x, y)`.
    fn cell_items(&self, x: usize, y: usize) -> &[u32] {
        let c = y * self.nx + x;
        let (Some(&a), Some(&b)) = (self.offsets.get(c), self.offsets.get(c + 1)) else {
            return &[];
        };
        self.items.get(a as usize..b as usize).unwrap_or(&[])
    }

    /// Walks the cells crossed by the ray `origin + t * dir` (`t >= 0`) in order of `t`,
    /// calling `visit(t_enter, items)` for each, where `t_enter` is where the ray enters the
    /// cell. Stops when `visit` breaks or the ray leaves the grid. Every item whose bounds
    /// contain a ray point `origin + t * dir` is listed in a cell visited with `t_enter <= t`.
    pub fn walk(
        &self,
        origin: DVec2,
        dir: DVec2,
        mut visit: impl FnMut(f64, &[u32]) -> ControlFlow<()>,
    ) {
        let lo = self.origin_m;
        let hi = lo + DVec2::new(self.nx as f64, self.ny as f64) * self.cell_m;
        // Clip the ray to the grid rectangle.
        let mut t0 = 0.0f64;
        let mut t1 = f64::INFINITY;
        for (o, d, l, h) in [(origin.x, dir.x, lo.x, hi.x), (origin.y, dir.y, lo.y, hi.y)] {
            if d == 0.0 {
                if o < l || o > h {
                    return;
                }
            } else {
                let a = (l - o) / d;
                let b = (h - o) / d;
                t0 = t0.max(a.min(b));
                t1 = t1.min(a.max(b));
            }
        }
        let overlaps = t0 <= t1;
        if !overlaps {
            return;
        }
        let start = origin + dir * t0;
        let (mut x, mut y) = self.cell_coords(start);
        let step_x: isize = if dir.x > 0.0 { 1 } else { -1 };
        let step_y: isize = if dir.y > 0.0 { 1 } else { -1 };
        let next_boundary = |c: usize, o: f64, d: f64, l: f64| -> (f64, f64) {
            if d == 0.0 {
                return (f64::INFINITY, f64::INFINITY);
            }
            let edge = if d > 0.0 { c + 1 } else { c } as f64;
            ((l + edge * self.cell_m - o) / d, self.cell_m / d.abs())
        };
        let (mut t_next_x, dt_x) = next_boundary(x, origin.x, dir.x, lo.x);
        let (mut t_next_y, dt_y) = next_boundary(y, origin.y, dir.y, lo.y);
        let mut t_enter = t0;
        loop {
            if visit(t_enter, self.cell_items(x, y)).is_break() {
                return;
            }
            if t_next_x < t_next_y {
                t_enter = t_next_x;
                t_next_x += dt_x;
                let nx = x as isize + step_x;
                if nx < 0 || nx >= self.nx as isize {
                    return;
                }
                x = nx as usize;
            } else {
                t_enter = t_next_y;
                t_next_y += dt_y;
                let ny = y as isize + step_y;
                if ny < 0 || ny >= self.ny as isize {
                    return;
                }
                y = ny as usize;
            }
            if t_enter > t1 {
                return;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn walk_finds_items_in_order_and_stops() {
        let bounds = vec![
            Rect::from_corners(DVec2::new(0.0, 0.0), DVec2::new(0.2, 0.2)),
            Rect::from_corners(DVec2::new(3.0, 0.0), DVec2::new(3.2, 0.2)),
            Rect::from_corners(DVec2::new(0.0, 3.0), DVec2::new(0.2, 3.2)),
        ];
        let grid = UniformGrid::build(&bounds, 0.25);
        let mut seen = Vec::new();
        grid.walk(DVec2::new(-1.0, 0.1), DVec2::new(1.0, 0.0), |t, items| {
            for &i in items {
                if !seen.iter().any(|&(j, _)| j == i) {
                    seen.push((i, t));
                }
            }
            ControlFlow::Continue(())
        });
        let ids: Vec<u32> = seen.iter().map(|&(i, _)| i).collect();
        assert_eq!(ids, vec![0, 1]);
        assert!(seen[0].1 <= 1.0 && seen[1].1 <= 4.0 && seen[1].1 > 3.0);
        // Breaking stops the walk.
        let mut visits = 0;
        grid.walk(DVec2::new(-1.0, 0.1), DVec2::new(1.0, 0.0), |_, _| {
            visits += 1;
            ControlFlow::Break(())
        });
        assert_eq!(visits, 1);
        // A ray beside the grid sees nothing.
        let mut any = false;
        grid.walk(DVec2::new(-1.0, 10.0), DVec2::new(1.0, 0.0), |_, items| {
            any |= !items.is_empty();
            ControlFlow::Continue(())
        });
        assert!(!any);
    }

    #[test]
    fn diagonal_walk_reaches_far_corner() {
        let bounds = vec![
            Rect::from_corners(DVec2::new(0.0, 0.0), DVec2::new(0.1, 0.1)),
            Rect::from_corners(DVec2::new(4.9, 4.9), DVec2::new(5.0, 5.0)),
        ];
        let grid = UniformGrid::build(&bounds, 0.3);
        let mut found = false;
        grid.walk(DVec2::new(0.05, 0.05), DVec2::new(1.0, 1.0), |_, items| {
            found |= items.contains(&1);
            ControlFlow::Continue(())
        });
        assert!(found);
    }
}
