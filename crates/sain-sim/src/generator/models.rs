//! Furniture geometry: per-category sizes and the solid parts of each object, in the local
//! frame of [`super::compass::Frame`] (`u` across, `v` from the back edge forward, `z` up).

use glam::{DVec2, DVec3};
use rand::Rng;

use super::attributes::Attributes;
use super::compass::Frame;
use crate::catalogue::{Category, Shape};
use crate::geometry::{Footprint, Prism};

/// How a part is coloured from the object's attributes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Tint {
    /// The annotated colour (with the instance shading), and the annotated texture.
    Primary,
    /// The material's secondary colour: legs, frames, pots.
    Secondary,
    /// A darker shade of the annotated colour.
    Dark,
    /// A fixed colour (pillows, screens, books).
    Fixed([u8; 3]),
}

/// A local footprint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum LocalShape {
    /// Box `[u0, u1] x [v0, v1]`.
    Box(f64, f64, f64, f64),
    /// Disc at `(u, v)` with a radius.
    Disc(f64, f64, f64),
}

/// One solid part in the local frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct LocalPart {
    /// Footprint.
    pub shape: LocalShape,
    /// Bottom height, metres.
    pub z0: f64,
    /// Top height, metres.
    pub z1: f64,
    /// Colouring.
    pub tint: Tint,
}

impl LocalPart {
    /// The world prism of this part in `frame`.
    pub(super) fn prism(&self, frame: &Frame) -> Prism {
        let footprint = match self.shape {
            LocalShape::Box(u0, u1, v0, v1) => Footprint::Rect(frame.rect(u0, u1, v0, v1)),
            LocalShape::Disc(u, v, r) => Footprint::Circle {
                centre: frame.point(u, v),
                radius_m: r,
            },
        };
        Prism {
            footprint,
            z_min_m: self.z0,
            z_max_m: self.z1,
        }
    }
}

fn bx(u0: f64, u1: f64, v0: f64, v1: f64, z0: f64, z1: f64, tint: Tint) -> LocalPart {
    LocalPart {
        shape: LocalShape::Box(u0, u1, v0, v1),
        z0,
        z1,
        tint,
    }
}

fn disc(u: f64, v: f64, r: f64, z0: f64, z1: f64, tint: Tint) -> LocalPart {
    LocalPart {
        shape: LocalShape::Disc(u, v, r),
        z0,
        z1,
        tint,
    }
}

/// Four square legs of side `t` inset by `inset` in a `w x d` footprint, up to `h`.
fn legs(w: f64, d: f64, t: f64, inset: f64, z0: f64, h: f64, tint: Tint) -> [LocalPart; 4] {
    let (ua, ub) = (-w / 2.0 + inset, w / 2.0 - inset - t);
    let (va, vb) = (inset, d - inset - t);
    [(ua, va), (ub, va), (ua, vb), (ub, vb)].map(|(u, v)| bx(u, u + t, v, v + t, z0, h, tint))
}

fn lerp(a: f64, b: f64, t: f64) -> f64 {
    a + (b - a) * t.clamp(0.0, 1.0)
}

/// Whether a category hangs on a wall (a thin slab, not on the floor).
pub(super) fn wall_mounted(category: Category) -> bool {
    matches!(
        category,
        Category::Picture | Category::Mirror | Category::Tv
    )
}

/// Depth of every wall-mounted slab, metres (floor furniture keeps a larger gap to walls).
pub(super) const WALL_ITEM_DEPTH_M: f64 = 0.03;

