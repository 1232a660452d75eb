//! Local model servers written for the tests and benchmarks: an OpenAI-compatible chat
//! server and VLFM's three detector servers on one port, answering from the request's
//! content (the operation named by the JSON schema, the classes of the caption, the bbox of
//! the prompt, the rooms asked about), with faults on request (HTTP 500, time-outs,
//! malformed JSON, out-of-range scores and boxes, missing log-probabilities).
//!
//! The server is a small HTTP/1.1 server over `std::net`: keep-alive connections, one
//! thread per connection, `TCP_NODELAY` set and each response written in one piece (so no
//! Nagle or delayed-ACK stall adds to a request), and counters of the requests, the
//! connections and the time spent answering ([`ServerStats`]).

use std::collections::HashMap;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use sain_eval::run::model_set::ModelsConfig;
use serde_json::{json, Value};

/// Which faults a server injects.
#[derive(Clone, Copy)]
pub enum Faults {
    /// Some requests fail in each way; most succeed.
    Some,
    /// Every request answers HTTP 500.
    Always500,
    /// No faults, and answers that depend on the request alone (not on its arrival order).
    None,
}

pub const WIDTH_PX: u32 = 160;
pub const HEIGHT_PX: u32 = 120;

/// Standard base64 (the test needs no crate for it).
fn base64(bytes: &[u8]) -> String {
    const TABLE: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = Vec::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for i in 0..4 {
            out.push(if i <= chunk.len() {
                TABLE[((n >> (18 - 6 * i)) & 63) as usize]
            } else {
                b'='
            });
        }
    }
    String::from_utf8(out).unwrap()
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
        "oracle_reply" => oracle_reply(&prompt, n),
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

/// The LLM oracle's reply: the kind from the question's words, an information answer from
/// the facts in the prompt (in words the rules oracle does not use: "the guide says"), and
/// now and then a kind that is none of the three.
fn oracle_reply(prompt: &str, n: u64) -> String {
    let question = prompt
        .rsplit("Question: \"")
        .next()
        .unwrap_or("")
        .trim_end_matches('"')
        .to_lowercase();
    let fact = |name: &str| -> String {
        prompt
            .lines()
            .find_map(|l| l.strip_prefix(&format!("- {name}: ")))
            .unwrap_or("unknown")
            .to_string()
    };
    if n % 13 == 3 {
        return json!({"kind": "weather", "answer": "sunny"}).to_string();
    }
    let route_words = [
        "where should",
        "which way",
        "go next",
        "how do i get",
        "path",
        "direction",
        "head",
    ];
    if route_words.iter().any(|w| question.contains(w)) {
        return json!({"kind": "route", "answer": ""}).to_string();
    }
    if question.starts_with("is this")
        || question.starts_with("is it")
        || question.contains("this one")
    {
        return json!({"kind": "disambiguation", "answer": ""}).to_string();
    }
    json!({
        "kind": "information",
        "answer": format!("The guide says: {} {}, in the {}.", fact("colour"), fact("category"), fact("room"))
    })
    .to_string()
}

/// An `[oracle.http]` server section for the server at `base` (short time-outs, quick
/// retries), as TOML.
pub fn oracle_http_toml(base: &str) -> String {
    format!(
        r#"base_url = "{base}/v1"
model = "test-oracle"
json_mode = "json_schema"
max_tokens = 200

[transport]
total_timeout_ms = 400
backoff = {{ max_retries = 2, initial_delay_ms = 1, max_delay_ms = 5, jitter = 0.0 }}
"#
    )
}

