//! `sain run`: runs one episode with one agent variant in the built-in world, prints the
//! dialogue and the metrics, and draws what happened.
//!
//! Writes into the output folder:
//! - `topdown.png`: the agent's own maps in the odometry frame, cropped to the explored area
//!   and scaled up: explored free space tinted by the value map V, obstacles, unknown space,
//!   room boundaries and labels, graph edges and branch/leaf nodes, route corridors C* and
//!   history corridors C-bar, object candidates by label, the trajectory coloured by time,
//!   question markers by kind where they were asked, start and end, and a legend.
//! - `world.png`: the ground-truth house plan (world frame) with the trajectory, the shortest
//!   path, the target and its view points, and the questions where they were asked (the
//!   evaluation may read the world; the agent may not).
//! - `episode.json`: episode, variant, metrics, dialogue, questions with odometry positions,
//!   target facts and the final candidate labels.
//! - `trace.jsonl` with `--trace`: one JSON step trace per line.

use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::Args;
use sain_core::agent::{apply_variant, find_variant, VARIANTS};
use sain_eval::report::pictures::{draw_agent_maps, draw_ground_truth, EpisodeVideo, PictureTitle};
use sain_eval::report::timeline::EpisodeTimeline;
use sain_eval::run::agent_run::{run_agent_watched, AgentRun, RunOptions};
use sain_eval::run::model_set::ModelSource;
use sain_eval::run::oracle::{OracleKind, OracleSource, TerminalOracle};
use sain_eval::run::outcome::{score_log, ScoredEpisode};
use sain_eval::SuccessConfig;
use sain_sim::episode::{generate_episodes, read_episodes, Episode};
use sain_types::QuestionKind;
use serde::Serialize;

use crate::config::SainConfig;

/// Arguments of `sain run`.
#[derive(Debug, Clone, Args)]
pub struct RunArgs {
    /// Episode file (JSON Lines, gzip if it ends in .gz). Without it, the episodes are
    /// generated from the configuration with --count and --seed, like `sain demo`.
    #[arg(long, value_name = "FILE")]
    pub episodes: Option<PathBuf>,
    /// Episodes to generate when no file is given.
    #[arg(long, default_value_t = 20)]
    pub count: usize,
    /// Seed of the generated set when no file is given.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Index of the episode in the file or set (0-based).
    #[arg(long, default_value_t = 0, conflicts_with = "episode_id")]
    pub index: usize,
    /// Id of the episode (instead of --index).
    #[arg(long, value_name = "ID")]
    pub episode_id: Option<String>,
    /// Agent variant (the list is in `variant_help`).
    #[arg(
        long,
        value_name = "NAME",
        default_value = "sain-d",
        help = variant_names_help(),
        long_help = variant_help()
    )]
    pub variant: String,
    /// Output folder (created if needed).
    #[arg(long, short, default_value = "out/run")]
    pub out: PathBuf,
    /// Also write every step's trace to trace.jsonl.
    #[arg(long)]
    pub trace: bool,
    /// Also write the episode as an animated GIF, one frame per step: the view, the agent's
    /// map with frontier scores, candidates and corridors, and the question and answer.
    #[arg(long, value_name = "FILE.gif")]
    pub video: Option<PathBuf>,
    /// Also write the step timeline to DIR (every layer of every step: frames, detections,
    /// maps, frontier scores with their factors, corridors, dialogue), for rerun: `python -m
    /// sain_nav.timeline DIR -o episode.rrd`, then `rerun episode.rrd`.
    #[arg(long, value_name = "DIR")]
    pub timeline: Option<PathBuf>,
    /// Who answers the questions, instead of the config's `[oracle] kind`: `rules` (the
    /// world's), `http` (the LLM of `[oracle.http]`) or `human` (you: each question is
    /// shown with the agent's view saved as OUT/question_NN.png, and you type the answer).
    #[arg(long, value_name = "KIND", value_parser = ["rules", "http", "human"])]
    pub oracle: Option<String>,
    /// Record or replay the model requests.
    #[command(flatten)]
    pub tape: super::model_tape::ModelTapeArgs,
}

