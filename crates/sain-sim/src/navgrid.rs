//! The configuration-space grid of a house: which cell centres the agent's disc may occupy.
//!
//! A cell is free if and only if its centre lies inside a room of the house and the agent disc
//! centred there overlaps no blocking solid (exact disc-versus-footprint test). A solid blocks
//! the body when `z_min_m < agent_height_m` and `z_max_m > 0` ([`House::blocks_body`]): walls
//! and furniture block, a lintel above the body height does not, a table top at 0.75 m does.
//!
//! Also here: [`ObstacleIndex`], the exact obstacle set with a coarse bucket index that the
//! navigator queries, and [`NavGrid::segment_is_free`], the grid line-of-sight test used by
//! the geodesics.
//!
//! Grid layout: cell `(i, j)` covers `[origin + i * cell, origin + (i + 1) * cell)` along x and
//! likewise along y, with `origin_m` the minimum corner of the house bounds; cells are stored
//! row by row (`index = j * width + i`).

use glam::DVec2;

use crate::geometry::{Footprint, Rect};
use crate::house::House;
use crate::navigation::{NavError, NavigationConfig};
use sain_types::cell_walk::{walk_cells, CellRole};

/// Most cells a grid may have (guards against absurd bounds or cell sizes).
pub const MAX_GRID_CELLS: u64 = 50_000_000;

/// Largest coordinate (in cells) [`traverse_cells`] accepts.
pub const MAX_TRAVERSE_COORD: f64 = 1e9;

/// Most buckets of [`ObstacleIndex`] along one axis.
const MAX_BUCKETS_PER_AXIS: usize = 1024;

/// Side of the buckets of [`ObstacleIndex`], metres.
const BUCKET_M: f64 = 0.5;

/// The footprints that block the agent's body, with a uniform bucket index for disc queries.
#[derive(Debug, Clone)]
pub struct ObstacleIndex {
    footprints: Vec<Footprint>,
    rooms: Vec<Rect>,
    radius_m: f64,
    origin_m: DVec2,
    bucket_m: f64,
    width_buckets: usize,
    height_buckets: usize,
    /// Footprint indices per bucket, row by row.
    buckets: Vec<Vec<u32>>,
}

impl ObstacleIndex {
    /// Collects the solids of `house` that block a body of `agent_height_m` and indexes them
    /// for queries of a disc of `radius_m`.
    pub fn new(house: &House, radius_m: f64, agent_height_m: f64) -> Self {
        let footprints = house.obstacle_footprints(agent_height_m);
        let rooms: Vec<Rect> = house.rooms.iter().map(|r| r.rect).collect();
        let margin_m = radius_m + 2.0 * BUCKET_M;
        let area = house.bounds.expanded(margin_m);
        let size = area.size().max(DVec2::ZERO);
        // Buckets grow beyond BUCKET_M for very large houses, to bound the index size.
        let longest = size.x.max(size.y);
        let bucket_m = if longest.is_finite() {
            BUCKET_M.max(longest / MAX_BUCKETS_PER_AXIS as f64)
        } else {
            BUCKET_M
        };
        let count = |len: f64| ((len / bucket_m).ceil() as usize).clamp(1, MAX_BUCKETS_PER_AXIS);
        let (width_buckets, height_buckets) = (count(size.x), count(size.y));
        let mut index = Self {
            footprints,
            rooms,
            radius_m,
            origin_m: area.min,
            bucket_m,
            width_buckets,
            height_buckets,
            buckets: vec![Vec::new(); width_buckets * height_buckets],
        };
        for (k, footprint) in index.footprints.iter().enumerate() {
            let b = footprint.bounds().expanded(radius_m + 1e-3);
            let (i0, j0) = index.bucket_coords(b.min);
            let (i1, j1) = index.bucket_coords(b.max);
            for j in j0..=j1 {
                for i in i0..=i1 {
                    if let Some(bucket) = index.buckets.get_mut(j * width_buckets + i) {
                        bucket.push(k as u32);
                    }
                }
            }
        }
        index
    }

