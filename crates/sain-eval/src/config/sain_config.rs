//! The one typed configuration of the tool ([`SainConfig`]: world, episodes, models, agent,
//! oracle), and its checks. Reading it from TOML is the command line's.

use sain_core::agent::AgentConfig;
use sain_sim::episode::EpisodeGeneratorConfig;
use sain_sim::world::WorldConfig;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::run::model_set::ModelsConfig;
use crate::run::oracle::OracleSettings;

/// Everything configurable. Every key is optional.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SainConfig {
    /// The built-in world: camera, navigation, oracle, limits.
    pub world: WorldConfig,
    /// The episode generator.
    pub episodes: EpisodeGeneratorConfig,
    /// The model backends (`[models]`): built-in or HTTP per trait, their settings and the
    /// failure policy.
    pub models: ModelsConfig,
    /// The agent (`[agent]`): every parameter of the method, the paper's values by default.
    /// A variant (`--variant`, `--variants`) is applied as overrides on top of it.
    pub agent: AgentConfig,
    /// Who answers the questions (`[oracle]`): the world's rules, an LLM or a person.
    pub oracle: OracleSettings,
}

/// A section of the configuration that does not validate.
#[derive(Debug, Error)]
#[error("invalid [{section}] settings ({origin}): {source}")]
pub struct InvalidSettings {
    /// The section, e.g. `world`.
    pub section: &'static str,
    /// Where the configuration came from (a file, or `defaults`).
    pub origin: String,
    /// What is wrong.
    pub source: Box<dyn std::error::Error + Send + Sync>,
}

/// A camera whose frames would not fit in memory.
#[derive(Debug, Error)]
#[error("camera {width_px}x{height_px} px needs about {} MB for one episode's frames (CAMERA_BYTES_PER_PIXEL = {CAMERA_BYTES_PER_PIXEL}), more than the {} MB of memory available; lower camera.width_px/height_px", needed_bytes >> 20, available_bytes >> 20)]
pub struct CameraMemoryError {
    /// Camera width, pixels.
    pub width_px: u32,
    /// Camera height, pixels.
    pub height_px: u32,
    /// Memory the frames need, bytes.
    pub needed_bytes: u64,
    /// Memory available, bytes.
    pub available_bytes: u64,
}

/// Checks every section of a parsed configuration; `origin` names where it came from.
pub fn validate(config: SainConfig, origin: &str) -> Result<SainConfig, InvalidSettings> {
    let invalid = |section: &'static str| {
        move |source: Box<dyn std::error::Error + Send + Sync>| InvalidSettings {
            section,
            origin: origin.to_string(),
            source,
        }
    };
    config
        .world
        .validate()
        .map_err(|e| invalid("world")(e.into()))?;
    check_camera_memory(&config, available_memory_bytes())
        .map_err(|e| invalid("world")(e.into()))?;
    config
        .episodes
        .validate()
        .map_err(|e| invalid("episodes")(e.into()))?;
    config
        .models
        .validate()
        .map_err(|e| invalid("models")(e.into()))?;
    config
        .agent
        .validate()
        .map_err(|e| invalid("agent")(e.into()))?;
    config
        .oracle
        .validate()
        .map_err(|e| invalid("oracle")(e.into()))?;
    Ok(config)
}

/// Bytes one camera pixel takes across the frames an episode holds at once (RGB 3, depth 4,
/// instance ids 4, in the world's frame, the observation and the agent's copy): 3 x 11.
pub const CAMERA_BYTES_PER_PIXEL: u64 = 33;

/// Refuses a camera whose frames would not fit in `available_bytes` of memory (when known).
pub fn check_camera_memory(
    config: &SainConfig,
    available_bytes: Option<u64>,
) -> Result<(), CameraMemoryError> {
    let camera = &config.world.camera;
    let needed = u64::from(camera.width_px) * u64::from(camera.height_px) * CAMERA_BYTES_PER_PIXEL;
    if let Some(available) = available_bytes {
        if needed > available {
            return Err(CameraMemoryError {
                width_px: camera.width_px,
                height_px: camera.height_px,
                needed_bytes: needed,
                available_bytes: available,
            });
        }
    }
    Ok(())
}

/// Memory available to new allocations (`MemAvailable` of `/proc/meminfo`), when known.
pub fn available_memory_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_camera_too_large_for_memory_is_refused() {
        let mut config = SainConfig::default();
        config.world.camera.width_px = 8192;
        config.world.camera.height_px = 8192;
        let msg = check_camera_memory(&config, Some(1 << 30))
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("8192x8192") && msg.contains("width_px"),
            "{msg}"
        );
        check_camera_memory(&SainConfig::default(), Some(1 << 30)).unwrap();
        check_camera_memory(&config, None).unwrap();
    }
}