/// Size `(width u, depth v, height)` of an instance with size parameter `s` in `[0, 1]`,
/// metres. For wall-mounted objects the height is that of the slab itself.
pub(super) fn draw_dims<R: Rng>(rng: &mut R, category: Category, shape: Shape, s: f64) -> DVec3 {
    let mut j = || (s + rng.random_range(-0.2..0.2)).clamp(0.0, 1.0);
    let (w, d, h) = match (category, shape) {
        (Category::Chair, Shape::Tall) => (
            lerp(0.42, 0.52, s),
            lerp(0.46, 0.55, j()),
            lerp(1.0, 1.15, j()),
        ),
        (Category::Chair, _) => {
            let w = lerp(0.42, 0.52, s);
            (w, w + 0.03, lerp(0.8, 0.95, j()))
        }
        (Category::Armchair, Shape::Low) => (
            lerp(0.75, 0.95, s),
            lerp(0.75, 0.9, j()),
            lerp(0.65, 0.75, j()),
        ),
        (Category::Armchair, _) => (
            lerp(0.7, 0.9, s),
            lerp(0.75, 0.9, j()),
            lerp(0.85, 1.0, j()),
        ),
        (Category::Stool, _) => {
            let w = lerp(0.32, 0.42, j());
            (w, w, lerp(0.45, 0.75, s))
        }
        (Category::Table, Shape::Rectangular) => (
            lerp(1.1, 1.8, s),
            lerp(0.7, 0.95, j()),
            lerp(0.72, 0.77, j()),
        ),
        (Category::Table, _) => {
            let w = lerp(0.75, 1.15, s);
            (w, w, lerp(0.72, 0.77, j()))
        }
        (Category::CoffeeTable, Shape::Rectangular) => (
            lerp(0.8, 1.25, s),
            lerp(0.45, 0.65, j()),
            lerp(0.38, 0.46, j()),
        ),
        (Category::CoffeeTable, _) => {
            let w = lerp(0.55, 0.9, s);
            (w, w, lerp(0.38, 0.46, j()))
        }
        (Category::Desk, _) => (
            lerp(1.0, 1.6, s),
            lerp(0.55, 0.75, j()),
            lerp(0.72, 0.76, j()),
        ),
        (Category::Cabinet, Shape::Tall) => {
            (lerp(0.5, 0.9, s), lerp(0.4, 0.5, j()), lerp(1.6, 2.0, j()))
        }
        (Category::Cabinet, Shape::Low) => {
            (lerp(0.8, 1.4, s), lerp(0.4, 0.5, j()), lerp(0.5, 0.65, j()))
        }
        (Category::Cabinet, _) => (lerp(0.6, 1.2, s), lerp(0.4, 0.55, j()), lerp(0.8, 1.0, j())),
        (Category::Dresser, Shape::Low) => (
            lerp(1.0, 1.5, s),
            lerp(0.45, 0.55, j()),
            lerp(0.7, 0.8, j()),
        ),
        (Category::Dresser, _) => (
            lerp(0.8, 1.3, s),
            lerp(0.45, 0.55, j()),
            lerp(0.85, 1.15, j()),
        ),
        (Category::Nightstand, Shape::Square) => {
            let w = lerp(0.38, 0.5, s);
            (w, w, lerp(0.5, 0.65, j()))
        }
        (Category::Nightstand, _) => (
            lerp(0.45, 0.6, s),
            lerp(0.35, 0.42, j()),
            lerp(0.5, 0.65, j()),
        ),
        (Category::Wardrobe, _) => (
            lerp(0.9, 1.8, s),
            lerp(0.55, 0.65, j()),
            lerp(1.9, 2.2, j()),
        ),
        (Category::Bookshelf, Shape::Low) => (
            lerp(0.7, 1.3, s),
            lerp(0.28, 0.38, j()),
            lerp(0.75, 1.0, j()),
        ),
        (Category::Bookshelf, _) => (
            lerp(0.6, 1.2, s),
            lerp(0.28, 0.38, j()),
            lerp(1.4, 2.0, j()),
        ),
        (Category::Bed, _) => (
            lerp(0.95, 1.8, s),
            lerp(1.95, 2.1, j()),
            lerp(0.9, 1.2, j()),
        ),
        (Category::Sofa, Shape::Low) => (
            lerp(1.6, 2.4, s),
            lerp(0.85, 0.95, j()),
            lerp(0.65, 0.75, j()),
        ),
        (Category::Sofa, _) => (
            lerp(1.5, 2.3, s),
            lerp(0.8, 0.95, j()),
            lerp(0.8, 0.95, j()),
        ),
        (Category::Toilet, _) => (
            lerp(0.38, 0.45, s),
            lerp(0.62, 0.72, j()),
            lerp(0.75, 0.85, j()),
        ),
        (Category::Sink, _) => (
            lerp(0.5, 0.9, s),
            lerp(0.42, 0.55, j()),
            lerp(0.82, 0.9, j()),
        ),
        (Category::Bathtub, _) => (lerp(1.5, 1.8, s), lerp(0.7, 0.8, j()), lerp(0.5, 0.6, j())),
        (Category::Refrigerator, _) => (
            lerp(0.6, 0.9, s),
            lerp(0.62, 0.75, j()),
            lerp(1.6, 1.95, j()),
        ),
        (Category::Oven, _) => (
            lerp(0.55, 0.75, s),
            lerp(0.55, 0.65, j()),
            lerp(0.85, 0.92, j()),
        ),
        (Category::WashingMachine, _) => (
            lerp(0.58, 0.64, s),
            lerp(0.55, 0.62, j()),
            lerp(0.82, 0.9, j()),
        ),
        (Category::Tv, _) => {
            let w = lerp(0.8, 1.4, s);
            (w, WALL_ITEM_DEPTH_M, w * 0.57)
        }
        (Category::Plant, Shape::Tall) => {
            let w = lerp(0.35, 0.55, j());
            (w, w, lerp(1.0, 1.6, s))
        }
        (Category::Plant, _) => {
            let w = lerp(0.45, 0.8, s);
            (w, w, lerp(0.55, 0.9, j()))
        }
        (Category::Picture, Shape::Square) => {
            let w = lerp(0.35, 0.75, s);
            (w, WALL_ITEM_DEPTH_M, w)
        }
        (Category::Picture, _) => {
            let w = lerp(0.5, 1.1, s);
            (w, WALL_ITEM_DEPTH_M, w * lerp(0.55, 0.75, j()))
        }
        (Category::Mirror, Shape::Tall) => {
            (lerp(0.35, 0.5, s), WALL_ITEM_DEPTH_M, lerp(0.7, 0.8, j()))
        }
        (Category::Mirror, _) => (lerp(0.5, 0.9, s), WALL_ITEM_DEPTH_M, lerp(0.5, 0.7, j())),
        (Category::Lamp, _) => {
            let w = lerp(0.32, 0.5, j());
            (w, w, lerp(1.4, 1.75, s))
        }
    };
    DVec3::new(w, d, h)
}

