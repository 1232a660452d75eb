//! `sain play`: run a given list of actions and questions in one episode.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;
use sain_sim::world::{EpisodeWorld, MAX_QUESTION_CHARS};
use sain_types::Action;

use crate::config::SainConfig;

/// Arguments of `sain play`.
#[derive(Debug, Args)]
pub struct PlayArgs {
    /// Episode file.
    #[arg(long, default_value = "out/episodes.jsonl.gz")]
    pub episodes: PathBuf,
    /// Episode index or id.
    #[arg(long, default_value = "0")]
    pub episode: String,
    /// Actions separated by ';' : forward|f, left|l, right|r, stop|s, "ask: <question>";
    /// a count repeats an action: "f*4". Example: "ask: What does it look like?; l*3; f*8; stop".
    #[arg(long, conflicts_with = "script")]
    pub actions: Option<String>,
    /// A file with one action per line (same syntax; '#' starts a comment).
    #[arg(long)]
    pub script: Option<PathBuf>,
}

/// The largest action script read, bytes (MAX_SCRIPT_BYTES).
pub const MAX_SCRIPT_BYTES: u64 = 1 << 20;

/// Parses the action list syntax of `sain play`.
pub fn parse_actions(text: &str) -> Result<Vec<Action>> {
    let mut actions = Vec::new();
    for (i, raw) in text.split([';', '\n']).enumerate() {
        let item = raw.split('#').next().unwrap_or("").trim();
        if item.is_empty() {
            continue;
        }
        if item.to_ascii_lowercase().starts_with("ask") && !item.starts_with("ask:") {
            bail!(
                "action {}: {item:?}: write a question as `ask: <question>` (with the colon)",
                i + 1
            );
        }
        if let Some(q) = item.strip_prefix("ask:") {
            let q = q.trim();
            if q.is_empty() {
                bail!("action {}: `ask:` needs a question", i + 1);
            }
            let chars = q.chars().count();
            if chars > MAX_QUESTION_CHARS {
                bail!(
                    "action {}: the question is {chars} characters, more than MAX_QUESTION_CHARS ({MAX_QUESTION_CHARS})",
                    i + 1
                );
            }
            actions.push(Action::Ask {
                question: q.to_string(),
            });
            continue;
        }
        let (name, count) = match item.split_once('*') {
            Some((n, c)) => {
                let c: usize = c
                    .trim()
                    .parse()
                    .with_context(|| format!("action {}: bad repeat count in {item:?}", i + 1))?;
                (n.trim(), c)
            }
            None => (item, 1),
        };
        let action = match name.to_ascii_lowercase().as_str() {
            "f" | "forward" | "move_forward" => Action::Forward,
            "l" | "left" | "turn_left" => Action::TurnLeft,
            "r" | "right" | "turn_right" => Action::TurnRight,
            "s" | "stop" => Action::Stop,
            other => bail!(
                "action {}: unknown action {other:?} (use forward|f, left|l, right|r, stop|s, ask: <question>)",
                i + 1
            ),
        };
        actions.extend(std::iter::repeat_n(action, count));
    }
    Ok(actions)
}

/// Runs `sain play`.
pub fn run(args: &PlayArgs, config: &SainConfig) -> Result<()> {
    let text = match (&args.actions, &args.script) {
        (Some(a), None) => a.clone(),
        (None, Some(p)) => {
            crate::config::read_bounded_text(p, MAX_SCRIPT_BYTES, "MAX_SCRIPT_BYTES")
                .context("cannot read the action script")?
        }
        _ => bail!("give the actions with --actions \"...\" or --script FILE"),
    };
    let actions = parse_actions(&text)?;
    let episode = super::pick_episode(&args.episodes, &args.episode)?;
    let mut world = EpisodeWorld::new(&episode, &config.world)?;
    world.reset();
    outln!("episode {}: {}", episode.episode_id, episode.instruction);
    for action in &actions {
        if world.is_done() {
            outln!("(episode ended; the remaining actions are ignored)");
            break;
        }
        let outcome = world.step(action)?;
        if let Action::Ask { question } = action {
            let kind = world
                .log()
                .dialogue
                .last()
                .and_then(|t| t.kind)
                .map(|k| k.name())
                .unwrap_or("refused");
            outln!("Q ({kind}): {question}");
            outln!("A: {}", outcome.observation.answer.unwrap_or_default());
        }
    }
    let metrics = sain_eval::outcome::score_log(
        &episode.episode_id,
        world.log(),
        &sain_eval::SuccessConfig::default(),
    )?;
    outln!("{}", serde_json::to_string_pretty(&metrics)?);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_action_syntax() {
        let a = parse_actions("ask: Where should I go, then?; l*2; f; stop").unwrap();
        assert_eq!(a.len(), 5);
        assert_eq!(
            a[0],
            Action::Ask {
                question: "Where should I go, then?".into()
            }
        );
        assert_eq!(a[1], Action::TurnLeft);
        assert_eq!(a[2], Action::TurnLeft);
        assert_eq!(a[3], Action::Forward);
        assert_eq!(a[4], Action::Stop);
        assert!(parse_actions("jump")
            .unwrap_err()
            .to_string()
            .contains("jump"));
        assert!(parse_actions("f*x").is_err());
        assert!(parse_actions("ask:").is_err());
        let msg = parse_actions("ask What is it?").unwrap_err().to_string();
        assert!(msg.contains("ask: <question>"), "{msg}");
        assert!(parse_actions(&format!("ask: {}", "x".repeat(MAX_QUESTION_CHARS + 1))).is_err());
    }
}
