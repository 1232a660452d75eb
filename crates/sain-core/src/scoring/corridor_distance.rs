//! Distance from map cells to a corridor: a polyline in the odometry frame (metres).
//!
//! Only cells within a cutoff radius of the corridor are computed: each segment stamps the
//! cells of its capsule (the segment grown by the cutoff), row by row over the capsule's exact
//! span, keeping the smallest distance per cell. The work is proportional to the capsules'
//! area, not to the map's.

use glam::DVec2;

use super::neighbourhood::MAX_QUERY_DISTANCE_M;
use crate::maps::{CellIndex, CellRect, GridGeometry};

/// Squared distance from `p` to the segment `a`-`b` (a point when `a == b`), square metres.
///
/// ```
/// use glam::DVec2;
/// use sain_core::scoring::corridor_distance::distance_sq_to_segment_m2;
/// let (a, b) = (DVec2::new(0.0, 0.0), DVec2::new(2.0, 0.0));
/// assert_eq!(distance_sq_to_segment_m2(DVec2::new(1.0, 0.5), a, b), 0.25);
/// assert_eq!(distance_sq_to_segment_m2(DVec2::new(3.0, 0.0), a, b), 1.0);
/// ```
pub fn distance_sq_to_segment_m2(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let d = b - a;
    let len2 = d.length_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(d) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + d * t).distance_squared(p)
}

/// Distance from `p` to a polyline's centreline, metres; `None` when the polyline has no
/// finite point (non-finite points are skipped; one point is a point corridor).
///
/// ```
/// use glam::DVec2;
/// use sain_core::scoring::corridor_distance::distance_to_polyline_m;
/// let l = [DVec2::new(0.0, 0.0), DVec2::new(2.0, 0.0), DVec2::new(2.0, 2.0)];
/// assert_eq!(distance_to_polyline_m(DVec2::new(3.0, 1.0), &l), Some(1.0));
/// assert_eq!(distance_to_polyline_m(DVec2::ZERO, &[]), None);
/// ```
pub fn distance_to_polyline_m(p: DVec2, polyline: &[DVec2]) -> Option<f64> {
    let mut best: Option<f64> = None;
    for_each_segment(polyline, |a, b| {
        let d = distance_sq_to_segment_m2(p, a, b);
        best = Some(best.map_or(d, |x| x.min(d)));
    });
    best.map(f64::sqrt)
}

/// Calls `f(a, b)` for every segment between consecutive usable points of a polyline, or
/// once with `(p, p)` when only one point is usable. Usable points are finite and within
/// [`MAX_QUERY_DISTANCE_M`] of the odometry origin.
fn for_each_segment(polyline: &[DVec2], mut f: impl FnMut(DVec2, DVec2)) {
    let mut prev: Option<DVec2> = None;
    let mut segments = 0usize;
    for &p in polyline {
        if !(p.is_finite() && p.abs().max_element() <= MAX_QUERY_DISTANCE_M) {
            continue;
        }
        if let Some(a) = prev {
            f(a, p);
            segments += 1;
        }
        prev = Some(p);
    }
    if segments == 0 {
        if let Some(p) = prev {
            f(p, p);
        }
    }
}

/// Drops polyline points that lie within `tolerance_m` of the chord joining their kept
/// neighbours (greedy, left to right), writing the kept usable points to `out`. Distances to
/// the simplified polyline differ from the original's by at most `tolerance_m` for corridors
/// that do not fold back on themselves; straight runs of graph nodes become one segment.
///
/// ```
/// use glam::DVec2;
/// use sain_core::scoring::corridor_distance::simplify_polyline;
/// let line: Vec<DVec2> = (0..5).map(|k| DVec2::new(k as f64, 0.0)).collect();
/// let mut out = Vec::new();
/// simplify_polyline(&line, 0.01, &mut out);
/// assert_eq!(out, vec![DVec2::new(0.0, 0.0), DVec2::new(4.0, 0.0)]);
/// ```
pub fn simplify_polyline(polyline: &[DVec2], tolerance_m: f64, out: &mut Vec<DVec2>) {
    out.clear();
    let usable = |p: &&DVec2| p.is_finite() && p.abs().max_element() <= MAX_QUERY_DISTANCE_M;
    let pts: Vec<DVec2> = polyline.iter().filter(usable).copied().collect();
    let Some(&first) = pts.first() else {
        return;
    };
    out.push(first);
    let tol2 = tolerance_m.max(0.0) * tolerance_m.max(0.0);
    let mut anchor = 0usize;
    let mut k = 1usize;
    while k < pts.len() {
        // Extend the chord anchor..k+1 while every point between stays within tolerance.
        let next = k + 1;
        let fits = match (pts.get(anchor), pts.get(next)) {
            (Some(&a), Some(&b)) => pts.get(anchor + 1..next).is_some_and(|mid| {
                mid.iter()
                    .all(|&p| distance_sq_to_segment_m2(p, a, b) <= tol2)
            }),
            _ => false,
        };
        if !fits {
            if let Some(&p) = pts.get(k) {
                out.push(p);
            }
            anchor = k;
        }
        k = next;
    }
}