/// A fixed palette for book spines.
const BOOK_RGB: [[u8; 3]; 6] = [
    [150, 40, 40],
    [40, 70, 140],
    [60, 120, 60],
    [200, 170, 60],
    [90, 60, 40],
    [220, 220, 210],
];

/// Bottom height of a wall-mounted object of slab height `h`, metres: inside 0.9-1.8 m.
fn mount_z<R: Rng>(rng: &mut R, category: Category, h: f64) -> f64 {
    let (lo, hi) = match category {
        Category::Tv => (0.9, 1.05),
        Category::Mirror => (0.95, 1.05),
        _ => (1.4 - h / 2.0 - 0.05, 1.4 - h / 2.0 + 0.05),
    };
    rng.random_range(lo..=hi).clamp(0.9, (1.8 - h).max(0.9))
}

/// The parts of one instance with size `dims` (from [`draw_dims`]) in its local frame.
pub(super) fn build_parts<R: Rng>(
    rng: &mut R,
    category: Category,
    attrs: &Attributes,
    dims: DVec3,
) -> Vec<LocalPart> {
    use Tint::{Dark, Fixed, Primary, Secondary};
    let (w, d, h) = (dims.x, dims.y, dims.z);
    let (l, r) = (-w / 2.0, w / 2.0);
    let mut p = Vec::with_capacity(12);
    match category {
        Category::Table | Category::CoffeeTable | Category::Desk => {
            let top_t = if category == Category::CoffeeTable {
                0.05
            } else {
                0.04
            };
            if attrs.shape == crate::catalogue::Shape::Round {
                let rad = w / 2.0;
                p.push(disc(0.0, d / 2.0, rad, h - top_t, h, Primary));
                if category == Category::Table {
                    p.push(disc(0.0, d / 2.0, 0.05, 0.03, h - top_t, Secondary));
                    p.push(disc(0.0, d / 2.0, rad * 0.45, 0.0, 0.03, Secondary));
                } else {
                    let o = rad * 0.55;
                    for (du, dv) in [(-o, 0.0), (o, 0.0), (0.0, -o), (0.0, o)] {
                        p.push(disc(du, d / 2.0 + dv, 0.025, 0.0, h - top_t, Secondary));
                    }
                }
            } else {
                p.push(bx(l, r, 0.0, d, h - top_t, h, Primary));
                p.extend(legs(w, d, 0.05, 0.03, 0.0, h - top_t, Secondary));
                if category == Category::Desk && w > 1.15 {
                    p.push(bx(
                        r - 0.42,
                        r - 0.04,
                        0.04,
                        d - 0.05,
                        0.12,
                        h - top_t,
                        Dark,
                    ));
                }
            }
        }
        Category::Chair => {
            let seat = rng.random_range(0.43..0.47);
            p.push(bx(l, r, 0.0, d, seat, seat + 0.04, Primary));
            p.extend(legs(w, d, 0.04, 0.01, 0.0, seat, Secondary));
            p.push(bx(l, r, 0.0, 0.05, seat + 0.04, h, Primary));
        }
        Category::Stool => {
            if attrs.shape == Shape::Round {
                let rad = w / 2.0;
                p.push(disc(0.0, d / 2.0, rad, h - 0.04, h, Primary));
                let o = rad * 0.6;
                for (du, dv) in [(-o, 0.0), (o, 0.0), (0.0, -o), (0.0, o)] {
                    p.push(disc(du, d / 2.0 + dv, 0.02, 0.0, h - 0.04, Secondary));
                }
            } else {
                p.push(bx(l, r, 0.0, d, h - 0.04, h, Primary));
                p.extend(legs(w, d, 0.035, 0.02, 0.0, h - 0.04, Secondary));
            }
        }
        Category::Armchair | Category::Sofa => {
            let seat = if attrs.shape == Shape::Low {
                0.38
            } else {
                0.44
            };
            let arm = 0.13_f64.min(w / 6.0);
            let back = 0.18;
            p.extend(legs(w, d, 0.05, 0.03, 0.0, 0.08, Secondary));
            p.push(bx(l, r, 0.0, d, 0.08, seat, Primary));
            p.push(bx(l, r, 0.0, back, seat, h, Primary));
            p.push(bx(l, l + arm, back, d, seat, seat + 0.2, Primary));
            p.push(bx(r - arm, r, back, d, seat, seat + 0.2, Primary));
        }
        Category::Cabinet | Category::Wardrobe => {
            p.push(bx(l + 0.02, r - 0.02, 0.0, d - 0.04, 0.0, 0.08, Dark));
            p.push(bx(l, r, 0.0, d - 0.02, 0.08, h, Primary));
            // Handles on the front.
            p.push(bx(
                -0.06,
                -0.03,
                d - 0.02,
                d,
                (h * 0.5).max(0.3),
                (h * 0.5).max(0.3) + 0.15,
                Secondary,
            ));
            p.push(bx(
                0.03,
                0.06,
                d - 0.02,
                d,
                (h * 0.5).max(0.3),
                (h * 0.5).max(0.3) + 0.15,
                Secondary,
            ));
        }
        Category::Dresser | Category::Nightstand => {
            let leg_h = 0.1;
            p.extend(legs(w, d, 0.04, 0.02, 0.0, leg_h, Secondary));
            p.push(bx(
                l + 0.01,
                r - 0.01,
                0.0,
                d - 0.02,
                leg_h,
                h - 0.03,
                Primary,
            ));
            p.push(bx(l, r, 0.0, d, h - 0.03, h, Dark));
            let drawers = if category == Category::Dresser { 3 } else { 2 };
            let step = (h - 0.03 - leg_h) / drawers as f64;
            for k in 0..drawers {
                let z = leg_h + step * (k as f64 + 0.5);
                p.push(bx(-0.08, 0.08, d - 0.02, d, z, z + 0.03, Secondary));
            }
        }
        Category::Bookshelf => {
            let t = 0.025;
            p.push(bx(l, l + t, 0.0, d, 0.0, h, Primary));
            p.push(bx(r - t, r, 0.0, d, 0.0, h, Primary));
            p.push(bx(l + t, r - t, 0.0, 0.02, 0.0, h, Dark));
            let shelves = ((h / 0.36).floor() as usize).max(2);
            let step = h / shelves as f64;
            for k in 0..=shelves {
                let z = (step * k as f64).min(h - t);
                p.push(bx(l + t, r - t, 0.02, d, z, z + t, Primary));
                if k < shelves && w > 0.3 {
                    // A block of books standing on the shelf.
                    let span = (w - 2.0 * t) * rng.random_range(0.3..0.7);
                    let u0 = l + t + rng.random_range(0.0..(w - 2.0 * t - span).max(0.01));
                    let rgb = BOOK_RGB[rng.random_range(0..BOOK_RGB.len())];
                    let bh = (step - t) * rng.random_range(0.55..0.8);
                    p.push(bx(
                        u0,
                        u0 + span,
                        0.03,
                        d - 0.03,
                        z + t,
                        z + t + bh,
                        Fixed(rgb),
                    ));
                }
            }
        }
        Category::Bed => {
            let frame_h = 0.32;
            p.push(bx(l, r, 0.06, d, 0.0, frame_h, Secondary));
            p.push(bx(l, r, 0.0, 0.06, 0.0, h, Secondary));
            p.push(bx(
                l + 0.03,
                r - 0.03,
                0.08,
                d - 0.03,
                frame_h,
                frame_h + 0.2,
                Primary,
            ));
            let pillows = if w > 1.3 { 2 } else { 1 };
            let pw = (w - 0.2) / pillows as f64;
            for k in 0..pillows {
                let u0 = l + 0.1 + pw * k as f64;
                p.push(bx(
                    u0 + 0.03,
                    u0 + pw - 0.03,
                    0.12,
                    0.45,
                    frame_h + 0.2,
                    frame_h + 0.3,
                    Fixed([240, 240, 235]),
                ));
            }
        }
        Category::Toilet => {
            let bowl_z = (0.38, 0.44);
            p.push(bx(-0.12, 0.12, 0.12, d - 0.22, 0.0, bowl_z.0, Primary));
            if attrs.shape == Shape::Round {
                p.push(disc(
                    0.0,
                    d - w / 2.0,
                    w / 2.0,
                    bowl_z.0 - 0.08,
                    bowl_z.1,
                    Primary,
                ));
            } else {
                p.push(bx(l, r, 0.2, d, bowl_z.0 - 0.08, bowl_z.1, Primary));
            }
            p.push(bx(l, r, 0.0, 0.2, bowl_z.0, h, Primary));
        }
        Category::Sink => {
            if attrs.shape == Shape::Round {
                let rad = (w.min(d) / 2.0) * 0.95;
                p.push(disc(0.0, d / 2.0, 0.09, 0.0, h - 0.15, Primary));
                p.push(disc(0.0, d / 2.0, rad, h - 0.15, h, Primary));
            } else {
                p.push(bx(
                    l + 0.02,
                    r - 0.02,
                    0.0,
                    d - 0.04,
                    0.0,
                    h - 0.05,
                    Secondary,
                ));
                p.push(bx(l, r, 0.0, d, h - 0.05, h, Primary));
            }
            p.push(bx(
                -0.02,
                0.02,
                0.02,
                0.12,
                h,
                h + 0.18,
                Fixed([200, 200, 205]),
            ));
        }
        Category::Bathtub => {
            let t = 0.07;
            p.push(bx(l, r, 0.0, d, 0.0, 0.18, Primary));
            p.push(bx(l, r, 0.0, t, 0.18, h, Primary));
            p.push(bx(l, r, d - t, d, 0.18, h, Primary));
            p.push(bx(l, l + t, t, d - t, 0.18, h, Primary));
            p.push(bx(r - t, r, t, d - t, 0.18, h, Primary));
        }
        Category::Refrigerator => {
            let split = h * 0.64;
            p.push(bx(l, r, 0.0, d - 0.03, 0.0, split, Primary));
            p.push(bx(l, r, 0.0, d - 0.03, split + 0.01, h, Primary));
            p.push(bx(
                r - 0.09,
                r - 0.06,
                d - 0.03,
                d,
                split - 0.45,
                split - 0.1,
                Dark,
            ));
            p.push(bx(
                r - 0.09,
                r - 0.06,
                d - 0.03,
                d,
                split + 0.08,
                split + 0.35,
                Dark,
            ));
        }
        Category::Oven => {
            p.push(bx(l, r, 0.0, d - 0.01, 0.0, h - 0.03, Primary));
            p.push(bx(l, r, 0.0, d - 0.01, h - 0.03, h, Fixed([30, 30, 32])));
            p.push(bx(
                l + 0.07,
                r - 0.07,
                d - 0.01,
                d,
                0.2,
                h - 0.3,
                Fixed([25, 25, 30]),
            ));
        }
        Category::WashingMachine => {
            p.push(bx(l, r, 0.0, d - 0.01, 0.0, h, Primary));
            p.push(bx(-0.16, 0.16, d - 0.01, d, 0.2, 0.52, Fixed([70, 80, 95])));
        }
        Category::Tv => {
            let z = mount_z(rng, category, h);
            p.push(bx(l, r, 0.0, 0.02, z, z + h, Primary));
            p.push(bx(
                l + 0.03,
                r - 0.03,
                0.02,
                d,
                z + 0.03,
                z + h - 0.03,
                Fixed([18, 18, 24]),
            ));
        }
        Category::Picture | Category::Mirror => {
            let z = mount_z(rng, category, h);
            let frame = if category == Category::Mirror {
                Dark
            } else {
                Secondary
            };
            p.push(bx(l, r, 0.0, 0.02, z, z + h, frame));
            p.push(bx(
                l + 0.03,
                r - 0.03,
                0.02,
                d,
                z + 0.03,
                z + h - 0.03,
                Primary,
            ));
        }
        Category::Plant => {
            let pot_r = (w * 0.35).min(0.2);
            let pot_h = rng.random_range(0.22..0.35);
            p.push(disc(0.0, d / 2.0, pot_r, 0.0, pot_h, Secondary));
            if attrs.shape == Shape::Tall {
                let stem_top = pot_h + (h - pot_h) * 0.3;
                p.push(disc(
                    0.0,
                    d / 2.0,
                    0.025,
                    pot_h,
                    stem_top,
                    Fixed([90, 65, 40]),
                ));
                p.push(disc(0.0, d / 2.0, w / 2.0, stem_top, h, Primary));
            } else {
                p.push(disc(0.0, d / 2.0, w / 2.0, pot_h, h, Primary));
            }
        }
        Category::Lamp => {
            let shade_h = rng.random_range(0.25..0.35);
            p.push(disc(
                0.0,
                d / 2.0,
                0.14_f64.min(w / 2.0),
                0.0,
                0.03,
                Secondary,
            ));
            p.push(disc(0.0, d / 2.0, 0.015, 0.03, h - shade_h, Secondary));
            p.push(disc(0.0, d / 2.0, w / 2.0, h - shade_h, h, Primary));
        }
    }
    p
}

