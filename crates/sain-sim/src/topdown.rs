//! A top-down drawing of a house (north, `+y`, up) with an episode overlay: rooms in their
//! floor colours with labels (placed so that they do not overlap), walls, objects as
//! footprints, the target and its same-category distractors highlighted, view points, the
//! shortest path, a trajectory, start and agent poses.
//!
//! Drawn with the workspace's drawing layer (`sain-draw`): world shapes are mapped to pixels
//! (`ppm` pixels per metre, the house bounds plus a margin) and painted as the pixels whose
//! centres they cover.

use glam::DVec2;
use sain_draw::colour::{darken, lighten};
use sain_draw::labels::{place_labels, LabelBox};
use sain_draw::{Canvas, Rgb};
use sain_types::{Pose2, RgbImage};

use crate::geometry::{Footprint, Rect};
use crate::house::{House, ObjectId};

/// What to draw over the house.
#[derive(Debug, Clone, PartialEq)]
pub struct TopDownOverlay {
    /// Start pose of the episode (green arrow).
    pub start: Option<Pose2>,
    /// Current agent pose (red arrow).
    pub agent: Option<Pose2>,
    /// The target object (thick magenta outline); other objects of its category are outlined
    /// as distractors (orange).
    pub target: Option<ObjectId>,
    /// View points of the target, world frame, metres (small blue dots).
    pub view_points_m: Vec<DVec2>,
    /// Shortest path, world frame, metres (green polyline).
    pub path_m: Vec<DVec2>,
    /// Trajectory actually walked, world frame, metres (blue polyline).
    pub trajectory_m: Vec<DVec2>,
    /// Further objects to outline as distractors, beside the target's category mates.
    pub extra_distractors: Vec<ObjectId>,
    /// Whether to write room names into the rooms.
    pub room_labels: bool,
}

impl Default for TopDownOverlay {
    fn default() -> Self {
        Self {
            start: None,
            agent: None,
            target: None,
            view_points_m: Vec::new(),
            path_m: Vec::new(),
            trajectory_m: Vec::new(),
            extra_distractors: Vec::new(),
            room_labels: true,
        }
    }
}

/// Colour of full-height walls.
pub const WALL_RGB: [u8; 3] = [45, 45, 50];
/// Colour of the target outline.
pub const TARGET_RGB: [u8; 3] = [230, 0, 200];
/// Colour of distractor outlines.
pub const DISTRACTOR_RGB: [u8; 3] = [255, 140, 0];
/// Colour of view points.
pub const VIEW_POINT_RGB: [u8; 3] = [0, 150, 255];
/// Colour of the shortest path.
pub const PATH_RGB: [u8; 3] = [0, 200, 70];
/// Colour of the trajectory.
pub const TRAJECTORY_RGB: [u8; 3] = [40, 60, 230];
/// Colour of the start pose arrow.
pub const START_RGB: [u8; 3] = [0, 130, 0];
/// Colour of the agent pose arrow.
pub const AGENT_RGB: [u8; 3] = [220, 20, 20];
/// Colour of room labels.
pub const LABEL_RGB: [u8; 3] = [20, 20, 20];
/// Background outside the house.
pub const BACKGROUND_RGB: [u8; 3] = [250, 250, 250];

/// Margin around the house, metres.
const MARGIN_M: f64 = 0.5;
/// Largest image side, pixels.
const MAX_SIDE_PX: f64 = 8192.0;

/// The pixel frame of a drawing: the world rectangle it shows and its scale.
#[derive(Debug, Clone, Copy)]
struct Frame {
    /// World x of the left image border, metres.
    x0_m: f64,
    /// World y of the top image border, metres.
    y1_m: f64,
    /// Pixels per metre.
    ppm: f64,
}

impl Frame {
    /// Pixel coordinates (continuous, `y` down) of a world point.
    fn px(&self, p: DVec2) -> (f64, f64) {
        ((p.x - self.x0_m) * self.ppm, (self.y1_m - p.y) * self.ppm)
    }
}

