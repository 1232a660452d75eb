//! The action list syntax of `sain play` and `sain frames`: actions separated by `;` or new
//! lines, `forward|f`, `left|l`, `right|r`, `stop|s`, `ask: <question>`, a count repeating
//! an action (`f*4`), `#` starting a comment.

use sain_sim::world::MAX_QUESTION_CHARS;
use sain_types::Action;
use thiserror::Error;

/// An action list that does not parse; the message names the action (from 1).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("{0}")]
pub struct ActionScriptError(pub String);

/// The moves (questions left out) of an optional action list, for tools that walk an episode
/// (`sain frames`, `sain bag export`); `None` stays `None`.
pub fn parse_moves(text: Option<&str>) -> Result<Option<Vec<Action>>, ActionScriptError> {
    text.map(|t| {
        parse_actions(t).map(|actions| {
            actions
                .into_iter()
                .filter(Action::is_counted_step)
                .collect()
        })
    })
    .transpose()
}

/// Parses the action list syntax of `sain play`.
pub fn parse_actions(text: &str) -> Result<Vec<Action>, ActionScriptError> {
    let mut actions = Vec::new();
    for (i, raw) in text.split([';', '\n']).enumerate() {
        let item = raw.split('#').next().unwrap_or("").trim();
        if item.is_empty() {
            continue;
        }
        if item.to_ascii_lowercase().starts_with("ask") && !item.starts_with("ask:") {
            return Err(ActionScriptError(format!(
                "action {}: {item:?}: write a question as `ask: <question>` (with the colon)",
                i + 1
            )));
        }
        if let Some(q) = item.strip_prefix("ask:") {
            let q = q.trim();
            if q.is_empty() {
                return Err(ActionScriptError(format!(
                    "action {}: `ask:` needs a question",
                    i + 1
                )));
            }
            let chars = q.chars().count();
            if chars > MAX_QUESTION_CHARS {
                return Err(ActionScriptError(format!(
                    "action {}: the question is {chars} characters, more than MAX_QUESTION_CHARS ({MAX_QUESTION_CHARS})",
                    i + 1
                )));
            }
            actions.push(Action::Ask {
                question: q.to_string(),
            });
            continue;
        }
        let (name, count) = match item.split_once('*') {
            Some((n, c)) => {
                let c: usize = c.trim().parse().map_err(|e| {
                    ActionScriptError(format!(
                        "action {}: bad repeat count in {item:?}: {e}",
                        i + 1
                    ))
                })?;
                (n.trim(), c)
            }
            None => (item, 1),
        };
        let action = match name.to_ascii_lowercase().as_str() {
            "f" | "forward" | "move_forward" => Action::Forward,
            "l" | "left" | "turn_left" => Action::TurnLeft,
            "r" | "right" | "turn_right" => Action::TurnRight,
            "s" | "stop" => Action::Stop,
            other => {
                return Err(ActionScriptError(format!(
                    "action {}: unknown action {other:?} (use forward|f, left|l, right|r, stop|s, ask: <question>)",
                    i + 1
                )))
            }
        };
        actions.extend(std::iter::repeat_n(action, count));
    }
    Ok(actions)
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
