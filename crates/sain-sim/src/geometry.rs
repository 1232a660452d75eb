//! Planar shapes of the world: axis-aligned rectangles, circles and vertical prisms.

use glam::DVec2;
use serde::{Deserialize, Serialize};

/// An axis-aligned rectangle on the floor plane, world frame, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Rect {
    /// Corner with the smallest coordinates.
    pub min: DVec2,
    /// Corner with the largest coordinates.
    pub max: DVec2,
}

impl Rect {
    /// A rectangle from two opposite corners in any order.
    pub fn from_corners(a: DVec2, b: DVec2) -> Self {
        Self {
            min: a.min(b),
            max: a.max(b),
        }
    }

    /// A rectangle from its centre and full size.
    pub fn from_centre_size(centre: DVec2, size: DVec2) -> Self {
        Self {
            min: centre - size * 0.5,
            max: centre + size * 0.5,
        }
    }

    /// Width (x extent) and depth (y extent), metres.
    pub fn size(&self) -> DVec2 {
        self.max - self.min
    }

    /// Centre point.
    pub fn centre(&self) -> DVec2 {
        (self.min + self.max) * 0.5
    }

    /// Area, square metres.
    pub fn area_m2(&self) -> f64 {
        let s = self.size();
        s.x.max(0.0) * s.y.max(0.0)
    }

    /// Whether `p` lies inside or on the border.
    pub fn contains(&self, p: DVec2) -> bool {
        p.x >= self.min.x && p.x <= self.max.x && p.y >= self.min.y && p.y <= self.max.y
    }

    /// This rectangle grown by `margin_m` on every side (shrunk when negative).
    pub fn expanded(&self, margin_m: f64) -> Self {
        Self {
            min: self.min - DVec2::splat(margin_m),
            max: self.max + DVec2::splat(margin_m),
        }
    }

    /// Whether the two rectangles overlap with positive area.
    pub fn overlaps(&self, other: &Rect) -> bool {
        self.min.x < other.max.x
            && other.min.x < self.max.x
            && self.min.y < other.max.y
            && other.min.y < self.max.y
    }

    /// Euclidean distance from `p` to the rectangle (0 inside).
    pub fn distance_to(&self, p: DVec2) -> f64 {
        let d = (self.min - p).max(p - self.max).max(DVec2::ZERO);
        d.length()
    }

    /// The point of the rectangle closest to `p`.
    pub fn closest_point(&self, p: DVec2) -> DVec2 {
        p.clamp(self.min, self.max)
    }
}

/// The floor-plane outline of a solid.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "snake_case")]
pub enum Footprint {
    /// An axis-aligned rectangle.
    Rect(Rect),
    /// A disc.
    Circle {
        /// Centre, world frame, metres.
        centre: DVec2,
        /// Radius, metres.
        radius_m: f64,
    },
}

impl Footprint {
    /// The axis-aligned bounding rectangle.
    pub fn bounds(&self) -> Rect {
        match *self {
            Footprint::Rect(r) => r,
            Footprint::Circle { centre, radius_m } => {
                Rect::from_centre_size(centre, DVec2::splat(2.0 * radius_m))
            }
        }
    }

    /// Euclidean distance from `p` to the footprint (0 inside).
    pub fn distance_to(&self, p: DVec2) -> f64 {
        match *self {
            Footprint::Rect(r) => r.distance_to(p),
            Footprint::Circle { centre, radius_m } => ((p - centre).length() - radius_m).max(0.0),
        }
    }

    /// The point of the footprint closest to `p` (`p` itself when inside).
    pub fn closest_point(&self, p: DVec2) -> DVec2 {
        match *self {
            Footprint::Rect(r) => r.closest_point(p),
            Footprint::Circle { centre, radius_m } => {
                let d = p - centre;
                let len = d.length();
                if len <= radius_m {
                    p
                } else {
                    centre + d * (radius_m / len)
                }
            }
        }
    }

    /// Centre of the footprint.
    pub fn centre(&self) -> DVec2 {
        match *self {
            Footprint::Rect(r) => r.centre(),
            Footprint::Circle { centre, .. } => centre,
        }
    }
}

/// A vertical prism: a footprint extruded between two heights.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Prism {
    /// Floor-plane outline.
    pub footprint: Footprint,
    /// Bottom height above the floor, metres.
    pub z_min_m: f64,
    /// Top height above the floor, metres.
    pub z_max_m: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rect_distance_and_closest_point() {
        let r = Rect::from_corners(DVec2::new(1.0, 1.0), DVec2::ZERO);
        assert_eq!(r.distance_to(DVec2::new(0.5, 0.5)), 0.0);
        assert!((r.distance_to(DVec2::new(2.0, 2.0)) - 2f64.sqrt()).abs() < 1e-12);
        assert_eq!(r.closest_point(DVec2::new(3.0, 0.5)), DVec2::new(1.0, 0.5));
        assert!(r.overlaps(&Rect::from_centre_size(
            DVec2::splat(1.0),
            DVec2::splat(0.5)
        )));
        assert!(!r.overlaps(&Rect::from_centre_size(
            DVec2::splat(2.0),
            DVec2::splat(0.5)
        )));
    }

    #[test]
    fn circle_distance() {
        let c = Footprint::Circle {
            centre: DVec2::ZERO,
            radius_m: 1.0,
        };
        assert!((c.distance_to(DVec2::new(3.0, 0.0)) - 2.0).abs() < 1e-12);
        assert_eq!(c.closest_point(DVec2::new(0.0, 2.0)), DVec2::new(0.0, 1.0));
    }
}
