//! SPL: success weighted by (normalised inverse) path length.

/// SPL of one episode: `success * d0 / max(d0, L)`, with `d0` the geodesic start distance and
/// `L` the distance actually walked, both in metres.
///
/// When `d0 = L = 0` (the agent started on a goal view point and stopped without moving) the
/// ratio is taken as 1: the walked path equals the shortest one. With `d0 = 0` and `L > 0` the
/// formula gives 0, the limit of `d0 / L` as `d0` shrinks. Inputs are expected to be finite and
/// non-negative (see `EpisodeTrace::validate`); anything else yields 0.
///
/// ```
/// use sain_eval::report::metrics::spl;
/// assert_eq!(spl(true, 4.0, 8.0), 0.5);
/// assert_eq!(spl(true, 4.0, 3.0), 1.0); // walking less than d0 (sliding, rounding) caps at 1
/// assert_eq!(spl(false, 4.0, 4.0), 0.0);
/// ```
pub fn spl(success: bool, start_distance_m: f64, path_length_m: f64) -> f64 {
    if !success || !start_distance_m.is_finite() || !path_length_m.is_finite() {
        return 0.0;
    }
    let d0 = start_distance_m.max(0.0);
    let denominator = d0.max(path_length_m);
    if denominator <= 0.0 {
        1.0
    } else {
        d0 / denominator
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn detours_lower_spl_in_proportion() {
        // Shortest path 6 m; the agent walks 6 m, then 9 m (a 3 m detour), then 12 m.
        assert_eq!(spl(true, 6.0, 6.0), 1.0);
        assert!((spl(true, 6.0, 9.0) - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(spl(true, 6.0, 12.0), 0.5);
    }

    #[test]
    fn failures_score_zero_whatever_the_path() {
        assert_eq!(spl(false, 6.0, 6.0), 0.0);
        assert_eq!(spl(false, 0.0, 0.0), 0.0);
    }

    #[test]
    fn zero_start_distance_is_well_defined() {
        assert_eq!(spl(true, 0.0, 0.0), 1.0);
        assert_eq!(spl(true, 0.0, 2.0), 0.0);
    }

    #[test]
    fn non_finite_inputs_score_zero_not_nan() {
        assert_eq!(spl(true, f64::NAN, 2.0), 0.0);
        assert_eq!(spl(true, 2.0, f64::INFINITY), 0.0);
    }
}
