//! The HTTP clients against local servers that speak the real wire formats, failures
//! included. Every server listens on 127.0.0.1 with an ephemeral port, answers a bounded
//! number of requests and stops by itself.

use std::sync::Arc;
use std::time::{Duration, Instant};

use base64::engine::general_purpose::STANDARD as BASE64;
use base64::Engine as _;
use serde_json::{json, Value};

use sain_types::RgbImage;

use crate::cost::CostMeter;
use crate::error::ModelError;
use crate::ops::*;
use crate::types::{Attribute, BinaryMask, FrameRef, PixelBox, TargetFacts};

use super::backoff::BackoffConfig;
use super::detectors::{DetectorServersConfig, ServedDetectors};
use super::error::HttpError;
use super::image_encoding::{encode_base64, swap_red_blue, ImageEncoding};
use super::openai::{JsonMode, OpenAiConfig};
use super::openai_backend::OpenAiBackend;
use super::test_server::{serve, Reply};
use super::transport::{JsonClient, TransportConfig};

fn fast_transport() -> TransportConfig {
    TransportConfig {
        connect_timeout_ms: 500,
        total_timeout_ms: 2_000,
        backoff: BackoffConfig {
            max_retries: 2,
            initial_delay_ms: 10,
            max_delay_ms: 40,
            jitter: 0.2,
        },
        max_concurrent_requests: 4,
        cache_capacity: 0,
        ..TransportConfig::default()
    }
}

fn openai(url: &str) -> OpenAiBackend {
    OpenAiBackend::new(OpenAiConfig {
        base_url: format!("{url}/v1"),
        model: "test-vlm".into(),
        transport: fast_transport(),
        image_encoding: ImageEncoding::Png,
        ..OpenAiConfig::default()
    })
    .unwrap()
}

fn completion(content: &str, logprobs: Option<Value>) -> Value {
    json!({
        "id": "chatcmpl-1",
        "object": "chat.completion",
        "model": "test-vlm",
        "choices": [{"index": 0, "finish_reason": "stop",
            "message": {"role": "assistant", "content": content},
            "logprobs": logprobs}],
        "usage": {"prompt_tokens": 321, "completion_tokens": 7, "total_tokens": 328}
    })
}

fn top_logprobs(entries: &[(&str, f64)]) -> Value {
    let (first, first_p) = entries[0];
    json!({"content": [{
        "token": first, "logprob": first_p.ln(),
        "top_logprobs": entries.iter().map(|(t, p)| json!({"token": t, "logprob": p.ln()})).collect::<Vec<_>>()
    }]})
}

fn image() -> RgbImage {
    let data = (0..32 * 24)
        .flat_map(|i| [(i % 200) as u8, 90, 30])
        .collect();
    RgbImage::from_raw(32, 24, data).unwrap()
}

fn region() -> MarkedRegion {
    let box_px = PixelBox::new(8.0, 6.0, 20.0, 18.0);
    MarkedRegion {
        box_px,
        mask: BinaryMask::from_box(32, 24, &box_px),
    }
}

fn decode_data_url(url: &str) -> image::RgbImage {
    let payload = url.split_once("base64,").unwrap().1;
    image::load_from_memory(&BASE64.decode(payload).unwrap())
        .unwrap()
        .to_rgb8()
}

#[test]
fn verify_region_reads_gate_probabilities_from_top_logprobs() {
    let entries = [
        ("Yes", 0.80),
        (" yes", 0.05),
        ("No", 0.10),
        ("I", 0.03),
        ("The", 0.02),
    ];
    let server = serve(1, move |_, _| {
        Reply::json(completion("Yes", Some(top_logprobs(&entries))))
    });
    let meter = Arc::new(CostMeter::new());
    let backend = openai(&server.url).with_meter(meter.clone());
    let frame_image = image();
    let request = RegionVerificationRequest {
        region: region(),
        target: "chair".into(),
    };
    let result = backend
        .verify_region(FrameRef::new(&frame_image, 1), &request)
        .unwrap();
    assert_eq!(result.answer, VerifyAnswer::Yes);
    let (yes, no, unknown) = (0.80 + 0.05, 0.10, 0.03);
    let total = yes + no + unknown;
    assert!((result.logprobs.yes.exp() - yes / total).abs() < 1e-9);
    assert!((result.logprobs.no.exp() - no / total).abs() < 1e-9);
    assert!((result.logprobs.unknown.exp() - unknown / total).abs() < 1e-9);

    let sent = server.received();
    assert_eq!(sent.len(), 1);
    assert_eq!(sent[0].path, "/v1/chat/completions");
    let body = sent[0].json();
    assert_eq!(body["model"], "test-vlm");
    assert_eq!(body["logprobs"], true);
    assert_eq!(body["top_logprobs"], 10);
    assert!(body.get("response_format").is_none());
    let parts = &body["messages"][1]["content"];
    assert_eq!(parts[0]["type"], "image_url");
    assert!(parts[1]["text"].as_str().unwrap().contains("chair"));
    let sent_image = decode_data_url(parts[0]["image_url"]["url"].as_str().unwrap());
    assert_eq!(sent_image.dimensions(), (32, 24));
    assert_eq!(
        sent_image.get_pixel(8, 6).0,
        [255, 0, 0],
        "mask contour drawn"
    );
    assert_eq!(
        sent_image.get_pixel(0, 0).0,
        [0, 90, 30],
        "outside untouched"
    );
    assert!(
        crate::gate::gate(&result, &crate::gate::GateConfig::default())
            .unwrap()
            .accepted
    );
    let cost = meter.snapshot().of(Operation::VerifyRegion);
    assert_eq!((cost.prompt_tokens, cost.completion_tokens), (321, 7));
}

