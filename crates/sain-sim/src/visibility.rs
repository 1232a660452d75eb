//! Line of sight in 3D: does a straight segment pass through any solid of the house?
//!
//! Solids are vertical prisms (a rectangle or disc footprint between two heights), so a
//! segment is clipped against the height slab first and then against the footprint in the
//! floor plane; both clips are exact. Touching a surface does not block; passing through
//! the inside does.

use glam::{DVec2, DVec3};

use crate::geometry::{Footprint, Prism};
use crate::house::{House, ObjectId, SolidOwner};

/// Segment parameters shorter than this count as touching only.
const EPS: f64 = 1e-9;

/// Whether the segment from `from_m` to `to_m` (world frame, metres) passes through no solid
/// of `house`. Solids of the object `ignore` (typically the object being looked at) are
/// skipped.
pub fn segment_is_clear(
    house: &House,
    from_m: DVec3,
    to_m: DVec3,
    ignore: Option<ObjectId>,
) -> bool {
    if !(from_m.is_finite() && to_m.is_finite()) {
        return false;
    }
    let lo = from_m.min(to_m);
    let hi = from_m.max(to_m);
    !house.solids().any(|solid| {
        if let (SolidOwner::Object(id), Some(skip)) = (solid.owner, ignore) {
            if id == skip {
                return false;
            }
        }
        let b = solid.prism.footprint.bounds();
        let disjoint = b.max.x < lo.x
            || b.min.x > hi.x
            || b.max.y < lo.y
            || b.min.y > hi.y
            || solid.prism.z_max_m < lo.z
            || solid.prism.z_min_m > hi.z;
        !disjoint && segment_hits_prism(from_m, to_m, &solid.prism)
    })
}

/// Whether the segment from `a` to `b` passes through the inside of `prism` (over a
/// parameter interval longer than a touch).
pub fn segment_hits_prism(a: DVec3, b: DVec3, prism: &Prism) -> bool {
    let d = b - a;
    let Some((t0, t1)) = clip_interval(a.z, d.z, prism.z_min_m, prism.z_max_m, (0.0, 1.0)) else {
        return false;
    };
    let (a2, d2) = (a.truncate(), d.truncate());
    let clipped = match prism.footprint {
        Footprint::Rect(r) => clip_interval(a2.x, d2.x, r.min.x, r.max.x, (t0, t1))
            .and_then(|range| clip_interval(a2.y, d2.y, r.min.y, r.max.y, range)),
        Footprint::Circle { centre, radius_m } => clip_disc(a2, d2, centre, radius_m, (t0, t1)),
    };
    clipped.is_some_and(|(s0, s1)| s1 - s0 > EPS)
}

/// Restricts `range` to the parameters `t` with `low < start + t * delta < high`.
fn clip_interval(
    start: f64,
    delta: f64,
    low: f64,
    high: f64,
    range: (f64, f64),
) -> Option<(f64, f64)> {
    let (mut t0, mut t1) = range;
    if delta.abs() < 1e-15 {
        return (start > low && start < high).then_some(range);
    }
    let (mut ta, mut tb) = ((low - start) / delta, (high - start) / delta);
    if ta > tb {
        std::mem::swap(&mut ta, &mut tb);
    }
    t0 = t0.max(ta);
    t1 = t1.min(tb);
    (t1 > t0).then_some((t0, t1))
}