/// The oracle of `sain run`: the config's, or the kind `--oracle` names (a person answers
/// at this terminal).
fn oracle_source(args: &RunArgs, config: &SainConfig) -> Result<OracleSource> {
    let mut settings = config.oracle.clone();
    if let Some(kind) = &args.oracle {
        settings.kind = match kind.as_str() {
            "http" => OracleKind::Http,
            "human" => OracleKind::Human,
            _ => OracleKind::Rules,
        };
        if settings.kind != OracleKind::Http {
            settings.http = None;
        }
    }
    let terminal = (settings.kind == OracleKind::Human).then(|| TerminalOracle::stdio(&args.out));
    OracleSource::new(&settings, terminal).context("cannot set up the oracle")
}

/// The short help of `--variant`: the preset names.
fn variant_names_help() -> String {
    let names: Vec<&str> = VARIANTS.iter().map(|p| p.name).collect();
    format!("Agent variant: {}", names.join(", "))
}

/// The long help of `--variant`: every preset with its row label in the paper's tables.
fn variant_help() -> String {
    let mut s = String::from("Agent variant. Known variants (row label in the paper's tables):");
    for p in &VARIANTS {
        s.push_str(&format!("\n  {:<24} {}", p.name, p.label));
    }
    s
}

/// One question/answer pair, for `episode.json`.
#[derive(Serialize)]
struct DialogueRecord<'a> {
    step_index: u32,
    kind: Option<&'static str>,
    question: &'a str,
    answer: &'a str,
    #[serde(skip_serializing_if = "Option::is_none")]
    fallback: Option<&'a str>,
}

/// One question with where the agent asked it, for `episode.json`.
#[derive(Serialize)]
struct QuestionRecord<'a> {
    kind: &'static str,
    step_index: u32,
    position_in_odom_m: [f64; 2],
    question: &'a str,
    answer: Option<&'a str>,
}

/// One object candidate at the end of the episode, for `episode.json`.
#[derive(Serialize)]
struct CandidateRecord<'a> {
    id: u32,
    category: &'a str,
    label: &'static str,
    centroid_in_odom_m: [f64; 3],
    points: usize,
    frames_seen: usize,
}

/// `episode.json` of `sain run` (the benchmark's per-episode record is `sain_eval::store::records::EpisodeRecord`).
#[derive(Serialize)]
struct EpisodeJson<'a> {
    episode_id: &'a str,
    instruction: &'a str,
    house_seed: u64,
    target_category: &'a str,
    variant: &'a str,
    variant_label: &'a str,
    metrics: &'a ScoredEpisode,
    model_calls: u64,
    model_cost: &'a sain_models::CostSnapshot,
    wall_time_s: f64,
    dialogue: Vec<DialogueRecord<'a>>,
    questions: Vec<QuestionRecord<'a>>,
    facts: Option<&'a sain_models::TargetFacts>,
    candidates: Vec<CandidateRecord<'a>>,
    trajectory_in_world_m: Vec<[f64; 2]>,
}

