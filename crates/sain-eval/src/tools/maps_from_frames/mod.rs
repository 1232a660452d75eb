//! Every SAIN map rebuilt from a folder of frames (`sain maps`).
//!
//! Reads a [frames folder](crate::tools::frames_folder) and drives the agent's map pipeline
//! ([`sain_core::maps::MapSet`], with the `[agent]` configuration's map settings): every
//! frame goes into the obstacle and explored map with its frontiers, the value map V and the
//! object map O; the graph map G and the room map R are refreshed every few frames and at the
//! end. Writes PNG drawings, `.npy` grids and a `maps.json` summary ([`MapsSummary`]) with
//! the median time per map and per refresh and, for every grid, its origin, cell size and
//! shape in the odometry frame.

mod drawing;
mod grids;

pub use grids::GridPlacement;

use std::fs;
use std::path::{Path, PathBuf};
use std::time::Duration;

use glam::DVec2;
use sain_core::agent::config::MapsConfig;
use sain_core::maps::{MapError, MapSet, MapTimings};
use sain_core::{
    DepthFrame, Detection, NodeKind, ObjectMap, ObstacleMap, ObstacleMapConfig, RoomMap,
    TopologicalGraph, ValueMap,
};
use serde::Serialize;
use thiserror::Error;

use crate::tools::frames_folder::{FramesFolder, FramesFolderError};
use crate::tools::npy::NpyError;

/// The summary file written beside the maps.
pub const MAPS_SUMMARY_FILE: &str = "maps.json";

/// Why the maps could not be rebuilt or written.
#[derive(Debug, Error)]
pub enum MapsFromFramesError {
    /// A frame could not be read.
    #[error(transparent)]
    Frames(#[from] FramesFolderError),
    /// No frame was selected.
    #[error("no frames")]
    NoFrames,
    /// The maps could not be set up.
    #[error("building the maps: {0}")]
    Build(#[source] MapError),
    /// A frame could not be integrated.
    #[error("integrating frame {index:06}: {source}")]
    Integrate {
        /// The frame's index in the folder.
        index: u32,
        /// The cause.
        source: MapError,
    },
    /// A map step failed.
    #[error(transparent)]
    Map(#[from] MapError),
    /// Nothing was explored, so there is no window to draw.
    #[error("nothing was explored")]
    NothingExplored,
    /// The output folder could not be created.
    #[error("creating {path}: {source}")]
    CreateDir {
        /// The folder.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A drawing could not be saved.
    #[error("writing {path}: {source}")]
    Draw {
        /// The PNG.
        path: PathBuf,
        /// The cause.
        source: sain_draw::DrawError,
    },
    /// A grid could not be written.
    #[error(transparent)]
    Npy(#[from] NpyError),
    /// The summary could not be serialised.
    #[error(transparent)]
    Serialize(serde_json::Error),
    /// The summary could not be written.
    #[error("writing {path}: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

/// Where each frame's image-text score for the value map comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum FrameScores {
    /// The same score (0.5) for every frame: the value map then shows confidence coverage.
    Constant,
    /// Mean brightness of the RGB frame in [0, 1]: a stand-in until a matcher is plugged in.
    Brightness,
    /// One score per selected frame, in folder order (missing ones are 0).
    Given(Vec<f32>),
}

/// How the maps are rebuilt.
#[derive(Debug, Clone, PartialEq)]
pub struct RebuildOptions {
    /// Use only the first N frames.
    pub limit: Option<usize>,
    /// Refresh the graph and room maps every N frames (0 = only at the end); `None`: the
    /// agent's `maps.refresh_every_steps`.
    pub refresh_every_frames: Option<usize>,
    /// The per-frame value score.
    pub scores: FrameScores,
}

/// A frontier of the final obstacle map.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrontierSummary {
    /// Its waypoint in the odometry frame, metres.
    pub waypoint_m: [f64; 2],
    /// Its size, cells.
    pub size_cells: usize,
    /// Its value S_val from the value map.
    pub s_val: f32,
}

/// A room of the final room map.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RoomSummary {
    /// Room id.
    pub id: u32,
    /// Area, square metres.
    pub area_m2: f64,
    /// The room's peak in the odometry frame, metres.
    pub peak_m: [f64; 2],
    /// The frame that shows the room best, if any.
    pub representative_frame_id: Option<u64>,
    /// Frontiers in the room.
    pub frontier_count: usize,
    /// Adjacent room ids.
    pub adjacent: Vec<u32>,
}

/// An object candidate of the final object map.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObjectSummary {
    /// Candidate id.
    pub id: u32,
    /// Detector category.
    pub category: String,
    /// Points fused into it.
    pub points: usize,
    /// Centroid in the odometry frame, metres.
    pub centroid_m: [f64; 3],
    /// Frames it was seen in.
    pub frames_seen: Vec<u64>,
    /// The frame with its best view.
    pub best_view_frame_id: u64,
    /// Closest distance it was seen from, metres.
    pub closest_distance_m: f64,
}

/// Median wall time per map, milliseconds.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct FrameMedians {
    /// Frames timed.
    pub count: usize,
    /// Obstacle and explored map with frontiers.
    pub obstacle_ms: f64,
    /// Value map.
    pub value_ms: f64,
    /// Object map (every detection of the frame).
    pub object_ms: f64,
    /// The three together.
    pub total_ms: f64,
}

/// Median wall time per refresh, milliseconds.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct RefreshMedians {
    /// Refreshes timed.
    pub count: usize,
    /// Graph map.
    pub graph_ms: f64,
    /// Room map.
    pub room_ms: f64,
    /// Both.
    pub total_ms: f64,
}

