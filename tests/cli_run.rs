//! End-to-end tests of `sain run` on seeded episodes of the built-in world.

use std::collections::HashSet;
use std::path::Path;

mod common;
use common::{sain, text};
use sain_sim::episode::{generate_episodes, write_episodes, EpisodeGeneratorConfig};

/// Decodes a PNG and checks that it is a real picture: a sensible size and many colours.
fn check_png(path: &Path, min_side_px: u32) -> image::RgbImage {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb8();
    assert!(
        img.width() >= min_side_px && img.height() >= min_side_px,
        "{}: {}x{}",
        path.display(),
        img.width(),
        img.height()
    );
    assert!(
        img.width() <= 4000 && img.height() <= 4000,
        "{}: {}x{}",
        path.display(),
        img.width(),
        img.height()
    );
    let colours: HashSet<[u8; 3]> = img.pixels().map(|p| p.0).collect();
    assert!(
        colours.len() >= 12,
        "{}: only {} colours",
        path.display(),
        colours.len()
    );
    img
}

fn read_json(path: &Path) -> serde_json::Value {
    let t = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&t).unwrap()
}

/// Whether the picture holds a pixel of exactly this colour.
fn has_colour(img: &image::RgbImage, rgb: [u8; 3]) -> bool {
    img.pixels().any(|p| p.0 == rgb)
}

/// Distinct colours of the time-coloured trajectory (on the line from its start colour
/// `[20, 60, 255]` to its end colour `[255, 0, 140]`) in the map part of `topdown.png`.
fn trajectory_colours(img: &image::RgbImage) -> usize {
    let map_width = img.width() - LEGEND_WIDTH_PX;
    let on_gradient = |c: [u8; 3]| {
        let t = (f64::from(c[0]) - 20.0) / 235.0;
        let g = 60.0 - 60.0 * t;
        let b = 255.0 - 115.0 * t;
        (0.0..=1.0).contains(&t)
            && (f64::from(c[1]) - g).abs() <= 1.0
            && (f64::from(c[2]) - b).abs() <= 1.0
    };
    img.enumerate_pixels()
        .filter(|(x, _, p)| *x < map_width && on_gradient(p.0))
        .map(|(_, _, p)| p.0)
        .collect::<HashSet<_>>()
        .len()
}

/// Width of the legend panel at the right of `topdown.png`, pixels.
const LEGEND_WIDTH_PX: u32 = 250;

/// Whether the map part of `topdown.png` (left of the legend) holds this colour.
fn map_has_colour(img: &image::RgbImage, rgb: [u8; 3]) -> bool {
    let map_width = img.width() - LEGEND_WIDTH_PX;
    img.enumerate_pixels()
        .any(|(x, _, p)| x < map_width && p.0 == rgb)
}

#[test]
fn sain_d_runs_a_generated_episode_and_draws_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    // Episode 2 of the default set (`sain demo`'s): short, with information and route questions.
    let r = sain(&[
        "run",
        "--index",
        "2",
        "--variant",
        "sain-d",
        "--trace",
        "--out",
        out.to_str().unwrap(),
    ]);
    let t = text(&r);
    assert!(r.status.success(), "{t}");
    assert!(t.contains("variant sain-d (SAIN-D)"), "{t}");
    assert!(t.contains("information    Q:"), "{t}");
    for key in [
        "SPL",
        "oracle success",
        "NE",
        "steps",
        "model calls",
        "wall time",
    ] {
        assert!(t.contains(key), "{key} missing: {t}");
    }

    let top = check_png(&out.join("topdown.png"), 300);
    // The legend, and on the map the information marker and the trajectory's start colour.
    assert!(has_colour(&top, [255, 235, 0]), "no legend");
    assert!(map_has_colour(&top, [255, 235, 0]), "no information marker");
    let n = trajectory_colours(&top);
    assert!(n >= 10, "{n} trajectory colours");
    // The ground-truth plan marks the questions too (the plan itself has no such yellow).
    let world = check_png(&out.join("world.png"), 300);
    assert!(
        has_colour(&world, [255, 235, 0]),
        "no information marker on the plan"
    );

    let record = read_json(&out.join("episode.json"));
    assert_eq!(record["variant"], "sain-d");
    let dialogue = record["dialogue"].as_array().unwrap();
    assert!(!dialogue.is_empty(), "{record}");
    assert_eq!(dialogue[0]["kind"], "information", "{record}");
    assert!(!dialogue[0]["answer"].as_str().unwrap().is_empty());
    let questions = record["questions"].as_array().unwrap();
    assert_eq!(questions.len(), dialogue.len(), "{record}");
    assert!(questions[0]["position_in_odom_m"].as_array().unwrap().len() == 2);
    let steps = record["metrics"]["steps"].as_u64().unwrap();
    assert!(steps > 0 && steps <= 500, "{record}");
    let total_q: u64 = ["information", "route", "disambiguation"]
        .iter()
        .map(|k| record["metrics"]["questions"][k].as_u64().unwrap())
        .sum();
    assert_eq!(total_q as usize, dialogue.len(), "{record}");
    assert!(record["model_calls"].as_u64().unwrap() > 0);
    for c in record["candidates"].as_array().unwrap() {
        let label = c["label"].as_str().unwrap();
        assert!(
            ["unverified", "pending", "confirmed", "rejected"].contains(&label),
            "{label}"
        );
    }

    // One trace per agent step: every counted step and every question.
    let traces = std::fs::read_to_string(out.join("trace.jsonl")).unwrap();
    let lines: Vec<serde_json::Value> = traces
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert!(
        lines.len() as u64 >= steps,
        "{} traces, {steps} steps",
        lines.len()
    );
    assert!(lines.iter().all(|l| l.get("phase").is_some()));
    let asked = lines.iter().filter(|l| !l["question"].is_null()).count();
    assert_eq!(asked, dialogue.len());
}