/// Runs `sain run`.
pub fn run(args: &RunArgs, config: &SainConfig) -> Result<()> {
    // Check the variant and reach the model servers before any work, so that a typo or a
    // server that is down fails at once.
    let agent_config = apply_variant(&args.variant, &config.agent)?;
    let source = ModelSource::new(&config.models).context("cannot build the model backends")?;
    let oracle = oracle_source(args, config)?;
    let (source, oracle, tape) = args.tape.apply(source, oracle)?;
    source.reach()?;
    oracle.reach()?;
    let preset = find_variant(&args.variant).context("variant vanished from the presets")?;
    let episode = choose_episode(args, config)?;
    fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create the output folder {}", args.out.display()))?;

    outln!(
        "episode {} (house {}): {}",
        episode.episode_id,
        episode.house_seed,
        episode.instruction
    );
    outln!("variant {} ({})", preset.name, preset.label);
    if oracle.kind() != OracleKind::Rules {
        let cap = oracle.kind().capped_world(&config.world).max_questions;
        outln!(
            "oracle {}{}",
            oracle.describe(),
            cap.map(|c| format!(", at most {c} questions"))
                .unwrap_or_default()
        );
    }
    let started = Instant::now();
    let options = RunOptions {
        keep_traces: args.trace,
        oracle,
        ..Default::default()
    };
    let mut video = match &args.video {
        Some(path) => Some(
            EpisodeVideo::create(path, &format!("{} {}", preset.label, episode.episode_id))
                .context("--video")?,
        ),
        None => None,
    };
    let mut video_error = None;
    let mut timeline = match &args.timeline {
        Some(dir) => Some(
            EpisodeTimeline::create(dir, &format!("{} {}", preset.label, episode.episode_id))
                .context("--timeline")?,
        ),
        None => None,
    };
    let mut timeline_error = None;
    let run = run_agent_watched(
        &episode,
        agent_config,
        &config.world,
        &source,
        &options,
        &mut |step| {
            if let (Some(v), None) = (video.as_mut(), &video_error) {
                video_error = v.add_step(step).err();
            }
            if let (Some(t), None) = (timeline.as_mut(), &timeline_error) {
                timeline_error = t.add_step(step).err();
            }
        },
    )
    .with_context(|| format!("running {} on {}", args.variant, episode.episode_id))?;
    if let Some(error) = video_error {
        return Err(error).context("writing the --video");
    }
    if let Some(error) = timeline_error {
        return Err(error).context("writing the --timeline");
    }
    let wall_time_s = started.elapsed().as_secs_f64();
    let scored = score_log(&episode.episode_id, &run.log, &SuccessConfig::default())
        .context("scoring the episode")?;

    print_dialogue(&run)?;
    print_metrics(&scored, &run, wall_time_s)?;

    let title = PictureTitle {
        variant: preset.label.to_string(),
        episode_id: episode.episode_id.clone(),
        outcome: if scored.metrics.success {
            "SUCCESS".into()
        } else {
            match scored.metrics.failure {
                Some(f) => format!("FAIL {}", failure_name(f)),
                None => "FAIL".into(),
            }
        },
        spl: scored.metrics.spl,
        steps: scored.metrics.steps,
        questions: scored.metrics.questions.total(),
    };
    let topdown = draw_agent_maps(&run, &title).context("drawing the agent's maps")?;
    let topdown_path = args.out.join("topdown.png");
    topdown.save(&topdown_path)?;
    let world_path = args.out.join("world.png");
    let world =
        draw_ground_truth(&episode, &run, &config.world).context("drawing the ground truth")?;
    world.save(&world_path)?;
    let (ww, wh) = (world.width(), world.height());
    let json_path = args.out.join("episode.json");
    write_record(&json_path, &episode, preset, &scored, &run, wall_time_s)?;
    outln!("wrote:");
    outln!(
        "  {} ({}x{})",
        topdown_path.display(),
        topdown.width(),
        topdown.height()
    );
    outln!("  {} ({ww}x{wh})", world_path.display());
    outln!("  {}", json_path.display());
    if let (Some(v), Some(path)) = (video, &args.video) {
        let frames = v.finish().context("writing the --video")?;
        outln!("  {} ({frames} frames)", path.display());
    }
    if let (Some(t), Some(dir)) = (timeline, &args.timeline) {
        let (steps, items) = t.finish().context("writing the --timeline")?;
        outln!("  {} ({steps} steps, {items} items)", dir.display());
    }
    if args.trace {
        let trace_path = args.out.join("trace.jsonl");
        write_traces(&trace_path, &run)?;
        outln!("  {} ({} steps)", trace_path.display(), run.traces.len());
    }
    super::model_tape::finish(tape.as_ref())
}

