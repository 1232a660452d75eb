//! One image column: the floor-plane ray of the column, the prisms it crosses, and which
//! surface every row of the column sees.
//!
//! The camera is level and every solid is a vertical prism, so all pixels of a column share
//! one floor-plane ray `origin + t * dir`, where `t` is the forward (z-) depth; a row only
//! changes the height `z(t) = eye_height - slope * t` of its ray. Each crossed prism covers a
//! contiguous band of rows; inside it a row hits the side face at `t_in`, the top face at
//! `z = z_max` or the bottom face at `z = z_min`.

use std::ops::ControlFlow;

use glam::DVec2;

use super::crossing::ray_footprint_interval;
use super::grid::UniformGrid;
use crate::catalogue::Texture;
use crate::geometry::Footprint;

/// A solid as the renderer keeps it (a copy of the house's).
#[derive(Debug, Clone, Copy)]
pub(crate) struct SceneSolid {
    /// Floor-plane outline.
    pub footprint: Footprint,
    /// Bottom height, metres.
    pub z_min_m: f64,
    /// Top height, metres.
    pub z_max_m: f64,
    /// Base colour.
    pub rgb: [u16; 3],
    /// Colour of the texture pattern.
    pub pattern_rgb: [u16; 3],
    /// Surface pattern.
    pub texture: Texture,
    /// Instance id (0 for walls).
    pub instance_id: u32,
    /// Whether it is a wall or lintel (coloured per room).
    pub is_wall: bool,
    /// Whether it spans floor to ceiling, so nothing behind it can be seen.
    pub blocks_view: bool,
}

/// The kind of surface a pixel sees.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum FaceKind {
    /// Nothing (a ray parallel to floor and ceiling).
    Nothing,
    /// The floor.
    Floor,
    /// The ceiling.
    Ceiling,
    /// The side face of a crossing.
    Side,
    /// The top face of a crossing.
    Top,
    /// The bottom face of a crossing.
    Bottom,
}

/// What a pixel sees: a [`FaceKind`] and, for faces of prisms, the index of the crossing,
/// packed in one integer so that runs of equal faces are found with integer compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Face(u32);

impl Face {
    /// Nothing at all.
    pub const NOTHING: Face = Face(0);
    /// The floor.
    pub const FLOOR: Face = Face(1 << 16);
    /// The ceiling.
    pub const CEILING: Face = Face(2 << 16);

    /// The side face of crossing `ci`.
    pub fn side(ci: u16) -> Face {
        Face(3 << 16 | u32::from(ci))
    }

    /// The top face of crossing `ci`.
    pub fn top(ci: u16) -> Face {
        Face(4 << 16 | u32::from(ci))
    }

    /// The bottom face of crossing `ci`.
    pub fn bottom(ci: u16) -> Face {
        Face(5 << 16 | u32::from(ci))
    }

    /// Which kind of surface.
    pub fn kind(self) -> FaceKind {
        match self.0 >> 16 {
            0 => FaceKind::Nothing,
            1 => FaceKind::Floor,
            2 => FaceKind::Ceiling,
            3 => FaceKind::Side,
            4 => FaceKind::Top,
            _ => FaceKind::Bottom,
        }
    }

    /// Index of the crossing (meaningful for side, top and bottom faces).
    pub fn crossing(self) -> usize {
        (self.0 & 0xffff) as usize
    }
}

/// A prism crossed by the column's ray.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Crossing {
    /// Index of the solid.
    pub solid: u32,
    /// Forward depth where the ray enters the footprint, metres.
    pub t_in: f64,
    /// Forward depth where the ray leaves the footprint, metres.
    pub t_out: f64,
    /// Outward normal of the footprint at the entry point.
    pub normal_in: DVec2,
}

/// Per-column working memory, reused across columns.
#[derive(Debug, Clone, Default)]
pub(crate) struct ColumnScratch {
    /// Crossed prisms, sorted by `t_in`.
    pub crossings: Vec<Crossing>,
    stamps: Vec<u32>,
    stamp: u32,
    /// Forward depth seen by each row, metres (infinite for nothing).
    pub t_m: Vec<f64>,
    /// Surface seen by each row.
    pub face: Vec<Face>,
}

