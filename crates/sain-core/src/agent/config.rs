//! Every setting of the agent, with the paper's values as defaults.

use sain_models::{GateConfig, VerificationConfig};
use serde::{Deserialize, Serialize};

use super::budget::QuestionBudget;
use crate::control::ControlConfig;
use crate::maps::{GraphConfig, ObjectMapConfig, ObstacleMapConfig, RoomMapConfig};
use crate::route::RouteConfig;
use crate::scoring::ScoringConfig;

/// How the agent picks its exploration goal and when it stops.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Policy {
    /// Frontier-based exploration: the nearest frontier; stop at the first detection of the
    /// category (no dialogue, no verification).
    Fbe,
    /// VLFM-style: the frontier with the highest value-map score; stop at the first detection.
    Vlfm,
    /// SAIN: scored frontiers with route, history and room priors, verification, dialogue.
    Sain,
}

/// How an accepted candidate is verified (SAIN only).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VerifierKind {
    /// Describe, verification triples, refined evidence, similarity with two thresholds.
    Similarity,
    /// The ablation: one direct VLM prompt answering yes / uncertain / no.
    Direct,
}

/// Settings of the dialogue policy (when each question kind is asked).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DialogueConfig {
    /// Question budgets.
    pub budget: QuestionBudget,
    /// Fewer known target attributes than this make the facts "insufficient": another
    /// information question is asked while the budget allows.
    pub min_known_attributes: usize,
    /// A disambiguation question needs the pending candidate within this straight-line
    /// distance, metres (the oracle answers "yes" only within 3 m of walking, so a margin).
    pub disambiguation_range_m: f64,
    /// ... and seen in at least this many frames ("stable across frames").
    pub disambiguation_min_frames: usize,
    /// A route question is asked within this distance of a branch node, metres.
    pub branch_radius_m: f64,
    /// Branch nodes closer than this to an already queried one count as queried, metres.
    pub queried_node_radius_m: f64,
    /// At least this many counted steps between two route questions.
    pub route_min_gap_steps: u32,
    /// No route question while a route session is active.
    pub route_waits_for_session_end: bool,
    /// A route session not completed within `2 x corridor length / step + this` counted
    /// steps expires (its end may be unreachable).
    pub route_session_slack_steps: u32,
}

impl Default for DialogueConfig {
    fn default() -> Self {
        Self {
            budget: QuestionBudget::default(),
            min_known_attributes: 2,
            disambiguation_range_m: 2.5,
            disambiguation_min_frames: 2,
            branch_radius_m: 1.0,
            queried_node_radius_m: 2.5,
            route_min_gap_steps: 15,
            route_waits_for_session_end: true,
            route_session_slack_steps: 20,
        }
    }
}

/// Settings of candidate perception.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PerceptionConfig {
    /// Entropy gate on the VLM's yes/no/I-don't-know answer (`None` disables the VQA filter;
    /// written `gate = "off"` in TOML, a table with `tau_h_nats` otherwise).
    #[serde(with = "gate_setting")]
    pub gate: Option<GateConfig>,
    /// Similarity thresholds.
    pub verification: VerificationConfig,
    /// Verifier used for accepted candidates.
    pub verifier: VerifierKind,
    /// Detector score below which proposals are dropped.
    pub min_detection_score: f32,
    /// Masks smaller than this are ignored, pixels.
    pub min_mask_area_px: usize,
    /// A pending candidate is verified again when seen this much closer than at its last
    /// verification, metres.
    pub reverify_closer_m: f64,
    /// At most this many verifications per candidate.
    pub max_verifications: u32,
    /// Text scored against each frame for the value map; `{c}` is the category.
    pub value_prompt: String,
    /// Room names the VLM chooses among.
    pub room_names: Vec<String>,
}

/// `gate` as TOML and JSON can hold it: a table for a gate, the string `"off"` for none
/// (JSON `null` is read as none too).
mod gate_setting {
    use std::fmt;

    use serde::de::{self, MapAccess, Visitor};
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    use sain_models::GateConfig;

    /// The word that switches the gate off.
    const OFF: &str = "off";

