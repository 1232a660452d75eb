//! Who answers the agent's questions: the world's rules oracle (the default), an LLM over
//! an OpenAI-compatible server, or a person at the terminal (`sain run` only).
//!
//! ```toml
//! [oracle]
//! kind = "http"          # "rules" (default), "http" or "human"
//!
//! http_mode = "npc"      # "json" (default) or "npc": as the public benchmark's NPC
//!
//! [oracle.http]          # an OpenAI-compatible server, as [models.http.openai]
//! base_url = "http://127.0.0.1:8000/v1"
//! model = "Qwen/Qwen2.5-7B-Instruct"
//! ```
//!
//! The rules oracle's thresholds and phrasing stay in `[world.oracle]`; the LLM and the
//! person leave route and disambiguation answers to them when they choose to, and the rules
//! answer whenever they fail. With `kind = "http"` or `"human"` and no `[world]
//! max_questions`, the episode keeps the public benchmark's cap of
//! [`PUBLIC_QUESTION_CAP`] questions.

pub mod http;
pub mod npc;
pub mod terminal;

use std::sync::{Arc, Mutex};

use sain_models::http::{ModelTape, OpenAiConfig};
use sain_sim::oracle::{Answerer, AnswererError, OracleBriefing, Reply};
use sain_sim::world::WorldConfig;
use serde::{Deserialize, Serialize};

pub use http::{HttpOracle, HttpOracleMode};
pub use terminal::TerminalOracle;

/// The public benchmark's NPC answers at most this many questions per episode.
pub const PUBLIC_QUESTION_CAP: u32 = 5;

/// Which oracle answers.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OracleKind {
    /// The world's rule-based oracle.
    #[default]
    Rules,
    /// An LLM over an OpenAI-compatible server (`[oracle.http]`).
    Http,
    /// A person at the terminal (`sain run` only).
    Human,
}

impl OracleKind {
    /// Lower-case name, as written in the config.
    pub fn name(self) -> &'static str {
        match self {
            Self::Rules => "rules",
            Self::Http => "http",
            Self::Human => "human",
        }
    }

    /// `world` with the question cap this oracle keeps: the world's own, or for the LLM
    /// and the person, the public benchmark's [`PUBLIC_QUESTION_CAP`] when it has none.
    pub fn capped_world(self, world: &WorldConfig) -> WorldConfig {
        let mut world = world.clone();
        if self != Self::Rules && world.max_questions.is_none() {
            world.max_questions = Some(PUBLIC_QUESTION_CAP);
        }
        world
    }
}

/// The `[oracle]` section.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OracleSettings {
    /// Who answers.
    pub kind: OracleKind,
    /// How the LLM is asked (only `"json"`, the default, unless `kind = "http"`).
    pub http_mode: HttpOracleMode,
    /// The LLM's server (required by, and only allowed with, `kind = "http"`).
    pub http: Option<OpenAiConfig>,
}

/// A bad `[oracle]` section.
#[derive(Debug, thiserror::Error)]
pub enum OracleSettingsError {
    /// `kind = "http"` without its server.
    #[error("[oracle] kind = \"http\" needs an [oracle.http] section (base_url, model)")]
    MissingHttp,
    /// A server section nothing uses.
    #[error(
        "[oracle.http] is configured but [oracle] kind = \"{0}\"; remove it or set kind = \"http\""
    )]
    UnusedHttp(&'static str),
    /// An `http_mode` other than the default without the LLM.
    #[error("[oracle] http_mode = \"{mode}\" needs kind = \"http\" (kind is \"{kind}\")")]
    UnusedMode {
        /// The mode set.
        mode: &'static str,
        /// The kind set.
        kind: &'static str,
    },
    /// The server's settings are invalid.
    #[error("[oracle.http]: {0}")]
    Http(#[from] sain_models::http::HttpError),
    /// The server did not answer.
    #[error("the http oracle at {url} is unreachable: {reason}")]
    Unreachable {
        /// The URL tried.
        url: String,
        /// What the transport reported.
        reason: String,
    },
}

impl OracleSettings {
    /// Checks that `[oracle.http]` is there exactly when it is used, and its values.
    pub fn validate(&self) -> Result<(), OracleSettingsError> {
        if self.kind != OracleKind::Http && self.http_mode != HttpOracleMode::default() {
            return Err(OracleSettingsError::UnusedMode {
                mode: self.http_mode.name(),
                kind: self.kind.name(),
            });
        }
        match (self.kind, &self.http) {
            (OracleKind::Http, None) => Err(OracleSettingsError::MissingHttp),
            (OracleKind::Http, Some(http)) => Ok(http.validate()?),
            (kind, Some(_)) => Err(OracleSettingsError::UnusedHttp(kind.name())),
            (_, None) => Ok(()),
        }
    }

    /// `world` with the question cap this oracle keeps (see [`OracleKind::capped_world`]).
    pub fn capped_world(&self, world: &WorldConfig) -> WorldConfig {
        self.kind.capped_world(world)
    }
}

/// Builds the answerer of each episode; clones share the LLM client or the terminal.
#[derive(Clone, Default)]
pub enum OracleSource {
    /// The world's rules (no answerer).
    #[default]
    Rules,
    /// The LLM oracle.
    Http(Box<HttpOracle>),
    /// The person at the terminal.
    Human(Arc<Mutex<TerminalOracle>>),
}

impl std::fmt::Debug for OracleSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.describe().as_str())
    }
}

