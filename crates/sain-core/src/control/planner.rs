//! A* on the planning grid, 8-connected with octile costs, and string pulling.
//!
//! Moves go to the 8 neighbours of a cell; a diagonal move needs both cells it cuts past to
//! be passable (no corner cutting). Costs are integers (1000 per straight step, 1414 per
//! diagonal), the heuristic is the octile distance in the same units, so the search is exact,
//! consistent and deterministic (ties broken by the smaller heuristic, then the cell index).
//! The cell path is then string-pulled: a greedy scan keeps a cell only when the straight
//! segment from the last kept cell to the next one would cross a non-passable cell, checked
//! by a supercover walk that visits every cell the segment touches (both side cells when it
//! passes exactly through a corner).

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use glam::DVec2;

use super::planner_grid::ClearanceGrid;
use super::{ControlError, PlannerConfig, PlannerGrid};
use crate::maps::CellIndex;
use sain_types::cell_walk::walk_cells;

/// Cost of a straight step, in cost units.
const STRAIGHT: u64 = 1000;
/// Cost of a diagonal step, in cost units (1000 * sqrt 2, rounded down).
const DIAGONAL: u64 = 1414;
/// The octile distance overestimates Euclidean distance by at most this factor.
const OCTILE_OVER_EUCLID: f64 = 1.082_392_200_292_394;

/// The neighbour offsets, in the fixed order they are expanded.
const MOVES: [(i64, i64, u64); 8] = [
    (1, 0, STRAIGHT),
    (-1, 0, STRAIGHT),
    (0, 1, STRAIGHT),
    (0, -1, STRAIGHT),
    (1, 1, DIAGONAL),
    (1, -1, DIAGONAL),
    (-1, 1, DIAGONAL),
    (-1, -1, DIAGONAL),
];

/// Where a plan should end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PlanGoal {
    /// Exactly this cell of the planning grid (it must be passable).
    Cell(CellIndex),
    /// The reachable cell nearest to the point among the cell holding it and the cells whose
    /// centres lie within `radius_m` of it.
    Point {
        /// The goal point, odometry frame, metres.
        point_in_odom_m: DVec2,
        /// Search radius around it, metres.
        radius_m: f64,
    },
}

/// A planned path.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedPath {
    /// The 8-connected cells from the start cell to the goal cell (planning-grid cells).
    pub cells: Vec<CellIndex>,
    /// The points to visit after the start, string-pulled, odometry frame, metres; the last
    /// is the goal cell's centre. Empty when the start cell is the goal.
    pub waypoints_in_odom_m: Vec<DVec2>,
    /// Length of the cell path, metres.
    pub grid_length_m: f64,
    /// Length of the polyline from the start position through the waypoints, metres.
    pub length_m: f64,
    /// The goal cell reached.
    pub goal_cell: CellIndex,
}

impl PlannedPath {
    /// The goal cell's centre, odometry frame, metres (the start when there is no waypoint).
    pub fn end_in_odom_m(&self) -> Option<DVec2> {
        self.waypoints_in_odom_m.last().copied()
    }
}

/// Octile distance between two cells, in cells.
///
/// ```
/// use sain_core::CellIndex;
/// use sain_core::control::planner::octile_distance_cells;
/// let d = octile_distance_cells(CellIndex::new(0, 0), CellIndex::new(3, 1));
/// assert!((d - (2.0 + 2f64.sqrt())).abs() < 1e-12);
/// ```
pub fn octile_distance_cells(a: CellIndex, b: CellIndex) -> f64 {
    let dx = (a.x as f64 - b.x as f64).abs();
    let dy = (a.y as f64 - b.y as f64).abs();
    dx.max(dy) + (std::f64::consts::SQRT_2 - 1.0) * dx.min(dy)
}

fn octile_units(ax: i64, ay: i64, bx: i64, by: i64) -> u64 {
    let dx = ax.abs_diff(bx);
    let dy = ay.abs_diff(by);
    let (hi, lo) = if dx > dy { (dx, dy) } else { (dy, dx) };
    STRAIGHT * (hi - lo) + DIAGONAL * lo
}

/// Whether the straight segment between the centres of `a` and `b` touches only passable
/// cells (a supercover walk: both side cells count when it passes exactly through a corner).
pub fn line_of_sight(
    nav: &PlannerGrid,
    a: CellIndex,
    b: CellIndex,
    unknown_traversable: bool,
) -> bool {
    walk_cells(
        (a.x as i64, a.y as i64),
        (b.x as i64, b.y as i64),
        |x, y, _| nav.passable_signed(x, y, unknown_traversable),
    )
}