#[test]
fn fbe_runs_from_an_episode_file_by_id() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("eps.jsonl.gz");
    let episodes = generate_episodes(2, 0, &EpisodeGeneratorConfig::default()).unwrap();
    write_episodes(&file, &episodes).unwrap();
    let out = dir.path().join("fbe");
    let r = sain(&[
        "run",
        "--episodes",
        file.to_str().unwrap(),
        "--episode-id",
        &episodes[1].episode_id,
        "--variant",
        "fbe",
        "--out",
        out.to_str().unwrap(),
    ]);
    let t = text(&r);
    assert!(r.status.success(), "{t}");
    assert!(t.contains("dialogue: (no questions)"), "{t}");
    let top = check_png(&out.join("topdown.png"), 300);
    assert!(has_colour(&top, [255, 235, 0]), "no legend");
    assert!(
        !map_has_colour(&top, [255, 235, 0]),
        "a question marker without questions"
    );
    let n = trajectory_colours(&top);
    assert!(n >= 5, "{n} trajectory colours");
    let world = check_png(&out.join("world.png"), 300);
    assert!(
        !has_colour(&world, [255, 235, 0]),
        "a question marker without questions"
    );
    assert!(!out.join("trace.jsonl").exists());
    let record = read_json(&out.join("episode.json"));
    assert_eq!(record["episode_id"], episodes[1].episode_id.as_str());
    assert_eq!(record["variant"], "fbe");
    assert!(record["dialogue"].as_array().unwrap().is_empty());
    let trajectory = record["trajectory_in_world_m"].as_array().unwrap();
    assert_eq!(
        trajectory.len() as u64,
        record["metrics"]["steps"].as_u64().unwrap() + 1
    );
}

#[test]
fn bad_run_inputs_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x");
    let out_s = out.to_str().unwrap();

    let r = sain(&["run", "--variant", "sain-x", "--out", out_s]);
    assert!(!r.status.success());
    let t = text(&r);
    for name in [
        "sain-x",
        "fbe",
        "vlfm",
        "sain-d",
        "balanced",
        "no-vqa-filter",
    ] {
        assert!(t.contains(name), "{name} missing: {t}");
    }
    assert!(
        !out.exists(),
        "an unknown variant should fail before writing anything"
    );

    let r = sain(&["run", "--help"]);
    let t = text(&r);
    assert!(t.contains("info-route") && t.contains("no-history"), "{t}");

    let r = sain(&["run", "--count", "3", "--index", "7", "--out", out_s]);
    assert!(!r.status.success());
    let t = text(&r);
    assert!(t.contains("index 7") && t.contains("3 episodes"), "{t}");

    let missing = dir.path().join("missing.jsonl");
    let r = sain(&[
        "run",
        "--episodes",
        missing.to_str().unwrap(),
        "--out",
        out_s,
    ]);
    assert!(!r.status.success());
    let t = text(&r);
    assert!(
        t.contains("missing.jsonl") && t.contains("cannot read"),
        "{t}"
    );

    let bad = dir.path().join("bad.jsonl");
    std::fs::write(&bad, "not json\n").unwrap();
    let r = sain(&["run", "--episodes", bad.to_str().unwrap(), "--out", out_s]);
    assert!(!r.status.success());
    assert!(text(&r).contains("bad.jsonl"), "{}", text(&r));
}

