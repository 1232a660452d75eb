//! Polyline operations on floor-plane paths (world frame, metres): length, truncation,
//! simplification, waypoint spacing and signed turn angles.

use glam::DVec2;
use sain_types::pose::wrap_angle_rad;

/// Cumulative arc length at every vertex (first entry 0), metres.
pub(crate) fn cumulative_lengths_m(path: &[DVec2]) -> Vec<f64> {
    let mut out = Vec::with_capacity(path.len());
    let mut total = 0.0;
    let mut previous: Option<DVec2> = None;
    for p in path {
        if let Some(q) = previous {
            total += p.distance(q);
        }
        out.push(total);
        previous = Some(*p);
    }
    out
}

/// Total length, metres.
pub(crate) fn length_m(path: &[DVec2]) -> f64 {
    cumulative_lengths_m(path).last().copied().unwrap_or(0.0)
}

/// The first `max_length_m` of the path; the cut point is interpolated on its segment.
pub(crate) fn truncate(path: &[DVec2], max_length_m: f64) -> Vec<DVec2> {
    let mut out = Vec::new();
    let mut travelled = 0.0;
    for (k, p) in path.iter().enumerate() {
        let Some(previous) = k.checked_sub(1).and_then(|j| path.get(j)) else {
            out.push(*p);
            continue;
        };
        let step = p.distance(*previous);
        if travelled + step >= max_length_m {
            let remaining = (max_length_m - travelled).max(0.0);
            let cut = if step > 0.0 {
                previous.lerp(*p, remaining / step)
            } else {
                *p
            };
            if out.last().is_none_or(|l: &DVec2| l.distance(cut) > 1e-9) {
                out.push(cut);
            }
            return out;
        }
        travelled += step;
        out.push(*p);
    }
    out
}

/// Indices of the vertices Douglas-Peucker keeps with `tolerance_m`: the first and last
/// always, and any vertex farther than the tolerance from the chord of its span.
pub(crate) fn simplify(path: &[DVec2], tolerance_m: f64) -> Vec<usize> {
    if path.len() <= 2 {
        return (0..path.len()).collect();
    }
    let mut keep = vec![false; path.len()];
    if let Some(first) = keep.first_mut() {
        *first = true;
    }
    if let Some(last) = keep.last_mut() {
        *last = true;
    }
    let mut spans = vec![(0usize, path.len() - 1)];
    while let Some((a, b)) = spans.pop() {
        let (Some(pa), Some(pb)) = (path.get(a), path.get(b)) else {
            continue;
        };
        let mut worst: Option<(usize, f64)> = None;
        for k in a + 1..b {
            if let Some(p) = path.get(k) {
                let d = distance_to_segment(*p, *pa, *pb);
                if worst.is_none_or(|(_, w)| d > w) {
                    worst = Some((k, d));
                }
            }
        }
        if let Some((k, d)) = worst {
            if d > tolerance_m {
                if let Some(flag) = keep.get_mut(k) {
                    *flag = true;
                }
                spans.push((a, k));
                spans.push((k, b));
            }
        }
    }
    keep.iter()
        .enumerate()
        .filter(|(_, k)| **k)
        .map(|(i, _)| i)
        .collect()
}

/// From the vertex indices `kept` of `path`, drops those closer than `min_spacing_m` to the
/// previous kept one. The first is always kept; the last replaces the one before it when the
/// two are too close (unless that one is the first).
pub(crate) fn space_out(path: &[DVec2], kept: &[usize], min_spacing_m: f64) -> Vec<usize> {
    let mut out: Vec<usize> = Vec::new();
    let last_index = kept.last().copied();
    for &k in kept {
        let Some(p) = path.get(k) else { continue };
        let Some(&previous) = out.last() else {
            out.push(k);
            continue;
        };
        let far_enough = path
            .get(previous)
            .is_some_and(|q| q.distance(*p) >= min_spacing_m);
        if far_enough {
            out.push(k);
        } else if Some(k) == last_index {
            if out.len() > 1 {
                out.pop();
            }
            out.push(k);
        }
    }
    out
}

