//! The renderer of the built-in world: RGB, z-depth and instance ids from a level pinhole camera.
//!
//! Every solid is a vertical prism and the camera never pitches or rolls, so all pixels of one
//! image column share one ray in the floor plane. For each column the renderer walks that ray
//! through a uniform grid of the solids ([`grid`]), collects the prisms it crosses up to the
//! first floor-to-ceiling wall ([`column`]), resolves per row which face is seen first, and
//! shades it ([`shade`]). Floor and ceiling depths depend on the row only. The cost is about
//! one grid walk per column plus a few operations per pixel, with no per-pixel ray casting.
//!
//! Conventions: `sain_types::CameraIntrinsics` (pixel centres at `u + 0.5`), the OpenCV camera
//! frame of `Pose2::world_from_camera`, depth as z-depth along the optical axis, clipped to the
//! camera's `[min_depth_m, max_depth_m]`; rays that see nothing read `max_depth_m`.
//!
//! Columns are shaded into a small row-major block of `COLUMN_BLOCK` columns and copied into
//! the images a row segment at a time, so that the row-major buffers are written in cache
//! lines. Within a column, runs of rows that see one face are shaded as ranges where the face
//! allows (bands of a plain side face, the floor's per-row colours). Speed (`cargo bench
//! --bench world_render`, one thread, 640x480 RGB + depth + ids, a furnished six-room house):
//! medians of 2.3 to 3.2 ms per frame on the shared 2-core machine (docs/benchmarks.md).
//!
//! Correctness is checked against a slow per-pixel 3D ray caster (`reference.rs`, tests
//! only): depth within 1e-3 m and equal instance ids on at least 99.5 % of the pixels.

mod column;
mod crossing;
mod grid;
mod instance_image;
mod shade;

#[cfg(test)]
mod reference;

use glam::DVec2;
use sain_types::{CameraConfig, CameraIntrinsics, DepthImage, Pose2, RgbImage};
use thiserror::Error;

use crate::catalogue::Texture;
use crate::geometry::{Footprint, Rect};
use crate::house::{House, SolidOwner};
use column::{collect_crossings, resolve_rows, ColumnScratch, FaceKind, RowModel, SceneSolid};
use grid::UniformGrid;

pub use instance_image::InstanceImage;

/// Cell size of the solid grid, metres.
const GRID_CELL_M: f64 = 0.35;

/// Columns shaded together before being copied into the row-major images.
const COLUMN_BLOCK: usize = 8;

/// How far in front of a wall hit the room is looked up for the wall colour, metres.
const WALL_ROOM_PROBE_M: f64 = 0.03;

/// Errors from setting up a renderer.
#[derive(Debug, Error, PartialEq)]
pub enum RenderError {
    /// The camera configuration is unusable.
    #[error("invalid camera: {0}")]
    InvalidCamera(String),
}

/// One rendered frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Colour image.
    pub rgb: RgbImage,
    /// Z-depth, metres, clipped to the camera's range.
    pub depth_m: DepthImage,
    /// Instance ids (ground truth, never for the agent).
    pub instance_ids: InstanceImage,
}

impl Frame {
    /// A black frame of this size, depth 0, no objects.
    pub fn new(width_px: u32, height_px: u32) -> Self {
        Self {
            rgb: RgbImage::new(width_px, height_px),
            depth_m: DepthImage::filled(width_px, height_px, 0.0),
            instance_ids: InstanceImage::new(width_px, height_px),
        }
    }

    fn has_size(&self, width_px: u32, height_px: u32) -> bool {
        let same = |w: u32, h: u32| w == width_px && h == height_px;
        same(self.rgb.width_px(), self.rgb.height_px())
            && same(self.depth_m.width_px(), self.depth_m.height_px())
            && same(self.instance_ids.width_px(), self.instance_ids.height_px())
    }
}

/// Paint of a room: its rectangle and colours.
#[derive(Debug, Clone, Copy)]
struct RoomPaint {
    rect: Rect,
    floor_rgb: [u16; 3],
    wall_rgb: [u16; 3],
}

/// Renders one house from any pose. Owns a copy of the scene; no lifetime on the house.
#[derive(Debug, Clone)]
pub struct Renderer {
    camera: CameraConfig,
    intrinsics: CameraIntrinsics,
    solids: Vec<SceneSolid>,
    grid: UniformGrid,
    rooms: Vec<RoomPaint>,
    rows: RowModel,
    row_shade: RowShade,
    /// Final floor colour by room, row and tile state (`shade::floor_tile_state`), at
    /// `room * height + row`; room `rooms.len()` is the floor outside every room.
    floor_rgb: Vec<[[u8; 3]; 4]>,
    /// `(u + 0.5 - cx) / fx` for each column.
    column_slopes: Vec<f64>,
}

fn rgb_u16(c: [u8; 3]) -> [u16; 3] {
    c.map(u16::from)
}

impl Renderer {
    /// Validates the camera and prepares the scene of `house` for rendering.
    pub fn new(house: &House, camera: CameraConfig) -> Result<Self, RenderError> {
        camera.validate().map_err(RenderError::InvalidCamera)?;
        let intrinsics = camera.intrinsics();
        let ceiling_m = house.ceiling_height_m;
        let solids: Vec<SceneSolid> = house
            .solids()
            .map(|s| SceneSolid {
                footprint: s.prism.footprint,
                z_min_m: s.prism.z_min_m,
                z_max_m: s.prism.z_max_m,
                rgb: rgb_u16(s.rgb),
                pattern_rgb: shade::pattern_colour(s.rgb),
                texture: s.texture,
                instance_id: match s.owner {
                    SolidOwner::Wall => 0,
                    SolidOwner::Object(id) => id.0,
                },
                is_wall: s.owner == SolidOwner::Wall,
                blocks_view: s.prism.z_min_m <= 0.0 && s.prism.z_max_m >= ceiling_m,
            })
            .collect();
        let bounds: Vec<Rect> = solids.iter().map(|s| s.footprint.bounds()).collect();
        let grid = UniformGrid::build(&bounds, GRID_CELL_M);
        let rooms: Vec<RoomPaint> = house
            .rooms
            .iter()
            .map(|r| RoomPaint {
                rect: r.rect,
                floor_rgb: rgb_u16(r.floor_rgb),
                wall_rgb: rgb_u16(r.wall_rgb),
            })
            .collect();
        let rows = RowModel::new(
            camera.height_px,
            intrinsics.cy_px,
            intrinsics.fy_px,
            camera.sensor_height_m,
            ceiling_m,
        );
        let row_shade = RowShade::new(&rows, intrinsics.fx_px, &camera);
        let floor_rgb = floor_colours(&rooms, &row_shade);
        let column_slopes = (0..camera.width_px)
            .map(|u| (u as f64 + 0.5 - intrinsics.cx_px) / intrinsics.fx_px)
            .collect();
        Ok(Self {
            camera,
            intrinsics,
            solids,
            grid,
            rooms,
            row_shade,
            floor_rgb,
            rows,
            column_slopes,
        })
    }