/// String-pulls a cell path: the cells to visit after the first, keeping a cell only where
/// the straight segment from the previously kept cell to the following one is not clear.
/// The last cell is always kept; a path of one cell gives nothing.
pub fn string_pull(
    nav: &PlannerGrid,
    cells: &[CellIndex],
    unknown_traversable: bool,
) -> Vec<CellIndex> {
    let mut out = Vec::new();
    let n = cells.len();
    if n < 2 {
        return out;
    }
    let mut anchor = 0usize;
    let mut i = 1usize;
    while i < n {
        let (Some(&a), Some(&c)) = (cells.get(anchor), cells.get(i)) else {
            break;
        };
        if line_of_sight(nav, a, c, unknown_traversable) {
            i += 1;
            continue;
        }
        if i - 1 == anchor {
            // Not even the next cell is visible (only from a blocked start): keep it.
            out.push(c);
            anchor = i;
            i += 1;
        } else if let Some(&prev) = cells.get(i - 1) {
            out.push(prev);
            anchor = i - 1;
        } else {
            break;
        }
    }
    if let Some(&last) = cells.last() {
        if out.last() != Some(&last) {
            out.push(last);
        }
    }
    out
}

/// The A* planner, with scratch buffers reused between searches.
#[derive(Debug, Clone)]
pub struct Planner {
    config: PlannerConfig,
    cost: Vec<u64>,
    parent: Vec<u32>,
    stamp: Vec<u32>,
    generation: u32,
    heap: BinaryHeap<Reverse<(u64, u64, u32)>>,
    /// The grid with blocked cells grown by the preferred clearance, updated per plan.
    clearance: ClearanceGrid,
    /// Largest path cost (f = g + h) the current search may reach, cost units.
    cost_cap: u64,
    /// Cells expanded by the searches of the last `plan` or `plan_to_any`.
    last_expanded_cells: usize,
}

impl Planner {
    /// A planner with the given settings.
    pub fn new(config: PlannerConfig) -> Result<Self, ControlError> {
        config.validate()?;
        Ok(Self {
            config,
            cost: Vec::new(),
            parent: Vec::new(),
            stamp: Vec::new(),
            generation: 0,
            heap: BinaryHeap::new(),
            clearance: ClearanceGrid::default(),
            cost_cap: u64::MAX,
            last_expanded_cells: 0,
        })
    }

    /// Cells expanded by all searches of the last [`Planner::plan`] or
    /// [`Planner::plan_to_any`] (plain, clearance and refinement searches together).
    pub fn last_expanded_cells(&self) -> usize {
        self.last_expanded_cells
    }

    /// Cost of a cell path, cost units.
    fn path_cost(cells: &[CellIndex]) -> u64 {
        cells
            .windows(2)
            .map(|w| match w {
                [a, b] if a.x != b.x && a.y != b.y => DIAGONAL,
                _ => STRAIGHT,
            })
            .sum()
    }

    /// The cost cap of a clearance search after a plain path of `plain_cost`.
    fn detour_cap(&self, plain_cost: u64) -> u64 {
        let ratio = self.config.clearance_max_detour_ratio.max(1.0);
        // One straight step of slack: the clearance search may start from an escape cell.
        let cap = plain_cost as f64 * ratio + STRAIGHT as f64;
        if cap < u64::MAX as f64 {
            cap as u64
        } else {
            u64::MAX
        }
    }

    /// Runs `search` on the grid grown by the preferred clearance with the cost cap set.
    fn with_clearance<T>(
        &mut self,
        nav: &PlannerGrid,
        cap: u64,
        search: impl FnOnce(&mut Self, &PlannerGrid) -> Result<T, ControlError>,
    ) -> Result<T, ControlError> {
        let mut clearance = std::mem::take(&mut self.clearance);
        let wide = clearance.update(nav, self.config.preferred_clearance_m);
        self.cost_cap = cap;
        let found = search(self, wide);
        self.cost_cap = u64::MAX;
        self.clearance = clearance;
        found
    }

    /// The settings.
    pub fn config(&self) -> &PlannerConfig {
        &self.config
    }

    /// Plans from a start position to a goal on the grid.
    ///
    /// Unknown cells are crossed when the configuration allows it. A blocked start cell (the
    /// agent in an inflated band) is left through the nearest passable cell within the escape
    /// radius. Fails with [`ControlError::NoPath`] when no goal cell is reachable.
    ///
    /// With a `preferred_clearance_m`, the plain path found is replaced by one on the grid
    /// with blocked cells grown by it, when that costs at most `clearance_max_detour_ratio`
    /// times as much (that search stops at the cap: it never sweeps the window for a path the
    /// plain grid already has).
    pub fn plan(
        &mut self,
        nav: &PlannerGrid,
        start_in_odom_m: DVec2,
        goal: PlanGoal,
    ) -> Result<PlannedPath, ControlError> {
        self.last_expanded_cells = 0;
        let plain = self.plan_on(nav, start_in_odom_m, goal)?;
        if self.config.preferred_clearance_m <= 0.0 {
            return Ok(plain);
        }
        let cap = self.detour_cap(Self::path_cost(&plain.cells));
        let wide = self.with_clearance(nav, cap, |planner, wide| {
            planner.plan_on(wide, start_in_odom_m, goal)
        });
        Ok(wide.unwrap_or(plain))
    }

