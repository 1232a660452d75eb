//! Obstacle and explored map from depth, with frontiers.
//!
//! Each depth frame is back-projected with the intrinsics and the camera pose
//! (`odom_from_camera`) into the odometry frame (floor at `z = 0`). Points inside a height band
//! above the floor mark obstacle cells, which are inflated by the agent radius. Every sampled
//! image column casts a horizontal ray that reveals the floor up to the nearest obstacle in
//! that column (occlusion) or up to the farthest point the column saw; depth readings at the
//! sensor's maximum mean "nothing seen up to there".

use glam::{DAffine3, DVec2};
use sain_types::{CameraIntrinsics, DepthImage};
use serde::{Deserialize, Serialize};

use super::coverage::CoverageHistory;
use super::frontier::FrontierExtractor;
use super::pocket::PocketSizer;
use super::view::vlfm_confidence;
use super::{CellIndex, CellRect, FrameView, Frontier, Grid, GridGeometry, MapError};

/// Bit flags of one cell of the obstacle map.
pub mod cell_flags {
    /// Some depth point in the obstacle height band fell in this cell.
    pub const OBSTACLE: u8 = 1;
    /// Within the agent radius of an obstacle cell (includes the obstacle cells).
    pub const INFLATED: u8 = 2;
    /// Seen by some frame (free floor or obstacle).
    pub const EXPLORED: u8 = 4;
    /// Explored, not inflated, and 4-adjacent to an unexplored, not inflated cell, in a
    /// segment that borders some unexplored pocket of at least the configured area.
    pub const FRONTIER: u8 = 8;
}
use cell_flags::{EXPLORED, FRONTIER, INFLATED, OBSTACLE};

/// Settings of the obstacle and explored map. Defaults follow the IIGN sensor.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ObstacleMapConfig {
    /// Cell side, metres.
    pub resolution_m: f64,
    /// Side of the square map centred on the odometry origin (the start pose), metres.
    pub size_m: f64,
    /// Points at least this high above the floor are obstacles, metres.
    pub obstacle_min_height_m: f64,
    /// Points at most this high above the floor are obstacles, metres.
    pub obstacle_max_height_m: f64,
    /// Obstacles are inflated by this radius, metres.
    pub agent_radius_m: f64,
    /// Depth readings at or below this are invalid, metres.
    pub min_depth_m: f64,
    /// The sensor's maximum range: readings at or beyond it mean "no return", metres.
    pub max_depth_m: f64,
    /// Rays reveal at most this far, metres.
    pub max_reveal_range_m: f64,
    /// Only every `pixel_stride`-th row and column is back-projected; rays are groups of
    /// `pixel_stride` columns.
    pub pixel_stride: u32,
    /// Frontier segments shorter than this are dropped, metres.
    pub min_frontier_length_m: f64,
    /// A frontier segment is dropped when every unexplored pocket it borders (a 4-connected
    /// region of unexplored, not inflated cells) is smaller than this, square metres; `0`
    /// (the default) keeps every segment. VLFM drops pockets under 1.5 m^2; on 40 episodes
    /// of the main set that cost SAIN-D 22.5 points of SR (docs/benchmarks.md).
    pub frontier_min_unexplored_area_m2: f64,
    /// Side of the blocks in which per-frame coverage is counted, cells.
    pub coverage_block_cells: u32,
}

impl Default for ObstacleMapConfig {
    fn default() -> Self {
        Self {
            resolution_m: 0.05,
            size_m: 110.0,
            obstacle_min_height_m: 0.1,
            obstacle_max_height_m: 1.5,
            agent_radius_m: 0.1,
            min_depth_m: 0.05,
            max_depth_m: 10.0,
            max_reveal_range_m: 10.0,
            pixel_stride: 2,
            min_frontier_length_m: 0.3,
            frontier_min_unexplored_area_m2: 0.0,
            coverage_block_cells: 8,
        }
    }
}

/// Largest pocket area [`ObstacleMapConfig::validate`] accepts, square metres (a pocket is
/// flooded up to this size per frontier).
const MAX_POCKET_AREA_M2: f64 = 100.0;

/// Most cells per side of the map [`ObstacleMapConfig::validate`] accepts (16,384: 268 M
/// cells, 268 MB of flags); cell indices and the back-projection's floors need far fewer
/// than 2^22 per side.
const MAX_CELLS_PER_SIDE: f64 = 16_384.0;

/// Largest agent radius, in cells, that [`ObstacleMapConfig::validate`] accepts.
const MAX_INFLATION_CELLS: f64 = 256.0;

impl ObstacleMapConfig {
    /// Checks every value; the error names the field.
    pub fn validate(&self) -> Result<(), MapError> {
        let bad =
            |field: &'static str, reason: String| Err(MapError::InvalidConfig { field, reason });
        if self.obstacle_max_height_m.is_nan()
            || self.obstacle_max_height_m <= self.obstacle_min_height_m
        {
            return bad(
                "obstacle_max_height_m",
                format!(
                    "must exceed obstacle_min_height_m ({} <= {})",
                    self.obstacle_max_height_m, self.obstacle_min_height_m
                ),
            );
        }
        if !(self.resolution_m.is_finite() && self.resolution_m > 0.0) {
            return bad(
                "resolution_m",
                format!("must be a positive number, got {}", self.resolution_m),
            );
        }
        if !(self.size_m.is_finite()
            && self.size_m > 0.0
            && self.size_m / self.resolution_m <= MAX_CELLS_PER_SIDE)
        {
            return bad(
                "size_m",
                format!(
                    "must be positive and at most {MAX_CELLS_PER_SIDE} cells ({} m at {} m per \
                     cell), got {}",
                    MAX_CELLS_PER_SIDE * self.resolution_m,
                    self.resolution_m,
                    self.size_m
                ),
            );
        }
        if !(self.agent_radius_m >= 0.0 && self.agent_radius_m < 5.0) {
            return bad(
                "agent_radius_m",
                format!("must be in [0, 5), got {}", self.agent_radius_m),
            );
        }
        // The inflation disc is enumerated cell by cell: bound its radius in cells.
        if self.agent_radius_m > MAX_INFLATION_CELLS * self.resolution_m {
            return bad(
                "agent_radius_m",
                format!(
                    "must be at most {MAX_INFLATION_CELLS} cells ({} m at {} m per cell), got {}",
                    MAX_INFLATION_CELLS * self.resolution_m,
                    self.resolution_m,
                    self.agent_radius_m
                ),
            );
        }
        if !(self.min_depth_m >= 0.0
            && self.max_depth_m > self.min_depth_m
            && self.max_depth_m.is_finite())
        {
            return bad(
                "max_depth_m",
                format!(
                    "need 0 <= min_depth_m < max_depth_m, got {}..{}",
                    self.min_depth_m, self.max_depth_m
                ),
            );
        }
        if !(self.max_reveal_range_m > 0.0 && self.max_reveal_range_m.is_finite()) {
            return bad(
                "max_reveal_range_m",
                format!("must be positive, got {}", self.max_reveal_range_m),
            );
        }
        if self.pixel_stride == 0 || self.pixel_stride > 64 {
            return bad(
                "pixel_stride",
                format!("must be in 1..=64, got {}", self.pixel_stride),
            );
        }
        if self.min_frontier_length_m.is_nan() || self.min_frontier_length_m < 0.0 {
            return bad(
                "min_frontier_length_m",
                format!("must be >= 0, got {}", self.min_frontier_length_m),
            );
        }
        if !(self.frontier_min_unexplored_area_m2 >= 0.0
            && self.frontier_min_unexplored_area_m2 <= MAX_POCKET_AREA_M2)
        {
            return bad(
                "frontier_min_unexplored_area_m2",
                format!(
                    "must be in [0, {MAX_POCKET_AREA_M2}], got {}",
                    self.frontier_min_unexplored_area_m2
                ),
            );
        }
        if self.coverage_block_cells == 0 {
            return bad("coverage_block_cells", "must be positive".to_string());
        }
        Ok(())
    }
}