/// Restricts `range` to the parameters where `start + t * delta` is inside the disc.
fn clip_disc(
    start: DVec2,
    delta: DVec2,
    centre: DVec2,
    radius_m: f64,
    range: (f64, f64),
) -> Option<(f64, f64)> {
    let f = start - centre;
    let a = delta.length_squared();
    let c = f.length_squared() - radius_m * radius_m;
    if a < 1e-30 {
        return (c < 0.0).then_some(range);
    }
    let b = f.dot(delta);
    let disc = b * b - a * c;
    if disc <= 0.0 {
        return None;
    }
    let root = disc.sqrt();
    let (ta, tb) = ((-b - root) / a, (-b + root) / a);
    let (t0, t1) = (range.0.max(ta), range.1.min(tb));
    (t1 > t0).then_some((t0, t1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builder::fixtures;
    use crate::catalogue::{Category, Colour, RoomType, Texture};
    use crate::geometry::Rect;
    use crate::house::{RoomId, Solid};

    #[test]
    fn blocked_by_a_wall_clear_through_a_doorway() {
        let house = fixtures::two_rooms(4.0).build();
        let h = 1.25;
        assert!(!segment_is_clear(
            &house,
            DVec3::new(2.0, 1.0, h),
            DVec3::new(6.0, 1.0, h),
            None
        ));
        assert!(segment_is_clear(
            &house,
            DVec3::new(2.0, 2.0, h),
            DVec3::new(6.0, 2.0, h),
            None
        ));
        // Through the doorway but above the lintel (2.1 m): blocked.
        assert!(!segment_is_clear(
            &house,
            DVec3::new(2.0, 2.0, 2.3),
            DVec3::new(6.0, 2.0, 2.3),
            None
        ));
    }

    #[test]
    fn a_low_object_below_the_segment_does_not_block() {
        let house = fixtures::room_with_cube(4.0, 4.0);
        // The cube spans z in [0, 1] over [1.5, 2.5]^2.
        let over = segment_is_clear(
            &house,
            DVec3::new(0.5, 2.0, 1.25),
            DVec3::new(3.5, 2.0, 1.1),
            None,
        );
        assert!(over);
        let through = segment_is_clear(
            &house,
            DVec3::new(0.5, 2.0, 1.25),
            DVec3::new(3.5, 2.0, 0.5),
            None,
        );
        assert!(!through);
        // Ignoring the cube itself makes it transparent.
        assert!(segment_is_clear(
            &house,
            DVec3::new(0.5, 2.0, 1.25),
            DVec3::new(3.5, 2.0, 0.5),
            Some(crate::house::ObjectId(1))
        ));
        // Descending onto the top face from above ends on the surface: clear.
        assert!(segment_is_clear(
            &house,
            DVec3::new(0.5, 2.0, 1.25),
            DVec3::new(2.0, 2.0, 1.0),
            None
        ));
    }

    #[test]
    fn discs_block_exactly() {
        let mut b = fixtures::empty_room(4.0, 4.0);
        let disc = Solid {
            prism: Prism {
                footprint: Footprint::Circle {
                    centre: DVec2::new(2.0, 2.0),
                    radius_m: 0.3,
                },
                z_min_m: 0.0,
                z_max_m: 2.0,
            },
            rgb: [0; 3],
            texture: Texture::Smooth,
            owner: SolidOwner::Wall,
        };
        let ann = fixtures::annotation(Category::Plant, RoomType::LivingRoom, Colour::Green);
        b.add_object(RoomId(0), vec![disc], ann);
        let house = b.build();
        let at = |y: f64| {
            segment_is_clear(
                &house,
                DVec3::new(0.5, y, 1.0),
                DVec3::new(3.5, y, 1.0),
                None,
            )
        };
        assert!(!at(2.29));
        assert!(at(2.31));
        assert!(!at(1.71));
        // A vertical segment beside a box.
        let r = Rect::from_centre_size(DVec2::new(1.0, 1.0), DVec2::splat(0.2));
        let prism = Prism {
            footprint: Footprint::Rect(r),
            z_min_m: 0.5,
            z_max_m: 1.0,
        };
        assert!(segment_hits_prism(
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(1.0, 1.0, 2.0),
            &prism
        ));
        assert!(!segment_hits_prism(
            DVec3::new(1.2, 1.0, 0.0),
            DVec3::new(1.2, 1.0, 2.0),
            &prism
        ));
        assert!(!segment_hits_prism(
            DVec3::new(1.0, 1.0, 1.1),
            DVec3::new(1.0, 1.0, 2.0),
            &prism
        ));
    }
}