    fn plan_on(
        &mut self,
        nav: &PlannerGrid,
        start_in_odom_m: DVec2,
        goal: PlanGoal,
    ) -> Result<PlannedPath, ControlError> {
        let unknown = self.config.unknown_traversable;
        match goal {
            PlanGoal::Cell(c) => {
                if nav.geometry().linear_index(c).is_none() {
                    let p = nav.centre_of(c);
                    return Err(ControlError::GoalOffGrid { x_m: p.x, y_m: p.y });
                }
                if !nav.passable(c, unknown) {
                    let p = nav.centre_of(c);
                    return Err(ControlError::GoalBlocked { x_m: p.x, y_m: p.y });
                }
                let (gx, gy) = (c.x as i64, c.y as i64);
                self.plan_with(
                    nav,
                    start_in_odom_m,
                    |x, y| x == gx && y == gy,
                    |x, y| octile_units(x, y, gx, gy),
                    || format!("cell ({gx}, {gy})"),
                )
            }
            PlanGoal::Point {
                point_in_odom_m: p,
                radius_m,
            } => {
                if !p.is_finite() || radius_m.is_nan() {
                    return Err(ControlError::NonFinite { what: "goal point" });
                }
                let Some(pc) = nav.cell_of(p) else {
                    return Err(ControlError::GoalOffGrid { x_m: p.x, y_m: p.y });
                };
                let res = nav.geometry().resolution_m;
                let r_m = radius_m.clamp(0.0, 1.0e4);
                let r_cells = r_m / res;
                let slack =
                    (OCTILE_OVER_EUCLID * (r_cells + 0.71) * STRAIGHT as f64).ceil() as u64 + 1;
                let (px, py) = (pc.x as i64, pc.y as i64);
                let geometry = *nav.geometry();
                let in_goal = move |x: i64, y: i64| {
                    (x == px && y == py)
                        || (x >= 0
                            && y >= 0
                            && geometry
                                .odom_from_cell(CellIndex::new(x as u32, y as u32))
                                .distance(p)
                                <= r_m + 1e-9)
                };
                let first = self.plan_with(
                    nav,
                    start_in_odom_m,
                    in_goal,
                    |x, y| octile_units(x, y, px, py).saturating_sub(slack),
                    || format!("within {r_m:.2} m of ({:.2}, {:.2})", p.x, p.y),
                )?;
                // Refine: the goal-set cell nearest the point that is connected to the first
                // one inside the goal set.
                let c0 = first.goal_cell;
                let best = nearest_in_goal_set(nav, c0, unknown, &in_goal, p);
                if best == c0 {
                    return Ok(first);
                }
                let tail = self.plan_on(nav, nav.centre_of(c0), PlanGoal::Cell(best))?;
                let mut cells = first.cells;
                cells.extend(tail.cells.iter().skip(1).copied());
                Ok(self.finish(nav, start_in_odom_m, cells))
            }
        }
    }

    /// Plans from a start position to the nearest (by path length) passable cell for which
    /// `is_goal` holds (Dijkstra's search).
    pub fn plan_to_any(
        &mut self,
        nav: &PlannerGrid,
        start_in_odom_m: DVec2,
        is_goal: impl Fn(CellIndex) -> bool,
    ) -> Result<PlannedPath, ControlError> {
        let goal = |x: i64, y: i64| x >= 0 && y >= 0 && is_goal(CellIndex::new(x as u32, y as u32));
        let describe = || "a cell of the goal set".to_string();
        self.last_expanded_cells = 0;
        let plain = self.plan_with(nav, start_in_odom_m, goal, |_, _| 0, describe)?;
        if self.config.preferred_clearance_m <= 0.0 {
            return Ok(plain);
        }
        let cap = self.detour_cap(Self::path_cost(&plain.cells));
        let wide = self.with_clearance(nav, cap, |planner, wide| {
            planner.plan_with(wide, start_in_odom_m, goal, |_, _| 0, describe)
        });
        Ok(wide.unwrap_or(plain))
    }

    fn plan_with(
        &mut self,
        nav: &PlannerGrid,
        start_in_odom_m: DVec2,
        is_goal: impl Fn(i64, i64) -> bool,
        heuristic: impl Fn(i64, i64) -> u64,
        describe: impl Fn() -> String,
    ) -> Result<PlannedPath, ControlError> {
        let unknown = self.config.unknown_traversable;
        if !start_in_odom_m.is_finite() {
            return Err(ControlError::NonFinite {
                what: "start position",
            });
        }
        let Some(start_cell) = nav.cell_of(start_in_odom_m) else {
            return Err(ControlError::StartOffGrid {
                x_m: start_in_odom_m.x,
                y_m: start_in_odom_m.y,
            });
        };
        let mut prefix = Vec::new();
        let search_start = if nav.passable(start_cell, unknown) {
            start_cell
        } else {
            let r = self.config.start_escape_radius_m;
            let Some(c) = nearest_passable(nav, start_in_odom_m, r, unknown) else {
                return Err(ControlError::StartEnclosed {
                    x_m: start_in_odom_m.x,
                    y_m: start_in_odom_m.y,
                    radius_m: r,
                });
            };
            prefix.push(start_cell);
            c
        };
        let mut cells = self.search(nav, search_start, &is_goal, &heuristic, &describe)?;
        prefix.append(&mut cells);
        Ok(self.finish(nav, start_in_odom_m, prefix))
    }

