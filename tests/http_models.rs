//! Whole episodes with every model trait served over HTTP by local servers written for the
//! tests: they answer from the request's content (the operation named by the JSON schema,
//! the classes of the caption, the bbox of the prompt, the rooms asked about) and inject
//! faults (HTTP 500, time-outs, malformed JSON, out-of-range scores and boxes, missing
//! log-probabilities). The failure policy must keep every episode alive, count the failures,
//! and stop a run whose failure share passes the limit without losing its records.

mod common;

use std::sync::atomic::Ordering;

use sain_core::agent::AgentConfig;
use sain_eval::report::metrics::SuccessConfig;
use sain_eval::run::agent_run::{run_agent_with, AgentRunner, RunOptions};
use sain_eval::run::batch::{run_batch, BatchSpec};
use sain_eval::run::model_set::ModelSource;
use sain_eval::run::shard::work_items;
use sain_eval::store::records::{read_records, EpisodeRecord, RecordWriter};
use sain_models::http::ModelTape;
use sain_models::Operation;
use sain_sim::world::WorldConfig;

use common::model_servers::{
    models_config, serve, with_patient_timeouts, Faults, HEIGHT_PX, WIDTH_PX,
};
use common::{closed_port, episodes, sain, text};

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
    let port = closed_port();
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
    common::results(dir.path())
}

#[test]
fn two_jobs_give_the_records_of_one_against_a_deterministic_server() {
    let (base, requests) = serve(Faults::None);
    let config = with_patient_timeouts(models_config(&base, 1.0, 0));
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
    format!("http://127.0.0.1:{}", closed_port())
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
