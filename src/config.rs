//! The one typed configuration of the tool, read from TOML.

use std::path::Path;

use anyhow::{Context, Result};
use sain_sim::episode::EpisodeGeneratorConfig;
use sain_sim::world::WorldConfig;
use serde::{Deserialize, Serialize};

/// Everything configurable. Every key is optional.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SainConfig {
    /// The built-in world: camera, navigation, oracle, limits.
    pub world: WorldConfig,
    /// The episode generator.
    pub episodes: EpisodeGeneratorConfig,
    /// The model backends (`[models]`): built-in or HTTP per trait, and their settings.
    pub models: crate::models_config::ModelsConfig,
}

/// Reads the configuration (defaults when `path` is `None`) and validates it.
pub fn load(path: Option<&Path>) -> Result<SainConfig> {
    let config = match path {
        None => SainConfig::default(),
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("cannot read config file {}", path.display()))?;
            toml::from_str(&text)
                .with_context(|| format!("config file {} is not valid", path.display()))?
        }
    };
    let origin = path
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| "defaults".into());
    config
        .world
        .validate()
        .with_context(|| format!("invalid [world] settings ({origin})"))?;
    config
        .episodes
        .validate()
        .with_context(|| format!("invalid [episodes] settings ({origin})"))?;
    config
        .models
        .validate()
        .with_context(|| format!("invalid [models] settings ({origin})"))?;
    Ok(config)
}

/// Prints the effective configuration.
pub fn print(config: &SainConfig) -> Result<()> {
    print!(
        "{}",
        toml::to_string_pretty(config).context("cannot serialise the configuration")?
    );
    Ok(())
}