/// One depth frame with the camera pose, as a robot has it.
#[derive(Debug, Clone, Copy)]
pub struct DepthFrame<'a> {
    /// Z-depth image, metres.
    pub depth_m: &'a DepthImage,
    /// Intrinsics of the depth image.
    pub intrinsics: &'a CameraIntrinsics,
    /// Camera pose in the odometry frame (camera frame in OpenCV convention).
    pub odom_from_camera: &'a DAffine3,
    /// Id of the frame, for the coverage history.
    pub frame_id: u64,
}

/// The obstacle and explored map with its frontiers.
#[derive(Debug, Clone)]
pub struct ObstacleMap {
    config: ObstacleMapConfig,
    geometry: GridGeometry,
    flags: Vec<u8>,
    explored_cells: u64,
    explored_rect: Option<CellRect>,
    inflation_offsets: Vec<(i32, i32)>,
    inflation_radius_cells: u32,
    footprint_offsets: Vec<(i32, i32)>,
    view: FrameView,
    has_view: bool,
    frontiers: Vec<Frontier>,
    coverage: CoverageHistory,
    frames: u64,
    scratch: FrameScratch,
}

/// The buffers an update of [`ObstacleMap`] (a frame, or cells painted by hand) works in.
///
/// None of it is map state: it is kept between updates only so that an update allocates
/// nothing once warm (the per-column ray terms are recomputed when the intrinsics or the
/// stride change).
#[derive(Debug, Clone, Default)]
struct FrameScratch {
    /// Camera-frame `x / z` of each sampled column's pixel centres.
    ray_x: Vec<f64>,
    /// The intrinsics and stride `ray_x` and `ray_confidences` were computed for.
    rays_for: Option<(CameraIntrinsics, u32)>,
    /// VLFM confidence of each ray.
    ray_confidences: Vec<f32>,
    /// Per sampled column, this frame: the odometry-frame `x`, `y`, `z` of `x_axis * ray_x`.
    col_x: Vec<f32>,
    col_y: Vec<f32>,
    col_z: Vec<f32>,
    /// The sampled depths of one row (for strides above 1).
    row_samples: Vec<f32>,
    /// Obstacle cell (`y << 16 | x`) of each sampled pixel of one row that the pixel above did
    /// not already mark (`NO_CELL`: none).
    row_cells: Vec<u32>,
    /// Obstacle cell of each sampled pixel of the row above (`NO_CELL`: none).
    above_cells: Vec<u32>,
    /// Per ray: the smallest squared horizontal distance of an obstacle point, m^2.
    obstacle_min_sq_m2: Vec<f32>,
    /// Per ray: the largest squared horizontal distance of any valid point, m^2.
    reach_max_sq_m2: Vec<f32>,
    /// Frontier segment extraction.
    extractor: FrontierExtractor,
    /// Sizing of the unexplored pockets frontiers border.
    pockets: PocketSizer,
}

impl FrameScratch {
    /// Computes the per-column terms that depend only on the intrinsics and the stride.
    fn prepare_rays(&mut self, k: &CameraIntrinsics, pixel_stride: u32) {
        let stride = pixel_stride.max(1) as usize;
        let w_px = k.width_px as usize;
        self.ray_x = (0..w_px)
            .step_by(stride)
            .map(|u| (u as f64 + 0.5 - k.cx_px) / k.fx_px)
            .collect();
        let half_fov = k.hfov_rad() / 2.0;
        self.ray_confidences = (0..w_px)
            .step_by(stride)
            .map(|u| {
                let centre_px =
                    (u as f64 + (stride as f64).min((w_px - u) as f64) / 2.0).min(w_px as f64);
                let angle = ((centre_px - k.cx_px) / k.fx_px).atan();
                vlfm_confidence(angle, half_fov) as f32
            })
            .collect();
        let n = self.ray_x.len();
        self.col_x = vec![0.0; n];
        self.col_y = vec![0.0; n];
        self.col_z = vec![0.0; n];
        self.rays_for = Some((*k, pixel_stride));
    }
}

/// The per-frame, per-row terms of back-projecting one image row (odometry frame, f32).
struct RowTerms {
    /// `y_axis * ray_y + z_axis` of the row: the row's share of every pixel's ray direction.
    base: [f32; 3],
    /// Camera height above the floor, metres.
    cam_z_m: f32,
    /// The camera in grid coordinates (cells, fractional).
    camera_cell: [f32; 2],
    /// Cells per metre.
    inv_resolution: f32,
    min_depth_m: f32,
    max_depth_m: f32,
    /// Readings at or beyond this are "no return", metres.
    no_return_m: f32,
    /// Lowest and highest obstacle point above the floor, metres.
    obstacle_band_m: [f32; 2],
    /// Width and height of the grid, cells.
    grid_cells: [f32; 2],
}

/// "No obstacle cell" in [`backproject_row`]'s output (cells are `y << 16 | x`, and no map
/// has 65,535 cells a side).
const NO_CELL: u32 = u32::MAX;