/// The column-independent part of the view: eye height and per-row slopes.
#[derive(Debug, Clone)]
pub(crate) struct RowModel {
    /// Eye height above the floor, metres.
    pub eye_height_m: f64,
    /// `(v + 0.5 - cy) / fy` for each row: how fast the ray drops per metre of forward depth.
    pub slopes: Vec<f64>,
    /// Depth of the floor or ceiling seen by each row when nothing is in the way.
    pub background_t_m: Vec<f64>,
    /// Whether that background is floor, ceiling or nothing.
    pub background_face: Vec<Face>,
    /// Principal point y, pixels.
    pub cy_px: f64,
    /// Focal length y, pixels.
    pub fy_px: f64,
}

impl RowModel {
    /// Row slopes and floor/ceiling background for a camera at `eye_height_m` under a ceiling
    /// at `ceiling_m`.
    pub fn new(height_px: u32, cy_px: f64, fy_px: f64, eye_height_m: f64, ceiling_m: f64) -> Self {
        let slopes: Vec<f64> = (0..height_px)
            .map(|v| (v as f64 + 0.5 - cy_px) / fy_px)
            .collect();
        let mut background_t_m = Vec::with_capacity(slopes.len());
        let mut background_face = Vec::with_capacity(slopes.len());
        for &b in &slopes {
            let mut best = (f64::INFINITY, Face::NOTHING);
            for (plane_z, face) in [(0.0, Face::FLOOR), (ceiling_m, Face::CEILING)] {
                let t = (eye_height_m - plane_z) / b;
                if t > 0.0 && t.is_finite() && t < best.0 {
                    best = (t, face);
                }
            }
            background_t_m.push(best.0);
            background_face.push(best.1);
        }
        Self {
            eye_height_m,
            slopes,
            background_t_m,
            background_face,
            cy_px,
            fy_px,
        }
    }
}

/// Most crossings kept per column (face indices are `u16`).
const MAX_CROSSINGS: usize = u16::MAX as usize;

/// Collects, sorted by entry depth, every prism the ray `origin + t * dir` crosses up to and
/// including the nearest view-blocking one.
pub(crate) fn collect_crossings(
    grid: &UniformGrid,
    solids: &[SceneSolid],
    origin: DVec2,
    dir: DVec2,
    scratch: &mut ColumnScratch,
) {
    scratch.crossings.clear();
    if scratch.stamps.len() != solids.len() {
        scratch.stamps = vec![0; solids.len()];
        scratch.stamp = 0;
    }
    scratch.stamp = scratch.stamp.wrapping_add(1);
    if scratch.stamp == 0 {
        scratch.stamps.iter_mut().for_each(|s| *s = 0);
        scratch.stamp = 1;
    }
    let stamp = scratch.stamp;
    let mut blocker_t = f64::INFINITY;
    let crossings = &mut scratch.crossings;
    let stamps = &mut scratch.stamps;
    grid.walk(origin, dir, |t_enter, items| {
        if t_enter > blocker_t {
            return ControlFlow::Break(());
        }
        for &i in items {
            let Some(mark) = stamps.get_mut(i as usize) else {
                continue;
            };
            if *mark == stamp {
                continue;
            }
            *mark = stamp;
            let Some(solid) = solids.get(i as usize) else {
                continue;
            };
            if let Some(hit) = ray_footprint_interval(&solid.footprint, origin, dir) {
                if crossings.len() < MAX_CROSSINGS {
                    crossings.push(Crossing {
                        solid: i,
                        t_in: hit.t_in,
                        t_out: hit.t_out,
                        normal_in: hit.normal_in,
                    });
                }
                if solid.blocks_view {
                    blocker_t = blocker_t.min(hit.t_in);
                }
            }
        }
        ControlFlow::Continue(())
    });
    crossings.retain(|c| c.t_in <= blocker_t);
    crossings.sort_unstable_by(|a, b| a.t_in.total_cmp(&b.t_in).then(a.solid.cmp(&b.solid)));
}

/// The forward depth at which a row with `slope` first meets the prism crossed over
/// `[t_in, t_out]`, and which face it meets.
#[inline]
fn row_hit(slope: f64, eye_m: f64, solid: &SceneSolid, t_in: f64, t_out: f64) -> Option<(f64, u8)> {
    let z_in = eye_m - slope * t_in;
    if z_in >= solid.z_min_m && z_in <= solid.z_max_m {
        Some((t_in, 0))
    } else if z_in > solid.z_max_m {
        if slope > 0.0 {
            let t = (eye_m - solid.z_max_m) / slope;
            (t <= t_out).then_some((t, 1))
        } else {
            None
        }
    } else if slope < 0.0 {
        let t = (eye_m - solid.z_min_m) / slope;
        (t <= t_out).then_some((t, 2))
    } else {
        None
    }
}

