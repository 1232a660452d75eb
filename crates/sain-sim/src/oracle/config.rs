//! The oracle's tunable rules, with the public benchmark's values as defaults.

use serde::{Deserialize, Serialize};

use super::{OracleError, Phrasing};

/// Rules of the oracle. Distances in metres, angles in degrees (this is configuration, the
/// edge of the system; the oracle works in radians inside).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OracleConfig {
    /// Length of the path a route answer describes, metres (the public oracle: about 4 m).
    pub route_horizon_m: f64,
    /// Minimum distance between consecutive route waypoints, metres (public: 1 m).
    pub min_waypoint_spacing_m: f64,
    /// An initial heading change at least this large is "turn around", degrees (public: 120).
    pub turn_around_deg: f64,
    /// An initial heading change over this is "turn left/right about N degrees", degrees
    /// (public: 20); smaller ones are "go straight".
    pub initial_turn_min_deg: f64,
    /// A later heading change over this is reported as a turn, degrees (public: 40).
    pub landmark_turn_min_deg: f64,
    /// A turn is described by the nearest object within this floor distance of the turn
    /// point, metres.
    pub landmark_radius_m: f64,
    /// Disambiguation says "yes" only when the target is nearer than this, metres of navigable
    /// path (public: 3 m).
    pub disambiguation_max_path_m: f64,
    /// Disambiguation says "yes" only when at least this many pixels of the current frame's
    /// instance-id image belong to the target.
    pub min_visible_pixels: usize,
    /// A route question asked with less than this much path (or geodesic distance) left is
    /// answered "it is right here", metres.
    pub at_goal_path_m: f64,
    /// The phrasing table information answers are worded with: `"default"`, or
    /// `"test-alternate"` (a second table with other synonyms and frames, for tests that
    /// check the agent's parser is not tuned to the default one).
    pub phrasing: Phrasing,
}

impl Default for OracleConfig {
    fn default() -> Self {
        Self {
            route_horizon_m: 4.0,
            min_waypoint_spacing_m: 1.0,
            turn_around_deg: 120.0,
            initial_turn_min_deg: 20.0,
            landmark_turn_min_deg: 40.0,
            landmark_radius_m: 1.5,
            disambiguation_max_path_m: 3.0,
            min_visible_pixels: 150,
            at_goal_path_m: 0.5,
            phrasing: Phrasing::Default,
        }
    }
}

impl OracleConfig {
    /// Checks that every value is finite and in range.
    ///
    /// ```
    /// use sain_sim::oracle::OracleConfig;
    /// assert!(OracleConfig::default().validate().is_ok());
    /// let bad = OracleConfig { route_horizon_m: -1.0, ..OracleConfig::default() };
    /// assert!(bad.validate().is_err());
    /// ```
    pub fn validate(&self) -> Result<(), OracleError> {
        let positive = [
            ("route_horizon_m", self.route_horizon_m),
            ("min_waypoint_spacing_m", self.min_waypoint_spacing_m),
            ("landmark_radius_m", self.landmark_radius_m),
            ("disambiguation_max_path_m", self.disambiguation_max_path_m),
        ];
        for (field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(OracleError::InvalidConfig {
                    field,
                    reason: format!("must be a positive number of metres, got {value}"),
                });
            }
        }
        if !(self.at_goal_path_m.is_finite() && self.at_goal_path_m >= 0.0) {
            return Err(OracleError::InvalidConfig {
                field: "at_goal_path_m",
                reason: format!("must be zero or more metres, got {}", self.at_goal_path_m),
            });
        }
        let angles = [
            ("turn_around_deg", self.turn_around_deg),
            ("initial_turn_min_deg", self.initial_turn_min_deg),
            ("landmark_turn_min_deg", self.landmark_turn_min_deg),
        ];
        for (field, value) in angles {
            if !(value.is_finite() && (0.0..=180.0).contains(&value)) {
                return Err(OracleError::InvalidConfig {
                    field,
                    reason: format!("must be between 0 and 180 degrees, got {value}"),
                });
            }
        }
        if self.initial_turn_min_deg >= self.turn_around_deg {
            return Err(OracleError::InvalidConfig {
                field: "initial_turn_min_deg",
                reason: format!(
                    "must be smaller than turn_around_deg ({}), got {}",
                    self.turn_around_deg, self.initial_turn_min_deg
                ),
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_public_values_and_valid() {
        let c = OracleConfig::default();
        assert_eq!(c.route_horizon_m, 4.0);
        assert_eq!(c.min_waypoint_spacing_m, 1.0);
        assert_eq!(c.turn_around_deg, 120.0);
        assert_eq!(c.initial_turn_min_deg, 20.0);
        assert_eq!(c.landmark_turn_min_deg, 40.0);
        assert_eq!(c.disambiguation_max_path_m, 3.0);
        assert!(c.validate().is_ok());
    }

    #[test]
    fn invalid_values_name_their_field() {
        let cases = [
            OracleConfig {
                min_waypoint_spacing_m: 0.0,
                ..OracleConfig::default()
            },
            OracleConfig {
                landmark_radius_m: f64::NAN,
                ..OracleConfig::default()
            },
            OracleConfig {
                turn_around_deg: 200.0,
                ..OracleConfig::default()
            },
            OracleConfig {
                initial_turn_min_deg: 150.0,
                ..OracleConfig::default()
            },
            OracleConfig {
                at_goal_path_m: -0.1,
                ..OracleConfig::default()
            },
        ];
        let fields = [
            "min_waypoint_spacing_m",
            "landmark_radius_m",
            "turn_around_deg",
            "initial_turn_min_deg",
            "at_goal_path_m",
        ];
        for (config, field) in cases.iter().zip(fields) {
            match config.validate() {
                Err(OracleError::InvalidConfig { field: f, .. }) => assert_eq!(f, field),
                other => panic!("expected an error for {field}, got {other:?}"),
            }
        }
    }

    #[test]
    fn serde_fills_defaults_and_rejects_unknown_fields() {
        let c: OracleConfig = serde_json::from_str(r#"{"route_horizon_m": 6.0}"#).unwrap();
        assert_eq!(c.route_horizon_m, 6.0);
        assert_eq!(c.min_visible_pixels, 150);
        assert_eq!(c.phrasing, Phrasing::Default);
        let t: OracleConfig = serde_json::from_str(r#"{"phrasing": "test-alternate"}"#).unwrap();
        assert_eq!(t.phrasing, Phrasing::TestAlternate);
        assert!(serde_json::from_str::<OracleConfig>(r#"{"phrasing": "pirate"}"#).is_err());
        assert!(serde_json::from_str::<OracleConfig>(r#"{"horizon": 6.0}"#).is_err());
    }
}