    /// Bucket coordinates of `p`, clamped to the index.
    fn bucket_coords(&self, p: DVec2) -> (usize, usize) {
        let q = (p - self.origin_m) / self.bucket_m;
        let i = if q.x.is_finite() {
            q.x.floor().max(0.0)
        } else {
            0.0
        } as usize;
        let j = if q.y.is_finite() {
            q.y.floor().max(0.0)
        } else {
            0.0
        } as usize;
        (
            i.min(self.width_buckets - 1),
            j.min(self.height_buckets - 1),
        )
    }

    /// The footprints that may lie within the indexed radius of `p`.
    fn candidates(&self, p: DVec2) -> &[u32] {
        let (i, j) = self.bucket_coords(p);
        self.buckets
            .get(j * self.width_buckets + i)
            .map_or(&[], |b| b.as_slice())
    }

    /// The blocking footprints.
    pub fn footprints(&self) -> &[Footprint] {
        &self.footprints
    }

    /// Disc radius the index was built for, metres.
    pub fn radius_m(&self) -> f64 {
        self.radius_m
    }

    /// Whether `p` lies inside (or on the border of) some room.
    pub fn inside_house(&self, p: DVec2) -> bool {
        self.rooms.iter().any(|r| r.contains(p))
    }

    /// Whether the disc of the indexed radius centred at `p` overlaps a blocking footprint
    /// (touching does not count).
    pub fn disc_collides(&self, p: DVec2) -> bool {
        self.candidates(p).iter().any(|&k| {
            self.footprints
                .get(k as usize)
                .is_some_and(|f| f.distance_to(p) < self.radius_m)
        })
    }

    /// Whether the agent disc at `p` is inside the house and collides with nothing.
    pub fn is_navigable(&self, p: DVec2) -> bool {
        p.is_finite() && self.inside_house(p) && !self.disc_collides(p)
    }

    /// Outward unit normals of the footprints within `radius + skin_m` of `p` (pointing from
    /// the footprint towards `p`).
    pub fn contact_normals(&self, p: DVec2, skin_m: f64) -> Vec<DVec2> {
        let reach = self.radius_m + skin_m;
        self.candidates(p)
            .iter()
            .filter_map(|&k| self.footprints.get(k as usize))
            .filter_map(|f| {
                let d = p - f.closest_point(p);
                let len = d.length();
                (len < reach && len > 1e-12).then(|| d / len)
            })
            .collect()
    }
}

/// The configuration-space grid: one boolean per cell, free or blocked.
#[derive(Clone)]
pub struct NavGrid {
    cell_m: f64,
    origin_m: DVec2,
    width: usize,
    height: usize,
    free: Vec<bool>,
    free_count: usize,
}

impl std::fmt::Debug for NavGrid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NavGrid")
            .field("cell_m", &self.cell_m)
            .field("origin_m", &self.origin_m)
            .field("width", &self.width)
            .field("height", &self.height)
            .field("free_count", &self.free_count)
            .finish()
    }
}

impl NavGrid {
    /// Builds the grid of `house` for the agent of `config` (radius, body height, cell size).
    ///
    /// Errors when the configuration is invalid or the grid would exceed [`MAX_GRID_CELLS`].
    pub fn new(house: &House, config: &NavigationConfig) -> Result<Self, NavError> {
        config.validate()?;
        Self::dimensions(house.bounds, config.grid_cell_m)?;
        let obstacles = ObstacleIndex::new(house, config.agent_radius_m, config.agent_height_m);
        Self::from_obstacles(house.bounds, &obstacles, config.grid_cell_m)
    }

