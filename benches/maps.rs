//! Benchmarks of SAIN's maps at the IIGN sensor's 640x480, on one core.
//!
//! Scene: a 20 m x 20 m house of 16 rooms (5 m x 5 m, 0.1 m walls, 0.9 m doors, one piece of
//! furniture each), rendered exactly by `sain_core::maps::synthetic`. Targets: obstacle +
//! explored + frontier update at most 1.5 ms per frame, value-map update at most 1 ms per
//! frame, graph and room refresh of the explored house at most 10 ms.
//!
//! Run: `cargo bench --bench maps`.

use std::sync::OnceLock;

use glam::{DAffine3, DVec2, DVec3};
use sain_core::maps::synthetic::BoxScene;
use sain_core::{
    DepthFrame, FrameView, GraphConfig, Grid, NodeKind, ObstacleMap, ObstacleMapConfig, RoomMap,
    RoomMapConfig, TopologicalGraph, ValueMap,
};
use sain_types::{CameraIntrinsics, DepthImage, Pose2};

fn main() {
    divan::main();
}

const SENSOR_HEIGHT_M: f64 = 1.25;

fn house() -> BoxScene {
    let (h, t, door) = (2.5, 0.1, 0.9);
    let mut scene = BoxScene::room(0.0, 0.0, 20.0, 20.0, t, h);
    for k in 1..4 {
        let c = 5.0 * k as f64;
        for j in 0..4 {
            let (a, b) = (5.0 * j as f64, 5.0 * (j + 1) as f64);
            let mid = (a + b) / 2.0;
            // Vertical wall at x = c, horizontal wall at y = c, each with a door per room.
            for (lo, hi) in [(a, mid - door / 2.0), (mid + door / 2.0, b)] {
                scene = scene
                    .with_box(
                        DVec3::new(c - t / 2.0, lo, 0.0),
                        DVec3::new(c + t / 2.0, hi, h),
                    )
                    .with_box(
                        DVec3::new(lo, c - t / 2.0, 0.0),
                        DVec3::new(hi, c + t / 2.0, h),
                    );
            }
        }
    }
    for i in 0..4 {
        for j in 0..4 {
            let (x, y) = (5.0 * i as f64 + 0.6, 5.0 * j as f64 + 0.6);
            scene = scene.with_box(DVec3::new(x, y, 0.0), DVec3::new(x + 0.8, y + 0.5, 0.75));
        }
    }
    scene
}

struct Frame {
    depth: DepthImage,
    odom_from_camera: DAffine3,
}

struct Data {
    intrinsics: CameraIntrinsics,
    frames: Vec<Frame>,
    /// The map after exploring every room, and the views of the 640x480 frames.
    explored: ObstacleMap,
    views: Vec<FrameView>,
}

fn data() -> &'static Data {
    static DATA: OnceLock<Data> = OnceLock::new();
    DATA.get_or_init(|| {
        let scene = house();
        // Explore the whole house at low resolution: twelve headings at every room centre.
        let small = CameraIntrinsics::from_hfov(160, 120, 79f64.to_radians());
        let mut explored = ObstacleMap::new(ObstacleMapConfig {
            pixel_stride: 1,
            ..Default::default()
        })
        .expect("map");
        let mut frame_id = 0;
        for i in 0..4 {
            for j in 0..4 {
                for k in 0..12 {
                    let pose = Pose2::new(
                        DVec2::new(2.5 + 5.0 * i as f64, 2.5 + 5.0 * j as f64),
                        k as f64 * std::f64::consts::TAU / 12.0,
                    );
                    let t = pose.world_from_camera(SENSOR_HEIGHT_M);
                    let (depth, _) = scene.render(&small, &t, 10.0);
                    explored
                        .integrate(&DepthFrame {
                            depth_m: &depth,
                            intrinsics: &small,
                            odom_from_camera: &t,
                            frame_id,
                        })
                        .expect("integrate");
                    frame_id += 1;
                }
            }
        }
        // Full-resolution frames along a walk through four rooms.
        let intrinsics = CameraIntrinsics::from_hfov(640, 480, 79f64.to_radians());
        let poses = [
            (2.5, 2.5, 0.0),
            (4.0, 2.5, 0.5),
            (6.0, 2.6, 1.2),
            (7.5, 4.0, 1.6),
            (7.5, 6.5, 2.6),
            (6.0, 7.5, 3.1),
            (3.0, 7.5, -2.2),
            (2.5, 5.5, -1.3),
        ];
        let mut views = Vec::new();
        let mut frames = Vec::new();
        for (x, y, yaw) in poses {
            let t = Pose2::new(DVec2::new(x, y), yaw).world_from_camera(SENSOR_HEIGHT_M);
            let (depth, _) = scene.render(&intrinsics, &t, 10.0);
            frames.push(Frame {
                depth,
                odom_from_camera: t,
            });
        }
        let mut walker = ObstacleMap::new(ObstacleMapConfig::default()).expect("map");
        for (k, f) in frames.iter().enumerate() {
            walker
                .integrate(&DepthFrame {
                    depth_m: &f.depth,
                    intrinsics: &intrinsics,
                    odom_from_camera: &f.odom_from_camera,
                    frame_id: k as u64,
                })
                .expect("integrate");
            views.push(walker.last_view().expect("view").clone());
        }
        Data {
            intrinsics,
            frames,
            explored,
            views,
        }
    })
}