/// Back-projects the sampled depths of one row: raises each ray's reach, lowers its nearest
/// obstacle, and writes each pixel's obstacle cell (`y << 16 | x`) to `cells` unless the
/// pixel above (`above_cells`, then replaced by this row's) had the same one (`NO_CELL`:
/// none).
///
/// Branch-free over equal-length slices, so that the compiler vectorises it.
fn backproject_row(
    t: &RowTerms,
    depth_m: &[f32],
    columns: [&[f32]; 3],
    reach_max_sq_m2: &mut [f32],
    obstacle_min_sq_m2: &mut [f32],
    cells: &mut [u32],
    above_cells: &mut [u32],
) {
    let n = depth_m
        .len()
        .min(columns[0].len())
        .min(columns[1].len())
        .min(columns[2].len())
        .min(reach_max_sq_m2.len())
        .min(obstacle_min_sq_m2.len())
        .min(cells.len())
        .min(above_cells.len());
    let (depth_m, col_x, col_y, col_z) = (
        &depth_m[..n],
        &columns[0][..n],
        &columns[1][..n],
        &columns[2][..n],
    );
    let (reach, obstacle, cells, above) = (
        &mut reach_max_sq_m2[..n],
        &mut obstacle_min_sq_m2[..n],
        &mut cells[..n],
        &mut above_cells[..n],
    );
    let [bx, by, bz] = t.base;
    let [cam_gx, cam_gy] = t.camera_cell;
    let [h_lo, h_hi] = t.obstacle_band_m;
    let [gw_f, gh_f] = t.grid_cells;
    for i in 0..n {
        let z = depth_m[i];
        // NaN fails every comparison: neither valid nor an obstacle.
        let valid = z > t.min_depth_m;
        let z_used = if valid { z.min(t.max_depth_m) } else { 0.0 };
        let dx = (bx + col_x[i]) * z_used;
        let dy = (by + col_y[i]) * z_used;
        let pz = t.cam_z_m + (bz + col_z[i]) * z_used;
        let horiz_sq = dx * dx + dy * dy;
        reach[i] = reach[i].max(horiz_sq);
        let is_obstacle = valid & (z < t.no_return_m) & (pz >= h_lo) & (pz <= h_hi);
        let nearer = is_obstacle & (horiz_sq < obstacle[i]);
        obstacle[i] = if nearer { horiz_sq } else { obstacle[i] };
        let gx = cam_gx + dx * t.inv_resolution;
        let gy = cam_gy + dy * t.inv_resolution;
        let on_map = (gx >= 0.0) & (gy >= 0.0) & (gx < gw_f) & (gy < gh_f);
        let (gx, gy) = if on_map { (gx, gy) } else { (0.0, 0.0) };
        // A cell as `y << 16 | x`: shifts vectorise where a 32-bit multiply does not.
        let cell = ((floor_small(gy) as u32) << 16) | floor_small(gx) as u32;
        let cell = if is_obstacle & on_map { cell } else { NO_CELL };
        cells[i] = if cell == above[i] { NO_CELL } else { cell };
        above[i] = cell;
    }
}

/// `x.floor()` as an integer for `0 <= x < 2^22`, without the saturating float-to-int cast
/// (which the compiler does not vectorise): adding 1.5 * 2^23 rounds `x` to the nearest
/// integer in the low bits of the sum, and one comparison turns that into the floor.
#[inline(always)]
fn floor_small(x: f32) -> i32 {
    const SHIFT: f32 = 12_582_912.0; // 1.5 * 2^23: spacing of f32 values is 1 from here on.
    let nearest = ((x + SHIFT).to_bits() as i32).wrapping_sub(SHIFT.to_bits() as i32);
    nearest - i32::from(nearest as f32 > x)
}

fn disc_offsets(radius_cells: f64) -> Vec<(i32, i32)> {
    let r = radius_cells.ceil() as i32;
    let mut out = Vec::new();
    for dy in -r..=r {
        for dx in -r..=r {
            if ((dx * dx + dy * dy) as f64) <= radius_cells * radius_cells + 1e-9 {
                out.push((dx, dy));
            }
        }
    }
    out
}

impl ObstacleMap {
    /// An empty map (nothing explored).
    pub fn new(config: ObstacleMapConfig) -> Result<Self, MapError> {
        config.validate()?;
        let geometry = GridGeometry::centred(config.resolution_m, config.size_m)?;
        let inflation_cells = config.agent_radius_m / config.resolution_m;
        Ok(Self {
            config,
            geometry,
            flags: vec![0; geometry.cell_count()],
            explored_cells: 0,
            explored_rect: None,
            inflation_offsets: disc_offsets(inflation_cells),
            inflation_radius_cells: inflation_cells.ceil() as u32,
            footprint_offsets: disc_offsets(inflation_cells.max(1.0)),
            view: FrameView::empty(geometry),
            has_view: false,
            frontiers: Vec::new(),
            coverage: CoverageHistory::new(&geometry, config.coverage_block_cells),
            frames: 0,
            scratch: FrameScratch::default(),
        })
    }

    /// The settings.
    pub fn config(&self) -> &ObstacleMapConfig {
        &self.config
    }

    /// Where the map lies in the odometry frame.
    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// Raw cell flags (see [`cell_flags`]), row-major.
    pub fn flags(&self) -> &[u8] {
        &self.flags
    }

    /// Flags of one cell, or `None` off the map.
    pub fn flags_at(&self, cell: CellIndex) -> Option<u8> {
        self.geometry
            .linear_index(cell)
            .and_then(|i| self.flags.get(i).copied())
    }

    /// Whether a cell holds an obstacle point.
    pub fn is_obstacle(&self, cell: CellIndex) -> bool {
        self.flags_at(cell).is_some_and(|f| f & OBSTACLE != 0)
    }

    /// Whether a cell was seen.
    pub fn is_explored(&self, cell: CellIndex) -> bool {
        self.flags_at(cell).is_some_and(|f| f & EXPLORED != 0)
    }

    /// Whether a cell is explored and outside every inflated obstacle.
    pub fn is_navigable(&self, cell: CellIndex) -> bool {
        self.flags_at(cell)
            .is_some_and(|f| f & EXPLORED != 0 && f & INFLATED == 0)
    }

    /// Explored floor area, square metres.
    pub fn explored_area_m2(&self) -> f64 {
        self.explored_cells as f64 * self.geometry.resolution_m * self.geometry.resolution_m
    }

    /// Bounding rectangle of everything explored so far.
    pub fn explored_rect(&self) -> Option<CellRect> {
        self.explored_rect
    }

    /// The frontier segments after the last update.
    pub fn frontiers(&self) -> &[Frontier] {
        &self.frontiers
    }