    /// Builds the grid over `bounds` from an obstacle index (rooms and blocking footprints).
    pub fn from_obstacles(
        bounds: Rect,
        obstacles: &ObstacleIndex,
        cell_m: f64,
    ) -> Result<Self, NavError> {
        let (width, height) = Self::dimensions(bounds, cell_m)?;
        let mut grid = Self {
            cell_m,
            origin_m: bounds.min,
            width,
            height,
            free: vec![false; width * height],
            free_count: 0,
        };
        // Inside the house: cell centres in some room.
        for room in &obstacles.rooms {
            let (i0, i1, j0, j1) = grid.centre_range(*room);
            for j in j0..j1 {
                for i in i0..i1 {
                    if room.contains(grid.cell_centre_m((i, j))) {
                        if let Some(f) = grid.free.get_mut(j * width + i) {
                            *f = true;
                        }
                    }
                }
            }
        }
        // Blocked: centres whose disc overlaps a footprint.
        let r = obstacles.radius_m;
        for footprint in &obstacles.footprints {
            let reach = footprint.bounds().expanded(r);
            let (i0, i1, j0, j1) = grid.centre_range(reach);
            for j in j0..j1 {
                for i in i0..i1 {
                    let c = grid.cell_centre_m((i, j));
                    if footprint.distance_to(c) < r {
                        if let Some(f) = grid.free.get_mut(j * width + i) {
                            *f = false;
                        }
                    }
                }
            }
        }
        grid.free_count = grid.free.iter().filter(|&&f| f).count();
        Ok(grid)
    }

    /// Width and height in cells of a grid over `bounds`; errors for empty or non-finite
    /// bounds, a bad cell size, or more than [`MAX_GRID_CELLS`] cells.
    pub fn dimensions(bounds: Rect, cell_m: f64) -> Result<(usize, usize), NavError> {
        if !(cell_m.is_finite() && cell_m > 0.0) {
            return Err(NavError::InvalidConfig {
                field: "grid_cell_m",
                reason: format!("must be a positive number, got {cell_m}"),
            });
        }
        let size = bounds.size();
        if !(size.x.is_finite() && size.y.is_finite() && size.x > 0.0 && size.y > 0.0) {
            return Err(NavError::EmptyBounds);
        }
        let wf = (size.x / cell_m).ceil();
        let hf = (size.y / cell_m).ceil();
        let cells = wf * hf;
        if cells > MAX_GRID_CELLS as f64 {
            return Err(NavError::GridTooLarge {
                cells: cells.min(u64::MAX as f64) as u64,
            });
        }
        Ok((wf as usize, hf as usize))
    }

    /// Half-open index ranges `(i0, i1, j0, j1)` of the cells whose centres may lie in `rect`.
    fn centre_range(&self, rect: Rect) -> (usize, usize, usize, usize) {
        let lo = (rect.min - self.origin_m) / self.cell_m - DVec2::splat(0.5);
        let hi = (rect.max - self.origin_m) / self.cell_m - DVec2::splat(0.5);
        let clamp = |v: f64, n: usize| -> usize {
            if v.is_nan() {
                0
            } else {
                v.clamp(0.0, n as f64) as usize
            }
        };
        (
            clamp(lo.x.ceil(), self.width),
            clamp(hi.x.floor() + 1.0, self.width),
            clamp(lo.y.ceil(), self.height),
            clamp(hi.y.floor() + 1.0, self.height),
        )
    }

    /// Side of a cell, metres.
    pub fn cell_m(&self) -> f64 {
        self.cell_m
    }

    /// Number of cells along x.
    pub fn width_cells(&self) -> usize {
        self.width
    }

    /// Number of cells along y.
    pub fn height_cells(&self) -> usize {
        self.height
    }

    /// Minimum corner of cell `(0, 0)`, world frame, metres.
    pub fn origin_m(&self) -> DVec2 {
        self.origin_m
    }

    /// The cell containing `p`, if `p` lies on the grid.
    pub fn cell_of(&self, p_m: DVec2) -> Option<(usize, usize)> {
        let q = (p_m - self.origin_m) / self.cell_m;
        if !(q.x.is_finite() && q.y.is_finite()) || q.x < 0.0 || q.y < 0.0 {
            return None;
        }
        let (i, j) = (q.x.floor() as usize, q.y.floor() as usize);
        (i < self.width && j < self.height).then_some((i, j))
    }

    /// Centre of a cell, world frame, metres (also for cells off the grid).
    pub fn cell_centre_m(&self, cell: (usize, usize)) -> DVec2 {
        self.origin_m + (DVec2::new(cell.0 as f64, cell.1 as f64) + 0.5) * self.cell_m
    }

    /// Row-major index of a cell, if it lies on the grid.
    pub fn index_of(&self, cell: (usize, usize)) -> Option<usize> {
        (cell.0 < self.width && cell.1 < self.height).then(|| cell.1 * self.width + cell.0)
    }

