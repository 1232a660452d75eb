//! A local wire-format test server for the HTTP clients' tests (test builds only).
//!
//! Listens on `127.0.0.1` with an ephemeral port, answers at most a given number of
//! requests with a handler, each in its own thread (so concurrency can be observed), and
//! stops by itself after that many requests or two idle seconds.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use serde_json::Value;

/// How long the server waits for a request before it stops.
const IDLE_STOP: Duration = Duration::from_secs(2);

/// One request the server received.
#[derive(Debug, Clone)]
pub struct Received {
    /// The request path.
    pub path: String,
    /// The body as text.
    pub body: String,
    /// The `Authorization` header, if sent.
    pub authorization: Option<String>,
}

impl Received {
    /// The body parsed as JSON (`Null` if it is not JSON).
    pub fn json(&self) -> Value {
        serde_json::from_str(&self.body).unwrap_or(Value::Null)
    }
}

/// What the handler answers.
#[derive(Debug, Clone)]
pub struct Reply {
    /// HTTP status.
    pub status: u16,
    /// Body bytes.
    pub body: Vec<u8>,
    /// Wait before answering.
    pub delay: Duration,
    /// Extra response headers (name, value).
    pub headers: Vec<(String, String)>,
}

impl Reply {
    /// HTTP 200 with a JSON body.
    pub fn json(value: Value) -> Self {
        Self::raw(200, value.to_string().into_bytes())
    }

    /// Any status and body.
    pub fn raw(status: u16, body: impl Into<Vec<u8>>) -> Self {
        Self {
            status,
            body: body.into(),
            delay: Duration::ZERO,
            headers: Vec::new(),
        }
    }

    /// The same reply with one more header.
    pub fn header(mut self, name: &str, value: &str) -> Self {
        self.headers.push((name.to_owned(), value.to_owned()));
        self
    }

    /// The same reply after a wait.
    pub fn after(mut self, delay: Duration) -> Self {
        self.delay = delay;
        self
    }
}

/// A running test server.
pub struct TestServer {
    /// `http://127.0.0.1:<port>`.
    pub url: String,
    received: Arc<Mutex<Vec<Received>>>,
    peak_in_flight: Arc<AtomicUsize>,
}

impl TestServer {
    /// The requests received so far.
    pub fn received(&self) -> Vec<Received> {
        self.received.lock().map(|r| r.clone()).unwrap_or_default()
    }

    /// Requests received so far.
    pub fn count(&self) -> usize {
        self.received().len()
    }

    /// The largest number of requests that were being answered at once.
    pub fn peak_in_flight(&self) -> usize {
        self.peak_in_flight.load(Ordering::SeqCst)
    }
}

/// Starts a server answering at most `max_requests` requests with `handler(index, request)`.
pub fn serve(
    max_requests: usize,
    handler: impl Fn(usize, &Received) -> Reply + Send + Sync + 'static,
) -> TestServer {
    let server = tiny_http::Server::http("127.0.0.1:0").expect("bind a local port");
    let addr = server.server_addr().to_ip().expect("an IP address");
    let received = Arc::new(Mutex::new(Vec::new()));
    let peak = Arc::new(AtomicUsize::new(0));
    let in_flight = Arc::new(AtomicUsize::new(0));
    let handler = Arc::new(handler);
    {
        let received = Arc::clone(&received);
        let peak = Arc::clone(&peak);
        std::thread::spawn(move || {
            let mut workers = Vec::new();
            for index in 0..max_requests {
                let mut request = match server.recv_timeout(IDLE_STOP) {
                    Ok(Some(request)) => request,
                    _ => break,
                };
                let (received, peak, in_flight, handler) = (
                    Arc::clone(&received),
                    Arc::clone(&peak),
                    Arc::clone(&in_flight),
                    Arc::clone(&handler),
                );
                workers.push(std::thread::spawn(move || {
                    let now = in_flight.fetch_add(1, Ordering::SeqCst) + 1;
                    peak.fetch_max(now, Ordering::SeqCst);
                    let mut body = String::new();
                    let _ = request.as_reader().read_to_string(&mut body);
                    let authorization = request
                        .headers()
                        .iter()
                        .find(|h| h.field.equiv("Authorization"))
                        .map(|h| h.value.as_str().to_owned());
                    let seen = Received {
                        path: request.url().to_owned(),
                        body,
                        authorization,
                    };
                    let reply = handler(index, &seen);
                    if let Ok(mut list) = received.lock() {
                        list.push(seen);
                    }
                    std::thread::sleep(reply.delay);
                    in_flight.fetch_sub(1, Ordering::SeqCst);
                    let header = tiny_http::Header::from_bytes(
                        &b"Content-Type"[..],
                        &b"application/json"[..],
                    )
                    .expect("a valid header");
                    let mut response = tiny_http::Response::from_data(reply.body)
                        .with_status_code(reply.status)
                        .with_header(header);
                    for (name, value) in &reply.headers {
                        if let Ok(extra) =
                            tiny_http::Header::from_bytes(name.as_bytes(), value.as_bytes())
                        {
                            response.add_header(extra);
                        }
                    }
                    let _ = request.respond(response);
                }));
            }
            for worker in workers {
                let _ = worker.join();
            }
        });
    }
    TestServer {
        url: format!("http://{addr}"),
        received,
        peak_in_flight: peak,
    }
}