    /// The camera this renderer draws with.
    pub fn camera(&self) -> &CameraConfig {
        &self.camera
    }

    /// Renders the view from `pose_in_world` into a new frame.
    pub fn render(&self, pose_in_world: Pose2) -> Frame {
        let mut frame = Frame::new(self.camera.width_px, self.camera.height_px);
        self.render_into(pose_in_world, &mut frame);
        frame
    }

    /// Renders the view from `pose_in_world` into `frame`, reusing its buffers (they are
    /// replaced when their size differs from the camera's).
    pub fn render_into(&self, pose_in_world: Pose2, frame: &mut Frame) {
        let width = self.camera.width_px;
        let height = self.camera.height_px;
        if !frame.has_size(width, height) {
            *frame = Frame::new(width, height);
        }
        let origin = pose_in_world.position_m;
        let forward = pose_in_world.heading();
        let left = DVec2::new(-forward.y, forward.x);
        let mut scratch = ColumnScratch::default();
        let mut room_spans: Vec<(f64, f64, usize)> = Vec::with_capacity(self.rooms.len());
        let mut paints: Vec<Option<CrossingPaint>> = Vec::new();
        let w = width as usize;
        let h = height as usize;
        let clip = DepthClip {
            min_depth_m: self.camera.min_depth_m as f32,
            max_depth_m: self.camera.max_depth_m as f32,
        };
        // Columns are shaded into small column-major blocks, then copied out row by row, so
        // that the row-major images are written a cache line at a time.
        let mut block_rgb = vec![[0u8; 3]; COLUMN_BLOCK * h];
        let mut block_depth = vec![0f32; COLUMN_BLOCK * h];
        let mut block_ids = vec![0u32; COLUMN_BLOCK * h];
        let Frame {
            rgb,
            depth_m,
            instance_ids,
        } = frame;
        let rgb = rgb.as_raw_mut();
        let depth = depth_m.as_raw_m_mut();
        let ids = instance_ids.as_raw_mut();
        let mut u0 = 0usize;
        for block in self.column_slopes.chunks(COLUMN_BLOCK) {
            for (c, &a) in block.iter().enumerate() {
                // Camera x points right = -left; a pixel right of centre has a > 0.
                let dir = forward - left * a;
                collect_crossings(&self.grid, &self.solids, origin, dir, &mut scratch);
                resolve_rows(&self.rows, &self.solids, &mut scratch);
                self.room_spans_along(origin, dir, &mut room_spans);
                paints.clear();
                paints.extend(
                    scratch
                        .crossings
                        .iter()
                        .map(|cr| self.crossing_paint(cr, origin, dir)),
                );
                let ctx = PixelContext {
                    origin,
                    dir,
                    dir_len: dir.length(),
                    eye_m: self.rows.eye_height_m,
                    fx_px: self.intrinsics.fx_px,
                    fy_px: self.intrinsics.fy_px,
                };
                let mut out = BlockColumn {
                    column: c,
                    rgb: &mut block_rgb,
                    depth_m: &mut block_depth,
                    ids: &mut block_ids,
                    clip,
                };
                self.shade_column(&ctx, &scratch, &paints, &room_spans, &mut out);
            }
            let n = block.len();
            for (v, ((src_rgb, src_depth), src_ids)) in block_rgb
                .chunks_exact(COLUMN_BLOCK)
                .zip(block_depth.chunks_exact(COLUMN_BLOCK))
                .zip(block_ids.chunks_exact(COLUMN_BLOCK))
                .enumerate()
            {
                let row = v * w + u0;
                let (Some(dst_rgb), Some(dst_depth), Some(dst_ids)) = (
                    rgb.get_mut(row * 3..(row + n) * 3),
                    depth.get_mut(row..row + n),
                    ids.get_mut(row..row + n),
                ) else {
                    continue;
                };
                // Full blocks copy fixed-size arrays (inlined moves, no memcpy calls).
                let full = (
                    <&mut [u8; 3 * COLUMN_BLOCK]>::try_from(&mut *dst_rgb),
                    <&mut [f32; COLUMN_BLOCK]>::try_from(&mut *dst_depth),
                    <&mut [u32; COLUMN_BLOCK]>::try_from(&mut *dst_ids),
                    <&[f32; COLUMN_BLOCK]>::try_from(src_depth),
                    <&[u32; COLUMN_BLOCK]>::try_from(src_ids),
                );
                if let (Ok(dr), Ok(dd), Ok(di), Ok(sd), Ok(si)) = full {
                    for (dst, src) in dr.chunks_exact_mut(3).zip(src_rgb.iter()) {
                        dst.copy_from_slice(src);
                    }
                    *dd = *sd;
                    *di = *si;
                    continue;
                }
                for (dst, src) in dst_rgb.chunks_exact_mut(3).zip(src_rgb.iter()) {
                    dst.copy_from_slice(src);
                }
                if let (Some(sd), Some(si)) = (src_depth.get(..n), src_ids.get(..n)) {
                    dst_depth.copy_from_slice(sd);
                    dst_ids.copy_from_slice(si);
                }
            }
            u0 += n;
        }
    }

    /// Rooms crossed by the floor-plane ray, as `(t_from, t_to, room index)` in room order.
    fn room_spans_along(&self, origin: DVec2, dir: DVec2, out: &mut Vec<(f64, f64, usize)>) {
        out.clear();
        for (i, r) in self.rooms.iter().enumerate() {
            if let Some(hit) =
                crossing::ray_footprint_interval(&Footprint::Rect(r.rect), origin, dir)
            {
                out.push((hit.t_in, hit.t_out, i));
            }
        }
    }

    /// The first room (in house order) containing `p`.
    fn room_at(&self, p: DVec2) -> Option<&RoomPaint> {
        self.rooms.iter().find(|r| r.rect.contains(p))
    }

