//! Whole episodes with every model trait served over HTTP by local servers written for the
//! tests: they answer from the request's content (the operation named by the JSON schema,
//! the classes of the caption, the bbox of the prompt, the rooms asked about) and inject
//! faults (HTTP 500, time-outs, malformed JSON, out-of-range scores and boxes, missing
//! log-probabilities). The failure policy must keep every episode alive, count the failures,
//! and stop a run whose failure share passes the limit without losing its records.

mod common;

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

use serde_json::{json, Value};

use sain_core::agent::AgentConfig;
use sain_eval::agent_run::{run_agent_with, AgentRunner, RunOptions};
use sain_eval::batch::{run_batch, BatchSpec};
use sain_eval::metrics::SuccessConfig;
use sain_eval::model_set::{ModelSource, ModelsConfig};
use sain_eval::records::{read_records, EpisodeRecord, RecordWriter};
use sain_eval::shard::work_items;
use sain_models::http::ModelTape;
use sain_models::Operation;
use sain_sim::world::WorldConfig;

use common::{episodes, sain, text};

/// Which faults a server injects.
#[derive(Clone, Copy)]
enum Faults {
    /// Some requests fail in each way; most succeed.
    Some,
    /// Every request answers HTTP 500.
    Always500,
    /// No faults, and answers that depend on the request alone (not on its arrival order).
    None,
}

const WIDTH_PX: u32 = 160;
const HEIGHT_PX: u32 = 120;

