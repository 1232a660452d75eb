//! Arc-length queries on a polyline of the odometry frame: length, point at an arc length,
//! heading over a window, distance to a point, even resampling.
//!
//! Small free functions over `&[DVec2]`, so proposals, descriptions and corridors share them.

use glam::DVec2;

/// Total length of a polyline, metres (0 for fewer than two points).
pub fn polyline_length_m(points_in_odom_m: &[DVec2]) -> f64 {
    points_in_odom_m
        .windows(2)
        .map(|w| match w {
            [a, b] => a.distance(*b),
            _ => 0.0,
        })
        .sum()
}

/// Cumulative arc length at every vertex, metres (first entry 0).
pub fn cumulative_arc_m(points_in_odom_m: &[DVec2]) -> Vec<f64> {
    let mut out = Vec::with_capacity(points_in_odom_m.len());
    let mut total = 0.0;
    let mut prev: Option<DVec2> = None;
    for &p in points_in_odom_m {
        if let Some(q) = prev {
            total += q.distance(p);
        }
        out.push(total);
        prev = Some(p);
    }
    out
}

/// The point at arc length `s_m` (clamped to the polyline), given the cumulative arc lengths
/// from [`cumulative_arc_m`]; `None` for an empty polyline or mismatched inputs.
pub fn point_at_arc(points_in_odom_m: &[DVec2], cumulative_m: &[f64], s_m: f64) -> Option<DVec2> {
    if points_in_odom_m.len() != cumulative_m.len() {
        return None;
    }
    let first = *points_in_odom_m.first()?;
    let total = *cumulative_m.last()?;
    let s = if s_m.is_nan() {
        0.0
    } else {
        s_m.clamp(0.0, total)
    };
    // First vertex whose arc length reaches s.
    let k = cumulative_m.partition_point(|&c| c < s);
    if k == 0 {
        return Some(first);
    }
    let (a, b) = (points_in_odom_m.get(k - 1)?, points_in_odom_m.get(k)?);
    let (sa, sb) = (cumulative_m.get(k - 1)?, cumulative_m.get(k)?);
    let span = sb - sa;
    if span <= 0.0 {
        return Some(*b);
    }
    Some(a.lerp(*b, (s - sa) / span))
}

/// Heading (CCW from `+x`, radians) of the chord from arc length `from_m` to `to_m`, or
/// `None` when the chord is shorter than a millimetre.
pub fn chord_heading_rad(
    points_in_odom_m: &[DVec2],
    cumulative_m: &[f64],
    from_m: f64,
    to_m: f64,
) -> Option<f64> {
    let a = point_at_arc(points_in_odom_m, cumulative_m, from_m)?;
    let b = point_at_arc(points_in_odom_m, cumulative_m, to_m)?;
    heading_of(b - a)
}

/// Heading of a vector (CCW from `+x`, radians), or `None` for a vector under a millimetre.
pub fn heading_of(v: DVec2) -> Option<f64> {
    (v.length() >= 1e-3).then(|| v.y.atan2(v.x))
}

/// Wraps an angle to `(-pi, pi]`, radians.
pub fn wrap_angle_rad(angle_rad: f64) -> f64 {
    use std::f64::consts::PI;
    let mut a = angle_rad % (2.0 * PI);
    if a > PI {
        a -= 2.0 * PI;
    } else if a <= -PI {
        a += 2.0 * PI;
    }
    a
}

/// The point `distance_m` along a sequence of points from its first one (the last point when
/// the sequence is shorter; `None` when it is empty).
pub fn point_along(
    points_in_odom_m: impl IntoIterator<Item = DVec2>,
    distance_m: f64,
) -> Option<DVec2> {
    let mut iter = points_in_odom_m.into_iter();
    let mut prev = iter.next()?;
    let mut left = distance_m.max(0.0);
    for p in iter {
        let step = prev.distance(p);
        if step >= left && step > 0.0 {
            return Some(prev.lerp(p, left / step));
        }
        left -= step;
        prev = p;
    }
    Some(prev)
}

/// Heading of the chord from the first point to the point `window_m` along (radians, CCW
/// from `+x`), or `None` when that chord is under a millimetre.
pub fn start_heading_rad(points_in_odom_m: &[DVec2], window_m: f64) -> Option<f64> {
    let a = *points_in_odom_m.first()?;
    let b = point_along(points_in_odom_m.iter().copied(), window_m)?;
    heading_of(b - a)
}

/// Heading of the chord from the point `window_m` before the last point to the last point
/// (radians, CCW from `+x`), or `None` when that chord is under a millimetre.
pub fn end_heading_rad(points_in_odom_m: &[DVec2], window_m: f64) -> Option<f64> {
    let b = *points_in_odom_m.last()?;
    let a = point_along(points_in_odom_m.iter().rev().copied(), window_m)?;
    heading_of(b - a)
}