/// Squared distances to a corridor for the map cells within a cutoff of it, over the
/// corridor's window (the bounding rectangle of its capsules, clipped to the map).
#[derive(Debug, Clone)]
pub struct CorridorDistance {
    geometry: GridGeometry,
    rect: CellRect,
    cutoff_m: f64,
    distance_sq_m2: Vec<f32>,
    points: Vec<DVec2>,
}

/// Columns (or rows) whose cell centres lie in `[lo_m, hi_m]` along one axis, clamped to
/// `0..n`, as a half-open range.
fn cells_between(origin_m: f64, res_m: f64, n: u32, lo_m: f64, hi_m: f64) -> (u32, u32) {
    let first = ((lo_m - origin_m) / res_m - 0.5)
        .ceil()
        .clamp(0.0, n as f64);
    let last = ((hi_m - origin_m) / res_m - 0.5).floor() + 1.0;
    let last = last.clamp(0.0, n as f64);
    (first as u32, (last as u32).max(first as u32))
}

/// Shrinks `[lo, hi]` to the `x` where `coef * x + offset` lies in `[min, max]`; false when
/// nothing is left.
fn clip_linear(lo: &mut f64, hi: &mut f64, coef: f64, offset: f64, min: f64, max: f64) -> bool {
    if coef.abs() < 1e-12 {
        return offset >= min && offset <= max;
    }
    let (p, q) = ((min - offset) / coef, (max - offset) / coef);
    *lo = lo.max(p.min(q));
    *hi = hi.min(p.max(q));
    *lo <= *hi
}

/// The `x` span where the horizontal line at `y` is within `r` of the segment `a`-`b`.
fn capsule_row_span(a: DVec2, b: DVec2, r: f64, y: f64) -> Option<(f64, f64)> {
    let mut span: Option<(f64, f64)> = None;
    let mut join = |s: (f64, f64)| {
        span = Some(span.map_or(s, |(lo, hi)| (lo.min(s.0), hi.max(s.1))));
    };
    for c in [a, b] {
        let h2 = r * r - (y - c.y) * (y - c.y);
        if h2 >= 0.0 {
            let h = h2.sqrt();
            join((c.x - h, c.x + h));
        }
    }
    let d = b - a;
    let len = d.length();
    if len > 1e-12 {
        let u = d / len;
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        // Along the segment: (x - a.x) u.x + (y - a.y) u.y in [0, len].
        let along = clip_linear(
            &mut lo,
            &mut hi,
            u.x,
            -a.x * u.x + (y - a.y) * u.y,
            0.0,
            len,
        );
        // Across it: (x - a.x) u.y - (y - a.y) u.x in [-r, r].
        if along && clip_linear(&mut lo, &mut hi, u.y, -a.x * u.y - (y - a.y) * u.x, -r, r) {
            join((lo, hi));
        }
    }
    span
}

impl CorridorDistance {
    /// An empty field (no corridor) on a grid.
    pub fn new(geometry: GridGeometry) -> Self {
        Self {
            geometry,
            rect: CellRect {
                x0: 0,
                y0: 0,
                x1: 0,
                y1: 0,
            },
            cutoff_m: 0.0,
            distance_sq_m2: Vec::new(),
            points: Vec::new(),
        }
    }

    /// The field of one corridor within `cutoff_m` (at least 0) of it.
    ///
    /// ```
    /// use glam::DVec2;
    /// use sain_core::{CellIndex, GridGeometry};
    /// use sain_core::scoring::CorridorDistance;
    /// let g = GridGeometry::new(0.1, DVec2::ZERO, 100, 100).unwrap();
    /// let d = CorridorDistance::compute(g, &[DVec2::new(1.0, 5.0), DVec2::new(9.0, 5.0)], 1.0);
    /// let cell = g.cell_from_odom(DVec2::new(5.0, 5.52)).unwrap();
    /// assert!((d.distance_m(cell).unwrap() - 0.55).abs() < 1e-6);
    /// assert_eq!(d.distance_m(CellIndex::new(50, 80)), None); // beyond the cutoff
    /// ```
    pub fn compute(geometry: GridGeometry, corridor: &[DVec2], cutoff_m: f64) -> Self {
        let mut out = Self::new(geometry);
        out.recompute(corridor, cutoff_m);
        out
    }

