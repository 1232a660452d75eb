//! The one typed configuration of the tool, read from TOML.

use std::path::Path;

use anyhow::{bail, Context, Result};
use sain_core::agent::AgentConfig;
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
    /// The model backends (`[models]`): built-in or HTTP per trait, their settings and the
    /// failure policy.
    pub models: crate::models_config::ModelsConfig,
    /// The agent (`[agent]`): every parameter of the method, the paper's values by default.
    /// A variant (`--variant`, `--variants`) is applied as overrides on top of it.
    pub agent: AgentConfig,
    /// Who answers the questions (`[oracle]`): the world's rules, an LLM or a person.
    pub oracle: sain_eval::oracle::OracleSettings,
}

/// Reads the configuration (defaults when `path` is `None`) and validates it.
pub fn load(path: Option<&Path>) -> Result<SainConfig> {
    let config = match path {
        None => SainConfig::default(),
        Some(path) => {
            let text = read_bounded_text(path, MAX_CONFIG_BYTES, "MAX_CONFIG_BYTES")
                .context("cannot read the config file")?;
            toml::from_str(&text)
                .with_context(|| format!("config file {} is not valid", path.display()))?
        }
    };
    let origin = path
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| "defaults".into());
    validate(config, &origin)
}

/// Checks every section of a parsed configuration; `origin` names where it came from.
pub fn validate(config: SainConfig, origin: &str) -> Result<SainConfig> {
    config
        .world
        .validate()
        .with_context(|| format!("invalid [world] settings ({origin})"))?;
    check_camera_memory(&config, available_memory_bytes())
        .with_context(|| format!("invalid [world] settings ({origin})"))?;
    config
        .episodes
        .validate()
        .with_context(|| format!("invalid [episodes] settings ({origin})"))?;
    config
        .models
        .validate()
        .with_context(|| format!("invalid [models] settings ({origin})"))?;
    config
        .agent
        .validate()
        .with_context(|| format!("invalid [agent] settings ({origin})"))?;
    config
        .oracle
        .validate()
        .with_context(|| format!("invalid [oracle] settings ({origin})"))?;
    Ok(config)
}

/// Prints the effective configuration.
pub fn print(config: &SainConfig) -> Result<()> {
    out!(
        "{}",
        toml::to_string_pretty(config).context("cannot serialise the configuration")?
    );
    Ok(())
}

/// Bytes one camera pixel takes across the frames an episode holds at once (RGB 3, depth 4,
/// instance ids 4, in the world's frame, the observation and the agent's copy): 3 x 11.
pub const CAMERA_BYTES_PER_PIXEL: u64 = 33;