/// `sain run --index 2` with at most `max_steps` steps and `flag PATH` (an output option),
/// writing the run to `out`; returns the output and the config file (for a second run).
fn run_episode_2_with(
    dir: &Path,
    max_steps: u32,
    flag: &str,
    path: &Path,
    out: &Path,
) -> (std::process::Output, std::path::PathBuf) {
    let config = dir.join("c.toml");
    std::fs::write(&config, format!("[world]\nmax_steps = {max_steps}\n")).unwrap();
    let r = sain(&[
        "--config",
        config.to_str().unwrap(),
        "run",
        "--index",
        "2",
        flag,
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    (r, config)
}

#[test]
fn run_writes_the_episode_as_a_video_of_one_frame_per_step() {
    use image::AnimationDecoder;
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let video = dir.path().join("episode.gif");
    let (r, config) = run_episode_2_with(dir.path(), 40, "--video", &video, &out);
    let t = text(&r);
    assert!(r.status.success(), "{t}");
    let record = read_json(&out.join("episode.json"));
    let steps = record["metrics"]["steps"].as_u64().unwrap();
    let questions = record["dialogue"].as_array().unwrap().len() as u64;
    assert!(questions > 0, "{record}");
    let file = std::io::BufReader::new(std::fs::File::open(&video).unwrap());
    let frames = image::codecs::gif::GifDecoder::new(file)
        .unwrap()
        .into_frames()
        .collect_frames()
        .unwrap();
    // One frame per agent step: every counted action and every question.
    assert_eq!(frames.len() as u64, steps + questions, "{t}");
    assert!(t.contains(&format!("({} frames)", frames.len())), "{t}");
    let first = frames[0].buffer();
    let last = frames[frames.len() - 1].buffer();
    assert_eq!((first.width(), first.height()), (960, 480));
    // The view and the map change over the episode.
    let differing = first
        .pixels()
        .zip(last.pixels())
        .filter(|(a, b)| a != b)
        .count();
    assert!(differing > 10_000, "{differing} pixels differ");
    std::fs::write(&config, "").unwrap();
    let r = sain(&[
        "run",
        "--video",
        dir.path().join("no/such/dir/v.gif").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!r.status.success());
    assert!(text(&r).contains("--video"), "{}", text(&r));
}

#[test]
fn run_writes_a_step_timeline_of_every_layer() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let timeline = dir.path().join("timeline");
    let (r, _) = run_episode_2_with(dir.path(), 30, "--timeline", &timeline, &out);
    let t = text(&r);
    assert!(r.status.success(), "{t}");
    let record = read_json(&out.join("episode.json"));
    let steps = record["metrics"]["steps"].as_u64().unwrap();
    let questions = record["dialogue"].as_array().unwrap().len() as u64;
    let index = std::fs::read_to_string(timeline.join("timeline.jsonl")).unwrap();
    let lines: Vec<serde_json::Value> = index
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines[0]["format"], "sain-timeline");
    let mut agent_steps = std::collections::BTreeSet::new();
    let mut entities = std::collections::BTreeSet::new();
    let arrays_len = std::fs::metadata(timeline.join("timeline.bin"))
        .unwrap()
        .len();
    for line in &lines[1..] {
        if let Some(step) = line["step"]["agent_step"].as_u64() {
            agent_steps.insert(step);
        }
        entities.insert(line["entity"].as_str().unwrap().to_string());
        for spec in line["arrays"]
            .as_object()
            .into_iter()
            .flat_map(|a| a.values())
        {
            let end = spec["offset"].as_u64().unwrap() + spec["bytes"].as_u64().unwrap();
            assert!(end <= arrays_len, "{spec}");
        }
    }
    assert_eq!(agent_steps.len() as u64, steps + questions);
    for entity in [
        "camera/rgb",
        "camera/depth",
        "map/obstacles",
        "map/value",
        "map/frontiers",
        "map/trajectory",
        "dialogue",
        "agent/status",
    ] {
        assert!(entities.contains(entity), "{entity} not in {entities:?}");
    }
    assert!(t.contains(&format!("({} steps,", steps + questions)), "{t}");

    // A folder that cannot be made is named, and nothing is run.
    let blocker = dir.path().join("file");
    std::fs::write(&blocker, "x").unwrap();
    let bad = blocker.join("timeline");
    let r = sain(&["run", "--index", "2", "--timeline", bad.to_str().unwrap()]);
    assert!(!r.status.success());
    assert!(
        text(&r).contains("--timeline") && text(&r).contains("file"),
        "{}",
        text(&r)
    );
}