    /// What the last integrated frame saw.
    pub fn last_view(&self) -> Option<&FrameView> {
        self.has_view.then_some(&self.view)
    }

    /// Per-frame coverage counts of all integrated frames.
    pub fn coverage(&self) -> &CoverageHistory {
        &self.coverage
    }

    /// Number of integrated frames.
    pub fn frame_count(&self) -> u64 {
        self.frames
    }

    /// Navigable free space (explored, not inflated) over the explored rectangle grown by
    /// `margin_cells`, as a grid of its own (same resolution and cell alignment).
    pub fn navigable_window(&self, margin_cells: u32) -> Option<Grid<bool>> {
        let rect = self.explored_rect?.expanded(
            margin_cells,
            self.geometry.width_cells,
            self.geometry.height_cells,
        );
        let geometry = self.geometry.window(&rect).ok()?;
        let w = self.geometry.width_cells as usize;
        let mut data = Vec::with_capacity(geometry.cell_count());
        for y in rect.y0..rect.y1 {
            let row = y as usize * w;
            let slice = self
                .flags
                .get(row + rect.x0 as usize..row + rect.x1 as usize)?;
            data.extend(slice.iter().map(|f| f & EXPLORED != 0 && f & INFLATED == 0));
        }
        Grid::from_raw(geometry, data).ok()
    }

    /// Marks cells explored by hand (free, or obstacle when `obstacle`), for building test
    /// scenes and benchmarks without rendering depth. Cells off the map are ignored.
    pub fn paint(&mut self, cells: impl IntoIterator<Item = CellIndex>, obstacle: bool) {
        let mut rect: Option<CellRect> = None;
        for c in cells {
            let Some(i) = self.geometry.linear_index(c) else {
                continue;
            };
            self.set_explored(i);
            if obstacle {
                self.mark_obstacle(c.x as i64, c.y as i64);
            }
            let r = CellRect::of_cell(c);
            rect = Some(rect.map_or(r, |a| a.union(&r)));
        }
        if let Some(r) = rect {
            self.grow_explored_rect(r);
            self.refresh_frontiers(r);
        }
    }

    fn set_explored(&mut self, i: usize) {
        if let Some(f) = self.flags.get_mut(i) {
            if *f & EXPLORED == 0 {
                *f |= EXPLORED;
                self.explored_cells += 1;
            }
        }
    }

    fn grow_explored_rect(&mut self, r: CellRect) {
        self.explored_rect = Some(self.explored_rect.map_or(r, |a| a.union(&r)));
    }

    /// Marks an obstacle cell (and its inflation disc); returns whether it was new.
    fn mark_obstacle(&mut self, x: i64, y: i64) -> bool {
        let (w, h) = (
            self.geometry.width_cells as i64,
            self.geometry.height_cells as i64,
        );
        if x < 0 || y < 0 || x >= w || y >= h {
            return false;
        }
        let i = (y * w + x) as usize;
        let Some(f) = self.flags.get_mut(i) else {
            return false;
        };
        if *f & OBSTACLE != 0 {
            return false;
        }
        *f |= OBSTACLE;
        self.set_explored(i);
        for &(dx, dy) in &self.inflation_offsets {
            let (nx, ny) = (x + dx as i64, y + dy as i64);
            if nx >= 0 && ny >= 0 && nx < w && ny < h {
                if let Some(f) = self.flags.get_mut((ny * w + nx) as usize) {
                    *f |= INFLATED;
                }
            }
        }
        true
    }

