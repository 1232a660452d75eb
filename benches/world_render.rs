//! Renders 640x480 RGB + depth + instance-id frames of a furnished six-room house.
//!
//! The house is built here with `HouseBuilder` (independent of the procedural generator):
//! six rooms in a 3 x 2 grid joined by doorways (some with lintels) and 30 multi-part objects
//! (tables and chairs with legs, round stools, lamps and plants, sofas, beds, cabinets,
//! shelves, pictures). Each benchmark renders one pose into a reused frame on one thread.
//!
//! Run: `CARGO_TARGET_DIR=target cargo bench --bench world_render`

use glam::DVec2;
use sain_sim::builder::fixtures;
use sain_sim::render::{Frame, Renderer};
use sain_sim::{
    Category, Colour, Doorway, Footprint, House, HouseBuilder, Prism, Rect, RoomId, RoomType,
    Solid, SolidOwner, Texture,
};
use sain_types::{CameraConfig, Pose2};

fn main() {
    divan::main();
}

fn solid(footprint: Footprint, z0: f64, z1: f64, colour: Colour, texture: Texture) -> Solid {
    Solid {
        prism: Prism {
            footprint,
            z_min_m: z0,
            z_max_m: z1,
        },
        rgb: colour.rgb(),
        texture,
        owner: SolidOwner::Wall,
    }
}

fn rect(cx: f64, cy: f64, w: f64, d: f64) -> Footprint {
    Footprint::Rect(Rect::from_centre_size(DVec2::new(cx, cy), DVec2::new(w, d)))
}

fn circle(cx: f64, cy: f64, r: f64) -> Footprint {
    Footprint::Circle {
        centre: DVec2::new(cx, cy),
        radius_m: r,
    }
}

/// A top on four legs.
fn legged(cx: f64, cy: f64, w: f64, d: f64, h: f64, colour: Colour, tex: Texture) -> Vec<Solid> {
    let mut parts = vec![solid(rect(cx, cy, w, d), h - 0.05, h, colour, tex)];
    for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)] {
        parts.push(solid(
            rect(
                cx + sx * (w / 2.0 - 0.04),
                cy + sy * (d / 2.0 - 0.04),
                0.05,
                0.05,
            ),
            0.0,
            h - 0.05,
            Colour::DarkBrown,
            Texture::Smooth,
        ));
    }
    parts
}

fn chair(cx: f64, cy: f64, colour: Colour) -> Vec<Solid> {
    let mut parts = legged(cx, cy, 0.45, 0.45, 0.46, colour, Texture::Smooth);
    parts.push(solid(
        rect(cx, cy + 0.2, 0.45, 0.05),
        0.46,
        0.95,
        colour,
        Texture::Striped,
    ));
    parts
}

fn sofa(cx: f64, cy: f64, colour: Colour) -> Vec<Solid> {
    vec![
        solid(rect(cx, cy, 2.0, 0.9), 0.0, 0.45, colour, Texture::Dotted),
        solid(
            rect(cx, cy + 0.35, 2.0, 0.2),
            0.45,
            0.9,
            colour,
            Texture::Smooth,
        ),
        solid(
            rect(cx - 0.95, cy, 0.15, 0.9),
            0.45,
            0.65,
            colour,
            Texture::Smooth,
        ),
        solid(
            rect(cx + 0.95, cy, 0.15, 0.9),
            0.45,
            0.65,
            colour,
            Texture::Smooth,
        ),
    ]
}

fn lamp(cx: f64, cy: f64) -> Vec<Solid> {
    vec![
        solid(
            circle(cx, cy, 0.15),
            0.0,
            0.03,
            Colour::Black,
            Texture::Smooth,
        ),
        solid(
            circle(cx, cy, 0.02),
            0.03,
            1.45,
            Colour::Silver,
            Texture::Smooth,
        ),
        solid(
            circle(cx, cy, 0.2),
            1.45,
            1.75,
            Colour::Yellow,
            Texture::Smooth,
        ),
    ]
}

fn plant(cx: f64, cy: f64) -> Vec<Solid> {
    vec![
        solid(
            circle(cx, cy, 0.18),
            0.0,
            0.35,
            Colour::Orange,
            Texture::Striped,
        ),
        solid(
            circle(cx, cy, 0.3),
            0.35,
            1.1,
            Colour::Green,
            Texture::Dotted,
        ),
    ]
}

fn block(cx: f64, cy: f64, w: f64, d: f64, h: f64, colour: Colour, tex: Texture) -> Vec<Solid> {
    vec![solid(rect(cx, cy, w, d), 0.0, h, colour, tex)]
}

fn bed(cx: f64, cy: f64) -> Vec<Solid> {
    vec![
        solid(
            rect(cx, cy, 1.6, 2.0),
            0.0,
            0.5,
            Colour::White,
            Texture::Checkered,
        ),
        solid(
            rect(cx, cy + 0.97, 1.6, 0.06),
            0.0,
            1.0,
            Colour::Brown,
            Texture::WoodGrain,
        ),
    ]
}

