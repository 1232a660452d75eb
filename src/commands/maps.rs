//! `sain maps`: rebuilds every map from a folder of frames and draws them.
//!
//! Reads a frames folder (see `frames_folder`) and drives the agent's map pipeline
//! ([`sain_core::maps::AgentMaps`], with the `[agent]` configuration's map settings): every
//! frame goes into the obstacle and explored map with its frontiers, the value map V and the
//! object map O; the graph map G and the room map R are refreshed every few frames and at the
//! end. Writes PNG drawings, `.npy` grids and a `maps.json` summary with the median time per
//! map and per refresh and, for every grid, its origin, cell size and shape in the odometry
//! frame.

use std::fs;
use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{bail, Context, Result};
use glam::DVec2;
use sain_core::agent::config::MapsConfig;
use sain_core::maps::obstacle::cell_flags;
use sain_core::maps::{AgentMaps, MapTimings};
use sain_core::{
    CellIndex, DepthFrame, Detection, Grid, GridGeometry, NodeKind, ObjectMap, ObstacleMap,
    ObstacleMapConfig, RoomMap, TopologicalGraph, ValueMap,
};
use serde::Serialize;

use crate::canvas::{heat, id_colour, Canvas};
use crate::frames_folder::{f32_bytes, npy, FramesFolder};

/// Where each frame's image-text score for the value map comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ScoreSource {
    /// The same score (0.5) for every frame: the value map then shows confidence coverage.
    Constant,
    /// Mean brightness of the RGB frame in [0, 1]: a stand-in until a matcher is plugged in.
    Brightness,
}

/// Arguments of `sain maps`.
#[derive(Debug, Clone, clap::Args)]
pub struct MapsArgs {
    /// Folder of frames (as written by `sain frames`).
    #[arg(long)]
    pub frames: PathBuf,
    /// Output folder for PNGs, .npy grids and maps.json (created if needed).
    #[arg(long)]
    pub out: PathBuf,
    /// Refresh the graph and room maps every N frames (0 = only at the end); default: the
    /// agent's `maps.refresh_every_steps`.
    #[arg(long)]
    pub refresh_every: Option<usize>,
    /// Source of the per-frame value score.
    #[arg(long, value_enum, default_value_t = ScoreSource::Brightness)]
    pub score: ScoreSource,
    /// JSON array with one score per frame (in folder order); overrides --score.
    #[arg(long)]
    pub scores: Option<PathBuf>,
    /// Use only the first N frames.
    #[arg(long)]
    pub limit: Option<usize>,
}

#[derive(Serialize)]
struct FrontierSummary {
    waypoint_m: [f64; 2],
    size_cells: usize,
    s_val: f32,
}

#[derive(Serialize)]
struct RoomSummary {
    id: u32,
    area_m2: f64,
    peak_m: [f64; 2],
    representative_frame_id: Option<u64>,
    frontier_count: usize,
    adjacent: Vec<u32>,
}

#[derive(Serialize)]
struct ObjectSummary {
    id: u32,
    category: String,
    points: usize,
    centroid_m: [f64; 3],
    frames_seen: Vec<u64>,
    best_view_frame_id: u64,
    closest_distance_m: f64,
}

/// Median wall time per map, milliseconds.
#[derive(Serialize)]
struct FrameMedians {
    /// Frames timed.
    count: usize,
    /// Obstacle and explored map with frontiers.
    obstacle_ms: f64,
    /// Value map.
    value_ms: f64,
    /// Object map (every detection of the frame).
    object_ms: f64,
    /// The three together.
    total_ms: f64,
}

/// Median wall time per refresh, milliseconds.
#[derive(Serialize)]
struct RefreshMedians {
    /// Refreshes timed.
    count: usize,
    /// Graph map.
    graph_ms: f64,
    /// Room map.
    room_ms: f64,
    /// Both.
    total_ms: f64,
}

/// Where an exported grid lies in the odometry frame.
#[derive(Serialize)]
struct GridPlacement {
    /// File name in the output folder.
    file: &'static str,
    /// Odometry position of the grid's corner with the smallest x and y, metres.
    origin_in_odom_m: [f64; 2],
    /// Side of one cell, metres.
    cell_size_m: f64,
    /// Array shape `[rows, columns]`; row 0 is the largest y (the PNGs' top), column 0 the
    /// smallest x.
    shape: [u32; 2],
}

