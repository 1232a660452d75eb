//! Geodesic (shortest-path) distances and paths on the navigation grid.
//!
//! # Method
//! A multi-source, any-angle Dijkstra over the free cells of the [`NavGrid`] (Lazy Theta*
//! without a heuristic). Every reached cell stores its distance and a parent: a cell or a
//! source point it sees in a straight line. When a cell is settled it proposes, to each of
//! its 8 adjacent cells, the straight link from its own parent to that cell; the link is
//! checked (every cell the segment crosses must be free) only when that cell is popped.
//! If the check fails the cell falls back to the best settled cell of its 32-neighbourhood
//! along a clear edge, as a plain 32-neighbour Dijkstra would, and is queued again. Links
//! longer than [`MAX_LINK_CELLS`] are not proposed (the cell links to the proposing
//! neighbour instead), which bounds the cost of a check.
//!
//! The 32-neighbourhood is the offsets `(1,0)`, `(1,1)`, `(2,1)`, `(3,1)`, `(3,2)` and their
//! reflections and swaps; an edge is used only when every cell its segment crosses is free
//! (a corner crossing needs both side cells).
//!
//! Sources are continuous points: every free cell within [`SEED_RADIUS_CELLS`] cells of a
//! source that sees it in a straight line starts at its exact Euclidean distance, with the
//! source as its parent; a source with no such cell snaps to the nearest free cell within
//! [`SNAP_RADIUS_M`]. A continuous query point looks at the reached cells of the 5 x 5
//! window around it and takes the least of `d(c) + |p - c|` and `d(parent) + |p - parent|`
//! over those it sees in a straight line.
//!
//! # Accuracy
//! Every value is the length of a polyline whose segments cross only free cells, so it is
//! never shorter than the straight line in open space. In a convex free region the links
//! run straight to the source and restart every [`MAX_LINK_CELLS`] cells (2.4 m) at a
//! neighbour next to the line, which costs a tiny excess (measured below: at most 0.073 %).
//! Where a link is blocked the cell takes a plain 32-neighbour Dijkstra step. That step's
//! bound: a straight line whose direction falls between two edge directions `theta` apart
//! is followed by a zig-zag of the two, longer by the factor
//! `(sin(theta - phi) + sin(phi)) / sin(theta)` at the angle `phi` from the first edge, at
//! most `1 / cos(theta / 2)`; the edge directions are 0, 18.43, 26.57, 33.69 and 45 degrees
//! (and symmetric), the widest gap is 18.43 degrees, so at most
//! `1 / cos(9.22 deg) - 1 = 1.31 %` (an 8-neighbourhood: `1 / cos(22.5 deg) - 1 = 8.2 %`).
//! The search therefore does no worse than the 32-neighbour Dijkstra's 1.31 % where it
//! falls back, and much better where the straight links hold.
//!
//! # How it was measured
//! `tests::open_room_error_is_within_the_bound` draws 500 seeded random pairs in an empty
//! 10 m x 8 m room and compares [`GeodesicField::distance_m`] with the Euclidean distance:
//! the largest relative excess is printed (0.073 %; 1.305 % with the plain 32-neighbour
//! Dijkstra this replaced) and asserted below 0.1 %, and no value may be shorter than the
//! straight line. Around obstacles the tests compare with analytic tangent-and-arc paths:
//! around a box corner and through a doorway within 2 %, around a disc 0.3 % to 0.7 % for
//! paths that pass it and 1.8 % for a path that hugs 74 degrees of its rim, where the
//! grid's configuration space (which rounds obstacles outwards by up to a cell) dominates.
//!
//! # Paths
//! The parent chain from the query point to its source, string-pulled (a vertex is dropped
//! while the straight segment that skips it stays in free cells), so the path has few
//! vertices and is never longer than [`GeodesicField::distance_m`].

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use glam::DVec2;

use crate::navgrid::{traverse_cells, NavGrid};
use crate::navigation::NavError;

/// Free cells within this many cells of a source are seeded with their exact distance.
pub const SEED_RADIUS_CELLS: i64 = 2;

/// A source with no free cell in its seed window snaps to the nearest free cell this close,
/// metres.
pub const SNAP_RADIUS_M: f64 = 0.1;

/// Longest straight link to a parent, in cells (bounds the line-of-sight checks).
pub const MAX_LINK_CELLS: f64 = 48.0;

/// Half-width, in cells, of the window a continuous query looks at.
const QUERY_RADIUS_CELLS: i64 = 2;

/// Marker for "no cell" / "no source" in the index arrays.
const NONE: u32 = u32::MAX;

/// The base edge offsets; the full neighbourhood is their reflections and swaps.
const BASE_OFFSETS: [(i64, i64); 5] = [(1, 0), (1, 1), (2, 1), (3, 1), (3, 2)];

/// One edge of the neighbourhood.
#[derive(Debug, Clone)]
struct Edge {
    di: i64,
    dj: i64,
    length_m: f64,
    /// Cells strictly between the two ends that the segment crosses, as offsets.
    crossed: Vec<(i64, i64)>,
}

