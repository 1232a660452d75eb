//! End-to-end: SAIN's maps built from the built-in world's frames along a tour, checked
//! against the house's ground truth.
//!
//! The tour spins 360 degrees at the start, walks the world's shortest path to the goal and
//! spins again (as `sain frames` does). Every observation goes into the obstacle/explored map, the value
//! map (a constant score), and the object map (ground-truth masks of every visible instance of
//! the target's category, as `sain frames` exports them). The graph and room maps are
//! refreshed along the way and at the end. The maps live in the odometry frame; the checks
//! move them into the world frame with the episode's start pose.

use std::collections::{BTreeMap, BTreeSet};

use glam::{DVec2, DVec3};
use sain_core::maps::obstacle::cell_flags;
use sain_core::{
    CandidateLabel, CellIndex, DepthFrame, Detection, GraphConfig, NodeKind, ObjectId, ObjectMap,
    ObjectMapConfig, ObstacleMap, ObstacleMapConfig, RoomMap, RoomMapConfig, TopologicalGraph,
    ValueMap,
};
use sain_eval::tools::frames_tour::spin_then_goal_action;
use sain_sim::episode::{generate_episodes, Episode, EpisodeGeneratorConfig};
use sain_sim::house::House;
use sain_sim::world::{EpisodeWorld, WorldConfig};
use sain_sim::Footprint;
use sain_types::{Action, Pose2};

/// Turns of the start spin (12 x 30 degrees).
const SPIN_TURNS: usize = 12;
/// Most frames per episode (keeps the test fast).
const MAX_FRAMES: usize = 90;
/// A mask needs this many pixels to count as a detection (as in `sain frames`).
const MIN_MASK_PX: usize = 50;
/// Graph and room maps are refreshed every this many frames.
const REFRESH_EVERY: usize = 15;
/// The constant image-text score written into the value map.
const SCORE: f32 = 0.5;

/// A point of the odometry frame (start pose = origin facing `+x`) in the world frame.
fn world_from_odom(start: &Pose2, p_in_odom_m: DVec2) -> DVec2 {
    let (s, c) = start.yaw_rad.sin_cos();
    start.position_m
        + DVec2::new(
            c * p_in_odom_m.x - s * p_in_odom_m.y,
            s * p_in_odom_m.x + c * p_in_odom_m.y,
        )
}

/// Same for a 3-D point (the floor is `z = 0` in both frames).
fn world_from_odom_3d(start: &Pose2, p_in_odom_m: DVec3) -> DVec3 {
    world_from_odom(start, p_in_odom_m.truncate()).extend(p_in_odom_m.z)
}

/// Euclidean distance from a point to an axis-aligned box (0 inside).
fn distance_to_box(p: DVec3, min: DVec3, max: DVec3) -> f64 {
    (p.clamp(min, max) - p).length()
}

/// Everything the run collected.
struct Run {
    episode: Episode,
    house: std::sync::Arc<House>,
    obstacles: ObstacleMap,
    value: ValueMap,
    objects: ObjectMap,
    graph: TopologicalGraph,
    rooms: RoomMap,
    /// Explored area after each frame, square metres.
    explored_m2: Vec<f64>,
    /// Frames after which the map had no frontier.
    frames_without_frontiers: Vec<usize>,
    /// House rooms the agent's base stood in.
    rooms_entered: BTreeSet<u32>,
    /// Candidates each visible target-category instance was assigned to.
    candidates_of_instance: BTreeMap<u32, BTreeSet<ObjectId>>,
    navigator: sain_sim::navigation::Navigator,
    /// Nodes of the graph at each intermediate refresh.
    graph_sizes: Vec<usize>,
}