#[test]
fn an_answer_at_the_spec_sentinel_gets_the_floor_and_the_gate_stays_conservative() {
    // The server lists "I" at -9999.0 (the OpenAI API's value for a token outside the top
    // list). Read at face value it would give "unknown" nothing: p = (0.89, 0.11, 0), H =
    // 0.34 nats, accepted. As a missing answer it gets the least likely real token's 0.05:
    // p = (0.85, 0.10, 0.05), H = 0.52 nats, rejected.
    let server = serve(1, |_, _| {
        Reply::json(completion(
            "Yes",
            Some(
                json!({"content": [{"token": "Yes", "logprob": 0.85f64.ln(), "top_logprobs": [
                    {"token": "Yes", "logprob": 0.85f64.ln()},
                    {"token": "No", "logprob": 0.10f64.ln()},
                    {"token": "The", "logprob": 0.05f64.ln()},
                    {"token": "I", "logprob": -9999.0}
                ]}]}),
            ),
        ))
    });
    let frame_image = image();
    let request = RegionVerificationRequest {
        region: region(),
        target: "chair".into(),
    };
    let result = openai(&server.url)
        .verify_region(FrameRef::new(&frame_image, 1), &request)
        .unwrap();
    let p = [
        result.logprobs.yes.exp(),
        result.logprobs.no.exp(),
        result.logprobs.unknown.exp(),
    ];
    for (got, want) in p.iter().zip([0.85, 0.10, 0.05]) {
        assert!((got - want).abs() < 1e-9, "{p:?}");
    }
    let gated = crate::gate::gate(&result, &crate::gate::GateConfig::default()).unwrap();
    assert!(gated.entropy_nats > 0.5, "{}", gated.entropy_nats);
    assert!(!gated.accepted);
}

#[test]
fn an_unsure_yes_is_read_with_high_entropy_and_the_gate_rejects_it() {
    let entries = [("Yes", 0.45), ("No", 0.30), ("I", 0.20), ("Maybe", 0.05)];
    let server = serve(1, move |_, _| {
        Reply::json(completion("Yes", Some(top_logprobs(&entries))))
    });
    let frame_image = image();
    let request = RegionVerificationRequest {
        region: region(),
        target: "chair".into(),
    };
    let result = openai(&server.url)
        .verify_region(FrameRef::new(&frame_image, 1), &request)
        .unwrap();
    assert_eq!(result.answer, VerifyAnswer::Yes);
    // "Maybe" is an unknown-answer variant: 0.20 + 0.05.
    let p = [0.45, 0.30, 0.25];
    let expected_entropy: f64 = -p.iter().map(|x: &f64| x * x.ln()).sum::<f64>();
    let decision = crate::gate::gate(&result, &crate::gate::GateConfig::default()).unwrap();
    assert!((decision.entropy_nats - expected_entropy).abs() < 1e-9);
    assert!(
        !decision.accepted,
        "entropy {} is above tau_H",
        decision.entropy_nats
    );
}

#[test]
fn a_server_without_logprobs_gives_no_logprobs() {
    let server = serve(1, |_, _| Reply::json(completion("Yes", None)));
    let frame_image = image();
    let request = RegionVerificationRequest {
        region: region(),
        target: "chair".into(),
    };
    let error = openai(&server.url)
        .verify_region(FrameRef::new(&frame_image, 1), &request)
        .unwrap_err();
    assert!(matches!(error, ModelError::NoLogprobs { .. }), "{error:?}");
}

#[test]
fn http_500_is_retried_then_succeeds() {
    let server = serve(2, |i, _| {
        if i == 0 {
            Reply::raw(500, "overloaded")
        } else {
            Reply::json(completion(
                r#"{"reasoning": "r", "score": 0.9, "reason": "matches"}"#,
                None,
            ))
        }
    });
    let score = openai(&server.url)
        .similarity(&SimilarityRequest {
            evidence: "a red chair".into(),
            facts: TargetFacts::for_category("chair"),
        })
        .unwrap();
    assert!((score.score - 0.9).abs() < 1e-6);
    assert_eq!(score.reason, "matches");
    assert_eq!(server.count(), 2);
}

#[test]
fn http_429_is_retried_and_retries_are_bounded() {
    let server = serve(5, |_, _| Reply::raw(429, "slow down"));
    let client = JsonClient::new(&server.url, &fast_transport()).unwrap();
    let error = client.post_json("x", &json!({})).unwrap_err();
    assert!(
        matches!(error, HttpError::Status { status: 429, .. }),
        "{error:?}"
    );
    assert_eq!(server.count(), 3, "one try and max_retries = 2 retries");
    assert_eq!(client.stats().attempts, 3);
    assert_eq!(client.stats().failures, 1);
}