    /// The cell of a row-major index.
    pub fn cell_at(&self, index: usize) -> (usize, usize) {
        (index % self.width.max(1), index / self.width.max(1))
    }

    /// Whether a cell is free (false off the grid).
    pub fn is_free(&self, cell: (usize, usize)) -> bool {
        self.index_of(cell)
            .and_then(|k| self.free.get(k).copied())
            .unwrap_or(false)
    }

    /// Whether the cell at signed coordinates is on the grid and free.
    pub fn is_free_signed(&self, i: i64, j: i64) -> bool {
        i >= 0 && j >= 0 && self.is_free((i as usize, j as usize))
    }

    /// The free flags, row by row.
    pub fn free_mask(&self) -> &[bool] {
        &self.free
    }

    /// The free cells, row by row (lowest `y` first, then lowest `x`).
    pub fn free_cells(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.free
            .iter()
            .enumerate()
            .filter(|(_, &f)| f)
            .map(|(k, _)| self.cell_at(k))
    }

    /// Number of free cells.
    pub fn free_cell_count(&self) -> usize {
        self.free_count
    }

    /// The free cell whose centre is nearest to `p` within `max_radius_m` (ties: lowest row,
    /// then lowest column).
    pub fn nearest_free_cell(&self, p_m: DVec2, max_radius_m: f64) -> Option<(usize, usize)> {
        if !(p_m.is_finite() && max_radius_m.is_finite() && max_radius_m >= 0.0) {
            return None;
        }
        let q = (p_m - self.origin_m) / self.cell_m;
        let reach = max_radius_m / self.cell_m + 1.0;
        let i0 = (q.x - reach).floor().max(0.0) as usize;
        let j0 = (q.y - reach).floor().max(0.0) as usize;
        let i1 = ((q.x + reach).ceil().max(0.0) as usize).min(self.width);
        let j1 = ((q.y + reach).ceil().max(0.0) as usize).min(self.height);
        let mut best: Option<((usize, usize), f64)> = None;
        for j in j0..j1 {
            for i in i0..i1 {
                if !self.is_free((i, j)) {
                    continue;
                }
                let d = (self.cell_centre_m((i, j)) - p_m).length();
                if d <= max_radius_m && best.is_none_or(|(_, bd)| d < bd) {
                    best = Some(((i, j), d));
                }
            }
        }
        best.map(|(c, _)| c)
    }

    /// Whether the straight segment from `a_m` to `b_m` crosses only free cells, not counting
    /// the cells that contain `a_m` and `b_m` themselves (so that continuous end points close
    /// to an obstacle, whose own cell centre is blocked, can still be joined). Where the
    /// segment passes exactly through a cell corner both side cells must be free.
    /// False when either end is off the grid.
    pub fn segment_is_free(&self, a_m: DVec2, b_m: DVec2) -> bool {
        let (Some(ca), Some(cb)) = (self.cell_of(a_m), self.cell_of(b_m)) else {
            return false;
        };
        let mut ok = true;
        traverse_cells(
            (a_m - self.origin_m) / self.cell_m,
            (b_m - self.origin_m) / self.cell_m,
            |i, j| {
                let on_end = (i >= 0 && j >= 0)
                    && ((i as usize, j as usize) == ca || (i as usize, j as usize) == cb);
                if !on_end && !self.is_free_signed(i, j) {
                    ok = false;
                }
                ok
            },
        );
        ok
    }
}

impl NavGrid {
    /// Whether the segment between the centres of cells `a` and `b` crosses only free cells
    /// (the two end cells are not tested; a corner crossing needs both side cells). The
    /// integer form of [`NavGrid::segment_is_free`] for cell centres, used by the geodesic
    /// search. False when either cell is off the grid.
    pub fn centres_see_each_other(&self, a: (usize, usize), b: (usize, usize)) -> bool {
        if self.index_of(a).is_none() || self.index_of(b).is_none() {
            return false;
        }
        let w = self.width as i64;
        let free = |x: i64, y: i64| -> bool {
            // Inside the bounding box of two on-grid cells, so on the grid.
            self.free
                .get((y * w + x) as usize)
                .copied()
                .unwrap_or(false)
        };
        walk_cells(
            (a.0 as i64, a.1 as i64),
            (b.0 as i64, b.1 as i64),
            |x, y, role| match role {
                CellRole::Start | CellRole::End => true,
                CellRole::CornerSide | CellRole::Between => free(x, y),
            },
        )
    }
}