fn run_tour(episode: Episode) -> Run {
    let config = WorldConfig::default();
    let mut world = EpisodeWorld::new(&episode, &config).unwrap();
    let camera = config.camera;
    let mut obstacles = ObstacleMap::new(ObstacleMapConfig {
        min_depth_m: camera.min_depth_m.max(0.01),
        max_depth_m: camera.max_depth_m,
        max_reveal_range_m: camera.max_depth_m,
        agent_radius_m: config.navigation.agent_radius_m,
        ..Default::default()
    })
    .unwrap();
    let mut value = ValueMap::new(*obstacles.geometry());
    let mut objects = ObjectMap::new(ObjectMapConfig {
        max_depth_m: camera.max_depth_m,
        ..Default::default()
    })
    .unwrap();
    let graph_config = GraphConfig::default();
    let mut rooms = RoomMap::new(RoomMapConfig::default());
    let house = world.house().clone();
    let category = episode.target_category;
    let instances: Vec<u32> = house.objects_of(category).map(|o| o.id.0).collect();

    let mut explored_m2 = Vec::new();
    let mut frames_without_frontiers = Vec::new();
    let mut rooms_entered = BTreeSet::new();
    let mut candidates_of_instance: BTreeMap<u32, BTreeSet<ObjectId>> = BTreeMap::new();
    let mut goal_turns = 0;
    let mut graph_sizes = Vec::new();
    let mut observation = world.reset();
    for frame_index in 0..MAX_FRAMES {
        if let Some(room) = house.room_at(world.pose_in_world().position_m) {
            rooms_entered.insert(room.id.0);
        }
        obstacles
            .integrate(&DepthFrame {
                depth_m: &observation.depth_m,
                intrinsics: &observation.intrinsics,
                odom_from_camera: &observation.odom_from_camera,
                frame_id: observation.frame_id,
            })
            .unwrap();
        value
            .integrate(obstacles.last_view().unwrap(), SCORE)
            .unwrap();
        let ids = world.frame().instance_ids.as_raw();
        for &instance in &instances {
            let mask: Vec<bool> = ids.iter().map(|&id| id == instance).collect();
            if mask.iter().filter(|&&m| m).count() < MIN_MASK_PX {
                continue;
            }
            let assigned = objects
                .integrate(&Detection {
                    mask: &mask,
                    depth_m: &observation.depth_m,
                    intrinsics: &observation.intrinsics,
                    odom_from_camera: &observation.odom_from_camera,
                    category: category.name(),
                    frame_id: observation.frame_id,
                })
                .unwrap();
            let entry = candidates_of_instance.entry(instance).or_default();
            entry.extend(assigned);
        }
        explored_m2.push(obstacles.explored_area_m2());
        if obstacles.frontiers().is_empty() {
            frames_without_frontiers.push(frame_index);
        }
        if (frame_index + 1) % REFRESH_EVERY == 0 {
            let free = obstacles.navigable_window(2).unwrap();
            graph_sizes.push(TopologicalGraph::build(&free, &graph_config).nodes().len());
            rooms
                .refresh(
                    &free,
                    obstacles.frontiers(),
                    obstacles.coverage(),
                    obstacles.geometry(),
                )
                .unwrap();
        }
        let action = match spin_then_goal_action(&world, frame_index) {
            Some(action) => action,
            None if goal_turns < SPIN_TURNS => {
                goal_turns += 1;
                Action::TurnLeft
            }
            None => break,
        };
        observation = world.step(&action).unwrap().observation;
    }
    let free = obstacles.navigable_window(2).unwrap();
    let graph = TopologicalGraph::build(&free, &graph_config);
    rooms
        .refresh(
            &free,
            obstacles.frontiers(),
            obstacles.coverage(),
            obstacles.geometry(),
        )
        .unwrap();
    Run {
        episode,
        navigator: world.navigator().clone(),
        house,
        obstacles,
        value,
        objects,
        graph,
        rooms,
        explored_m2,
        frames_without_frontiers,
        rooms_entered,
        candidates_of_instance,
        graph_sizes,
    }
}

