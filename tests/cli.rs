//! End-to-end tests of the `sain` binary on the built-in world.

use std::path::Path;

mod common;
use common::{sain, text};

#[test]
fn generate_check_render_and_play_one_episode() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("eps.jsonl.gz");
    let file_s = file.to_str().unwrap();
    let out = sain(&[
        "episodes", "generate", "--count", "4", "--seed", "3", "--out", file_s,
    ]);
    assert!(out.status.success(), "{}", text(&out));
    assert!(text(&out).contains("wrote 4 episodes"), "{}", text(&out));

    let out = sain(&["episodes", "check", file_s]);
    assert!(out.status.success(), "{}", text(&out));

    // Same seed, same file content.
    let again = dir.path().join("again.jsonl.gz");
    let out = sain(&[
        "episodes",
        "generate",
        "--count",
        "4",
        "--seed",
        "3",
        "--out",
        again.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let read = |p: &Path| sain_sim::episode::read_episodes(p).unwrap();
    assert_eq!(read(&file), read(&again));

    let render_dir = dir.path().join("render");
    let out = sain(&[
        "render",
        "--episodes",
        file_s,
        "--episode",
        "0",
        "--out",
        render_dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    let id = read(&file)[0].episode_id.clone();
    for suffix in ["start_rgb", "start_depth_mm", "start_instances", "topdown"] {
        let p = render_dir.join(format!("{id}_{suffix}.png"));
        let img = image::open(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert!(img.width() > 100 && img.height() > 100);
    }

    let out = sain(&[
        "play",
        "--episodes",
        file_s,
        "--episode",
        "0",
        "--actions",
        "ask: What does it look like?; ask: Which way should I go?; l*2; f*3; stop",
    ]);
    assert!(out.status.success(), "{}", text(&out));
    let t = text(&out);
    assert!(t.contains("Q (information)"), "{t}");
    assert!(t.contains("Q (route)"), "{t}");
    assert!(t.contains("\"steps\": 6"), "{t}");
}

#[test]
fn bad_inputs_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.jsonl");
    std::fs::write(&bad, "{\"schema_version\": 1, \"episode_id\": 3}\n").unwrap();
    let out = sain(&["episodes", "check", bad.to_str().unwrap()]);
    assert!(!out.status.success());
    let t = text(&out);
    assert!(t.contains("bad.jsonl:1") && t.contains("episode_id"), "{t}");

    let cfg = dir.path().join("bad.toml");
    std::fs::write(&cfg, "[world.camera]\nhfov_deg = 500.0\n").unwrap();
    let out = sain(&["--config", cfg.to_str().unwrap(), "config"]);
    assert!(!out.status.success());
    assert!(text(&out).contains("hfov_deg"), "{}", text(&out));

    let cfg = dir.path().join("typo.toml");
    std::fs::write(&cfg, "[world]\nmax_stepz = 3\n").unwrap();
    let out = sain(&["--config", cfg.to_str().unwrap(), "config"]);
    assert!(!out.status.success());
    assert!(text(&out).contains("max_stepz"), "{}", text(&out));

    let out = sain(&["play", "--episodes", "/nonexistent.jsonl", "--actions", "f"]);
    assert!(!out.status.success());
    assert!(text(&out).contains("/nonexistent.jsonl"), "{}", text(&out));
}

#[test]
fn a_closed_pipe_ends_the_tool_quietly() {
    use std::io::{BufRead, BufReader};
    use std::process::{Command, Stdio};
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("eps.jsonl");
    let out = sain(&[
        "episodes",
        "generate",
        "--count",
        "30",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    // `sain episodes list FILE | head -1`, many times over so the pipe closes mid-output.
    for _ in 0..3 {
        let mut child = Command::new(env!("CARGO_BIN_EXE_sain"))
            .args(["episodes", "list", file.to_str().unwrap()])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut first = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut first)
            .unwrap();
        assert!(first.contains("index"), "{first}");
        let output = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}

/// `sain bag export` then `sain bag run` on the bag, answering at the terminal, with the
/// video and the timeline: the outputs of `sain run`, the view of each question saved.
#[test]
fn a_bag_exported_from_an_episode_runs_with_answers_typed_video_and_timeline() {
    use std::io::Write as _;
    use std::process::{Command, Stdio};
    let dir = tempfile::tempdir().unwrap();
    let file = common::episode_file(dir.path(), 1);
    let bag = dir.path().join("bag");
    let out = sain(&[
        "bag",
        "export",
        "--episodes",
        file.to_str().unwrap(),
        "--episode",
        "0",
        "--out",
        bag.to_str().unwrap(),
        "--max-frames",
        "16",
        "--depth-encoding",
        "16UC1",
    ]);
    assert!(out.status.success(), "{}", text(&out));
    assert!(bag.join("metadata.yaml").is_file() && bag.join("bag_0.mcap").is_file());
    let again = sain(&[
        "bag",
        "export",
        "--episodes",
        file.to_str().unwrap(),
        "--out",
        bag.to_str().unwrap(),
    ]);
    assert!(
        !again.status.success() && text(&again).contains("exists"),
        "{}",
        text(&again)
    );

    let config = dir.path().join("robot.toml");
    std::fs::write(
        &config,
        "[robot.camera]\ntranslation_m = [0.0, 0.0, 1.25]\nmax_depth_m = 10.0\n[models.failure]\nmax_failure_share = 1.0\n",
    )
    .unwrap();
    let run = dir.path().join("run");
    let (video, timeline) = (run.join("episode.gif"), run.join("timeline"));
    let mut child = Command::new(env!("CARGO_BIN_EXE_sain"))
        .args([
            "--config",
            config.to_str().unwrap(),
            "bag",
            "run",
            bag.to_str().unwrap(),
            "--terminal",
        ])
        .args([
            "--out",
            run.to_str().unwrap(),
            "--video",
            video.to_str().unwrap(),
        ])
        .args(["--timeline", timeline.to_str().unwrap()])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    {
        let mut stdin = child.stdin.take().unwrap();
        for _ in 0..6 {
            writeln!(stdin, "It is a red chair in the kitchen.").unwrap();
        }
    }
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{}", text(&out));
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("robot_run.json")).unwrap())
            .unwrap();
    assert_eq!(record["counted_steps"], 16, "{record}");
    assert_eq!(record["end"], "bag_ended");
    let dialogue = record["dialogue"].as_array().unwrap();
    assert!(!dialogue.is_empty(), "the agent asks at the start");
    assert_eq!(dialogue[0]["answer"], "It is a red chair in the kitchen.");
    assert!(
        run.join("question_00.png").is_file(),
        "the view of the first question is saved"
    );
    assert!(run.join("maps/obstacle_flags.npy").is_file() && run.join("topdown.png").is_file());
    let gif = std::fs::read(&video).unwrap();
    assert!(gif.starts_with(b"GIF89a"));
    assert!(timeline.join("timeline.jsonl").is_file());
}

/// The configuration that `sain config` prints for a file setting every optional section, so
/// that the keys left unset by default are printed too.
const EVERY_SECTION_CONFIG: &str = r#"
[world]
max_questions = 5
odometry_precision = "float32"

[world.habitat_start]
position_m = [3.7, 0.17, -8.3]
yaw_rad = 2.1

[agent.dialogue.budget]
route = 3
disambiguation = 3
total = 5

[models]
perception = "http"
vlm = "http"
language = "http"

[models.http.openai.transport]
api_key_env = "SAIN_API_KEY"

[models.http.detectors]
grounding_dino_url = "http://localhost:12181/gdino"
mobile_sam_url = "http://localhost:12183/mobile_sam"
blip2itm_url = "http://localhost:12182/blip2itm"

[models.http.detectors.transport]
api_key_env = "SAIN_API_KEY"

[oracle]
kind = "http"
http_mode = "npc"

[oracle.http.transport]
api_key_env = "SAIN_API_KEY"
"#;

/// Every dotted key of a printed configuration (tables and arrays of tables included), with
/// its value; the entries of an array of tables share the array's key.
fn dotted_keys(prefix: &str, table: &toml::Table, keys: &mut Vec<(String, toml::Value)>) {
    for (name, value) in table {
        let key = if prefix.is_empty() {
            name.clone()
        } else {
            format!("{prefix}.{name}")
        };
        keys.push((key.clone(), value.clone()));
        match value {
            toml::Value::Table(inner) => dotted_keys(&key, inner, keys),
            toml::Value::Array(items) => {
                for item in items {
                    if let toml::Value::Table(inner) = item {
                        dotted_keys(&key, inner, keys);
                    }
                }
            }
            _ => {}
        }
    }
}

/// The cells of a Markdown table row (`\|` is a literal bar).
fn table_cells(row: &str) -> Vec<String> {
    let mut cells = vec![String::new()];
    let mut chars = row.trim().trim_start_matches('|').chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\\' if chars.peek() == Some(&'|') => {
                cells.last_mut().unwrap().push('|');
                chars.next();
            }
            '|' => cells.push(String::new()),
            _ => cells.last_mut().unwrap().push(c),
        }
    }
    cells.pop();
    cells.iter().map(|c| c.trim().to_string()).collect()
}

