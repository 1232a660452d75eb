//! The `[models]` section of the configuration: which backend serves each trait and how.
//!
//! ```toml
//! [models]
//! perception = "builtin"   # detection, segmentation, image-text score
//! vlm = "http"             # room labels, region verification, descriptions
//! language = "http"        # facts, triples, refinement, similarity, routes, questions
//!
//! [models.http.openai]
//! base_url = "http://127.0.0.1:8000/v1"
//! model = "Qwen/Qwen2.5-VL-7B-Instruct"
//! ```
//!
//! See `docs/models.example.toml` for every key.

use serde::{Deserialize, Serialize};
use thiserror::Error;

use sain_models::http::HttpBackendsConfig;
use sain_models::{GateConfig, VerificationConfig};
use sain_perception_sim::SimPerceptionConfig;

/// Which implementation serves one trait.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BackendKind {
    /// The built-in backend: `sain-perception-sim` for perception and the VLM (it reads the
    /// built-in world), the rule-based language backend for text.
    #[default]
    Builtin,
    /// The HTTP backends of `[models.http]`: the served detectors for perception, the
    /// OpenAI-compatible server for the VLM and language operations.
    Http,
}

impl BackendKind {
    /// Lower-case name, as written in the config.
    pub fn name(self) -> &'static str {
        match self {
            BackendKind::Builtin => "builtin",
            BackendKind::Http => "http",
        }
    }
}

/// Errors of [`ModelsConfig::validate`]; each names the offending field.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelsConfigError {
    /// A trait is served over HTTP but the matching HTTP section is missing.
    #[error("models.{field} = \"http\" needs a [models.http.{section}] section")]
    MissingHttpSection {
        /// `perception`, `vlm` or `language`.
        field: &'static str,
        /// `detectors` or `openai`.
        section: &'static str,
    },
    /// An HTTP backend's settings are invalid.
    #[error("models.http: {0}")]
    Http(#[from] sain_models::http::HttpError),
    /// The built-in perception's settings are invalid.
    #[error("models.builtin_perception: {0}")]
    BuiltinPerception(#[from] sain_perception_sim::config::ConfigError),
    /// The entropy gate's settings are invalid.
    #[error("models.gate: {0}")]
    Gate(#[from] sain_models::gate::GateConfigError),
    /// The verification thresholds are invalid.
    #[error("models.verification: {0}")]
    Verification(#[from] sain_models::verification::VerificationConfigError),
}

/// Which backend serves each model trait, and every backend's settings.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModelsConfig {
    /// Backend of the perception operations (detect, segment, image-text score).
    pub perception: BackendKind,
    /// Backend of the VLM operations (room labels, region verification, descriptions,
    /// direct judgment).
    pub vlm: BackendKind,
    /// Backend of the text-only operations.
    pub language: BackendKind,
    /// The HTTP backends (`[models.http.openai]`, `[models.http.detectors]`); only the
    /// sections of traits set to `"http"` are used.
    pub http: HttpBackendsConfig,
    /// Noise and seed of the built-in perception.
    pub builtin_perception: SimPerceptionConfig,
    /// The entropy gate (`tau_h_nats`).
    pub gate: GateConfig,
    /// The verification thresholds (`tau_low`, `tau_high`).
    pub verification: VerificationConfig,
}

impl ModelsConfig {
    /// Checks that every trait set to `"http"` has its section, and every setting's range.
    pub fn validate(&self) -> Result<(), ModelsConfigError> {
        if self.perception == BackendKind::Http && self.http.detectors.is_none() {
            return Err(ModelsConfigError::MissingHttpSection {
                field: "perception",
                section: "detectors",
            });
        }
        for (field, kind) in [("vlm", self.vlm), ("language", self.language)] {
            if kind == BackendKind::Http && self.http.openai.is_none() {
                return Err(ModelsConfigError::MissingHttpSection {
                    field,
                    section: "openai",
                });
            }
        }
        self.http.validate()?;
        self.builtin_perception.validate()?;
        self.gate.validate()?;
        self.verification.validate()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_builtin_and_valid() {
        let c = ModelsConfig::default();
        assert_eq!(c.perception, BackendKind::Builtin);
        c.validate().unwrap();
        let back: ModelsConfig = toml::from_str(&toml::to_string(&c).unwrap()).unwrap();
        assert_eq!(back, c);
    }

    #[test]
    fn http_without_its_section_names_the_field() {
        let c: ModelsConfig = toml::from_str("language = \"http\"\n").unwrap();
        let e = c.validate().unwrap_err().to_string();
        assert!(
            e.contains("models.language") && e.contains("models.http.openai"),
            "{e}"
        );
        let c: ModelsConfig = toml::from_str("perception = \"http\"\n").unwrap();
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("models.perception"), "{e}");
        let c: ModelsConfig =
            toml::from_str("[verification]\ntau_low = 0.9\ntau_high = 0.5\n").unwrap();
        assert!(c
            .validate()
            .unwrap_err()
            .to_string()
            .starts_with("models.verification"));
        assert!(toml::from_str::<ModelsConfig>("vlm = \"gpt\"\n").is_err());
    }
}