    fn finish(
        &self,
        nav: &PlannerGrid,
        start_in_odom_m: DVec2,
        cells: Vec<CellIndex>,
    ) -> PlannedPath {
        let unknown = self.config.unknown_traversable;
        let res = nav.geometry().resolution_m;
        let grid_length_m = cells
            .windows(2)
            .map(|w| match w {
                [a, b] if a.x != b.x && a.y != b.y => res * std::f64::consts::SQRT_2,
                _ => res,
            })
            .sum();
        // A blocked start cell is left straight to its escape cell, which anchors the pull.
        let start_blocked = cells.first().is_some_and(|c| !nav.passable(*c, unknown));
        let pulled = if start_blocked {
            let mut v: Vec<CellIndex> = cells.get(1).copied().into_iter().collect();
            v.extend(string_pull(nav, cells.get(1..).unwrap_or(&[]), unknown));
            v
        } else {
            string_pull(nav, &cells, unknown)
        };
        let waypoints_in_odom_m: Vec<DVec2> = pulled.iter().map(|c| nav.centre_of(*c)).collect();
        let mut length_m = 0.0;
        let mut prev = start_in_odom_m;
        for w in &waypoints_in_odom_m {
            length_m += prev.distance(*w);
            prev = *w;
        }
        let goal_cell = cells.last().copied().unwrap_or(CellIndex::new(0, 0));
        PlannedPath {
            cells,
            waypoints_in_odom_m,
            grid_length_m,
            length_m,
            goal_cell,
        }
    }

    fn search(
        &mut self,
        nav: &PlannerGrid,
        start: CellIndex,
        is_goal: &impl Fn(i64, i64) -> bool,
        heuristic: &impl Fn(i64, i64) -> u64,
        describe: &impl Fn() -> String,
    ) -> Result<Vec<CellIndex>, ControlError> {
        let unknown = self.config.unknown_traversable;
        let g = *nav.geometry();
        let n = g.cell_count();
        let w = g.width_cells as i64;
        if self.cost.len() != n {
            self.cost = vec![0; n];
            self.parent = vec![u32::MAX; n];
            self.stamp = vec![0; n];
            self.generation = 0;
        }
        if self.generation == u32::MAX {
            self.stamp.iter_mut().for_each(|s| *s = 0);
            self.generation = 0;
        }
        self.generation += 1;
        let gen = self.generation;
        self.heap.clear();
        let Some(si) = g.linear_index(start) else {
            return Err(ControlError::StartOffGrid {
                x_m: g.odom_from_cell(start).x,
                y_m: g.odom_from_cell(start).y,
            });
        };
        if let (Some(c), Some(p), Some(s)) = (
            self.cost.get_mut(si),
            self.parent.get_mut(si),
            self.stamp.get_mut(si),
        ) {
            *c = 0;
            *p = u32::MAX;
            *s = gen;
        }
        let (sx, sy) = (start.x as i64, start.y as i64);
        let h0 = heuristic(sx, sy);
        self.heap.push(Reverse((h0, h0, si as u32)));
        let mut expanded = 0usize;
        while let Some(Reverse((f, h, i))) = self.heap.pop() {
            let iu = i as usize;
            let gi = self.cost.get(iu).copied().unwrap_or(u64::MAX);
            if gi.saturating_add(h) < f {
                continue; // stale entry
            }
            let (x, y) = (i as i64 % w, i as i64 / w);
            if is_goal(x, y) {
                self.last_expanded_cells += expanded;
                return Ok(self.trace(&g, iu));
            }
            expanded += 1;
            if expanded > self.config.max_expansions {
                self.last_expanded_cells += expanded;
                return Err(ControlError::SearchLimit {
                    limit: self.config.max_expansions,
                });
            }
            for &(dx, dy, step) in &MOVES {
                let (nx, ny) = (x + dx, y + dy);
                if !nav.passable_signed(nx, ny, unknown) {
                    continue;
                }
                if dx != 0
                    && dy != 0
                    && !(nav.passable_signed(x + dx, y, unknown)
                        && nav.passable_signed(x, y + dy, unknown))
                {
                    continue;
                }
                let ni = (ny * w + nx) as usize;
                let ng = gi + step;
                let (Some(c), Some(p), Some(s)) = (
                    self.cost.get_mut(ni),
                    self.parent.get_mut(ni),
                    self.stamp.get_mut(ni),
                ) else {
                    continue;
                };
                if *s == gen && *c <= ng {
                    continue;
                }
                let nh = heuristic(nx, ny);
                if ng.saturating_add(nh) > self.cost_cap {
                    continue; // beyond the cost cap: no path through here is wanted
                }
                *s = gen;
                *c = ng;
                *p = i;
                self.heap.push(Reverse((ng + nh, nh, ni as u32)));
            }
        }
        self.last_expanded_cells += expanded;
        Err(ControlError::NoPath {
            expanded,
            goal: describe(),
        })
    }

