//! Benchmarks of SAIN's maps at the IIGN sensor's 640x480, on one core.
//!
//! Per-frame maps run on frames of the built-in world exactly as `sain frames` exports them:
//! three tours (episodes 0-2 of `generate_episodes(3, 2026, default)`, each 12 left turns, the
//! shortest path to the goal, 12 left turns; at most 100 frames), each tour into maps of its
//! own. Targets (issue 15): obstacle + explored + frontier + value map update at every pixel
//! at most 1.5 ms per frame; `ObjectMap::integrate` at most 0.5 ms per detection (the
//! built-in perception's noisy masks of the target category on the same frames).
//!
//! The graph and room refreshes run on a synthetic 20 m x 20 m house of 16 rooms (5 m x 5 m,
//! 0.1 m walls, 0.9 m doors, one piece of furniture each), rendered exactly by
//! `sain_core::maps::synthetic`, explored completely. Target: at most 10 ms.
//!
//! Setup prints what the pixel stride costs against every pixel on the tours (obstacle and
//! explored IoU of the final maps). Run: `cargo bench --bench maps`.

use std::sync::OnceLock;

use glam::{DAffine3, DVec2, DVec3};
use sain_core::maps::obstacle::cell_flags::{EXPLORED, OBSTACLE};
use sain_core::maps::synthetic::BoxScene;
use sain_core::{
    DepthFrame, Detection, FrameView, GraphConfig, Grid, NodeKind, ObjectMap, ObjectMapConfig,
    ObstacleMap, ObstacleMapConfig, RoomMap, RoomMapConfig, TopologicalGraph, ValueMap,
};
use sain_eval::run::agent_run::builtin_models;
use sain_eval::tools::frames_tour::tour_action;
use sain_models::ops::{DetectionRequest, SegmentationRequest};
use sain_models::FrameRef;
use sain_perception_sim::{FrameTruth, SimPerceptionConfig};
use sain_sim::episode::generate::{generate_episodes, EpisodeGeneratorConfig};
use sain_sim::world::{EpisodeWorld, WorldConfig};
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
        Data { explored, views }
    })
}

fn free_space() -> Grid<bool> {
    data()
        .explored
        .navigable_window(2)
        .expect("explored window")
}

/// Seed of the tours' episodes (as the agent step benchmark).
const EPISODE_SEED: u64 = 2026;
/// Most frames per tour.
const MAX_TOUR_FRAMES: usize = 100;

/// One exported frame: depth and camera pose in the odometry frame.
struct WorldFrame {
    depth: DepthImage,
    odom_from_camera: DAffine3,
}

/// One detection of the target category: the frame and the mask.
struct WorldDetection {
    frame: usize,
    category: String,
    mask: Vec<bool>,
}

/// One tour of the built-in world.
struct Tour {
    intrinsics: CameraIntrinsics,
    frames: Vec<WorldFrame>,
    detections: Vec<WorldDetection>,
}

fn tours() -> &'static [Tour] {
    static TOURS: OnceLock<Vec<Tour>> = OnceLock::new();
    TOURS.get_or_init(|| {
        let episodes = generate_episodes(3, EPISODE_SEED, &EpisodeGeneratorConfig::default())
            .expect("episodes");
        let config = WorldConfig::default();
        let perception = SimPerceptionConfig::default();
        let mut tours = Vec::new();
        for episode in &episodes {
            let mut world = EpisodeWorld::new(episode, &config).expect("world");
            let models =
                builtin_models(&world, config.camera, episode, &perception).expect("models");
            let category = episode.target_category.name().to_string();
            let mut observation = world.reset();
            let intrinsics = observation.intrinsics;
            let mut frames = Vec::new();
            let mut detections = Vec::new();
            let mut step = 0usize;
            loop {
                models.perception.publish(FrameTruth::new(
                    world.frame_id(),
                    world.frame(),
                    world.pose_in_world(),
                ));
                let image = FrameRef::new(&observation.rgb, observation.frame_id);
                let found = models
                    .models
                    .perception
                    .detect(image, &DetectionRequest::phrase(category.clone()))
                    .expect("detect");
                for det in found.detections {
                    let mask = models
                        .models
                        .perception
                        .segment(image, &SegmentationRequest { box_px: det.box_px })
                        .expect("segment")
                        .mask;
                    if mask.area_px() >= 40 {
                        detections.push(WorldDetection {
                            frame: frames.len(),
                            category: category.clone(),
                            mask: mask.bits().to_vec(),
                        });
                    }
                }
                frames.push(WorldFrame {
                    depth: observation.depth_m.clone(),
                    odom_from_camera: observation.odom_from_camera,
                });
                if frames.len() >= MAX_TOUR_FRAMES || world.is_done() {
                    break;
                }
                let Some(action) = tour_action(&world, step) else {
                    break;
                };
                step += 1;
                observation = world.step(&action).expect("step").observation;
            }
            tours.push(Tour {
                intrinsics,
                frames,
                detections,
            });
        }
        report_stride_accuracy(&tours);
        tours
    })
}

fn integrate(map: &mut ObstacleMap, tour: &Tour, k: usize) {
    let f = &tour.frames[k];
    map.integrate(&DepthFrame {
        depth_m: &f.depth,
        intrinsics: &tour.intrinsics,
        odom_from_camera: &f.odom_from_camera,
        frame_id: k as u64,
    })
    .expect("integrate");
}