/// The episode asked for: from the file, or from the generated set.
fn choose_episode(args: &RunArgs, config: &SainConfig) -> Result<Episode> {
    let (episodes, source) = match &args.episodes {
        Some(path) => (
            read_episodes(path)
                .with_context(|| format!("cannot read the episode file {}", path.display()))?,
            path.display().to_string(),
        ),
        None => (
            generate_episodes(args.count, args.seed, &config.episodes).with_context(|| {
                format!("generating {} episodes with seed {}", args.count, args.seed)
            })?,
            format!(
                "the generated set (--count {} --seed {})",
                args.count, args.seed
            ),
        ),
    };
    select_episode(&episodes, &source, args.index, args.episode_id.as_deref())
}

/// Picks an episode by id (when given) or by index, with errors that name the source.
fn select_episode(
    episodes: &[Episode],
    source: &str,
    index: usize,
    id: Option<&str>,
) -> Result<Episode> {
    if let Some(id) = id {
        return episodes
            .iter()
            .find(|e| e.episode_id == id)
            .cloned()
            .with_context(|| format!("{source} has no episode with id {id:?}"));
    }
    match episodes.get(index) {
        Some(e) => Ok(e.clone()),
        None if episodes.is_empty() => bail!("{source} holds no episodes"),
        None => bail!(
            "episode index {index} is out of range: {source} holds {} episodes (valid indices 0..={})",
            episodes.len(),
            episodes.len() - 1
        ),
    }
}

fn failure_name(f: sain_eval::FailureKind) -> String {
    serde_json::to_value(f)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_else(|| format!("{f:?}"))
}

fn print_dialogue(run: &AgentRun) -> Result<()> {
    outln!();
    if run.log.dialogue.is_empty() {
        outln!("dialogue: (no questions)");
        return Ok(());
    }
    outln!("dialogue:");
    for turn in &run.log.dialogue {
        let kind = turn.kind.map_or("refused", QuestionKind::name);
        outln!(
            "  step {:>4}  {:<14} Q: {}",
            turn.step_index,
            kind,
            turn.question
        );
        outln!("  {:>4}       {:<14} A: {}", "", "", turn.answer);
        if let Some(why) = &turn.fallback {
            outln!(
                "  {:>4}       {:<14}    (answered by the rules: {why})",
                "",
                ""
            );
        }
    }
    Ok(())
}

fn print_metrics(scored: &ScoredEpisode, run: &AgentRun, wall_time_s: f64) -> Result<()> {
    let m = &scored.metrics;
    let yes_no = |b: bool| if b { "yes" } else { "no" };
    outln!();
    outln!("metrics:");
    outln!("  success (SR)     {}", yes_no(m.success));
    outln!("  SPL              {:.3}", m.spl);
    outln!("  oracle success   {}", yes_no(m.oracle_success));
    if m.ne_m.is_finite() {
        outln!("  NE               {:.2} m", m.ne_m);
    } else {
        outln!("  NE               unreachable");
    }
    outln!("  steps            {}", m.steps);
    outln!(
        "  questions        {} (information {}, route {}, disambiguation {})",
        m.questions.total(),
        m.questions.information,
        m.questions.route,
        m.questions.disambiguation
    );
    outln!(
        "  failure          {}",
        m.failure.map_or_else(|| "-".to_string(), failure_name)
    );
    outln!(
        "  start distance   {:.2} m, walked {:.2} m, collisions {}",
        scored.start_distance_m,
        scored.path_length_m,
        scored.collisions
    );
    outln!("  model calls      {}", run.model_calls);
    outln!("  wall time        {wall_time_s:.2} s");
    outln!();
    Ok(())
}

