//! The SAIN agent.
//!
//! It sees only what a robot sees (RGB, depth, camera pose in the odometry frame, intrinsics,
//! the instruction and oracle answers as text) and does no I/O.
//!
//! [`maps`] holds SAIN's structured memory: the obstacle/explored map with frontiers, the
//! value map V, the graph map G, the room map R and the object map O.

pub mod agent;
pub mod control;
pub mod maps;
pub mod route;
pub mod scoring;

pub use maps::{
    CandidateLabel, CellIndex, CellRect, DepthFrame, Detection, FrameView, Frontier, GraphConfig,
    Grid, GridGeometry, MapError, NodeId, NodeKind, ObjectCandidate, ObjectId, ObjectMap,
    ObjectMapConfig, ObstacleMap, ObstacleMapConfig, Room, RoomId, RoomLabel, RoomMap,
    RoomMapConfig, TopologicalGraph, ValueMap,
};
