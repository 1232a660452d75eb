//! Thresholds that decide success, oracle success and stop failures.

use serde::{Deserialize, Serialize};

use super::MetricsError;

/// Distance thresholds of the IIGN metrics, in metres of geodesic distance to the nearest goal
/// view point. The defaults are the public benchmark's and the paper's values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SuccessConfig {
    /// A STOP strictly closer than this is a success (SR). Default 0.25 m.
    pub success_distance_m: f64,
    /// Being strictly closer than this at any recorded step is an oracle success (OS).
    /// Default 3.0 m.
    pub oracle_success_distance_m: f64,
    /// A failed STOP with `success_distance_m <= NE <` this is a stop failure (ST).
    /// Default 1.0 m.
    pub stop_fail_max_ne_m: f64,
}

impl Default for SuccessConfig {
    fn default() -> Self {
        Self {
            success_distance_m: 0.25,
            oracle_success_distance_m: 3.0,
            stop_fail_max_ne_m: 1.0,
        }
    }
}

impl SuccessConfig {
    /// Checks that every threshold is finite and that
    /// `0 < success_distance_m < stop_fail_max_ne_m <= oracle_success_distance_m`.
    ///
    /// The ordering keeps the taxonomy consistent: every success is an oracle success and every
    /// stop failure (ST) lies inside the oracle-success range.
    pub fn validate(&self) -> Result<(), MetricsError> {
        let finite_positive = |field: &'static str, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(MetricsError::InvalidConfig {
                    field,
                    value,
                    reason: "must be finite and positive",
                })
            }
        };
        finite_positive("success_distance_m", self.success_distance_m)?;
        finite_positive("oracle_success_distance_m", self.oracle_success_distance_m)?;
        finite_positive("stop_fail_max_ne_m", self.stop_fail_max_ne_m)?;
        if self.stop_fail_max_ne_m <= self.success_distance_m {
            return Err(MetricsError::InvalidConfig {
                field: "stop_fail_max_ne_m",
                value: self.stop_fail_max_ne_m,
                reason: "must be greater than success_distance_m",
            });
        }
        if self.stop_fail_max_ne_m > self.oracle_success_distance_m {
            return Err(MetricsError::InvalidConfig {
                field: "stop_fail_max_ne_m",
                value: self.stop_fail_max_ne_m,
                reason: "must not exceed oracle_success_distance_m",
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_benchmark_values_and_valid() {
        let config = SuccessConfig::default();
        assert_eq!(config.success_distance_m, 0.25);
        assert_eq!(config.oracle_success_distance_m, 3.0);
        assert_eq!(config.stop_fail_max_ne_m, 1.0);
        assert_eq!(config.validate(), Ok(()));
    }

    #[test]
    fn validate_names_the_bad_field() {
        let bad = |config: SuccessConfig| match config.validate() {
            Err(MetricsError::InvalidConfig { field, .. }) => field,
            other => panic!("expected a config error, got {other:?}"),
        };
        let base = SuccessConfig::default();
        assert_eq!(
            bad(SuccessConfig {
                success_distance_m: 0.0,
                ..base
            }),
            "success_distance_m"
        );
        assert_eq!(
            bad(SuccessConfig {
                oracle_success_distance_m: f64::NAN,
                ..base
            }),
            "oracle_success_distance_m"
        );
        assert_eq!(
            bad(SuccessConfig {
                stop_fail_max_ne_m: 0.25,
                ..base
            }),
            "stop_fail_max_ne_m"
        );
        assert_eq!(
            bad(SuccessConfig {
                stop_fail_max_ne_m: 3.5,
                ..base
            }),
            "stop_fail_max_ne_m"
        );
    }

    #[test]
    fn serde_fills_missing_fields_with_defaults_and_rejects_unknown_ones() {
        let config: SuccessConfig = serde_json::from_str(r#"{"success_distance_m":0.5}"#).unwrap();
        assert_eq!(config.success_distance_m, 0.5);
        assert_eq!(config.oracle_success_distance_m, 3.0);
        assert!(serde_json::from_str::<SuccessConfig>(r#"{"succes_distance_m":0.5}"#).is_err());
    }
}
