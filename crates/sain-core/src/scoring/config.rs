//! Settings of the route, history and room masks and of the frontier score.
//!
//! The paper sets `beta_r = 3.0`, `beta_h = 0.5`, `gamma = 0.8` and `beta_room = 0.25` and
//! asks for `sigma_h > sigma_r` without giving values; this implementation chooses
//! `sigma_r = 0.75 m` (about a corridor's half-width: the bonus stays above half its peak
//! within 0.9 m of the centreline) and `sigma_h = 1.5 m` (a broader, longer-lived direction
//! prior).

use serde::{Deserialize, Serialize};

use super::ScoringError;

/// How `m_room(xi)` is read from `M_room`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RoomFactor {
    /// `M_room` at the frontier's waypoint.
    AtWaypoint,
    /// The mean of `M_room` over the frontier's neighbourhood `N(xi)` (the same disc as
    /// `s_val`, `m_route` and `m_hist`): `1 + beta_room * fraction of N(xi) in R*`. The
    /// default, because frontier waypoints lie on the edge of explored space, where the
    /// (coarsened) room segmentation often stops a cell short of them.
    NeighbourhoodMean,
}

/// Parameters of the masks and the frontier score, with the paper's values as defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScoringConfig {
    /// Peak bonus of the route mask on the short-term corridor (dimensionless, paper: 3.0).
    pub beta_r: f64,
    /// Spread of the route mask around the corridor centreline, metres (the paper gives no
    /// value; 0.75 m chosen here).
    pub sigma_r_m: f64,
    /// Bonus the history field gains on each new history corridor (paper: 0.5).
    pub beta_h: f64,
    /// Spread of the history field, metres; must exceed `sigma_r_m` (the paper gives no
    /// value; 1.5 m chosen here).
    pub sigma_h_m: f64,
    /// Factor by which the history field decays each time a history corridor is added, in
    /// `[0, 1]` (paper: 0.8).
    pub gamma: f64,
    /// Bonus of the target-relevant room R* (paper: 0.25).
    pub beta_room: f64,
    /// Radius of the frontier neighbourhood `N(xi)` over which `s_val`, `m_route` and
    /// `m_hist` are averaged, metres.
    pub neighbourhood_radius_m: f64,
    /// The Gaussian bumps are computed only within this many spreads of a corridor and are
    /// exactly 0 beyond (at 3 the dropped tail is `exp(-4.5)` = 1.1 % of the peak).
    pub cutoff_sigmas: f64,
    /// How `m_room` is read from the room mask.
    pub room_factor: RoomFactor,
    /// Use the route bonus `m_route` (false: the "w/o route bonus" ablation, `m_route = 1`).
    pub route_bonus: bool,
    /// Use the history bonus `m_hist` (false: the "w/o history bonus" ablation).
    pub history_bonus: bool,
    /// Use the room bonus `m_room` (false: the "w/o room bonus" ablation).
    pub room_bonus: bool,
}

impl Default for ScoringConfig {
    fn default() -> Self {
        Self {
            beta_r: 3.0,
            sigma_r_m: 0.75,
            beta_h: 0.5,
            sigma_h_m: 1.5,
            gamma: 0.8,
            beta_room: 0.25,
            neighbourhood_radius_m: 0.5,
            cutoff_sigmas: 3.0,
            room_factor: RoomFactor::NeighbourhoodMean,
            route_bonus: true,
            history_bonus: true,
            room_bonus: true,
        }
    }
}

fn invalid(field: &'static str, reason: String) -> ScoringError {
    ScoringError::InvalidConfig { field, reason }
}

fn non_negative(field: &'static str, v: f64) -> Result<(), ScoringError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(invalid(
            field,
            format!("must be a finite number >= 0, got {v}"),
        ))
    }
}

fn positive(field: &'static str, v: f64) -> Result<(), ScoringError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(invalid(
            field,
            format!("must be a finite number > 0, got {v}"),
        ))
    }
}