    /// Per-crossing shading constants.
    fn crossing_paint(
        &self,
        c: &column::Crossing,
        origin: DVec2,
        dir: DVec2,
    ) -> Option<CrossingPaint> {
        let solid = *self.solids.get(c.solid as usize)?;
        let hit = origin + dir * c.t_in;
        let unit = dir.normalize_or_zero();
        let base = if solid.is_wall {
            self.room_at(hit - unit * WALL_ROOM_PROBE_M)
                .map(|r| r.wall_rgb)
                .unwrap_or(solid.rgb)
        } else {
            solid.rgb
        };
        let n = c.normal_in;
        let (s_m, edge_h_m, grazing) = match solid.footprint {
            Footprint::Rect(r) => {
                if n.x != 0.0 {
                    (hit.y, (hit.y - r.min.y).min(r.max.y - hit.y), false)
                } else {
                    (hit.x, (hit.x - r.min.x).min(r.max.x - hit.x), false)
                }
            }
            Footprint::Circle { centre, radius_m } => {
                let d = hit - centre;
                let angle = d.y.atan2(d.x);
                (angle * radius_m, f64::INFINITY, n.dot(unit).abs() < 0.25)
            }
        };
        let pattern = if solid.is_wall {
            base
        } else {
            solid.pattern_rgb
        };
        Some(CrossingPaint {
            solid,
            t_in_m: c.t_in,
            base,
            pattern,
            side_gain: shade::face_light([n.x as f32, n.y as f32, 0.0])
                * shade::distance_falloff(c.t_in),
            edge_w_m: shade::EDGE_PX * c.t_in / self.intrinsics.fx_px,
            s_m: s_m as f32,
            edge_h_m,
            grazing,
        })
    }

    /// Shades one column into `out`, run by run of rows that see the same face.
    fn shade_column(
        &self,
        ctx: &PixelContext,
        scratch: &ColumnScratch,
        paints: &[Option<CrossingPaint>],
        room_spans: &[(f64, f64, usize)],
        out: &mut BlockColumn<'_>,
    ) {
        let faces = &scratch.face;
        let ts = &scratch.t_m;
        let n = faces.len().min(ts.len()).min(self.rows.slopes.len());
        let mut v0 = 0;
        while v0 < n {
            let Some(&face) = faces.get(v0) else {
                break;
            };
            let rest = faces.get(v0 + 1..n).unwrap_or(&[]);
            let v1 = v0 + 1 + rest.iter().position(|&f| f != face).unwrap_or(rest.len());
            let (Some(run_t), Some(run_slope)) = (ts.get(v0..v1), self.rows.slopes.get(v0..v1))
            else {
                break;
            };
            let run = run_t.iter().zip(run_slope.iter());
            let clip = out.clip;
            match face.kind() {
                FaceKind::Nothing => {
                    for (px, &t) in out.rows_mut(v0..v1).zip(run_t) {
                        px.put(shade::NOTHING_RGB, clip.depth_m(t), 0);
                    }
                }
                FaceKind::Ceiling => {
                    let colours = self.row_shade.ceiling_rgb.get(v0..v1).unwrap_or(&[]);
                    let depths = self.row_shade.background_depth_m.get(v0..v1).unwrap_or(&[]);
                    for (px, (&d, &c)) in out.rows_mut(v0..v1).zip(depths.iter().zip(colours)) {
                        px.put(c, d, 0);
                    }
                }
                FaceKind::Floor => {
                    let grouts = self.row_shade.floor_grout.get(v0..v1).unwrap_or(&[]);
                    let depths = self.row_shade.background_depth_m.get(v0..v1).unwrap_or(&[]);
                    let outside = self.rooms.len();
                    let h = self.row_shade.floor_gains_q8.len();
                    for ((px, v), ((&t, &grout), &depth)) in out
                        .rows_mut(v0..v1)
                        .zip(v0..v1)
                        .zip(run_t.iter().zip(grouts.iter()).zip(depths.iter()))
                    {
                        let p = ctx.origin + ctx.dir * t;
                        let room = room_spans
                            .iter()
                            .find(|&&(a, b, _)| t >= a && t <= b)
                            .map_or(outside, |&(_, _, r)| r);
                        let state = shade::floor_tile_state(p.x as f32, p.y as f32, grout);
                        let colour = self
                            .floor_rgb
                            .get(room * h + v)
                            .and_then(|c| c.get(state))
                            .copied()
                            .unwrap_or_default();
                        px.put(colour, depth, 0);
                    }
                }
                FaceKind::Side => {
                    let Some(paint) = paints.get(face.crossing()).and_then(Option::as_ref) else {
                        break;
                    };
                    let solid = &paint.solid;
                    let edge_w = paint.edge_w_m;
                    let vertical_edge = paint.grazing || paint.edge_h_m < edge_w;
                    let z_top = solid.z_max_m - edge_w;
                    let z_bottom = solid.z_min_m + edge_w;
                    let baseboard = if solid.is_wall {
                        BASEBOARD_M
                    } else {
                        f64::NEG_INFINITY
                    };
                    let plain = shade::gain_q8(paint.side_gain);
                    let edged = shade::gain_q8(paint.side_gain * shade::EDGE_FACTOR);
                    let id = solid.instance_id;
                    // The whole run lies at one depth.
                    let depth = clip.depth_m(paint.t_in_m);
                    if solid.texture == Texture::Smooth {
                        // Three possible colours: plain, edge line, baseboard. The run's rows
                        // meet the face at one depth, so the height they meet it at falls
                        // down the run and each band is a range of rows: filled, not tested
                        // row by row.
                        let c_plain = shade::scale_rgb(paint.base, plain);
                        let c_edged = shade::scale_rgb(paint.base, edged);
                        let c_base = shade::scale_rgb(paint.base, (edged * 205) >> 8);
                        let t = paint.t_in_m;
                        debug_assert!(run_t.iter().all(|&r| r.to_bits() == t.to_bits()));
                        let z = |slope: f64| ctx.eye_m - slope * t;
                        let top_end = run_slope.partition_point(|&b| z(b) > z_top);
                        // "Not below" rather than "at or above": a NaN height is in no band,
                        // as the row-by-row test had it.
                        #[allow(clippy::neg_cmp_op_on_partial_ord)]
                        let bottom_start = run_slope.partition_point(|&b| !(z(b) < z_bottom));
                        #[allow(clippy::neg_cmp_op_on_partial_ord)]
                        let base_start = run_slope.partition_point(|&b| !(z(b) < baseboard));
                        let mut cuts = [0, top_end, bottom_start, base_start, run_slope.len()];
                        cuts.sort_unstable();
                        for pair in cuts.windows(2) {
                            let &[a, b] = pair else { continue };
                            if a == b {
                                continue;
                            }
                            let colour = if a >= base_start {
                                c_base
                            } else if vertical_edge || a < top_end || a >= bottom_start {
                                c_edged
                            } else {
                                c_plain
                            };
                            out.fill(v0 + a..v0 + b, colour, depth, id);
                        }
                    } else if shade::is_two_tone(solid.texture) && !solid.is_wall {
                        // Two-tone patterns: four possible colours.
                        let colours = [
                            shade::scale_rgb(paint.base, plain),
                            shade::scale_rgb(paint.base, edged),
                            shade::scale_rgb(paint.pattern, plain),
                            shade::scale_rgb(paint.pattern, edged),
                        ];
                        for (px, (&t, &slope)) in out.rows_mut(v0..v1).zip(run) {
                            let z = ctx.eye_m - slope * t;
                            let w = shade::pattern_weight(solid.texture, paint.s_m, z as f32);
                            let edge = vertical_edge || z > z_top || z < z_bottom;
                            let k = usize::from(w >= 0.5) * 2 + usize::from(edge);
                            let colour = colours.get(k).copied().unwrap_or_default();
                            px.put(colour, depth, id);
                        }
                    } else {
                        for (px, (&t, &slope)) in out.rows_mut(v0..v1).zip(run) {
                            let z = ctx.eye_m - slope * t;
                            let w = shade::pattern_weight(solid.texture, paint.s_m, z as f32);
                            let colour =
                                shade::mix_q8(paint.base, paint.pattern, shade::gain_q8(w));
                            let mut gain = if vertical_edge || z > z_top || z < z_bottom {
                                edged
                            } else {
                                plain
                            };
                            if z < baseboard {
                                gain = (gain * 205) >> 8;
                            }
                            px.put(shade::scale_rgb(colour, gain), depth, id);
                        }
                    }
                }
                FaceKind::Top | FaceKind::Bottom => {
                    let Some(paint) = paints.get(face.crossing()).and_then(Option::as_ref) else {
                        break;
                    };
                    let solid = &paint.solid;
                    let (light, plane_z) = if face.kind() == FaceKind::Top {
                        (TOP_LIGHT, solid.z_max_m)
                    } else {
                        (BOTTOM_LIGHT, solid.z_min_m)
                    };
                    let height_above = (ctx.eye_m - plane_z).abs().max(0.05);
                    let smooth = solid.texture == Texture::Smooth;
                    for (px, &t) in out.rows_mut(v0..v1).zip(run_t) {
                        let p = ctx.origin + ctx.dir * t;
                        let colour = if smooth {
                            paint.base
                        } else {
                            let w = shade::pattern_weight(solid.texture, p.x as f32, p.y as f32);
                            shade::mix_q8(paint.base, paint.pattern, shade::gain_q8(w))
                        };
                        let edge_dist = match solid.footprint {
                            Footprint::Rect(r) => (p.x - r.min.x)
                                .min(r.max.x - p.x)
                                .min(p.y - r.min.y)
                                .min(r.max.y - p.y),
                            Footprint::Circle { centre, radius_m } => {
                                radius_m - (p - centre).length()
                            }
                        };
                        // Edge band: at least the lateral pixel size, widened for the
                        // foreshortening of a horizontal face, capped (so that points farther
                        // in than the cap skip its two divisions).
                        let in_edge_band = edge_dist < TOP_EDGE_BAND_MAX_M && {
                            let lateral = shade::EDGE_PX * t / ctx.fx_px;
                            let along =
                                shade::EDGE_PX * ctx.dir_len * t * t / (height_above * ctx.fy_px);
                            edge_dist < along.max(lateral).min(TOP_EDGE_BAND_MAX_M)
                        };
                        let mut f = light * shade::distance_falloff(t);
                        if in_edge_band {
                            f *= shade::EDGE_FACTOR;
                        }
                        px.put(
                            shade::scale_rgb(colour, shade::gain_q8(f)),
                            clip.depth_m(t),
                            solid.instance_id,
                        );
                    }
                }
            }
            v0 = v1;
        }
    }
}