    /// Replaces the corridor, reusing the buffer. The corridor is first simplified with a
    /// tolerance of a quarter cell ([`simplify_polyline`]), so distances are exact to that.
    pub fn recompute(&mut self, corridor: &[DVec2], cutoff_m: f64) {
        let g = self.geometry;
        let mut points = std::mem::take(&mut self.points);
        simplify_polyline(corridor, 0.25 * g.resolution_m, &mut points);
        let corridor = points.as_slice();
        let r = if cutoff_m.is_finite() {
            cutoff_m.max(0.0)
        } else {
            0.0
        };
        self.cutoff_m = r;
        // The window: union of the segments' bounding boxes grown by the cutoff.
        let mut rect = CellRect {
            x0: 0,
            y0: 0,
            x1: 0,
            y1: 0,
        };
        let bounds = |a: DVec2, b: DVec2| {
            let (lo, hi) = (a.min(b) - DVec2::splat(r), a.max(b) + DVec2::splat(r));
            let (x0, x1) = cells_between(
                g.origin_in_odom_m.x,
                g.resolution_m,
                g.width_cells,
                lo.x,
                hi.x,
            );
            let (y0, y1) = cells_between(
                g.origin_in_odom_m.y,
                g.resolution_m,
                g.height_cells,
                lo.y,
                hi.y,
            );
            CellRect { x0, y0, x1, y1 }
        };
        for_each_segment(corridor, |a, b| rect = rect.union(&bounds(a, b)));
        if rect.is_empty() {
            rect = CellRect {
                x0: 0,
                y0: 0,
                x1: 0,
                y1: 0,
            };
        }
        self.rect = rect;
        let (w, h) = (rect.width_cells() as usize, rect.height_cells() as usize);
        self.distance_sq_m2.clear();
        self.distance_sq_m2.resize(w * h, f32::INFINITY);
        if w == 0 || h == 0 {
            self.points = points;
            return;
        }
        let r2 = r * r;
        let res = g.resolution_m;
        let buf = &mut self.distance_sq_m2;
        for_each_segment(corridor, |a, b| {
            let sb = bounds(a, b);
            if sb.is_empty() {
                return;
            }
            // `sb` is inside `rect`, which is the union of all non-empty `sb`.
            for y in sb.y0..sb.y1 {
                let yc = g.origin_in_odom_m.y + (y as f64 + 0.5) * res;
                let Some((lo, hi)) = capsule_row_span(a, b, r, yc) else {
                    continue;
                };
                // One cell of slack on each side; every cell is checked exactly below.
                let (x0, x1) =
                    cells_between(g.origin_in_odom_m.x, res, g.width_cells, lo - res, hi + res);
                let (x0, x1) = (x0.max(sb.x0), x1.min(sb.x1));
                let row = y.saturating_sub(rect.y0) as usize * w;
                for x in x0..x1 {
                    let p = g.odom_from_cell(CellIndex::new(x, y));
                    let d2 = distance_sq_to_segment_m2(p, a, b);
                    if d2 <= r2 {
                        if let Some(slot) = buf.get_mut(row + x.saturating_sub(rect.x0) as usize) {
                            *slot = slot.min(d2 as f32);
                        }
                    }
                }
            }
        });
        self.points = points;
    }

    /// The grid the field lies on.
    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// The window of computed cells (empty when there is no corridor on the map).
    pub fn rect(&self) -> CellRect {
        self.rect
    }

    /// The cutoff radius, metres.
    pub fn cutoff_m(&self) -> f64 {
        self.cutoff_m
    }

    /// Squared distances over the window, row-major, square metres; `f32::INFINITY` beyond
    /// the cutoff.
    pub fn distances_sq_m2(&self) -> &[f32] {
        &self.distance_sq_m2
    }

    /// Squared distance of a cell to the corridor, square metres, or `None` when the cell
    /// lies beyond the cutoff or off the window.
    pub fn distance_sq_m2(&self, cell: CellIndex) -> Option<f32> {
        if !self.rect.contains(cell) {
            return None;
        }
        let i = (cell.y - self.rect.y0) as usize * self.rect.width_cells() as usize
            + (cell.x - self.rect.x0) as usize;
        self.distance_sq_m2
            .get(i)
            .copied()
            .filter(|d| d.is_finite())
    }

