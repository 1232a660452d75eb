//! Significant turns of a polyline.
//!
//! The polyline is simplified with Douglas-Peucker (tolerance `tolerance_m` removes the
//! staircase of skeleton cells), the heading change at every kept vertex is measured, and
//! consecutive changes of the same sign closer than `merge_distance_m` are summed (a corner
//! that the skeleton cuts diagonally becomes one turn, not two half turns). Merged changes of
//! at least `threshold_rad` are the significant turns.

use glam::DVec2;
use serde::{Deserialize, Serialize};

use super::polyline::{
    cumulative_arc_m, heading_of, point_at_arc, point_segment_distance_m, wrap_angle_rad,
};

/// Vertex heading changes below this are noise and are dropped before merging, radians.
const NOISE_TURN_RAD: f64 = 5.0 * std::f64::consts::PI / 180.0;

/// One significant turn of a polyline.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PolylineTurn {
    /// Arc length of the turn along the polyline (mean over merged vertices), metres.
    pub arc_m: f64,
    /// Signed heading change, radians, CCW (left) positive.
    pub angle_rad: f64,
    /// The point of the polyline at `arc_m`, odometry frame, metres.
    pub point_in_odom_m: DVec2,
}

/// Indices of the vertices Douglas-Peucker keeps at `tolerance_m` (always the two ends).
pub fn simplify_indices(points_in_odom_m: &[DVec2], tolerance_m: f64) -> Vec<usize> {
    let n = points_in_odom_m.len();
    if n <= 2 {
        return (0..n).collect();
    }
    let mut keep = vec![false; n];
    if let Some(k) = keep.first_mut() {
        *k = true;
    }
    if let Some(k) = keep.last_mut() {
        *k = true;
    }
    let mut stack = vec![(0usize, n - 1)];
    while let Some((i, j)) = stack.pop() {
        if j <= i + 1 {
            continue;
        }
        let (Some(&a), Some(&b)) = (points_in_odom_m.get(i), points_in_odom_m.get(j)) else {
            continue;
        };
        let mut worst = (0.0, i);
        for (k, &p) in points_in_odom_m.iter().enumerate().take(j).skip(i + 1) {
            let d = point_segment_distance_m(p, a, b);
            if d > worst.0 {
                worst = (d, k);
            }
        }
        if worst.0 > tolerance_m {
            if let Some(flag) = keep.get_mut(worst.1) {
                *flag = true;
            }
            stack.push((i, worst.1));
            stack.push((worst.1, j));
        }
    }
    keep.iter()
        .enumerate()
        .filter_map(|(k, &f)| f.then_some(k))
        .collect()
}

