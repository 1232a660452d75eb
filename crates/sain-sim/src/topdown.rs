//! A top-down drawing of a house (north, `+y`, up) with an episode overlay: rooms in their
//! floor colours with labels, walls, objects as footprints, the target and its same-category
//! distractors highlighted, view points, the shortest path, a trajectory, start and agent
//! poses.
//!
//! Drawing works in world units: every shape is a predicate or distance function on the world
//! point at a pixel centre, evaluated over the shape's pixel bounding box. Simple, exact at
//! any scale, and fast enough for images of a few hundred pixels a side.

use glam::DVec2;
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

/// Draws `house` seen from above at `pixels_per_m` (clamped to `1..=200`; non-finite values
/// use 20) with `overlay` on top. North (`+y`) is up, east (`+x`) right.
pub fn draw_top_down(house: &House, overlay: &TopDownOverlay, pixels_per_m: f64) -> RgbImage {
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
    let mut canvas = Canvas::new(bounds, ppm);
    canvas.fill_all(BACKGROUND_RGB);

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
        let scale = (ppm / 12.0).round().clamp(1.0, 8.0) as i64;
        for room in &house.rooms {
            let label = room.room_type.name().to_ascii_uppercase();
            canvas.text_centred(room.rect.centre(), &label, scale, LABEL_RGB);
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

    canvas.polyline(&overlay.trajectory_m, 1.2 * px, TRAJECTORY_RGB);
    canvas.polyline(&overlay.path_m, 1.2 * px, PATH_RGB);
    let dot_m = (2.5 * px).max(0.04);
    for &p in &overlay.view_points_m {
        canvas.fill_disc(p, dot_m, VIEW_POINT_RGB);
    }
    let arrow_m = (8.0 * px).max(0.25);
    if let Some(pose) = overlay.start {
        canvas.arrow(pose, arrow_m, START_RGB);
    }
    if let Some(pose) = overlay.agent {
        canvas.arrow(pose, arrow_m, AGENT_RGB);
    }
    canvas.into_image()
}

/// `c` moved towards white by `amount` in `[0, 1]`.
fn lighten(c: [u8; 3], amount: f64) -> [u8; 3] {
    c.map(|x| (x as f64 + (255.0 - x as f64) * amount).round() as u8)
}

/// `c` scaled by `factor` in `[0, 1]`.
fn darken(c: [u8; 3], factor: f64) -> [u8; 3] {
    c.map(|x| (x as f64 * factor).round() as u8)
}

/// Signed distance from `p` to the boundary of `fp` (negative inside), metres.
fn footprint_sdf(fp: &Footprint, p: DVec2) -> f64 {
    match *fp {
        Footprint::Rect(r) => {
            let c = r.centre();
            let half = r.size() * 0.5;
            let q = (p - c).abs() - half;
            q.max(DVec2::ZERO).length() + q.x.max(q.y).min(0.0)
        }
        Footprint::Circle { centre, radius_m } => (p - centre).length() - radius_m,
    }
}

/// Distance from `p` to the segment `a`-`b`, metres.
fn segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let len2 = ab.length_squared();
    let s = if len2 > 0.0 {
        ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * s)).length()
}

/// Whether `p` lies inside the triangle `a, b, c` (either winding).
fn in_triangle(p: DVec2, a: DVec2, b: DVec2, c: DVec2) -> bool {
    let d1 = (b - a).perp_dot(p - a);
    let d2 = (c - b).perp_dot(p - b);
    let d3 = (a - c).perp_dot(p - c);
    let neg = d1 < 0.0 || d2 < 0.0 || d3 < 0.0;
    let pos = d1 > 0.0 || d2 > 0.0 || d3 > 0.0;
    !(neg && pos)
}

