//! Model sets from configuration, built in one place for every command (`run`, `eval`,
//! `models check`, `models call`, the benchmarks).
//!
//! ```toml
//! [models]
//! perception = "http"      # detection, segmentation, image-text score
//! vlm = "http"             # room labels, region verification, descriptions
//! language = "builtin"     # facts, triples, refinement, similarity, routes, questions
//!
//! [models.http.openai]
//! base_url = "http://127.0.0.1:8000/v1"
//! model = "Qwen/Qwen2.5-VL-7B-Instruct"
//!
//! [models.http.detectors]
//! grounding_dino_url = "http://localhost:12181/gdino"
//! mobile_sam_url = "http://localhost:12183/mobile_sam"
//! blip2itm_url = "http://localhost:12182/blip2itm"
//!
//! [models.failure]
//! max_failure_share = 0.5
//! retry = { max_retries = 2, initial_delay_ms = 100, max_delay_ms = 2000 }
//! ```
//!
//! [`ModelSource`] builds the HTTP clients once per run (so that `--jobs N` workers share each
//! server's in-flight bound and request cache), reaches every configured server once
//! ([`ModelSource::reach`]) and hands out one [`EpisodeModels`] per episode: the three traits,
//! each wrapped for cost accounting ([`Counted`]) and, over HTTP, the output guard
//! ([`Guarded`]). Perception over HTTP needs nothing from the world; the built-in perception
//! (which alone reads the world's ground truth) is built only when a trait uses it.

use std::sync::Arc;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use sain_models::guard::GuardConfigError;
use sain_models::http::{HttpBackendsConfig, HttpError, ModelTape, OpenAiBackend, ServedDetectors};
use sain_models::{
    BuiltinLanguage, CandidateDescription, CandidateJudgment, CostMeter, Counted, DescribeRequest,
    DetectionRequest, Detections, FrameRef, GuardConfig, Guarded, ImageTextScore,
    ImageTextScoreRequest, JudgeRequest, Language, ModelError, ModelSet, Operation, Perception,
    RegionVerification, RegionVerificationRequest, RoomLabelRequest, RoomLabelling, Segmentation,
    SegmentationRequest, Vlm,
};
use sain_perception_sim::{FrameTruth, SimPerception, SimPerceptionConfig};
use sain_sim::episode::Episode;
use sain_sim::world::EpisodeWorld;
use sain_types::CameraConfig;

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

/// One of the three model traits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelTrait {
    /// Detection, segmentation, image-text score.
    Perception,
    /// Visual questions.
    Vlm,
    /// Text-only reasoning.
    Language,
}

impl ModelTrait {
    /// The trait serving `operation`.
    pub fn of(operation: Operation) -> Self {
        match operation {
            Operation::ImageTextScore | Operation::Detect | Operation::Segment => {
                ModelTrait::Perception
            }
            Operation::LabelRoom
            | Operation::VerifyRegion
            | Operation::DescribeCandidate
            | Operation::JudgeCandidate => ModelTrait::Vlm,
            _ => ModelTrait::Language,
        }
    }

    /// Lower-case name, as the `[models]` key.
    pub fn name(self) -> &'static str {
        match self {
            ModelTrait::Perception => "perception",
            ModelTrait::Vlm => "vlm",
            ModelTrait::Language => "language",
        }
    }
}

/// The failure policy of model calls (`[models.failure]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FailurePolicy {
    /// Retries of unusable answers (malformed, out of range, no log-probabilities); time-outs
    /// and HTTP errors are retried by each server's transport (`[models.http.*.transport]`).
    pub retry: GuardConfig,
    /// A run stops (keeping every record written) once more than this share of its model
    /// calls failed, in `[0, 1]`; `1` never stops.
    pub max_failure_share: f64,
    /// ... counted only after this many calls, so that one early failure does not stop a run.
    pub min_calls_for_limit: u64,
}

impl Default for FailurePolicy {
    fn default() -> Self {
        Self {
            retry: GuardConfig::default(),
            max_failure_share: 0.5,
            min_calls_for_limit: 100,
        }
    }
}

