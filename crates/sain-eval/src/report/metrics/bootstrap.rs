//! Percentile-bootstrap confidence intervals for a mean (SR and SPL intervals in reports).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Percentile-bootstrap confidence interval of the mean of `values`.
///
/// Draws `resamples` resamples of `values.len()` values with replacement from a
/// `ChaCha8Rng` seeded with `seed`, takes each resample's mean, and returns the
/// `(1 - confidence) / 2` and `(1 + confidence) / 2` quantiles of those means (linear
/// interpolation between order statistics). The same inputs and seed give the same interval.
///
/// `None` when `values` is empty, `resamples` is 0, `confidence` is not strictly between 0 and
/// 1, or a value is not finite. For SR pass 100 for a success and 0 for a failure to get the
/// interval in percent.
///
/// ```
/// use sain_eval::report::metrics::bootstrap_ci;
/// let sr: Vec<f64> = (0..100).map(|i| if i % 4 == 0 { 100.0 } else { 0.0 }).collect();
/// let (low, high) = bootstrap_ci(&sr, 2000, 0.95, 1).unwrap();
/// assert!(low < 25.0 && 25.0 < high);
/// ```
pub fn bootstrap_ci(
    values: &[f64],
    resamples: usize,
    confidence: f64,
    seed: u64,
) -> Option<(f64, f64)> {
    let valid = !values.is_empty()
        && resamples > 0
        && confidence > 0.0
        && confidence < 1.0
        && values.iter().all(|v| v.is_finite());
    if !valid {
        return None;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = values.len();
    let mut means: Vec<f64> = (0..resamples)
        .map(|_| {
            let sum: f64 = (0..n)
                .filter_map(|_| values.get(rng.random_range(0..n)))
                .sum();
            sum / n as f64
        })
        .collect();
    means.sort_by(f64::total_cmp);
    let tail = (1.0 - confidence) / 2.0;
    Some((
        quantile_sorted(&means, tail)?,
        quantile_sorted(&means, 1.0 - tail)?,
    ))
}

/// The `q`-quantile (`0 <= q <= 1`) of ascending `sorted` values, interpolating linearly
/// between the order statistics at rank `q * (n - 1)`. `None` for an empty slice or `q`
/// outside `[0, 1]`.
pub fn quantile_sorted(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() || !(0.0..=1.0).contains(&q) {
        return None;
    }
    let rank = q * (sorted.len() - 1) as f64;
    let below = rank.floor() as usize;
    let above = rank.ceil() as usize;
    let low = *sorted.get(below)?;
    let high = *sorted.get(above)?;
    Some(low + (high - low) * (rank - below as f64))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn successes(n: usize, every: usize) -> Vec<f64> {
        (0..n)
            .map(|i| if i % every == 0 { 100.0 } else { 0.0 })
            .collect()
    }

    #[test]
    fn quantiles_interpolate_between_order_statistics() {
        let sorted = [1.0, 2.0, 4.0, 8.0];
        assert_eq!(quantile_sorted(&sorted, 0.0), Some(1.0));
        assert_eq!(quantile_sorted(&sorted, 1.0), Some(8.0));
        assert_eq!(quantile_sorted(&sorted, 0.5), Some(3.0));
        assert_eq!(quantile_sorted(&sorted, 0.25), Some(1.75));
        assert_eq!(quantile_sorted(&[5.0], 0.3), Some(5.0));
        assert_eq!(quantile_sorted(&[], 0.5), None);
        assert_eq!(quantile_sorted(&sorted, 1.5), None);
    }

    #[test]
    fn same_seed_same_interval_other_seed_other_interval() {
        let values = successes(200, 4);
        let a = bootstrap_ci(&values, 1000, 0.95, 42).unwrap();
        let b = bootstrap_ci(&values, 1000, 0.95, 42).unwrap();
        let c = bootstrap_ci(&values, 1000, 0.95, 43).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, c);
    }

    #[test]
    fn interval_contains_the_mean_and_has_the_expected_width() {
        let values = successes(500, 4); // SR 25 %
        let (low, high) = bootstrap_ci(&values, 2000, 0.95, 3).unwrap();
        assert!(low < 25.0 && 25.0 < high, "({low}, {high})");
        // Normal approximation: 1.96 * sqrt(25 * 75 / 500) = 3.80 points each side.
        let half_width = (high - low) / 2.0;
        assert!((half_width - 3.80).abs() < 0.6, "half width {half_width}");
    }

    #[test]
    fn interval_shrinks_with_more_data() {
        let small = bootstrap_ci(&successes(50, 4), 2000, 0.95, 9).unwrap();
        let large = bootstrap_ci(&successes(800, 4), 2000, 0.95, 9).unwrap();
        assert!(large.1 - large.0 < 0.5 * (small.1 - small.0));
    }

    #[test]
    fn higher_confidence_gives_a_wider_interval() {
        let values = successes(300, 3);
        let narrow = bootstrap_ci(&values, 2000, 0.5, 5).unwrap();
        let wide = bootstrap_ci(&values, 2000, 0.99, 5).unwrap();
        assert!(wide.0 < narrow.0 && narrow.1 < wide.1);
    }

    #[test]
    fn constant_values_give_a_point_interval() {
        assert_eq!(bootstrap_ci(&[0.5; 20], 100, 0.95, 0), Some((0.5, 0.5)));
    }

    #[test]
    fn degenerate_inputs_give_none() {
        assert_eq!(bootstrap_ci(&[], 100, 0.95, 0), None);
        assert_eq!(bootstrap_ci(&[1.0], 0, 0.95, 0), None);
        assert_eq!(bootstrap_ci(&[1.0], 100, 1.0, 0), None);
        assert_eq!(bootstrap_ci(&[1.0], 100, 0.0, 0), None);
        assert_eq!(bootstrap_ci(&[1.0, f64::NAN], 100, 0.95, 0), None);
    }
}