    fn trace(&self, g: &crate::maps::GridGeometry, goal: usize) -> Vec<CellIndex> {
        let mut out = vec![g.cell_of_linear(goal)];
        let mut i = goal;
        while let Some(&p) = self.parent.get(i) {
            if p == u32::MAX || out.len() > self.parent.len() {
                break;
            }
            i = p as usize;
            out.push(g.cell_of_linear(i));
        }
        out.reverse();
        out
    }
}

/// The passable cell nearest to a point within `radius_m` (ties: lowest row, then column).
fn nearest_passable(
    nav: &PlannerGrid,
    point_in_odom_m: DVec2,
    radius_m: f64,
    unknown: bool,
) -> Option<CellIndex> {
    let c = nav.cell_of(point_in_odom_m)?;
    let r = (radius_m.clamp(0.0, 100.0) / nav.geometry().resolution_m).ceil() as i64;
    let mut best: Option<(f64, CellIndex)> = None;
    for y in c.y as i64 - r..=c.y as i64 + r {
        for x in c.x as i64 - r..=c.x as i64 + r {
            if x < 0 || y < 0 || !nav.passable_signed(x, y, unknown) {
                continue;
            }
            let cell = CellIndex::new(x as u32, y as u32);
            let d = nav.centre_of(cell).distance(point_in_odom_m);
            if d <= radius_m && best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, cell));
            }
        }
    }
    best.map(|b| b.1)
}

