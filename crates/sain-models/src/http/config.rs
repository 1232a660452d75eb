//! One configuration for all HTTP backends, and building them.
//!
//! ```toml
//! [openai]
//! base_url = "http://127.0.0.1:8000/v1"
//! model = "Qwen/Qwen2.5-VL-7B-Instruct"
//! top_logprobs = 10
//! json_mode = "json_object"
//! image_encoding = { jpeg = { quality = 90 } }
//!
//! [openai.transport]
//! api_key_env = "SAIN_VLM_API_KEY"
//! total_timeout_ms = 60000
//! max_concurrent_requests = 4
//! cache_capacity = 512
//! backoff = { max_retries = 3, initial_delay_ms = 200, max_delay_ms = 5000, jitter = 0.25 }
//!
//! [detectors]
//! grounding_dino_url = "http://localhost:12181/gdino"
//! mobile_sam_url = "http://localhost:12183/mobile_sam"
//! blip2itm_url = "http://localhost:12182/blip2itm"
//! ```

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::cost::CostMeter;
use crate::error::ModelError;

use super::detectors::{DetectorServersConfig, ServedDetectors};
use super::error::HttpError;
use super::openai::OpenAiConfig;
use super::openai_backend::OpenAiBackend;

/// Which HTTP backends to use; an absent section means that backend is not used.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HttpBackendsConfig {
    /// The OpenAI-compatible VLM/LLM server (operations of [`crate::Vlm`] and [`crate::Language`]).
    pub openai: Option<OpenAiConfig>,
    /// The served detectors (operations of [`crate::Perception`]).
    pub detectors: Option<DetectorServersConfig>,
}

impl HttpBackendsConfig {
    /// Checks every present section.
    pub fn validate(&self) -> Result<(), HttpError> {
        if let Some(openai) = &self.openai {
            openai.validate()?;
        }
        if let Some(detectors) = &self.detectors {
            detectors.validate()?;
        }
        Ok(())
    }
}

/// The HTTP backends built from an [`HttpBackendsConfig`].
#[derive(Debug, Clone, Default)]
pub struct HttpBackends {
    /// The VLM/LLM backend, if configured.
    pub openai: Option<OpenAiBackend>,
    /// The served detectors, if configured.
    pub detectors: Option<ServedDetectors>,
}

impl HttpBackends {
    /// Builds the configured backends; the OpenAI backend reports tokens to `meter` when
    /// one is given (wrap the backends in [`crate::Counted`] with the same meter for
    /// calls and latency).
    pub fn build(
        config: &HttpBackendsConfig,
        meter: Option<Arc<CostMeter>>,
    ) -> Result<Self, ModelError> {
        config.validate()?;
        let openai = config
            .openai
            .clone()
            .map(|c| {
                OpenAiBackend::new(c).map(|backend| match &meter {
                    Some(meter) => backend.with_meter(Arc::clone(meter)),
                    None => backend,
                })
            })
            .transpose()?;
        let detectors = config
            .detectors
            .clone()
            .map(ServedDetectors::new)
            .transpose()?;
        Ok(Self { openai, detectors })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::http::image_encoding::ImageEncoding;
    use crate::http::openai::JsonMode;

    const EXAMPLE: &str = r#"
[openai]
base_url = "http://127.0.0.1:8000/v1"
model = "Qwen/Qwen2.5-VL-7B-Instruct"
top_logprobs = 10
json_mode = "json_object"
image_encoding = { jpeg = { quality = 90 } }

[openai.transport]
api_key_env = "SAIN_VLM_API_KEY"
total_timeout_ms = 60000
max_concurrent_requests = 4
cache_capacity = 512
backoff = { max_retries = 3, initial_delay_ms = 200, max_delay_ms = 5000, jitter = 0.25 }

[detectors]
grounding_dino_url = "http://localhost:12181/gdino"
mobile_sam_url = "http://localhost:12183/mobile_sam"
blip2itm_url = "http://localhost:12182/blip2itm"
"#;

    #[test]
    fn the_documented_example_parses_and_validates() {
        let config: HttpBackendsConfig = toml::from_str(EXAMPLE).unwrap();
        config.validate().unwrap();
        let openai = config.openai.as_ref().unwrap();
        assert_eq!(openai.json_mode, JsonMode::JsonObject);
        assert_eq!(openai.image_encoding, ImageEncoding::Jpeg { quality: 90 });
        assert_eq!(openai.transport.cache_capacity, 512);
        assert_eq!(
            openai.transport.api_key_env.as_deref(),
            Some("SAIN_VLM_API_KEY")
        );
        assert_eq!(
            config.detectors.as_ref().unwrap().mobile_sam_url.as_deref(),
            Some("http://localhost:12183/mobile_sam")
        );
    }

    #[test]
    fn unknown_sections_are_rejected_and_empty_builds_nothing() {
        assert!(toml::from_str::<HttpBackendsConfig>("[vllm]\nmodel = \"x\"\n").is_err());
        let built = HttpBackends::build(&HttpBackendsConfig::default(), None).unwrap();
        assert!(built.openai.is_none() && built.detectors.is_none());
    }

    #[test]
    fn build_reports_a_missing_api_key_variable() {
        let mut config: HttpBackendsConfig = toml::from_str(EXAMPLE).unwrap();
        if let Some(openai) = config.openai.as_mut() {
            openai.transport.api_key_env = Some("SAIN_HTTP_TEST_NO_SUCH_KEY_VAR".into());
        }
        let error = HttpBackends::build(&config, None).unwrap_err();
        assert!(
            matches!(error, ModelError::InvalidInput { .. }),
            "{error:?}"
        );
        assert!(error.to_string().contains("SAIN_HTTP_TEST_NO_SUCH_KEY_VAR"));
    }
}