#[derive(Serialize)]
struct Summary {
    frames: usize,
    explored_area_m2: f64,
    median_frame_ms: FrameMedians,
    median_refresh_ms: RefreshMedians,
    leaf_nodes: usize,
    branch_nodes: usize,
    path_nodes: usize,
    edges: usize,
    frontiers: Vec<FrontierSummary>,
    rooms: Vec<RoomSummary>,
    objects: Vec<ObjectSummary>,
    grids: Vec<GridPlacement>,
}

/// The median of `times` (the upper one of an even count), milliseconds; 0 when empty.
fn median_ms(times: impl Iterator<Item = Duration>) -> f64 {
    let mut ms: Vec<f64> = times.map(|d| d.as_secs_f64() * 1e3).collect();
    if ms.is_empty() {
        return 0.0;
    }
    ms.sort_by(|a, b| a.total_cmp(b));
    ms[ms.len() / 2]
}

fn frame_medians(frames: &[MapTimings]) -> FrameMedians {
    FrameMedians {
        count: frames.len(),
        obstacle_ms: median_ms(frames.iter().map(|t| t.obstacle)),
        value_ms: median_ms(frames.iter().map(|t| t.value)),
        object_ms: median_ms(frames.iter().map(|t| t.object)),
        total_ms: median_ms(frames.iter().map(MapTimings::total)),
    }
}

fn refresh_medians(refreshes: &[MapTimings]) -> RefreshMedians {
    RefreshMedians {
        count: refreshes.len(),
        graph_ms: median_ms(refreshes.iter().map(|t| t.graph)),
        room_ms: median_ms(refreshes.iter().map(|t| t.room)),
        total_ms: median_ms(refreshes.iter().map(MapTimings::total)),
    }
}