impl OracleSource {
    /// The source for `settings`; `human` is answered by `terminal` (`None`: refused, for
    /// commands that run without a person, such as `sain eval`).
    pub fn new(
        settings: &OracleSettings,
        terminal: Option<TerminalOracle>,
    ) -> Result<Self, OracleSourceError> {
        settings.validate()?;
        Ok(match settings.kind {
            OracleKind::Rules => Self::Rules,
            OracleKind::Http => {
                let config = settings
                    .http
                    .as_ref()
                    .ok_or(OracleSettingsError::MissingHttp)?;
                Self::Http(Box::new(
                    HttpOracle::new(config, settings.http_mode)
                        .map_err(OracleSettingsError::Http)?,
                ))
            }
            OracleKind::Human => match terminal {
                Some(t) => Self::Human(Arc::new(Mutex::new(t))),
                None => return Err(OracleSourceError::NoPerson),
            },
        })
    }

    /// The kind of oracle.
    pub fn kind(&self) -> OracleKind {
        match self {
            Self::Rules => OracleKind::Rules,
            Self::Http(_) => OracleKind::Http,
            Self::Human(_) => OracleKind::Human,
        }
    }

    /// One line naming the oracle ("rules", "http (npc mode, model at URL)", "human").
    pub fn describe(&self) -> String {
        match self {
            Self::Http(o) => format!(
                "http ({} mode, {} at {})",
                o.mode().name(),
                o.client().config().model,
                o.client().config().base_url
            ),
            other => other.kind().name().to_string(),
        }
    }

    /// This source's LLM recording to, or replaying from, `tape`.
    pub fn with_tape(self, tape: &ModelTape) -> Self {
        match self {
            Self::Http(o) => Self::Http(Box::new(o.with_tape(tape))),
            other => other,
        }
    }

    /// True when the oracle is served over HTTP.
    pub fn uses_http(&self) -> bool {
        matches!(self, Self::Http(_))
    }

    /// Reaches the LLM's server once (a no-op for the other kinds).
    pub fn reach(&self) -> Result<(), OracleSettingsError> {
        if let Self::Http(o) = self {
            o.client()
                .transport()
                .reach()
                .map_err(|e| OracleSettingsError::Unreachable {
                    url: o.client().config().base_url.clone(),
                    reason: e.to_string(),
                })?;
        }
        Ok(())
    }

    /// The answerer of one episode (`None`: the world's rules answer).
    pub fn answerer(&self) -> Option<Box<dyn Answerer>> {
        match self {
            Self::Rules => None,
            Self::Http(o) => Some(Box::new(o.as_ref().clone())),
            Self::Human(t) => Some(Box::new(SharedTerminal(t.clone()))),
        }
    }
}

/// Why an oracle could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum OracleSourceError {
    /// The settings are invalid.
    #[error(transparent)]
    Settings(#[from] OracleSettingsError),
    /// `kind = "human"` where no person can answer.
    #[error("[oracle] kind = \"human\" needs a person at the terminal: it works with `sain run` only; use \"rules\" or \"http\" here")]
    NoPerson,
}

/// The terminal shared by the episodes of a run.
struct SharedTerminal(Arc<Mutex<TerminalOracle>>);

impl Answerer for SharedTerminal {
    fn name(&self) -> &str {
        "human oracle"
    }

    fn answer(&mut self, briefing: &OracleBriefing) -> Result<Reply, AnswererError> {
        self.0
            .lock()
            .map_err(|_| AnswererError("the terminal is unusable after a panic".into()))?
            .answer(briefing)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_http_section_goes_with_the_http_kind() {
        assert!(OracleSettings::default().validate().is_ok());
        let msg = OracleSettings {
            kind: OracleKind::Http,
            http: None,
            ..OracleSettings::default()
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(msg.contains("[oracle.http]"), "{msg}");
        let msg = OracleSettings {
            kind: OracleKind::Rules,
            http: Some(OpenAiConfig::default()),
            ..OracleSettings::default()
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(msg.contains("kind = \"rules\""), "{msg}");
        let bad_url = OracleSettings {
            kind: OracleKind::Http,
            http: Some(OpenAiConfig {
                base_url: "ftp://x".into(),
                ..OpenAiConfig::default()
            }),
            ..OracleSettings::default()
        };
        assert!(bad_url.validate().is_err());
        let npc_without_llm = OracleSettings {
            http_mode: HttpOracleMode::Npc,
            ..OracleSettings::default()
        };
        let msg = npc_without_llm.validate().unwrap_err().to_string();
        assert!(
            msg.contains("http_mode = \"npc\"") && msg.contains("kind is \"rules\""),
            "{msg}"
        );
    }

    #[test]
    fn human_needs_a_terminal_and_llm_and_human_keep_the_public_cap() {
        let human = OracleSettings {
            kind: OracleKind::Human,
            http: None,
            ..OracleSettings::default()
        };
        let msg = OracleSource::new(&human, None).unwrap_err().to_string();
        assert!(msg.contains("sain run"), "{msg}");
        let world = WorldConfig::default();
        assert_eq!(world.max_questions, None);
        assert_eq!(
            human.capped_world(&world).max_questions,
            Some(PUBLIC_QUESTION_CAP)
        );
        assert_eq!(
            OracleSettings::default().capped_world(&world).max_questions,
            None
        );
        let own_cap = WorldConfig {
            max_questions: Some(3),
            ..WorldConfig::default()
        };
        assert_eq!(human.capped_world(&own_cap).max_questions, Some(3));
    }
}