/// Six 4 m x 4 m rooms in a 3 x 2 grid, doorways between neighbours, 30 objects.
fn furnished_house() -> House {
    let room_m = 4.0;
    let bounds = Rect::from_corners(DVec2::ZERO, DVec2::new(3.0 * room_m, 2.0 * room_m));
    let mut b = HouseBuilder::new(7, bounds, 2.6, 0.1);
    let types = [
        RoomType::LivingRoom,
        RoomType::Kitchen,
        RoomType::DiningRoom,
        RoomType::Bedroom,
        RoomType::Office,
        RoomType::Bathroom,
    ];
    let floors = [
        [150, 115, 80],
        [200, 200, 195],
        [170, 130, 90],
        [120, 100, 90],
        [140, 140, 150],
        [210, 215, 220],
    ];
    let walls = [
        [225, 215, 195],
        [235, 235, 225],
        [210, 200, 180],
        [200, 210, 230],
        [220, 220, 220],
        [230, 240, 240],
    ];
    let mut rooms = Vec::new();
    for (i, t) in types.iter().enumerate() {
        let (ix, iy) = ((i % 3) as f64, (i / 3) as f64);
        let r = Rect::from_corners(
            DVec2::new(ix * room_m, iy * room_m),
            DVec2::new((ix + 1.0) * room_m, (iy + 1.0) * room_m),
        );
        rooms.push(b.add_room(*t, r, floors[i], walls[i]));
    }
    let mut door = |a: usize, c: usize, centre: DVec2, along_x: bool, lintel: Option<f64>| {
        b.add_doorway(Doorway {
            rooms: [rooms[a], rooms[c]],
            centre_m: centre,
            width_m: 1.0,
            wall_along_x: along_x,
            lintel_height_m: lintel,
        });
    };
    door(0, 1, DVec2::new(4.0, 2.0), false, Some(2.1));
    door(1, 2, DVec2::new(8.0, 1.5), false, None);
    door(0, 3, DVec2::new(2.0, 4.0), true, Some(2.1));
    door(1, 4, DVec2::new(6.0, 4.0), true, None);
    door(4, 5, DVec2::new(8.0, 6.0), false, Some(2.2));
    let r = |i: usize| RoomId(i as u32);
    let wood = Texture::WoodGrain;
    let objects: Vec<(RoomId, Vec<Solid>, Category, Colour)> = vec![
        // Living room.
        (
            r(0),
            sofa(2.0, 3.3, Colour::Blue),
            Category::Sofa,
            Colour::Blue,
        ),
        (
            r(0),
            legged(2.0, 2.0, 1.0, 0.6, 0.45, Colour::Brown, wood),
            Category::CoffeeTable,
            Colour::Brown,
        ),
        (r(0), lamp(0.4, 3.5), Category::Lamp, Colour::Yellow),
        (r(0), plant(3.5, 0.5), Category::Plant, Colour::Green),
        (
            r(0),
            block(2.0, 0.2, 1.4, 0.3, 0.5, Colour::Black, Texture::Smooth),
            Category::Cabinet,
            Colour::Black,
        ),
        (
            r(0),
            block(2.0, 0.25, 1.0, 0.08, 0.6, Colour::Black, Texture::Smooth)
                .into_iter()
                .map(|mut s| {
                    s.prism.z_min_m = 0.55;
                    s.prism.z_max_m = 1.15;
                    s
                })
                .collect(),
            Category::Tv,
            Colour::Black,
        ),
        // Kitchen.
        (
            r(1),
            block(4.35, 0.5, 0.6, 0.8, 1.8, Colour::Silver, Texture::Smooth),
            Category::Refrigerator,
            Colour::Silver,
        ),
        (
            r(1),
            block(5.2, 0.35, 0.6, 0.6, 0.9, Colour::White, Texture::Checkered),
            Category::Oven,
            Colour::White,
        ),
        (
            r(1),
            block(6.0, 0.35, 0.8, 0.6, 0.9, Colour::Beige, Texture::Smooth),
            Category::Sink,
            Colour::Beige,
        ),
        (
            r(1),
            legged(6.0, 2.4, 1.2, 0.8, 0.75, Colour::Brown, wood),
            Category::Table,
            Colour::Brown,
        ),
        (
            r(1),
            chair(6.0, 3.1, Colour::Red),
            Category::Chair,
            Colour::Red,
        ),
        (
            r(1),
            chair(5.1, 2.4, Colour::Red),
            Category::Chair,
            Colour::Red,
        ),
        (
            r(1),
            block(7.0, 3.6, 0.4, 0.4, 0.6, Colour::Grey, Texture::Smooth),
            Category::Stool,
            Colour::Grey,
        ),
        // Dining room.
        (
            r(2),
            legged(10.0, 2.0, 1.6, 0.9, 0.75, Colour::DarkBrown, wood),
            Category::Table,
            Colour::DarkBrown,
        ),
        (
            r(2),
            chair(10.0, 2.8, Colour::Green),
            Category::Chair,
            Colour::Green,
        ),
        (
            r(2),
            chair(9.4, 2.8, Colour::Green),
            Category::Chair,
            Colour::Green,
        ),
        (
            r(2),
            chair(10.6, 2.8, Colour::Green),
            Category::Chair,
            Colour::Green,
        ),
        (
            r(2),
            vec![solid(
                circle(11.4, 0.6, 0.2),
                0.0,
                0.5,
                Colour::Purple,
                Texture::Striped,
            )],
            Category::Stool,
            Colour::Purple,
        ),
        (
            r(2),
            block(11.8, 2.0, 0.3, 1.0, 0.05, Colour::Yellow, Texture::Smooth)
                .into_iter()
                .map(|mut s| {
                    s.prism.z_min_m = 1.2;
                    s.prism.z_max_m = 1.8;
                    s.prism.footprint = rect(11.92, 2.0, 0.04, 1.0);
                    s
                })
                .collect(),
            Category::Picture,
            Colour::Yellow,
        ),
        // Bedroom.
        (r(3), bed(1.5, 6.9), Category::Bed, Colour::White),
        (
            r(3),
            block(0.3, 7.6, 0.4, 0.4, 0.55, Colour::Brown, wood),
            Category::Nightstand,
            Colour::Brown,
        ),
        (
            r(3),
            block(3.6, 5.5, 0.6, 1.2, 2.0, Colour::Beige, wood),
            Category::Wardrobe,
            Colour::Beige,
        ),
        (r(3), plant(3.5, 7.5), Category::Plant, Colour::Green),
        // Office.
        (
            r(4),
            legged(6.0, 7.5, 1.4, 0.7, 0.75, Colour::Grey, Texture::Smooth),
            Category::Desk,
            Colour::Grey,
        ),
        (
            r(4),
            chair(6.0, 6.8, Colour::Black),
            Category::Chair,
            Colour::Black,
        ),
        (
            r(4),
            block(4.25, 6.0, 0.4, 1.2, 1.9, Colour::Brown, wood),
            Category::Bookshelf,
            Colour::Brown,
        ),
        (r(4), lamp(7.5, 7.5), Category::Lamp, Colour::Yellow),
        // Bathroom.
        (
            r(5),
            block(10.0, 7.55, 1.7, 0.8, 0.55, Colour::White, Texture::Smooth),
            Category::Bathtub,
            Colour::White,
        ),
        (
            r(5),
            block(11.7, 5.0, 0.5, 0.6, 0.45, Colour::White, Texture::Smooth),
            Category::Toilet,
            Colour::White,
        ),
        (
            r(5),
            block(9.0, 4.3, 0.6, 0.45, 0.85, Colour::Silver, Texture::Dotted),
            Category::Sink,
            Colour::Silver,
        ),
    ];
    for (room, parts, category, colour) in objects {
        b.add_object(
            room,
            parts,
            fixtures::annotation(category, RoomType::LivingRoom, colour),
        );
    }
    b.build()
}