/// The answers of the three VLFM detector servers, from the request's content.
fn answer_detector(
    path: &str,
    body: &Value,
    n: u64,
    faults: Faults,
    (width_px, height_px): (u32, u32),
) -> (u16, String, Duration) {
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
            let mut bytes = vec![0u8; (width_px * height_px) as usize];
            for v in v0.max(0)..v1.min(i64::from(height_px)) {
                for u in u0.max(0)..u1.min(i64::from(width_px)) {
                    bytes[(v * i64::from(width_px) + u) as usize] = 1;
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

/// What a server did so far. Clones share the counters.
#[derive(Clone, Default)]
pub struct ServerStats {
    /// Requests received.
    pub requests: Arc<AtomicU64>,
    /// TCP connections accepted (fewer than requests when clients keep them alive).
    pub connections: Arc<AtomicU64>,
    /// Time spent answering, nanoseconds: from the whole request read to the response ready
    /// to write (parsing, the answer, its JSON; not the sockets, not injected delays).
    pub handling_ns: Arc<AtomicU64>,
}

impl ServerStats {
    /// Time spent answering so far.
    pub fn handling(&self) -> Duration {
        Duration::from_nanos(self.handling_ns.load(Ordering::SeqCst))
    }
}

/// A local server for `WIDTH_PX` x `HEIGHT_PX` frames answering every request on its own
/// thread until the process ends: its base URL and the number of requests it received.
pub fn serve(faults: Faults) -> (String, Arc<AtomicU64>) {
    serve_frames_of(faults, WIDTH_PX, HEIGHT_PX)
}

/// [`serve`] for frames of `width_px` x `height_px` (the size of MobileSAM's masks).
pub fn serve_frames_of(faults: Faults, width_px: u32, height_px: u32) -> (String, Arc<AtomicU64>) {
    let (base, stats) = serve_with_stats(faults, width_px, height_px);
    (base, stats.requests)
}

/// Answers of one server: every route counts its own requests, so that a route's answers
/// depend on the order of that route's requests only (one client each), not on how the
/// requests of different routes interleave.
struct Routes {
    faults: Faults,
    frame_px: (u32, u32),
    counts: Mutex<HashMap<String, u64>>,
    stats: ServerStats,
}

impl Routes {
    /// Status, body and the delay before answering, for one request.
    fn answer(&self, method: &str, path: &str, body: &[u8]) -> (u16, String, Duration) {
        let started = Instant::now();
        if method == "GET" {
            return (404, "{}".to_string(), Duration::ZERO);
        }
        let n = {
            let mut counts = self.counts.lock().unwrap();
            let count = counts.entry(path.to_string()).or_insert(0);
            *count += 1;
            *count - 1
        };
        // Request number 1 meets none of the faults or order-dependent answers.
        let n = if matches!(self.faults, Faults::None) {
            1
        } else {
            n
        };
        let body: Value = serde_json::from_slice(body).unwrap_or(Value::Null);
        let answer = if path.ends_with("/chat/completions") {
            answer_chat(&body, n, self.faults)
        } else {
            answer_detector(path, &body, n, self.faults, self.frame_px)
        };
        let spent = started.elapsed().as_nanos() as u64;
        self.stats.handling_ns.fetch_add(spent, Ordering::SeqCst);
        answer
    }
}

/// [`serve_frames_of`] with the server's [`ServerStats`].
pub fn serve_with_stats(faults: Faults, width_px: u32, height_px: u32) -> (String, ServerStats) {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = listener.local_addr().unwrap().port();
    let stats = ServerStats::default();
    let routes = Arc::new(Routes {
        faults,
        frame_px: (width_px, height_px),
        counts: Mutex::new(HashMap::new()),
        stats: stats.clone(),
    });
    std::thread::spawn(move || {
        for stream in listener.incoming().flatten() {
            routes.stats.connections.fetch_add(1, Ordering::SeqCst);
            let routes = Arc::clone(&routes);
            std::thread::spawn(move || serve_connection(stream, &routes));
        }
    });
    (format!("http://127.0.0.1:{port}"), stats)
}

/// Answers the requests of one keep-alive connection until the client closes it.
fn serve_connection(stream: TcpStream, routes: &Routes) {
    let _ = stream.set_nodelay(true);
    let Ok(mut writer) = stream.try_clone() else {
        return;
    };
    let mut reader = BufReader::new(stream);
    while let Some((method, path, body, close)) = read_request(&mut reader) {
        routes.stats.requests.fetch_add(1, Ordering::SeqCst);
        let (status, reply, delay) = routes.answer(&method, &path, &body);
        std::thread::sleep(delay);
        let reason = match status {
            200 => "OK",
            404 => "Not Found",
            500 => "Internal Server Error",
            503 => "Service Unavailable",
            _ => "Status",
        };
        let mut response = format!(
            "HTTP/1.1 {status} {reason}\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n",
            reply.len()
        )
        .into_bytes();
        response.extend_from_slice(reply.as_bytes());
        if writer.write_all(&response).is_err() || close {
            return;
        }
    }
}

/// One request: method, path, body, and whether the client asked to close the connection.
/// `None` when the connection ended or the request cannot be read.
fn read_request(reader: &mut BufReader<TcpStream>) -> Option<(String, String, Vec<u8>, bool)> {
    let mut line = String::new();
    if reader.read_line(&mut line).ok()? == 0 {
        return None;
    }
    let mut words = line.split_whitespace();
    let (method, path) = (words.next()?.to_string(), words.next()?.to_string());
    let (mut length, mut close) = (0usize, false);
    loop {
        let mut header = String::new();
        if reader.read_line(&mut header).ok()? == 0 {
            return None;
        }
        let header = header.trim_end();
        if header.is_empty() {
            break;
        }
        let (name, value) = header.split_once(':')?;
        let (name, value) = (name.trim().to_ascii_lowercase(), value.trim());
        if name == "content-length" {
            length = value.parse().ok()?;
        } else if name == "connection" && value.eq_ignore_ascii_case("close") {
            close = true;
        }
    }
    let mut body = vec![0; length];
    reader.read_exact(&mut body).ok()?;
    Some((method, path, body, close))
}

/// A `[models]` configuration with every trait served by the server at `base` (short
/// time-outs, quick retries) and the given failure limit.
pub fn models_config(base: &str, max_failure_share: f64, min_calls: u64) -> ModelsConfig {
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

/// `config` with 30 s time-outs, so that a loaded machine does not turn into a fault.
pub fn with_patient_timeouts(mut config: ModelsConfig) -> ModelsConfig {
    for transport in [
        config.http.openai.as_mut().map(|o| &mut o.transport),
        config.http.detectors.as_mut().map(|d| &mut d.transport),
    ]
    .into_iter()
    .flatten()
    {
        transport.total_timeout_ms = 30_000;
    }
    config
}