    /// Integrates one depth frame: obstacles, explored cells, frontiers and coverage.
    ///
    /// Fails, changing nothing, when the camera is off the map or the image does not match
    /// the intrinsics.
    pub fn integrate(&mut self, frame: &DepthFrame<'_>) -> Result<(), MapError> {
        let k = frame.intrinsics;
        let depth = frame.depth_m;
        if depth.width_px() != k.width_px || depth.height_px() != k.height_px {
            return Err(MapError::ImageSizeMismatch {
                depth_width_px: depth.width_px(),
                depth_height_px: depth.height_px(),
                width_px: k.width_px,
                height_px: k.height_px,
            });
        }
        let t = frame.odom_from_camera;
        let cam = t.translation;
        let cam_xy = DVec2::new(cam.x, cam.y);
        let Some(camera_cell) = self.geometry.cell_from_odom(cam_xy) else {
            return Err(self.geometry.off_map_error(cam_xy));
        };
        if !t.matrix3.is_finite() || !cam.z.is_finite() {
            return Err(self.geometry.off_map_error(cam_xy));
        }
        let stride = self.config.pixel_stride as usize;
        let (w_px, h_px) = (k.width_px as usize, k.height_px as usize);
        let rays = w_px.div_ceil(stride);
        if self.scratch.rays_for != Some((*k, self.config.pixel_stride)) {
            self.scratch.prepare_rays(k, self.config.pixel_stride);
        }
        self.scratch.obstacle_min_sq_m2.clear();
        self.scratch.obstacle_min_sq_m2.resize(rays, f32::INFINITY);
        self.scratch.reach_max_sq_m2.clear();
        self.scratch.reach_max_sq_m2.resize(rays, 0.0);

        // 1. Back-project sampled pixels: obstacles and per-ray reach. Per frame, each sampled
        // column's ray direction splits into a column term (`x_axis * ray_x`) and each row's
        // into a row term (`y_axis * ray_y + z_axis`); a pixel then costs a few f32 multiply-adds,
        // with no division, square root or branch, and the obstacle cells of a row are marked
        // in a second, scalar pass.
        let m = t.matrix3;
        let (ax, ay, az) = (m.x_axis, m.y_axis, m.z_axis);
        for ((ray_x, (cx, cy)), cz) in self
            .scratch
            .ray_x
            .iter()
            .zip(
                self.scratch
                    .col_x
                    .iter_mut()
                    .zip(self.scratch.col_y.iter_mut()),
            )
            .zip(self.scratch.col_z.iter_mut())
        {
            *cx = (ax.x * ray_x) as f32;
            *cy = (ax.y * ray_x) as f32;
            *cz = (ax.z * ray_x) as f32;
        }
        let max_depth = self.config.max_depth_m as f32;
        let no_return_m = (self.config.max_depth_m - 1e-3) as f32;
        let min_depth = self.config.min_depth_m as f32;
        let cam_z = cam.z as f32;
        let (h_lo, h_hi) = (
            self.config.obstacle_min_height_m as f32,
            self.config.obstacle_max_height_m as f32,
        );
        let inv_res = 1.0 / self.geometry.resolution_m;
        let origin = self.geometry.origin_in_odom_m;
        // The camera in grid coordinates (cells, fractional), f64 then f32.
        let cam_gx = ((cam.x - origin.x) * inv_res) as f32;
        let cam_gy = ((cam.y - origin.y) * inv_res) as f32;
        let inv_res = inv_res as f32;
        let (gw, gh) = (self.geometry.width_cells, self.geometry.height_cells);
        let (gw_f, gh_f) = (gw as f32, gh as f32);
        let data = depth.as_raw_m();
        let mut obstacle_rect: Option<CellRect> = None;
        self.scratch.above_cells.clear();
        self.scratch.above_cells.resize(rays, NO_CELL);
        for v in (0..h_px).step_by(stride) {
            let ry = (v as f64 + 0.5 - k.cy_px) / k.fy_px;
            let base = ay * ry + az;
            let (bx, by, bz) = (base.x as f32, base.y as f32, base.z as f32);
            let Some(row) = data.get(v * w_px..(v + 1) * w_px) else {
                continue;
            };
            let samples: &[f32] = if stride == 1 {
                row
            } else {
                self.scratch.row_samples.clear();
                self.scratch
                    .row_samples
                    .extend(row.iter().step_by(stride).copied());
                &self.scratch.row_samples
            };
            self.scratch.row_cells.clear();
            self.scratch.row_cells.resize(samples.len(), NO_CELL);
            let terms = RowTerms {
                base: [bx, by, bz],
                cam_z_m: cam_z,
                camera_cell: [cam_gx, cam_gy],
                inv_resolution: inv_res,
                min_depth_m: min_depth,
                max_depth_m: max_depth,
                no_return_m,
                obstacle_band_m: [h_lo, h_hi],
                grid_cells: [gw_f, gh_f],
            };
            backproject_row(
                &terms,
                samples,
                [
                    &self.scratch.col_x,
                    &self.scratch.col_y,
                    &self.scratch.col_z,
                ],
                &mut self.scratch.reach_max_sq_m2,
                &mut self.scratch.obstacle_min_sq_m2,
                &mut self.scratch.row_cells,
                &mut self.scratch.above_cells,
            );
            let mut last = NO_CELL;
            let cells = std::mem::take(&mut self.scratch.row_cells);
            // Most of a row marks nothing new (floor, or a wall column the row above marked):
            // skip such runs of pixels whole.
            const RUN: usize = 16;
            for run in cells.chunks(RUN) {
                if run.iter().all(|&i| i == NO_CELL) {
                    continue;
                }
                for &i in run {
                    if i == NO_CELL || i == last {
                        continue;
                    }
                    last = i;
                    let (cx, cy) = (i & 0xffff, i >> 16);
                    if self.mark_obstacle(cx as i64, cy as i64) {
                        let r = CellRect::of_cell(CellIndex::new(cx, cy));
                        obstacle_rect = Some(obstacle_rect.map_or(r, |a| a.union(&r)));
                    }
                }
            }
            self.scratch.row_cells = cells;
        }

        // 2. The view cone.
        let fwd3 = az;
        let right3 = ax;
        let forward = DVec2::new(fwd3.x, fwd3.y).normalize_or_zero();
        let right = DVec2::new(right3.x, right3.y).normalize_or_zero();
        let max_reveal = self.config.max_reveal_range_m as f32;
        let view = &mut self.view;
        view.frame_id = frame.frame_id;
        view.geometry = self.geometry;
        view.camera_in_odom_m = cam_xy;
        view.camera_cell = camera_cell;
        view.forward_in_odom = forward;
        view.right_in_odom = right;
        view.fx_px = k.fx_px;
        view.cx_px = k.cx_px;
        view.width_px = k.width_px;
        view.column_stride = stride as u32;
        view.ranges_m.clear();
        view.confidences.clear();
        let degenerate = forward == DVec2::ZERO || right == DVec2::ZERO;
        for (reach_sq, obstacle_sq) in self
            .scratch
            .reach_max_sq_m2
            .iter()
            .zip(self.scratch.obstacle_min_sq_m2.iter())
        {
            let range = if degenerate {
                0.0
            } else {
                reach_sq.min(*obstacle_sq).sqrt().min(max_reveal)
            };
            view.ranges_m.push(range);
        }
        view.confidences
            .extend_from_slice(&self.scratch.ray_confidences);
        view.update_visibility();
        self.has_view = true;

        // 3. Reveal visible cells, counting coverage.
        let flags = &mut self.flags;
        let coverage = &mut self.coverage;
        let mut newly = 0u64;
        self.view.for_each_visible_row(|y, cells| {
            for &i in cells {
                if let Some(f) = flags.get_mut(i as usize) {
                    newly += u64::from(*f & EXPLORED == 0);
                    *f |= EXPLORED;
                }
            }
            coverage.add_row(y, cells);
        });
        self.explored_cells += newly;
        self.coverage.finish_frame(frame.frame_id);

        // 4. The agent's own footprint is free and seen.
        let offsets = std::mem::take(&mut self.footprint_offsets);
        let (gw, gh) = (
            self.geometry.width_cells as i64,
            self.geometry.height_cells as i64,
        );
        for &(dx, dy) in &offsets {
            let (x, y) = (
                camera_cell.x as i64 + dx as i64,
                camera_cell.y as i64 + dy as i64,
            );
            if x >= 0 && y >= 0 && x < gw && y < gh {
                self.set_explored((y * gw + x) as usize);
            }
        }
        self.footprint_offsets = offsets;
        let foot = CellRect::of_cell(camera_cell).expanded(
            self.inflation_radius_cells.max(1),
            self.geometry.width_cells,
            self.geometry.height_cells,
        );

        // 5. Frontiers.
        let mut changed = self.view.rect.union(&foot);
        if let Some(r) = obstacle_rect {
            changed = changed.union(&r);
        }
        self.grow_explored_rect(changed);
        self.refresh_frontiers(changed);
        self.frames += 1;
        Ok(())
    }