    pub fn serialize<S: Serializer>(gate: &Option<GateConfig>, s: S) -> Result<S::Ok, S::Error> {
        match gate {
            Some(g) => g.serialize(s),
            None => s.serialize_str(OFF),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<GateConfig>, D::Error> {
        d.deserialize_any(GateVisitor)
    }

    struct GateVisitor;

    impl<'de> Visitor<'de> for GateVisitor {
        type Value = Option<GateConfig>;

        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("a table with tau_h_nats, or \"off\"")
        }

        fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
            if v == OFF {
                Ok(None)
            } else {
                Err(E::invalid_value(de::Unexpected::Str(v), &self))
            }
        }

        fn visit_unit<E: de::Error>(self) -> Result<Self::Value, E> {
            Ok(None)
        }

        fn visit_none<E: de::Error>(self) -> Result<Self::Value, E> {
            Ok(None)
        }

        fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
            d.deserialize_any(GateVisitor)
        }

        fn visit_map<M: MapAccess<'de>>(self, map: M) -> Result<Self::Value, M::Error> {
            GateConfig::deserialize(de::value::MapAccessDeserializer::new(map)).map(Some)
        }
    }
}

impl Default for PerceptionConfig {
    fn default() -> Self {
        Self {
            gate: Some(GateConfig::default()),
            verification: VerificationConfig::default(),
            verifier: VerifierKind::Similarity,
            min_detection_score: 0.35,
            min_mask_area_px: 40,
            reverify_closer_m: 1.0,
            max_verifications: 3,
            value_prompt: "Seems like there is a {c} ahead.".to_string(),
            room_names: [
                "living room",
                "kitchen",
                "bedroom",
                "bathroom",
                "dining room",
                "office",
                "hallway",
                "laundry room",
                "storage room",
            ]
            .iter()
            .map(|s| s.to_string())
            .collect(),
        }
    }
}

/// Settings of the maps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MapsConfig {
    /// Obstacle and explored map.
    pub obstacle: ObstacleMapConfig,
    /// Object map.
    pub object: ObjectMapConfig,
    /// Graph map.
    pub graph: GraphConfig,
    /// Room map.
    pub room: RoomMapConfig,
    /// The graph and room maps are rebuilt every this many counted steps (and the graph again
    /// when a route answer is grounded).
    pub refresh_every_steps: u32,
    /// Radius of the neighbourhood of a frontier read for `s_val`, metres.
    pub frontier_radius_m: f64,
}

impl Default for MapsConfig {
    fn default() -> Self {
        Self {
            obstacle: ObstacleMapConfig::default(),
            object: ObjectMapConfig::default(),
            graph: GraphConfig::default(),
            room: RoomMapConfig::default(),
            refresh_every_steps: 10,
            frontier_radius_m: 0.5,
        }
    }
}

impl MapsConfig {
    /// Checks every map setting; the error names the field (`maps.obstacle.pixel_stride`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let named = |section: &str, e: crate::maps::MapError| match e {
            crate::maps::MapError::InvalidConfig { field, reason } => ConfigError {
                field: format!("maps.{section}.{field}"),
                problem: reason,
            },
            other => wrap(&format!("maps.{section}"), other),
        };
        self.obstacle.validate().map_err(|e| named("obstacle", e))?;
        self.object.validate().map_err(|e| named("object", e))?;
        self.graph.validate().map_err(|e| named("graph", e))?;
        self.room.validate().map_err(|e| named("room", e))?;
        if self.refresh_every_steps == 0 {
            return Err(ConfigError {
                field: "maps.refresh_every_steps".to_string(),
                problem: "must be positive".to_string(),
            });
        }
        positive("maps.frontier_radius_m", self.frontier_radius_m)
    }
}

/// Settings of exploration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExplorationConfig {
    /// Counted turns of the initial 360 deg spin (12 turns of 30 deg).
    pub spin_turns: u32,
    /// A frontier goal is reached within this distance, metres.
    pub frontier_reached_m: f64,
    /// A frontier goal that could not be reached is ignored within this radius, metres.
    pub blacklist_radius_m: f64,
    /// A new frontier replaces the current goal only when it scores this many times higher.
    pub switch_ratio: f64,
    /// A frontier goal is blacklisted after this many counted steps without getting 0.25 m
    /// closer to it.
    pub no_progress_steps: u32,
    /// Counted steps allowed for one visit to a pending candidate's waypoint.
    pub max_steps_per_visit: u32,
}

impl Default for ExplorationConfig {
    fn default() -> Self {
        Self {
            spin_turns: 12,
            frontier_reached_m: 0.5,
            blacklist_radius_m: 0.75,
            switch_ratio: 1.15,
            no_progress_steps: 40,
            max_steps_per_visit: 60,
        }
    }
}