pub(crate) use sain_types::geometry::point_segment_distance_m as distance_to_segment;

/// Heading of a direction vector, radians CCW from world `+x`.
pub(crate) fn heading_rad(direction: DVec2) -> f64 {
    direction.y.atan2(direction.x)
}

/// Signed angle to turn from heading `from_rad` to heading `to_rad`, in `(-pi, pi]`:
/// positive is a left (counter-clockwise) turn.
pub(crate) fn signed_turn_rad(from_rad: f64, to_rad: f64) -> f64 {
    wrap_angle_rad(to_rad - from_rad)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    fn v(x: f64, y: f64) -> DVec2 {
        DVec2::new(x, y)
    }

    #[test]
    fn lengths_accumulate() {
        let path = [v(0.0, 0.0), v(3.0, 0.0), v(3.0, 4.0)];
        assert_eq!(cumulative_lengths_m(&path), [0.0, 3.0, 7.0]);
        assert_eq!(length_m(&path), 7.0);
        assert_eq!(length_m(&[]), 0.0);
        assert_eq!(length_m(&path[..1]), 0.0);
    }

    #[test]
    fn truncation_interpolates_the_cut() {
        let path = [v(0.0, 0.0), v(3.0, 0.0), v(3.0, 4.0)];
        let cut = truncate(&path, 4.0);
        assert_eq!(cut.len(), 3);
        assert!((cut[2] - v(3.0, 1.0)).length() < 1e-12);
        assert!((length_m(&cut) - 4.0).abs() < 1e-12);
        assert_eq!(truncate(&path, 3.0), vec![v(0.0, 0.0), v(3.0, 0.0)]);
        assert_eq!(truncate(&path, 100.0), path.to_vec());
        assert!(truncate(&[], 1.0).is_empty());
    }

    #[test]
    fn simplification_keeps_corners_and_drops_jaggies() {
        // A grid staircase along x with 5 cm steps, then a real corner.
        let mut path = Vec::new();
        for k in 0..=20 {
            path.push(v(k as f64 * 0.1, if k % 2 == 0 { 0.0 } else { 0.05 }));
        }
        path.push(v(2.0, 2.0));
        let kept = simplify(&path, 0.15);
        assert_eq!(kept, vec![0, 20, 21]);
        assert_eq!(simplify(&path[..2], 0.1), vec![0, 1]);
    }

    #[test]
    fn spacing_drops_close_waypoints_but_keeps_the_end() {
        let path = [v(0.0, 0.0), v(0.3, 0.0), v(2.0, 0.0), v(2.0, 0.5)];
        assert_eq!(space_out(&path, &[0, 1, 2, 3], 1.0), vec![0, 3]);
        let path = [v(0.0, 0.0), v(0.3, 0.0)];
        assert_eq!(space_out(&path, &[0, 1], 1.0), vec![0, 1]);
        let path = [v(0.0, 0.0), v(2.0, 0.0), v(2.0, 2.0)];
        assert_eq!(space_out(&path, &[0, 1, 2], 1.0), vec![0, 1, 2]);
    }

    #[test]
    fn left_turns_are_positive() {
        // Heading +x, then +y: a counter-clockwise, left turn.
        let t = signed_turn_rad(heading_rad(v(1.0, 0.0)), heading_rad(v(0.0, 1.0)));
        assert!((t - FRAC_PI_2).abs() < 1e-12);
        let t = signed_turn_rad(heading_rad(v(1.0, 0.0)), heading_rad(v(0.0, -1.0)));
        assert!((t + FRAC_PI_2).abs() < 1e-12);
        // Across the +-pi seam.
        let t = signed_turn_rad(3.0, -3.0);
        assert!((t - (std::f64::consts::TAU - 6.0)).abs() < 1e-12);
        assert_eq!(
            distance_to_segment(v(1.0, 1.0), v(0.0, 0.0), v(2.0, 0.0)),
            1.0
        );
        assert_eq!(
            distance_to_segment(v(3.0, 0.0), v(0.0, 0.0), v(0.0, 0.0)),
            3.0
        );
    }
}
