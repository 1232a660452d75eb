//! Where a floor-plane ray crosses a footprint: the entry/exit parameters and the entry normal.

use glam::DVec2;

use crate::geometry::Footprint;

/// The part of a 2D ray `origin + t * dir` inside a footprint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Interval2 {
    /// Ray parameter where the ray enters (0 when the origin is inside).
    pub t_in: f64,
    /// Ray parameter where the ray leaves.
    pub t_out: f64,
    /// Outward unit normal of the footprint boundary at the entry point (for an origin
    /// inside, the reversed unit ray direction).
    pub normal_in: DVec2,
}

/// Intersects the ray `origin + t * dir` (`dir` need not be unit) with `footprint`, keeping
/// only `t >= 0`. `None` when the ray misses or the footprint lies behind the origin.
pub(crate) fn ray_footprint_interval(
    footprint: &Footprint,
    origin: DVec2,
    dir: DVec2,
) -> Option<Interval2> {
    let (t_in, t_out, normal) = match *footprint {
        Footprint::Rect(r) => {
            let (tx0, tx1, nx) = slab(origin.x, dir.x, r.min.x, r.max.x)?;
            let (ty0, ty1, ny) = slab(origin.y, dir.y, r.min.y, r.max.y)?;
            let (t_in, normal) = if tx0 >= ty0 {
                (tx0, DVec2::new(nx, 0.0))
            } else {
                (ty0, DVec2::new(0.0, ny))
            };
            (t_in, tx1.min(ty1), normal)
        }
        Footprint::Circle { centre, radius_m } => {
            let oc = origin - centre;
            let a = dir.length_squared();
            let b = 2.0 * dir.dot(oc);
            let c = oc.length_squared() - radius_m * radius_m;
            let disc = b * b - 4.0 * a * c;
            let usable = a > 0.0 && disc >= 0.0 && radius_m > 0.0;
            if !usable {
                return None;
            }
            let sq = disc.sqrt();
            let t_in = (-b - sq) / (2.0 * a);
            let t_out = (-b + sq) / (2.0 * a);
            let normal = (oc + dir * t_in) / radius_m;
            (t_in, t_out, normal)
        }
    };
    let ahead = t_in <= t_out && t_out > 0.0;
    if !ahead {
        return None;
    }
    if t_in < 0.0 {
        let back = -dir.normalize_or_zero();
        return Some(Interval2 {
            t_in: 0.0,
            t_out,
            normal_in: back,
        });
    }
    Some(Interval2 {
        t_in,
        t_out,
        normal_in: normal,
    })
}

/// One slab of the slab test: the parameter range inside `[lo, hi]` along one axis and the
/// sign of the entry normal on that axis. `None` when parallel and outside.
fn slab(o: f64, d: f64, lo: f64, hi: f64) -> Option<(f64, f64, f64)> {
    if d == 0.0 {
        if o < lo || o > hi {
            return None;
        }
        return Some((f64::NEG_INFINITY, f64::INFINITY, 0.0));
    }
    let t_lo = (lo - o) / d;
    let t_hi = (hi - o) / d;
    if d > 0.0 {
        Some((t_lo, t_hi, -1.0))
    } else {
        Some((t_hi, t_lo, 1.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Rect;

    #[test]
    fn rect_entry_exit_and_normal() {
        let fp = Footprint::Rect(Rect::from_corners(
            DVec2::new(2.0, -1.0),
            DVec2::new(3.0, 1.0),
        ));
        let i = ray_footprint_interval(&fp, DVec2::ZERO, DVec2::new(2.0, 0.0)).unwrap();
        assert!((i.t_in - 1.0).abs() < 1e-12 && (i.t_out - 1.5).abs() < 1e-12);
        assert_eq!(i.normal_in, DVec2::new(-1.0, 0.0));
        // Entering through the bottom side.
        let i = ray_footprint_interval(&fp, DVec2::new(2.5, -3.0), DVec2::new(0.0, 1.0)).unwrap();
        assert!((i.t_in - 2.0).abs() < 1e-12);
        assert_eq!(i.normal_in, DVec2::new(0.0, -1.0));
        // Behind and beside.
        assert!(ray_footprint_interval(&fp, DVec2::ZERO, DVec2::new(-1.0, 0.0)).is_none());
        assert!(ray_footprint_interval(&fp, DVec2::ZERO, DVec2::new(0.0, 1.0)).is_none());
        // Origin inside: starts at 0.
        let i = ray_footprint_interval(&fp, DVec2::new(2.5, 0.0), DVec2::new(1.0, 0.0)).unwrap();
        assert_eq!(i.t_in, 0.0);
        assert!((i.t_out - 0.5).abs() < 1e-12);
    }

    #[test]
    fn circle_entry_exit_and_normal() {
        let fp = Footprint::Circle {
            centre: DVec2::new(5.0, 0.0),
            radius_m: 1.0,
        };
        let i = ray_footprint_interval(&fp, DVec2::ZERO, DVec2::new(1.0, 0.0)).unwrap();
        assert!((i.t_in - 4.0).abs() < 1e-12 && (i.t_out - 6.0).abs() < 1e-12);
        assert!((i.normal_in - DVec2::new(-1.0, 0.0)).length() < 1e-12);
        assert!(ray_footprint_interval(&fp, DVec2::ZERO, DVec2::new(0.0, 1.0)).is_none());
        // Non-unit direction: t scales.
        let i = ray_footprint_interval(&fp, DVec2::ZERO, DVec2::new(2.0, 0.0)).unwrap();
        assert!((i.t_in - 2.0).abs() < 1e-12);
    }
}
