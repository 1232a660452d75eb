//! Exponential backoff with jitter drawn from a seeded RNG.

use std::time::Duration;

use rand::Rng;
use serde::{Deserialize, Serialize};

/// How long to wait between tries.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BackoffConfig {
    /// Extra tries after the first one fails with a retryable error.
    pub max_retries: u32,
    /// Wait before the first retry, milliseconds.
    pub initial_delay_ms: u64,
    /// Upper bound of any wait, milliseconds.
    pub max_delay_ms: u64,
    /// Relative jitter in [0, 1]: each wait is scaled by a factor drawn uniformly from
    /// `[1 - jitter, 1 + jitter]` (then capped at `max_delay_ms`).
    pub jitter: f64,
}

impl Default for BackoffConfig {
    fn default() -> Self {
        Self {
            max_retries: 3,
            initial_delay_ms: 200,
            max_delay_ms: 5_000,
            jitter: 0.25,
        }
    }
}

impl BackoffConfig {
    /// Checks that the jitter is in [0, 1] and the delays are ordered.
    pub fn validate(&self) -> Result<(), String> {
        if !(0.0..=1.0).contains(&self.jitter) {
            return Err(format!("backoff jitter {} is not in [0, 1]", self.jitter));
        }
        if self.initial_delay_ms > self.max_delay_ms {
            return Err(format!(
                "backoff initial_delay_ms {} exceeds max_delay_ms {}",
                self.initial_delay_ms, self.max_delay_ms
            ));
        }
        Ok(())
    }

    /// The wait before retry number `retry` (0 = the first retry): the initial delay
    /// doubled `retry` times, jittered, capped at the maximum.
    pub fn delay<R: Rng + ?Sized>(&self, retry: u32, rng: &mut R) -> Duration {
        let doubling = 2f64.powi(i32::try_from(retry.min(30)).unwrap_or(30));
        let base_ms = (self.initial_delay_ms as f64 * doubling).min(self.max_delay_ms as f64);
        let jitter = self.jitter.clamp(0.0, 1.0);
        let factor = if jitter > 0.0 {
            rng.random_range((1.0 - jitter)..=(1.0 + jitter))
        } else {
            1.0
        };
        let ms = (base_ms * factor).clamp(0.0, self.max_delay_ms as f64);
        Duration::from_micros((ms * 1000.0) as u64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn delays_double_until_the_cap_without_jitter() {
        let config = BackoffConfig {
            max_retries: 5,
            initial_delay_ms: 100,
            max_delay_ms: 500,
            jitter: 0.0,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let delays: Vec<u128> = (0..5)
            .map(|i| config.delay(i, &mut rng).as_millis())
            .collect();
        assert_eq!(delays, vec![100, 200, 400, 500, 500]);
    }

    #[test]
    fn jitter_stays_in_band_and_is_seeded() {
        let config = BackoffConfig {
            jitter: 0.5,
            ..BackoffConfig::default()
        };
        let mut a = ChaCha8Rng::seed_from_u64(7);
        let mut b = ChaCha8Rng::seed_from_u64(7);
        let mut seen = Vec::new();
        for _ in 0..50 {
            let d = config.delay(0, &mut a);
            assert_eq!(d, config.delay(0, &mut b));
            assert!(d >= Duration::from_millis(100) && d <= Duration::from_millis(300));
            seen.push(d);
        }
        seen.dedup();
        assert!(seen.len() > 1, "jitter must vary the delay");
    }

    #[test]
    fn validate_rejects_bad_jitter_and_order() {
        let mut config = BackoffConfig::default();
        assert!(config.validate().is_ok());
        config.jitter = 1.5;
        assert!(config.validate().is_err());
        config.jitter = 0.1;
        config.initial_delay_ms = 10_000;
        assert!(config.validate().is_err());
    }
}