/// Runs `sain maps` with the agent's map settings `maps` (the folder's depth range replaces
/// the depth limits: they describe the camera that took the frames).
pub fn run(args: &MapsArgs, maps_config: &MapsConfig) -> Result<()> {
    let folder = FramesFolder::open(&args.frames)?;
    let mut indices = folder.indices().to_vec();
    if let Some(n) = args.limit {
        indices.truncate(n);
    }
    let scores: Option<Vec<f32>> = match &args.scores {
        Some(p) => {
            let text = crate::config::read_bounded_text(
                p,
                crate::frames_folder::MAX_FRAME_META_BYTES,
                "MAX_FRAME_META_BYTES",
            )?;
            let v: Vec<f32> = serde_json::from_str(&text).with_context(|| {
                format!("parsing {} (expected a JSON array of numbers)", p.display())
            })?;
            if v.len() < indices.len() {
                bail!(
                    "{} holds {} scores for {} frames",
                    p.display(),
                    v.len(),
                    indices.len()
                );
            }
            Some(v)
        }
        None => None,
    };
    let first = folder.read(*indices.first().context("no frames")?)?;
    let obstacle_config = ObstacleMapConfig {
        min_depth_m: first.meta.depth_min_m.max(0.01),
        max_depth_m: first.meta.depth_max_m,
        max_reveal_range_m: first.meta.depth_max_m,
        ..maps_config.obstacle
    };
    let mut object_config = maps_config.object;
    object_config.max_depth_m = first.meta.depth_max_m;
    let mut maps = AgentMaps::new(
        obstacle_config,
        object_config,
        maps_config.graph,
        maps_config.room,
    )
    .context("building the maps")?;
    let refresh_every = args
        .refresh_every
        .unwrap_or(maps_config.refresh_every_steps as usize);
    let mut frame_timings = Vec::new();
    let mut refresh_timings = Vec::new();
    let mut trajectory = Vec::new();
    for (k, &index) in indices.iter().enumerate() {
        let frame = folder.read(index)?;
        let t = frame.meta.odom_from_camera()?;
        let score = match (&scores, args.score) {
            (Some(v), _) => v.get(k).copied().unwrap_or(0.0),
            (None, ScoreSource::Constant) => 0.5,
            (None, ScoreSource::Brightness) => {
                let raw = frame.rgb.as_raw();
                let sum: f64 = raw.iter().map(|&b| b as f64).sum();
                (sum / (raw.len().max(1) as f64 * 255.0)) as f32
            }
        };
        let mut timings = maps
            .integrate_frame(
                &DepthFrame {
                    depth_m: &frame.depth_m,
                    intrinsics: &frame.meta.intrinsics,
                    odom_from_camera: &t,
                    frame_id: frame.meta.frame_id,
                },
                Some(score),
            )
            .with_context(|| format!("integrating frame {index:06}"))?;
        for (category, mask) in &frame.detections {
            let (_, took) = maps.integrate_detection(&Detection {
                mask,
                depth_m: &frame.depth_m,
                intrinsics: &frame.meta.intrinsics,
                odom_from_camera: &t,
                category,
                frame_id: frame.meta.frame_id,
            })?;
            timings.object += took;
        }
        frame_timings.push(timings);
        trajectory.push(DVec2::new(t.translation.x, t.translation.y));
        if refresh_every > 0 && (k + 1) % refresh_every == 0 {
            refresh_timings.extend(maps.refresh_structure()?);
        }
    }
    refresh_timings.extend(maps.refresh_structure()?);

    fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let AgentMaps {
        obstacles,
        value,
        objects,
        graph,
        rooms,
        ..
    } = maps;
    let (gw, gh) = (
        obstacles.geometry().width_cells,
        obstacles.geometry().height_cells,
    );
    let window = obstacles
        .explored_rect()
        .map(|r| r.expanded(10, gw, gh))
        .context("nothing was explored")?;
    let wg = obstacles.geometry().window(&window)?;
    let maps = Maps {
        obstacles: &obstacles,
        value: &value,
        graph: graph.as_ref(),
        rooms: &rooms,
        objects: &objects,
    };
    draw_all(&args.out, &maps, &wg, &trajectory)?;
    let grids = write_grids(&args.out, &maps, &wg)?;

    let summary = Summary {
        frames: indices.len(),
        explored_area_m2: obstacles.explored_area_m2(),
        median_frame_ms: frame_medians(&frame_timings),
        median_refresh_ms: refresh_medians(&refresh_timings),
        leaf_nodes: graph.as_ref().map_or(0, |g| g.count(NodeKind::Leaf)),
        branch_nodes: graph.as_ref().map_or(0, |g| g.count(NodeKind::Branch)),
        path_nodes: graph.as_ref().map_or(0, |g| g.count(NodeKind::Path)),
        edges: graph.as_ref().map_or(0, |g| g.edges().len()),
        frontiers: obstacles
            .frontiers()
            .iter()
            .map(|f| FrontierSummary {
                waypoint_m: f.waypoint_in_odom_m.to_array(),
                size_cells: f.size_cells(),
                s_val: value.frontier_value(f, maps_config.frontier_radius_m),
            })
            .collect(),
        rooms: rooms
            .rooms()
            .iter()
            .map(|r| RoomSummary {
                id: r.id.0,
                area_m2: r.area_m2,
                peak_m: r.peak_in_odom_m.to_array(),
                representative_frame_id: r.representative_view.map(|v| v.0),
                frontier_count: r.frontier_count,
                adjacent: r.adjacent.iter().map(|a| a.0).collect(),
            })
            .collect(),
        objects: objects
            .candidates()
            .iter()
            .map(|c| ObjectSummary {
                id: c.id.0,
                category: c.category.clone(),
                points: c.points_in_odom_m.len(),
                centroid_m: c.centroid_in_odom_m.to_array(),
                frames_seen: c.history.frames_seen.clone(),
                best_view_frame_id: c.history.best_view_frame_id,
                closest_distance_m: c.history.closest_distance_m,
            })
            .collect(),
        grids,
    };
    let json_path = args.out.join("maps.json");
    fs::write(&json_path, serde_json::to_string_pretty(&summary)?)
        .with_context(|| format!("writing {}", json_path.display()))?;
    outln!(
        "{} frames: explored {:.1} m2, {} frontiers, graph {} leaf / {} branch / {} path nodes, {} rooms, {} objects",
        summary.frames,
        summary.explored_area_m2,
        summary.frontiers.len(),
        summary.leaf_nodes,
        summary.branch_nodes,
        summary.path_nodes,
        summary.rooms.len(),
        summary.objects.len()
    );
    let (f, r) = (&summary.median_frame_ms, &summary.median_refresh_ms);
    outln!(
        "median per frame ({} frames): obstacle + explored + frontiers {:.3} ms, value {:.3} ms, objects {:.3} ms, all {:.3} ms",
        f.count, f.obstacle_ms, f.value_ms, f.object_ms, f.total_ms
    );
    outln!(
        "median per refresh ({} refreshes): graph {:.3} ms, rooms {:.3} ms, both {:.3} ms",
        r.count,
        r.graph_ms,
        r.room_ms,
        r.total_ms
    );
    outln!("wrote {}", args.out.display());
    Ok(())
}

