//! The LLM and human oracles: whole episodes answered by a local OpenAI-compatible server
//! written for the tests (it classifies from the question's words and answers from the facts
//! in the prompt, with faults), and by a "person" typing into `sain run`'s standard input.

mod common;

use std::io::Write as _;
use std::process::{Command, Stdio};

use sain_core::agent::preset_config;
use sain_eval::agent_run::{run_agent_with, RunOptions};
use sain_eval::model_set::ModelSource;
use sain_eval::oracle::{OracleKind, OracleSettings, OracleSource, PUBLIC_QUESTION_CAP};
use sain_models::http::{ModelTape, OpenAiConfig};
use sain_sim::world::WorldConfig;
use sain_types::QuestionKind;

use common::model_servers::{oracle_http_toml, serve, Faults};
use common::{closed_port, episodes, sain, text};

fn world() -> WorldConfig {
    let mut world = WorldConfig::default();
    world.camera.width_px = 160;
    world.camera.height_px = 120;
    world.max_steps = 120;
    world
}

fn http_settings(base: &str) -> OracleSettings {
    let http: OpenAiConfig = toml::from_str(&oracle_http_toml(base)).unwrap();
    OracleSettings {
        kind: OracleKind::Http,
        http: Some(http),
    }
}

fn run_with(oracle: OracleSource, index: usize) -> sain_eval::agent_run::AgentRun {
    let episode = episodes(4).remove(index);
    let options = RunOptions {
        oracle,
        ..RunOptions::default()
    };
    run_agent_with(
        &episode,
        preset_config("sain-d").unwrap(),
        &world(),
        &ModelSource::builtin(),
        &options,
    )
    .expect("an oracle failure never ends an episode")
}

#[test]
fn the_llm_oracle_answers_information_and_leaves_routes_to_the_rules() {
    let (base, requests) = serve(Faults::None);
    let oracle = OracleSource::new(&http_settings(&base), None).unwrap();
    oracle.reach().unwrap();
    let mut asked = 0;
    let mut information = 0;
    let mut route = 0;
    for index in 0..2 {
        let run = run_with(oracle.clone(), index);
        let dialogue = &run.log.dialogue;
        let answered: Vec<_> = dialogue.iter().filter(|t| t.kind.is_some()).collect();
        assert!(
            answered.len() <= PUBLIC_QUESTION_CAP as usize,
            "the public cap: {dialogue:?}"
        );
        for turn in &answered {
            assert_eq!(turn.fallback, None, "{turn:?}");
            match turn.kind {
                Some(QuestionKind::Information) => {
                    information += 1;
                    assert!(turn.answer.starts_with("The guide says:"), "{turn:?}");
                }
                Some(QuestionKind::Route) => {
                    route += 1;
                    assert!(!turn.answer.contains("guide"), "{turn:?}");
                }
                _ => {}
            }
        }
        asked += answered.len();
    }
    assert!(information > 0 && route > 0, "{information} / {route}");
    assert!(requests.load(std::sync::atomic::Ordering::SeqCst) >= asked as u64);
}

#[test]
fn a_failing_llm_oracle_is_covered_by_the_rules_and_noted() {
    // Faults: HTTP 500s, malformed JSON, time-outs and replies of no known kind.
    let (base, _) = serve(Faults::Some);
    let oracle = OracleSource::new(&http_settings(&base), None).unwrap();
    let mut fallbacks = 0;
    let mut answered = 0;
    for index in 0..4 {
        let run = run_with(oracle.clone(), index);
        for turn in run.log.dialogue.iter().filter(|t| t.kind.is_some()) {
            answered += 1;
            assert!(!turn.answer.is_empty());
            if let Some(why) = &turn.fallback {
                fallbacks += 1;
                assert!(why.starts_with("http oracle:"), "{why}");
            }
        }
    }
    assert!(answered > 0);
    assert!(
        fallbacks > 0,
        "no fault reached the oracle in {answered} questions"
    );

    let (down, _) = serve(Faults::Always500);
    let run = run_with(OracleSource::new(&http_settings(&down), None).unwrap(), 0);
    let turns: Vec<_> = run
        .log
        .dialogue
        .iter()
        .filter(|t| t.kind.is_some())
        .collect();
    assert!(!turns.is_empty());
    assert!(turns.iter().all(|t| t.fallback.is_some()), "{turns:?}");
}

#[test]
fn an_unreachable_llm_oracle_is_named_before_the_run() {
    let closed = closed_port();
    let oracle =
        OracleSource::new(&http_settings(&format!("http://127.0.0.1:{closed}")), None).unwrap();
    let msg = oracle.reach().unwrap_err().to_string();
    assert!(
        msg.contains("http oracle") && msg.contains(&closed.to_string()),
        "{msg}"
    );
}