/// The 32 edges for cells of side `cell_m`.
fn neighbourhood(cell_m: f64) -> Vec<Edge> {
    let mut offsets: Vec<(i64, i64)> = Vec::new();
    for (a, b) in BASE_OFFSETS {
        for (sx, sy) in [(1, 1), (1, -1), (-1, 1), (-1, -1)] {
            for (x, y) in [(a * sx, b * sy), (b * sx, a * sy)] {
                if !offsets.contains(&(x, y)) {
                    offsets.push((x, y));
                }
            }
        }
    }
    offsets
        .into_iter()
        .map(|(di, dj)| {
            let mut crossed = Vec::new();
            traverse_cells(
                DVec2::splat(0.5),
                DVec2::new(di as f64 + 0.5, dj as f64 + 0.5),
                |i, j| {
                    if (i, j) != (0, 0) && (i, j) != (di, dj) && !crossed.contains(&(i, j)) {
                        crossed.push((i, j));
                    }
                    true
                },
            );
            Edge {
                di,
                dj,
                length_m: ((di * di + dj * dj) as f64).sqrt() * cell_m,
                crossed,
            }
        })
        .collect()
}

/// A heap entry ordered by increasing distance, then by cell index.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Entry {
    distance_m: f64,
    index: u32,
}

impl Eq for Entry {}

impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .distance_m
            .total_cmp(&self.distance_m)
            .then_with(|| other.index.cmp(&self.index))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// Geodesic distance from every free cell to the nearest of a set of sources.
#[derive(Clone)]
pub struct GeodesicField {
    grid: NavGrid,
    sources_m: Vec<DVec2>,
    distance_m: Vec<f64>,
    parent: Vec<u32>,
    source_of: Vec<u32>,
}

/// Where a continuous query point joins the field.
#[derive(Debug, Clone, Copy, PartialEq)]
enum LinkTarget {
    /// A reached cell (row-major index).
    Cell(usize),
    /// A source point itself (index into the sources), seen in a straight line.
    Source(usize),
}

/// A continuous query point's best link to the field.
#[derive(Debug, Clone, Copy)]
struct Link {
    target: LinkTarget,
    distance_m: f64,
}

impl std::fmt::Debug for GeodesicField {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GeodesicField")
            .field("grid", &self.grid)
            .field("sources_m", &self.sources_m)
            .field("reached_cells", &self.reached_cell_count())
            .finish()
    }
}

impl GeodesicField {
    /// Computes the field of `sources_m` on `grid` (the grid is copied into the field).
    ///
    /// Errors with [`NavError::NoSourceOnGrid`] if no source lies on or near a free cell.
    pub fn from_sources(grid: &NavGrid, sources_m: &[DVec2]) -> Result<Self, NavError> {
        Self::compute(grid, sources_m, None)
    }

