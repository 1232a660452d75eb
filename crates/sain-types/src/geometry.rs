//! Plane geometry shared by the agent and the world.

use glam::DVec2;

/// Distance from `p` to the segment `a`-`b`, metres (any frame, as long as all three share
/// it); a degenerate segment is its point.
///
/// ```
/// use glam::DVec2;
/// use sain_types::geometry::point_segment_distance_m;
/// let (a, b) = (DVec2::new(0.0, 0.0), DVec2::new(2.0, 0.0));
/// assert_eq!(point_segment_distance_m(DVec2::new(1.0, 0.5), a, b), 0.5);
/// assert_eq!(point_segment_distance_m(DVec2::new(3.0, 0.0), a, b), 1.0);
/// assert_eq!(point_segment_distance_m(DVec2::new(3.0, 4.0), a, a), 5.0);
/// ```
pub fn point_segment_distance_m(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let len2 = ab.length_squared();
    if len2 <= 0.0 {
        return p.distance(a);
    }
    let t = ((p - a).dot(ab) / len2).clamp(0.0, 1.0);
    p.distance(a + ab * t)
}