/// The rows (inclusive range, possibly empty) whose slope lies in `[b_lo, b_hi]`, widened by
/// one row on each side.
fn rows_for_slopes(rows: &RowModel, b_lo: f64, b_hi: f64) -> (usize, usize) {
    let n = rows.slopes.len();
    if n == 0 {
        return (1, 0);
    }
    let last = (n - 1) as f64;
    let lo = (b_lo * rows.fy_px + rows.cy_px - 0.5).floor() - 1.0;
    let hi = (b_hi * rows.fy_px + rows.cy_px - 0.5).ceil() + 1.0;
    let visible = lo <= last && hi >= 0.0;
    if !visible {
        return (1, 0);
    }
    (lo.clamp(0.0, last) as usize, hi.clamp(0.0, last) as usize)
}

/// Fills `scratch.t_m` and `scratch.face` for every row from the sorted crossings.
pub(crate) fn resolve_rows(rows: &RowModel, solids: &[SceneSolid], scratch: &mut ColumnScratch) {
    scratch.t_m.clear();
    scratch.t_m.extend_from_slice(&rows.background_t_m);
    scratch.face.clear();
    scratch.face.extend_from_slice(&rows.background_face);
    let eye = rows.eye_height_m;
    for (ci, c) in scratch.crossings.iter().enumerate() {
        let Some(solid) = solids.get(c.solid as usize) else {
            continue;
        };
        // Slopes covered by the prism: between the top edge and the bottom edge, seen at
        // the entry or the exit, whichever is more extreme.
        let t_in = c.t_in.max(1e-9);
        let t_out = c.t_out.max(t_in);
        let top = eye - solid.z_max_m;
        let bottom = eye - solid.z_min_m;
        let b_lo = if top >= 0.0 { top / t_out } else { top / t_in };
        let b_hi = if bottom >= 0.0 {
            bottom / t_in
        } else {
            bottom / t_out
        };
        let (v0, v1) = rows_for_slopes(rows, b_lo, b_hi);
        if v0 > v1 {
            continue;
        }
        let (Some(slopes), Some(ts), Some(faces)) = (
            rows.slopes.get(v0..=v1),
            scratch.t_m.get_mut(v0..=v1),
            scratch.face.get_mut(v0..=v1),
        ) else {
            continue;
        };
        let ci = ci as u16;
        if solid.blocks_view && eye >= solid.z_min_m && eye <= solid.z_max_m {
            // Floor to ceiling, eye between: every row not yet nearer sees its side (the
            // ray has not reached floor or ceiling yet, so it is between them at t_in).
            let side = Face::side(ci);
            for (t, face) in ts.iter_mut().zip(faces.iter_mut()) {
                if *t > c.t_in {
                    *t = c.t_in;
                    *face = side;
                }
            }
            continue;
        }
        let banded = c.t_in >= 0.0 && c.t_in.is_finite() && solid.z_min_m <= solid.z_max_m;
        if !banded {
            for ((&b, t), face) in slopes.iter().zip(ts.iter_mut()).zip(faces.iter_mut()) {
                if *t <= c.t_in {
                    continue;
                }
                if let Some((th, kind)) = row_hit(b, eye, solid, c.t_in, c.t_out) {
                    if th < *t {
                        *t = th;
                        *face = match kind {
                            0 => Face::side(ci),
                            1 => Face::top(ci),
                            _ => Face::bottom(ci),
                        };
                    }
                }
            }
            continue;
        }
        // The height `eye - slope * t_in` at which a row's ray enters the footprint (finite
        // here) falls as the slope rises, so the rows split into three ranges, as `row_hit`
        // decides row by row: entering above the prism (they may meet its top), at its height
        // (its side at `t_in`), and below it (they may meet its bottom).
        let z_in = |b: f64| eye - b * c.t_in;
        let side_from = slopes.partition_point(|&b| z_in(b) > solid.z_max_m);
        let side_to = side_from
            + slopes
                .get(side_from..)
                .unwrap_or_default()
                .partition_point(|&b| z_in(b) >= solid.z_min_m);
        let mut rows = slopes.iter().zip(ts.iter_mut()).zip(faces.iter_mut());
        for ((&b, t), face) in rows.by_ref().take(side_from) {
            if *t > c.t_in && b > 0.0 {
                let th = (eye - solid.z_max_m) / b;
                if th <= c.t_out && th < *t {
                    *t = th;
                    *face = Face::top(ci);
                }
            }
        }
        for ((_, t), face) in rows.by_ref().take(side_to - side_from) {
            if *t > c.t_in {
                *t = c.t_in;
                *face = Face::side(ci);
            }
        }
        for ((&b, t), face) in rows {
            if *t > c.t_in && b < 0.0 {
                let th = (eye - solid.z_min_m) / b;
                if th <= c.t_out && th < *t {
                    *t = th;
                    *face = Face::bottom(ci);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Rect;

    fn solid(rect: Rect, z0: f64, z1: f64, blocks: bool) -> SceneSolid {
        SceneSolid {
            footprint: Footprint::Rect(rect),
            z_min_m: z0,
            z_max_m: z1,
            rgb: [100; 3],
            pattern_rgb: [50; 3],
            texture: Texture::Smooth,
            instance_id: 1,
            is_wall: false,
            blocks_view: blocks,
        }
    }

    #[test]
    fn crossings_stop_at_the_first_blocker_and_are_sorted() {
        let solids = vec![
            solid(
                Rect::from_corners(DVec2::new(5.0, -1.0), DVec2::new(5.1, 1.0)),
                0.0,
                2.5,
                true,
            ),
            solid(
                Rect::from_corners(DVec2::new(2.0, -0.2), DVec2::new(2.4, 0.2)),
                0.0,
                0.5,
                false,
            ),
            solid(
                Rect::from_corners(DVec2::new(8.0, -1.0), DVec2::new(8.1, 1.0)),
                0.0,
                2.5,
                true,
            ),
        ];
        let bounds: Vec<Rect> = solids.iter().map(|s| s.footprint.bounds()).collect();
        let grid = UniformGrid::build(&bounds, 0.3);
        let mut scratch = ColumnScratch::default();
        collect_crossings(&grid, &solids, DVec2::ZERO, DVec2::X, &mut scratch);
        let order: Vec<u32> = scratch.crossings.iter().map(|c| c.solid).collect();
        assert_eq!(order, vec![1, 0]);
    }

    #[test]
    fn rows_see_side_top_and_background() {
        // A box 0..0.5 m high from t = 2 to 2.4, camera at 1.25 m.
        let solids = vec![solid(
            Rect::from_corners(DVec2::new(2.0, -0.2), DVec2::new(2.4, 0.2)),
            0.0,
            0.5,
            false,
        )];
        let bounds: Vec<Rect> = solids.iter().map(|s| s.footprint.bounds()).collect();
        let grid = UniformGrid::build(&bounds, 0.3);
        let rows = RowModel::new(480, 240.0, 300.0, 1.25, 2.5);
        let mut scratch = ColumnScratch::default();
        collect_crossings(&grid, &solids, DVec2::ZERO, DVec2::X, &mut scratch);
        resolve_rows(&rows, &solids, &mut scratch);
        // The bottom row looks down steeply: floor in front of the box.
        let bottom = scratch.face[479];
        assert_eq!(bottom, Face::FLOOR);
        // A row aimed at height 0.25 m at t = 2: slope 0.5 -> v = 240 + 150 - 0.5.
        let v = 389;
        assert_eq!(scratch.face[v], Face::side(0));
        assert!((scratch.t_m[v] - 2.0).abs() < 1e-12);
        // A row reaching 0.5 m between t = 2 and 2.4 sees the top: slope 0.75/2.2.
        let v = (240.0 + 300.0 * 0.75 / 2.2 - 0.5) as usize;
        assert_eq!(scratch.face[v], Face::top(0));
        // The top rows see the ceiling.
        assert_eq!(scratch.face[0], Face::CEILING);
        assert_eq!(Face::bottom(7).kind(), FaceKind::Bottom);
        assert_eq!(Face::bottom(7).crossing(), 7);
    }
}