    /// The search (see the module docs); with `target`, stops once the target's distance is
    /// settled.
    fn compute(
        grid: &NavGrid,
        sources_m: &[DVec2],
        target: Option<DVec2>,
    ) -> Result<Self, NavError> {
        let n = grid.width_cells() * grid.height_cells();
        let mut field = Self {
            grid: grid.clone(),
            sources_m: sources_m.to_vec(),
            distance_m: vec![f64::INFINITY; n],
            parent: vec![NONE; n],
            source_of: vec![NONE; n],
        };
        // Parents are stored as u32: a cell index, or `n + s` for source `s`.
        if n as u64 + sources_m.len() as u64 >= u64::from(NONE) {
            return Err(NavError::NoSourceOnGrid);
        }
        // `verified`: the straight link to the parent is known to be clear.
        let mut verified = vec![false; n];
        let mut closed = vec![false; n];
        let mut heap = BinaryHeap::new();
        for (s, &source) in sources_m.iter().enumerate() {
            for (k, d) in field.seed_cells(source) {
                if field.distance_m.get(k).is_some_and(|&old| d < old) {
                    field.set(k, d, (n + s) as u32, s as u32);
                    if let Some(v) = verified.get_mut(k) {
                        *v = true;
                    }
                    heap.push(Entry {
                        distance_m: d,
                        index: k as u32,
                    });
                }
            }
        }
        if heap.is_empty() {
            return Err(NavError::NoSourceOnGrid);
        }
        // Cells of the target's query window with the straight offset to each.
        let window: Vec<(usize, f64)> = target
            .map(|p| field.query_window(p).collect())
            .unwrap_or_default();
        let mut best_target = f64::INFINITY;
        let min_offset = window
            .iter()
            .map(|&(_, off)| off)
            .fold(f64::INFINITY, f64::min);
        // Pops are not quite monotone (see the module docs): keep going this far past the
        // first bound on the target before stopping.
        let slack_m = 4.0 * grid.cell_m();
        let max_link_m = MAX_LINK_CELLS * grid.cell_m();

        let edges = neighbourhood(grid.cell_m());
        // Proposals go to the 8 adjacent cells (the any-angle links cover every direction);
        // fallbacks use the whole 32-neighbourhood.
        let adjacent: Vec<Edge> = edges
            .iter()
            .filter(|e| e.di.abs() <= 1 && e.dj.abs() <= 1)
            .cloned()
            .collect();
        let (w, h) = (grid.width_cells() as i64, grid.height_cells() as i64);
        let free = grid.free_mask();
        let is_free = |i: i64, j: i64| -> bool {
            i >= 0
                && j >= 0
                && i < w
                && j < h
                && free.get((j * w + i) as usize).copied().unwrap_or(false)
        };
        let flag = |v: &[bool], k: usize| v.get(k).copied().unwrap_or(false);
        while let Some(Entry {
            distance_m: d,
            index,
        }) = heap.pop()
        {
            let k = index as usize;
            if flag(&closed, k) || field.distance_m.get(k).is_none_or(|&dk| d > dk) {
                continue;
            }
            let (i, j) = ((k as i64) % w, (k as i64) / w);
            let centre = grid.cell_centre_m(grid.cell_at(k));
            if !flag(&verified, k) {
                let parent = field.parent.get(k).copied().unwrap_or(NONE);
                let clear = if (parent as usize) < n {
                    grid.centres_see_each_other(grid.cell_at(parent as usize), grid.cell_at(k))
                } else {
                    field
                        .parent_point(parent)
                        .is_some_and(|(g, _)| grid.segment_is_free(g, centre))
                };
                if let Some(v) = verified.get_mut(k) {
                    *v = true;
                }
                if !clear {
                    // Fall back to the best settled neighbour along a clear edge.
                    let mut best: Option<(f64, usize)> = None;
                    for e in &edges {
                        let (mi, mj) = (i + e.di, j + e.dj);
                        if !is_free(mi, mj) {
                            continue;
                        }
                        let m = (mj * w + mi) as usize;
                        let Some(&dm) = field.distance_m.get(m) else {
                            continue;
                        };
                        let cand = dm + e.length_m;
                        if flag(&closed, m)
                            && best.is_none_or(|(bd, _)| cand < bd)
                            && e.crossed.iter().all(|&(ci, cj)| is_free(i + ci, j + cj))
                        {
                            best = Some((cand, m));
                        }
                    }
                    match best {
                        Some((bd, m)) => {
                            let src = field.source_of.get(m).copied().unwrap_or(NONE);
                            field.set(k, bd, m as u32, src);
                            heap.push(Entry {
                                distance_m: bd,
                                index,
                            });
                        }
                        None => field.set(k, f64::INFINITY, NONE, NONE),
                    }
                    continue;
                }
            }
            if let Some(c) = closed.get_mut(k) {
                *c = true;
            }
            if target.is_some() {
                if let Some(&(_, off)) = window.iter().find(|&&(c, _)| c == k) {
                    best_target = best_target.min(d + off);
                }
                if d + min_offset >= best_target + slack_m || window.is_empty() {
                    break;
                }
            }
            // Any-angle proposal: from this cell's parent straight to the neighbour; checked
            // when the neighbour is popped.
            let parent = field.parent.get(k).copied().unwrap_or(NONE);
            let Some((g, dg)) = field.parent_point(parent) else {
                continue;
            };
            let src = field.source_of.get(k).copied().unwrap_or(NONE);
            for e in &adjacent {
                let (ni, nj) = (i + e.di, j + e.dj);
                if !is_free(ni, nj) {
                    continue;
                }
                let nk = (nj * w + ni) as usize;
                if flag(&closed, nk) {
                    continue;
                }
                // Both options below cost at least dg + |g - c| (triangle inequality), so a
                // neighbour that cannot improve is skipped without a square root.
                let old = field
                    .distance_m
                    .get(nk)
                    .copied()
                    .unwrap_or(f64::NEG_INFINITY);
                let budget = old - 1e-6 - dg;
                let c = centre + DVec2::new(e.di as f64, e.dj as f64) * grid.cell_m();
                let l2 = (c - g).length_squared();
                if budget <= 0.0 || l2 >= budget * budget {
                    continue;
                }
                let via_parent = l2.sqrt();
                // Long links restart from this cell along a checked edge, which bounds the
                // cost of a line-of-sight check.
                let (nd, link_parent, checked) = if via_parent <= max_link_m {
                    (dg + via_parent, parent, false)
                } else {
                    (d + e.length_m, index, true)
                };
                if nd >= old - 1e-6 {
                    continue;
                }
                if checked && !e.crossed.iter().all(|&(ci, cj)| is_free(i + ci, j + cj)) {
                    continue;
                }
                field.set(nk, nd, link_parent, src);
                if let Some(v) = verified.get_mut(nk) {
                    *v = checked;
                }
                heap.push(Entry {
                    distance_m: nd,
                    index: nk as u32,
                });
            }
        }
        // Only settled cells carry final distances.
        for (k, d) in field.distance_m.iter_mut().enumerate() {
            if !flag(&closed, k) {
                *d = f64::INFINITY;
            }
        }
        Ok(field)
    }