/// The `maps.json` summary of the rebuilt maps.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MapsSummary {
    /// Frames integrated.
    pub frames: usize,
    /// Explored area, square metres.
    pub explored_area_m2: f64,
    /// Median time per frame.
    pub median_frame_ms: FrameMedians,
    /// Median time per refresh.
    pub median_refresh_ms: RefreshMedians,
    /// Leaf nodes of the graph.
    pub leaf_nodes: usize,
    /// Branch nodes of the graph.
    pub branch_nodes: usize,
    /// Path nodes of the graph.
    pub path_nodes: usize,
    /// Edges of the graph.
    pub edges: usize,
    /// Frontiers.
    pub frontiers: Vec<FrontierSummary>,
    /// Rooms.
    pub rooms: Vec<RoomSummary>,
    /// Object candidates.
    pub objects: Vec<ObjectSummary>,
    /// Where every written grid lies.
    pub grids: Vec<GridPlacement>,
}

/// All maps, for drawing and export.
pub struct MapLayers<'a> {
    /// Obstacle and explored map with frontiers.
    pub obstacles: &'a ObstacleMap,
    /// Value map V.
    pub value: &'a ValueMap,
    /// Graph map G, when built.
    pub graph: Option<&'a TopologicalGraph>,
    /// Room map R.
    pub rooms: &'a RoomMap,
    /// Object map O.
    pub objects: &'a ObjectMap,
}

