//! An LLM oracle over an OpenAI-compatible server, as the public IIGN benchmark's NPC:
//! the model classifies each question and answers information questions from the target's
//! annotation; route and disambiguation answers stay the rules' (the public NPC words them
//! by rule too, from the shortest path and the current view).
//!
//! # The prompt
//!
//! One chat completion per question, text only, `temperature` and `seed` from the
//! configuration, JSON requested as `[oracle.http] json_mode` says:
//!
//! - **system** ([`SYSTEM_PROMPT`]): the oracle's role, the three kinds with what each
//!   covers, and the rules of an information answer (short, in its own words, only the
//!   facts given, only what was asked, no directions); the reply is
//!   `{"kind": "information" | "route" | "disambiguation", "answer": "..."}`.
//! - **user** ([`user_prompt`]): the agent's instruction, the target's annotation one fact
//!   per line (category, room, colour, texture, material, shape, size, placement, nearby
//!   objects, caption) and the question.
//!
//! A kind outside the three, an information answer that is empty, or a server failure
//! after the transport's retries is an [`AnswererError`]: the world then answers with the
//! rules oracle and notes the reason in the dialogue turn's `fallback`.

use sain_models::http::json_extract::parse_json_answer;
use sain_models::http::openai::{ChatMessage, ChatOptions};
use sain_models::http::{ModelTape, OpenAiClient, OpenAiConfig};
use sain_sim::house::Annotation;
use sain_sim::oracle::{Answerer, AnswererError, OracleBriefing, Reply};
use sain_types::QuestionKind;
use serde::{Deserialize, Serialize};
use serde_json::json;

/// The system message of every oracle request.
pub const SYSTEM_PROMPT: &str = "You are the guide in an object-search task inside a house. \
A robot is looking for one specific object and asks you questions about it. You know the object; \
its facts are given below. Reply with one JSON object: {\"kind\": K, \"answer\": A}.\n\
K is \"information\" when the question asks what the object looks like or where it stands \
(colour, material, texture, shape, size, room, placement, what is near it); \"route\" when it \
asks which way to go, where to head or how to get there; \"disambiguation\" when it asks whether \
an object the robot is looking at now is the right one.\n\
For information questions, A is a short answer (one sentence, at most 25 words) in your own \
words, using only the facts given and only what the question asks; never give directions. \
For route and disambiguation questions, A is \"\": those are answered from the map.";

/// The largest answer kept, characters (longer ones are cut at a word boundary).
pub const MAX_ANSWER_CHARS: usize = 400;

/// The user message for `briefing`: the instruction, the target's facts and the question.
pub fn user_prompt(briefing: &OracleBriefing) -> String {
    format!(
        "The robot's instruction: \"{}\"\nThe object:\n{}\nQuestion: \"{}\"",
        briefing.instruction,
        annotation_facts(briefing.target),
        briefing.question
    )
}

/// The annotation as one `- name: value` line per fact.
pub fn annotation_facts(annotation: &Annotation) -> String {
    let nearby: Vec<&str> = annotation.nearby.iter().map(|c| c.name()).collect();
    let nearby = if nearby.is_empty() {
        "nothing close".to_string()
    } else {
        nearby.join(", ")
    };
    [
        ("category", annotation.category.name().to_string()),
        ("room", annotation.room_type.name().to_string()),
        (
            "colour",
            sain_sim::oracle::colour_names::usual_name(annotation.paint_rgb()).to_string(),
        ),
        ("texture", annotation.texture.name().to_string()),
        ("material", annotation.material.name().to_string()),
        ("shape", annotation.shape.name().to_string()),
        ("size", annotation.size.name().to_string()),
        ("placement", annotation.placement.clone()),
        ("nearby objects", nearby),
        ("caption", annotation.caption.clone()),
    ]
    .iter()
    .map(|(name, value)| format!("- {name}: {value}"))
    .collect::<Vec<_>>()
    .join("\n")
}

/// The JSON schema of a reply (sent when `json_mode = "json_schema"`).
fn reply_schema() -> serde_json::Value {
    json!({
        "type": "object",
        "properties": {
            "kind": {"type": "string", "enum": ["information", "route", "disambiguation"]},
            "answer": {"type": "string"}
        },
        "required": ["kind", "answer"]
    })
}

#[derive(Deserialize)]
struct WireReply {
    kind: String,
    #[serde(default)]
    answer: String,
}