/// Poses looking across rooms, through doorways and at furniture.
fn poses() -> Vec<Pose2> {
    vec![
        Pose2::new(DVec2::new(0.8, 1.0), 0.6),
        Pose2::new(DVec2::new(3.0, 2.0), 0.0),
        Pose2::new(DVec2::new(6.0, 1.5), 1.57),
        Pose2::new(DVec2::new(11.0, 3.5), -2.6),
        Pose2::new(DVec2::new(5.0, 5.5), 0.3),
    ]
}

#[divan::bench(args = [0, 1, 2, 3, 4])]
fn render_into_640x480(bencher: divan::Bencher, pose_index: usize) {
    let house = furnished_house();
    assert!(house.objects.len() >= 30, "{} objects", house.objects.len());
    let renderer = Renderer::new(&house, CameraConfig::default()).expect("default camera");
    let pose = poses()[pose_index];
    let mut frame = Frame::new(640, 480);
    renderer.render_into(pose, &mut frame);
    // Check the result once: real depth structure and some objects in view.
    let depth = frame.depth_m.as_raw_m();
    let (lo, hi) = depth
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), &d| (a.min(d), b.max(d)));
    assert!(hi - lo > 1.0, "flat depth {lo}..{hi}");
    let object_px = frame
        .instance_ids
        .as_raw()
        .iter()
        .filter(|&&i| i != 0)
        .count();
    assert!(object_px > 1000, "only {object_px} object pixels");
    bencher.bench_local(|| renderer.render_into(divan::black_box(pose), &mut frame));
}