/// All maps, for drawing.
struct Maps<'a> {
    obstacles: &'a ObstacleMap,
    value: &'a ValueMap,
    graph: Option<&'a TopologicalGraph>,
    rooms: &'a RoomMap,
    objects: &'a ObjectMap,
}

fn base_colour(obstacles: &ObstacleMap, p: DVec2) -> [u8; 3] {
    let Some(cell) = obstacles.geometry().cell_from_odom(p) else {
        return [40, 40, 40];
    };
    let f = obstacles.flags_at(cell).unwrap_or(0);
    if f & cell_flags::OBSTACLE != 0 {
        [0, 0, 0]
    } else if f & cell_flags::EXPLORED == 0 {
        [40, 40, 40]
    } else if f & cell_flags::INFLATED != 0 {
        [150, 150, 150]
    } else {
        [225, 225, 225]
    }
}

fn draw_all(out: &Path, maps: &Maps<'_>, wg: &GridGeometry, trajectory: &[DVec2]) -> Result<()> {
    let obstacles = maps.obstacles;
    // Obstacle / explored / frontiers.
    let mut c = Canvas::new(*wg);
    c.fill(|p| base_colour(obstacles, p));
    for f in obstacles.frontiers() {
        for cell in &f.cells {
            c.dot(obstacles.geometry().odom_from_cell(*cell), 0, [220, 30, 30]);
        }
    }
    for p in trajectory {
        c.dot(*p, 1, [255, 160, 0]);
    }
    for f in obstacles.frontiers() {
        c.dot(f.waypoint_in_odom_m, 2, [30, 60, 230]);
    }
    c.save(&out.join("obstacle.png"))?;

    // Value map: heat over seen cells, scaled to the observed range.
    let value = maps.value;
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for (v, conf) in value.values().iter().zip(value.confidences()) {
        if *conf > 0.0 {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
    }
    let span = if hi > lo { hi - lo } else { 1.0 };
    let mut c = Canvas::new(*wg);
    c.fill(|p| {
        let Some(cell) = value.geometry().cell_from_odom(p) else {
            return [40, 40, 40];
        };
        if obstacles.is_obstacle(cell) {
            return [0, 0, 0];
        }
        match (value.value(cell), value.confidence(cell)) {
            (Some(v), Some(conf)) if conf > 0.0 => heat((v - lo) / span),
            _ => [40, 40, 40],
        }
    });
    c.save(&out.join("value.png"))?;

    // Graph: skeleton, edges, nodes.
    let mut c = Canvas::new(*wg);
    c.fill(|p| base_colour(obstacles, p));
    if let Some(g) = maps.graph {
        let sk = g.skeleton();
        for py in 0..c.height() {
            for px in 0..c.width() {
                let p = c.odom_of_pixel(px, py);
                if sk.at_odom(p) == Some(&true) {
                    c.set_pixel(px as i64, py as i64, [120, 120, 120]);
                }
            }
        }
        for e in g.edges() {
            for cell in &e.cells {
                c.dot(g.geometry().odom_from_cell(*cell), 0, [40, 90, 220]);
            }
        }
        for n in g.nodes() {
            let colour = match n.kind {
                NodeKind::Leaf => [20, 170, 40],
                NodeKind::Branch => [220, 20, 20],
                NodeKind::Path => [250, 160, 0],
            };
            c.dot(n.position_in_odom_m, 2, colour);
        }
    }
    c.save(&out.join("graph.png"))?;

    // Rooms.
    let rooms = maps.rooms;
    let mut c = Canvas::new(*wg);
    c.fill(|p| match rooms.room_at(p) {
        Some(id) => id_colour(id.0),
        None => base_colour(obstacles, p).map(|v| v / 3),
    });
    for r in rooms.rooms() {
        c.dot(r.peak_in_odom_m, 2, [255, 255, 255]);
    }
    c.save(&out.join("rooms.png"))?;

    // Objects: points top-down over the obstacle map.
    let mut c = Canvas::new(*wg);
    c.fill(|p| base_colour(obstacles, p));
    for o in maps.objects.candidates() {
        let colour = id_colour(o.id.0);
        for q in &o.points_in_odom_m {
            c.dot(q.truncate(), 0, colour);
        }
        c.dot(o.centroid_in_odom_m.truncate(), 2, [255, 0, 255]);
    }
    c.save(&out.join("objects.png"))
}

/// Row-major values of a grid with rows flipped, so that `+y` is up like the PNGs.
fn flipped<T: Copy>(grid: &Grid<T>) -> Vec<T> {
    let w = grid.width_cells() as usize;
    grid.as_slice()
        .chunks(w.max(1))
        .rev()
        .flatten()
        .copied()
        .collect()
}

/// A grid over `wg` sampled from a function of odometry position.
fn window_of<T>(wg: &GridGeometry, f: impl Fn(DVec2) -> T) -> Result<Grid<T>> {
    let mut data = Vec::with_capacity(wg.cell_count());
    for y in 0..wg.height_cells {
        for x in 0..wg.width_cells {
            data.push(f(wg.odom_from_cell(CellIndex::new(x, y))));
        }
    }
    Ok(Grid::from_raw(*wg, data)?)
}

/// Writes the `.npy` grids of the window `wg` and says where each lies.
fn write_grids(out: &Path, maps: &Maps<'_>, wg: &GridGeometry) -> Result<Vec<GridPlacement>> {
    let (obstacles, value) = (maps.obstacles, maps.value);
    let placed = |file| GridPlacement {
        file,
        origin_in_odom_m: wg.origin_in_odom_m.to_array(),
        cell_size_m: wg.resolution_m,
        shape: [wg.height_cells, wg.width_cells],
    };
    let mut grids = vec![
        placed("obstacle_flags.npy"),
        placed("value.npy"),
        placed("value_confidence.npy"),
        placed("rooms.npy"),
    ];
    let shape = [wg.height_cells as usize, wg.width_cells as usize];
    let flags = window_of(wg, |p| {
        obstacles
            .geometry()
            .cell_from_odom(p)
            .and_then(|c| obstacles.flags_at(c))
            .unwrap_or(0)
    })?;
    npy::write(
        &out.join("obstacle_flags.npy"),
        &shape,
        npy::Dtype::U8,
        &flipped(&flags),
    )?;
    let cell = |p: DVec2| value.geometry().cell_from_odom(p);
    let v = window_of(wg, |p| cell(p).and_then(|c| value.value(c)).unwrap_or(0.0))?;
    npy::write(
        &out.join("value.npy"),
        &shape,
        npy::Dtype::F32,
        &f32_bytes(&flipped(&v)),
    )?;
    let conf = window_of(wg, |p| {
        cell(p).and_then(|c| value.confidence(c)).unwrap_or(0.0)
    })?;
    let conf_bytes = f32_bytes(&flipped(&conf));
    npy::write(
        &out.join("value_confidence.npy"),
        &shape,
        npy::Dtype::F32,
        &conf_bytes,
    )?;
    let r = window_of(wg, |p| maps.rooms.room_at(p).map_or(0u32, |id| id.0))?;
    let bytes: Vec<u8> = flipped(&r).iter().flat_map(|v| v.to_le_bytes()).collect();
    npy::write(&out.join("rooms.npy"), &shape, npy::Dtype::U32, &bytes)?;
    if let Some(g) = maps.graph {
        let sk = window_of(wg, |p| u8::from(g.skeleton().at_odom(p) == Some(&true)))?;
        npy::write(
            &out.join("skeleton.npy"),
            &shape,
            npy::Dtype::U8,
            &flipped(&sk),
        )?;
        grids.push(placed("skeleton.npy"));
    }
    Ok(grids)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frames_folder::FramesWriter;
    use glam::DVec3;
    use sain_core::maps::synthetic::{BoxScene, Hit};
    use sain_types::{CameraIntrinsics, Observation, Pose2, RgbImage};

    #[test]
    fn maps_are_rebuilt_from_a_written_folder() {
        let dir = tempfile::tempdir().unwrap();
        let frames = dir.path().join("frames");
        let out = dir.path().join("maps");
        // Two 4 m rooms joined by a door, with a box in the first.
        let scene = BoxScene::room(0.0, -2.0, 8.2, 2.0, 0.1, 2.5)
            .with_box(DVec3::new(4.0, -2.0, 0.0), DVec3::new(4.2, -0.45, 2.5))
            .with_box(DVec3::new(4.0, 0.45, 0.0), DVec3::new(4.2, 2.0, 2.5))
            .with_box(DVec3::new(2.5, 1.0, 0.0), DVec3::new(3.0, 1.5, 0.6));
        let k = CameraIntrinsics::from_hfov(160, 120, 79f64.to_radians());
        let mut writer = FramesWriter::create(&frames, 0.0, 10.0).unwrap();
        let mut frame_id = 0;
        for (x, y) in [(1.0, 0.0), (6.0, 0.0)] {
            for step in 0..12 {
                let pose = Pose2::new(DVec2::new(x, y), step as f64 * std::f64::consts::TAU / 12.0);
                let t = pose.world_from_camera(1.25);
                let (depth, hits) = scene.render(&k, &t, 10.0);
                let mask: Vec<bool> = hits.iter().map(|h| *h == Hit::Box(6)).collect();
                let detections = if mask.iter().any(|&m| m) {
                    vec![("box".to_string(), mask)]
                } else {
                    vec![]
                };
                let obs = Observation {
                    rgb: RgbImage::new(k.width_px, k.height_px),
                    depth_m: depth,
                    intrinsics: k,
                    odom_pose: pose,
                    odom_from_camera: t,
                    answer: None,
                    step_index: frame_id as u32,
                    frame_id,
                };
                writer.write(&obs, &detections).unwrap();
                frame_id += 1;
            }
        }
        let args = MapsArgs {
            frames: frames.clone(),
            out: out.clone(),
            refresh_every: Some(8),
            score: ScoreSource::Constant,
            scores: None,
            limit: None,
        };
        let mut config = MapsConfig::default();
        config.obstacle.size_m = 40.0;
        config.obstacle.pixel_stride = 1;
        run(&args, &config).unwrap();
        for name in [
            "obstacle.png",
            "value.png",
            "graph.png",
            "rooms.png",
            "objects.png",
            "obstacle_flags.npy",
            "value.npy",
            "value_confidence.npy",
            "rooms.npy",
            "skeleton.npy",
        ] {
            assert!(out.join(name).is_file(), "{name} missing");
        }
        let summary: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(out.join("maps.json")).unwrap()).unwrap();
        assert_eq!(summary["frames"], 24);
        assert_eq!(summary["rooms"].as_array().unwrap().len(), 2, "{summary}");
        assert_eq!(summary["objects"].as_array().unwrap().len(), 1, "{summary}");
        let area = summary["explored_area_m2"].as_f64().unwrap();
        assert!(area > 25.0 && area < 34.0, "explored {area} m2 of 32.8 m2");
        let (shape, value) = npy::read_f32(&out.join("value.npy")).unwrap();
        assert_eq!(shape.len(), 2);
        // Every grid says where it lies: the shape of its file, the configured cell size,
        // an origin whose window holds the first pose (the odometry origin).
        let grids = summary["grids"].as_array().unwrap();
        assert_eq!(grids.len(), 5, "{summary}");
        for g in grids {
            let shape_json: Vec<usize> = g["shape"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_u64().unwrap() as usize)
                .collect();
            assert_eq!(shape_json, shape, "{g}");
            assert_eq!(g["cell_size_m"].as_f64(), Some(0.05));
            let origin = g["origin_in_odom_m"].as_array().unwrap();
            let (x0, y0) = (origin[0].as_f64().unwrap(), origin[1].as_f64().unwrap());
            let (w, h) = (shape[1] as f64 * 0.05, shape[0] as f64 * 0.05);
            assert!(x0 < 1.0 && x0 + w > 6.0 && y0 < 0.0 && y0 + h > 0.0, "{g}");
        }
        // Medians per map and per refresh: 24 frames, refreshes after frames 8, 16, 24 and
        // at the end.
        let f = &summary["median_frame_ms"];
        assert_eq!(f["count"], 24);
        assert!(f["obstacle_ms"].as_f64().unwrap() > 0.0, "{f}");
        assert!(f["total_ms"].as_f64().unwrap() >= f["obstacle_ms"].as_f64().unwrap());
        let r = &summary["median_refresh_ms"];
        assert_eq!(r["count"], 4, "{r}");
        assert!(r["graph_ms"].as_f64().unwrap() > 0.0, "{r}");
        assert!(value.iter().any(|&v| (v - 0.5).abs() < 1e-6));
        // A folder without frames is a clear error.
        let empty = dir.path().join("empty");
        fs::create_dir_all(&empty).unwrap();
        let err = run(
            &MapsArgs {
                frames: empty,
                ..args
            },
            &config,
        )
        .unwrap_err();
        assert!(err.to_string().contains("no frames"), "{err}");
    }
}