/// Reads a model's reply text as a [`Reply`].
pub fn parse_reply(text: &str) -> Result<Reply, AnswererError> {
    let wire: WireReply = parse_json_answer(text, "an oracle reply {\"kind\", \"answer\"}")
        .map_err(|e| AnswererError(e.to_string()))?;
    let kind = match wire.kind.trim().to_ascii_lowercase().as_str() {
        "information" | "info" => QuestionKind::Information,
        "route" => QuestionKind::Route,
        "disambiguation" => QuestionKind::Disambiguation,
        other => {
            return Err(AnswererError(format!(
                "the reply's kind {other:?} is not information, route or disambiguation"
            )))
        }
    };
    if kind != QuestionKind::Information {
        return Ok(Reply::ByRules(kind));
    }
    let answer = wire.answer.trim();
    if answer.is_empty() {
        return Err(AnswererError(
            "the reply classifies an information question but gives no answer".into(),
        ));
    }
    Ok(Reply::Text {
        kind,
        text: shorten(answer, MAX_ANSWER_CHARS),
    })
}

/// `text` cut to at most `max_chars` characters at a word boundary.
pub(crate) fn shorten(text: &str, max_chars: usize) -> String {
    if text.chars().count() <= max_chars {
        return text.to_string();
    }
    let cut: String = text.chars().take(max_chars).collect();
    match cut.rfind(char::is_whitespace) {
        Some(at) if at > 0 => format!("{}...", cut[..at].trim_end()),
        _ => format!("{cut}..."),
    }
}

/// How the LLM oracle puts its questions to the model (`[oracle] http_mode`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HttpOracleMode {
    /// One call per question returning `{"kind", "answer"}` (this module's prompt).
    #[default]
    Json,
    /// The public benchmark's NPC ([`super::npc`]): a classification call, then the
    /// route description, a fixed yes/no phrase, or two information calls.
    Npc,
}

impl HttpOracleMode {
    /// Lower-case name, as written in the config.
    pub fn name(self) -> &'static str {
        match self {
            Self::Json => "json",
            Self::Npc => "npc",
        }
    }
}

/// The LLM oracle; clones share one client (its in-flight bound, cache and counters).
#[derive(Debug, Clone)]
pub struct HttpOracle {
    client: OpenAiClient,
    mode: HttpOracleMode,
}

impl HttpOracle {
    /// An oracle on the server of `config`, asking as `mode` says.
    pub fn new(
        config: &OpenAiConfig,
        mode: HttpOracleMode,
    ) -> Result<Self, sain_models::http::HttpError> {
        Ok(Self {
            client: OpenAiClient::new(config.clone())?,
            mode,
        })
    }

    /// How this oracle asks the model.
    pub fn mode(&self) -> HttpOracleMode {
        self.mode
    }

    /// This oracle recording to, or replaying from, `tape`.
    pub fn with_tape(mut self, tape: &ModelTape) -> Self {
        self.client = self.client.with_tape(tape.clone());
        self
    }

    /// The client (for reaching the server and naming it).
    pub fn client(&self) -> &OpenAiClient {
        &self.client
    }
}

impl Answerer for HttpOracle {
    fn name(&self) -> &str {
        "http oracle"
    }

    fn wants_route_description(&self) -> bool {
        self.mode == HttpOracleMode::Npc
    }

    fn answer(&mut self, briefing: &OracleBriefing) -> Result<Reply, AnswererError> {
        if self.mode == HttpOracleMode::Npc {
            return super::npc::answer(&self.client, briefing);
        }
        let messages = [
            ChatMessage::system(SYSTEM_PROMPT),
            ChatMessage::user(user_prompt(briefing)),
        ];
        let options = ChatOptions {
            max_tokens: self.client.config().max_tokens,
            top_logprobs: None,
            json_schema: Some(("oracle_reply", reply_schema())),
        };
        let outcome = self
            .client
            .chat(&messages, &options)
            .map_err(|e| AnswererError(e.to_string()))?;
        parse_reply(&outcome.text)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replies_are_read_with_their_kind() {
        assert_eq!(
            parse_reply(r#"{"kind": "information", "answer": "It is a navy couch."}"#),
            Ok(Reply::Text {
                kind: QuestionKind::Information,
                text: "It is a navy couch.".into()
            })
        );
        assert_eq!(
            parse_reply("Sure! {\"kind\": \"Route\", \"answer\": \"\"}"),
            Ok(Reply::ByRules(QuestionKind::Route))
        );
        assert_eq!(
            parse_reply(r#"{"kind": "disambiguation"}"#),
            Ok(Reply::ByRules(QuestionKind::Disambiguation))
        );
        for bad in [
            r#"{"kind": "weather", "answer": "sunny"}"#,
            r#"{"kind": "information", "answer": "  "}"#,
            "no JSON here",
        ] {
            assert!(parse_reply(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn long_answers_are_cut_at_a_word() {
        let long = "word ".repeat(200);
        let reply = parse_reply(&format!(
            "{{\"kind\": \"information\", \"answer\": \"{long}\"}}"
        ))
        .unwrap();
        let Reply::Text { text, .. } = reply else {
            panic!("not a text reply");
        };
        assert!(text.chars().count() <= MAX_ANSWER_CHARS + 3);
        assert!(text.ends_with("word..."), "{text}");
    }
}