/// The significant turns of a polyline, in order (see the module docs).
pub fn significant_turns(
    points_in_odom_m: &[DVec2],
    tolerance_m: f64,
    merge_distance_m: f64,
    threshold_rad: f64,
) -> Vec<PolylineTurn> {
    let cum = cumulative_arc_m(points_in_odom_m);
    let kept = simplify_indices(points_in_odom_m, tolerance_m);
    // (arc, angle) of every kept interior vertex with a non-negligible heading change.
    let mut vertex_turns: Vec<(f64, f64)> = Vec::new();
    for w in kept.windows(3) {
        let [i, j, k] = w else { continue };
        let (Some(&a), Some(&b), Some(&c)) = (
            points_in_odom_m.get(*i),
            points_in_odom_m.get(*j),
            points_in_odom_m.get(*k),
        ) else {
            continue;
        };
        let (Some(h_in), Some(h_out)) = (heading_of(b - a), heading_of(c - b)) else {
            continue;
        };
        let angle = wrap_angle_rad(h_out - h_in);
        if angle.abs() >= NOISE_TURN_RAD {
            vertex_turns.push((cum.get(*j).copied().unwrap_or(0.0), angle));
        }
    }
    // Merge runs of same-sign turns that follow each other closely.
    let mut merged: Vec<(f64, f64, usize, f64)> = Vec::new(); // (arc sum, angle, count, last arc)
    for (arc, angle) in vertex_turns {
        match merged.last_mut() {
            Some(run) if run.1.signum() == angle.signum() && arc - run.3 < merge_distance_m => {
                run.0 += arc;
                run.1 += angle;
                run.2 += 1;
                run.3 = arc;
            }
            _ => merged.push((arc, angle, 1, arc)),
        }
    }
    merged
        .into_iter()
        .filter(|run| run.1.abs() >= threshold_rad)
        .map(|(arc_sum, angle, count, _)| {
            let arc_m = arc_sum / count as f64;
            PolylineTurn {
                arc_m,
                angle_rad: wrap_angle_rad(angle),
                point_in_odom_m: point_at_arc(points_in_odom_m, &cum, arc_m).unwrap_or_default(),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    const THRESHOLD: f64 = 45.0 * std::f64::consts::PI / 180.0;

    /// Dense points along straight segments through the given corners, every 0.1 m, with a
    /// small alternating wobble like a skeleton's staircase.
    fn dense(corners: &[DVec2]) -> Vec<DVec2> {
        let mut out = Vec::new();
        for w in corners.windows(2) {
            let (a, b) = (w[0], w[1]);
            let n = (a.distance(b) / 0.1).round() as usize;
            let normal = (b - a).perp().normalize();
            for k in 0..n {
                let wobble = if k % 2 == 0 { 0.03 } else { -0.03 };
                out.push(a.lerp(b, k as f64 / n as f64) + normal * wobble);
            }
        }
        out.push(*corners.last().unwrap());
        out
    }

    #[test]
    fn a_straight_wobbly_line_has_no_turns() {
        let p = dense(&[DVec2::ZERO, DVec2::new(5.0, 0.0)]);
        assert_eq!(simplify_indices(&p, 0.15), vec![0, p.len() - 1]);
        assert!(significant_turns(&p, 0.15, 1.0, THRESHOLD).is_empty());
    }

    #[test]
    fn corners_are_found_with_their_sign() {
        // Left at (3, 0), then right at (3, 2).
        let p = dense(&[
            DVec2::ZERO,
            DVec2::new(3.0, 0.0),
            DVec2::new(3.0, 2.0),
            DVec2::new(6.0, 2.0),
        ]);
        let turns = significant_turns(&p, 0.15, 1.0, THRESHOLD);
        assert_eq!(turns.len(), 2, "{turns:?}");
        assert!((turns[0].angle_rad - FRAC_PI_2).abs() < 0.1);
        assert!(turns[0].point_in_odom_m.distance(DVec2::new(3.0, 0.0)) < 0.2);
        assert!((turns[1].angle_rad + FRAC_PI_2).abs() < 0.1);
        assert!(turns[1].point_in_odom_m.distance(DVec2::new(3.0, 2.0)) < 0.2);
        assert!(turns[1].arc_m > turns[0].arc_m);
    }

    #[test]
    fn a_cut_corner_is_one_turn() {
        // A 90 degree left made of two 45 degree bends 0.5 m apart.
        let p = dense(&[
            DVec2::ZERO,
            DVec2::new(3.0, 0.0),
            DVec2::new(3.35, 0.35),
            DVec2::new(3.35, 3.0),
        ]);
        let turns = significant_turns(&p, 0.15, 1.0, THRESHOLD);
        assert_eq!(turns.len(), 1, "{turns:?}");
        assert!((turns[0].angle_rad - FRAC_PI_2).abs() < 0.1);
        // Two lefts 2 m apart stay two turns.
        let u = dense(&[
            DVec2::ZERO,
            DVec2::new(3.0, 0.0),
            DVec2::new(3.0, 2.0),
            DVec2::new(0.0, 2.0),
        ]);
        let turns = significant_turns(&u, 0.15, 1.0, THRESHOLD);
        assert_eq!(turns.len(), 2, "{turns:?}");
        assert!(turns.iter().all(|t| (t.angle_rad - FRAC_PI_2).abs() < 0.1));
    }
}