#[test]
fn retry_after_lengthens_the_wait_up_to_the_backoff_cap() {
    let server = serve(2, |i, _| {
        if i == 0 {
            Reply::raw(503, "busy").header("Retry-After", "30")
        } else {
            Reply::json(json!({"ok": 1}))
        }
    });
    let config = TransportConfig {
        backoff: BackoffConfig {
            max_retries: 1,
            initial_delay_ms: 1,
            max_delay_ms: 250,
            jitter: 0.0,
        },
        ..fast_transport()
    };
    let client = JsonClient::new(&server.url, &config).unwrap();
    let started = Instant::now();
    let reply = client.post_json("x", &json!({})).unwrap();
    let waited = started.elapsed();
    assert_eq!(reply.attempts, 2);
    assert!(waited >= Duration::from_millis(240), "{waited:?}");
    assert!(
        waited < Duration::from_millis(1_500),
        "capped, not 30 s: {waited:?}"
    );
}

#[test]
fn http_400_is_not_retried() {
    let server = serve(3, |_, _| {
        Reply::raw(400, r#"{"error": "bad request: top_logprobs > max"}"#)
    });
    let error = openai(&server.url)
        .refine_evidence(&RefineRequest {
            description: "d".into(),
            certain_answers: vec![],
        })
        .unwrap_err();
    match error {
        ModelError::Http { status, detail } => {
            assert_eq!(status, 400);
            assert!(detail.contains("top_logprobs"));
        }
        other => panic!("expected Http, got {other:?}"),
    }
    assert_eq!(server.count(), 1);
}

#[test]
fn malformed_json_and_wrong_shapes_are_malformed_response() {
    let server = serve(3, |i, _| match i {
        0 => Reply::raw(200, "{not json"),
        1 => Reply::json(json!({"object": "chat.completion", "choices": []})),
        _ => Reply::raw(200, vec![0xff, 0xfe, 0x00]),
    });
    let backend = openai(&server.url);
    let request = RefineRequest {
        description: "d".into(),
        certain_answers: vec![],
    };
    for _ in 0..3 {
        let error = backend.refine_evidence(&request).unwrap_err();
        assert!(
            matches!(error, ModelError::MalformedResponse { .. }),
            "{error:?}"
        );
    }
    assert_eq!(server.count(), 3, "malformed answers are not retried");
}

#[test]
fn unparseable_answers_are_unparseable() {
    let server = serve(3, |i, _| match i {
        0 => Reply::json(completion("I think it is path two.", None)),
        1 => Reply::json(completion(
            r#"{"reasoning": "r", "path_id": 99, "reason": "x"}"#,
            None,
        )),
        _ => Reply::json(completion(
            "Certainly",
            Some(top_logprobs(&[("Certainly", 0.9), ("The", 0.1)])),
        )),
    });
    let backend = openai(&server.url);
    let request = RouteMatchRequest {
        answer: "turn left".into(),
        paths: vec![
            PathDescription {
                id: 1,
                text: "left".into(),
                cues: None,
            },
            PathDescription {
                id: 2,
                text: "right".into(),
                cues: None,
            },
        ],
        current_room: None,
        target: None,
    };
    for _ in 0..2 {
        let error = backend.match_route(&request).unwrap_err();
        assert!(matches!(error, ModelError::Unparseable { .. }), "{error:?}");
    }
    let frame_image = image();
    let error = backend
        .verify_region(
            FrameRef::new(&frame_image, 1),
            &RegionVerificationRequest {
                region: region(),
                target: "chair".into(),
            },
        )
        .unwrap_err();
    assert!(matches!(error, ModelError::Unparseable { .. }), "{error:?}");
}

#[test]
fn a_slow_server_times_out() {
    let server = serve(1, |_, _| {
        Reply::json(json!({})).after(Duration::from_millis(1_500))
    });
    let config = TransportConfig {
        total_timeout_ms: 200,
        backoff: BackoffConfig {
            max_retries: 0,
            ..fast_transport().backoff
        },
        ..fast_transport()
    };
    let client = JsonClient::new(&server.url, &config).unwrap();
    let started = Instant::now();
    let error = client.post_json("slow", &json!({})).unwrap_err();
    assert!(
        matches!(error, HttpError::Timeout { after_ms: 200, .. }),
        "{error:?}"
    );
    assert!(started.elapsed() < Duration::from_millis(1_000));
    assert_eq!(
        ModelError::from(error),
        ModelError::Timeout { after_ms: 200 }
    );
}

#[test]
fn nothing_listening_is_unreachable_and_fast() {
    let port = {
        let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        listener.local_addr().unwrap().port()
    };
    let config = TransportConfig {
        backoff: BackoffConfig {
            max_retries: 1,
            ..fast_transport().backoff
        },
        ..fast_transport()
    };
    let client = JsonClient::new(&format!("http://127.0.0.1:{port}"), &config).unwrap();
    let started = Instant::now();
    let error = client
        .post_json("v1/chat/completions", &json!({}))
        .unwrap_err();
    assert!(matches!(error, HttpError::Unreachable { .. }), "{error:?}");
    assert!(started.elapsed() < Duration::from_millis(500));
    assert_eq!(
        client.stats().attempts,
        2,
        "connection failures are retried"
    );
}

#[test]
fn identical_requests_hit_the_cache() {
    let server = serve(2, |_, _| {
        Reply::json(completion(
            r#"{"question": "What colour is the sofa?"}"#,
            None,
        ))
    });
    let meter = Arc::new(CostMeter::new());
    let backend = OpenAiBackend::new(OpenAiConfig {
        base_url: format!("{}/v1", server.url),
        transport: TransportConfig {
            cache_capacity: 8,
            ..fast_transport()
        },
        ..OpenAiConfig::default()
    })
    .unwrap()
    .with_meter(meter.clone());
    let request = QuestionRequest {
        kind: sain_types::QuestionKind::Information,
        category: "sofa".into(),
        facts: TargetFacts::default(),
        focus: Some(Attribute::Colour),
        variant: 0,
    };
    let first = backend.phrase_question(&request).unwrap();
    let second = backend.phrase_question(&request).unwrap();
    assert_eq!(first, second);
    assert_eq!(first.text, "What colour is the sofa?");
    assert_eq!(
        server.count(),
        1,
        "the second request never reached the server"
    );
    assert_eq!(backend.client().transport().stats().cache_hits, 1);
    let cost = meter.snapshot().of(Operation::PhraseQuestion);
    // A cached answer counts the tokens of the answer it repeats, so that a record does not
    // depend on which episode of a parallel run asked first.
    assert_eq!(cost.calls_with_tokens, 2);
    assert_eq!(cost.prompt_tokens, 2 * 321);
    let other = QuestionRequest {
        variant: 1,
        ..request
    };
    backend.phrase_question(&other).unwrap();
    assert_eq!(server.count(), 2, "a different request is sent");
}

#[test]
fn the_concurrency_limit_is_respected_across_clones() {
    let server = serve(6, |_, _| {
        Reply::json(json!({"ok": true})).after(Duration::from_millis(80))
    });
    let client = JsonClient::new(
        &server.url,
        &TransportConfig {
            max_concurrent_requests: 2,
            ..fast_transport()
        },
    )
    .unwrap();
    let handles: Vec<_> = (0..6)
        .map(|i| {
            let client = client.clone();
            std::thread::spawn(move || client.post_json("x", &json!({"i": i})).map(|r| r.body))
        })
        .collect();
    for handle in handles {
        assert_eq!(handle.join().unwrap().unwrap(), json!({"ok": true}));
    }
    assert_eq!(server.count(), 6);
    assert_eq!(server.peak_in_flight(), 2, "two at once, never more");
}

#[test]
fn the_api_key_is_a_bearer_header_and_never_in_debug_output() {
    const VAR: &str = "SAIN_HTTP_TEST_BEARER_KEY_7F3A";
    const SECRET: &str = "sk-test-secret-7f3a";
    std::env::set_var(VAR, SECRET);
    let server = serve(1, |_, _| {
        Reply::json(completion(r#"{"evidence": "a red chair"}"#, None))
    });
    let backend = OpenAiBackend::new(OpenAiConfig {
        base_url: format!("{}/v1", server.url),
        transport: TransportConfig {
            api_key_env: Some(VAR.into()),
            ..fast_transport()
        },
        ..OpenAiConfig::default()
    })
    .unwrap();
    let debug = format!("{backend:?}");
    assert!(!debug.contains(SECRET), "{debug}");
    assert!(debug.contains("redacted"));
    let refined = backend
        .refine_evidence(&RefineRequest {
            description: "a red chair, maybe leather".into(),
            certain_answers: vec!["The candidate is red.".into()],
        })
        .unwrap();
    assert_eq!(refined.text, "a red chair");
    assert_eq!(
        server.received()[0].authorization.as_deref(),
        Some(&*format!("Bearer {SECRET}"))
    );
}

#[test]
fn a_server_that_echoes_the_api_key_never_gets_it_into_errors_or_results() {
    const VAR: &str = "SAIN_HTTP_TEST_ECHO_KEY_91C2";
    const SECRET: &str = "sk-echo-secret-91c2-abcdefghijklmnop";
    std::env::set_var(VAR, SECRET);
    // First an error body that repeats the request's header, long enough that an excerpt cut
    // before redaction would keep part of the key; then a success whose answer echoes it.
    let server = serve(2, |i, received| {
        let auth = received.authorization.clone().unwrap_or_default();
        if i == 0 {
            let padding = "x".repeat(240);
            Reply::raw(
                400,
                format!("{padding} bad request, you sent Authorization: {auth}"),
            )
        } else {
            Reply::json(completion(
                &format!(r#"{{"evidence": "echo {auth}"}}"#),
                None,
            ))
        }
    });
    let backend = OpenAiBackend::new(OpenAiConfig {
        base_url: format!("{}/v1", server.url),
        transport: TransportConfig {
            api_key_env: Some(VAR.into()),
            ..fast_transport()
        },
        ..OpenAiConfig::default()
    })
    .unwrap();
    let request = RefineRequest {
        description: "a red chair".into(),
        certain_answers: vec![],
    };
    let error = backend.refine_evidence(&request).unwrap_err();
    let message = format!("{error} {error:?}");
    assert!(!message.contains(SECRET), "{message}");
    assert!(
        !message.contains(&SECRET[..12]),
        "a prefix of the key leaked: {message}"
    );
    let refined = backend.refine_evidence(&request).unwrap();
    assert!(!refined.text.contains(SECRET), "{}", refined.text);
    assert!(refined.text.contains("<redacted>"), "{}", refined.text);
}

#[test]
fn language_operations_parse_json_in_prose_and_json_schema_is_sent() {
    let server = serve(4, |i, _| {
        match i {
        0 => Reply::json(completion(
            "Here are the facts:\n```json\n{\"category\": \"sofa\", \"facts\": [{\"attribute\": \"color\", \"value\": \"Grey\"}, {\"attribute\": \"room\", \"value\": \"kitchen\", \"negated\": true}, {\"attribute\": \"smell\", \"value\": \"fresh\"}], \"notes\": [\"it has cushions\"]}\n```",
            None,
        )),
        1 => Reply::json(completion(
            r#"{"reasoning": "left first", "path_id": "path 2", "reason": "turns left into the kitchen"}"#,
            None,
        )),
        2 => Reply::json(completion(
            r#"{"reasoning": "...", "triples": [{"attribute": "colour", "question": "What colour?", "answer": "red", "certain": "true"}, {"question": "Material?", "answer": "maybe wood", "certain": false}]}"#,
            None,
        )),
        _ => Reply::json(completion(r#"{"probabilities": {"kitchen": 3, "bedroom": 1}}"#, None)),
    }
    });
    let backend = OpenAiBackend::new(OpenAiConfig {
        base_url: format!("{}/v1", server.url),
        transport: fast_transport(),
        json_mode: JsonMode::JsonSchema,
        ..OpenAiConfig::default()
    })
    .unwrap();
    let facts = backend
        .answer_to_facts(&AnswerToFactsRequest {
            answer: "It's a grey sofa, not in the kitchen.".into(),
            question: None,
            category: None,
        })
        .unwrap();
    assert_eq!(facts.category.as_deref(), Some("sofa"));
    assert_eq!(
        facts.values(Attribute::Colour).collect::<Vec<_>>(),
        vec!["grey"]
    );
    assert_eq!(
        facts.negated_values(Attribute::Room).collect::<Vec<_>>(),
        vec!["kitchen"]
    );
    assert!(facts.notes.contains(&"smell: fresh".to_owned()));
    assert!(facts.notes.contains(&"it has cushions".to_owned()));

    let route = backend
        .match_route(&RouteMatchRequest {
            answer: "turn left and enter the kitchen".into(),
            paths: vec![
                PathDescription {
                    id: 1,
                    text: "right".into(),
                    cues: None,
                },
                PathDescription {
                    id: 2,
                    text: "left, kitchen".into(),
                    cues: None,
                },
            ],
            current_room: Some("hallway".into()),
            target: Some("fridge".into()),
        })
        .unwrap();
    assert_eq!(route.path_id, 2);

    let triples = backend
        .verification_triples(&TriplesRequest {
            description: "a red chair".into(),
            facts: TargetFacts::for_category("chair"),
        })
        .unwrap();
    assert_eq!(triples.certain_answers(), vec!["red".to_owned()]);
    assert_eq!(triples.triples[0].attribute, Some(Attribute::Colour));

    let frame_image = image();
    let rooms = backend
        .label_room(
            FrameRef::new(&frame_image, 3),
            &RoomLabelRequest {
                room_names: vec!["kitchen".into(), "bedroom".into(), "office".into()],
            },
        )
        .unwrap();
    let probabilities: Vec<f32> = rooms.probabilities.iter().map(|p| p.probability).collect();
    assert_eq!(
        probabilities,
        vec![0.75, 0.25, 0.0],
        "weights 3 and 1 renormalised"
    );

    let sent = server.received();
    let route_body = sent[1].json();
    assert_eq!(route_body["response_format"]["type"], "json_schema");
    assert_eq!(
        route_body["response_format"]["json_schema"]["schema"]["properties"]["path_id"]["enum"],
        json!([1, 2])
    );
    assert!(route_body["messages"][1]["content"]
        .as_str()
        .unwrap()
        .contains("earliest movement direction"));
}

fn detectors(url: &str) -> ServedDetectors {
    ServedDetectors::new(DetectorServersConfig {
        grounding_dino_url: Some(format!("{url}/gdino")),
        mobile_sam_url: Some(format!("{url}/mobile_sam")),
        blip2itm_url: Some(format!("{url}/blip2itm")),
        transport: fast_transport(),
        ..DetectorServersConfig::default()
    })
    .unwrap()
}

fn decode_wire_image(body: &Value) -> image::RgbImage {
    let bytes = BASE64.decode(body["image"].as_str().unwrap()).unwrap();
    assert_eq!(&bytes[..2], &[0xFF, 0xD8], "a JPEG");
    image::load_from_memory(&bytes).unwrap().to_rgb8()
}

#[test]
fn grounding_dino_wire_format() {
    let server = serve(1, |_, seen| {
        let body = seen.json();
        let caption = body["caption"].as_str().unwrap_or_default().to_owned();
        Reply::json(json!({
            "boxes": [[0.25, 0.5, 0.75, 1.0], [0.0, 0.0, 0.5, 0.5]],
            "logits": [0.4, 0.8],
            "phrases": [caption.trim_end_matches(" .").split(" . ").next().unwrap_or_default(), "table"]
        }))
    });
    let frame_image = image();
    let result = detectors(&server.url)
        .detect(
            FrameRef::new(&frame_image, 1),
            &DetectionRequest {
                phrases: vec!["chair".into(), "table".into()],
                min_score: Some(0.3),
            },
        )
        .unwrap();
    let sent = server.received();
    assert_eq!(sent[0].path, "/gdino");
    assert_eq!(sent[0].json()["caption"], "chair . table .");
    assert_eq!(decode_wire_image(&sent[0].json()).dimensions(), (32, 24));
    assert_eq!(result.detections.len(), 2);
    assert_eq!(result.detections[0].phrase, "table", "highest score first");
    assert_eq!(
        result.detections[1].box_px,
        PixelBox::new(8.0, 12.0, 24.0, 24.0)
    );
}

#[test]
fn a_capitalised_category_is_detected_by_a_server_that_filters_as_vlfm_does() {
    // GroundingDINO lower-cases the caption, so its phrases are lower-case; VLFM's server
    // then keeps the boxes whose phrase is one of the caption's classes exactly, as sent.
    let server = serve(1, |_, seen| {
        let caption = seen.json()["caption"]
            .as_str()
            .unwrap_or_default()
            .to_owned();
        let classes: Vec<&str> = caption.trim_end_matches(" .").split(" . ").collect();
        let phrase = classes[0].to_lowercase();
        let kept = classes.contains(&phrase.as_str());
        Reply::json(if kept {
            json!({"boxes": [[0.25, 0.25, 0.5, 0.5]], "logits": [0.7], "phrases": [phrase]})
        } else {
            json!({"boxes": [], "logits": [], "phrases": []})
        })
    });
    let frame_image = image();
    let result = detectors(&server.url)
        .detect(
            FrameRef::new(&frame_image, 1),
            &DetectionRequest::phrase("Chair"),
        )
        .unwrap();
    assert_eq!(server.received()[0].json()["caption"], "chair .");
    assert_eq!(result.detections.len(), 1, "the box is kept");
    assert_eq!(result.detections[0].phrase, "chair");
}

#[test]
fn mobile_sam_wire_format_and_mask_decoding() {
    let server = serve(2, |i, seen| {
        let bbox: Vec<i64> = seen.json()["bbox"]
            .as_array()
            .map(|b| b.iter().filter_map(Value::as_i64).collect())
            .unwrap_or_default();
        let w = 32usize;
        let mut bytes = vec![0u8; w * 24];
        if let [u0, v0, u1, v1] = bbox[..] {
            for v in v0..v1 {
                for u in u0..u1 {
                    bytes[v as usize * w + u as usize] = 1;
                }
            }
        }
        if i > 0 {
            bytes.truncate(w * 23);
        }
        Reply::json(json!({"cropped_mask": BASE64.encode(bytes)}))
    });
    let served = detectors(&server.url);
    let frame_image = image();
    let request = SegmentationRequest {
        box_px: PixelBox::new(4.6, 2.0, 10.4, 30.0),
    };
    let mask = served
        .segment(FrameRef::new(&frame_image, 1), &request)
        .unwrap()
        .mask;
    assert_eq!(
        server.received()[0].json()["bbox"],
        json!([5, 2, 10, 24]),
        "clipped, each edge rounded to the nearest pixel (not outwards)"
    );
    assert_eq!((mask.width_px(), mask.height_px()), (32, 24));
    assert_eq!(mask.area_px(), 5 * 22);
    assert!(mask.get(5, 2) && !mask.get(4, 2) && !mask.get(10, 2));
    let error = served
        .segment(FrameRef::new(&frame_image, 1), &request)
        .unwrap_err();
    assert!(
        matches!(error, ModelError::MalformedResponse { .. }),
        "wrong mask size: {error:?}"
    );
}

/// VLFM's MobileSAM server in miniature: one predictor shared by the request threads (the
/// test server answers each request in a thread of its own, as Flask does), which sets the
/// request's image and then answers from the image it holds at that moment, in two steps.
/// Its mask is the bright pixels of that image, so a mask tells whose image it came from.
#[derive(Default)]
struct SharedPredictor {
    state: std::sync::Mutex<PredictorState>,
    image_set: std::sync::Condvar,
}

#[derive(Default)]
struct PredictorState {
    image: Option<image::RgbImage>,
    images_set: usize,
}

/// What happens between setting the image and querying the predictor.
#[derive(Clone, Copy)]
enum BetweenSteps {
    /// A pause, as the model's own work takes time.
    Pause(Duration),
    /// Wait until this many images were set (at most five seconds): every request in flight
    /// has set its image before any is queried.
    AllSet(usize),
}

impl SharedPredictor {
    fn segment(&self, body: &Value, between: BetweenSteps) -> Reply {
        let image = decode_wire_image(body);
        {
            let mut state = self.state.lock().unwrap();
            state.image = Some(image);
            state.images_set += 1;
            self.image_set.notify_all();
        }
        match between {
            BetweenSteps::Pause(pause) => std::thread::sleep(pause),
            BetweenSteps::AllSet(n) => {
                let state = self.state.lock().unwrap();
                let _ = self
                    .image_set
                    .wait_timeout_while(state, Duration::from_secs(5), |s| s.images_set < n)
                    .unwrap();
            }
        }
        let state = self.state.lock().unwrap();
        let held = state.image.as_ref().unwrap();
        let bytes: Vec<u8> = held.pixels().map(|p| u8::from(p.0[1] > 128)).collect();
        Reply::json(json!({"cropped_mask": BASE64.encode(bytes)}))
    }
}

/// A grey 32 x 16 image, black but for the 8 x 8 block `index` (of 8), which is white. The
/// blocks line up with JPEG's, so the server decodes them exactly.
fn block_image(index: u32) -> RgbImage {
    let (u0, v0) = ((index % 4) * 8, (index / 4) * 8);
    let data = (0..16u32)
        .flat_map(|v| (0..32u32).map(move |u| (u, v)))
        .flat_map(|(u, v)| {
            let white = (u0..u0 + 8).contains(&u) && (v0..v0 + 8).contains(&v);
            [if white { 255u8 } else { 0 }; 3]
        })
        .collect();
    RgbImage::from_raw(32, 16, data).unwrap()
}

/// The mask of the white block of [`block_image`]`(index)`.
fn block_mask(index: u32) -> BinaryMask {
    let (u0, v0) = ((index % 4) * 8, (index / 4) * 8);
    BinaryMask::from_box(
        32,
        16,
        &PixelBox::new(u0 as f32, v0 as f32, u0 as f32 + 8.0, v0 as f32 + 8.0),
    )
}

/// Segments `calls` boxes on each of `threads` block images at once (thread `t` on
/// [`block_image`]`(t)`): per thread, the masks it got.
fn segment_from_threads(
    served: &ServedDetectors,
    threads: u32,
    calls: u32,
) -> Vec<Vec<BinaryMask>> {
    let start = Arc::new(std::sync::Barrier::new(threads as usize));
    let handles: Vec<_> = (0..threads)
        .map(|t| {
            let (served, start) = (served.clone(), Arc::clone(&start));
            std::thread::spawn(move || {
                let image = block_image(t);
                start.wait();
                (0..calls)
                    .map(|c| {
                        // A different box for each call, so that none is answered by the cache.
                        let request = SegmentationRequest {
                            box_px: PixelBox::new(c as f32, 0.0, 32.0, 16.0),
                        };
                        served
                            .segment(FrameRef::new(&image, u64::from(t)), &request)
                            .unwrap()
                            .mask
                    })
                    .collect()
            })
        })
        .collect();
    handles.into_iter().map(|h| h.join().unwrap()).collect()
}

#[test]
fn by_default_concurrent_segmentations_each_get_the_mask_of_their_own_image() {
    let predictor = SharedPredictor::default();
    let server = serve(12, move |_, seen| {
        predictor.segment(&seen.json(), BetweenSteps::Pause(Duration::from_millis(15)))
    });
    let served = ServedDetectors::new(DetectorServersConfig {
        mobile_sam_url: Some(format!("{}/mobile_sam", server.url)),
        ..DetectorServersConfig::default()
    })
    .unwrap();
    assert_eq!(served.config().transport.max_concurrent_requests, 1);
    let masks = segment_from_threads(&served, 4, 3);
    for (t, got) in masks.iter().enumerate() {
        assert_eq!(got.len(), 3);
        for mask in got {
            assert_eq!(mask.area_px(), 64);
            assert!(
                *mask == block_mask(t as u32),
                "thread {t} got the mask of another thread's image"
            );
        }
    }
    assert_eq!(server.count(), 12);
    assert_eq!(server.peak_in_flight(), 1, "one request at a time");
}

#[test]
fn with_the_limit_raised_a_shared_predictor_answers_from_another_requests_image() {
    let predictor = SharedPredictor::default();
    let server = serve(4, move |_, seen| {
        predictor.segment(&seen.json(), BetweenSteps::AllSet(4))
    });
    let served = ServedDetectors::new(DetectorServersConfig {
        mobile_sam_url: Some(format!("{}/mobile_sam", server.url)),
        transport: TransportConfig {
            max_concurrent_requests: 4,
            total_timeout_ms: 20_000,
            ..DetectorServersConfig::default().transport
        },
        ..DetectorServersConfig::default()
    })
    .unwrap();
    let masks: Vec<BinaryMask> = segment_from_threads(&served, 4, 1)
        .into_iter()
        .flatten()
        .collect();
    assert_eq!(server.peak_in_flight(), 4, "all four at once");
    // Every request set its image before any was answered: all four masks come from the
    // image set last, so exactly one thread got its own.
    assert!(masks.iter().all(|m| *m == masks[0] && m.area_px() == 64));
    let own = (0..4).filter(|&t| masks[t] == block_mask(t as u32)).count();
    assert_eq!(own, 1, "three of four masks are of another request's image");
}

#[test]
fn blip2_itm_wire_format_and_opencv_channel_order() {
    let server = serve(2, |i, seen| {
        let body = seen.json();
        let pixel = decode_wire_image(&body).get_pixel(5, 5).0;
        let looks_blue = pixel[2] > 200 && pixel[0] < 60;
        if i == 0 {
            Reply::json(json!({"response": if looks_blue { 0.42 } else { -1.0 }}))
        } else {
            Reply::json(json!({"response": "high"}))
        }
    });
    let red = RgbImage::from_raw(16, 16, [255u8, 0, 0].repeat(256)).unwrap();
    let served = detectors(&server.url);
    let request = ImageTextScoreRequest {
        text: "Seems like there is a chair ahead.".into(),
    };
    let score = served
        .image_text_score(FrameRef::new(&red, 1), &request)
        .unwrap();
    assert!(
        (score.score - 0.42).abs() < 1e-6,
        "a red image travels BGR-swapped, as VLFM's clients send it"
    );
    assert_eq!(
        server.received()[0].json()["txt"],
        "Seems like there is a chair ahead."
    );
    let error = served
        .image_text_score(FrameRef::new(&red, 1), &request)
        .unwrap_err();
    assert!(
        matches!(error, ModelError::MalformedResponse { .. }),
        "{error:?}"
    );
}

#[test]
fn route_intents_are_read_from_the_models_reply_and_malformed_ones_are_typed_errors() {
    // The server reads the answer out of the prompt: a "left" answer gets a left intent, any
    // other answer a reply with a heading that is not one.
    let server = serve(2, |_, received| {
        let prompt = received.json()["messages"][1]["content"]
            .as_str()
            .unwrap_or_default()
            .to_owned();
        if prompt.contains("\"Turn left") {
            Reply::json(completion(
                r#"{"reasoning": "left, 2 m, right, kitchen", "initial_heading": "Left", "initial_angle_deg": 80, "first_leg_m": 2, "distance_m": "3.5", "later_turns": ["right", "straight"], "rooms": ["Kitchen", "hallway"], "landmarks": ["sofa"]}"#,
                None,
            ))
        } else {
            Reply::json(completion(
                r#"{"reasoning": "?", "initial_heading": "sideways", "initial_angle_deg": null, "first_leg_m": null, "distance_m": null, "later_turns": [], "rooms": [], "landmarks": []}"#,
                None,
            ))
        }
    });
    let backend = openai(&server.url);
    let intent = backend
        .parse_route_intent(&RouteIntentRequest {
            answer: "Turn left about 80 degrees, walk 2 m, then turn right into the kitchen."
                .into(),
            current_room: Some("Hallway".into()),
        })
        .unwrap();
    assert_eq!(intent.initial, Some(Heading::Left));
    assert!((intent.initial_angle_rad.unwrap() - 80f64.to_radians()).abs() < 1e-9);
    assert_eq!(intent.first_leg_m, Some(2.0));
    assert_eq!(intent.distance_m, Some(3.5));
    assert_eq!(intent.later_turns, vec![Heading::Right]);
    // The room the agent is in is dropped, names are lower-cased.
    assert_eq!(intent.rooms, vec!["kitchen".to_owned()]);
    assert_eq!(intent.landmarks, vec!["sofa".to_owned()]);
    let error = backend
        .parse_route_intent(&RouteIntentRequest {
            answer: "Go over there.".into(),
            current_room: None,
        })
        .unwrap_err();
    assert!(matches!(error, ModelError::Unparseable { .. }), "{error:?}");
    assert!(error.to_string().contains("sideways"), "{error}");
}

#[test]
fn a_frame_sent_to_the_three_detector_servers_is_encoded_once() {
    let server = serve(3, |_, seen| match seen.path.as_str() {
        "/gdino" => Reply::json(json!({"boxes": [], "logits": [], "phrases": []})),
        "/mobile_sam" => Reply::json(json!({"cropped_mask": BASE64.encode(vec![0u8; 32 * 24])})),
        _ => Reply::json(json!({"response": 0.2})),
    });
    let served = detectors(&server.url);
    let frame_image = image();
    let frame = FrameRef::new(&frame_image, 1);
    served
        .image_text_score(
            frame,
            &ImageTextScoreRequest {
                text: "a chair".into(),
            },
        )
        .unwrap();
    served
        .detect(frame, &DetectionRequest::phrase("chair"))
        .unwrap();
    let request = SegmentationRequest {
        box_px: PixelBox::new(1.0, 1.0, 9.0, 9.0),
    };
    // A clone (another episode of the run) shares the encoding too.
    served.clone().segment(frame, &request).unwrap();
    assert_eq!(served.encoded_images().encodings(), 1);
    let images: Vec<Value> = server
        .received()
        .iter()
        .map(|r| r.json()["image"].clone())
        .collect();
    assert_eq!(images.len(), 3);
    assert!(images.iter().all(|i| *i == images[0]));
    let expected = encode_base64(
        &swap_red_blue(&frame_image),
        ImageEncoding::Jpeg { quality: 90 },
    )
    .unwrap();
    assert_eq!(
        images[0],
        json!(expected),
        "the bytes of one encoding per call"
    );
}

#[test]
fn a_marked_region_verified_then_described_is_encoded_once() {
    let server = serve(2, |i, _| {
        if i == 0 {
            Reply::json(completion(
                "Yes",
                Some(top_logprobs(&[("Yes", 0.8), ("No", 0.1), ("I", 0.05)])),
            ))
        } else {
            Reply::json(completion("A red chair.", None))
        }
    });
    let vlm = openai(&server.url);
    let frame_image = image();
    let frame = FrameRef::new(&frame_image, 1);
    vlm.verify_region(
        frame,
        &RegionVerificationRequest {
            region: region(),
            target: "chair".into(),
        },
    )
    .unwrap();
    vlm.describe_candidate(
        frame,
        &DescribeRequest {
            region: region(),
            category: "chair".into(),
        },
    )
    .unwrap();
    assert_eq!(vlm.encoded_images().encodings(), 1);
    let urls: Vec<Value> = server
        .received()
        .iter()
        .map(|r| r.json()["messages"][1]["content"][0]["image_url"]["url"].clone())
        .collect();
    assert_eq!(urls.len(), 2);
    assert_eq!(urls[0], urls[1]);
}