impl ScoringConfig {
    /// Checks every value; the error names the first bad field.
    ///
    /// ```
    /// use sain_core::scoring::{ScoringConfig, ScoringError};
    /// assert!(ScoringConfig::default().validate().is_ok());
    /// let bad = ScoringConfig { sigma_h_m: 0.5, ..Default::default() };
    /// assert!(matches!(bad.validate(), Err(ScoringError::InvalidConfig { field: "sigma_h_m", .. })));
    /// ```
    pub fn validate(&self) -> Result<(), ScoringError> {
        non_negative("beta_r", self.beta_r)?;
        positive("sigma_r_m", self.sigma_r_m)?;
        non_negative("beta_h", self.beta_h)?;
        positive("sigma_h_m", self.sigma_h_m)?;
        if self.sigma_h_m <= self.sigma_r_m {
            return Err(invalid(
                "sigma_h_m",
                format!(
                    "must exceed sigma_r_m ({} m), got {} m",
                    self.sigma_r_m, self.sigma_h_m
                ),
            ));
        }
        if !(self.gamma.is_finite() && (0.0..=1.0).contains(&self.gamma)) {
            return Err(invalid(
                "gamma",
                format!("must lie in [0, 1], got {}", self.gamma),
            ));
        }
        non_negative("beta_room", self.beta_room)?;
        non_negative("neighbourhood_radius_m", self.neighbourhood_radius_m)?;
        if !(self.cutoff_sigmas.is_finite() && (1.0..=10.0).contains(&self.cutoff_sigmas)) {
            return Err(invalid(
                "cutoff_sigmas",
                format!("must lie in [1, 10], got {}", self.cutoff_sigmas),
            ));
        }
        Ok(())
    }

    /// Radius within which the route mask differs from 1, metres.
    pub fn route_cutoff_m(&self) -> f64 {
        self.cutoff_sigmas * self.sigma_r_m
    }

    /// Radius within which one history corridor adds to the history field, metres.
    pub fn history_cutoff_m(&self) -> f64 {
        self.cutoff_sigmas * self.sigma_h_m
    }

    /// The same settings with the route, history and room bonuses switched as given
    /// (`true` = used). The paper's ablations switch one off.
    pub fn with_bonuses(mut self, route: bool, history: bool, room: bool) -> Self {
        self.route_bonus = route;
        self.history_bonus = history;
        self.room_bonus = room;
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::de::value::{Error as DeError, MapDeserializer};
    use serde::de::IntoDeserializer;

    #[test]
    fn defaults_are_the_papers_values_and_valid() {
        let c = ScoringConfig::default();
        assert_eq!(
            (c.beta_r, c.beta_h, c.gamma, c.beta_room),
            (3.0, 0.5, 0.8, 0.25)
        );
        assert!(c.sigma_h_m > c.sigma_r_m);
        assert!(c.validate().is_ok());
    }

    #[test]
    fn each_bad_field_is_named() {
        let d = ScoringConfig::default();
        let cases: [(ScoringConfig, &str); 8] = [
            (ScoringConfig { beta_r: -1.0, ..d }, "beta_r"),
            (
                ScoringConfig {
                    sigma_r_m: 0.0,
                    ..d
                },
                "sigma_r_m",
            ),
            (
                ScoringConfig {
                    beta_h: f64::NAN,
                    ..d
                },
                "beta_h",
            ),
            (
                ScoringConfig {
                    sigma_h_m: 0.7,
                    ..d
                },
                "sigma_h_m",
            ),
            (ScoringConfig { gamma: 1.2, ..d }, "gamma"),
            (
                ScoringConfig {
                    beta_room: -0.1,
                    ..d
                },
                "beta_room",
            ),
            (
                ScoringConfig {
                    neighbourhood_radius_m: f64::INFINITY,
                    ..d
                },
                "neighbourhood_radius_m",
            ),
            (
                ScoringConfig {
                    cutoff_sigmas: 0.5,
                    ..d
                },
                "cutoff_sigmas",
            ),
        ];
        for (c, name) in cases {
            match c.validate() {
                Err(ScoringError::InvalidConfig { field, .. }) => assert_eq!(field, name),
                other => panic!("{name}: {other:?}"),
            }
        }
    }

    #[test]
    fn missing_fields_take_defaults() {
        let fields = vec![("beta_r", 2.0f64), ("sigma_h_m", 2.5)];
        let de: MapDeserializer<_, DeError> =
            MapDeserializer::new(fields.into_iter().map(|(k, v)| (k, v.into_deserializer())));
        let c = ScoringConfig::deserialize(de).unwrap();
        assert_eq!(c.beta_r, 2.0);
        assert_eq!(c.sigma_h_m, 2.5);
        assert_eq!(c.gamma, 0.8);
        assert!(c.room_bonus);
    }

    #[test]
    fn ablation_switches() {
        let c = ScoringConfig::default().with_bonuses(true, false, true);
        assert!(c.route_bonus && !c.history_bonus && c.room_bonus);
    }
}
