//! SR: the agent called STOP close enough to the goal.

/// Whether an episode is a success: the agent called STOP and its final distance to the nearest
/// goal view point is strictly below `success_distance_m` (0.25 m in IIGN).
///
/// A non-finite (unreachable) final distance is never a success.
///
/// ```
/// use sain_eval::report::metrics::is_success;
/// assert!(is_success(true, 0.2, 0.25));
/// assert!(!is_success(true, 0.25, 0.25));
/// assert!(!is_success(false, 0.0, 0.25));
/// ```
pub fn is_success(called_stop: bool, final_distance_m: f64, success_distance_m: f64) -> bool {
    called_stop && final_distance_m < success_distance_m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn success_needs_a_stop_strictly_inside_the_radius() {
        assert!(is_success(true, 0.0, 0.25));
        assert!(is_success(true, 0.249_999, 0.25));
        assert!(!is_success(true, 0.25, 0.25));
        assert!(!is_success(true, 0.3, 0.25));
        assert!(!is_success(false, 0.1, 0.25));
    }

    #[test]
    fn unreachable_final_position_is_not_a_success() {
        assert!(!is_success(true, f64::NAN, 0.25));
        assert!(!is_success(true, f64::INFINITY, 0.25));
    }
}
