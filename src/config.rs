//! The one typed configuration of the tool ([`SainConfig`], in the library), read from
//! TOML and printed.

use std::path::Path;

use anyhow::{Context, Result};
use sain_robot::RobotConfig;
use serde::Deserialize;

pub use sain_eval::config::sain_config::{validate, SainConfig};
pub use sain_eval::store::bounded_file::read_bounded_text;

/// Reads the configuration (defaults when `path` is `None`) and validates it. The
/// `[robot]` table is read by [`load_robot`].
pub fn load(path: Option<&Path>) -> Result<SainConfig> {
    let config = match path {
        None => SainConfig::default(),
        Some(path) => {
            let text = read_bounded_text(path, MAX_CONFIG_BYTES, "MAX_CONFIG_BYTES")
                .context("cannot read the config file")?;
            let invalid = || format!("config file {} is not valid", path.display());
            let mut table: toml::Table = toml::from_str(&text).with_context(invalid)?;
            if table.remove("robot").is_some() {
                // Without the robot's table; errors then name the key but not the line.
                SainConfig::deserialize(table).with_context(invalid)?
            } else {
                toml::from_str(&text).with_context(invalid)?
            }
        }
    };
    let origin = path
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| "defaults".into());
    Ok(validate(config, &origin)?)
}

/// Reads the `[robot]` table of the configuration (defaults when `path` is `None` or the
/// file has none) and validates it.
pub fn load_robot(path: Option<&Path>) -> Result<RobotConfig> {
    let Some(path) = path else {
        return Ok(RobotConfig::default());
    };
    let text = read_bounded_text(path, MAX_CONFIG_BYTES, "MAX_CONFIG_BYTES")
        .context("cannot read the config file")?;
    let invalid = || format!("config file {} is not valid", path.display());
    let mut table: toml::Table = toml::from_str(&text).with_context(invalid)?;
    let robot = match table.remove("robot") {
        Some(value) => RobotConfig::deserialize(value)
            .with_context(|| format!("[robot] in {} is not valid", path.display()))?,
        None => RobotConfig::default(),
    };
    robot
        .validate()
        .with_context(|| format!("invalid [robot] settings ({})", path.display()))?;
    Ok(robot)
}

/// Prints the effective configuration, the `[robot]` table last.
pub fn print(config: &SainConfig, robot: &RobotConfig) -> Result<()> {
    let mut table = toml::Table::try_from(config).context("cannot serialise the configuration")?;
    table.insert(
        "robot".into(),
        toml::Value::try_from(robot).context("cannot serialise the configuration")?,
    );
    out!(
        "{}",
        toml::to_string_pretty(&table).context("cannot serialise the configuration")?
    );
    Ok(())
}

/// The largest config file read, bytes (MAX_CONFIG_BYTES).
pub const MAX_CONFIG_BYTES: u64 = 1 << 20;

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;
    use sain_eval::run::model_set::{BackendKind, ModelsConfig};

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

    #[test]
    fn default_is_builtin_and_round_trips_through_toml() {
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
        assert!(toml::from_str::<ModelsConfig>("vlm = \"gpt\"\n").is_err());
        // The gate and the thresholds are agent settings now ([agent.perception]).
        assert!(toml::from_str::<ModelsConfig>("[gate]\ntau_h_nats = 0.5\n").is_err());
    }
}
