//! One map pipeline: a frame goes into the obstacle/explored map with its frontiers, the
//! value map V and the object map O; a refresh rebuilds the graph map G and the room map R
//! from the navigable window. [`MapPipeline`] is that code path over borrowed maps: the
//! agent's maps (`SainAgent`) and [`MapSet`] (what `sain maps` drives) both go through it,
//! so what `sain maps` times is what the agent runs.
//!
//! Every call returns the wall time it spent per map ([`MapTimings`]): a few `Instant`
//! reads per call, nothing stored.

use std::time::{Duration, Instant};

use super::{
    DepthFrame, Detection, GraphConfig, MapError, ObjectId, ObjectMap, ObjectMapConfig,
    ObstacleMap, ObstacleMapConfig, RoomMap, RoomMapConfig, TopologicalGraph, ValueMap,
};

/// Wall time one call spent per map (zero for maps it did not touch).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MapTimings {
    /// Obstacle and explored map with frontiers.
    pub obstacle: Duration,
    /// Value map V.
    pub value: Duration,
    /// Object map O.
    pub object: Duration,
    /// Graph map G.
    pub graph: Duration,
    /// Room map R.
    pub room: Duration,
}

impl MapTimings {
    /// The sum over the maps.
    pub fn total(&self) -> Duration {
        self.obstacle + self.value + self.object + self.graph + self.room
    }
}

/// The five structured maps on their own (without the agent's route and history state),
/// updated through one pipeline: what `sain maps` drives from recorded frames.
pub struct MapSet {
    /// Obstacle and explored map with frontiers.
    pub obstacles: ObstacleMap,
    /// Value map V, on the obstacle map's grid.
    pub value: ValueMap,
    /// Object map O.
    pub objects: ObjectMap,
    /// Graph map G (`None` until the first refresh with explored space).
    pub graph: Option<TopologicalGraph>,
    /// Room map R.
    pub rooms: RoomMap,
    graph_config: GraphConfig,
}

impl MapSet {
    /// Empty maps with these settings; errors if a setting is out of range.
    pub fn new(
        obstacle: ObstacleMapConfig,
        object: ObjectMapConfig,
        graph: GraphConfig,
        room: RoomMapConfig,
    ) -> Result<Self, MapError> {
        let obstacles = ObstacleMap::new(obstacle)?;
        let value = ValueMap::new(*obstacles.geometry());
        Ok(Self {
            obstacles,
            value,
            objects: ObjectMap::new(object)?,
            graph: None,
            rooms: RoomMap::new(room),
            graph_config: graph,
        })
    }

    /// The graph map's settings.
    pub fn graph_config(&self) -> &GraphConfig {
        &self.graph_config
    }

    /// The pipeline over these maps.
    pub fn pipeline(&mut self) -> MapPipeline<'_> {
        MapPipeline {
            obstacles: &mut self.obstacles,
            value: &mut self.value,
            graph: &mut self.graph,
            rooms: &mut self.rooms,
            graph_config: &self.graph_config,
        }
    }

    /// See [`MapPipeline::integrate_frame`].
    pub fn integrate_frame(
        &mut self,
        frame: &DepthFrame<'_>,
        value_score: Option<f32>,
    ) -> Result<MapTimings, MapError> {
        self.pipeline().integrate_frame(frame, value_score)
    }

    /// Adds one detection to the object map: the candidate it joined or started (`None` if it
    /// left no points), with the time it took.
    pub fn integrate_detection(
        &mut self,
        detection: &Detection<'_>,
    ) -> Result<(Option<ObjectId>, Duration), MapError> {
        let started = Instant::now();
        let id = self.objects.integrate(detection)?;
        Ok((id, started.elapsed()))
    }

    /// See [`MapPipeline::refresh_structure`].
    pub fn refresh_structure(&mut self) -> Result<Option<MapTimings>, MapError> {
        self.pipeline().refresh_structure()
    }

    /// Rebuilds only the graph map G (a route answer is grounded on the current graph);
    /// `None` while nothing is explored.
    pub fn refresh_graph(&mut self) -> Option<Duration> {
        let free = self.obstacles.navigable_window(2)?;
        let started = Instant::now();
        self.graph = Some(TopologicalGraph::build(&free, &self.graph_config));
        Some(started.elapsed())
    }
}

/// The maps a frame and a refresh update, borrowed from their owner: the one code path
/// that integrates a frame and rebuilds G and R.
pub struct MapPipeline<'a> {
    /// Obstacle and explored map with frontiers.
    pub obstacles: &'a mut ObstacleMap,
    /// Value map V, on the obstacle map's grid.
    pub value: &'a mut ValueMap,
    /// Graph map G.
    pub graph: &'a mut Option<TopologicalGraph>,
    /// Room map R.
    pub rooms: &'a mut RoomMap,
    /// The graph map's settings.
    pub graph_config: &'a GraphConfig,
}