/// Floods the goal set from `from` (8-connected, no corner cutting) and returns its cell
/// nearest to `point_in_odom_m` (ties: the one found first).
fn nearest_in_goal_set(
    nav: &PlannerGrid,
    from: CellIndex,
    unknown: bool,
    in_goal: &impl Fn(i64, i64) -> bool,
    point_in_odom_m: DVec2,
) -> CellIndex {
    let mut seen = std::collections::HashSet::new();
    let mut queue = std::collections::VecDeque::new();
    seen.insert(from);
    queue.push_back(from);
    let mut best = (nav.centre_of(from).distance(point_in_odom_m), from);
    while let Some(c) = queue.pop_front() {
        let (x, y) = (c.x as i64, c.y as i64);
        for &(dx, dy, _) in &MOVES {
            let (nx, ny) = (x + dx, y + dy);
            if !nav.passable_signed(nx, ny, unknown) || !in_goal(nx, ny) {
                continue;
            }
            if dx != 0
                && dy != 0
                && !(nav.passable_signed(x + dx, y, unknown)
                    && nav.passable_signed(x, y + dy, unknown))
            {
                continue;
            }
            let n = CellIndex::new(nx as u32, ny as u32);
            if seen.insert(n) {
                let d = nav.centre_of(n).distance(point_in_odom_m);
                if d < best.0 - 1e-12 {
                    best = (d, n);
                }
                queue.push_back(n);
            }
        }
    }
    best.1
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::CellClass;
    use crate::maps::{Grid, GridGeometry};

    fn open(w: u32, h: u32) -> PlannerGrid {
        let g = GridGeometry::new(0.05, DVec2::ZERO, w, h).unwrap();
        PlannerGrid::new(Grid::filled(g, CellClass::Free))
    }

    fn planner(unknown: bool) -> Planner {
        Planner::new(PlannerConfig {
            unknown_traversable: unknown,
            preferred_clearance_m: 0.0,
            ..Default::default()
        })
        .unwrap()
    }

    #[test]
    fn preferred_clearance_keeps_off_corners_and_falls_back_in_narrow_gaps() {
        // A wall with a 0.5 m gap, and another grid with a 0.1 m gap.
        for (gap_cells, expect_clear) in [(10u32, true), (2, false)] {
            let mut nav = open(80, 80);
            for y in 0..80 {
                if !(40..40 + gap_cells).contains(&y) {
                    nav.set(CellIndex::new(40, y), CellClass::Blocked);
                }
            }
            let mut p = Planner::new(PlannerConfig::default()).unwrap();
            let start = nav.centre_of(CellIndex::new(10, 10));
            let path = p
                .plan(&nav, start, PlanGoal::Cell(CellIndex::new(70, 10)))
                .unwrap();
            assert_valid(&nav, &path, true);
            let wide = nav.dilated(0.1);
            let clear = path.cells.iter().all(|c| wide.passable(*c, true));
            assert_eq!(clear, expect_clear, "gap of {gap_cells} cells");
        }
        // The dilation is 2 cells (0.1 m) along the axes.
        let mut nav = open(20, 20);
        nav.set(CellIndex::new(10, 10), CellClass::Blocked);
        let wide = nav.dilated(0.1);
        assert_eq!(wide.class(CellIndex::new(12, 10)), CellClass::Blocked);
        assert_eq!(wide.class(CellIndex::new(13, 10)), CellClass::Free);
    }

    #[test]
    fn a_gap_too_narrow_for_clearance_does_not_sweep_the_window() {
        // A 20 m x 20 m grid split by a wall with a 0.1 m gap: the grown grid has no path, and
        // sweeping the start's half of it (80000 cells) before taking the plain path was what
        // used to happen.
        let mut nav = open(400, 400);
        for y in 0..400 {
            if !(200..202).contains(&y) {
                nav.set(CellIndex::new(200, y), CellClass::Blocked);
            }
        }
        let mut p = Planner::new(PlannerConfig::default()).unwrap();
        let start = nav.centre_of(CellIndex::new(185, 200));
        for goal in [
            PlanGoal::Cell(CellIndex::new(215, 201)),
            PlanGoal::Point {
                point_in_odom_m: nav.centre_of(CellIndex::new(215, 201)),
                radius_m: 0.2,
            },
        ] {
            let path = p.plan(&nav, start, goal).unwrap();
            assert_valid(&nav, &path, true);
            assert!(path.cells.iter().any(|c| c.x == 200));
            assert!(
                p.last_expanded_cells() < 10_000,
                "{} cells expanded",
                p.last_expanded_cells()
            );
        }
        let path = p
            .plan_to_any(&nav, start, |c| c.x == 215 && c.y == 201)
            .unwrap();
        assert_valid(&nav, &path, true);
        assert!(
            p.last_expanded_cells() < 40_000,
            "{}",
            p.last_expanded_cells()
        );
        // Where the clearance path exists at a small detour, it is still taken.
        let mut nav = open(400, 400);
        for y in 0..400 {
            if !(200..202).contains(&y) && !(206..226).contains(&y) {
                nav.set(CellIndex::new(200, y), CellClass::Blocked);
            }
        }
        let path = p
            .plan(&nav, start, PlanGoal::Cell(CellIndex::new(215, 201)))
            .unwrap();
        let wide = nav.dilated(0.1);
        assert!(path.cells.iter().all(|c| wide.passable(*c, true)));
    }

    fn assert_valid(nav: &PlannerGrid, path: &PlannedPath, unknown: bool) {
        let start_blocked = !nav.passable(path.cells[0], unknown);
        let skip = usize::from(start_blocked);
        for w in path.cells.windows(2).skip(skip) {
            let (dx, dy) = (w[0].x.abs_diff(w[1].x), w[0].y.abs_diff(w[1].y));
            assert!(dx <= 1 && dy <= 1 && dx + dy > 0, "{w:?}");
        }
        for c in path.cells.iter().skip(1) {
            assert!(nav.passable(*c, unknown), "{c:?}");
        }
        let mut prev = path.cells[skip];
        for w in path.waypoints_in_odom_m.iter().skip(skip) {
            let c = nav.cell_of(*w).unwrap();
            assert!(line_of_sight(nav, prev, c, unknown), "{prev:?} -> {c:?}");
            prev = c;
        }
        assert_eq!(Some(prev), path.cells.last().copied());
    }

    #[test]
    fn open_grid_is_near_euclidean_and_exact_after_string_pulling() {
        let nav = open(120, 120);
        let mut p = planner(false);
        let start = nav.centre_of(CellIndex::new(10, 10));
        for goal in [(110, 10), (110, 110), (40, 100), (17, 93), (100, 57)] {
            let gc = CellIndex::new(goal.0, goal.1);
            let path = p.plan(&nav, start, PlanGoal::Cell(gc)).unwrap();
            let euclid = start.distance(nav.centre_of(gc));
            let octile = octile_distance_cells(CellIndex::new(10, 10), gc) * 0.05;
            assert!((path.grid_length_m - octile).abs() < 1e-9, "A* is optimal");
            assert!(path.grid_length_m >= euclid - 1e-9);
            assert!(
                path.grid_length_m <= euclid * 1.08 + 1e-9,
                "{} vs {euclid}",
                path.grid_length_m
            );
            assert_eq!(path.waypoints_in_odom_m.len(), 1);
            assert!((path.length_m - euclid).abs() < 1e-9);
            assert_eq!(path.goal_cell, gc);
            assert_valid(&nav, &path, false);
        }
        // Start on the goal: an empty path.
        let same = p
            .plan(&nav, start, PlanGoal::Cell(CellIndex::new(10, 10)))
            .unwrap();
        assert!(same.waypoints_in_odom_m.is_empty() && same.length_m == 0.0);
    }

    #[test]
    fn goes_around_a_wall() {
        // A wall at x = 60 from y = 0 to y = 99 of a 120 x 120 grid; the gap is at the top.
        let mut nav = open(120, 120);
        for y in 0..100 {
            nav.set(CellIndex::new(60, y), CellClass::Blocked);
            nav.set(CellIndex::new(61, y), CellClass::Blocked);
        }
        let mut p = planner(false);
        let start = nav.centre_of(CellIndex::new(30, 20));
        let goal = CellIndex::new(90, 20);
        let path = p.plan(&nav, start, PlanGoal::Cell(goal)).unwrap();
        assert_valid(&nav, &path, false);
        assert!(
            path.cells.iter().any(|c| c.y >= 100),
            "the path passes the gap"
        );
        // Optimal: start -> corner (60, 100)/(61, 100) -> goal, string-pulled close to it.
        let corner_a = nav.centre_of(CellIndex::new(60, 100));
        let corner_b = nav.centre_of(CellIndex::new(61, 100));
        let ideal = start.distance(corner_a) + 0.05 + corner_b.distance(nav.centre_of(goal));
        assert!(path.length_m >= ideal - 1e-6, "{} < {ideal}", path.length_m);
        assert!(path.length_m <= ideal + 0.1, "{} vs {ideal}", path.length_m);
        assert!(
            path.waypoints_in_odom_m.len() <= 4,
            "{:?}",
            path.waypoints_in_odom_m
        );
        assert!(path.grid_length_m <= ideal * 1.1);
    }

    #[test]
    fn unreachable_goal_is_an_error_not_a_panic() {
        let mut nav = open(60, 60);
        for i in 20..=40 {
            for (x, y) in [(i, 20), (i, 40), (20, i), (40, i)] {
                nav.set(CellIndex::new(x, y), CellClass::Blocked);
            }
        }
        let mut p = planner(false);
        let start = nav.centre_of(CellIndex::new(5, 5));
        let err = p
            .plan(&nav, start, PlanGoal::Cell(CellIndex::new(30, 30)))
            .unwrap_err();
        assert!(matches!(err, ControlError::NoPath { .. }), "{err}");
        assert!(err.to_string().contains("no path"));
        let goal = PlanGoal::Point {
            point_in_odom_m: nav.centre_of(CellIndex::new(30, 30)),
            radius_m: 0.3,
        };
        assert!(matches!(
            p.plan(&nav, start, goal),
            Err(ControlError::NoPath { .. })
        ));
        assert!(matches!(
            p.plan(&nav, start, PlanGoal::Cell(CellIndex::new(20, 30))),
            Err(ControlError::GoalBlocked { .. })
        ));
        assert!(matches!(
            p.plan(
                &nav,
                DVec2::new(-1.0, 0.0),
                PlanGoal::Cell(CellIndex::new(2, 2))
            ),
            Err(ControlError::StartOffGrid { .. })
        ));
        assert!(matches!(
            p.plan(&nav, start, PlanGoal::Cell(CellIndex::new(99, 2))),
            Err(ControlError::GoalOffGrid { .. })
        ));
        assert!(p
            .plan(
                &nav,
                DVec2::new(f64::NAN, 0.0),
                PlanGoal::Cell(CellIndex::new(2, 2))
            )
            .is_err());
    }

    #[test]
    fn unknown_cells_follow_the_flag() {
        let mut nav = open(60, 20);
        for y in 0..20 {
            for x in 25..35 {
                nav.set(CellIndex::new(x, y), CellClass::Unknown);
            }
        }
        let start = nav.centre_of(CellIndex::new(5, 10));
        let goal = PlanGoal::Cell(CellIndex::new(55, 10));
        assert!(matches!(
            planner(false).plan(&nav, start, goal),
            Err(ControlError::NoPath { .. })
        ));
        let path = planner(true).plan(&nav, start, goal).unwrap();
        assert_eq!(path.waypoints_in_odom_m.len(), 1);
        assert_valid(&nav, &path, true);
    }

    #[test]
    fn point_goal_reaches_the_nearest_reachable_cell() {
        // An object (blocked block) in open space; the goal point is its centre.
        let mut nav = open(80, 80);
        for y in 35..45 {
            for x in 35..45 {
                nav.set(CellIndex::new(x, y), CellClass::Blocked);
            }
        }
        let mut p = planner(false);
        let start = nav.centre_of(CellIndex::new(5, 40));
        let target = nav.centre_of(CellIndex::new(40, 40));
        let path = p
            .plan(
                &nav,
                start,
                PlanGoal::Point {
                    point_in_odom_m: target,
                    radius_m: 1.0,
                },
            )
            .unwrap();
        assert_valid(&nav, &path, false);
        let end = path.end_in_odom_m().unwrap();
        // The nearest free cells to (40, 40) are the middles of the block's sides, 5 cells away.
        let best = nav
            .as_slice()
            .iter()
            .enumerate()
            .filter(|(_, c)| **c == CellClass::Free)
            .map(|(i, _)| {
                nav.centre_of(nav.geometry().cell_of_linear(i))
                    .distance(target)
            })
            .fold(f64::INFINITY, f64::min);
        assert!(
            (end.distance(target) - best).abs() < 1e-9,
            "{} vs {best}",
            end.distance(target)
        );
        assert!(end.distance(target) <= 1.0);
        // A radius that reaches no free cell: no path.
        assert!(p
            .plan(
                &nav,
                start,
                PlanGoal::Point {
                    point_in_odom_m: target,
                    radius_m: 0.2
                }
            )
            .is_err());
    }

    #[test]
    fn blocked_start_escapes_to_the_nearest_free_cell() {
        let mut nav = open(60, 60);
        for y in 0..60 {
            for x in 0..12 {
                nav.set(CellIndex::new(x, y), CellClass::Blocked);
            }
        }
        let mut p = planner(false);
        let start = nav.centre_of(CellIndex::new(9, 30));
        let path = p
            .plan(&nav, start, PlanGoal::Cell(CellIndex::new(50, 30)))
            .unwrap();
        assert_eq!(path.cells[0], CellIndex::new(9, 30));
        assert_eq!(path.cells[1], CellIndex::new(12, 30));
        assert_valid(&nav, &path, false);
        let far = nav.centre_of(CellIndex::new(0, 30));
        assert!(matches!(
            p.plan(&nav, far, PlanGoal::Cell(CellIndex::new(50, 30))),
            Err(ControlError::StartEnclosed { .. })
        ));
    }

    #[test]
    fn search_limit_is_an_error() {
        let nav = open(100, 100);
        let mut p = Planner::new(PlannerConfig {
            max_expansions: 10,
            ..Default::default()
        })
        .unwrap();
        let r = p.plan(
            &nav,
            nav.centre_of(CellIndex::new(0, 0)),
            PlanGoal::Cell(CellIndex::new(99, 99)),
        );
        assert!(matches!(r, Err(ControlError::SearchLimit { limit: 10 })));
    }

    /// Reference Dijkstra with the same move rules, floating-point costs.
    fn reference_cost(nav: &PlannerGrid, s: CellIndex, t: CellIndex) -> Option<f64> {
        let g = nav.geometry();
        let n = g.cell_count();
        let mut d = vec![f64::INFINITY; n];
        let mut done = vec![false; n];
        d[g.linear_index(s).unwrap()] = 0.0;
        loop {
            let (i, di) = d
                .iter()
                .enumerate()
                .filter(|(i, _)| !done[*i])
                .min_by(|a, b| a.1.total_cmp(b.1))?;
            if !di.is_finite() {
                return None;
            }
            let di = *di;
            done[i] = true;
            let c = g.cell_of_linear(i);
            if c == t {
                return Some(di);
            }
            for &(dx, dy, _) in &MOVES {
                let (x, y) = (c.x as i64 + dx, c.y as i64 + dy);
                if !nav.passable_signed(x, y, false) {
                    continue;
                }
                if dx != 0
                    && dy != 0
                    && !(nav.passable_signed(c.x as i64 + dx, c.y as i64, false)
                        && nav.passable_signed(c.x as i64, c.y as i64 + dy, false))
                {
                    continue;
                }
                let j = (y * g.width_cells as i64 + x) as usize;
                let step = if dx != 0 && dy != 0 {
                    std::f64::consts::SQRT_2
                } else {
                    1.0
                };
                d[j] = d[j].min(di + step);
            }
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]
        #[test]
        fn astar_matches_dijkstra_on_random_grids(bits in proptest::collection::vec(0u8..10, 24 * 24)) {
            let g = GridGeometry::new(0.05, DVec2::ZERO, 24, 24).unwrap();
            let data = bits.iter().map(|b| if *b < 3 { CellClass::Blocked } else { CellClass::Free }).collect();
            let mut nav = PlannerGrid::new(Grid::from_raw(g, data).unwrap());
            let (s, t) = (CellIndex::new(0, 0), CellIndex::new(23, 23));
            nav.set(s, CellClass::Free);
            nav.set(t, CellClass::Free);
            let reference = reference_cost(&nav, s, t);
            let got = planner(false).plan(&nav, nav.centre_of(s), PlanGoal::Cell(t));
            match (reference, got) {
                (Some(r), Ok(path)) => {
                    proptest::prop_assert!((path.grid_length_m / 0.05 - r).abs() < 1e-3 * (1.0 + r), "{} vs {}", path.grid_length_m / 0.05, r);
                    proptest::prop_assert!(path.length_m <= path.grid_length_m + 1e-9);
                    assert_valid(&nav, &path, false);
                }
                (None, Err(ControlError::NoPath { .. })) => {}
                (r, got) => proptest::prop_assert!(false, "reference {:?}, planner {:?}", r, got.map(|p| p.grid_length_m)),
            }
        }
    }
}