/// Intersection over union of the cells with `flag` set in two maps of one grid.
fn iou(a: &ObstacleMap, b: &ObstacleMap, flag: u8) -> f64 {
    let (mut both, mut either) = (0u64, 0u64);
    for (x, y) in a.flags().iter().zip(b.flags()) {
        let (p, q) = (x & flag != 0, y & flag != 0);
        both += u64::from(p && q);
        either += u64::from(p || q);
    }
    if either == 0 {
        1.0
    } else {
        both as f64 / either as f64
    }
}

/// Prints, per stride, the obstacle and explored IoU of each tour's final map against the
/// map at every pixel.
fn report_stride_accuracy(tours: &[Tour]) {
    let map_at = |tour: &Tour, stride: u32| {
        let mut map = ObstacleMap::new(ObstacleMapConfig {
            pixel_stride: stride,
            ..Default::default()
        })
        .expect("map");
        for k in 0..tour.frames.len() {
            integrate(&mut map, tour, k);
        }
        map
    };
    let full: Vec<ObstacleMap> = tours.iter().map(|t| map_at(t, 1)).collect();
    for stride in [2, 3, 4] {
        let mut line = format!("stride {stride} vs every pixel:");
        for (tour, reference) in tours.iter().zip(&full) {
            let map = map_at(tour, stride);
            line += &format!(
                " [{} frames: obstacle IoU {:.3}, explored IoU {:.3}, {} vs {} frontiers]",
                tour.frames.len(),
                iou(&map, reference, OBSTACLE),
                iou(&map, reference, EXPLORED),
                map.frontiers().len(),
                reference.frontiers().len()
            );
        }
        eprintln!("{line}");
    }
}

/// Obstacle + explored + frontier update of one 640x480 frame of the built-in world, every
/// `pixel_stride`-th pixel.
#[divan::bench(args = [1, 2])]
fn obstacle_explored_frontier_update(bencher: divan::Bencher, pixel_stride: u32) {
    let tours = tours();
    let mut maps: Vec<ObstacleMap> = tours
        .iter()
        .map(|_| {
            ObstacleMap::new(ObstacleMapConfig {
                pixel_stride,
                ..Default::default()
            })
            .expect("map")
        })
        .collect();
    let order: Vec<(usize, usize)> = tours
        .iter()
        .enumerate()
        .flat_map(|(t, tour)| (0..tour.frames.len()).map(move |k| (t, k)))
        .collect();
    // One pass first, so that the timed passes run on maps of the explored tours.
    for &(t, k) in &order {
        integrate(&mut maps[t], &tours[t], k);
    }
    assert!(maps.iter().all(|m| m.explored_area_m2() > 10.0));
    let mut n = 0usize;
    bencher.bench_local(|| {
        let (t, k) = order[n % order.len()];
        integrate(&mut maps[t], &tours[t], k);
        n += 1;
    });
}

/// Obstacle + explored + frontier + value map update of one 640x480 frame of the built-in
/// world, every `pixel_stride`-th pixel: the per-frame map work of the agent.
#[divan::bench(args = [1, 2])]
fn per_frame_maps_update(bencher: divan::Bencher, pixel_stride: u32) {
    let tours = tours();
    let mut maps: Vec<(ObstacleMap, ValueMap)> = tours
        .iter()
        .map(|_| {
            let m = ObstacleMap::new(ObstacleMapConfig {
                pixel_stride,
                ..Default::default()
            })
            .expect("map");
            let v = ValueMap::new(*m.geometry());
            (m, v)
        })
        .collect();
    let order: Vec<(usize, usize)> = tours
        .iter()
        .enumerate()
        .flat_map(|(t, tour)| (0..tour.frames.len()).map(move |k| (t, k)))
        .collect();
    let step = |maps: &mut Vec<(ObstacleMap, ValueMap)>, t: usize, k: usize| {
        let (m, v) = &mut maps[t];
        integrate(m, &tours[t], k);
        let view = m.last_view().expect("view");
        v.integrate(view, (k % 7) as f32 / 7.0).expect("value");
    };
    for &(t, k) in &order {
        step(&mut maps, t, k);
    }
    let mut n = 0usize;
    bencher.bench_local(|| {
        let (t, k) = order[n % order.len()];
        step(&mut maps, t, k);
        n += 1;
    });
}

/// `ObjectMap::integrate` of one detection (the built-in perception's noisy mask of a
/// target-category object), in tour order, each tour into an object map of its own.
#[divan::bench]
fn object_map_integrate(bencher: divan::Bencher) {
    let tours = tours();
    let mut maps: Vec<ObjectMap> = tours
        .iter()
        .map(|_| ObjectMap::new(ObjectMapConfig::default()).expect("object map"))
        .collect();
    let order: Vec<(usize, usize)> = tours
        .iter()
        .enumerate()
        .flat_map(|(t, tour)| (0..tour.detections.len()).map(move |d| (t, d)))
        .collect();
    assert!(order.len() >= 10, "{} detections", order.len());
    let integrate_one = |maps: &mut Vec<ObjectMap>, t: usize, d: usize| {
        let tour = &tours[t];
        let det = &tour.detections[d];
        let f = &tour.frames[det.frame];
        maps[t]
            .integrate(&Detection {
                mask: &det.mask,
                depth_m: &f.depth,
                intrinsics: &tour.intrinsics,
                odom_from_camera: &f.odom_from_camera,
                category: &det.category,
                frame_id: det.frame as u64,
            })
            .expect("integrate")
    };
    // One pass first, as the agent's maps hold the candidates seen before.
    for &(t, d) in &order {
        integrate_one(&mut maps, t, d);
    }
    let mut n = 0usize;
    bencher.bench_local(|| {
        let (t, d) = order[n % order.len()];
        n += 1;
        integrate_one(&mut maps, t, d)
    });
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
