//! Reading JSON answers out of model text.
//!
//! With `response_format` the answer is JSON already; without it (or when a server
//! ignores the flag) models wrap JSON in prose or Markdown fences, or open with a
//! `<think>...</think>` block. [`parse_json_answer`] tries the whole text, then every
//! balanced `{...}` object in order, and takes the first that has the expected shape.

use serde::de::DeserializeOwned;

use super::error::HttpError;

/// The text after a leading `<think>...</think>` block (or the whole text without one).
pub fn strip_reasoning(text: &str) -> &str {
    let trimmed = text.trim_start();
    if let Some(rest) = trimmed.strip_prefix("<think>") {
        if let Some(end) = rest.find("</think>") {
            return rest
                .get(end + "</think>".len()..)
                .unwrap_or_default()
                .trim();
        }
    }
    text.trim()
}

/// At most this many opening braces are tried as the start of an object, so that a
/// hostile or runaway answer cannot make the scan quadratic.
pub const MAX_OBJECT_STARTS: usize = 64;

/// Only the first this many bytes of an answer are scanned for objects.
pub const MAX_SCAN_BYTES: usize = 1 << 20;

/// The balanced `{...}` spans of `text`, in order of their opening brace (strings and
/// escapes inside them respected), trying at most [`MAX_OBJECT_STARTS`] braces within the
/// first [`MAX_SCAN_BYTES`] bytes.
pub fn json_object_spans(text: &str) -> Vec<&str> {
    let mut end = text.len().min(MAX_SCAN_BYTES);
    while end > 0 && !text.is_char_boundary(end) {
        end -= 1;
    }
    let text = text.get(..end).unwrap_or_default();
    let bytes = text.as_bytes();
    let mut spans = Vec::new();
    for (start, _) in text.match_indices('{').take(MAX_OBJECT_STARTS) {
        let mut depth = 0usize;
        let mut in_string = false;
        let mut escaped = false;
        for (offset, &byte) in bytes.get(start..).unwrap_or_default().iter().enumerate() {
            if in_string {
                match byte {
                    _ if escaped => escaped = false,
                    b'\\' => escaped = true,
                    b'"' => in_string = false,
                    _ => {}
                }
                continue;
            }
            match byte {
                b'"' => in_string = true,
                b'{' => depth += 1,
                b'}' => {
                    depth = depth.saturating_sub(1);
                    if depth == 0 {
                        if let Some(span) = text.get(start..=start + offset) {
                            spans.push(span);
                        }
                        break;
                    }
                }
                _ => {}
            }
        }
    }
    spans
}

/// The first JSON object in `text` that parses as a JSON value.
pub fn first_json_object(text: &str) -> Option<&str> {
    json_object_spans(text)
        .into_iter()
        .find(|span| serde_json::from_str::<serde_json::Value>(span).is_ok())
}

/// Parses `text` as `T`: the whole text (after a `<think>` block), else the first
/// embedded JSON object that deserialises as `T`. `what` names the expected answer in
/// the [`HttpError::Unparseable`] error.
pub fn parse_json_answer<T: DeserializeOwned>(text: &str, what: &str) -> Result<T, HttpError> {
    let body = strip_reasoning(text);
    if let Ok(value) = serde_json::from_str::<T>(body) {
        return Ok(value);
    }
    json_object_spans(body)
        .into_iter()
        .find_map(|span| serde_json::from_str::<T>(span).ok())
        .ok_or_else(|| HttpError::unparseable(what, text))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Deserialize, PartialEq)]
    struct Pick {
        path_id: u32,
    }

    #[test]
    fn finds_json_inside_prose_and_fences() {
        let text =
            "Sure! Here you go:\n```json\n{\"path_id\": 3, \"note\": \"a } in a string\"}\n```";
        assert_eq!(
            parse_json_answer::<Pick>(text, "a path id").unwrap(),
            Pick { path_id: 3 }
        );
        assert_eq!(
            first_json_object(text),
            Some("{\"path_id\": 3, \"note\": \"a } in a string\"}")
        );
    }

    #[test]
    fn skips_objects_of_the_wrong_shape_and_think_blocks() {
        let text = "<think>maybe {\"path_id\": \"x\"}</think> {\"other\": 1} then {\"path_id\": 7}";
        assert_eq!(
            parse_json_answer::<Pick>(text, "a path id").unwrap(),
            Pick { path_id: 7 }
        );
        assert_eq!(strip_reasoning("<think>a</think>\n b "), "b");
        assert_eq!(
            strip_reasoning("<think>never closed"),
            "<think>never closed"
        );
    }

    #[test]
    fn nested_objects_are_spanned_whole() {
        let spans = json_object_spans("x {\"a\": {\"b\": 1}} y");
        assert_eq!(spans, vec!["{\"a\": {\"b\": 1}}", "{\"b\": 1}"]);
    }

    #[test]
    fn a_runaway_answer_is_scanned_in_bounded_time() {
        let text = "{".repeat(200_000);
        let started = std::time::Instant::now();
        assert!(json_object_spans(&text).is_empty());
        assert!(started.elapsed() < std::time::Duration::from_secs(1));
    }

    #[test]
    fn no_object_is_unparseable() {
        let error =
            parse_json_answer::<Pick>("path two, I think {unbalanced", "a path id").unwrap_err();
        assert!(matches!(error, HttpError::Unparseable { .. }));
    }
}