/// Visits every unit cell crossed by the segment from `a` to `b` (coordinates in cells), in
/// order, calling `visit(i, j)` until it returns false. A crossing exactly through a corner
/// visits both side cells.
/// Nothing is visited when a coordinate is not finite or beyond [`MAX_TRAVERSE_COORD`].
pub fn traverse_cells(a: DVec2, b: DVec2, mut visit: impl FnMut(i64, i64) -> bool) {
    let in_range = |v: DVec2| v.is_finite() && v.abs().max_element() <= MAX_TRAVERSE_COORD;
    if !(in_range(a) && in_range(b)) {
        return;
    }
    let mut i = a.x.floor() as i64;
    let mut j = a.y.floor() as i64;
    let end_i = b.x.floor() as i64;
    let end_j = b.y.floor() as i64;
    let d = b - a;
    let step_i: i64 = if d.x > 0.0 { 1 } else { -1 };
    let step_j: i64 = if d.y > 0.0 { 1 } else { -1 };
    let t_delta_x = if d.x != 0.0 {
        (1.0 / d.x).abs()
    } else {
        f64::INFINITY
    };
    let t_delta_y = if d.y != 0.0 {
        (1.0 / d.y).abs()
    } else {
        f64::INFINITY
    };
    let mut t_max_x = if d.x > 0.0 {
        ((i + 1) as f64 - a.x) / d.x
    } else if d.x < 0.0 {
        (i as f64 - a.x) / d.x
    } else {
        f64::INFINITY
    };
    let mut t_max_y = if d.y > 0.0 {
        ((j + 1) as f64 - a.y) / d.y
    } else if d.y < 0.0 {
        (j as f64 - a.y) / d.y
    } else {
        f64::INFINITY
    };
    if !visit(i, j) {
        return;
    }
    let max_steps = (end_i - i).abs() + (end_j - j).abs() + 2;
    for _ in 0..max_steps {
        if i == end_i && j == end_j {
            return;
        }
        let tie = (t_max_x - t_max_y).abs() < 1e-12;
        if tie {
            if t_max_x > 1.0 {
                return;
            }
            // Through a corner: both side cells, then the diagonal one.
            if !visit(i + step_i, j) || !visit(i, j + step_j) {
                return;
            }
            i += step_i;
            j += step_j;
            t_max_x += t_delta_x;
            t_max_y += t_delta_y;
        } else if t_max_x < t_max_y {
            if t_max_x > 1.0 {
                return;
            }
            i += step_i;
            t_max_x += t_delta_x;
        } else {
            if t_max_y > 1.0 {
                return;
            }
            j += step_j;
            t_max_y += t_delta_y;
        }
        if !visit(i, j) {
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builder::fixtures;

    fn config() -> NavigationConfig {
        NavigationConfig::default()
    }

    #[test]
    fn free_cells_match_the_exact_disc_test() {
        let house = fixtures::room_with_cube(4.0, 3.0);
        let cfg = config();
        let grid = NavGrid::new(&house, &cfg).unwrap();
        let obstacles = ObstacleIndex::new(&house, cfg.agent_radius_m, cfg.agent_height_m);
        assert_eq!(grid.width_cells(), 80);
        assert_eq!(grid.height_cells(), 60);
        for j in 0..grid.height_cells() {
            for i in 0..grid.width_cells() {
                let c = grid.cell_centre_m((i, j));
                assert_eq!(
                    grid.is_free((i, j)),
                    obstacles.is_navigable(c),
                    "cell {i},{j}"
                );
            }
        }
        // Wall inner face at 0.05, radius 0.1: the first free centre is beyond 0.15.
        assert!(!grid.is_free(grid.cell_of(DVec2::new(0.12, 1.0)).unwrap()));
        assert!(grid.is_free(grid.cell_of(DVec2::new(0.18, 1.0)).unwrap()));
        // The cube [1.5, 2.5] x [1, 2] blocks its cells and a 0.1 m margin.
        assert!(!grid.is_free(grid.cell_of(DVec2::new(2.0, 1.5)).unwrap()));
        assert!(!grid.is_free(grid.cell_of(DVec2::new(1.42, 1.5)).unwrap()));
        assert!(grid.is_free(grid.cell_of(DVec2::new(1.37, 1.5)).unwrap()));
        // Free area roughly: (4 - 0.3) x (3 - 0.3) minus (1.2 x 1.2 with rounded corners).
        let area = grid.free_cell_count() as f64 * 0.05 * 0.05;
        let expected = 3.7 * 2.7 - (1.0 + 4.0 * 0.1 + std::f64::consts::PI * 0.01);
        assert!((area - expected).abs() < 0.2, "area {area} vs {expected}");
        assert_eq!(grid.free_cells().count(), grid.free_cell_count());
        assert!(grid.free_cells().all(|c| grid.is_free(c)));
    }

    #[test]
    fn lintel_and_table_top_height_rule() {
        let mut b = fixtures::empty_room(3.0, 3.0);
        // A high shelf (z from 1.6 m) does not block; a low one does.
        let high = fixtures::box_solid(
            Rect::from_centre_size(DVec2::new(1.0, 1.5), DVec2::splat(0.4)),
            1.6,
            2.0,
            crate::catalogue::Colour::Red,
        );
        let low = fixtures::box_solid(
            Rect::from_centre_size(DVec2::new(2.0, 1.5), DVec2::splat(0.4)),
            0.7,
            0.8,
            crate::catalogue::Colour::Red,
        );
        let ann = fixtures::annotation(
            crate::catalogue::Category::Table,
            crate::catalogue::RoomType::LivingRoom,
            crate::catalogue::Colour::Red,
        );
        b.add_object(crate::house::RoomId(0), vec![high, low], ann);
        let house = b.build();
        let grid = NavGrid::new(&house, &config()).unwrap();
        assert!(grid.is_free(grid.cell_of(DVec2::new(1.0, 1.5)).unwrap()));
        assert!(!grid.is_free(grid.cell_of(DVec2::new(2.0, 1.5)).unwrap()));
    }

    #[test]
    fn doorway_cells_are_free_and_outside_is_not() {
        let house = fixtures::two_rooms(4.0).build();
        let grid = NavGrid::new(&house, &config()).unwrap();
        assert!(grid.is_free(grid.cell_of(DVec2::new(4.01, 2.0)).unwrap()));
        assert!(!grid.is_free(grid.cell_of(DVec2::new(4.01, 1.0)).unwrap()));
        assert!(grid.cell_of(DVec2::new(-0.01, 1.0)).is_none());
        assert!(grid.cell_of(DVec2::new(8.01, 1.0)).is_none());
    }

    #[test]
    fn nearest_free_cell_snaps_out_of_a_wall() {
        let house = fixtures::empty_room(3.0, 3.0).build();
        let grid = NavGrid::new(&house, &config()).unwrap();
        let c = grid.nearest_free_cell(DVec2::new(0.0, 1.5), 0.3).unwrap();
        assert!(grid.is_free(c));
        let centre = grid.cell_centre_m(c);
        assert!((centre.x - 0.175).abs() < 1e-9, "{centre}");
        assert!(grid.nearest_free_cell(DVec2::new(0.0, 1.5), 0.1).is_none());
    }

    #[test]
    fn absurd_inputs_are_errors_not_panics() {
        let house = fixtures::empty_room(3.0, 3.0).build();
        let tiny = NavigationConfig {
            grid_cell_m: 1e-4,
            ..config()
        };
        assert!(matches!(
            NavGrid::new(&house, &tiny),
            Err(NavError::GridTooLarge { .. })
        ));
        let mut flat = house.clone();
        flat.bounds = Rect::from_corners(DVec2::ZERO, DVec2::new(3.0, 0.0));
        assert!(matches!(
            NavGrid::new(&flat, &config()),
            Err(NavError::EmptyBounds)
        ));
        let grid = NavGrid::new(&house, &config()).unwrap();
        assert!(grid.cell_of(DVec2::new(f64::NAN, 1.0)).is_none());
        assert!(!grid.segment_is_free(DVec2::new(1.0, 1.0), DVec2::new(1e300, 1.0)));
        assert!(grid
            .nearest_free_cell(DVec2::splat(f64::INFINITY), 1.0)
            .is_none());
        let mut visits = 0;
        traverse_cells(DVec2::splat(-1e300), DVec2::splat(1e300), |_, _| {
            visits += 1;
            true
        });
        assert_eq!(visits, 0);
    }

    #[test]
    fn integer_line_of_sight_matches_the_segment_test() {
        use rand::{Rng, SeedableRng};
        let mut b = fixtures::two_rooms(3.0);
        let ann = fixtures::annotation(
            crate::catalogue::Category::Cabinet,
            crate::catalogue::RoomType::LivingRoom,
            crate::catalogue::Colour::Red,
        );
        for (c, r) in [(DVec2::new(1.5, 1.5), 0.3), (DVec2::new(4.2, 0.9), 0.2)] {
            let part = fixtures::box_solid(
                Rect::from_centre_size(c, DVec2::splat(2.0 * r)),
                0.0,
                1.0,
                crate::catalogue::Colour::Red,
            );
            b.add_object(crate::house::RoomId(0), vec![part], ann.clone());
        }
        let house = b.build();
        let grid = NavGrid::new(&house, &config()).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let (w, h) = (grid.width_cells(), grid.height_cells());
        let (mut clear, mut blocked) = (0, 0);
        for _ in 0..3000 {
            let a = (rng.random_range(0..w), rng.random_range(0..h));
            let d = (rng.random_range(-30i64..=30), rng.random_range(-30i64..=30));
            let bx = (a.0 as i64 + d.0).clamp(0, w as i64 - 1) as usize;
            let by = (a.1 as i64 + d.1).clamp(0, h as i64 - 1) as usize;
            let b = (bx, by);
            let fast = grid.centres_see_each_other(a, b);
            let slow = grid.segment_is_free(grid.cell_centre_m(a), grid.cell_centre_m(b));
            assert_eq!(fast, slow, "{a:?} -> {b:?}");
            if fast {
                clear += 1;
            } else {
                blocked += 1;
            }
        }
        assert!(clear > 300 && blocked > 300, "{clear} / {blocked}");
        // Exact diagonals and axis lines.
        let (a, b) = ((10, 10), (20, 20));
        assert_eq!(
            grid.centres_see_each_other(a, b),
            grid.segment_is_free(grid.cell_centre_m(a), grid.cell_centre_m(b))
        );
        assert!(!grid.centres_see_each_other((0, 0), (w, 0)));
    }

    #[test]
    fn traversal_visits_contiguous_cells_and_corners() {
        let mut seen = Vec::new();
        traverse_cells(DVec2::new(0.5, 0.5), DVec2::new(3.5, 1.5), |i, j| {
            seen.push((i, j));
            true
        });
        assert_eq!(seen.first(), Some(&(0, 0)));
        assert_eq!(seen.last(), Some(&(3, 1)));
        for w in seen.windows(2) {
            let d = (w[1].0 - w[0].0).abs() + (w[1].1 - w[0].1).abs();
            assert!(d <= 2, "{seen:?}");
        }
        // Exact diagonal: both side cells are visited.
        let mut diag = Vec::new();
        traverse_cells(DVec2::new(0.5, 0.5), DVec2::new(1.5, 1.5), |i, j| {
            diag.push((i, j));
            true
        });
        assert!(diag.contains(&(1, 0)) && diag.contains(&(0, 1)), "{diag:?}");
    }

    #[test]
    fn segment_check_sees_the_cube() {
        let house = fixtures::room_with_cube(4.0, 3.0);
        let grid = NavGrid::new(&house, &config()).unwrap();
        assert!(!grid.segment_is_free(DVec2::new(0.5, 1.5), DVec2::new(3.5, 1.5)));
        assert!(grid.segment_is_free(DVec2::new(0.5, 0.4), DVec2::new(3.5, 0.4)));
    }
}