    /// Distance of a cell's centre to the corridor, metres, or `None` beyond the cutoff.
    pub fn distance_m(&self, cell: CellIndex) -> Option<f64> {
        self.distance_sq_m2(cell).map(|d| (d as f64).sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn geometry() -> GridGeometry {
        GridGeometry::new(0.1, DVec2::new(-5.0, -5.0), 100, 100).unwrap()
    }

    /// Brute force over every cell of the map.
    fn check_against_brute_force(corridor: &[DVec2], cutoff_m: f64) {
        let g = geometry();
        let field = CorridorDistance::compute(g, corridor, cutoff_m);
        let tol = 0.25 * g.resolution_m + 1e-5;
        for y in 0..g.height_cells {
            for x in 0..g.width_cells {
                let c = CellIndex::new(x, y);
                let exact = distance_to_polyline_m(g.odom_from_cell(c), corridor);
                let got = field.distance_m(c);
                match exact {
                    Some(d) if d < cutoff_m - tol => {
                        let got = got.unwrap_or_else(|| panic!("cell {c:?} at {d} m missing"));
                        assert!((got - d).abs() < tol, "{c:?}: {got} vs {d}");
                    }
                    Some(d) if d > cutoff_m + tol => assert_eq!(got, None, "{c:?} at {d}"),
                    None => assert_eq!(got, None),
                    _ => {}
                }
            }
        }
    }

    #[test]
    fn stamps_match_brute_force() {
        let bend = [
            DVec2::new(-3.0, -2.0),
            DVec2::new(1.0, -2.0),
            DVec2::new(2.3, 1.7),
            DVec2::new(-0.4, 3.1),
        ];
        check_against_brute_force(&bend, 1.2);
        check_against_brute_force(&[DVec2::new(0.33, -0.71)], 0.9);
        // Partly off the map, and a vertical segment.
        check_against_brute_force(&[DVec2::new(4.5, -7.0), DVec2::new(4.5, 7.0)], 1.0);
    }

    #[test]
    fn simplification_keeps_corners_and_drops_straight_runs() {
        let mut c: Vec<DVec2> = (0..=6).map(|k| DVec2::new(k as f64, 0.0)).collect();
        c.extend((1..=4).map(|k| DVec2::new(6.0, k as f64)));
        c.push(DVec2::new(f64::NAN, 1.0));
        let mut out = Vec::new();
        simplify_polyline(&c, 0.01, &mut out);
        let want = [DVec2::ZERO, DVec2::new(6.0, 0.0), DVec2::new(6.0, 4.0)];
        assert_eq!(out, want);
        // A 2 cm wiggle survives a 1 cm tolerance.
        let wiggle = [DVec2::ZERO, DVec2::new(1.0, 0.02), DVec2::new(2.0, 0.0)];
        simplify_polyline(&wiggle, 0.01, &mut out);
        assert_eq!(out.len(), 3);
        simplify_polyline(&[], 0.01, &mut out);
        assert!(out.is_empty());
    }

    #[test]
    fn no_corridor_gives_an_empty_window() {
        let g = geometry();
        assert!(CorridorDistance::compute(g, &[], 1.0).rect().is_empty());
        let nan = [DVec2::new(f64::NAN, 0.0), DVec2::new(0.0, f64::INFINITY)];
        assert!(CorridorDistance::compute(g, &nan, 1.0).rect().is_empty());
        let far = [DVec2::new(100.0, 100.0), DVec2::new(120.0, 100.0)];
        let f = CorridorDistance::compute(g, &far, 1.0);
        assert!(f.rect().is_empty());
        assert_eq!(f.distance_m(CellIndex::new(0, 0)), None);
    }

    #[test]
    fn the_window_is_bounded_by_the_cutoff() {
        let g = geometry();
        let f = CorridorDistance::compute(g, &[DVec2::new(0.0, 0.0), DVec2::new(1.0, 0.0)], 0.5);
        let r = f.rect();
        // x in [-0.5, 1.5] m and y in [-0.5, 0.5] m: 20 x 10 cells.
        assert_eq!((r.width_cells(), r.height_cells()), (20, 10));
    }

    proptest! {
        #[test]
        fn random_corridors_match_brute_force(
            pts in prop::collection::vec((-7.0f64..7.0, -7.0f64..7.0), 0..5),
            cutoff in 0.0f64..2.0,
        ) {
            let corridor: Vec<DVec2> = pts.iter().map(|&(x, y)| DVec2::new(x, y)).collect();
            check_against_brute_force(&corridor, cutoff);
        }
    }
}