    /// Recomputes frontier flags around `changed` and re-extracts the frontier segments.
    fn refresh_frontiers(&mut self, changed: CellRect) {
        let (gw, gh) = (self.geometry.width_cells, self.geometry.height_cells);
        let r = changed.expanded(self.inflation_radius_cells + 1, gw, gh);
        let w = gw as usize;
        let open = |f: u8| f & (EXPLORED | INFLATED) == 0;
        for y in r.y0..r.y1 {
            for x in r.x0..r.x1 {
                let i = y as usize * w + x as usize;
                let Some(&f) = self.flags.get(i) else {
                    continue;
                };
                let mut frontier = false;
                if f & EXPLORED != 0 && f & INFLATED == 0 {
                    let up = if y > 0 {
                        self.flags.get(i - w).copied()
                    } else {
                        None
                    };
                    let down = if y + 1 < gh {
                        self.flags.get(i + w).copied()
                    } else {
                        None
                    };
                    let left = if x > 0 {
                        self.flags.get(i - 1).copied()
                    } else {
                        None
                    };
                    let right = if x + 1 < gw {
                        self.flags.get(i + 1).copied()
                    } else {
                        None
                    };
                    frontier = [up, down, left, right]
                        .into_iter()
                        .any(|n| n.is_some_and(open));
                }
                if let Some(fm) = self.flags.get_mut(i) {
                    if frontier {
                        *fm |= FRONTIER;
                    } else {
                        *fm &= !FRONTIER;
                    }
                }
            }
        }
        let Some(explored) = self.explored_rect else {
            self.frontiers.clear();
            return;
        };
        let scan = explored.expanded(1, gw, gh);
        let min_cells =
            (self.config.min_frontier_length_m / self.geometry.resolution_m).ceil() as usize;
        let flags = &self.flags;
        self.scratch.extractor.extract(
            &self.geometry,
            scan,
            min_cells,
            |i| flags.get(i).is_some_and(|f| f & FRONTIER != 0),
            &mut self.frontiers,
        );
        self.drop_frontiers_of_small_pockets();
    }

