//! SAIN's structured maps: obstacle/explored map with frontiers, value map V, graph map G,
//! room map R and object map O, all on the floor plane of the odometry frame.
//!
//! Per step the agent integrates the depth frame into the [`ObstacleMap`] (obstacles,
//! explored cells, [`Frontier`]s, coverage), writes the frame's image-text score into the
//! [`ValueMap`] over the same [`FrameView`], and adds detections to the [`ObjectMap`]. Every
//! few steps it rebuilds the [`TopologicalGraph`] and the [`RoomMap`] from
//! [`ObstacleMap::navigable_window`].
//!
//! ```
//! use glam::DVec2;
//! use sain_core::maps::synthetic::BoxScene;
//! use sain_core::{DepthFrame, ObstacleMap, ObstacleMapConfig, ValueMap};
//! use sain_types::{CameraIntrinsics, Pose2};
//!
//! let scene = BoxScene::room(-3.0, -2.0, 3.0, 2.0, 0.1, 2.5);
//! let k = CameraIntrinsics::from_hfov(160, 120, 79f64.to_radians());
//! let t = Pose2::new(DVec2::ZERO, 0.0).world_from_camera(1.25);
//! let (depth, _) = scene.render(&k, &t, 10.0);
//! let mut map = ObstacleMap::new(ObstacleMapConfig { size_m: 20.0, ..Default::default() }).unwrap();
//! map.integrate(&DepthFrame { depth_m: &depth, intrinsics: &k, odom_from_camera: &t, frame_id: 0 })
//!     .unwrap();
//! let mut value = ValueMap::new(*map.geometry());
//! value.integrate(map.last_view().unwrap(), 0.8).unwrap();
//! // Half the room is seen; the unseen half lies behind frontiers at the edges of the view.
//! assert!(map.explored_area_m2() > 6.0 && map.explored_area_m2() < 14.0);
//! assert!(!map.frontiers().is_empty());
//! let s_val = value.frontier_value(&map.frontiers()[0], 0.5);
//! assert!(s_val > 0.0 && s_val <= 0.8);
//! ```

pub mod coverage;
pub mod distance;
pub mod error;
pub mod frontier;
pub mod graph;
pub mod grid;
pub mod object;
pub mod obstacle;
pub mod pipeline;
pub mod pocket;
pub mod room;
pub mod skeleton;
#[cfg(any(test, feature = "testing"))]
pub mod synthetic;
pub mod value;
pub mod view;
pub mod watershed;

pub use coverage::{CoverageHistory, FrameCoverage};
pub use error::MapError;
pub use frontier::{frontiers_of_mask, Frontier, FrontierExtractor};
pub use graph::{GraphConfig, GraphEdge, GraphNode, NodeId, NodeKind, TopologicalGraph};
pub use grid::{CellIndex, CellRect, Grid, GridGeometry};
pub use object::{
    CandidateLabel, Detection, ObjectCandidate, ObjectId, ObjectMap, ObjectMapConfig,
    ObservationHistory,
};
pub use obstacle::{DepthFrame, ObstacleMap, ObstacleMapConfig};
pub use pipeline::{MapPipeline, MapSet, MapTimings};
pub use pocket::PocketSizer;
pub use room::{segment_rooms, Room, RoomId, RoomLabel, RoomMap, RoomMapConfig, Segmentation};
pub use value::ValueMap;
pub use view::FrameView;