impl MapPipeline<'_> {
    /// Integrates a depth frame into the obstacle/explored map (and its frontiers), then,
    /// when `value_score` is given, writes it into the value map over the frame's view.
    pub fn integrate_frame(
        &mut self,
        frame: &DepthFrame<'_>,
        value_score: Option<f32>,
    ) -> Result<MapTimings, MapError> {
        let mut timings = MapTimings::default();
        let started = Instant::now();
        self.obstacles.integrate(frame)?;
        timings.obstacle = started.elapsed();
        if let Some(score) = value_score {
            let started = Instant::now();
            if let Some(view) = self.obstacles.last_view() {
                self.value.integrate(view, score)?;
            }
            timings.value = started.elapsed();
        }
        Ok(timings)
    }

    /// Rebuilds the graph map G and the room map R from the navigable window; `None` (and the
    /// maps unchanged) while nothing is explored.
    pub fn refresh_structure(&mut self) -> Result<Option<MapTimings>, MapError> {
        let Some(free) = self.obstacles.navigable_window(2) else {
            return Ok(None);
        };
        let mut timings = MapTimings::default();
        let started = Instant::now();
        *self.graph = Some(TopologicalGraph::build(&free, self.graph_config));
        timings.graph = started.elapsed();
        let started = Instant::now();
        self.rooms.refresh(
            &free,
            self.obstacles.frontiers(),
            self.obstacles.coverage(),
            self.obstacles.geometry(),
        )?;
        timings.room = started.elapsed();
        Ok(Some(timings))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::maps::synthetic::{BoxScene, Hit};
    use glam::{DVec2, DVec3};
    use sain_types::{CameraIntrinsics, Pose2};

    #[test]
    fn a_frame_fills_every_map_and_a_refresh_builds_graph_and_rooms() {
        let scene = BoxScene::room(-3.0, -2.0, 3.0, 2.0, 0.1, 2.5)
            .with_box(DVec3::new(1.5, -0.3, 0.0), DVec3::new(2.0, 0.3, 0.6));
        let k = CameraIntrinsics::from_hfov(160, 120, 79f64.to_radians());
        let mut maps = MapSet::new(
            ObstacleMapConfig {
                size_m: 20.0,
                ..Default::default()
            },
            ObjectMapConfig::default(),
            GraphConfig::default(),
            RoomMapConfig::default(),
        )
        .unwrap();
        // Nothing explored: no refresh.
        assert_eq!(maps.refresh_structure().unwrap(), None);
        assert_eq!(maps.refresh_graph(), None);
        let mut frame_id = 0;
        for step in 0..12 {
            let pose = Pose2::new(DVec2::ZERO, step as f64 * std::f64::consts::TAU / 12.0);
            let t = pose.world_from_camera(1.25);
            let (depth, hits) = scene.render(&k, &t, 10.0);
            let frame = DepthFrame {
                depth_m: &depth,
                intrinsics: &k,
                odom_from_camera: &t,
                frame_id,
            };
            let timings = maps.integrate_frame(&frame, Some(0.7)).unwrap();
            assert_eq!(timings.object, Duration::ZERO);
            let mask: Vec<bool> = hits.iter().map(|h| *h == Hit::Box(4)).collect();
            if mask.iter().any(|&m| m) {
                let (id, _) = maps
                    .integrate_detection(&Detection {
                        mask: &mask,
                        depth_m: &depth,
                        intrinsics: &k,
                        odom_from_camera: &t,
                        category: "box",
                        frame_id,
                    })
                    .unwrap();
                assert!(id.is_some());
            }
            frame_id += 1;
        }
        assert!(maps.obstacles.explored_area_m2() > 15.0);
        assert!(maps.value.confidences().iter().any(|c| *c > 0.0));
        assert_eq!(maps.objects.candidates().len(), 1);
        // Without a value score the value map is left alone.
        let before = maps.value.values().to_vec();
        let pose = Pose2::new(DVec2::ZERO, 0.0);
        let t = pose.world_from_camera(1.25);
        let (depth, _) = scene.render(&k, &t, 10.0);
        let frame = DepthFrame {
            depth_m: &depth,
            intrinsics: &k,
            odom_from_camera: &t,
            frame_id,
        };
        let timings = maps.integrate_frame(&frame, None).unwrap();
        assert_eq!(timings.value, Duration::ZERO);
        assert_eq!(maps.value.values(), &before[..]);
        let refresh = maps.refresh_structure().unwrap().unwrap();
        assert_eq!(
            refresh.obstacle + refresh.value + refresh.object,
            Duration::ZERO
        );
        assert!(maps.graph.is_some());
        assert!(!maps.rooms.rooms().is_empty());
        assert_eq!(refresh.total(), refresh.graph + refresh.room);
    }
}