/// Per-frame and per-refresh costs of the maps written, for their summary.
#[derive(Debug, Clone, PartialEq)]
pub struct MapCosts {
    /// Frames integrated.
    pub frames: usize,
    /// Median time per frame.
    pub median_frame_ms: FrameMedians,
    /// Median time per refresh.
    pub median_refresh_ms: RefreshMedians,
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

/// The frames of `folder` the maps are built from: the first `limit` (all when `None`).
pub fn selected_frames(folder: &FramesFolder, limit: Option<usize>) -> &[u32] {
    let indices = folder.indices();
    &indices[..limit.map_or(indices.len(), |n| n.min(indices.len()))]
}

/// Rebuilds every map from the frames of `folder` with the agent's map settings
/// `maps_config` (the folder's depth range replaces the depth limits: they describe the
/// camera that took the frames), writes the drawings, grids and [`MAPS_SUMMARY_FILE`] into
/// `out_dir` (created if needed) and returns the summary.
pub fn rebuild_maps(
    folder: &FramesFolder,
    options: &RebuildOptions,
    maps_config: &MapsConfig,
    out_dir: &Path,
) -> Result<MapsSummary, MapsFromFramesError> {
    let indices = selected_frames(folder, options.limit);
    let first = folder.read(*indices.first().ok_or(MapsFromFramesError::NoFrames)?)?;
    let obstacle_config = ObstacleMapConfig {
        min_depth_m: first.meta.depth_min_m.max(0.01),
        max_depth_m: first.meta.depth_max_m,
        max_reveal_range_m: first.meta.depth_max_m,
        ..maps_config.obstacle
    };
    let mut object_config = maps_config.object;
    object_config.max_depth_m = first.meta.depth_max_m;
    let mut maps = MapSet::new(
        obstacle_config,
        object_config,
        maps_config.graph,
        maps_config.room,
    )
    .map_err(MapsFromFramesError::Build)?;
    let refresh_every = options
        .refresh_every_frames
        .unwrap_or(maps_config.refresh_every_steps as usize);
    let mut frame_timings = Vec::new();
    let mut refresh_timings = Vec::new();
    let mut trajectory = Vec::new();
    for (k, &index) in indices.iter().enumerate() {
        let frame = folder.read(index)?;
        let t = frame.meta.odom_from_camera()?;
        let score = match &options.scores {
            FrameScores::Given(v) => v.get(k).copied().unwrap_or(0.0),
            FrameScores::Constant => 0.5,
            FrameScores::Brightness => {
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
            .map_err(|source| MapsFromFramesError::Integrate { index, source })?;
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

    let MapSet {
        obstacles,
        value,
        objects,
        graph,
        rooms,
        ..
    } = maps;
    let layers = MapLayers {
        obstacles: &obstacles,
        value: &value,
        graph: graph.as_ref(),
        rooms: &rooms,
        objects: &objects,
    };
    let costs = MapCosts {
        frames: indices.len(),
        median_frame_ms: frame_medians(&frame_timings),
        median_refresh_ms: refresh_medians(&refresh_timings),
    };
    write_maps(
        out_dir,
        &layers,
        &trajectory,
        &costs,
        maps_config.frontier_radius_m,
    )
}

/// Writes the drawings, the `.npy` grids (cropped to the explored area) and
/// [`MAPS_SUMMARY_FILE`] of `maps` into `out_dir` (created if needed), the layout `sain maps`
/// writes; returns the summary.
pub fn write_maps(
    out_dir: &Path,
    maps: &MapLayers<'_>,
    trajectory: &[DVec2],
    costs: &MapCosts,
    frontier_radius_m: f64,
) -> Result<MapsSummary, MapsFromFramesError> {
    fs::create_dir_all(out_dir).map_err(|source| MapsFromFramesError::CreateDir {
        path: out_dir.to_path_buf(),
        source,
    })?;
    let MapLayers {
        obstacles,
        value,
        objects,
        graph,
        rooms,
    } = *maps;
    let (gw, gh) = (
        obstacles.geometry().width_cells,
        obstacles.geometry().height_cells,
    );
    let window = obstacles
        .explored_rect()
        .map(|r| r.expanded(10, gw, gh))
        .ok_or(MapsFromFramesError::NothingExplored)?;
    let wg = obstacles.geometry().window(&window)?;
    drawing::draw_all(out_dir, maps, &wg, trajectory)?;
    let grids = grids::write_grids(out_dir, maps, &wg)?;

    let summary = MapsSummary {
        frames: costs.frames,
        explored_area_m2: obstacles.explored_area_m2(),
        median_frame_ms: costs.median_frame_ms.clone(),
        median_refresh_ms: costs.median_refresh_ms.clone(),
        leaf_nodes: graph.map_or(0, |g| g.count(NodeKind::Leaf)),
        branch_nodes: graph.map_or(0, |g| g.count(NodeKind::Branch)),
        path_nodes: graph.map_or(0, |g| g.count(NodeKind::Path)),
        edges: graph.map_or(0, |g| g.edges().len()),
        frontiers: obstacles
            .frontiers()
            .iter()
            .map(|f| FrontierSummary {
                waypoint_m: f.waypoint_in_odom_m.to_array(),
                size_cells: f.size_cells(),
                s_val: value.frontier_value(f, frontier_radius_m),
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
    let json_path = out_dir.join(MAPS_SUMMARY_FILE);
    let text = serde_json::to_string_pretty(&summary).map_err(MapsFromFramesError::Serialize)?;
    fs::write(&json_path, text).map_err(|source| MapsFromFramesError::Write {
        path: json_path.clone(),
        source,
    })?;
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tools::frames_folder::FramesWriter;
    use crate::tools::npy;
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
        let options = RebuildOptions {
            limit: None,
            refresh_every_frames: Some(8),
            scores: FrameScores::Constant,
        };
        let mut config = MapsConfig::default();
        config.obstacle.size_m = 40.0;
        config.obstacle.pixel_stride = 1;
        let folder = FramesFolder::open(&frames).unwrap();
        rebuild_maps(&folder, &options, &config, &out).unwrap();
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
        let err = FramesFolder::open(&empty).unwrap_err();
        assert!(err.to_string().contains("no frames"), "{err}");
    }
}
