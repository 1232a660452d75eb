//! Benchmarks of SAIN's masks and frontier score, on one core.
//!
//! Map: 20 m x 20 m at 0.05 m (the maps' resolution). Corridor: 10 m polyline with one bend
//! (6 m along +x, then 4 m along +y, nodes every 0.5 m), as a route grounding would give.
//! Targets: each mask update and scoring 50 frontiers under 1 ms.
//!
//! Run: `cargo bench --bench scoring`.

use std::sync::OnceLock;

use glam::DVec2;
use sain_core::maps::synthetic::BoxScene;
use sain_core::scoring::{
    score_frontiers, FrontierPriors, HistoryField, PriorState, RoomMask, RouteMask, ScoringConfig,
};
use sain_core::{
    DepthFrame, Frontier, Grid, GridGeometry, ObstacleMap, ObstacleMapConfig, ValueMap,
};
use sain_types::{CameraIntrinsics, Pose2};

fn main() {
    divan::main();
}

fn corridor() -> Vec<DVec2> {
    let mut c: Vec<DVec2> = (0..=12)
        .map(|k| DVec2::new(-3.0 + 0.5 * k as f64, -2.0))
        .collect();
    c.extend((1..=8).map(|k| DVec2::new(3.0, -2.0 + 0.5 * k as f64)));
    c
}

struct Data {
    geometry: GridGeometry,
    value: ValueMap,
    frontiers: Vec<Frontier>,
    region: Grid<bool>,
}

fn data() -> &'static Data {
    static DATA: OnceLock<Data> = OnceLock::new();
    DATA.get_or_init(|| {
        let mut map = ObstacleMap::new(ObstacleMapConfig {
            size_m: 20.0,
            ..Default::default()
        })
        .unwrap();
        let geometry = *map.geometry();
        let scene = BoxScene::room(-8.0, -8.0, 8.0, 8.0, 0.1, 2.5);
        let k = CameraIntrinsics::from_hfov(640, 480, 79f64.to_radians());
        let t = Pose2::new(DVec2::ZERO, 0.0).world_from_camera(1.25);
        let (depth, _) = scene.render(&k, &t, 10.0);
        map.integrate(&DepthFrame {
            depth_m: &depth,
            intrinsics: &k,
            odom_from_camera: &t,
            frame_id: 0,
        })
        .unwrap();
        let mut value = ValueMap::new(geometry);
        value.integrate(map.last_view().unwrap(), 0.8).unwrap();
        // 50 frontier waypoints on a 10 x 5 lattice over the map.
        let frontiers = (0..50)
            .map(|i| {
                let p = DVec2::new(-7.0 + 1.5 * (i % 10) as f64, -6.0 + 3.0 * (i / 10) as f64);
                let cell = geometry.cell_from_odom(p).unwrap();
                let w = geometry.odom_from_cell(cell);
                Frontier {
                    cells: vec![cell],
                    waypoint_cell: cell,
                    waypoint_in_odom_m: w,
                    centroid_in_odom_m: w,
                }
            })
            .collect();
        // R*: the quarter x > 0, y > 0 on a 0.1 m region grid.
        let region = Grid::filled(GridGeometry::new(0.1, DVec2::ZERO, 80, 80).unwrap(), true);
        Data {
            geometry,
            value,
            frontiers,
            region,
        }
    })
}

#[divan::bench]
fn route_mask_update_10m(bencher: divan::Bencher) {
    let d = data();
    let cfg = ScoringConfig::default();
    let c = corridor();
    let mut mask = RouteMask::new(d.geometry);
    mask.set_corridor(&c, &cfg);
    assert!((mask.value_at_odom(DVec2::new(0.025, -1.975)) - 4.0).abs() < 0.05);
    assert_eq!(mask.value_at_odom(DVec2::new(-6.0, 6.0)), 1.0);
    bencher.bench_local(|| mask.set_corridor(divan::black_box(&c), &cfg));
}

#[divan::bench]
fn history_add_corridor_10m(bencher: divan::Bencher) {
    let d = data();
    let cfg = ScoringConfig::default();
    let c = corridor();
    let mut field = HistoryField::new(d.geometry);
    field.add_corridor(&c, &cfg);
    assert!((field.mask_at_odom(DVec2::new(0.025, -1.975)) - 1.5).abs() < 0.01);
    // Steady state: the field decays over its window and the corridor adds again.
    bencher.bench_local(|| field.add_corridor(divan::black_box(&c), &cfg));
}

#[divan::bench]
fn score_50_frontiers(bencher: divan::Bencher) {
    let d = data();
    let cfg = ScoringConfig::default();
    let c = corridor();
    let mut route = RouteMask::new(d.geometry);
    route.set_corridor(&c, &cfg);
    let mut history = HistoryField::new(d.geometry);
    history.add_corridor(&c, &cfg);
    let room = RoomMask::new(d.geometry, &d.region, cfg.beta_room);
    let priors = FrontierPriors {
        route: Some(&route),
        history: Some(&history),
        room: Some(&room),
    };
    let ranking = score_frontiers(&d.frontiers, &d.value, &priors, &cfg);
    let goal = ranking.goal().unwrap();
    // The goal is a seen frontier on the corridor, with every prior applied.
    assert!(goal.s_val > 0.0 && goal.m_route.value > 2.0, "{goal:?}");
    assert_eq!(goal.m_hist.state, PriorState::Applied);
    assert_eq!(ranking.scores.len(), 50);
    bencher
        .bench_local(|| score_frontiers(divan::black_box(&d.frontiers), &d.value, &priors, &cfg));
}