/// 3x5 glyphs of the capital letters, one row of three bits per byte (bit 2 = left column).
fn glyph(c: char) -> Option<[u8; 5]> {
    let g = match c {
        'A' => [2, 5, 7, 5, 5],
        'B' => [6, 5, 6, 5, 6],
        'C' => [3, 4, 4, 4, 3],
        'D' => [6, 5, 5, 5, 6],
        'E' => [7, 4, 6, 4, 7],
        'F' => [7, 4, 6, 4, 4],
        'G' => [3, 4, 5, 5, 3],
        'H' => [5, 5, 7, 5, 5],
        'I' => [7, 2, 2, 2, 7],
        'J' => [1, 1, 1, 5, 2],
        'K' => [5, 5, 6, 5, 5],
        'L' => [4, 4, 4, 4, 7],
        'M' => [5, 7, 7, 5, 5],
        'N' => [6, 5, 5, 5, 5],
        'O' => [2, 5, 5, 5, 2],
        'P' => [6, 5, 6, 4, 4],
        'Q' => [2, 5, 5, 6, 3],
        'R' => [6, 5, 6, 5, 5],
        'S' => [3, 4, 2, 1, 6],
        'T' => [7, 2, 2, 2, 2],
        'U' => [5, 5, 5, 5, 7],
        'V' => [5, 5, 5, 5, 2],
        'W' => [5, 5, 7, 7, 5],
        'X' => [5, 5, 2, 5, 5],
        'Y' => [5, 5, 2, 2, 2],
        'Z' => [7, 1, 2, 4, 7],
        ' ' => [0, 0, 0, 0, 0],
        _ => return None,
    };
    Some(g)
}

/// An RGB raster over a world rectangle, north up.
struct Canvas {
    width_px: usize,
    height_px: usize,
    data: Vec<u8>,
    /// World x of the left image border, metres.
    x0_m: f64,
    /// World y of the top image border, metres.
    y1_m: f64,
    ppm: f64,
}

impl Canvas {
    fn new(bounds: Rect, ppm: f64) -> Self {
        let size = bounds.size();
        let width_px = ((size.x * ppm).ceil() as usize).max(1);
        let height_px = ((size.y * ppm).ceil() as usize).max(1);
        Self {
            width_px,
            height_px,
            data: vec![0; width_px * height_px * 3],
            x0_m: bounds.min.x,
            y1_m: bounds.max.y,
            ppm,
        }
    }

    fn into_image(self) -> RgbImage {
        let (w, h) = (self.width_px as u32, self.height_px as u32);
        RgbImage::from_raw(w, h, self.data).unwrap_or_else(|_| RgbImage::new(w, h))
    }

    fn fill_all(&mut self, rgb: [u8; 3]) {
        for px in self.data.chunks_exact_mut(3) {
            px.copy_from_slice(&rgb);
        }
    }

    /// World point at the centre of pixel `(i, j)`.
    fn world_at(&self, i: usize, j: usize) -> DVec2 {
        DVec2::new(
            self.x0_m + (i as f64 + 0.5) / self.ppm,
            self.y1_m - (j as f64 + 0.5) / self.ppm,
        )
    }

    /// Pixel of a world point (may lie outside the image).
    fn pixel_of(&self, p: DVec2) -> (f64, f64) {
        ((p.x - self.x0_m) * self.ppm, (self.y1_m - p.y) * self.ppm)
    }

    fn put(&mut self, i: usize, j: usize, rgb: [u8; 3]) {
        if i < self.width_px && j < self.height_px {
            let k = (j * self.width_px + i) * 3;
            if let Some(px) = self.data.get_mut(k..k + 3) {
                px.copy_from_slice(&rgb);
            }
        }
    }

    /// Sets every pixel of the world box `area` whose centre satisfies `inside`; when none
    /// does (a shape thinner than a pixel), the pixel at the box centre is set.
    fn fill_where(&mut self, area: Rect, rgb: [u8; 3], inside: impl Fn(DVec2) -> bool) {
        let (xa, ya) = self.pixel_of(DVec2::new(area.min.x, area.max.y));
        let (xb, yb) = self.pixel_of(DVec2::new(area.max.x, area.min.y));
        let clamp_x = |v: f64| v.clamp(0.0, self.width_px as f64) as usize;
        let clamp_y = |v: f64| v.clamp(0.0, self.height_px as f64) as usize;
        let (i0, i1) = (clamp_x(xa.floor()), clamp_x(xb.ceil()));
        let (j0, j1) = (clamp_y(ya.floor()), clamp_y(yb.ceil()));
        let mut any = false;
        for j in j0..j1 {
            for i in i0..i1 {
                if inside(self.world_at(i, j)) {
                    self.put(i, j, rgb);
                    any = true;
                }
            }
        }
        if !any {
            let (ci, cj) = self.pixel_of(area.centre());
            if ci >= 0.0 && cj >= 0.0 {
                self.put(ci as usize, cj as usize, rgb);
            }
        }
    }

    fn fill_rect(&mut self, r: &Rect, rgb: [u8; 3]) {
        let r = *r;
        self.fill_where(r, rgb, |p| r.contains(p));
    }