/// Refuses a camera whose frames would not fit in `available_bytes` of memory (when known).
pub fn check_camera_memory(config: &SainConfig, available_bytes: Option<u64>) -> Result<()> {
    let camera = &config.world.camera;
    let needed = u64::from(camera.width_px) * u64::from(camera.height_px) * CAMERA_BYTES_PER_PIXEL;
    if let Some(available) = available_bytes {
        if needed > available {
            bail!(
                "camera {}x{} px needs about {} MB for one episode's frames (CAMERA_BYTES_PER_PIXEL = {CAMERA_BYTES_PER_PIXEL}), more than the {} MB of memory available; lower camera.width_px/height_px",
                camera.width_px,
                camera.height_px,
                needed >> 20,
                available >> 20
            );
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

/// The largest config file read, bytes (MAX_CONFIG_BYTES).
pub const MAX_CONFIG_BYTES: u64 = 1 << 20;

pub use sain_eval::bounded_file::read_bounded_text;

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    #[test]
    fn a_bom_and_bounds_are_handled() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.toml");
        std::fs::write(&path, b"\xEF\xBB\xBF[world]\nmax_steps = 10\n").unwrap();
        assert_eq!(load(Some(&path)).unwrap().world.max_steps, 10);
        std::fs::write(&path, b"[world]\n\xE9 = 1\n").unwrap();
        let msg = format!("{:#}", load(Some(&path)).unwrap_err());
        assert!(
            msg.contains("c.toml:2") && msg.contains("not UTF-8"),
            "{msg}"
        );
        #[cfg(unix)]
        {
            let link = dir.path().join("zero.toml");
            std::os::unix::fs::symlink("/dev/zero", &link).unwrap();
            let msg = format!("{:#}", load(Some(&link)).unwrap_err());
            assert!(msg.contains("MAX_CONFIG_BYTES"), "{msg}");
        }
    }

    #[test]
    fn the_gate_can_be_switched_off_in_toml() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.toml");
        std::fs::write(&path, "[agent.perception]\ngate = \"off\"\n").unwrap();
        let config = load(Some(&path)).unwrap();
        assert_eq!(config.agent.perception.gate, None);
        let text = toml::to_string_pretty(&config).unwrap();
        assert!(text.contains("gate = \"off\""), "{text}");
        let back: SainConfig = toml::from_str(&text).unwrap();
        assert_eq!(back, config);
        let json = serde_json::to_string(&config).unwrap();
        let back: SainConfig = serde_json::from_str(&json).unwrap();
        assert_eq!(back, config);
        std::fs::write(&path, "[agent.perception]\ngate = \"none\"\n").unwrap();
        let msg = format!("{:#}", load(Some(&path)).unwrap_err());
        assert!(msg.contains("\"off\""), "{msg}");
        std::fs::write(&path, "[agent.perception.gate]\ntau_h = 0.4\n").unwrap();
        let msg = format!("{:#}", load(Some(&path)).unwrap_err());
        assert!(msg.contains("tau_h"), "{msg}");
        let default = SainConfig::default();
        let text = toml::to_string_pretty(&default).unwrap();
        let back: SainConfig = toml::from_str(&text).unwrap();
        assert_eq!(back.agent.perception.gate, default.agent.perception.gate);
    }

    #[test]
    fn the_agent_section_is_read_checked_and_printed() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.toml");
        std::fs::write(
            &path,
            "[agent.perception.gate]\ntau_h_nats = 0.4\n[agent.dialogue]\nbranch_radius_m = 1.5\n",
        )
        .unwrap();
        let config = load(Some(&path)).unwrap();
        assert_eq!(config.agent.dialogue.branch_radius_m, 1.5);
        let text = toml::to_string_pretty(&config).unwrap();
        for key in [
            "[agent.dialogue]",
            "[agent.perception.verification]",
            "[models.failure]",
            "tau_h_nats",
        ] {
            assert!(text.contains(key), "{key} missing from sain config");
        }
        let back: SainConfig = toml::from_str(&text).unwrap();
        assert_eq!(back, config);
        std::fs::write(&path, "[agent.dialogue]\nbranch_radius_m = -1.0\n").unwrap();
        let msg = format!("{:#}", load(Some(&path)).unwrap_err());
        assert!(
            msg.contains("[agent]") && msg.contains("dialogue.branch_radius_m"),
            "{msg}"
        );
        std::fs::write(&path, "[agent.dialogue]\nbranch_radius = 1.0\n").unwrap();
        let msg = format!("{:#}", load(Some(&path)).unwrap_err());
        assert!(msg.contains("branch_radius"), "{msg}");
    }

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

    proptest! {
        #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

        /// Whatever TOML arrives, reading and validating it gives a configuration or an
        /// error, never a panic.
        #[test]
        fn the_config_reader_never_panics(text in "(\\[(world|episodes|models|world\\.camera|world\\.navigation|world\\.oracle|world\\.generator|models\\.http|models\\.failure|agent|agent\\.dialogue|agent\\.perception)\\]\n|[a-z_]{1,24} = (-?[0-9.e]{1,12}|true|\"[a-z:/.]{0,12}\"|\\[[0-9., ]{0,20}\\])\n){0,60}") {
            if let Ok(config) = toml::from_str::<SainConfig>(&text) {
                let _ = validate(config, "fuzz");
            }
        }

        /// Real keys with arbitrary numbers (large, negative, NaN-like) are validated, not
        /// trusted.
        #[test]
        fn real_keys_with_wild_numbers_are_checked(value in any::<f64>(), int in any::<i64>()) {
            for text in [
                format!("[world.camera]\nwidth_px = {int}\n"),
                format!("[world.navigation]\nagent_radius_m = {value:?}\n"),
                format!("[world]\nmax_steps = {int}\n"),
                format!("[episodes]\nmin_start_distance_m = {value:?}\n"),
            ] {
                if let Ok(config) = toml::from_str::<SainConfig>(&text) {
                    let _ = validate(config, "fuzz");
                }
            }
        }
    }
}