fn check(run: &Run) {
    let start = run.episode.start_pose();
    let house = &run.house;
    let map = &run.obstacles;
    let g = *map.geometry();
    let id = &run.episode.episode_id;

    // Explored area grows and is plausible.
    let floor_m2: f64 = house.rooms.iter().map(|r| r.rect.area_m2()).sum();
    let explored = *run.explored_m2.last().unwrap();
    assert!(
        run.explored_m2.windows(2).all(|w| w[1] >= w[0]),
        "{id}: explored area shrank"
    );
    let after_spin = run.explored_m2[SPIN_TURNS.min(run.explored_m2.len() - 1)];
    assert!(
        explored > after_spin && after_spin > run.explored_m2[0],
        "{id}: explored {:.1} -> {after_spin:.1} -> {explored:.1} m2",
        run.explored_m2[0]
    );
    assert!(
        explored > 8.0 && explored < floor_m2,
        "{id}: explored {explored:.1} m2 of a {floor_m2:.1} m2 house"
    );

    // Obstacle and free cells against the house's solids.
    let body_height_m = run.navigator.config().agent_height_m;
    let blocking: Vec<Footprint> = house
        .solids()
        .filter(|s| House::blocks_body(s, body_height_m))
        .map(|s| s.prism.footprint)
        .collect();
    let rect = map.explored_rect().unwrap();
    let (mut obstacle_cells, mut obstacle_near) = (0usize, 0usize);
    let (mut free_cells, mut free_ok) = (0usize, 0usize);
    let grid = run.navigator.grid();
    for y in rect.y0..rect.y1 {
        for x in rect.x0..rect.x1 {
            let cell = CellIndex::new(x, y);
            let flags = map.flags_at(cell).unwrap();
            let p = world_from_odom(&start, g.odom_from_cell(cell));
            if flags & cell_flags::OBSTACLE != 0 {
                obstacle_cells += 1;
                if blocking.iter().any(|f| f.distance_to(p) <= 0.2) {
                    obstacle_near += 1;
                }
            } else if flags & cell_flags::EXPLORED != 0 && flags & cell_flags::INFLATED == 0 {
                free_cells += 1;
                if run.navigator.is_navigable(p) || grid.nearest_free_cell(p, 0.05).is_some() {
                    free_ok += 1;
                }
            }
        }
    }
    let near_fraction = obstacle_near as f64 / obstacle_cells.max(1) as f64;
    let free_fraction = free_ok as f64 / free_cells.max(1) as f64;
    println!(
        "{id}: {} frames, explored {explored:.1} of {floor_m2:.1} m2, {obstacle_cells} obstacle \
         cells ({:.1}% near solids), {free_cells} free cells ({:.1}% navigable)",
        run.explored_m2.len(),
        near_fraction * 100.0,
        free_fraction * 100.0
    );
    assert!(
        obstacle_cells > 500,
        "{id}: {obstacle_cells} obstacle cells"
    );
    assert!(near_fraction >= 0.9, "{id}: {near_fraction:.3} near solids");
    assert!(free_fraction >= 0.97, "{id}: {free_fraction:.3} navigable");

    // Frontiers exist all along (the tour never explores the whole house), inside the house.
    assert!(
        run.frames_without_frontiers.is_empty(),
        "{id}: no frontiers after frames {:?}",
        run.frames_without_frontiers
    );
    let inside = house.bounds.expanded(0.5);
    for f in map.frontiers() {
        let w = world_from_odom(&start, f.waypoint_in_odom_m);
        assert!(
            inside.contains(w),
            "{id}: frontier waypoint {w} off the house"
        );
    }

    // Value map: a constant score fuses to itself wherever a frame looked, only there.
    for (i, (&v, &c)) in run
        .value
        .values()
        .iter()
        .zip(run.value.confidences())
        .enumerate()
    {
        if c > 0.0 {
            assert!((v - SCORE).abs() < 1e-4, "{id}: value {v}");
            let flags = map.flags().get(i).copied().unwrap_or(0);
            assert!(
                flags & cell_flags::EXPLORED != 0,
                "{id}: valued cell unexplored"
            );
        } else {
            assert_eq!(v, 0.0);
        }
    }
    let s_val = run.value.frontier_value(&map.frontiers()[0], 0.5);
    assert!(s_val > 0.0 && s_val <= SCORE + 1e-4, "{id}: s_val {s_val}");

    // Graph: junctions or dead ends, nodes in free space.
    let graph = &run.graph;
    let (leaves, branches) = (graph.count(NodeKind::Leaf), graph.count(NodeKind::Branch));
    assert!(leaves + branches >= 1, "{id}: graph without leaf or branch");
    assert!(!graph.edges().is_empty(), "{id}: graph without edges");
    assert!(
        !run.graph_sizes.is_empty() && run.graph_sizes.iter().all(|&n| n > 0),
        "{id}: graph nodes per refresh {:?}",
        run.graph_sizes
    );
    let nodes_free = graph
        .nodes()
        .iter()
        .filter(|n| {
            let p = world_from_odom(&start, n.position_in_odom_m);
            grid.nearest_free_cell(p, 0.15).is_some()
        })
        .count();
    assert!(
        nodes_free * 10 >= graph.nodes().len() * 9,
        "{id}: {nodes_free} of {} graph nodes in free space",
        graph.nodes().len()
    );

    // Rooms: about as many regions as house rooms the tour entered or looked into.
    let regions = run.rooms.rooms().len();
    let entered = run.rooms_entered.len();
    let seen_rooms: BTreeSet<u32> = run
        .rooms
        .rooms()
        .iter()
        .filter_map(|r| house.room_at(world_from_odom(&start, r.peak_in_odom_m)))
        .map(|r| r.id.0)
        .collect();
    println!(
        "{id}: graph {leaves} leaves, {branches} branches, {} edges; {regions} room regions over \
         {} house rooms, {entered} entered",
        graph.edges().len(),
        seen_rooms.len()
    );
    // The upper bound counts the rooms looked into as well: open-plan and L-shaped rooms of
    // the generated houses are seen from their neighbours without being entered.
    let looked_into = seen_rooms.len().max(entered);
    assert!(
        regions >= entered.saturating_sub(1).max(1) && regions <= 2 * looked_into + 3,
        "{id}: {regions} regions for {entered} rooms entered"
    );
    // Distinct region peaks mostly lie in distinct house rooms. Furniture standing in the
    // open (the clutter pass, objects hiding part of a goal) splits a room's free space, so
    // the watershed may cut a furnished room into two or three regions.
    assert!(
        seen_rooms.len() * 3 >= regions,
        "{id}: {} rooms, {regions} regions",
        seen_rooms.len()
    );

    // Objects: each visible instance is exactly one candidate, near the instance's box.
    let candidates = run.objects.candidates();
    let mut owner: BTreeMap<ObjectId, u32> = BTreeMap::new();
    for (&instance, ids) in &run.candidates_of_instance {
        assert_eq!(ids.len(), 1, "{id}: instance {instance} became {ids:?}");
        let cid = *ids.iter().next().unwrap();
        assert!(
            owner.insert(cid, instance).is_none(),
            "{id}: candidate {cid:?} shared"
        );
        let object = house.object(sain_sim::ObjectId(instance)).unwrap();
        let c = run.objects.get(cid).unwrap();
        assert_eq!(c.label, CandidateLabel::Unverified);
        assert_eq!(c.category, run.episode.target_category.name());
        let centroid = world_from_odom_3d(&start, c.centroid_in_odom_m);
        let d = distance_to_box(centroid, object.bbox_min_m, object.bbox_max_m);
        assert!(
            d <= 0.5,
            "{id}: instance {instance} centroid {d:.2} m off its box"
        );
    }
    assert_eq!(candidates.len(), run.candidates_of_instance.len(), "{id}");
    println!(
        "{id}: {} {} instances seen, one candidate each",
        candidates.len(),
        run.episode.target_category.name()
    );
}

#[test]
fn maps_built_from_world_frames_match_the_house() {
    let config = EpisodeGeneratorConfig {
        episodes_per_house: 1,
        ..Default::default()
    };
    let episodes = generate_episodes(2, 7, &config).unwrap();
    let mut instances_seen = 0;
    for episode in episodes {
        let run = run_tour(episode);
        check(&run);
        instances_seen += run.candidates_of_instance.len();
    }
    // The object check must have had something to check.
    assert!(instances_seen >= 1, "no target-category instance was seen");
}