fn free_space() -> Grid<bool> {
    data()
        .explored
        .navigable_window(2)
        .expect("explored window")
}

/// Obstacle + explored + frontier update of one 640x480 frame (walking through the house).
#[divan::bench]
fn obstacle_explored_frontier_update(bencher: divan::Bencher) {
    let d = data();
    let mut map = ObstacleMap::new(ObstacleMapConfig::default()).expect("map");
    let mut k = 0usize;
    let mut step = |map: &mut ObstacleMap| {
        let f = &d.frames[k % d.frames.len()];
        map.integrate(&DepthFrame {
            depth_m: &f.depth,
            intrinsics: &d.intrinsics,
            odom_from_camera: &f.odom_from_camera,
            frame_id: k as u64,
        })
        .expect("integrate");
        k += 1;
    };
    for _ in 0..d.frames.len() {
        step(&mut map);
    }
    // Four rooms of 25 m2 were walked through: most of them is seen, and doors leave frontiers.
    let area = map.explored_area_m2();
    assert!(area > 40.0 && area < 110.0, "explored {area} m2");
    assert!(!map.frontiers().is_empty());
    bencher.bench_local(|| step(&mut map));
}

/// Value-map update of one 640x480 frame's view.
#[divan::bench]
fn value_map_update(bencher: divan::Bencher) {
    let d = data();
    let geometry = *d.views[0].geometry();
    let mut value = ValueMap::new(geometry);
    let mut k = 0usize;
    for v in &d.views {
        value.integrate(v, 0.5).expect("value");
    }
    let centre = d.views[0].camera_in_odom_m() + d.views[0].forward_in_odom() * 1.0;
    assert!((value.mean_value_around(centre, 0.3) - 0.5).abs() < 1e-3);
    bencher.bench_local(|| {
        let v = &d.views[k % d.views.len()];
        value.integrate(v, (k % 7) as f32 / 7.0).expect("value");
        k += 1;
    });
}

/// Graph map refresh (Zhang-Suen skeleton + topological graph) of the explored 20 m house.
#[divan::bench]
fn graph_refresh(bencher: divan::Bencher) {
    let free = free_space();
    let config = GraphConfig::default();
    let g = TopologicalGraph::build(&free, &config);
    let branches = g.count(NodeKind::Branch);
    assert!(branches >= 9, "{branches} branch nodes");
    bencher.bench_local(|| TopologicalGraph::build(divan::black_box(&free), &config));
}

/// Room map refresh (distance field + priority-flood watershed + merging + room records).
#[divan::bench]
fn room_refresh(bencher: divan::Bencher) {
    let d = data();
    let free = free_space();
    let mut rooms = RoomMap::new(RoomMapConfig::default());
    rooms
        .refresh(
            &free,
            d.explored.frontiers(),
            d.explored.coverage(),
            d.explored.geometry(),
        )
        .expect("rooms");
    let n = rooms.rooms().len();
    assert!((12..=20).contains(&n), "{n} rooms in a 16-room house");
    bencher.bench_local(|| {
        rooms
            .refresh(
                divan::black_box(&free),
                d.explored.frontiers(),
                d.explored.coverage(),
                d.explored.geometry(),
            )
            .expect("rooms")
    });
}

/// Both refreshes together, as the agent runs them every few steps.
#[divan::bench]
fn graph_and_room_refresh(bencher: divan::Bencher) {
    let d = data();
    let mut rooms = RoomMap::new(RoomMapConfig::default());
    let config = GraphConfig::default();
    bencher.bench_local(|| {
        let free = d.explored.navigable_window(2).expect("window");
        let g = TopologicalGraph::build(&free, &config);
        rooms
            .refresh(
                &free,
                d.explored.frontiers(),
                d.explored.coverage(),
                d.explored.geometry(),
            )
            .expect("rooms");
        g.nodes().len()
    });
}