/// All settings of one agent variant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AgentConfig {
    /// Goal selection and stopping.
    pub policy: Policy,
    /// Dialogue.
    pub dialogue: DialogueConfig,
    /// Candidate perception.
    pub perception: PerceptionConfig,
    /// Maps.
    pub maps: MapsConfig,
    /// Route grounding.
    pub route: RouteConfig,
    /// Frontier scoring (route, history and room bonuses).
    pub scoring: ScoringConfig,
    /// Planner, controller, stuck recovery and approach.
    pub control: ControlConfig,
    /// Exploration.
    pub exploration: ExplorationConfig,
}

impl Default for AgentConfig {
    /// SAIN-D with the paper's parameters.
    fn default() -> Self {
        Self {
            policy: Policy::Sain,
            dialogue: DialogueConfig::default(),
            perception: PerceptionConfig::default(),
            maps: MapsConfig::default(),
            route: RouteConfig::default(),
            scoring: ScoringConfig::default(),
            control: ControlConfig::default(),
            exploration: ExplorationConfig::default(),
        }
    }
}

/// A setting out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("agent setting {field}: {problem}")]
pub struct ConfigError {
    /// The setting, e.g. `dialogue.disambiguation_range_m`.
    pub field: String,
    /// What is wrong.
    pub problem: String,
}

fn positive(field: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ConfigError {
            field: field.to_string(),
            problem: format!("must be a positive number, got {v}"),
        })
    }
}

fn wrap(field: &str, e: impl std::fmt::Display) -> ConfigError {
    ConfigError {
        field: field.to_string(),
        problem: e.to_string(),
    }
}

impl AgentConfig {
    /// Checks every setting.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.maps.validate()?;
        self.route.validate().map_err(|e| wrap("route", e))?;
        self.scoring.validate().map_err(|e| wrap("scoring", e))?;
        self.control.validate().map_err(|e| wrap("control", e))?;
        self.perception
            .verification
            .validate()
            .map_err(|e| wrap("perception.verification", e))?;
        if let Some(g) = &self.perception.gate {
            g.validate().map_err(|e| wrap("perception.gate", e))?;
        }
        positive(
            "dialogue.disambiguation_range_m",
            self.dialogue.disambiguation_range_m,
        )?;
        positive("dialogue.branch_radius_m", self.dialogue.branch_radius_m)?;
        positive(
            "dialogue.queried_node_radius_m",
            self.dialogue.queried_node_radius_m,
        )?;
        positive("maps.frontier_radius_m", self.maps.frontier_radius_m)?;
        positive(
            "exploration.frontier_reached_m",
            self.exploration.frontier_reached_m,
        )?;
        positive(
            "exploration.blacklist_radius_m",
            self.exploration.blacklist_radius_m,
        )?;
        if !(self.exploration.switch_ratio.is_finite() && self.exploration.switch_ratio >= 1.0) {
            return Err(wrap("exploration.switch_ratio", "must be at least 1"));
        }
        if self.exploration.no_progress_steps == 0 {
            return Err(wrap("exploration.no_progress_steps", "must be at least 1"));
        }
        if !(self.perception.reverify_closer_m.is_finite()
            && self.perception.reverify_closer_m >= 0.0)
        {
            return Err(wrap("perception.reverify_closer_m", "must be 0 or more"));
        }
        let half_turn_deg = self.control.controller.turn_deg / 2.0;
        if self.control.approach.facing_tolerance_deg < half_turn_deg {
            return Err(wrap(
                "control.approach.facing_tolerance_deg",
                format!(
                    "must be at least half a turn ({half_turn_deg} deg), or facing a candidate never ends"
                ),
            ));
        }
        if self.maps.refresh_every_steps == 0 {
            return Err(wrap("maps.refresh_every_steps", "must be at least 1"));
        }
        if self.perception.room_names.is_empty() {
            return Err(wrap("perception.room_names", "must name at least one room"));
        }
        if !(self.perception.min_detection_score.is_finite()
            && (0.0..=1.0).contains(&self.perception.min_detection_score))
        {
            return Err(wrap("perception.min_detection_score", "must lie in [0, 1]"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_are_named() {
        assert!(AgentConfig::default().validate().is_ok());
        let mut c = AgentConfig::default();
        c.dialogue.disambiguation_range_m = -1.0;
        let e = c.validate().unwrap_err();
        assert_eq!(e.field, "dialogue.disambiguation_range_m");
        let mut c = AgentConfig::default();
        c.maps.refresh_every_steps = 0;
        assert_eq!(c.validate().unwrap_err().field, "maps.refresh_every_steps");
    }
}