#[test]
fn a_recorded_llm_oracle_replays_with_no_server() {
    let (base, _) = serve(Faults::None);
    let dir = tempfile::tempdir().unwrap();
    let tape = ModelTape::record(dir.path()).unwrap();
    let oracle = OracleSource::new(&http_settings(&base), None)
        .unwrap()
        .with_tape(&tape);
    let recorded = run_with(oracle, 1);
    assert!(!tape.is_empty());
    let closed = closed_port();
    let replay = ModelTape::replay(dir.path()).unwrap();
    let oracle = OracleSource::new(&http_settings(&format!("http://127.0.0.1:{closed}")), None)
        .unwrap()
        .with_tape(&replay);
    let replayed = run_with(oracle, 1);
    assert_eq!(replay.misses(), 0);
    assert_eq!(replayed.log, recorded.log);
}

#[test]
fn a_person_answers_sain_run_at_the_terminal() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let mut child = Command::new(env!("CARGO_BIN_EXE_sain"))
        .args([
            "run",
            "--index",
            "2",
            "--oracle",
            "human",
            "--out",
            out.to_str().unwrap(),
        ])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The first answer typed, the second left to the rules, then the input ends.
    child
        .stdin
        .take()
        .unwrap()
        .write_all(b"It is the tall one, mostly dark green.\n\n")
        .unwrap();
    let r = child.wait_with_output().unwrap();
    let t = text(&r);
    assert!(r.status.success(), "{t}");
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(stderr.contains("You are the oracle"), "{stderr}");
    assert!(stderr.contains("Question 1"), "{stderr}");
    assert!(out.join("question_01.png").is_file());
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("episode.json")).unwrap()).unwrap();
    let dialogue = record["dialogue"].as_array().unwrap();
    assert!(dialogue.len() >= 3, "{record}");
    assert_eq!(
        dialogue[0]["answer"],
        "It is the tall one, mostly dark green."
    );
    assert!(dialogue[0].get("fallback").is_none(), "{record}");
    assert!(dialogue[1].get("fallback").is_none(), "{record}");
    assert_ne!(dialogue[1]["answer"], "");
    assert_eq!(
        dialogue[2]["fallback"], "human oracle: the terminal's input has ended",
        "{record}"
    );
    let answered = dialogue.iter().filter(|d| !d["kind"].is_null()).count();
    assert!(answered <= PUBLIC_QUESTION_CAP as usize, "{record}");
}

#[test]
fn eval_refuses_a_human_oracle_and_config_checks_the_section() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("c.toml");
    std::fs::write(&config, "[oracle]\nkind = \"human\"\n").unwrap();
    let out = dir.path().join("eval");
    let r = sain(&[
        "eval",
        "--config",
        config.to_str().unwrap(),
        "--set",
        "ci",
        "--limit",
        "1",
        "--variants",
        "sain-d",
        "--out",
        out.to_str().unwrap(),
    ]);
    let t = text(&r);
    assert!(!r.status.success());
    assert!(
        t.contains("kind = \"human\"") && t.contains("sain run"),
        "{t}"
    );

    std::fs::write(&config, "[oracle]\nkind = \"http\"\n").unwrap();
    let r = sain(&["config", "--config", config.to_str().unwrap()]);
    let t = text(&r);
    assert!(!r.status.success());
    assert!(t.contains("[oracle.http]"), "{t}");

    std::fs::write(&config, "[oracle]\nkind = \"llm\"\n").unwrap();
    let r = sain(&["config", "--config", config.to_str().unwrap()]);
    assert!(!r.status.success());
    assert!(text(&r).contains("kind"), "{}", text(&r));

    let r = sain(&["config"]);
    let t = text(&r);
    assert!(r.status.success(), "{t}");
    assert!(
        t.contains("[oracle]") && t.contains("kind = \"rules\""),
        "{t}"
    );
}

#[test]
fn models_check_asks_the_llm_oracle_one_question() {
    let (base, _) = serve(Faults::None);
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("c.toml");
    let section = |base: &str| {
        format!(
            "[oracle]\nkind = \"http\"\n\n[oracle.http]\n{}",
            oracle_http_toml(base).replace("[transport]", "[oracle.http.transport]")
        )
    };
    std::fs::write(&config, section(&base)).unwrap();
    let missing = dir.path().join("none.jsonl.gz");
    let args = [
        "--config",
        config.to_str().unwrap(),
        "models",
        "check",
        "--episodes",
        missing.to_str().unwrap(),
    ];
    let r = sain(&args);
    let t = text(&r);
    assert!(r.status.success(), "{t}");
    let row = t.lines().find(|l| l.starts_with("oracle")).unwrap();
    assert!(
        row.contains(" ok ") && row.contains("The guide says") && row.contains("test-oracle"),
        "{row}"
    );

    let closed = closed_port();
    std::fs::write(&config, section(&format!("http://127.0.0.1:{closed}"))).unwrap();
    let r = sain(&args);
    let t = text(&r);
    assert!(!r.status.success(), "{t}");
    assert!(
        t.contains("failed: oracle") && t.contains(&closed.to_string()),
        "{t}"
    );
}
