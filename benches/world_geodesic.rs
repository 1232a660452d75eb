//! Navigation benchmarks on a hand-built 20 m x 15 m house with six rooms, five doorways and
//! 30 obstacles: building the navigation grid, a full geodesic field, a point-to-point
//! geodesic distance, one FORWARD step and the view points of one object.
//!
//! Run: `CARGO_TARGET_DIR=... cargo bench --bench world_geodesic`.
//! Each benchmark checks its result once before timing (the field must reach most free
//! cells, the step must move, and so on).

use divan::{black_box, Bencher};
use glam::DVec2;

use sain_sim::builder::{fixtures, HouseBuilder};
use sain_sim::catalogue::{Category, Colour, RoomType, Texture};
use sain_sim::geodesic::{geodesic_distance_m, GeodesicField};
use sain_sim::geometry::{Footprint, Prism, Rect};
use sain_sim::house::{Doorway, House, ObjectId, RoomId, Solid, SolidOwner};
use sain_sim::navgrid::NavGrid;
use sain_sim::navigation::{NavigationConfig, Navigator};
use sain_sim::viewpoints::{view_points, ViewPointConfig};
use sain_types::{Action, Pose2};

fn main() {
    divan::main();
}

/// Six rooms on a 3 x 2 layout, every neighbouring pair joined by a doorway, five obstacles
/// per room (four boxes or discs near the corners and a table in the middle).
fn bench_house() -> House {
    let xs = [0.0, 7.0, 14.0, 20.0];
    let ys = [0.0, 7.5, 15.0];
    let bounds = Rect::from_corners(DVec2::ZERO, DVec2::new(20.0, 15.0));
    let mut b = HouseBuilder::new(1, bounds, 2.6, 0.1);
    let types = [
        RoomType::LivingRoom,
        RoomType::Kitchen,
        RoomType::Bedroom,
        RoomType::Office,
        RoomType::DiningRoom,
        RoomType::Bathroom,
    ];
    let mut ids = Vec::new();
    for row in 0..2 {
        for col in 0..3 {
            let rect = Rect::from_corners(
                DVec2::new(xs[col], ys[row]),
                DVec2::new(xs[col + 1], ys[row + 1]),
            );
            let id = b.add_room(types[row * 3 + col], rect, [160, 140, 120], [220, 220, 210]);
            ids.push((id, rect));
        }
    }
    for row in 0..2 {
        for col in 0..2 {
            let (a, ra) = ids[row * 3 + col];
            let (c, _) = ids[row * 3 + col + 1];
            b.add_doorway(Doorway {
                rooms: [a, c],
                centre_m: DVec2::new(ra.max.x, ra.centre().y),
                width_m: 1.0,
                wall_along_x: false,
                lintel_height_m: Some(2.1),
            });
        }
    }
    let (a, ra) = ids[1];
    let (c, _) = ids[4];
    b.add_doorway(Doorway {
        rooms: [a, c],
        centre_m: DVec2::new(ra.centre().x, ra.max.y),
        width_m: 1.0,
        wall_along_x: true,
        lintel_height_m: None,
    });
    for (k, &(room, rect)) in ids.iter().enumerate() {
        let (lo, hi) = (rect.min, rect.max);
        let corners = [
            DVec2::new(lo.x + 1.2, lo.y + 1.2),
            DVec2::new(hi.x - 1.2, lo.y + 1.4),
            DVec2::new(lo.x + 1.5, hi.y - 1.2),
            DVec2::new(hi.x - 1.3, hi.y - 1.5),
        ];
        for (n, p) in corners.into_iter().enumerate() {
            let footprint = if (k + n) % 3 == 0 {
                Footprint::Circle {
                    centre: p,
                    radius_m: 0.35,
                }
            } else {
                Footprint::Rect(Rect::from_centre_size(p, DVec2::new(0.9, 0.5)))
            };
            let solid = Solid {
                prism: Prism {
                    footprint,
                    z_min_m: 0.0,
                    z_max_m: 0.9,
                },
                rgb: [120, 80, 40],
                texture: Texture::Smooth,
                owner: SolidOwner::Wall,
            };
            let ann = fixtures::annotation(Category::Cabinet, types[k], Colour::Brown);
            b.add_object(room, vec![solid], ann);
        }
        let table = fixtures::box_solid(
            Rect::from_centre_size(rect.centre(), DVec2::new(1.4, 0.9)),
            0.0,
            0.75,
            Colour::White,
        );
        let ann = fixtures::annotation(Category::Table, types[k], Colour::White);
        b.add_object(room, vec![table], ann);
    }
    let _ = RoomId(0);
    b.build()
}

