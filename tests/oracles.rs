//! The LLM and human oracles: whole episodes answered by a local OpenAI-compatible server
//! written for the tests (it classifies from the question's words and answers from the facts
//! in the prompt, with faults), and by a "person" typing into `sain run`'s standard input.

mod common;

use std::io::Write as _;
use std::process::{Command, Stdio};

use sain_core::agent::variant_config;
use sain_eval::run::agent_run::{run_agent_with, RunOptions};
use sain_eval::run::model_set::ModelSource;
use sain_eval::run::oracle::{OracleKind, OracleSettings, OracleSource, PUBLIC_QUESTION_CAP};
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
        ..OracleSettings::default()
    }
}

fn run_with(oracle: OracleSource, index: usize) -> sain_eval::run::agent_run::AgentRun {
    let episode = episodes(4).remove(index);
    let options = RunOptions {
        oracle,
        ..RunOptions::default()
    };
    run_agent_with(
        &episode,
        variant_config("sain-d").unwrap(),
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

/// A local server that answers as an LLM behind the public benchmark's NPC would: the
/// question's type from its words (now and then a reply naming no type), and information
/// answers from the facts in the prompt, "The guide recalls ..." on the first call and
/// "The guide confirms ..." when the prompt carries that first answer as the way. Returns
/// the base URL and every prompt received.
fn serve_npc_llm() -> (String, std::sync::Arc<std::sync::Mutex<Vec<String>>>) {
    let server = tiny_http::Server::http("127.0.0.1:0").unwrap();
    let port = server.server_addr().to_ip().unwrap().port();
    let prompts = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let seen = prompts.clone();
    std::thread::spawn(move || {
        for mut request in server.incoming_requests() {
            let mut body = String::new();
            request.as_reader().read_to_string(&mut body).unwrap();
            let body: serde_json::Value = serde_json::from_str(&body).unwrap_or_default();
            let prompt = body["messages"][0]["content"]
                .as_str()
                .unwrap_or("")
                .to_string();
            let count = {
                let mut seen = seen.lock().unwrap();
                seen.push(prompt.clone());
                seen.len()
            };
            let question = prompt
                .rsplit("Question: ")
                .next()
                .unwrap_or("")
                .to_lowercase();
            let line = |name: &str| {
                prompt
                    .lines()
                    .find_map(|l| l.strip_prefix(&format!("{name}: ")))
                    .unwrap_or("unknown")
                    .to_string()
            };
            let reply = if prompt.contains("which of three types") {
                if count % 17 == 5 {
                    "Hmm, hard to say.".to_string()
                } else if [
                    "which way",
                    "where should",
                    "go next",
                    "how do i get",
                    "head",
                ]
                .iter()
                .any(|w| question.contains(w))
                {
                    "Path".to_string()
                } else if question.starts_with("is this") || question.starts_with("is it") {
                    "Disambiguation.".to_string()
                } else {
                    "information".to_string()
                }
            } else if prompt.contains("The guide recalls") {
                format!(
                    "The guide confirms: it is {} and in the {}.",
                    line("colour"),
                    line("room")
                )
            } else {
                format!("The guide recalls: a {} one.", line("colour"))
            };
            let answer = serde_json::json!({
                "id": "npc",
                "object": "chat.completion",
                "choices": [{"index": 0, "finish_reason": "stop",
                             "message": {"role": "assistant", "content": reply}}],
            });
            let header = tiny_http::Header::from_bytes("Content-Type", "application/json").unwrap();
            let _ = request
                .respond(tiny_http::Response::from_string(answer.to_string()).with_header(header));
        }
    });
    (format!("http://127.0.0.1:{port}"), prompts)
}

fn npc_settings(base: &str) -> OracleSettings {
    OracleSettings {
        http_mode: sain_eval::run::oracle::HttpOracleMode::Npc,
        ..http_settings(base)
    }
}

#[test]
fn the_npc_mode_classifies_then_answers_as_the_public_npc() {
    use sain_eval::run::oracle::npc::{NO_PHRASES, YES_PHRASES};
    let (base, prompts) = serve_npc_llm();
    let oracle = OracleSource::new(&npc_settings(&base), None).unwrap();
    assert!(
        oracle.describe().contains("npc mode"),
        "{}",
        oracle.describe()
    );
    let (mut information, mut route, mut disambiguation, mut untyped) = (0, 0, 0, 0);
    for index in 0..4 {
        let run = run_with(oracle.clone(), index);
        let answered: Vec<_> = run
            .log
            .dialogue
            .iter()
            .filter(|t| t.kind.is_some())
            .collect();
        assert!(answered.len() <= PUBLIC_QUESTION_CAP as usize);
        for turn in answered {
            assert_eq!(turn.fallback, None, "{turn:?}");
            let phrase = YES_PHRASES.contains(&turn.answer.as_str())
                || NO_PHRASES.contains(&turn.answer.as_str());
            if turn.answer == "Hmm, hard to say." {
                untyped += 1;
                continue;
            }
            match turn.kind {
                Some(QuestionKind::Information) => {
                    information += 1;
                    assert!(turn.answer.starts_with("The guide confirms:"), "{turn:?}");
                }
                Some(QuestionKind::Route) => {
                    route += 1;
                    assert!(!turn.answer.contains("guide") && !phrase, "{turn:?}");
                }
                Some(QuestionKind::Disambiguation) => {
                    disambiguation += 1;
                    assert!(phrase, "{turn:?}");
                }
                None => unreachable!(),
            }
        }
    }
    assert!(
        information > 0 && route > 0,
        "{information} / {route} / {disambiguation}"
    );
    let prompts = prompts.lock().unwrap();
    let classified = prompts
        .iter()
        .filter(|p| p.contains("which of three types"))
        .count();
    let first = prompts
        .iter()
        .filter(|p| !p.contains("which of three types") && !p.contains("The guide recalls"))
        .count();
    let second = prompts
        .iter()
        .filter(|p| p.contains("The guide recalls"))
        .count();
    assert_eq!(classified, information + route + disambiguation + untyped);
    assert_eq!(
        (first, second),
        (information, information),
        "two calls per information answer"
    );
    // The information prompt carries the route description as the way to the target.
    let first_prompt = prompts
        .iter()
        .find(|p| p.contains("The way from the robot"))
        .unwrap();
    assert!(
        first_prompt.contains("room: ") && first_prompt.contains("caption: "),
        "{first_prompt}"
    );
}

#[test]
fn npc_disambiguation_says_yes_only_with_the_target_in_view_and_near() {
    use sain_eval::run::oracle::npc::{NO_PHRASES, NPC_DONE_MAX_PATH_M, YES_PHRASES};
    use sain_sim::world::EpisodeWorld;
    use sain_types::Pose2;
    let (base, _) = serve_npc_llm();
    let oracle = OracleSource::new(&npc_settings(&base), None).unwrap();
    let (mut yes, mut no) = (0, 0);
    for episode in episodes(4) {
        let config = OracleSettings::default().capped_world(&world());
        let mut world = EpisodeWorld::new(&episode, &config).unwrap();
        world.set_answerer(oracle.answerer().unwrap());
        let target = world.house().object(episode.target()).unwrap().clone();
        let centre = (target.bbox_min_m + target.bbox_max_m) / 2.0;
        let mut poses = vec![world.pose_in_world()];
        for view_point in episode.view_points_m.iter().take(3) {
            let position = glam::DVec2::from_array(*view_point);
            let yaw = (centre.y - position.y).atan2(centre.x - position.x);
            poses.push(Pose2::new(position, yaw));
        }
        for pose in poses {
            world.place(pose).unwrap();
            let truth = world.target_visible_pixels() > 0
                && world.distance_to_goal_m() < NPC_DONE_MAX_PATH_M;
            let answer = world.ask_here("Is this the one you mean?");
            if answer == "Hmm, hard to say." {
                continue;
            }
            if truth {
                yes += 1;
                assert!(YES_PHRASES.contains(&answer.as_str()), "{answer}");
            } else {
                no += 1;
                assert!(NO_PHRASES.contains(&answer.as_str()), "{answer}");
            }
        }
    }
    assert!(yes > 0 && no > 0, "{yes} yes / {no} no");
}