/// The camera's depth range: how a forward depth is written to the depth image.
#[derive(Debug, Clone, Copy)]
struct DepthClip {
    min_depth_m: f32,
    max_depth_m: f32,
}

impl DepthClip {
    /// Depth `t_m` clipped to the camera range; infinite reads the maximum.
    #[inline]
    fn depth_m(self, t_m: f64) -> f32 {
        if t_m.is_finite() {
            (t_m as f32).clamp(self.min_depth_m, self.max_depth_m)
        } else {
            self.max_depth_m
        }
    }
}

/// One column of the row-major shading block (`COLUMN_BLOCK` pixels per row).
struct BlockColumn<'a> {
    column: usize,
    rgb: &'a mut [[u8; 3]],
    depth_m: &'a mut [f32],
    ids: &'a mut [u32],
    clip: DepthClip,
}

/// One pixel of a [`BlockColumn`]: its colour, depth and instance id.
struct PixelMut<'a> {
    rgb: &'a mut [u8; 3],
    depth_m: &'a mut f32,
    id: &'a mut u32,
}

impl PixelMut<'_> {
    /// Writes colour, an already clipped depth and instance id.
    #[inline]
    fn put(self, rgb: [u8; 3], depth_m: f32, id: u32) {
        *self.rgb = rgb;
        *self.depth_m = depth_m;
        *self.id = id;
    }
}

impl BlockColumn<'_> {
    /// The pixels of `rows`, top to bottom (fewer when the block is shorter).
    #[inline]
    fn rows_mut(&mut self, rows: std::ops::Range<usize>) -> impl Iterator<Item = PixelMut<'_>> {
        // `c < COLUMN_BLOCK`, so indexing a block row cannot fail.
        let c = self.column % COLUMN_BLOCK;
        let (rgb, depth, ids) = self.block_rows(rows);
        rgb.iter_mut()
            .zip(depth.iter_mut())
            .zip(ids.iter_mut())
            .map(move |((r, d), i)| PixelMut {
                rgb: &mut r[c],
                depth_m: &mut d[c],
                id: &mut i[c],
            })
    }

    /// Writes the pixels of `rows` with one colour, an already clipped depth and one id.
    #[inline]
    fn fill(&mut self, rows: std::ops::Range<usize>, rgb: [u8; 3], depth_m: f32, id: u32) {
        let c = self.column;
        let span = rows.start * COLUMN_BLOCK..rows.end * COLUMN_BLOCK;
        if let Some(block) = self.rgb.get_mut(span.clone()) {
            block.chunks_exact_mut(COLUMN_BLOCK).for_each(|r| {
                if let Some(p) = r.get_mut(c) {
                    *p = rgb;
                }
            });
        }
        if let Some(block) = self.depth_m.get_mut(span.clone()) {
            block.chunks_exact_mut(COLUMN_BLOCK).for_each(|r| {
                if let Some(d) = r.get_mut(c) {
                    *d = depth_m;
                }
            });
        }
        if let Some(block) = self.ids.get_mut(span) {
            block.chunks_exact_mut(COLUMN_BLOCK).for_each(|r| {
                if let Some(x) = r.get_mut(c) {
                    *x = id;
                }
            });
        }
    }

    /// Block rows `rows` of the three images (empty where out of range).
    #[inline]
    #[allow(clippy::type_complexity)]
    fn block_rows(
        &mut self,
        rows: std::ops::Range<usize>,
    ) -> (
        &mut [[[u8; 3]; COLUMN_BLOCK]],
        &mut [[f32; COLUMN_BLOCK]],
        &mut [[u32; COLUMN_BLOCK]],
    ) {
        fn rows_of<T>(data: &mut [T], rows: std::ops::Range<usize>) -> &mut [[T; COLUMN_BLOCK]] {
            let (blocks, _) = data.as_chunks_mut::<COLUMN_BLOCK>();
            blocks.get_mut(rows).unwrap_or_default()
        }
        (
            rows_of(self.rgb, rows.clone()),
            rows_of(self.depth_m, rows.clone()),
            rows_of(self.ids, rows),
        )
    }
}