fn start_and_goal() -> (DVec2, DVec2) {
    (DVec2::new(0.8, 0.8), DVec2::new(19.2, 14.2))
}

#[divan::bench]
fn navgrid_build(bencher: Bencher) {
    let house = bench_house();
    let config = NavigationConfig::default();
    let grid = NavGrid::new(&house, &config).expect("grid");
    assert_eq!((grid.width_cells(), grid.height_cells()), (400, 300));
    let free = grid.free_cell_count() as f64 / (400.0 * 300.0);
    assert!(free > 0.6 && free < 0.95, "free fraction {free}");
    bencher.bench(|| NavGrid::new(black_box(&house), black_box(&config)));
}

#[divan::bench]
fn geodesic_field(bencher: Bencher) {
    let house = bench_house();
    let nav = Navigator::new(&house, NavigationConfig::default()).expect("navigator");
    let grid = nav.grid();
    let (start, goal) = start_and_goal();
    let field = GeodesicField::from_sources(grid, &[goal]).expect("field");
    let reached = field.reached_cell_count() as f64 / grid.free_cell_count() as f64;
    assert!(reached > 0.95, "reached {reached}");
    let d = field.distance_m(start).expect("reachable");
    assert!(d > (goal - start).length() && d < 40.0, "distance {d}");
    bencher.bench(|| GeodesicField::from_sources(black_box(grid), black_box(&[goal])));
}

#[divan::bench]
fn geodesic_distance_early_exit(bencher: Bencher) {
    let house = bench_house();
    let nav = Navigator::new(&house, NavigationConfig::default()).expect("navigator");
    let grid = nav.grid();
    let (start, _) = start_and_goal();
    let goal = DVec2::new(10.5, 3.0);
    let full = GeodesicField::from_sources(grid, &[goal])
        .expect("field")
        .distance_m(start)
        .expect("reachable");
    let early = geodesic_distance_m(grid, start, goal).expect("reachable");
    assert!((full - early).abs() < 1e-9, "{full} vs {early}");
    bencher.bench(|| geodesic_distance_m(black_box(grid), black_box(start), black_box(goal)));
}

#[divan::bench]
fn path_extraction(bencher: Bencher) {
    let house = bench_house();
    let nav = Navigator::new(&house, NavigationConfig::default()).expect("navigator");
    let (start, goal) = start_and_goal();
    let field = GeodesicField::from_sources(nav.grid(), &[goal]).expect("field");
    let path = field.path_m(start).expect("path");
    assert!(
        path.len() >= 3 && path.len() < 30,
        "{} vertices",
        path.len()
    );
    bencher.bench(|| field.path_m(black_box(start)));
}

#[divan::bench]
fn forward_step_sliding(bencher: Bencher) {
    let house = bench_house();
    let nav = Navigator::new(&house, NavigationConfig::default()).expect("navigator");
    // 45 degrees into the south wall of the first room: a sliding step.
    let pose = Pose2::new(DVec2::new(3.0, 0.2), -std::f64::consts::FRAC_PI_4);
    let r = nav.step(pose, &Action::Forward);
    assert!(r.collided && r.distance_moved_m > 0.1, "{r:?}");
    bencher.bench(|| nav.step(black_box(pose), black_box(&Action::Forward)));
}

#[divan::bench]
fn forward_step_free(bencher: Bencher) {
    let house = bench_house();
    let nav = Navigator::new(&house, NavigationConfig::default()).expect("navigator");
    let pose = Pose2::new(DVec2::new(3.0, 3.0), 0.3);
    let r = nav.step(pose, &Action::Forward);
    assert!(!r.collided, "{r:?}");
    bencher.bench(|| nav.step(black_box(pose), black_box(&Action::Forward)));
}

#[divan::bench]
fn view_points_of_a_table(bencher: Bencher) {
    let house = bench_house();
    let nav = Navigator::new(&house, NavigationConfig::default()).expect("navigator");
    let table = ObjectId(5);
    let config = ViewPointConfig::default();
    let points = view_points(&house, &nav, table, &config).expect("view points");
    assert!(points.len() > 10, "{}", points.len());
    bencher.bench(|| view_points(black_box(&house), black_box(&nav), table, &config));
}