/// Errors of [`ModelsConfig::validate`]; each names the offending key.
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
    /// Perception over HTTP without one of the three detector servers.
    #[error(
        "models.perception = \"http\" needs models.http.detectors.{key} (it serves {operation})"
    )]
    MissingDetectorUrl {
        /// The missing key.
        key: &'static str,
        /// The operation it serves.
        operation: Operation,
    },
    /// A configured backend that no trait uses.
    #[error(
        "[models.{section}] is configured but no trait uses it ({hint}); remove it or select it"
    )]
    Unused {
        /// The section (`http.openai`, `http.detectors`, `builtin_perception`).
        section: &'static str,
        /// Which setting would select it.
        hint: &'static str,
    },
    /// An HTTP backend's settings are invalid.
    #[error("models.http: {0}")]
    Http(#[from] HttpError),
    /// The built-in perception's settings are invalid.
    #[error("models.builtin_perception: {0}")]
    BuiltinPerception(#[from] sain_perception_sim::config::ConfigError),
    /// The retry settings are invalid.
    #[error("models.failure.retry: {0}")]
    Retry(#[from] GuardConfigError),
    /// The failure limit is not a share.
    #[error("models.failure.max_failure_share = {0} must lie in [0, 1]")]
    FailureShare(f64),
}

/// Which backend serves each model trait, every backend's settings and the failure policy.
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
    /// The HTTP backends (`[models.http.openai]`, `[models.http.detectors]`); a section is
    /// an error unless a trait set to `"http"` uses it.
    pub http: HttpBackendsConfig,
    /// Noise and seed of the built-in perception (used when perception or vlm is built-in).
    pub builtin_perception: SimPerceptionConfig,
    /// Retries of unusable answers and the run's failure limit.
    pub failure: FailurePolicy,
}

impl ModelsConfig {
    /// The backend kind of a trait.
    pub fn kind(&self, model_trait: ModelTrait) -> BackendKind {
        match model_trait {
            ModelTrait::Perception => self.perception,
            ModelTrait::Vlm => self.vlm,
            ModelTrait::Language => self.language,
        }
    }

    /// Whether the built-in perception (and so the built-in world) is needed.
    pub fn needs_builtin_perception(&self) -> bool {
        self.perception == BackendKind::Builtin || self.vlm == BackendKind::Builtin
    }

    /// Whether the OpenAI-compatible server serves a trait.
    fn uses_openai(&self) -> bool {
        self.vlm == BackendKind::Http || self.language == BackendKind::Http
    }

    /// Checks that every trait set to `"http"` has its section, that every configured
    /// backend is used, and every setting's range.
    pub fn validate(&self) -> Result<(), ModelsConfigError> {
        if self.perception == BackendKind::Http {
            let Some(d) = &self.http.detectors else {
                return Err(ModelsConfigError::MissingHttpSection {
                    field: "perception",
                    section: "detectors",
                });
            };
            for (url, key, operation) in [
                (
                    &d.grounding_dino_url,
                    "grounding_dino_url",
                    Operation::Detect,
                ),
                (&d.mobile_sam_url, "mobile_sam_url", Operation::Segment),
                (&d.blip2itm_url, "blip2itm_url", Operation::ImageTextScore),
            ] {
                if url.is_none() {
                    return Err(ModelsConfigError::MissingDetectorUrl { key, operation });
                }
            }
        } else if self.http.detectors.is_some() {
            return Err(ModelsConfigError::Unused {
                section: "http.detectors",
                hint: "perception = \"http\"",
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
        if !self.uses_openai() && self.http.openai.is_some() {
            return Err(ModelsConfigError::Unused {
                section: "http.openai",
                hint: "vlm = \"http\" or language = \"http\"",
            });
        }
        if !self.needs_builtin_perception()
            && self.builtin_perception != SimPerceptionConfig::default()
        {
            return Err(ModelsConfigError::Unused {
                section: "builtin_perception",
                hint: "perception = \"builtin\" or vlm = \"builtin\"",
            });
        }
        self.http.validate()?;
        self.builtin_perception.validate()?;
        self.failure.retry.validate()?;
        let share = self.failure.max_failure_share;
        if !(share.is_finite() && (0.0..=1.0).contains(&share)) {
            return Err(ModelsConfigError::FailureShare(share));
        }
        Ok(())
    }
}

/// Why a model set could not be built or reached.
#[derive(Debug, Error)]
pub enum ModelSetError {
    /// The `[models]` settings are invalid.
    #[error(transparent)]
    Config(#[from] ModelsConfigError),
    /// An HTTP client could not be built (bad URL, missing API key variable).
    #[error("cannot build the {backend} backend: {source}")]
    Build {
        /// The backend.
        backend: String,
        /// The cause.
        source: ModelError,
    },
    /// A configured server did not answer.
    #[error("model backend {backend} at {url} is unreachable: {reason}")]
    Unreachable {
        /// The backend ("openai (vlm, language)", "GroundingDINO (perception)").
        backend: String,
        /// The URL tried.
        url: String,
        /// What the transport reported.
        reason: String,
    },
    /// The built-in perception refused its settings.
    #[error("built-in perception settings: {0}")]
    BuiltinPerception(String),
}

/// One server a model set uses, as recorded in a run's manifest.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ServerInfo {
    /// The server ("openai", "GroundingDINO", "MobileSAM", "BLIP-2 ITM").
    pub server: String,
    /// Its URL.
    pub url: String,
    /// The model name sent, when the server takes one.
    #[serde(default)]
    pub model: Option<String>,
    /// The traits it serves.
    pub traits: Vec<ModelTrait>,
}

impl ServerInfo {
    /// The traits it serves, as a comma-separated list ("vlm, language").
    pub fn trait_names(&self) -> String {
        self.traits
            .iter()
            .map(|t| t.name())
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// What a model set actually uses: the backend of each trait and every server.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelsUsed {
    /// Backend of the perception operations.
    pub perception: BackendKind,
    /// Backend of the VLM operations.
    pub vlm: BackendKind,
    /// Backend of the language operations.
    pub language: BackendKind,
    /// The HTTP servers reached.
    pub servers: Vec<ServerInfo>,
}

/// The models of one episode: what the agent calls, the built-in perception to publish
/// frames to (when it serves a trait) and the meter every call is counted in.
pub struct EpisodeModels {
    /// What the agent calls.
    pub models: ModelSet,
    /// The built-in perception, when perception or the VLM is built-in.
    pub perception: Option<Arc<SimPerception>>,
    /// Counts (and times) every model call.
    pub meter: Arc<CostMeter>,
}

impl EpisodeModels {
    /// Publishes the world's current frame to the built-in perception (if there is one).
    pub fn publish(&self, world: &EpisodeWorld) {
        if let Some(sim) = &self.perception {
            sim.publish(FrameTruth::new(
                world.frame_id(),
                world.frame(),
                world.pose_in_world(),
            ));
        }
    }
}

/// Builds model sets from a [`ModelsConfig`]; its HTTP clients are built once and shared by
/// every episode and worker thread (in-flight bounds, caches and counters are per server).
#[derive(Debug, Clone)]
pub struct ModelSource {
    config: ModelsConfig,
    openai: Option<OpenAiBackend>,
    detectors: Option<ServedDetectors>,
}

impl ModelSource {
    /// Validates `config` and builds the HTTP clients of the traits set to `"http"`.
    pub fn new(config: &ModelsConfig) -> Result<Self, ModelSetError> {
        config.validate()?;
        let openai = match (&config.http.openai, config.uses_openai()) {
            (Some(c), true) => {
                Some(
                    OpenAiBackend::new(c.clone()).map_err(|source| ModelSetError::Build {
                        backend: "openai".into(),
                        source,
                    })?,
                )
            }
            _ => None,
        };
        let detectors = match (&config.http.detectors, config.perception) {
            (Some(c), BackendKind::Http) => Some(ServedDetectors::new(c.clone()).map_err(
                |source| ModelSetError::Build {
                    backend: "detectors".into(),
                    source,
                },
            )?),
            _ => None,
        };
        Ok(Self {
            config: config.clone(),
            openai,
            detectors,
        })
    }

    /// Only built-in backends, with default settings.
    pub fn builtin() -> Self {
        Self {
            config: ModelsConfig::default(),
            openai: None,
            detectors: None,
        }
    }

    /// Built-in backends with these perception settings.
    pub fn builtin_with(perception: &SimPerceptionConfig) -> Self {
        let mut source = Self::builtin();
        source.config.builtin_perception = perception.clone();
        source
    }

    /// The settings.
    pub fn config(&self) -> &ModelsConfig {
        &self.config
    }

    /// This source's HTTP clients recording every request to `tape`, or answering every
    /// request from it with no server (see [`sain_models::http::tape`]). Built-in backends
    /// are not taped: they are deterministic already.
    pub fn with_tape(mut self, tape: &ModelTape) -> Self {
        self.openai = self.openai.map(|o| o.with_tape(tape.clone()));
        self.detectors = self.detectors.map(|d| d.with_tape(tape));
        self
    }

    /// True when some trait is served over HTTP (so a tape has something to record).
    pub fn uses_http(&self) -> bool {
        self.openai.is_some() || self.detectors.is_some()
    }

    fn traits_of_openai(&self) -> Vec<ModelTrait> {
        [ModelTrait::Vlm, ModelTrait::Language]
            .into_iter()
            .filter(|t| self.config.kind(*t) == BackendKind::Http)
            .collect()
    }

    /// What this source uses, for a run's manifest.
    pub fn used(&self) -> ModelsUsed {
        let mut servers = Vec::new();
        if let Some(o) = &self.openai {
            servers.push(ServerInfo {
                server: "openai".into(),
                url: o.client().config().base_url.clone(),
                model: Some(o.client().config().model.clone()),
                traits: self.traits_of_openai(),
            });
        }
        if let Some(d) = &self.detectors {
            for (name, client) in d.servers() {
                servers.push(ServerInfo {
                    server: name.into(),
                    url: client.base_url().into(),
                    model: None,
                    traits: vec![ModelTrait::Perception],
                });
            }
        }
        ModelsUsed {
            perception: self.config.perception,
            vlm: self.config.vlm,
            language: self.config.language,
            servers,
        }
    }

    /// Reaches every configured server once; the first that does not answer is the error,
    /// naming the backend and its URL. Returns the servers reached.
    pub fn reach(&self) -> Result<Vec<ServerInfo>, ModelSetError> {
        let used = self.used();
        let unreachable = |server: &ServerInfo, error: HttpError| ModelSetError::Unreachable {
            backend: format!("{} ({})", server.server, server.trait_names()),
            url: server.url.clone(),
            reason: error.to_string(),
        };
        let mut servers = used.servers.iter();
        if let Some(o) = &self.openai {
            if let Some(server) = servers.next() {
                o.client()
                    .transport()
                    .reach()
                    .map_err(|e| unreachable(server, e))?;
            }
        }
        if let Some(d) = &self.detectors {
            for ((_, client), server) in d.servers().into_iter().zip(servers) {
                client.reach().map_err(|e| unreachable(server, e))?;
            }
        }
        Ok(used.servers)
    }

    /// The models of `episode` in `world`: the built-in perception (when used) sees the
    /// world's house, its seed mixed with the episode's house seed.
    pub fn for_episode(
        &self,
        world: &EpisodeWorld,
        camera: CameraConfig,
        episode: &Episode,
    ) -> Result<EpisodeModels, ModelSetError> {
        let sim = if self.config.needs_builtin_perception() {
            let mut config = self.config.builtin_perception.clone();
            config.seed ^= episode.house_seed.rotate_left(17);
            Some(Arc::new(
                SimPerception::new(Arc::clone(world.house()), camera, config)
                    .map_err(|e| ModelSetError::BuiltinPerception(e.to_string()))?,
            ))
        } else {
            None
        };
        self.with_perception(sim)
    }

    /// The models with `sim` as the built-in perception (`None` when no world is loaded: the
    /// built-in perception's operations then fail with [`ModelError::InvalidInput`]).
    pub fn with_perception(
        &self,
        sim: Option<Arc<SimPerception>>,
    ) -> Result<EpisodeModels, ModelSetError> {
        let meter = Arc::new(CostMeter::new());
        let guard = self.config.failure.retry;
        let guarded_meter = Some(Arc::clone(&meter));
        let perception: Arc<dyn Perception> = match (&self.detectors, &sim) {
            (Some(d), _) => Arc::new(Counted::new(
                Guarded::new(d.clone(), guard, guarded_meter.clone()),
                Arc::clone(&meter),
            )),
            (None, Some(sim)) => Arc::new(Counted::new(Arc::clone(sim), Arc::clone(&meter))),
            (None, None) => Arc::new(Counted::new(NoWorld, Arc::clone(&meter))),
        };
        let openai = self
            .openai
            .as_ref()
            .map(|o| o.clone().with_meter(Arc::clone(&meter)));
        let vlm: Arc<dyn Vlm> = match (self.config.vlm, &openai, &sim) {
            (BackendKind::Http, Some(o), _) => Arc::new(Counted::new(
                Guarded::new(o.clone(), guard, guarded_meter.clone()),
                Arc::clone(&meter),
            )),
            (_, _, Some(sim)) => Arc::new(Counted::new(Arc::clone(sim), Arc::clone(&meter))),
            _ => Arc::new(Counted::new(NoWorld, Arc::clone(&meter))),
        };
        let language: Arc<dyn Language> = match (self.config.language, &openai) {
            (BackendKind::Http, Some(o)) => Arc::new(Counted::new(
                Guarded::new(o.clone(), guard, guarded_meter),
                Arc::clone(&meter),
            )),
            _ => Arc::new(Counted::new(BuiltinLanguage::new(), Arc::clone(&meter))),
        };
        Ok(EpisodeModels {
            models: ModelSet::new(perception, vlm, language),
            perception: sim,
            meter,
        })
    }

    /// Who serves an operation, as shown to the user ("openai at http://...").
    pub fn backend_label(&self, operation: Operation) -> String {
        let model_trait = ModelTrait::of(operation);
        match (model_trait, self.config.kind(model_trait)) {
            (ModelTrait::Perception, BackendKind::Builtin) => "built-in perception".into(),
            (ModelTrait::Vlm, BackendKind::Builtin) => "built-in perception (VLM)".into(),
            (ModelTrait::Language, BackendKind::Builtin) => "built-in language".into(),
            (ModelTrait::Perception, BackendKind::Http) => {
                let d = self.config.http.detectors.as_ref();
                let (server, url) = match operation {
                    Operation::Detect => (
                        "GroundingDINO",
                        d.and_then(|d| d.grounding_dino_url.clone()),
                    ),
                    Operation::Segment => ("MobileSAM", d.and_then(|d| d.mobile_sam_url.clone())),
                    _ => ("BLIP-2 ITM", d.and_then(|d| d.blip2itm_url.clone())),
                };
                match url {
                    Some(url) => format!("{server} server at {url}"),
                    None => format!("{server} server (no URL configured)"),
                }
            }
            (_, BackendKind::Http) => match &self.config.http.openai {
                Some(o) => format!("openai backend at {}", o.base_url),
                None => "openai backend (not configured)".into(),
            },
        }
    }
}

/// Stand-in for the built-in perception when no world is loaded.
struct NoWorld;

fn no_world<T>(operation: Operation) -> Result<T, ModelError> {
    Err(ModelError::invalid_input(format!(
        "{operation} needs the built-in world's frame, and no episode was loaded"
    )))
}

impl Perception for NoWorld {
    fn image_text_score(
        &self,
        _: FrameRef<'_>,
        _: &ImageTextScoreRequest,
    ) -> Result<ImageTextScore, ModelError> {
        no_world(Operation::ImageTextScore)
    }
    fn detect(&self, _: FrameRef<'_>, _: &DetectionRequest) -> Result<Detections, ModelError> {
        no_world(Operation::Detect)
    }
    fn segment(
        &self,
        _: FrameRef<'_>,
        _: &SegmentationRequest,
    ) -> Result<Segmentation, ModelError> {
        no_world(Operation::Segment)
    }
}

impl Vlm for NoWorld {
    fn label_room(
        &self,
        _: FrameRef<'_>,
        _: &RoomLabelRequest,
    ) -> Result<RoomLabelling, ModelError> {
        no_world(Operation::LabelRoom)
    }
    fn verify_region(
        &self,
        _: FrameRef<'_>,
        _: &RegionVerificationRequest,
    ) -> Result<RegionVerification, ModelError> {
        no_world(Operation::VerifyRegion)
    }
    fn describe_candidate(
        &self,
        _: FrameRef<'_>,
        _: &DescribeRequest,
    ) -> Result<CandidateDescription, ModelError> {
        no_world(Operation::DescribeCandidate)
    }
    fn judge_candidate(
        &self,
        _: FrameRef<'_>,
        _: &JudgeRequest,
    ) -> Result<CandidateJudgment, ModelError> {
        no_world(Operation::JudgeCandidate)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> ModelsConfig {
        toml_like(text)
    }

    /// The config from JSON text (this crate has no TOML reader).
    fn toml_like(json: &str) -> ModelsConfig {
        serde_json::from_str(json).unwrap()
    }

    #[test]
    fn default_is_builtin_and_valid() {
        let c = ModelsConfig::default();
        assert_eq!(c.perception, BackendKind::Builtin);
        c.validate().unwrap();
        let back: ModelsConfig = serde_json::from_str(&serde_json::to_string(&c).unwrap()).unwrap();
        assert_eq!(back, c);
    }

    #[test]
    fn missing_and_unused_sections_name_the_key() {
        let e = parse(r#"{"language": "http"}"#)
            .validate()
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("models.language") && e.contains("models.http.openai"),
            "{e}"
        );
        let e = parse(r#"{"perception": "http"}"#)
            .validate()
            .unwrap_err()
            .to_string();
        assert!(e.contains("models.perception"), "{e}");
        let mut c = parse(r#"{"perception": "http", "http": {"detectors": {}}}"#);
        c.validate().unwrap();
        if let Some(d) = c.http.detectors.as_mut() {
            d.mobile_sam_url = None;
        }
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("mobile_sam_url"), "{e}");
        let e = parse(r#"{"http": {"openai": {"base_url": "http://a:1/v1", "model": "m"}}}"#)
            .validate()
            .unwrap_err()
            .to_string();
        assert!(e.contains("[models.http.openai] is configured but"), "{e}");
        let e = parse(r#"{"failure": {"max_failure_share": 1.5}}"#)
            .validate()
            .unwrap_err()
            .to_string();
        assert!(e.contains("max_failure_share"), "{e}");
        assert!(serde_json::from_str::<ModelsConfig>(r#"{"vlm": "gpt"}"#).is_err());
        assert!(serde_json::from_str::<ModelsConfig>(r#"{"failure": {"retries": 1}}"#).is_err());
    }

    #[test]
    fn a_closed_port_is_unreachable_naming_backend_and_url() {
        let port = {
            let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
            listener.local_addr().unwrap().port()
        };
        let config = parse(&format!(
            r#"{{"language": "http", "http": {{"openai": {{"base_url": "http://127.0.0.1:{port}/v1", "model": "m"}}}}}}"#
        ));
        let source = ModelSource::new(&config).unwrap();
        let e = source.reach().unwrap_err().to_string();
        assert!(
            e.contains("openai (language)") && e.contains(&format!("127.0.0.1:{port}/v1")),
            "{e}"
        );
        let used = source.used();
        assert_eq!(used.servers.len(), 1);
        assert_eq!(used.servers[0].traits, vec![ModelTrait::Language]);
    }

    #[test]
    fn http_perception_needs_no_world_and_builtin_does() {
        let no_world = ModelSource::builtin().with_perception(None).unwrap();
        let image = sain_types::RgbImage::new(8, 8);
        let e = no_world
            .models
            .perception
            .detect(FrameRef::new(&image, 0), &DetectionRequest::phrase("chair"))
            .unwrap_err();
        assert!(e.to_string().contains("no episode was loaded"), "{e}");
        let config = parse(
            r#"{"perception": "http", "vlm": "http", "language": "http",
                "http": {"openai": {"base_url": "http://127.0.0.1:9/v1", "model": "m"},
                         "detectors": {"grounding_dino_url": "http://127.0.0.1:9/g",
                                       "mobile_sam_url": "http://127.0.0.1:9/s",
                                       "blip2itm_url": "http://127.0.0.1:9/b"}}}"#,
        );
        let source = ModelSource::new(&config).unwrap();
        let models = source.with_perception(None).unwrap();
        assert!(models.perception.is_none());
        assert_eq!(source.used().servers.len(), 4);
        assert!(source
            .backend_label(Operation::Segment)
            .contains("MobileSAM server at http://127.0.0.1:9/s"));
    }
}