/// Per-row shading constants of the background (floor and ceiling depend on the row only).
#[derive(Debug, Clone, Default)]
struct RowShade {
    /// Final ceiling colour of each row.
    ceiling_rgb: Vec<[u8; 3]>,
    /// Clipped depth of the floor or ceiling in each row, metres.
    background_depth_m: Vec<f32>,
    /// Fixed-point brightness of the floor in each row, per tile state
    /// (`shade::floor_tile_state`).
    floor_gains_q8: Vec<[u32; 4]>,
    /// Grout width of the floor tiles in each row (tile units).
    floor_grout: Vec<f32>,
}

impl RowShade {
    fn new(rows: &RowModel, fx_px: f64, camera: &CameraConfig) -> Self {
        let mut out = Self::default();
        for (&t, &b) in rows.background_t_m.iter().zip(rows.slopes.iter()) {
            out.background_depth_m.push(if t.is_finite() {
                t.clamp(camera.min_depth_m, camera.max_depth_m) as f32
            } else {
                camera.max_depth_m as f32
            });
            let falloff = shade::distance_falloff(t);
            out.ceiling_rgb
                .push(shade::to_u8(CEILING_SHADE.map(|c| c * falloff)));
            let lateral = t / fx_px;
            let along = if b > 0.0 {
                t * t / (rows.eye_height_m * rows.fy_px)
            } else {
                0.0
            };
            let (grout, grout_gain) = shade::floor_grout(t, lateral.max(along));
            let gains = [0, 1, 2, 3].map(|state| {
                shade::gain_q8(FLOOR_LIGHT * falloff * shade::floor_tile_factor(state, grout_gain))
            });
            out.floor_gains_q8.push(gains);
            out.floor_grout.push(grout);
        }
        out
    }
}

/// The floor's final colours ([`Renderer`]'s `floor_rgb`): every room's floor colour, then the
/// outside colour, scaled by each row's gain for each tile state.
fn floor_colours(rooms: &[RoomPaint], row_shade: &RowShade) -> Vec<[[u8; 3]; 4]> {
    let bases = rooms
        .iter()
        .map(|r| r.floor_rgb)
        .chain([shade::OUTSIDE_FLOOR_RGB]);
    bases
        .flat_map(|base| {
            row_shade
                .floor_gains_q8
                .iter()
                .map(move |gains| gains.map(|g| shade::scale_rgb(base, g)))
        })
        .collect()
}

/// Widest edge band of a top or bottom face, metres.
const TOP_EDGE_BAND_MAX_M: f64 = 0.04;

/// Height of the darker strip at the foot of walls, metres.
const BASEBOARD_M: f64 = 0.08;

/// Brightness of the floor.
const FLOOR_LIGHT: f32 = 0.9;

/// Brightness of object tops (faces up, towards the light).
const TOP_LIGHT: f32 = 0.96;

/// Brightness of object bottoms (faces down, away from the light).
const BOTTOM_LIGHT: f32 = 0.55;

/// Shaded ceiling colour before distance falloff.
const CEILING_SHADE: [f32; 3] = [
    shade::CEILING_RGB[0] * 0.85,
    shade::CEILING_RGB[1] * 0.85,
    shade::CEILING_RGB[2] * 0.85,
];

/// Per-column constants for shading pixels.
struct PixelContext {
    origin: DVec2,
    dir: DVec2,
    dir_len: f64,
    eye_m: f64,
    fx_px: f64,
    fy_px: f64,
}

/// Shading constants of one crossing.
#[derive(Debug, Clone, Copy)]
struct CrossingPaint {
    /// The crossed solid.
    solid: SceneSolid,
    /// Base colour (walls: the viewer room's wall colour).
    base: [u16; 3],
    /// Pattern colour.
    pattern: [u16; 3],
    /// Forward depth of the side face, metres.
    t_in_m: f64,
    /// Brightness of the side face at the entry depth (light and falloff).
    side_gain: f32,
    /// Edge line width at the entry depth, metres.
    edge_w_m: f64,
    /// Coordinate along the side face, metres.
    s_m: f32,
    /// Distance from the hit to the nearest vertical edge of the face, metres.
    edge_h_m: f64,
    /// Whether the ray grazes a round side (drawn as an outline).
    grazing: bool,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builder::fixtures;
    use crate::catalogue::{Category, Colour, RoomType};
    use crate::geometry::Prism;
    use crate::house::{Doorway, ObjectId, RoomId, Solid};
    use crate::HouseBuilder;

    fn cam(width_px: u32, height_px: u32) -> CameraConfig {
        CameraConfig {
            width_px,
            height_px,
            ..Default::default()
        }
    }

    fn part(footprint: Footprint, z0: f64, z1: f64, colour: Colour, texture: Texture) -> Solid {
        Solid {
            prism: Prism {
                footprint,
                z_min_m: z0,
                z_max_m: z1,
            },
            rgb: colour.rgb(),
            texture,
            owner: SolidOwner::Wall,
        }
    }

    fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Footprint {
        Footprint::Rect(Rect::from_corners(DVec2::new(x0, y0), DVec2::new(x1, y1)))
    }