/// Distance from a point to the nearest point of a polyline, metres (a single point counts;
/// `None` for an empty polyline).
pub fn distance_to_polyline_m(points_in_odom_m: &[DVec2], point_in_odom_m: DVec2) -> Option<f64> {
    let first = points_in_odom_m.first()?;
    let mut best = first.distance(point_in_odom_m);
    for w in points_in_odom_m.windows(2) {
        if let [a, b] = w {
            best = best.min(point_segment_distance_m(point_in_odom_m, *a, *b));
        }
    }
    Some(best)
}

pub use sain_types::geometry::point_segment_distance_m;

/// Points every `spacing_m` along the polyline, starting at its first point and always
/// including its last point (empty for an empty polyline; a non-positive spacing gives the
/// two ends).
pub fn resample(points_in_odom_m: &[DVec2], spacing_m: f64) -> Vec<DVec2> {
    let cum = cumulative_arc_m(points_in_odom_m);
    let total = cum.last().copied().unwrap_or(0.0);
    let mut out = Vec::new();
    let Some(&first) = points_in_odom_m.first() else {
        return out;
    };
    out.push(first);
    if spacing_m > 0.0 && spacing_m.is_finite() {
        let n = (total / spacing_m).floor() as usize;
        for k in 1..=n {
            let s = k as f64 * spacing_m;
            if s < total {
                if let Some(p) = point_at_arc(points_in_odom_m, &cum, s) {
                    out.push(p);
                }
            }
        }
    }
    if let Some(&last) = points_in_odom_m.last() {
        if points_in_odom_m.len() > 1 {
            out.push(last);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn l_shape() -> Vec<DVec2> {
        vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(2.0, 0.0),
            DVec2::new(2.0, 3.0),
        ]
    }

    #[test]
    fn arc_length_queries() {
        let p = l_shape();
        assert!((polyline_length_m(&p) - 5.0).abs() < 1e-12);
        let cum = cumulative_arc_m(&p);
        assert_eq!(cum, vec![0.0, 2.0, 5.0]);
        assert_eq!(point_at_arc(&p, &cum, 1.0), Some(DVec2::new(1.0, 0.0)));
        assert_eq!(point_at_arc(&p, &cum, 3.5), Some(DVec2::new(2.0, 1.5)));
        assert_eq!(point_at_arc(&p, &cum, 99.0), Some(DVec2::new(2.0, 3.0)));
        assert_eq!(point_at_arc(&p, &cum, -1.0), Some(DVec2::ZERO));
        let before = chord_heading_rad(&p, &cum, 1.0, 2.0).unwrap();
        let after = chord_heading_rad(&p, &cum, 2.0, 3.0).unwrap();
        assert!(before.abs() < 1e-12);
        assert!((after - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert_eq!(point_at_arc(&[], &[], 0.0), None);
    }

    #[test]
    fn distances_and_resampling() {
        let p = l_shape();
        let d = distance_to_polyline_m(&p, DVec2::new(3.0, 1.0)).unwrap();
        assert!((d - 1.0).abs() < 1e-12);
        let d = distance_to_polyline_m(&p, DVec2::new(-3.0, 4.0)).unwrap();
        assert!((d - 5.0).abs() < 1e-12);
        assert_eq!(distance_to_polyline_m(&[], DVec2::ZERO), None);
        let r = resample(&p, 1.0);
        assert_eq!(r.len(), 6);
        assert_eq!(r.last(), Some(&DVec2::new(2.0, 3.0)));
        assert_eq!(r.get(3), Some(&DVec2::new(2.0, 1.0)));
    }

    #[test]
    fn headings_at_the_ends() {
        let p = l_shape();
        assert_eq!(
            point_along(p.iter().copied(), 2.5),
            Some(DVec2::new(2.0, 0.5))
        );
        assert_eq!(
            point_along(p.iter().copied(), 50.0),
            Some(DVec2::new(2.0, 3.0))
        );
        assert!(start_heading_rad(&p, 1.0).unwrap().abs() < 1e-12);
        let end = end_heading_rad(&p, 1.0).unwrap();
        assert!((end - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        // A window spanning the corner gives the chord's heading.
        let across = start_heading_rad(&p, 4.0).unwrap();
        assert!((across - 1.0f64.atan2(1.0)).abs() < 1e-12);
        assert_eq!(start_heading_rad(&[DVec2::ZERO], 1.0), None);
    }

    #[test]
    fn angles_wrap() {
        use std::f64::consts::PI;
        assert!((wrap_angle_rad(1.5 * PI) + 0.5 * PI).abs() < 1e-12);
        assert!((wrap_angle_rad(-PI) - PI).abs() < 1e-12);
        assert!((wrap_angle_rad(0.3) - 0.3).abs() < 1e-12);
    }
}
