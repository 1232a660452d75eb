//! Property tests with large generated inputs for the parsers that read text from outside:
//! the built-in answer parser (`answer_to_facts`) and the HTTP response parsers. Each must
//! return a value or a typed error, never panic, within a bounded number of cases.
//!
//! The answer parser is linear in the answer's length (its benchmark measures it), so it is
//! also fed answers of up to about a megabyte here.

use proptest::prelude::*;
use sain_models::http::detectors::{decode_sam_mask, parse_grounding_dino};
use sain_models::http::json_extract::{
    first_json_object, json_object_spans, parse_json_answer, strip_reasoning,
};
use sain_models::http::logprobs::{classify_answer_token, normalise_answer_token};
use sain_models::http::openai::parse_chat_response;
use sain_models::{AnswerToFactsRequest, BuiltinLanguage, Language};
use serde_json::{json, Value};

/// Text made of answer-like words, braces and noise, `repeat` times over.
fn texty(max_repeat: usize) -> impl Strategy<Value = String> {
    (
        prop::collection::vec(
            prop_oneof![
                Just("the".to_string()),
                Just("white".to_string()),
                Just("chair".to_string()),
                Just("next to the bed".to_string()),
                Just("not".to_string()),
                Just("{".to_string()),
                Just("}".to_string()),
                Just("\"".to_string()),
                Just("<think>".to_string()),
                Just("</think>".to_string()),
                Just(",".to_string()),
                Just(".".to_string()),
                "\\PC{0,12}",
            ],
            0..40,
        ),
        1..=max_repeat,
    )
        .prop_map(|(words, repeat)| words.join(" ").repeat(repeat))
}

/// An arbitrary JSON value of bounded depth and size.
fn json_value() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        any::<f64>().prop_map(|f| json!(f)),
        any::<i64>().prop_map(|i| json!(i)),
        "\\PC{0,20}".prop_map(Value::String),
    ];
    leaf.prop_recursive(4, 64, 8, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..8).prop_map(Value::Array),
            prop::collection::btree_map(
                prop_oneof![
                    Just("choices".to_string()),
                    Just("message".to_string()),
                    Just("content".to_string()),
                    Just("logprobs".to_string()),
                    Just("boxes".to_string()),
                    Just("scores".to_string()),
                    Just("labels".to_string()),
                    Just("usage".to_string()),
                    "[a-z_]{1,8}",
                ],
                inner,
                0..6
            )
            .prop_map(|m| Value::Object(m.into_iter().collect())),
        ]
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn the_answer_parser_never_panics(answer in texty(8), question in proptest::option::of("\\PC{0,40}")) {
        let language = BuiltinLanguage::new();
        let request = AnswerToFactsRequest { answer, question, category: Some("chair".into()) };
        let _ = language.answer_to_facts(&request);
    }

    #[test]
    fn json_extraction_never_panics(text in texty(200)) {
        let stripped = strip_reasoning(&text);
        prop_assert!(text.contains(stripped) || stripped.is_empty());
        for span in json_object_spans(&text) {
            prop_assert!(span.starts_with('{') && span.ends_with('}'), "span {span:?}");
        }
        let _ = first_json_object(&text);
        let _ = parse_json_answer::<Value>(&text, "fuzz");
    }

    #[test]
    fn chat_responses_never_panic(body in json_value(), want in any::<bool>()) {
        let _ = parse_chat_response("http://fuzz", &body, want);
        let wrapped = json!({ "choices": [ { "message": { "content": body.clone() }, "logprobs": body } ] });
        let _ = parse_chat_response("http://fuzz", &wrapped, want);
    }

    #[test]
    fn detector_answers_never_panic(body in json_value(), w in 0u32..4096, h in 0u32..4096, mask in "\\PC{0,400}") {
        let _ = parse_grounding_dino(&body, w, h);
        let _ = decode_sam_mask(&mask, w.min(256), h.min(256));
    }

    #[test]
    fn logprob_tokens_never_panic(token in "\\PC{0,64}") {
        let _ = classify_answer_token(&token);
        let _ = normalise_answer_token(&token);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 8, ..ProptestConfig::default() })]

    #[test]
    fn the_answer_parser_never_panics_on_answers_up_to_a_megabyte(
        piece in texty(8),
        copies in 1usize..400,
    ) {
        let answer = piece.repeat(copies);
        let language = BuiltinLanguage::new();
        let request = AnswerToFactsRequest { answer, question: None, category: None };
        let _ = language.answer_to_facts(&request);
    }
}