/// Whether two TOML values are equal, floats within a relative 1e-6 (an `f32` setting is
/// printed with the digits of its `f64` widening).
fn same_value(a: &toml::Value, b: &toml::Value) -> bool {
    use toml::Value::{Array, Float, Integer, Table};
    match (a, b) {
        (Float(x), Float(y)) => (x - y).abs() <= 1e-6 * x.abs().max(y.abs()).max(1.0),
        (Integer(x), Integer(y)) => x == y,
        (Array(x), Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(x, y)| same_value(x, y))
        }
        (Table(x), Table(y)) => {
            x.len() == y.len()
                && x.iter()
                    .all(|(k, v)| y.get(k).is_some_and(|w| same_value(v, w)))
        }
        _ => a == b,
    }
}

/// docs/config-keys.md lists every key `sain config` prints and no other, each under its
/// section; a default written as one code span is the printed default.
#[test]
fn the_key_reference_lists_every_key_of_sain_config_with_its_default() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("every.toml");
    std::fs::write(&file, EVERY_SECTION_CONFIG).unwrap();
    let printed = |args: &[&str]| {
        let out = sain(args);
        assert!(out.status.success(), "{}", text(&out));
        let table: toml::Table = toml::from_str(&String::from_utf8_lossy(&out.stdout)).unwrap();
        let mut keys = Vec::new();
        dotted_keys("", &table, &mut keys);
        keys
    };
    let defaults: std::collections::BTreeMap<String, toml::Value> =
        printed(&["config"]).into_iter().collect();
    let every = printed(&["--config", file.to_str().unwrap(), "config"]);
    let mut set_by_file = Vec::new();
    dotted_keys(
        "",
        &toml::from_str(EVERY_SECTION_CONFIG).unwrap(),
        &mut set_by_file,
    );
    let set_by_file: std::collections::BTreeSet<String> =
        set_by_file.into_iter().map(|(k, _)| k).collect();
    let all: std::collections::BTreeMap<String, toml::Value> =
        every.iter().cloned().chain(defaults.clone()).collect();

    // Sections are the `[a.b]` / `[[a.b]]` code spans of a heading; rows are `| `key` | ...`.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/config-keys.md");
    let doc = std::fs::read_to_string(&path).unwrap();
    let mut sections: Vec<String> = Vec::new();
    let mut headings = std::collections::BTreeSet::new();
    let mut rows = Vec::new();
    let mut in_code = false;
    for line in doc.lines() {
        if line.starts_with("```") {
            in_code = !in_code;
            continue;
        }
        if in_code {
            continue;
        }
        if line.starts_with('#') {
            sections = line
                .split('`')
                .skip(1)
                .step_by(2)
                .filter_map(|span| {
                    let name = span.trim_start_matches('[').trim_end_matches(']');
                    (span.starts_with('[') && span.ends_with(']')).then(|| name.to_string())
                })
                .collect();
            headings.extend(sections.iter().cloned());
        } else if line.starts_with("| `") {
            let cells = table_cells(line);
            assert!(
                cells.len() == 4,
                "{}: not key | type | default | meaning: {line}",
                path.display()
            );
            let key = cells[0].trim_matches('`');
            for section in &sections {
                rows.push((format!("{section}.{key}"), cells[2].clone()));
            }
        }
    }
    let documented: std::collections::BTreeSet<&String> = rows.iter().map(|(k, _)| k).collect();

    let mut problems = Vec::new();
    for (key, _) in &every {
        let covered = headings.contains(key)
            || documented.contains(key)
            || documented.iter().any(|d| key.starts_with(&format!("{d}.")));
        if !covered {
            problems.push(format!(
                "`{key}` is printed by `sain config` but not documented"
            ));
        }
    }
    for key in headings.iter().chain(documented.iter().copied()) {
        if !all.contains_key(key) {
            problems.push(format!(
                "`{key}` is documented but `sain config` has no such key"
            ));
        }
    }
    for (key, cell) in &rows {
        if !all.contains_key(key) {
            continue;
        }
        let Some(literal) = cell.strip_prefix('`').and_then(|c| c.strip_suffix('`')) else {
            continue;
        };
        if literal.contains('`') {
            continue;
        }
        let Some(printed) = defaults
            .get(key)
            .or_else(|| all.get(key).filter(|_| !set_by_file.contains(key)))
        else {
            problems.push(format!(
                "`{key}`: a default of `{literal}` for a key without one"
            ));
            continue;
        };
        match toml::from_str::<toml::Table>(&format!("v = {literal}")) {
            Ok(parsed) if same_value(&parsed["v"], printed) => {}
            _ => problems.push(format!(
                "`{key}`: documented default `{literal}`, `sain config` prints `{printed}`"
            )),
        }
    }
    assert!(
        problems.is_empty(),
        "{}:\n{}",
        path.display(),
        problems.join("\n")
    );
}