/// Standard base64 (the test needs no crate for it).
fn base64(bytes: &[u8]) -> String {
    const TABLE: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for i in 0..4 {
            if i <= chunk.len() {
                out.push(TABLE[((n >> (18 - 6 * i)) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// The last user text of a chat request.
fn prompt_of(body: &Value) -> String {
    let mut text = String::new();
    for message in body["messages"].as_array().into_iter().flatten() {
        match &message["content"] {
            Value::String(s) => text.push_str(s),
            Value::Array(parts) => {
                for p in parts {
                    if let Some(s) = p["text"].as_str() {
                        text.push_str(s);
                    }
                }
            }
            _ => {}
        }
    }
    text
}

fn chat_reply(content: &str, logprobs: Option<Value>, prompt_chars: usize) -> Value {
    let mut choice = json!({"index": 0, "message": {"role": "assistant", "content": content}});
    if let Some(l) = logprobs {
        choice["logprobs"] = l;
    }
    json!({
        "choices": [choice],
        "usage": {"prompt_tokens": prompt_chars / 4 + 1, "completion_tokens": content.len() / 4 + 1}
    })
}

/// The answer of the OpenAI-compatible server, from the request's content.
fn answer_chat(body: &Value, n: u64, faults: Faults) -> (u16, String, Duration) {
    if matches!(faults, Faults::Always500) {
        return (500, "{\"error\": \"down\"}".into(), Duration::ZERO);
    }
    if n % 17 == 5 {
        return (500, "{\"error\": \"overloaded\"}".into(), Duration::ZERO);
    }
    if n % 23 == 11 {
        return (200, "{\"choices\": [".into(), Duration::ZERO);
    }
    if n % 31 == 7 {
        // Longer than the client's time-out.
        return (200, "{}".into(), Duration::from_millis(700));
    }
    let prompt = prompt_of(body);
    let chars = prompt.len();
    let schema = &body["response_format"]["json_schema"];
    let op = schema["name"].as_str().unwrap_or("");
    let properties = &schema["schema"]["properties"];
    let names = |key: &str| -> Vec<String> {
        properties[key]["properties"]
            .as_object()
            .map(|m| m.keys().cloned().collect())
            .unwrap_or_default()
    };
    let content = match op {
        "label_room" => {
            let rooms = names("probabilities");
            let map: serde_json::Map<String, Value> = rooms
                .iter()
                .enumerate()
                .map(|(i, r)| (r.clone(), json!(if i == 0 { 0.6 } else { 0.05 })))
                .collect();
            json!({"probabilities": map}).to_string()
        }
        "room_relevance" => {
            let rooms = names("scores");
            let map: serde_json::Map<String, Value> = rooms
                .iter()
                .map(|r| (r.clone(), json!(if prompt.contains(r.as_str()) { 0.5 } else { 0.1 })))
                .collect();
            json!({"scores": map}).to_string()
        }
        "similarity" => {
            // Out of range now and then, else high when the evidence names a colour asked for.
            let score = if n.is_multiple_of(3) { 7.5 } else if prompt.contains("red") { 0.9 } else { 0.4 };
            json!({"score": score, "reason": "from the words"}).to_string()
        }
        "match_route" => {
            let ids = properties["path_id"]["enum"].clone();
            let first = ids.get(0).cloned().unwrap_or(json!(0));
            json!({"reasoning": "first path", "path_id": first, "reason": "it fits"}).to_string()
        }
        "answer_to_facts" => {
            let colour = ["red", "blue", "white", "brown", "black"]
                .into_iter()
                .find(|c| prompt.contains(c))
                .unwrap_or("grey");
            json!({"facts": [{"attribute": "colour", "value": colour}], "notes": []}).to_string()
        }
        "verification_triples" => json!({"triples": [
            {"attribute": "colour", "question": "What colour is it?", "answer": "It is red.", "certain": true}
        ]})
        .to_string(),
        "refine_evidence" => json!({"evidence": "A red object."}).to_string(),
        "phrase_question" => {
            if n.is_multiple_of(5) {
                json!({"question": ""}).to_string()
            } else {
                json!({"question": "Which room is it in, and what colour is it?"}).to_string()
            }
        }
        "judge_candidate" => json!({"verdict": "uncertain", "reason": ""}).to_string(),
        _ if body.get("logprobs").is_some() => {
            // Region verification: sometimes without log-probabilities.
            let logprobs = (n % 7 != 2).then(|| {
                json!({"content": [{"token": "Yes", "logprob": -0.1, "top_logprobs": [
                    {"token": "Yes", "logprob": -0.1},
                    {"token": "No", "logprob": -2.5},
                    {"token": "I", "logprob": -4.0}
                ]}]})
            });
            return (
                200,
                chat_reply("Yes", logprobs, chars).to_string(),
                Duration::ZERO,
            );
        }
        _ => "A red chair in a bright room.".to_string(),
    };
    (
        200,
        chat_reply(&content, None, chars).to_string(),
        Duration::ZERO,
    )
}

/// The answers of the three VLFM detector servers, from the request's content.
fn answer_detector(path: &str, body: &Value, n: u64, faults: Faults) -> (u16, String, Duration) {
    if matches!(faults, Faults::Always500) {
        return (500, "{}".into(), Duration::ZERO);
    }
    if n % 19 == 9 {
        return (503, "{}".into(), Duration::ZERO);
    }
    let reply = match path {
        "/gdino" => {
            let caption = body["caption"].as_str().unwrap_or("");
            let class = caption.split(" .").next().unwrap_or("").trim().to_string();
            // Now and then a box that leaves the image.
            let right = if n % 11 == 3 { 1.6 } else { 0.6 };
            json!({"boxes": [[0.3, 0.3, right, 0.7]], "logits": [0.7], "phrases": [class]})
        }
        "/mobile_sam" => {
            let b: Vec<i64> = body["bbox"]
                .as_array()
                .map(|a| a.iter().filter_map(Value::as_i64).collect())
                .unwrap_or_default();
            let [u0, v0, u1, v1] = b.as_slice().try_into().unwrap_or([0, 0, 0, 0]);
            let mut bytes = vec![0u8; (WIDTH_PX * HEIGHT_PX) as usize];
            for v in v0.max(0)..v1.min(i64::from(HEIGHT_PX)) {
                for u in u0.max(0)..u1.min(i64::from(WIDTH_PX)) {
                    bytes[(v * i64::from(WIDTH_PX) + u) as usize] = 1;
                }
            }
            json!({"cropped_mask": base64(&bytes)})
        }
        "/blip2itm" => {
            let txt = body["txt"].as_str().unwrap_or("");
            json!({"response": if txt.contains("chair") { 0.3 } else { 0.12 }})
        }
        _ => return (404, "{}".into(), Duration::ZERO),
    };
    (200, reply.to_string(), Duration::ZERO)
}

/// A local server answering every request on its own thread until the test ends.
fn serve(faults: Faults) -> (String, Arc<AtomicU64>) {
    let server = Arc::new(tiny_http::Server::http("127.0.0.1:0").unwrap());
    let port = server.server_addr().to_ip().unwrap().port();
    let count = Arc::new(AtomicU64::new(0));
    let counter = Arc::clone(&count);
    std::thread::spawn(move || {
        for mut request in server.incoming_requests() {
            let n = counter.fetch_add(1, Ordering::SeqCst);
            // Request number 1 meets none of the faults or order-dependent answers.
            let n = if matches!(faults, Faults::None) { 1 } else { n };
            std::thread::spawn(move || {
                let mut text = String::new();
                let _ = std::io::Read::read_to_string(request.as_reader(), &mut text);
                let body: Value = serde_json::from_str(&text).unwrap_or(Value::Null);
                let path = request.url().to_string();
                let (status, reply, delay) = if *request.method() == tiny_http::Method::Get {
                    (404, "{}".to_string(), Duration::ZERO)
                } else if path.ends_with("/chat/completions") {
                    answer_chat(&body, n, faults)
                } else {
                    answer_detector(&path, &body, n, faults)
                };
                std::thread::sleep(delay);
                let _ = request
                    .respond(tiny_http::Response::from_string(reply).with_status_code(status));
            });
        }
    });
    (format!("http://127.0.0.1:{port}"), count)
}

fn models_config(base: &str, max_failure_share: f64, min_calls: u64) -> ModelsConfig {
    let transport = "total_timeout_ms = 400\nbackoff = { max_retries = 2, initial_delay_ms = 1, max_delay_ms = 5, jitter = 0.0 }";
    let text = format!(
        r#"
perception = "http"
vlm = "http"
language = "http"

[http.openai]
base_url = "{base}/v1"
model = "test-model"
json_mode = "json_schema"

[http.openai.transport]
{transport}

[http.detectors]
grounding_dino_url = "{base}/gdino"
mobile_sam_url = "{base}/mobile_sam"
blip2itm_url = "{base}/blip2itm"

[http.detectors.transport]
{transport}

[failure]
max_failure_share = {max_failure_share}
min_calls_for_limit = {min_calls}
retry = {{ max_retries = 2, initial_delay_ms = 1, max_delay_ms = 4 }}
"#
    );
    let config: ModelsConfig = toml::from_str(&text).unwrap();
    config.validate().unwrap();
    config
}

fn world() -> WorldConfig {
    let mut world = WorldConfig::default();
    world.camera.width_px = WIDTH_PX;
    world.camera.height_px = HEIGHT_PX;
    world.max_steps = 40;
    world
}

#[test]
fn a_whole_episode_runs_on_http_models_with_faults_and_counts_them() {
    let (base, requests) = serve(Faults::Some);
    let source = ModelSource::new(&models_config(&base, 1.0, 0)).unwrap();
    assert_eq!(source.reach().unwrap().len(), 4);
    let episode = episodes(1).remove(0);
    let run = run_agent_with(
        &episode,
        AgentConfig::default(),
        &world(),
        &source,
        &RunOptions::default(),
    )
    .expect("a model failure never ends an episode");
    assert!(run.log.steps > 0);
    let cost = &run.model_cost;
    for op in [
        Operation::ImageTextScore,
        Operation::Detect,
        Operation::Segment,
        Operation::LabelRoom,
        Operation::VerifyRegion,
    ] {
        assert!(cost.of(op).calls > 0, "{op} never called: {cost:?}");
    }
    assert!(
        cost.of(Operation::LabelRoom).prompt_tokens > 0,
        "tokens from `usage`"
    );
    assert!(cost.of(Operation::ImageTextScore).total_latency_ms > 0.0);
    let total = cost.total();
    assert!(total.retries > 0, "bad answers were retried: {total:?}");
    assert!(
        cost.of(Operation::Detect).retries > 0,
        "the box outside the image was asked for again"
    );
    // Identical requests within the run are answered from the cache, so the server may
    // see fewer requests than calls; it did see some.
    assert!(requests.load(Ordering::SeqCst) > 0);
    assert_eq!(run.model_calls, total.calls);
}

#[test]
fn a_run_past_the_failure_limit_stops_and_keeps_its_records() {
    // A server that always fails: every call takes its fallback; the first episode is
    // recorded, then the failure share (100 % > 10 %) stops the run.
    let (base, _) = serve(Faults::Always500);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("records.jsonl");
    let writer = RecordWriter::append_to(&path).unwrap();
    let eps = episodes(3);
    let variants = vec!["sain-d".to_string()];
    let items = work_items(1, eps.len());
    let spec = BatchSpec {
        episodes: &eps,
        variants: &variants,
        items: &items,
        jobs: 1,
        success: SuccessConfig::default(),
    };
    let source = ModelSource::new(&models_config(&base, 0.1, 1)).unwrap();
    let runner = AgentRunner::new(world(), AgentConfig::default(), source);
    let error = run_batch(&runner, &spec, &writer, &|| 0, &|_| {})
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("max_failure_share = 0.1") && error.contains("not started"),
        "{error}"
    );
    let records = read_records(&path).unwrap().records;
    assert_eq!(records.len(), 1, "the finished episode is kept");
    let cost = records[0].model_cost.total();
    assert!(cost.calls > 0 && cost.failures == cost.calls, "{cost:?}");
}

#[test]
fn sain_eval_refuses_an_unreachable_backend_before_claiming_records() {
    let port = {
        let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        listener.local_addr().unwrap().port()
    };
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("sain.toml");
    std::fs::write(
        &config,
        format!(
            "[models]\nlanguage = \"http\"\n[models.http.openai]\nbase_url = \"http://127.0.0.1:{port}/v1\"\nmodel = \"m\"\n"
        ),
    )
    .unwrap();
    let out = dir.path().join("run");
    let output = sain(&[
        "--config",
        config.to_str().unwrap(),
        "eval",
        "--set",
        "ci",
        "--limit",
        "1",
        "--variants",
        "sain-d",
        "--out",
        out.to_str().unwrap(),
    ]);
    let message = text(&output);
    assert!(!output.status.success(), "{message}");
    assert!(
        message.contains("openai (language)")
            && message.contains(&format!("http://127.0.0.1:{port}/v1"))
            && message.contains("unreachable"),
        "{message}"
    );
    assert!(!out.join("records.jsonl").exists(), "no record was claimed");
}

/// Runs SAIN-D on `eps` with `source` (one job) and returns the records without timings.
fn records_of(source: ModelSource, eps: &[sain_sim::episode::Episode]) -> Vec<EpisodeRecord> {
    records_with_jobs(source, eps, 1)
}

/// Runs SAIN-D on `eps` with `source` and `jobs` workers; the records without timings.
fn records_with_jobs(
    source: ModelSource,
    eps: &[sain_sim::episode::Episode],
    jobs: usize,
) -> Vec<EpisodeRecord> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("records.jsonl");
    let writer = RecordWriter::append_to(&path).unwrap();
    let variants = vec!["sain-d".to_string()];
    let items = work_items(1, eps.len());
    let spec = BatchSpec {
        episodes: eps,
        variants: &variants,
        items: &items,
        jobs,
        success: SuccessConfig::default(),
    };
    let runner = AgentRunner::new(world(), AgentConfig::default(), source);
    run_batch(&runner, &spec, &writer, &|| 0, &|_| {}).unwrap();
    let mut records: Vec<EpisodeRecord> = read_records(&path)
        .unwrap()
        .records
        .iter()
        .map(EpisodeRecord::without_timings)
        .collect();
    records.sort_by_key(EpisodeRecord::key);
    records
}

#[test]
fn two_jobs_give_the_records_of_one_against_a_deterministic_server() {
    let (base, requests) = serve(Faults::None);
    let mut config = models_config(&base, 1.0, 0);
    // Generous time-outs: a loaded test machine must not turn into a fault.
    for transport in [
        config.http.openai.as_mut().map(|o| &mut o.transport),
        config.http.detectors.as_mut().map(|d| &mut d.transport),
    ]
    .into_iter()
    .flatten()
    {
        transport.total_timeout_ms = 30_000;
    }
    let eps = episodes(3);
    let one = records_with_jobs(ModelSource::new(&config).unwrap(), &eps, 1);
    let sent_by_one = requests.load(Ordering::SeqCst);
    let two = records_with_jobs(ModelSource::new(&config).unwrap(), &eps, 2);
    assert!(sent_by_one > 0 && requests.load(Ordering::SeqCst) > sent_by_one);
    assert_eq!(one.len(), 3);
    assert_eq!(one, two);
}

/// A base URL where nothing listens.
fn closed_port_base() -> String {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    format!("http://127.0.0.1:{}", listener.local_addr().unwrap().port())
}

#[test]
fn a_replayed_run_gives_the_recorded_records_with_no_server() {
    let (base, requests) = serve(Faults::Some);
    let tape_dir = tempfile::tempdir().unwrap();
    let eps = episodes(2);
    let recorder = ModelTape::record(tape_dir.path()).unwrap();
    let source = ModelSource::new(&models_config(&base, 1.0, 0))
        .unwrap()
        .with_tape(&recorder);
    let recorded = records_of(source, &eps);
    let sent = requests.load(Ordering::SeqCst);
    assert!(sent > 0 && !recorder.is_empty(), "{sent} requests");
    let cost = recorded[0].model_cost.total();
    assert!(
        cost.retries > 0,
        "the faults were met while recording: {cost:?}"
    );

    // Nothing listens at the replay's URLs, and none is needed.
    let player = ModelTape::replay(tape_dir.path()).unwrap();
    let offline = ModelSource::new(&models_config(&closed_port_base(), 1.0, 0))
        .unwrap()
        .with_tape(&player);
    offline.reach().unwrap();
    let replayed = records_of(offline, &eps);
    assert_eq!(player.misses(), 0, "first miss: {:?}", player.first_miss());
    assert_eq!(replayed, recorded);
    assert_eq!(
        requests.load(Ordering::SeqCst),
        sent,
        "the replay sent nothing"
    );

    // A run that asks other questions (another model name is another request) is not
    // answered from the tape, and says so.
    let mut other = models_config(&closed_port_base(), 1.0, 0);
    if let Some(openai) = other.http.openai.as_mut() {
        openai.model = "another-model".into();
    }
    let player = ModelTape::replay(tape_dir.path()).unwrap();
    let source = ModelSource::new(&other).unwrap().with_tape(&player);
    let differing = records_of(source, &eps[..1]);
    assert!(player.misses() > 0);
    assert!(differing[0].model_cost.total().failures > 0);
}

/// The committed cassette: one episode with every trait on HTTP, recorded against the test
/// server above (faults included), and the record it gave.
const CASSETTE_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/cassettes/http-episode");

/// Re-records the committed cassette (run with `SAIN_RECORD_CASSETTE=1`).
fn record_cassette(dir: &std::path::Path, eps: &[sain_sim::episode::Episode]) {
    let _ = std::fs::remove_dir_all(dir);
    let (base, _) = serve(Faults::Some);
    let recorder = ModelTape::record(&dir.join("tape")).unwrap();
    let source = ModelSource::new(&models_config(&base, 1.0, 0))
        .unwrap()
        .with_tape(&recorder);
    let records = records_of(source, eps);
    let text = serde_json::to_string_pretty(&records).unwrap();
    std::fs::write(dir.join("expected_records.json"), text + "\n").unwrap();
}

#[test]
fn the_committed_cassette_replays_a_whole_http_episode_offline() {
    let dir = std::path::Path::new(CASSETTE_DIR);
    let eps = episodes(1);
    if std::env::var_os("SAIN_RECORD_CASSETTE").is_some() {
        record_cassette(dir, &eps);
    }
    let hint = "the requests or the agent changed since the cassette was recorded; if that is \
                intended, re-record it: SAIN_RECORD_CASSETTE=1 cargo test --test http_models \
                the_committed_cassette";
    let player = ModelTape::replay(&dir.join("tape")).unwrap();
    let offline = ModelSource::new(&models_config(&closed_port_base(), 1.0, 0))
        .unwrap()
        .with_tape(&player);
    let records = records_of(offline, &eps);
    assert_eq!(
        player.misses(),
        0,
        "first request not in the cassette: {:?}; {hint}",
        player.first_miss()
    );
    let expected: Vec<EpisodeRecord> =
        serde_json::from_str(&std::fs::read_to_string(dir.join("expected_records.json")).unwrap())
            .unwrap();
    assert_eq!(records, expected, "{hint}");
    // Every trait went over the (taped) wire.
    let cost = &records[0].model_cost;
    for op in [
        Operation::Detect,
        Operation::Segment,
        Operation::ImageTextScore,
        Operation::VerifyRegion,
        Operation::LabelRoom,
    ] {
        assert!(cost.of(op).calls > 0, "{op} never called");
    }
}
