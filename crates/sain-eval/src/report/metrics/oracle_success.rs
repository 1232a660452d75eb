//! OS: the agent came within the oracle-success radius at some recorded step.

/// Whether any recorded distance to the goal (after reset, after each counted step, including
/// the final one) is strictly below `oracle_success_distance_m` (3.0 m in IIGN).
///
/// Non-finite (unreachable) entries never count.
///
/// ```
/// use sain_eval::report::metrics::oracle_success;
/// assert!(oracle_success(&[6.0, 2.9, 6.0], 3.0));
/// assert!(!oracle_success(&[6.0, 3.0], 3.0));
/// ```
pub fn oracle_success(distance_to_goal_m: &[f64], oracle_success_distance_m: f64) -> bool {
    distance_to_goal_m
        .iter()
        .any(|d| *d < oracle_success_distance_m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_intermediate_step_inside_the_radius_is_enough() {
        assert!(oracle_success(&[8.0, 5.0, 2.0, 5.0, 9.0], 3.0));
    }

    #[test]
    fn the_boundary_is_exclusive_and_nan_does_not_count() {
        assert!(!oracle_success(&[8.0, 3.0, 5.0], 3.0));
        assert!(!oracle_success(&[f64::NAN, f64::INFINITY], 3.0));
        assert!(!oracle_success(&[], 3.0));
    }

    #[test]
    fn the_start_and_the_final_step_count() {
        assert!(oracle_success(&[2.0, 4.0, 5.0], 3.0));
        assert!(oracle_success(&[5.0, 4.0, 2.5], 3.0));
    }
}