    fn fill_footprint(&mut self, fp: &Footprint, rgb: [u8; 3]) {
        let fp = *fp;
        self.fill_where(fp.bounds(), rgb, |p| footprint_sdf(&fp, p) <= 0.0);
    }

    /// A band of half-width `half_m` centred on the boundary of `fp`.
    fn outline_footprint(&mut self, fp: &Footprint, half_m: f64, rgb: [u8; 3]) {
        let fp = *fp;
        let area = fp.bounds().expanded(half_m + 1.0 / self.ppm);
        self.fill_where(area, rgb, |p| footprint_sdf(&fp, p).abs() <= half_m);
    }

    fn fill_disc(&mut self, centre: DVec2, radius_m: f64, rgb: [u8; 3]) {
        self.fill_footprint(&Footprint::Circle { centre, radius_m }, rgb);
    }

    fn polyline(&mut self, points: &[DVec2], half_m: f64, rgb: [u8; 3]) {
        for pair in points.windows(2) {
            if let [a, b] = *pair {
                let area = Rect::from_corners(a, b).expanded(half_m + 1.0 / self.ppm);
                self.fill_where(area, rgb, |p| segment_distance(p, a, b) <= half_m);
            }
        }
    }

    /// A triangle pointing along the pose's heading, `length_m` long, centred on the pose.
    fn arrow(&mut self, pose: Pose2, length_m: f64, rgb: [u8; 3]) {
        let f = pose.heading();
        let l = f.perp();
        let c = pose.position_m;
        let tip = c + f * (0.6 * length_m);
        let back_l = c - f * (0.4 * length_m) + l * (0.35 * length_m);
        let back_r = c - f * (0.4 * length_m) - l * (0.35 * length_m);
        let area = Rect::from_corners(c, c).expanded(length_m);
        self.fill_where(area, rgb, |p| in_triangle(p, tip, back_l, back_r));
    }

    /// Writes `text` in the 3x5 font, `scale` pixels per font pixel, centred on `centre`.
    fn text_centred(&mut self, centre: DVec2, text: &str, scale: i64, rgb: [u8; 3]) {
        let glyphs: Vec<[u8; 5]> = text.chars().filter_map(glyph).collect();
        let n = glyphs.len() as i64;
        if n == 0 {
            return;
        }
        let width = (n * 4 - 1) * scale;
        let height = 5 * scale;
        let (cx, cy) = self.pixel_of(centre);
        let left = cx.round() as i64 - width / 2;
        let top = cy.round() as i64 - height / 2;
        for (k, g) in glyphs.iter().enumerate() {
            for (row, bits) in g.iter().enumerate() {
                for col in 0..3i64 {
                    if bits >> (2 - col) & 1 == 0 {
                        continue;
                    }
                    let x0 = left + (k as i64 * 4 + col) * scale;
                    let y0 = top + row as i64 * scale;
                    for dy in 0..scale {
                        for dx in 0..scale {
                            let (x, y) = (x0 + dx, y0 + dy);
                            if x >= 0 && y >= 0 {
                                self.put(x as usize, y as usize, rgb);
                            }
                        }
                    }
                }
            }
        }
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
                .filter(|p| *p == LABEL_RGB)
                .count()
        };
        assert!(count(&with) > 50, "{}", count(&with));
        assert_eq!(count(&without), 0);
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
        for t in RoomType::ALL {
            for c in t.name().to_ascii_uppercase().chars() {
                assert!(glyph(c).is_some(), "{c}");
            }
        }
        assert!(glyph('?').is_none());
    }

    #[test]
    fn shape_helpers() {
        let r = Footprint::Rect(Rect::from_corners(DVec2::ZERO, DVec2::new(2.0, 1.0)));
        assert!((footprint_sdf(&r, DVec2::new(1.0, 0.5)) + 0.5).abs() < 1e-12);
        assert!((footprint_sdf(&r, DVec2::new(3.0, 0.5)) - 1.0).abs() < 1e-12);
        assert!(
            (segment_distance(DVec2::new(1.0, 1.0), DVec2::ZERO, DVec2::new(2.0, 0.0)) - 1.0).abs()
                < 1e-12
        );
        let (a, b, c) = (DVec2::ZERO, DVec2::new(1.0, 0.0), DVec2::new(0.0, 1.0));
        assert!(in_triangle(DVec2::new(0.2, 0.2), a, b, c));
        assert!(in_triangle(DVec2::new(0.2, 0.2), a, c, b));
        assert!(!in_triangle(DVec2::new(0.8, 0.8), a, b, c));
    }
}