    /// Sets the distance, parent and source of cell `k`.
    fn set(&mut self, k: usize, distance_m: f64, parent: u32, source: u32) {
        if let Some(slot) = self.distance_m.get_mut(k) {
            *slot = distance_m;
        }
        if let Some(slot) = self.parent.get_mut(k) {
            *slot = parent;
        }
        if let Some(slot) = self.source_of.get_mut(k) {
            *slot = source;
        }
    }

    /// Position and distance of a parent: a cell index, or `cells + s` for source `s`.
    fn parent_point(&self, parent: u32) -> Option<(DVec2, f64)> {
        let n = self.distance_m.len();
        let p = parent as usize;
        if parent == NONE {
            None
        } else if p >= n {
            self.sources_m.get(p - n).map(|&s| (s, 0.0))
        } else {
            let d = *self.distance_m.get(p)?;
            Some((self.grid.cell_centre_m(self.grid.cell_at(p)), d))
        }
    }

    /// The cells a source starts from, with their distances.
    fn seed_cells(&self, source: DVec2) -> Vec<(usize, f64)> {
        let grid = &self.grid;
        let mut seeds: Vec<(usize, f64)> = self
            .window_cells(source, SEED_RADIUS_CELLS)
            .filter(|&(cell, _)| grid.segment_is_free(source, grid.cell_centre_m(cell)))
            .filter_map(|(cell, _)| {
                let d = (grid.cell_centre_m(cell) - source).length();
                grid.index_of(cell).map(|k| (k, d))
            })
            .collect();
        if seeds.is_empty() {
            if let Some(cell) = grid.nearest_free_cell(source, SNAP_RADIUS_M) {
                if let Some(k) = grid.index_of(cell) {
                    seeds.push((k, (grid.cell_centre_m(cell) - source).length()));
                }
            }
        }
        seeds
    }

    /// Free cells within `radius` cells (Chebyshev) of the cell containing `p`, with their
    /// index; empty when `p` is off the grid.
    fn window_cells(
        &self,
        p: DVec2,
        radius: i64,
    ) -> impl Iterator<Item = ((usize, usize), usize)> + '_ {
        let centre = self.grid.cell_of(p);
        let grid = &self.grid;
        (-radius..=radius)
            .flat_map(move |dj| (-radius..=radius).map(move |di| (di, dj)))
            .filter_map(move |(di, dj)| {
                let (ci, cj) = centre?;
                let (i, j) = (ci as i64 + di, cj as i64 + dj);
                if !grid.is_free_signed(i, j) {
                    return None;
                }
                let cell = (i as usize, j as usize);
                grid.index_of(cell).map(|k| (cell, k))
            })
    }

    /// Free cells of a query window that `p` sees in a straight line, with the offset.
    fn query_window(&self, p: DVec2) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.window_cells(p, QUERY_RADIUS_CELLS)
            .filter_map(move |(cell, k)| {
                let c = self.grid.cell_centre_m(cell);
                self.grid
                    .segment_is_free(p, c)
                    .then(|| (k, (c - p).length()))
            })
    }

    /// The best link of `p` to the field: over the reached cells `c` of the query window,
    /// the least of `d(c) + |p - c|` and, one step further, of `d(g) + |p - g|` for the
    /// parent `g` of `c` (a cell or a source point) when `p` sees `g` in a straight line.
    fn link(&self, p_m: DVec2) -> Option<Link> {
        if !p_m.is_finite() {
            return None;
        }
        let n = self.distance_m.len();
        let mut best: Option<Link> = None;
        let mut offer = |target: LinkTarget, total: f64| {
            if total.is_finite() && best.is_none_or(|b| total < b.distance_m) {
                best = Some(Link {
                    target,
                    distance_m: total,
                });
            }
        };
        let mut tried: Vec<u32> = Vec::new();
        for (k, off) in self.query_window(p_m) {
            let Some(&d) = self.distance_m.get(k) else {
                continue;
            };
            if !d.is_finite() {
                continue;
            }
            offer(LinkTarget::Cell(k), d + off);
            let parent = self.parent.get(k).copied().unwrap_or(NONE);
            if tried.contains(&parent) {
                continue;
            }
            tried.push(parent);
            if let Some((g, dg)) = self.parent_point(parent) {
                if self.grid.segment_is_free(p_m, g) {
                    let target = if (parent as usize) >= n {
                        LinkTarget::Source(parent as usize - n)
                    } else {
                        LinkTarget::Cell(parent as usize)
                    };
                    offer(target, dg + (g - p_m).length());
                }
            }
        }
        best
    }

    /// Geodesic distance from `p_m` to the nearest source, metres; `None` when `p_m` is off
    /// the grid, far from free cells, or cannot reach any source.
    pub fn distance_m(&self, p_m: DVec2) -> Option<f64> {
        self.link(p_m).map(|l| l.distance_m)
    }

    /// Index (into the sources given) of the source nearest to `p_m` along the geodesic.
    pub fn nearest_source(&self, p_m: DVec2) -> Option<usize> {
        match self.link(p_m)?.target {
            LinkTarget::Source(s) => Some(s),
            LinkTarget::Cell(k) => {
                let s = *self.source_of.get(k)?;
                (s != NONE).then_some(s as usize)
            }
        }
    }

    /// Field value of a cell, metres; `None` for blocked, off-grid or unreached cells.
    pub fn cell_distance_m(&self, cell: (usize, usize)) -> Option<f64> {
        let k = self.grid.index_of(cell)?;
        self.distance_m.get(k).copied().filter(|d| d.is_finite())
    }

    /// Field values of all cells, row by row, metres (infinite for blocked or unreached
    /// cells).
    pub fn cell_distances_m(&self) -> &[f64] {
        &self.distance_m
    }

    /// Number of cells with a finite distance.
    pub fn reached_cell_count(&self) -> usize {
        self.distance_m.iter().filter(|d| d.is_finite()).count()
    }

    /// The grid the field was computed on.
    pub fn grid(&self) -> &NavGrid {
        &self.grid
    }

    /// The sources, as given.
    pub fn sources_m(&self) -> &[DVec2] {
        &self.sources_m
    }

    /// The shortest path from `from_m` (first point) to the nearest source (last point),
    /// string-pulled; `None` when [`Self::distance_m`] is `None`.
    pub fn path_m(&self, from_m: DVec2) -> Option<Vec<DVec2>> {
        let link = self.link(from_m)?;
        let mut chain = vec![from_m];
        let mut k = match link.target {
            LinkTarget::Source(s) => {
                let source = *self.sources_m.get(s)?;
                let mut path = vec![from_m, source];
                path.dedup_by(|a, b| (*a - *b).length_squared() < 1e-18);
                return Some(path);
            }
            LinkTarget::Cell(k) => k,
        };
        let n = self.distance_m.len();
        let mut guard = n + 1;
        loop {
            chain.push(self.grid.cell_centre_m(self.grid.cell_at(k)));
            let parent = *self.parent.get(k)? as usize;
            if parent >= n {
                chain.push(*self.sources_m.get(parent - n)?);
                break;
            }
            k = parent;
            guard = guard.checked_sub(1)?;
        }
        chain.dedup_by(|a, b| (*a - *b).length_squared() < 1e-18);
        Some(string_pull(&chain, |a, b| self.grid.segment_is_free(a, b)))
    }
}