    /// A table (top 0.70..0.75 m on four legs) centred at `(x, y)`, `w` x `d` metres.
    fn table(x: f64, y: f64, w: f64, d: f64) -> Vec<Solid> {
        let mut parts = vec![part(
            rect(x - w / 2.0, y - d / 2.0, x + w / 2.0, y + d / 2.0),
            0.70,
            0.75,
            Colour::Brown,
            Texture::WoodGrain,
        )];
        for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)] {
            let cx = x + sx * (w / 2.0 - 0.05);
            let cy = y + sy * (d / 2.0 - 0.05);
            parts.push(part(
                rect(cx - 0.03, cy - 0.03, cx + 0.03, cy + 0.03),
                0.0,
                0.70,
                Colour::DarkBrown,
                Texture::Smooth,
            ));
        }
        parts
    }

    fn add(b: &mut HouseBuilder, room: RoomId, parts: Vec<Solid>, category: Category) -> ObjectId {
        b.add_object(
            room,
            parts,
            fixtures::annotation(category, RoomType::LivingRoom, Colour::Red),
        )
    }

    /// Two furnished rooms joined by a doorway with a lintel: a table, a round stool, a
    /// cabinet, a sofa-like block and a round lamp on a pole.
    fn furnished_two_rooms() -> House {
        let mut b = fixtures::two_rooms(5.0);
        add(
            &mut b,
            RoomId(0),
            table(2.5, 2.5, 1.2, 0.8),
            Category::Table,
        );
        add(
            &mut b,
            RoomId(0),
            vec![part(
                Footprint::Circle {
                    centre: DVec2::new(1.2, 3.8),
                    radius_m: 0.2,
                },
                0.0,
                0.45,
                Colour::Blue,
                Texture::Striped,
            )],
            Category::Stool,
        );
        add(
            &mut b,
            RoomId(0),
            vec![part(
                rect(0.05, 0.05, 0.6, 1.0),
                0.0,
                1.8,
                Colour::White,
                Texture::Checkered,
            )],
            Category::Cabinet,
        );
        add(
            &mut b,
            RoomId(1),
            vec![
                part(
                    rect(7.0, 4.0, 9.0, 4.9),
                    0.0,
                    0.45,
                    Colour::Green,
                    Texture::Dotted,
                ),
                part(
                    rect(7.0, 4.7, 9.0, 4.95),
                    0.0,
                    0.9,
                    Colour::Green,
                    Texture::Smooth,
                ),
            ],
            Category::Sofa,
        );
        add(
            &mut b,
            RoomId(1),
            vec![
                part(
                    Footprint::Circle {
                        centre: DVec2::new(9.5, 0.5),
                        radius_m: 0.15,
                    },
                    0.0,
                    0.03,
                    Colour::Black,
                    Texture::Smooth,
                ),
                part(
                    Footprint::Circle {
                        centre: DVec2::new(9.5, 0.5),
                        radius_m: 0.02,
                    },
                    0.03,
                    1.5,
                    Colour::Black,
                    Texture::Smooth,
                ),
                part(
                    Footprint::Circle {
                        centre: DVec2::new(9.5, 0.5),
                        radius_m: 0.2,
                    },
                    1.5,
                    1.8,
                    Colour::Yellow,
                    Texture::Smooth,
                ),
            ],
            Category::Lamp,
        );
        b.build()
    }

    /// Fractions of pixels whose depth (clipped like the renderer) and id agree with the
    /// reference caster.
    fn agreement(house: &House, camera: CameraConfig, pose: Pose2) -> (f64, f64) {
        let renderer = Renderer::new(house, camera).unwrap();
        let frame = renderer.render(pose);
        let mut depth_ok = 0usize;
        let mut id_ok = 0usize;
        let n = (camera.width_px * camera.height_px) as usize;
        for v in 0..camera.height_px {
            for u in 0..camera.width_px {
                let (t, id) = reference::cast_pixel(house, &camera, pose, u, v);
                let expected = if t.is_finite() {
                    t.clamp(camera.min_depth_m, camera.max_depth_m)
                } else {
                    camera.max_depth_m
                };
                let got = frame.depth_m.get_m(u, v).unwrap() as f64;
                if (got - expected).abs() <= 1e-3 {
                    depth_ok += 1;
                }
                if frame.instance_ids.get(u, v) == Some(id) {
                    id_ok += 1;
                }
            }
        }
        (depth_ok as f64 / n as f64, id_ok as f64 / n as f64)
    }

    #[test]
    fn matches_the_reference_caster_on_hand_made_scenes() {
        // Tolerance: depth within 1e-3 m and equal ids on at least 99.5 % of pixels; the
        // rest are pixels whose centre ray grazes an edge, where the two computations may
        // round to different faces.
        let furnished = furnished_two_rooms();
        let cube = fixtures::room_with_cube(4.0, 3.0);
        let cases = [
            (&cube, Pose2::new(DVec2::new(0.5, 0.5), 0.6)),
            (&cube, Pose2::new(DVec2::new(3.5, 2.5), -2.5)),
            (&furnished, Pose2::new(DVec2::new(0.8, 2.5), 0.1)),
            (&furnished, Pose2::new(DVec2::new(4.5, 4.2), -0.9)),
            // Standing in the doorway, under the lintel.
            (&furnished, Pose2::new(DVec2::new(5.0, 2.5), 0.3)),
            (&furnished, Pose2::new(DVec2::new(9.0, 1.5), 2.8)),
            (&furnished, Pose2::new(DVec2::new(3.3, 1.2), 1.9)),
        ];
        for (house, pose) in cases {
            for camera in [
                cam(160, 120),
                CameraConfig {
                    sensor_height_m: 0.5,
                    max_depth_m: 4.0,
                    ..cam(120, 90)
                },
            ] {
                let (d, i) = agreement(house, camera, pose);
                assert!(
                    d >= 0.995,
                    "depth agreement {d} at {pose:?} h {}",
                    camera.sensor_height_m
                );
                assert!(
                    i >= 0.995,
                    "id agreement {i} at {pose:?} h {}",
                    camera.sensor_height_m
                );
            }
        }
    }

    #[test]
    fn matches_the_reference_from_many_poses() {
        let house = furnished_two_rooms();
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..24 {
            let pose = Pose2::new(
                DVec2::new(0.2 + 9.6 * next(), 0.2 + 4.6 * next()),
                std::f64::consts::TAU * next(),
            );
            let (d, i) = agreement(&house, cam(80, 60), pose);
            assert!(d >= 0.995 && i >= 0.995, "{pose:?}: depth {d} ids {i}");
        }
    }

    #[test]
    fn odd_poses_do_not_break_anything() {
        let house = furnished_two_rooms();
        let camera = cam(64, 48);
        let r = Renderer::new(&house, camera).unwrap();
        for pose in [
            Pose2::new(DVec2::new(5.0, 0.5), 0.0),   // inside a wall
            Pose2::new(DVec2::new(-3.0, -2.0), 0.5), // outside the house
            Pose2::new(DVec2::new(2.5, 2.5), 1.0),   // inside the table's footprint
            Pose2::new(DVec2::new(f64::NAN, 1.0), 0.0),
        ] {
            let f = r.render(pose);
            assert!(f
                .depth_m
                .as_raw_m()
                .iter()
                .all(|&d| (0.0..=10.0).contains(&d)));
        }
        // Tiny images work too (a single row looks exactly level and sees the walls).
        for (w, h) in [(1, 1), (3, 2), (2, 5)] {
            let (d, i) = agreement(&house, cam(w, h), Pose2::new(DVec2::new(1.0, 1.0), 0.3));
            assert!(d == 1.0 && i == 1.0, "{w}x{h}: {d} {i}");
        }
        // Inside a wall, everything is at minimum depth and wall.
        let f = r.render(Pose2::new(DVec2::new(5.0, 0.5), 0.0));
        assert!(f.depth_m.as_raw_m().iter().all(|&d| d == 0.0));
    }

    #[test]
    fn matches_the_reference_at_full_resolution() {
        let house = furnished_two_rooms();
        let (d, i) = agreement(
            &house,
            cam(640, 480),
            Pose2::new(DVec2::new(0.6, 1.5), 0.35),
        );
        assert!(d >= 0.995 && i >= 0.995, "{d} {i}");
    }

    #[test]
    fn cube_face_at_the_image_centre() {
        let house = fixtures::room_with_cube(4.0, 4.0);
        // Cube spans x 1.5..2.5, y 1.5..2.5, z 0..1; the eye at 0.5 m looks along +x.
        let camera = CameraConfig {
            sensor_height_m: 0.5,
            ..cam(640, 480)
        };
        let frame = Renderer::new(&house, camera)
            .unwrap()
            .render(Pose2::new(DVec2::new(0.5, 2.0), 0.0));
        let d = frame.depth_m.get_m(320, 240).unwrap();
        assert!((d - 1.0).abs() < 1e-5, "{d}");
        assert_eq!(frame.instance_ids.object_at(320, 240), Some(ObjectId(1)));
        // Red face: clearly red.
        let [r, g, b] = frame.rgb.get(320, 240).unwrap();
        assert!(
            r as i32 > g as i32 + 60 && r as i32 > b as i32 + 60,
            "{r} {g} {b}"
        );
        // Beside the cube (the ray must pass y = 2.5 before x = 1.5: lateral slope > 0.5)
        // the far wall at x = 3.95 is seen at z-depth 3.45 m, id 0.
        let u = 118;
        assert_eq!(frame.instance_ids.get(u, 240), Some(0));
        let wall_t = 4.0 - 0.05 - 0.5;
        assert!((frame.depth_m.get_m(u, 240).unwrap() as f64 - wall_t).abs() < 1e-4);
    }

    #[test]
    fn floor_depth_in_the_bottom_row_follows_the_slope() {
        let house = fixtures::empty_room(12.0, 4.0).build();
        let camera = cam(640, 480);
        let k = camera.intrinsics();
        let frame = Renderer::new(&house, camera)
            .unwrap()
            .render(Pose2::new(DVec2::new(1.0, 2.0), 0.0));
        for v in [479u32, 400, 300] {
            let expected = camera.sensor_height_m * k.fy_px / (v as f64 + 0.5 - k.cy_px);
            let got = frame.depth_m.get_m(320, v).unwrap() as f64;
            assert!(
                (got - expected).abs() < 1e-4,
                "row {v}: {got} vs {expected}"
            );
            assert_eq!(frame.instance_ids.get(320, v), Some(0));
        }
        // Floor pixels take the room's floor colour (brownish [150, 120, 90]).
        let [r, g, b] = frame.rgb.get(320, 470).unwrap();
        assert!(r > g && g > b, "{r} {g} {b}");
    }

    #[test]
    fn ceiling_in_the_top_rows() {
        let house = fixtures::empty_room(10.0, 4.0).build();
        let camera = cam(640, 480);
        let k = camera.intrinsics();
        let frame = Renderer::new(&house, camera)
            .unwrap()
            .render(Pose2::new(DVec2::new(1.0, 2.0), 0.0));
        let slope = (0.5 - k.cy_px) / k.fy_px;
        let expected = (2.5 - camera.sensor_height_m) / -slope;
        let got = frame.depth_m.get_m(320, 0).unwrap() as f64;
        assert!((got - expected).abs() < 1e-4, "{got} vs {expected}");
        // The ceiling is a light neutral colour, different from the walls and floor.
        let [r, g, b] = frame.rgb.get(320, 0).unwrap();
        assert!(r > 150 && (r as i32 - b as i32).abs() < 20, "{r} {g} {b}");
        let floor = frame.rgb.get(320, 479).unwrap();
        assert_ne!(floor, [r, g, b]);
    }

    #[test]
    fn table_top_from_above_and_free_space_under_it() {
        let mut b = fixtures::empty_room(6.0, 4.0);
        let id = add(
            &mut b,
            RoomId(0),
            table(3.0, 2.0, 1.2, 0.8),
            Category::Table,
        );
        let house = b.build();
        let camera = cam(640, 480);
        let k = camera.intrinsics();
        let pose = Pose2::new(DVec2::new(1.2, 2.0), 0.0);
        let frame = Renderer::new(&house, camera).unwrap().render(pose);
        // The table spans x 2.4..3.6. A row whose ray comes down to 0.75 m at x = 3 (t = 1.8)
        // sees the top there.
        let slope = (1.25 - 0.75) / 1.8;
        let v = (k.cy_px + slope * k.fy_px - 0.5).round() as u32;
        let expected = (1.25 - 0.75) / ((v as f64 + 0.5 - k.cy_px) / k.fy_px);
        assert_eq!(frame.instance_ids.object_at(320, v), Some(id));
        let got = frame.depth_m.get_m(320, v).unwrap() as f64;
        assert!((got - expected).abs() < 1e-4, "{got} vs {expected}");
        // A low camera (0.4 m) looks straight under the top, between the legs, at the wall
        // behind (x = 5.95); rows looking up a little see the underside of the top.
        let low = CameraConfig {
            sensor_height_m: 0.4,
            ..camera
        };
        let frame = Renderer::new(&house, low).unwrap().render(pose);
        let wall = frame.depth_m.get_m(320, 240).unwrap() as f64;
        assert!((wall - (5.95 - 1.2)).abs() < 1e-4, "{wall}");
        assert_eq!(frame.instance_ids.get(320, 240), Some(0));
        // Row aimed at 0.7 m at x = 3.0 (t = 1.8): underside of the top.
        let slope = (0.4 - 0.7) / 1.8;
        let v = (k.cy_px + slope * k.fy_px - 0.5).round() as u32;
        assert_eq!(frame.instance_ids.object_at(320, v), Some(id));
    }

    #[test]
    fn depth_is_clipped_to_the_range() {
        let house = fixtures::empty_room(6.0, 4.0).build();
        let camera = CameraConfig {
            min_depth_m: 0.5,
            max_depth_m: 1.5,
            ..cam(64, 48)
        };
        let r = Renderer::new(&house, camera).unwrap();
        let far = r.render(Pose2::new(DVec2::new(1.0, 2.0), 0.0));
        assert_eq!(far.depth_m.get_m(32, 24), Some(1.5));
        let near = r.render(Pose2::new(DVec2::new(5.7, 2.0), 0.0));
        assert_eq!(near.depth_m.get_m(32, 24), Some(0.5));
        assert!(far
            .depth_m
            .as_raw_m()
            .iter()
            .all(|&d| (0.5..=1.5).contains(&d)));
    }

    #[test]
    fn render_into_equals_render_and_resizes() {
        let house = furnished_two_rooms();
        let r = Renderer::new(&house, cam(96, 72)).unwrap();
        let pose = Pose2::new(DVec2::new(1.0, 1.0), 0.7);
        let a = r.render(pose);
        let mut b = Frame::new(10, 10);
        r.render_into(Pose2::new(DVec2::new(3.0, 3.0), 2.0), &mut b);
        r.render_into(pose, &mut b);
        assert_eq!(a, b);
        assert_eq!(b.rgb.width_px(), 96);
    }

    #[test]
    fn bad_camera_is_rejected() {
        let house = fixtures::empty_room(4.0, 4.0).build();
        let err = Renderer::new(
            &house,
            CameraConfig {
                hfov_deg: 0.0,
                ..Default::default()
            },
        )
        .unwrap_err();
        assert!(err.to_string().contains("hfov_deg"));
    }

    #[test]
    fn tops_are_brighter_and_edges_darker() {
        let house = fixtures::room_with_cube(6.0, 6.0);
        let camera = cam(320, 240);
        let r = Renderer::new(&house, camera).unwrap();
        // Looking at the cube (x 2.5..3.5) from x = 1 along +x.
        let f = r.render(Pose2::new(DVec2::new(1.0, 3.0), 0.0));
        let mut top_rows = Vec::new();
        let mut side_rows = Vec::new();
        for v in 0..240 {
            if f.instance_ids.get(160, v) != Some(1) {
                continue;
            }
            let z = 1.25 - r.rows.slopes[v as usize] * f.depth_m.get_m(160, v).unwrap() as f64;
            if z > 0.999 {
                top_rows.push(v);
            } else {
                side_rows.push(v);
            }
        }
        let top = f.rgb.get(160, top_rows[top_rows.len() / 2]).unwrap();
        let side = f.rgb.get(160, side_rows[side_rows.len() / 2]).unwrap();
        assert!(top[0] > side[0], "top {top:?} side {side:?}");
        // Along the middle row of the cube's face, the pixels at its vertical edges are darker.
        let v = 200;
        let us: Vec<u32> = (0..320)
            .filter(|&u| f.instance_ids.get(u, v) == Some(1))
            .collect();
        let (first, last) = (*us.first().unwrap(), *us.last().unwrap());
        let mid = f.rgb.get((first + last) / 2, v).unwrap();
        assert!(f.rgb.get(first, v).unwrap()[0] < mid[0]);
        assert!(f.rgb.get(last, v).unwrap()[0] < mid[0]);
    }

    #[test]
    fn walls_take_the_colour_of_the_viewer_room() {
        let bounds = Rect::from_corners(DVec2::ZERO, DVec2::new(8.0, 4.0));
        let mut b = HouseBuilder::new(0, bounds, 2.5, 0.1);
        let a = b.add_room(
            RoomType::Kitchen,
            Rect::from_corners(DVec2::ZERO, DVec2::new(4.0, 4.0)),
            [200, 200, 200],
            [200, 40, 40],
        );
        let c = b.add_room(
            RoomType::Bedroom,
            Rect::from_corners(DVec2::new(4.0, 0.0), DVec2::new(8.0, 4.0)),
            [200, 200, 200],
            [40, 40, 200],
        );
        b.add_doorway(Doorway {
            rooms: [a, c],
            centre_m: DVec2::new(4.0, 3.3),
            width_m: 0.8,
            wall_along_x: false,
            lintel_height_m: None,
        });
        let house = b.build();
        let r = Renderer::new(&house, cam(64, 48)).unwrap();
        let from_a = r.render(Pose2::new(DVec2::new(1.0, 1.0), 0.0));
        let [red, _, blue] = from_a.rgb.get(32, 24).unwrap();
        assert!(red > blue + 60, "{red} {blue}");
        let from_c = r.render(Pose2::new(DVec2::new(7.0, 1.0), std::f64::consts::PI));
        let [red, _, blue] = from_c.rgb.get(32, 24).unwrap();
        assert!(blue > red + 60, "{red} {blue}");
    }

    #[test]
    fn textures_show_on_faces() {
        let mut b = fixtures::empty_room(6.0, 6.0);
        add(
            &mut b,
            RoomId(0),
            vec![part(
                rect(2.5, 2.0, 3.5, 4.0),
                0.0,
                2.0,
                Colour::White,
                Texture::Striped,
            )],
            Category::Wardrobe,
        );
        let house = b.build();
        let camera = cam(160, 120);
        let f = Renderer::new(&house, camera)
            .unwrap()
            .render(Pose2::new(DVec2::new(1.0, 3.0), 0.0));
        // Down the middle column, the face alternates between two brightness levels.
        let values: Vec<u8> = (0..120)
            .filter(|&v| f.instance_ids.get(80, v) == Some(1))
            .map(|v| f.rgb.get(80, v).unwrap()[0])
            .collect();
        let lo = *values.iter().min().unwrap();
        let hi = *values.iter().max().unwrap();
        assert!(hi as i32 - lo as i32 > 50, "{lo} {hi}");
        let changes = values
            .windows(2)
            .filter(|w| w[0].abs_diff(w[1]) > 30)
            .count();
        assert!(changes >= 6, "{changes}");
    }
}