fn write_record(
    path: &Path,
    episode: &Episode,
    variant: &sain_core::agent::Variant,
    scored: &ScoredEpisode,
    run: &AgentRun,
    wall_time_s: f64,
) -> Result<()> {
    let record = EpisodeJson {
        episode_id: &episode.episode_id,
        instruction: &episode.instruction,
        house_seed: episode.house_seed,
        target_category: episode.target_category.name(),
        variant: variant.name,
        variant_label: variant.label,
        metrics: scored,
        model_calls: run.model_calls,
        model_cost: &run.model_cost,
        wall_time_s,
        dialogue: run
            .log
            .dialogue
            .iter()
            .map(|t| DialogueRecord {
                step_index: t.step_index,
                kind: t.kind.map(QuestionKind::name),
                question: &t.question,
                answer: &t.answer,
                fallback: t.fallback.as_deref(),
            })
            .collect(),
        questions: run
            .questions
            .iter()
            .map(|q| QuestionRecord {
                kind: q.kind.name(),
                step_index: q.step_index,
                position_in_odom_m: q.position_in_odom_m.to_array(),
                question: &q.question,
                answer: q.answer.as_deref(),
            })
            .collect(),
        facts: run.agent.facts(),
        candidates: run
            .agent
            .objects()
            .map(|o| {
                o.candidates()
                    .iter()
                    .map(|c| CandidateRecord {
                        id: c.id.0,
                        category: &c.category,
                        label: c.label.name(),
                        centroid_in_odom_m: c.centroid_in_odom_m.to_array(),
                        points: c.points_in_odom_m.len(),
                        frames_seen: c.history.frames_seen.len(),
                    })
                    .collect()
            })
            .unwrap_or_default(),
        trajectory_in_world_m: run
            .log
            .trajectory
            .iter()
            .map(|p| p.position_m.to_array())
            .collect(),
    };
    let text = serde_json::to_string_pretty(&record).context("serialising episode.json")?;
    fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}

fn write_traces(path: &Path, run: &AgentRun) -> Result<()> {
    let file = File::create(path).with_context(|| format!("creating {}", path.display()))?;
    let mut out = BufWriter::new(file);
    for trace in &run.traces {
        serde_json::to_writer(&mut out, trace).context("serialising a step trace")?;
        out.write_all(b"\n")
            .with_context(|| format!("writing {}", path.display()))?;
    }
    out.flush()
        .with_context(|| format!("writing {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn episode(id: &str) -> Episode {
        let text = format!(
            r#"{{"schema_version":1,"episode_id":"{id}","house_seed":1,"house_fingerprint":"x","start_position_m":[0,0],"start_yaw_rad":0,"target_object_id":0,"target_category":"chair","instruction":"find the chair","start_distance_m":1,"view_points_m":[]}}"#
        );
        serde_json::from_str(&text).unwrap()
    }

    #[test]
    fn episodes_are_selected_by_index_or_id_with_clear_errors() {
        let eps = vec![episode("a"), episode("b")];
        assert_eq!(select_episode(&eps, "f", 1, None).unwrap().episode_id, "b");
        assert_eq!(
            select_episode(&eps, "f", 0, Some("b")).unwrap().episode_id,
            "b"
        );
        let err = select_episode(&eps, "eps.jsonl", 2, None)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("index 2") && err.contains("eps.jsonl") && err.contains("2 episodes"),
            "{err}"
        );
        let err = select_episode(&eps, "f", 0, Some("zz"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("\"zz\""), "{err}");
        assert!(select_episode(&[], "f", 0, None)
            .unwrap_err()
            .to_string()
            .contains("no episodes"));
    }

    #[test]
    fn the_variant_help_lists_every_preset() {
        let (short, long) = (variant_names_help(), variant_help());
        for p in &VARIANTS {
            assert!(short.contains(p.name), "{}", p.name);
            assert!(
                long.contains(p.name) && long.contains(p.label),
                "{}",
                p.name
            );
        }
    }
}