/// The frame and pixel size of a drawing of `house` at `pixels_per_m`.
fn frame_of(house: &House, pixels_per_m: f64) -> (Frame, u32, u32) {
    let mut ppm = if pixels_per_m.is_finite() {
        pixels_per_m.clamp(1.0, 200.0)
    } else {
        20.0
    };
    let mut bounds = house
        .bounds
        .expanded(house.wall_thickness_m / 2.0 + MARGIN_M);
    if !(bounds.min.is_finite() && bounds.max.is_finite()) || bounds.area_m2() <= 0.0 {
        bounds = Rect::from_corners(DVec2::ZERO, DVec2::ONE);
    }
    let size = bounds.size();
    ppm = ppm.min(MAX_SIDE_PX / size.x.max(size.y));
    let width_px = ((size.x * ppm).ceil() as u32).max(1);
    let height_px = ((size.y * ppm).ceil() as u32).max(1);
    let frame = Frame {
        x0_m: bounds.min.x,
        y1_m: bounds.max.y,
        ppm,
    };
    (frame, width_px, height_px)
}

/// The line height of room labels at `ppm` pixels per metre, pixels.
fn label_px(ppm: f64) -> f32 {
    (ppm * 0.5).clamp(11.0, 48.0) as f32
}

/// A room type's name as written on the plan: first letter capital ("Dining room").
fn room_label(name: &str) -> String {
    let mut chars = name.chars();
    match chars.next() {
        Some(first) => first.to_uppercase().chain(chars).collect(),
        None => String::new(),
    }
}

/// The room labels of `house` drawn at `pixels_per_m`, with the boxes they are placed in
/// (pixels): each wants the centre of its room and moves where it would overlap another.
pub fn room_label_boxes(house: &House, pixels_per_m: f64) -> Vec<(String, LabelBox)> {
    let (frame, w, h) = frame_of(house, pixels_per_m);
    let size = label_px(frame.ppm);
    let texts: Vec<String> = house
        .rooms
        .iter()
        .map(|r| room_label(r.room_type.name()))
        .collect();
    let wanted: Vec<LabelBox> = house
        .rooms
        .iter()
        .zip(&texts)
        .map(|(r, t)| {
            let (cx, cy) = frame.px(r.rect.centre());
            let (tw, th) = sain_draw::font::text_size(t, size);
            LabelBox::centred(cx, cy, f64::from(tw), f64::from(th))
        })
        .collect();
    let placed = place_labels(&wanted, f64::from(w), f64::from(h), &[]);
    texts.into_iter().zip(placed).collect()
}

/// Draws `house` seen from above at `pixels_per_m` (clamped to `1..=200`; non-finite values
/// use 20) with `overlay` on top. North (`+y`) is up, east (`+x`) right.
pub fn draw_top_down(house: &House, overlay: &TopDownOverlay, pixels_per_m: f64) -> RgbImage {
    let (frame, width_px, height_px) = frame_of(house, pixels_per_m);
    let mut canvas = Painter {
        canvas: Canvas::new(width_px, height_px, BACKGROUND_RGB),
        frame,
    };
    let ppm = frame.ppm;

    for room in &house.rooms {
        let floor = lighten(room.floor_rgb, 0.35);
        canvas.fill_rect(&room.rect, floor);
    }
    for wall in house.walls.iter().filter(|w| w.prism.z_min_m <= 0.0) {
        canvas.fill_footprint(&wall.prism.footprint, WALL_RGB);
    }
    // Objects: parts from low to high, so that table tops cover their legs.
    let mut parts: Vec<_> = house.objects.iter().flat_map(|o| o.parts.iter()).collect();
    parts.sort_by(|a, b| a.prism.z_max_m.total_cmp(&b.prism.z_max_m));
    let px = 1.0 / ppm;
    for part in &parts {
        canvas.fill_footprint(&part.prism.footprint, part.rgb);
        canvas.outline_footprint(&part.prism.footprint, 0.5 * px, darken(part.rgb, 0.5));
    }

    if overlay.room_labels {
        let size = label_px(ppm);
        for (text, b) in room_label_boxes(house, ppm) {
            canvas.canvas.text(
                b.x.round() as i64,
                b.y.round() as i64,
                &text,
                size,
                LABEL_RGB,
            );
        }
    }

    let target = overlay.target.and_then(|id| house.object(id));
    let mut distractors: Vec<ObjectId> = overlay.extra_distractors.clone();
    if let Some(t) = target {
        distractors.extend(
            house
                .objects_of(t.annotation.category)
                .filter(|o| o.id != t.id)
                .map(|o| o.id),
        );
    }
    for id in distractors {
        if let Some(o) = house.object(id) {
            for part in &o.parts {
                canvas.outline_footprint(&part.prism.footprint, 1.5 * px, DISTRACTOR_RGB);
            }
        }
    }
    if let Some(t) = target {
        for part in &t.parts {
            canvas.outline_footprint(&part.prism.footprint, 2.0 * px, TARGET_RGB);
        }
        canvas.outline_footprint(
            &Footprint::Rect(t.footprint_bounds().expanded(4.0 * px)),
            1.0 * px,
            TARGET_RGB,
        );
    }

    canvas.polyline(&overlay.trajectory_m, 1.2, TRAJECTORY_RGB);
    canvas.polyline(&overlay.path_m, 1.2, PATH_RGB);
    let dot_px = 2.5_f64.max(0.04 * ppm);
    for &p in &overlay.view_points_m {
        let (x, y) = frame.px(p);
        canvas.canvas.disc(x, y, dot_px, VIEW_POINT_RGB);
    }
    let arrow_m = (8.0 * px).max(0.25);
    if let Some(pose) = overlay.start {
        canvas.arrow(pose, arrow_m, START_RGB);
    }
    if let Some(pose) = overlay.agent {
        canvas.arrow(pose, arrow_m, AGENT_RGB);
    }
    let image = canvas.canvas.into_image();
    let (w, h) = (image.width(), image.height());
    RgbImage::from_raw(w, h, image.into_raw()).unwrap_or_else(|_| RgbImage::new(w, h))
}

