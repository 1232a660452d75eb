//! The `[models]` section of the configuration: which backend serves each trait, every
//! backend's settings and the failure policy. The types and the one builder of model sets
//! live in the library ([`sain_eval::model_set`]); see `docs/models.example.toml` for every key.

pub use sain_eval::model_set::ModelsConfig;

#[cfg(test)]
mod tests {
    use super::*;
    use sain_eval::model_set::BackendKind;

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