/// Local bounds `[u0, u1] x [v0, v1]` of a part.
pub(super) fn local_bounds(part: &LocalPart) -> (DVec2, DVec2) {
    match part.shape {
        LocalShape::Box(u0, u1, v0, v1) => (DVec2::new(u0, v0), DVec2::new(u1, v1)),
        LocalShape::Disc(u, v, r) => (DVec2::new(u - r, v - r), DVec2::new(u + r, v + r)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generator::attributes::draw_attributes;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn parts_stay_inside_the_drawn_size() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        for _ in 0..40 {
            for &c in Category::ALL {
                let s = rng.random_range(0.0..1.0);
                let attrs = draw_attributes(&mut rng, c, s);
                let dims = draw_dims(&mut rng, c, attrs.shape, s);
                let parts = build_parts(&mut rng, c, &attrs, dims);
                assert!(parts.len() >= 2, "{c:?} should have several parts");
                for part in &parts {
                    let (lo, hi) = local_bounds(part);
                    assert!(
                        lo.x >= -dims.x / 2.0 - 1e-9 && hi.x <= dims.x / 2.0 + 1e-9,
                        "{c:?}"
                    );
                    assert!(lo.y >= -1e-9 && hi.y <= dims.y + 1e-9, "{c:?}");
                    assert!(part.z0 >= 0.0 && part.z1 > part.z0, "{c:?} {part:?}");
                    assert!(part.z1 <= 2.3, "{c:?}");
                    if wall_mounted(c) {
                        assert!(
                            part.z0 >= 0.9 - 1e-9 && part.z1 <= 1.8 + 1e-9,
                            "{c:?} {part:?}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn table_top_has_free_space_under_it() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let mut attrs = draw_attributes(&mut rng, Category::Table, 0.5);
        attrs.shape = Shape::Rectangular;
        let dims = draw_dims(&mut rng, Category::Table, attrs.shape, 0.5);
        let parts = build_parts(&mut rng, Category::Table, &attrs, dims);
        let top = parts.iter().max_by(|a, b| a.z1.total_cmp(&b.z1)).unwrap();
        assert!(top.z0 > 0.65 && top.z1 <= 0.8);
        // The centre of the table is free below the top.
        let centre = (0.0, dims.y / 2.0);
        let below = parts.iter().filter(|p| p.z0 < top.z0).any(|p| {
            let (lo, hi) = local_bounds(p);
            lo.x <= centre.0 && centre.0 <= hi.x && lo.y <= centre.1 && centre.1 <= hi.y
        });
        assert!(!below);
    }
}