/// A canvas with the world-to-pixel frame: world shapes in metres.
struct Painter {
    canvas: Canvas,
    frame: Frame,
}

impl Painter {
    /// The pixels whose centres lie in the world rectangle `r`.
    fn fill_rect(&mut self, r: &Rect, rgb: Rgb) {
        let (xa, ya) = self.frame.px(DVec2::new(r.min.x, r.max.y));
        let (xb, yb) = self.frame.px(DVec2::new(r.max.x, r.min.y));
        self.canvas.fill_box(xa, ya, xb, yb, rgb);
    }

    fn fill_footprint(&mut self, fp: &Footprint, rgb: Rgb) {
        match *fp {
            Footprint::Rect(r) => self.fill_rect(&r, rgb),
            Footprint::Circle { centre, radius_m } => {
                let (x, y) = self.frame.px(centre);
                let r = radius_m * self.frame.ppm;
                if r < 0.5 {
                    self.canvas.fill_box(x, y, x, y, rgb);
                } else {
                    self.canvas.ring(x, y, 0.0, r, rgb);
                }
            }
        }
    }

    /// A band of half-width `half_m` centred on the boundary of `fp`.
    fn outline_footprint(&mut self, fp: &Footprint, half_m: f64, rgb: Rgb) {
        match *fp {
            Footprint::Rect(r) => {
                let (lo, hi) = (r.min, r.max);
                let h = DVec2::splat(half_m);
                for (a, b) in [
                    (DVec2::new(lo.x, lo.y), DVec2::new(hi.x, lo.y)),
                    (DVec2::new(lo.x, hi.y), DVec2::new(hi.x, hi.y)),
                    (DVec2::new(lo.x, lo.y), DVec2::new(lo.x, hi.y)),
                    (DVec2::new(hi.x, lo.y), DVec2::new(hi.x, hi.y)),
                ] {
                    self.fill_rect(&Rect::from_corners(a - h, b + h), rgb);
                }
            }
            Footprint::Circle { centre, radius_m } => {
                let (x, y) = self.frame.px(centre);
                let ppm = self.frame.ppm;
                let inner = (radius_m - half_m) * ppm;
                let outer = ((radius_m + half_m) * ppm).max(0.5);
                self.canvas.ring(x, y, inner, outer, rgb);
            }
        }
    }

    /// A polyline through world points, `half_px` pixels to either side.
    fn polyline(&mut self, points: &[DVec2], half_px: f64, rgb: Rgb) {
        let pts: Vec<(f64, f64)> = points.iter().map(|p| self.frame.px(*p)).collect();
        self.canvas.polyline(&pts, half_px, rgb, 1.0);
    }