    /// Drops the frontier segments that border only unexplored pockets smaller than
    /// `frontier_min_unexplored_area_m2`, clearing their cells' frontier flags.
    fn drop_frontiers_of_small_pockets(&mut self) {
        let res = self.geometry.resolution_m;
        let min_cells = (self.config.frontier_min_unexplored_area_m2 / (res * res)).ceil();
        if self.frontiers.is_empty() || min_cells.is_nan() || min_cells < 1.0 {
            return;
        }
        let min_cells = min_cells as usize;
        let (gw, gh) = (self.geometry.width_cells, self.geometry.height_cells);
        let w = gw as usize;
        self.scratch.pockets.begin(self.geometry.cell_count());
        let flags = &mut self.flags;
        let pockets = &mut self.scratch.pockets;
        self.frontiers.retain(|frontier| {
            let open = |j: usize| flags.get(j).is_some_and(|f| f & (EXPLORED | INFLATED) == 0);
            let borders_large = frontier.cells.iter().any(|c| {
                let i = c.y as usize * w + c.x as usize;
                let neighbours = [
                    (c.x > 0).then(|| i - 1),
                    (c.x + 1 < gw).then(|| i + 1),
                    (c.y > 0).then(|| i - w),
                    (c.y + 1 < gh).then(|| i + w),
                ];
                neighbours
                    .into_iter()
                    .flatten()
                    .any(|j| pockets.is_large(w, j, min_cells, open))
            });
            if !borders_large {
                for c in &frontier.cells {
                    if let Some(f) = flags.get_mut(c.y as usize * w + c.x as usize) {
                        *f &= !FRONTIER;
                    }
                }
            }
            borders_large
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::maps::synthetic::BoxScene;
    use glam::DVec2;
    use sain_types::Pose2;

    fn intrinsics() -> CameraIntrinsics {
        CameraIntrinsics::from_hfov(160, 120, 79f64.to_radians())
    }

    #[test]
    fn floor_small_is_the_floor_on_the_whole_grid_range() {
        let mut values = vec![
            0.0f32, 0.49999997, 0.5, 0.50000006, 1.0, 2.5, 3.5, 16_383.999,
        ];
        for k in [1u32, 2, 3, 1000, 2199, 16_383, (1 << 22) - 1] {
            let c = k as f32;
            values.extend([
                c,
                c.next_down(),
                c.next_up(),
                c + 0.5,
                (c + 0.5).next_down(),
            ]);
        }
        // A dense sweep of fractions across a few cells.
        values.extend((0..40_000).map(|i| i as f32 * 0.000_25));
        for x in values {
            assert_eq!(floor_small(x), x.floor() as i32, "x = {x}");
        }
    }

    #[test]
    fn a_map_of_too_many_cells_per_side_is_an_error() {
        let config = ObstacleMapConfig {
            resolution_m: 0.01,
            size_m: 1000.0,
            ..Default::default()
        };
        let err = config.validate().unwrap_err().to_string();
        assert!(err.contains("size_m") && err.contains("16384"), "{err}");
        assert!(ObstacleMap::new(config).is_err());
    }

    #[test]
    fn agent_radius_of_too_many_cells_is_an_error_not_an_overflow() {
        // A fine grid (valid for the geometry) with a large agent: the inflation disc had
        // ~49000 cells of radius, overflowing `dx * dx + dy * dy` in i32 (a debug panic).
        let config = ObstacleMapConfig {
            resolution_m: 1.0001e-4,
            size_m: 0.8,
            agent_radius_m: 4.9,
            ..ObstacleMapConfig::default()
        };
        assert!(matches!(
            ObstacleMap::new(config),
            Err(MapError::InvalidConfig {
                field: "agent_radius_m",
                ..
            })
        ));
        // The bound leaves ordinary radii alone.
        let ok = ObstacleMapConfig {
            agent_radius_m: 0.3,
            ..ObstacleMapConfig::default()
        };
        assert!(ObstacleMap::new(ok).is_ok());
    }

    fn integrate(map: &mut ObstacleMap, scene: &BoxScene, pose: Pose2, frame_id: u64) {
        let k = intrinsics();
        let t = pose.world_from_camera(1.25);
        let (depth, _) = scene.render(&k, &t, 10.0);
        map.integrate(&DepthFrame {
            depth_m: &depth,
            intrinsics: &k,
            odom_from_camera: &t,
            frame_id,
        })
        .unwrap();
    }

    fn small_map() -> ObstacleMap {
        ObstacleMap::new(ObstacleMapConfig {
            size_m: 30.0,
            pixel_stride: 1,
            ..Default::default()
        })
        .unwrap()
    }

    #[test]
    fn wall_at_known_distance_gives_obstacles_there() {
        let scene = BoxScene::room(-6.0, -6.0, 3.0, 6.0, 0.2, 2.5);
        let mut map = small_map();
        integrate(&mut map, &scene, Pose2::new(DVec2::ZERO, 0.0), 1);
        let g = *map.geometry();
        let mut obstacle_xs = Vec::new();
        for (i, f) in map.flags().iter().enumerate() {
            let p = g.odom_from_cell(g.cell_of_linear(i));
            if f & OBSTACLE != 0 {
                obstacle_xs.push(p.x);
            }
            if f & EXPLORED != 0 {
                // Nothing behind the wall is seen.
                assert!(p.x < 3.1, "explored cell behind the wall at {p}");
            }
        }
        assert!(obstacle_xs.len() > 20);
        for x in &obstacle_xs {
            assert!((x - 3.0).abs() <= 0.05, "obstacle at x = {x}");
        }
        // The floor in front of the wall is explored and navigable; the inflation band is not.
        let free = g.cell_from_odom(DVec2::new(2.0, 0.0)).unwrap();
        assert!(map.is_navigable(free));
        let near_wall = g.cell_from_odom(DVec2::new(2.93, 0.0)).unwrap();
        assert!(map.is_explored(near_wall) && !map.is_navigable(near_wall));
        // Behind the camera nothing is seen (apart from the footprint).
        assert!(!map.is_explored(g.cell_from_odom(DVec2::new(-1.0, 0.0)).unwrap()));
        assert!(map.explored_area_m2() > 3.0);
    }

    #[test]
    fn occluder_hides_what_is_behind_it() {
        let scene = BoxScene::room(-6.0, -6.0, 5.0, 6.0, 0.2, 2.5).with_box(
            glam::DVec3::new(2.0, -0.3, 0.0),
            glam::DVec3::new(2.4, 0.3, 1.0),
        );
        let mut map = small_map();
        integrate(&mut map, &scene, Pose2::new(DVec2::ZERO, 0.0), 1);
        let g = *map.geometry();
        assert!(map.is_obstacle(g.cell_from_odom(DVec2::new(2.0, 0.0)).unwrap()));
        assert!(!map.is_explored(g.cell_from_odom(DVec2::new(3.5, 0.0)).unwrap()));
        assert!(map.is_explored(g.cell_from_odom(DVec2::new(3.5, 2.0)).unwrap()));
    }

    #[test]
    fn frontiers_follow_the_unseen_and_close_when_all_is_seen() {
        let scene = BoxScene::room(-2.0, -2.0, 2.0, 2.0, 0.2, 2.5);
        let mut map = small_map();
        integrate(&mut map, &scene, Pose2::new(DVec2::ZERO, 0.0), 0);
        assert!(
            !map.frontiers().is_empty(),
            "a single view leaves the sides open"
        );
        let g = *map.geometry();
        for f in map.frontiers() {
            assert!(f.size_cells() >= 6);
            assert!(map.is_navigable(f.waypoint_cell));
            assert!(f.cells.contains(&f.waypoint_cell));
            assert_eq!(
                g.cell_from_odom(f.waypoint_in_odom_m),
                Some(f.waypoint_cell)
            );
        }
        for k in 1..12 {
            integrate(
                &mut map,
                &scene,
                Pose2::new(DVec2::ZERO, k as f64 * std::f64::consts::FRAC_PI_6),
                k,
            );
        }
        assert!(map.frontiers().is_empty(), "{:?}", map.frontiers().len());
        let area = map.explored_area_m2();
        assert!(
            area > 15.0 && area < 18.0,
            "explored {area} m2 of a 16 m2 room"
        );
        assert_eq!(map.coverage().frames().len(), 12);
    }

    #[test]
    fn open_space_at_max_range_is_revealed_up_to_it() {
        let scene = BoxScene::default();
        let mut map = small_map();
        integrate(&mut map, &scene, Pose2::new(DVec2::ZERO, 0.0), 0);
        let g = *map.geometry();
        assert!(map.is_navigable(g.cell_from_odom(DVec2::new(9.0, 0.0)).unwrap()));
        assert!(!map.is_explored(g.cell_from_odom(DVec2::new(12.0, 0.0)).unwrap()));
        assert!(map.flags().iter().all(|f| f & OBSTACLE == 0));
    }

    #[test]
    fn pose_off_the_map_is_an_error() {
        let mut map = small_map();
        let k = intrinsics();
        let depth = DepthImage::filled(k.width_px, k.height_px, 2.0);
        let t = Pose2::new(DVec2::new(40.0, 0.0), 0.0).world_from_camera(1.25);
        let err = map
            .integrate(&DepthFrame {
                depth_m: &depth,
                intrinsics: &k,
                odom_from_camera: &t,
                frame_id: 0,
            })
            .unwrap_err();
        assert!(matches!(err, MapError::PoseOffMap { .. }));
        assert!(err.to_string().contains("outside the map"));
        assert_eq!(map.explored_area_m2(), 0.0);
        let nan = Pose2::new(DVec2::new(f64::NAN, 0.0), 0.0).world_from_camera(1.25);
        assert!(map
            .integrate(&DepthFrame {
                depth_m: &depth,
                intrinsics: &k,
                odom_from_camera: &nan,
                frame_id: 0,
            })
            .is_err());
        let wrong = DepthImage::filled(10, 10, 2.0);
        let t = Pose2::new(DVec2::ZERO, 0.0).world_from_camera(1.25);
        assert!(matches!(
            map.integrate(&DepthFrame {
                depth_m: &wrong,
                intrinsics: &k,
                odom_from_camera: &t,
                frame_id: 0,
            }),
            Err(MapError::ImageSizeMismatch { .. })
        ));
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]
        #[test]
        fn obstacles_lie_on_walls_and_nothing_outside_is_seen(
            x in -2.5f64..2.5, y in -1.5f64..1.5, yaw in -3.2f64..3.2
        ) {
            // A 6 m x 4 m room; any pose inside it.
            let scene = BoxScene::room(-3.0, -2.0, 3.0, 2.0, 0.1, 2.5);
            let mut map = small_map();
            let k = CameraIntrinsics::from_hfov(80, 60, 79f64.to_radians());
            let t = Pose2::new(DVec2::new(x, y), yaw).world_from_camera(1.25);
            let (depth, _) = scene.render(&k, &t, 10.0);
            map.integrate(&DepthFrame { depth_m: &depth, intrinsics: &k, odom_from_camera: &t, frame_id: 0 })
                .unwrap();
            let g = *map.geometry();
            let mut obstacles = 0;
            for (i, f) in map.flags().iter().enumerate() {
                let p = g.odom_from_cell(g.cell_of_linear(i));
                if f & EXPLORED != 0 {
                    proptest::prop_assert!(p.x.abs() < 3.1 && p.y.abs() < 2.1, "seen outside at {}", p);
                }
                if f & OBSTACLE != 0 {
                    obstacles += 1;
                    let to_wall = (3.0 - p.x.abs()).min(2.0 - p.y.abs());
                    proptest::prop_assert!(to_wall.abs() < 0.06, "obstacle {} m from the walls", to_wall);
                }
                if f & FRONTIER != 0 {
                    proptest::prop_assert!(f & EXPLORED != 0 && f & INFLATED == 0);
                }
            }
            proptest::prop_assert!(obstacles > 10);
        }
    }

    /// A walled 3 m square of explored floor with an unexplored square hole of `hole_cells`
    /// cells a side in its middle.
    fn walled_square_with_hole(hole_cells: u32, min_area_m2: f64) -> ObstacleMap {
        let mut map = ObstacleMap::new(ObstacleMapConfig {
            size_m: 10.0,
            frontier_min_unexplored_area_m2: min_area_m2,
            ..Default::default()
        })
        .unwrap();
        let (lo, hi) = (70u32, 130u32);
        let (h0, h1) = (100 - hole_cells / 2, 100 - hole_cells / 2 + hole_cells);
        let mut free = Vec::new();
        let mut wall = Vec::new();
        for y in lo..=hi {
            for x in lo..=hi {
                let c = CellIndex::new(x, y);
                if x == lo || x == hi || y == lo || y == hi {
                    wall.push(c);
                } else if !(h0..h1).contains(&x) || !(h0..h1).contains(&y) {
                    free.push(c);
                }
            }
        }
        map.paint(wall, true);
        map.paint(free, false);
        map
    }

    #[test]
    fn pockets_below_the_area_threshold_give_no_frontier() {
        // 10 x 10 cells = 0.25 m^2 < 1.5 m^2: no frontier.
        let small = walled_square_with_hole(10, 1.5);
        assert!(small.frontiers().is_empty(), "{:?}", small.frontiers());
        assert!(small.flags().iter().all(|f| f & FRONTIER == 0));
        // The same pocket with the threshold off: one frontier around it.
        let kept = walled_square_with_hole(10, 0.0);
        assert_eq!(kept.frontiers().len(), 1);
        // 30 x 30 cells = 2.25 m^2 >= 1.5 m^2: one frontier.
        let large = walled_square_with_hole(30, 1.5);
        assert_eq!(large.frontiers().len(), 1);
        let f = &large.frontiers()[0];
        assert!(f.size_cells() >= 4 * 30, "{}", f.size_cells());
        // Just below and at the threshold: 24 x 24 = 1.44 m^2 drops, 25 x 25 = 1.5625 m^2 stays.
        assert!(walled_square_with_hole(24, 1.5).frontiers().is_empty());
        assert_eq!(walled_square_with_hole(25, 1.5).frontiers().len(), 1);
    }

    /// Intersection over union of the cells with `flag` in two maps of one grid.
    fn iou(a: &ObstacleMap, b: &ObstacleMap, flag: u8) -> f64 {
        let (mut both, mut either) = (0u64, 0u64);
        for (x, y) in a.flags().iter().zip(b.flags()) {
            both += u64::from(x & flag != 0 && y & flag != 0);
            either += u64::from(x & flag != 0 || y & flag != 0);
        }
        both as f64 / either.max(1) as f64
    }

    #[test]
    fn coarser_strides_stay_close_to_every_pixel() {
        // A furnished 8 m x 6 m room seen from a walk of 12 poses at 320x240.
        let scene = BoxScene::room(-4.0, -3.0, 4.0, 3.0, 0.1, 2.5)
            .with_box(
                glam::DVec3::new(1.0, -1.0, 0.0),
                glam::DVec3::new(1.8, -0.4, 0.75),
            )
            .with_box(
                glam::DVec3::new(-2.5, 1.5, 0.0),
                glam::DVec3::new(-1.9, 2.4, 0.45),
            )
            .with_box(
                glam::DVec3::new(-0.3, -2.9, 0.0),
                glam::DVec3::new(0.5, -2.5, 1.9),
            );
        let k = CameraIntrinsics::from_hfov(320, 240, 79f64.to_radians());
        let map_at = |stride: u32| {
            let mut map = ObstacleMap::new(ObstacleMapConfig {
                size_m: 20.0,
                pixel_stride: stride,
                ..Default::default()
            })
            .unwrap();
            for n in 0..12 {
                let a = n as f64 * std::f64::consts::TAU / 12.0;
                let pose = Pose2::new(DVec2::new(-1.0 + 0.2 * n as f64, 0.5 * a.sin()), a);
                let t = pose.world_from_camera(1.25);
                let (depth, _) = scene.render(&k, &t, 10.0);
                map.integrate(&DepthFrame {
                    depth_m: &depth,
                    intrinsics: &k,
                    odom_from_camera: &t,
                    frame_id: n,
                })
                .unwrap();
            }
            map
        };
        let full = map_at(1);
        let mut last = (1.0, 1.0);
        // Measured: stride 2 obstacle IoU 0.890, explored 0.998; stride 4: 0.699, 0.985.
        for (stride, min_obstacle_iou, min_explored_iou) in [(2, 0.85, 0.99), (4, 0.65, 0.97)] {
            let map = map_at(stride);
            let (o, e) = (iou(&map, &full, OBSTACLE), iou(&map, &full, EXPLORED));
            assert!(o >= min_obstacle_iou, "stride {stride}: obstacle IoU {o}");
            assert!(e >= min_explored_iou, "stride {stride}: explored IoU {e}");
            assert!(
                o <= last.0 + 1e-9 && e <= last.1 + 1e-9,
                "stride {stride}: {o} {e}"
            );
            last = (o, e);
        }
    }

    #[test]
    fn pocket_area_out_of_range_is_rejected() {
        for bad in [-1.0, f64::NAN, 1e9] {
            let c = ObstacleMapConfig {
                frontier_min_unexplored_area_m2: bad,
                ..Default::default()
            };
            assert!(matches!(
                c.validate(),
                Err(MapError::InvalidConfig {
                    field: "frontier_min_unexplored_area_m2",
                    ..
                })
            ));
        }
    }

    #[test]
    fn default_map_fits_a_50_m_house_from_any_start() {
        let map = ObstacleMap::new(ObstacleMapConfig::default()).unwrap();
        let g = map.geometry();
        for p in [
            DVec2::new(-50.0, -50.0),
            DVec2::new(50.0, 50.0),
            DVec2::new(-50.0, 49.0),
        ] {
            assert!(g.cell_from_odom(p).is_some(), "{p}");
        }
    }
}