/// Drops the vertices of `chain` that a clear straight segment can skip: from each kept
/// vertex, the next kept one is the last of the following run that `is_clear` reaches.
/// Keeps the first and last points.
pub fn string_pull(chain: &[DVec2], is_clear: impl Fn(DVec2, DVec2) -> bool) -> Vec<DVec2> {
    let (Some(&first), Some(&last)) = (chain.first(), chain.last()) else {
        return Vec::new();
    };
    let mut out = vec![first];
    let mut anchor = first;
    let mut j = 1;
    while j + 1 < chain.len() {
        let (Some(&here), Some(&next)) = (chain.get(j), chain.get(j + 1)) else {
            break;
        };
        if !is_clear(anchor, next) {
            out.push(here);
            anchor = here;
        }
        j += 1;
    }
    if chain.len() > 1 {
        out.push(last);
    }
    out
}

/// Geodesic distance between two points on `grid`, metres (`None` if either is off the grid
/// or they are not connected). Stops the search as soon as the answer is final.
pub fn geodesic_distance_m(grid: &NavGrid, a_m: DVec2, b_m: DVec2) -> Option<f64> {
    GeodesicField::compute(grid, &[b_m], Some(a_m))
        .ok()?
        .distance_m(a_m)
}

/// Length of a polyline, metres.
pub fn path_length_m(path: &[DVec2]) -> f64 {
    path.windows(2)
        .map(|w| match w {
            [a, b] => (*b - *a).length(),
            _ => 0.0,
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builder::{fixtures, HouseBuilder};
    use crate::catalogue::{Category, Colour, RoomType, Texture};
    use crate::geometry::{Footprint, Prism, Rect};
    use crate::house::{RoomId, Solid, SolidOwner};
    use crate::navigation::NavigationConfig;
    use proptest::prelude::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::f64::consts::{PI, TAU};

    fn grid_of(house: &crate::house::House) -> NavGrid {
        NavGrid::new(house, &NavigationConfig::default()).unwrap()
    }

    /// Length of the path from `a` to `b` that wraps the circle (`c`, `r`) turning
    /// counter-clockwise around it (`ccw`) or clockwise: tangent, arc, tangent.
    fn wrap_length(a: DVec2, b: DVec2, c: DVec2, r: f64, ccw: bool) -> f64 {
        let (va, vb) = (a - c, b - c);
        let (da, db) = (va.length(), vb.length());
        let ang_a = va.y.atan2(va.x);
        let ang_b = vb.y.atan2(vb.x);
        let sweep = if ccw {
            (ang_b - ang_a).rem_euclid(TAU)
        } else {
            (ang_a - ang_b).rem_euclid(TAU)
        };
        let arc = sweep - (r / da).acos() - (r / db).acos();
        assert!(arc > 0.0, "the straight line clears the circle");
        (da * da - r * r).sqrt() + (db * db - r * r).sqrt() + r * arc
    }

    #[test]
    fn neighbourhood_has_32_edges_with_line_of_sight_cells() {
        let edges = neighbourhood(1.0);
        assert_eq!(edges.len(), 32);
        let e = edges.iter().find(|e| (e.di, e.dj) == (2, 1)).unwrap();
        assert!(e.crossed.contains(&(1, 0)) && e.crossed.contains(&(1, 1)));
        let diag = edges.iter().find(|e| (e.di, e.dj) == (1, 1)).unwrap();
        assert_eq!(diag.crossed.len(), 2);
        assert!(edges.iter().all(|e| e.crossed.len() <= 4));
        // The widest angular gap between edge directions is the (1,0)-(3,1) one.
        let mut angles: Vec<f64> = edges
            .iter()
            .map(|e| (e.dj as f64).atan2(e.di as f64).rem_euclid(TAU))
            .collect();
        angles.sort_by(f64::total_cmp);
        let mut gap: f64 = TAU - angles[angles.len() - 1] + angles[0];
        for w in angles.windows(2) {
            gap = gap.max(w[1] - w[0]);
        }
        assert!((gap - (1.0f64 / 3.0).atan()).abs() < 1e-12);
        assert!(1.0 / (gap / 2.0).cos() - 1.0 < 0.0132);
    }

    #[test]
    fn open_room_error_is_within_the_bound() {
        let house = fixtures::empty_room(10.0, 8.0).build();
        let grid = grid_of(&house);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut worst: f64 = 0.0;
        let mut pairs = 0;
        for _ in 0..10 {
            let source = DVec2::new(rng.random_range(0.2..9.8), rng.random_range(0.2..7.8));
            let field = GeodesicField::from_sources(&grid, &[source]).unwrap();
            for _ in 0..50 {
                let p = DVec2::new(rng.random_range(0.2..9.8), rng.random_range(0.2..7.8));
                let euclid = (p - source).length();
                let geo = field.distance_m(p).unwrap();
                assert!(
                    geo >= euclid - 1e-9,
                    "shorter than straight: {geo} < {euclid}"
                );
                if geo / euclid - 1.0 > worst {
                    worst = geo / euclid - 1.0;
                    println!(
                        "{source} -> {p}: {euclid:.3} m, excess {:.3} %",
                        100.0 * worst
                    );
                }
                pairs += 1;
            }
        }
        println!(
            "open room: {pairs} pairs, worst relative excess {:.3} %",
            100.0 * worst
        );
        assert!(worst < 0.001, "worst relative excess {worst}");
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]
        #[test]
        fn open_room_pairs_are_within_two_percent(
            ax in 0.2f64..5.8, ay in 0.2f64..4.8, bx in 0.2f64..5.8, by in 0.2f64..4.8,
        ) {
            let house = fixtures::empty_room(6.0, 5.0).build();
            let grid = grid_of(&house);
            let (a, b) = (DVec2::new(ax, ay), DVec2::new(bx, by));
            let euclid = (a - b).length();
            let geo = geodesic_distance_m(&grid, a, b).unwrap();
            prop_assert!(geo >= euclid - 1e-9);
            prop_assert!(geo <= euclid * 1.02 + 1e-9, "{} vs {}", geo, euclid);
        }
    }

    fn furnished_two_rooms() -> crate::house::House {
        let mut b = fixtures::two_rooms(4.0);
        let ann = fixtures::annotation(Category::Cabinet, RoomType::LivingRoom, Colour::Red);
        for (room, centre, size) in [
            (0, DVec2::new(2.0, 2.0), DVec2::new(0.6, 1.6)),
            (0, DVec2::new(3.0, 3.3), DVec2::new(0.8, 0.4)),
            (1, DVec2::new(6.0, 1.0), DVec2::new(0.4, 0.4)),
            (1, DVec2::new(5.5, 2.8), DVec2::new(1.2, 0.3)),
        ] {
            let part =
                fixtures::box_solid(Rect::from_centre_size(centre, size), 0.0, 1.0, Colour::Red);
            b.add_object(RoomId(room), vec![part], ann.clone());
        }
        b.build()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]
        #[test]
        fn paths_in_a_furnished_house_are_clear_and_as_long_as_the_field(
            ax in 0.2f64..7.8, ay in 0.2f64..3.8, bx in 0.2f64..7.8, by in 0.2f64..3.8,
        ) {
            let house = furnished_two_rooms();
            let nav = crate::navigation::Navigator::new(&house, NavigationConfig::default()).unwrap();
            let (a, b) = (DVec2::new(ax, ay), DVec2::new(bx, by));
            prop_assume!(nav.is_navigable(a) && nav.is_navigable(b));
            let grid = nav.grid();
            let field = GeodesicField::from_sources(grid, &[b]).unwrap();
            let d = field.distance_m(a).unwrap();
            let path = field.path_m(a).unwrap();
            prop_assert_eq!(path.first(), Some(&a));
            prop_assert_eq!(path.last(), Some(&b));
            let len = path_length_m(&path);
            prop_assert!(len <= d + 1e-9 && len >= 0.97 * d, "{} vs {}", len, d);
            prop_assert!(len >= (b - a).length() - 1e-9);
            for w in path.windows(2) {
                prop_assert!(grid.segment_is_free(w[0], w[1]), "{:?}", path);
            }
            // Symmetric within the accuracy of the field; the early exit agrees.
            let back = geodesic_distance_m(grid, b, a).unwrap();
            prop_assert!((back - d).abs() <= 0.02 * d + 0.01, "{} vs {}", back, d);
            let early = geodesic_distance_m(grid, a, b).unwrap();
            prop_assert!((early - d).abs() < 1e-9);
        }
    }

    #[test]
    fn around_a_disc_matches_the_tangent_path() {
        let mut b = fixtures::empty_room(8.0, 6.0);
        let disc = Solid {
            prism: Prism {
                footprint: Footprint::Circle {
                    centre: DVec2::new(4.0, 3.0),
                    radius_m: 0.5,
                },
                z_min_m: 0.0,
                z_max_m: 0.8,
            },
            rgb: [0, 0, 0],
            texture: Texture::Smooth,
            owner: SolidOwner::Wall,
        };
        let ann = fixtures::annotation(Category::Table, RoomType::LivingRoom, Colour::Red);
        b.add_object(RoomId(0), vec![disc], ann);
        let house = b.build();
        let grid = grid_of(&house);
        let c = DVec2::new(4.0, 3.0);
        // The first two pass the disc, touching it along a short arc (within 1 %); the last
        // hugs 74 degrees of its rim, where the grid keeps the path about a cell outside the
        // curved boundary (within 2 %).
        for (a, b, field_tolerance) in [
            (DVec2::new(1.5, 3.1), DVec2::new(6.5, 2.9), 0.01),
            (DVec2::new(2.5, 2.0), DVec2::new(5.2, 3.9), 0.01),
            (DVec2::new(3.0, 3.0), DVec2::new(5.0, 3.0), 0.02),
        ] {
            // Configuration-space disc: 0.5 + 0.1.
            let exact = wrap_length(a, b, c, 0.6, true).min(wrap_length(a, b, c, 0.6, false));
            let geo = geodesic_distance_m(&grid, a, b).unwrap();
            let rel = (geo - exact).abs() / exact;
            let field = GeodesicField::from_sources(&grid, &[b]).unwrap();
            let len = path_length_m(&field.path_m(a).unwrap());
            println!("{a} -> {b}: field {geo:.4}, path {len:.4}, exact {exact:.4}");
            assert!(rel < field_tolerance, "{a} -> {b}: {geo} vs {exact}");
            assert!(
                (len - exact).abs() / exact < 0.02,
                "{a} -> {b}: path {len} vs {exact}"
            );
        }
    }

    #[test]
    fn around_a_box_corner_matches_the_tangent_path() {
        // Cube [2.5, 3.5]^2; its top-left corner, rounded by the agent radius 0.1.
        let house = fixtures::room_with_cube(6.0, 6.0);
        let grid = grid_of(&house);
        let (a, b) = (DVec2::new(1.5, 2.5), DVec2::new(3.4, 3.9));
        let corner = DVec2::new(2.5, 3.5);
        // From a (below-left of the corner) clockwise over the corner to b.
        let exact = wrap_length(a, b, corner, 0.1, false);
        let field = GeodesicField::from_sources(&grid, &[b]).unwrap();
        let geo = field.distance_m(a).unwrap();
        assert!((geo - exact).abs() / exact < 0.02, "{geo} vs {exact}");
        assert!(
            geo > (b - a).length() * 1.005,
            "the cube must cost a detour"
        );
        let path = field.path_m(a).unwrap();
        let len = path_length_m(&path);
        assert!((len - exact).abs() / exact < 0.02, "{len} vs {exact}");
    }

    #[test]
    fn unreachable_region_gives_none() {
        let bounds = Rect::from_corners(DVec2::ZERO, DVec2::new(8.0, 4.0));
        let mut b = HouseBuilder::new(0, bounds, 2.5, 0.1);
        b.add_room(
            RoomType::Bedroom,
            Rect::from_corners(DVec2::ZERO, DVec2::new(4.0, 4.0)),
            [0; 3],
            [0; 3],
        );
        b.add_room(
            RoomType::Kitchen,
            Rect::from_corners(DVec2::new(4.0, 0.0), DVec2::new(8.0, 4.0)),
            [0; 3],
            [0; 3],
        );
        let house = b.build();
        let grid = grid_of(&house);
        let field = GeodesicField::from_sources(&grid, &[DVec2::new(2.0, 2.0)]).unwrap();
        assert!(field.distance_m(DVec2::new(6.0, 2.0)).is_none());
        assert!(field.path_m(DVec2::new(6.0, 2.0)).is_none());
        assert!(field.distance_m(DVec2::new(1.0, 1.0)).is_some());
        assert!(geodesic_distance_m(&grid, DVec2::new(1.0, 1.0), DVec2::new(7.0, 1.0)).is_none());
        assert!(field.distance_m(DVec2::new(-3.0, 1.0)).is_none());
        // A source in the middle of a wall maps to nothing.
        assert!(matches!(
            GeodesicField::from_sources(&grid, &[DVec2::new(4.0, 2.0)]),
            Err(NavError::NoSourceOnGrid)
        ));
        assert!(GeodesicField::from_sources(&grid, &[]).is_err());
        let half = field.reached_cell_count() as f64 / grid.free_cell_count() as f64;
        assert!((half - 0.5).abs() < 0.01, "{half}");
    }

    #[test]
    fn path_through_a_doorway() {
        let house = fixtures::two_rooms(4.0).build();
        let grid = grid_of(&house);
        let goal = DVec2::new(7.0, 0.5);
        let field = GeodesicField::from_sources(&grid, &[goal]).unwrap();
        let start = DVec2::new(1.0, 0.5);
        let path = field.path_m(start).unwrap();
        assert_eq!(path.first(), Some(&start));
        assert_eq!(path.last(), Some(&goal));
        assert!(path.len() <= 6, "{path:?}");
        let d = field.distance_m(start).unwrap();
        let len = path_length_m(&path);
        assert!(len <= d + 1e-9 && len >= d * 0.97, "{len} vs {d}");
        // Through the configuration-space doorway gap y in [1.6, 2.4] at x = 4.
        let crossing = path
            .windows(2)
            .find(|w| (w[0].x - 4.0) * (w[1].x - 4.0) <= 0.0)
            .unwrap();
        let t = (4.0 - crossing[0].x) / (crossing[1].x - crossing[0].x);
        let y = crossing[0].y + t * (crossing[1].y - crossing[0].y);
        assert!((1.55..=2.45).contains(&y), "{y}");
        // Field decreases along the path, and every leg is clear.
        for w in path.windows(2) {
            assert!(grid.segment_is_free(w[0], w[1]));
            let (d0, d1) = (
                field.distance_m(w[0]).unwrap(),
                field.distance_m(w[1]).unwrap(),
            );
            assert!(d1 < d0 + 1e-9, "{d0} -> {d1}");
        }
        // Analytic: around the rounded wall end at (3.95, 1.5), along y = 1.6 to the other
        // wall face, around (4.05, 1.5) and down; symmetric.
        let c1 = DVec2::new(3.95, 1.5);
        let top = c1 + DVec2::new(0.0, 0.1 * (1.0 + 1e-12));
        let exact = 2.0 * wrap_length(start, top, c1, 0.1, false) + 0.1;
        assert!((d - exact).abs() / exact < 0.02, "{d} vs {exact}");
        assert!((len - exact).abs() / exact < 0.02, "{len} vs {exact}");
    }

    #[test]
    fn multi_source_takes_the_nearest() {
        let house = fixtures::empty_room(6.0, 4.0).build();
        let grid = grid_of(&house);
        let sources = [DVec2::new(1.0, 2.0), DVec2::new(5.0, 2.0)];
        let field = GeodesicField::from_sources(&grid, &sources).unwrap();
        let p = DVec2::new(4.0, 2.5);
        assert_eq!(field.nearest_source(p), Some(1));
        let d = field.distance_m(p).unwrap();
        assert!((d - (p - sources[1]).length()).abs() < 0.01);
        assert_eq!(field.path_m(p).unwrap(), vec![p, sources[1]]);
        assert!(field.distance_m(sources[0]).unwrap() < 1e-9);
        let _ = PI;
    }

    #[test]
    fn string_pull_keeps_corners_only() {
        let chain: Vec<DVec2> = (0..5)
            .map(|i| DVec2::new(i as f64, 0.0))
            .chain((1..5).map(|j| DVec2::new(4.0, j as f64)))
            .collect();
        // Clear unless the segment leaves the L-shape.
        let pulled = string_pull(&chain, |a, b| a.x == b.x || a.y == b.y);
        assert_eq!(
            pulled,
            vec![DVec2::ZERO, DVec2::new(4.0, 0.0), DVec2::new(4.0, 4.0)]
        );
        assert!((path_length_m(&pulled) - 8.0).abs() < 1e-12);
        assert!(string_pull(&[], |_, _| true).is_empty());
    }
}