    /// A triangle pointing along the pose's heading, `length_m` long, centred on the pose.
    fn arrow(&mut self, pose: Pose2, length_m: f64, rgb: Rgb) {
        let f = pose.heading();
        let l = f.perp();
        let c = pose.position_m;
        let tip = c + f * (0.6 * length_m);
        let back_l = c - f * (0.4 * length_m) + l * (0.35 * length_m);
        let back_r = c - f * (0.4 * length_m) - l * (0.35 * length_m);
        let corners = [
            self.frame.px(tip),
            self.frame.px(back_l),
            self.frame.px(back_r),
        ];
        self.canvas.polygon(&corners, rgb);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builder::fixtures;
    use crate::catalogue::{Category, Colour, RoomType};
    use crate::house::RoomId;

    /// Pixel of a world point at `ppm` for `house` (same mapping as the drawing).
    fn pixel(house: &House, ppm: f64, p: DVec2) -> (u32, u32) {
        let b = house
            .bounds
            .expanded(house.wall_thickness_m / 2.0 + MARGIN_M);
        (
            ((p.x - b.min.x) * ppm).floor() as u32,
            ((b.max.y - p.y) * ppm).floor() as u32,
        )
    }

    fn two_cubes() -> House {
        let mut b = fixtures::empty_room(6.0, 4.0);
        for x in [1.5, 4.5] {
            b.add_object(
                RoomId(0),
                vec![fixtures::box_solid(
                    Rect::from_centre_size(DVec2::new(x, 2.0), DVec2::ONE),
                    0.0,
                    1.0,
                    Colour::Red,
                )],
                fixtures::annotation(Category::Cabinet, RoomType::LivingRoom, Colour::Red),
            );
        }
        b.build()
    }

    #[test]
    fn target_and_distractor_outlines_where_expected() {
        let house = two_cubes();
        let ppm = 20.0;
        let overlay = TopDownOverlay {
            target: Some(ObjectId(1)),
            room_labels: false,
            ..Default::default()
        };
        let img = draw_top_down(&house, &overlay, ppm);
        // Left edge of the target cube (x = 1.0), mid height.
        let (u, v) = pixel(&house, ppm, DVec2::new(1.0, 2.0));
        assert_eq!(img.get(u, v), Some(TARGET_RGB));
        // Its inside keeps the object colour.
        let (u, v) = pixel(&house, ppm, DVec2::new(1.5, 2.0));
        assert_eq!(img.get(u, v), Some(Colour::Red.rgb()));
        // The other cabinet is a distractor.
        let (u, v) = pixel(&house, ppm, DVec2::new(4.0, 2.0));
        assert_eq!(img.get(u, v), Some(DISTRACTOR_RGB));
        // Without a target neither outline appears anywhere.
        let plain = draw_top_down(&house, &TopDownOverlay::default(), ppm);
        assert!(!plain
            .as_raw()
            .chunks_exact(3)
            .any(|p| p == TARGET_RGB || p == DISTRACTOR_RGB));
    }

    #[test]
    fn path_trajectory_points_and_poses_are_drawn_north_up() {
        let house = fixtures::empty_room(6.0, 4.0).build();
        let ppm = 20.0;
        let overlay = TopDownOverlay {
            path_m: vec![DVec2::new(0.5, 0.5), DVec2::new(5.5, 0.5)],
            trajectory_m: vec![DVec2::new(0.5, 3.5), DVec2::new(5.5, 3.5)],
            view_points_m: vec![DVec2::new(3.0, 2.0)],
            start: Some(Pose2::new(DVec2::new(1.0, 2.0), 0.0)),
            agent: Some(Pose2::new(DVec2::new(5.0, 2.0), 0.0)),
            room_labels: false,
            ..Default::default()
        };
        let img = draw_top_down(&house, &overlay, ppm);
        let at = |p: DVec2| {
            let (u, v) = pixel(&house, ppm, p);
            img.get(u, v)
        };
        assert_eq!(at(DVec2::new(3.0, 0.5)), Some(PATH_RGB));
        assert_eq!(at(DVec2::new(3.0, 3.5)), Some(TRAJECTORY_RGB));
        assert_eq!(at(DVec2::new(3.0, 2.0)), Some(VIEW_POINT_RGB));
        assert_eq!(at(DVec2::new(1.0, 2.0)), Some(START_RGB));
        assert_eq!(at(DVec2::new(5.0, 2.0)), Some(AGENT_RGB));
        // North up: the path (small y) lies below the trajectory (large y) in the image.
        let (_, v_path) = pixel(&house, ppm, DVec2::new(3.0, 0.5));
        let (_, v_traj) = pixel(&house, ppm, DVec2::new(3.0, 3.5));
        assert!(v_path > v_traj);
        // The arrow points along +x: filled ahead of the pose, not behind.
        assert_eq!(at(DVec2::new(5.12, 2.0)), Some(AGENT_RGB));
        assert_ne!(at(DVec2::new(4.8, 2.3)), Some(AGENT_RGB));
        // Walls are dark, outside is background.
        assert_eq!(at(DVec2::new(3.0, 4.0)), Some(WALL_RGB));
        assert_eq!(img.get(0, 0), Some(BACKGROUND_RGB));
    }

    #[test]
    fn rooms_are_labelled_and_size_follows_the_scale() {
        let house = fixtures::two_rooms(4.0).build();
        let with = draw_top_down(&house, &TopDownOverlay::default(), 30.0);
        let without = draw_top_down(
            &house,
            &TopDownOverlay {
                room_labels: false,
                ..Default::default()
            },
            30.0,
        );
        let count = |img: &RgbImage| {
            img.as_raw()
                .chunks_exact(3)
                .filter(|p| p.iter().zip(LABEL_RGB).all(|(a, b)| a.abs_diff(b) < 20))
                .count()
        };
        assert!(count(&with) > 10, "{}", count(&with));
        assert_eq!(count(&without), 0);
        let changed = with
            .as_raw()
            .chunks_exact(3)
            .zip(without.as_raw().chunks_exact(3))
            .filter(|(a, b)| a != b)
            .count();
        assert!(changed > 100, "{changed}");
        // Image size: (8 + 0.1 + 1) m x (4 + 0.1 + 1) m at 30 px/m.
        assert!(
            (273..=274).contains(&with.width_px()),
            "{}",
            with.width_px()
        );
        assert!(
            (153..=154).contains(&with.height_px()),
            "{}",
            with.height_px()
        );
        // The doorway between the rooms is open (not wall-coloured) at floor level.
        let (u, v) = pixel(&house, 30.0, DVec2::new(4.0, 2.0));
        assert_ne!(with.get(u, v), Some(WALL_RGB));
        let (u, v) = pixel(&house, 30.0, DVec2::new(4.0, 0.8));
        assert_eq!(with.get(u, v), Some(WALL_RGB));
    }

    #[test]
    fn every_letter_of_room_names_has_a_glyph() {
        use ab_glyph::Font;
        let font = sain_draw::font::font().expect("the embedded font");
        for t in RoomType::ALL {
            for c in room_label(t.name()).chars() {
                assert_ne!(font.glyph_id(c).0, 0, "{c}");
            }
        }
        assert_eq!(room_label("dining room"), "Dining room");
        assert_eq!(room_label(""), "");
    }

    #[test]
    fn room_labels_of_generated_houses_do_not_overlap() {
        let config = crate::generator::GeneratorConfig::default();
        for seed in 0..12 {
            let house = crate::generator::generate_house(seed, &config).expect("house");
            for ppm in [20.0, 50.0, 100.0] {
                let boxes = room_label_boxes(&house, ppm);
                assert_eq!(boxes.len(), house.rooms.len());
                for (i, (ta, a)) in boxes.iter().enumerate() {
                    for (tb, b) in &boxes[i + 1..] {
                        assert_eq!(
                            a.overlap_area(b),
                            0.0,
                            "seed {seed}: {ta} {a:?} / {tb} {b:?}"
                        );
                    }
                }
            }
        }
        // Two small rooms side by side: centred, their names would collide; placed, they
        // do not.
        let house = fixtures::two_rooms(1.5).build();
        let boxes = room_label_boxes(&house, 100.0);
        let (frame, _, _) = frame_of(&house, 100.0);
        let centred: Vec<LabelBox> = house
            .rooms
            .iter()
            .zip(&boxes)
            .map(|(r, (_, b))| {
                let (cx, cy) = frame.px(r.rect.centre());
                LabelBox::centred(cx, cy, b.w, b.h)
            })
            .collect();
        assert!(centred[0].overlap_area(&centred[1]) > 0.0, "{centred:?}");
        assert_eq!(boxes[0].1.overlap_area(&boxes[1].1), 0.0, "{boxes:?}");
    }
}
