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
use glam::DVec2;
use sain_core::agent::{apply_preset, find_preset, PRESETS};
use sain_core::maps::obstacle::cell_flags;
use sain_core::{CellIndex, GridGeometry, NodeKind};
use sain_eval::agent_run::{run_agent_with, AgentRun, RunOptions};
use sain_eval::model_set::ModelSource;
use sain_eval::outcome::{score_log, ScoredEpisode};
use sain_eval::SuccessConfig;
use sain_models::CandidateLabel;
use sain_sim::episode::{generate_episodes, read_episodes, Episode};
use sain_sim::topdown::{draw_top_down, TopDownOverlay};
use sain_sim::world::EpisodeWorld;
use sain_types::QuestionKind;
use serde::Serialize;

use crate::canvas::{mix, Canvas, Rgb};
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
}

/// The short help of `--variant`: the preset names.
fn variant_names_help() -> String {
    let names: Vec<&str> = PRESETS.iter().map(|p| p.name).collect();
    format!("Agent variant: {}", names.join(", "))
}

/// The long help of `--variant`: every preset with its row label in the paper's tables.
fn variant_help() -> String {
    let mut s = String::from("Agent variant. Known variants (row label in the paper's tables):");
    for p in &PRESETS {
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

/// `episode.json`.
#[derive(Serialize)]
struct EpisodeRecord<'a> {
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
    let agent_config = apply_preset(&args.variant, &config.agent)?;
    let source = ModelSource::new(&config.models).context("cannot build the model backends")?;
    source.reach()?;
    let preset = find_preset(&args.variant).context("variant vanished from the presets")?;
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
    let started = Instant::now();
    let options = RunOptions {
        keep_traces: args.trace,
        ..Default::default()
    };
    let run = run_agent_with(&episode, agent_config, &config.world, &source, &options)
        .with_context(|| format!("running {} on {}", args.variant, episode.episode_id))?;
    let wall_time_s = started.elapsed().as_secs_f64();
    let scored = score_log(&episode.episode_id, &run.log, &SuccessConfig::default())
        .context("scoring the episode")?;

    print_dialogue(&run)?;
    print_metrics(&scored, &run, wall_time_s)?;

    let title = LegendTitle {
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
    let topdown = draw_agent_maps(&run, &title)?;
    let topdown_path = args.out.join("topdown.png");
    topdown.save(&topdown_path)?;
    let world_path = args.out.join("world.png");
    let (ww, wh) = draw_world(&episode, &run, config, &world_path)?;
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
    if args.trace {
        let trace_path = args.out.join("trace.jsonl");
        write_traces(&trace_path, &run)?;
        outln!("  {} ({} steps)", trace_path.display(), run.traces.len());
    }
    Ok(())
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
    preset: &sain_core::agent::Preset,
    scored: &ScoredEpisode,
    run: &AgentRun,
    wall_time_s: f64,
) -> Result<()> {
    let record = EpisodeRecord {
        episode_id: &episode.episode_id,
        instruction: &episode.instruction,
        house_seed: episode.house_seed,
        target_category: episode.target_category.name(),
        variant: preset.name,
        variant_label: preset.label,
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

/// Draws the ground-truth plan with the episode overlay; returns the picture's size.
fn draw_world(
    episode: &Episode,
    run: &AgentRun,
    config: &SainConfig,
    path: &Path,
) -> Result<(u32, u32)> {
    let mut world = EpisodeWorld::new(episode, &config.world)
        .context("rebuilding the world for the ground-truth picture")?;
    world.reset();
    let house = world.house();
    let size = house.bounds.size();
    let side_m = size.x.max(size.y);
    let pixels_per_m = if side_m.is_finite() && side_m > 0.0 {
        (1000.0 / side_m).clamp(20.0, 100.0)
    } else {
        40.0
    };
    let overlay = TopDownOverlay {
        start: Some(episode.start_pose()),
        agent: run.log.trajectory.last().copied(),
        target: Some(episode.target()),
        view_points_m: episode.view_points(),
        path_m: world.path_to_goal_m(),
        trajectory_m: run.log.trajectory.iter().map(|p| p.position_m).collect(),
        ..Default::default()
    };
    let picture = draw_top_down(house, &overlay, pixels_per_m);
    let (w, h) = (picture.width_px(), picture.height_px());
    // The plan's pixel grid in the world frame: the house bounds plus the same margin on
    // every side (estimated from the picture's width, within half a pixel).
    let margin_m = ((f64::from(w) / pixels_per_m - size.x) / 2.0).max(0.0);
    let top_left_m = DVec2::new(house.bounds.min.x - margin_m, house.bounds.max.y + margin_m);
    let geometry = GridGeometry::new(
        1.0 / pixels_per_m,
        DVec2::new(top_left_m.x, top_left_m.y - f64::from(h) / pixels_per_m),
        w,
        h,
    )
    .context("the ground-truth picture's grid")?;
    let mut canvas = Canvas::from_rgb(geometry, 1, picture.as_raw().to_vec())?;
    // Questions where they were asked: the base position after `step_index` counted steps.
    let mut markers: Vec<(DVec2, Rgb, &str)> = Vec::new();
    for turn in &run.log.dialogue {
        let Some(pose) = run.log.trajectory.get(turn.step_index as usize) else {
            continue;
        };
        let (fill, letter) = turn.kind.map_or(([150, 150, 150], "?"), question_style);
        markers.push((pose.position_m, fill, letter));
    }
    let anchors: Vec<(i64, i64)> = markers.iter().map(|m| canvas.pixel_of_odom(m.0)).collect();
    for ((x, y), (_, fill, letter)) in fan_out(&anchors, 6 * FONT_PX + 3).into_iter().zip(&markers)
    {
        marker_px(&mut canvas, x, y, *fill, letter, BLACK);
    }
    canvas.save(path)?;
    Ok((w, h))
}

// ---------------------------------------------------------------------------------------
// The agent's maps.

/// Unknown (never seen) space.
const UNKNOWN_RGB: Rgb = [70, 70, 74];
/// Obstacles.
const OBSTACLE_RGB: Rgb = [15, 15, 15];
/// The obstacle inflation band (free but too close to an obstacle to stand on).
const INFLATED_RGB: Rgb = [165, 165, 165];
/// Explored free space of the lowest value.
const FREE_LOW_RGB: Rgb = [228, 228, 228];
/// Explored free space of the highest value.
const FREE_HIGH_RGB: Rgb = [255, 196, 120];
/// Boundaries between rooms.
const ROOM_EDGE_RGB: Rgb = [150, 90, 40];
/// Room labels.
const ROOM_TEXT_RGB: Rgb = [120, 60, 20];
/// The target-relevant room's label.
const TARGET_ROOM_TEXT_RGB: Rgb = [200, 0, 120];
/// Graph edges.
const EDGE_RGB: Rgb = [110, 130, 190];
/// Branch nodes.
const BRANCH_RGB: Rgb = [20, 30, 150];
/// Leaf nodes.
const LEAF_RGB: Rgb = [80, 150, 230];
/// Route corridors C*.
const ROUTE_RGB: Rgb = [0, 200, 230];
/// History corridors C-bar.
const HISTORY_RGB: Rgb = [190, 110, 255];
/// Trajectory at its start.
const TRAJ_START_RGB: Rgb = [20, 60, 255];
/// Trajectory at its end.
const TRAJ_END_RGB: Rgb = [255, 0, 140];
/// Legend background.
const PANEL_RGB: Rgb = [250, 250, 250];
/// Legend text.
const TEXT_RGB: Rgb = [20, 20, 20];
const BLACK: Rgb = [0, 0, 0];
const WHITE: Rgb = [255, 255, 255];

/// Target side of the map part of the picture, pixels.
const TARGET_SIDE_PX: u32 = 1000;
/// Largest pixels per cell.
const MAX_PIXELS_PER_CELL: u32 = 8;
/// Cells of margin around the explored area.
const MARGIN_CELLS: u32 = 12;
/// Font pixel size of the legend.
const FONT_PX: i64 = 2;

/// Pixels per cell that bring the longer side of `width_cells` x `height_cells` near
/// [`TARGET_SIDE_PX`], between 1 and [`MAX_PIXELS_PER_CELL`].
fn pixels_per_cell(width_cells: u32, height_cells: u32) -> u32 {
    let side = width_cells.max(height_cells).max(1);
    (TARGET_SIDE_PX / side).clamp(1, MAX_PIXELS_PER_CELL)
}

/// The trajectory colour at time fraction `t` in `[0, 1]` (start to end).
fn time_colour(t: f64) -> Rgb {
    mix(TRAJ_START_RGB, TRAJ_END_RGB, t)
}

/// The colour of a candidate label: confirmed green, pending amber, rejected red,
/// unverified grey.
fn label_colour(label: CandidateLabel) -> Rgb {
    match label {
        CandidateLabel::Confirmed => [0, 175, 60],
        CandidateLabel::Pending => [255, 170, 0],
        CandidateLabel::Rejected => [220, 20, 20],
        CandidateLabel::Unverified => [140, 140, 140],
    }
}

/// Fill colour and letter of a question marker.
fn question_style(kind: QuestionKind) -> (Rgb, &'static str) {
    match kind {
        QuestionKind::Information => ([255, 235, 0], "I"),
        QuestionKind::Route => (ROUTE_RGB, "R"),
        QuestionKind::Disambiguation => ([255, 255, 255], "D"),
    }
}

/// The lowest and highest value over cells with confidence; `None` when nothing is seen.
fn value_range(values: &[f32], confidences: &[f32]) -> Option<(f32, f32)> {
    let mut range: Option<(f32, f32)> = None;
    for (v, c) in values.iter().zip(confidences) {
        if *c > 0.0 && v.is_finite() {
            range = Some(match range {
                None => (*v, *v),
                Some((lo, hi)) => (lo.min(*v), hi.max(*v)),
            });
        }
    }
    range
}

/// What the legend's title says.
struct LegendTitle {
    variant: String,
    episode_id: String,
    outcome: String,
    spl: f64,
    steps: u32,
    questions: u32,
}

/// A legend swatch.
enum Swatch {
    Block(Rgb),
    Line(Rgb),
    Gradient(Rgb, Rgb),
    Marker(Rgb, &'static str, Rgb),
}

/// A square marker with a border and a letter, centred on pixel `(cx, cy)`.
fn marker_px(c: &mut Canvas, cx: i64, cy: i64, fill: Rgb, letter: &str, ink: Rgb) {
    let half = 3 * FONT_PX;
    c.rect_px(cx - half, cy - half, 2 * half + 1, 2 * half + 1, fill);
    c.frame_px(cx - half, cy - half, 2 * half + 1, 2 * half + 1, BLACK);
    c.text_px(cx - FONT_PX - 1, cy - 2 * FONT_PX - 1, letter, FONT_PX, ink);
}

/// Draws the legend in a panel to the right of the map and pads the picture for it.
fn draw_legend(c: &mut Canvas, title: &LegendTitle) {
    let entries: [(Swatch, &str); 21] = [
        (Swatch::Block(FREE_LOW_RGB), "free, low value"),
        (Swatch::Block(FREE_HIGH_RGB), "free, high value"),
        (Swatch::Block(INFLATED_RGB), "near obstacle"),
        (Swatch::Block(OBSTACLE_RGB), "obstacle"),
        (Swatch::Block(UNKNOWN_RGB), "unknown"),
        (Swatch::Line(ROOM_EDGE_RGB), "room boundary"),
        (Swatch::Line(EDGE_RGB), "graph edge"),
        (Swatch::Block(BRANCH_RGB), "branch node"),
        (Swatch::Block(LEAF_RGB), "leaf node"),
        (Swatch::Line(ROUTE_RGB), "route corridor"),
        (Swatch::Line(HISTORY_RGB), "history corridor"),
        (
            Swatch::Block(label_colour(CandidateLabel::Confirmed)),
            "confirmed",
        ),
        (
            Swatch::Block(label_colour(CandidateLabel::Pending)),
            "pending",
        ),
        (
            Swatch::Block(label_colour(CandidateLabel::Rejected)),
            "rejected",
        ),
        (
            Swatch::Block(label_colour(CandidateLabel::Unverified)),
            "unverified",
        ),
        (
            Swatch::Gradient(TRAJ_START_RGB, TRAJ_END_RGB),
            "trajectory (time)",
        ),
        (
            Swatch::Marker(question_style(QuestionKind::Information).0, "I", BLACK),
            "info question",
        ),
        (
            Swatch::Marker(question_style(QuestionKind::Route).0, "R", BLACK),
            "route question",
        ),
        (
            Swatch::Marker(question_style(QuestionKind::Disambiguation).0, "D", BLACK),
            "disamb question",
        ),
        (Swatch::Marker(WHITE, "S", BLACK), "start"),
        (Swatch::Marker(BLACK, "E", WHITE), "end"),
    ];
    let line_h = 7 * FONT_PX + 4;
    let panel_w: i64 = 230;
    let x0 = i64::from(c.width());
    let header = [
        title.variant.clone(),
        title.episode_id.clone(),
        title.outcome.clone(),
        format!("SPL {:.2}  steps {}", title.spl, title.steps),
        format!("questions {}", title.questions),
    ];
    let scale_bar_h = 3 * line_h;
    let needed_h = 10 + (header.len() as i64 + 1 + entries.len() as i64) * line_h + scale_bar_h;
    c.pad(
        (x0 + panel_w).clamp(0, i64::from(u32::MAX)) as u32,
        needed_h.clamp(0, i64::from(u32::MAX)) as u32,
        PANEL_RGB,
    );
    let mut y = 8;
    for line in &header {
        c.text_px(x0 + 10, y, line, FONT_PX, TEXT_RGB);
        y += line_h;
    }
    y += line_h / 2;
    let sw = 22;
    for (swatch, label) in &entries {
        let (sx, sy, sh) = (x0 + 10, y - 1, 5 * FONT_PX + 2);
        match swatch {
            Swatch::Block(rgb) => {
                c.rect_px(sx, sy, sw, sh, *rgb);
                c.frame_px(sx, sy, sw, sh, [120, 120, 120]);
            }
            Swatch::Line(rgb) => c.rect_px(sx, sy + sh / 2 - 2, sw, 4, *rgb),
            Swatch::Gradient(a, b) => {
                for k in 0..sw {
                    let t = k as f64 / (sw - 1) as f64;
                    c.rect_px(sx + k, sy + sh / 2 - 2, 1, 4, mix(*a, *b, t));
                }
            }
            Swatch::Marker(fill, letter, ink) => {
                marker_px(c, sx + sw / 2, sy + sh / 2, *fill, letter, *ink);
            }
        }
        c.text_px(sx + sw + 8, y, label, FONT_PX, TEXT_RGB);
        y += line_h;
    }
    // Scale bar: one metre.
    y += line_h / 2;
    let metre_px = c.pixels_per_m().round().clamp(1.0, (panel_w - 60) as f64) as i64;
    c.rect_px(x0 + 10, y + 2, metre_px, 4, TEXT_RGB);
    c.rect_px(x0 + 10, y - 2, 2, 12, TEXT_RGB);
    c.rect_px(x0 + 8 + metre_px, y - 2, 2, 12, TEXT_RGB);
    c.text_px(x0 + 16 + metre_px, y, "1 m", FONT_PX, TEXT_RGB);
}

/// Draws the agent's maps at the end of the run, with its trajectory and questions.
fn draw_agent_maps(run: &AgentRun, title: &LegendTitle) -> Result<Canvas> {
    let maps = run
        .agent
        .maps()
        .context("the agent has no maps (it never stepped)")?;
    let obstacles = &maps.obstacles;
    let geometry = obstacles.geometry();
    let (gw, gh) = (geometry.width_cells, geometry.height_cells);
    let trajectory = run.agent.trajectory_in_odom_m();
    let mut rect = obstacles
        .explored_rect()
        .context("the agent explored nothing")?;
    for p in trajectory {
        if let Some(cell) = geometry.cell_from_odom(*p) {
            rect = rect.union(&sain_core::CellRect::of_cell(cell));
        }
    }
    let window = geometry
        .window(&rect.expanded(MARGIN_CELLS, gw, gh))
        .context("cropping the maps to the explored area")?;
    let scale = pixels_per_cell(window.width_cells, window.height_cells);
    let mut c = Canvas::scaled(window, scale);
    let px = f64::from(scale);

    // Base: obstacles, unknown, free space tinted by the value map.
    let value = &maps.value;
    let (lo, hi) = value_range(value.values(), value.confidences()).unwrap_or((0.0, 1.0));
    let span = if hi > lo { hi - lo } else { 1.0 };
    c.fill(|p| {
        let Some(cell) = geometry.cell_from_odom(p) else {
            return UNKNOWN_RGB;
        };
        let f = obstacles.flags_at(cell).unwrap_or(0);
        if f & cell_flags::OBSTACLE != 0 {
            return OBSTACLE_RGB;
        }
        if f & cell_flags::EXPLORED == 0 {
            return UNKNOWN_RGB;
        }
        if f & cell_flags::INFLATED != 0 {
            return INFLATED_RGB;
        }
        let vc = value.geometry().cell_from_odom(p);
        let t = match vc.and_then(|vc| Some((value.value(vc)?, value.confidence(vc)?))) {
            Some((v, conf)) if conf > 0.0 => f64::from((v - lo) / span),
            _ => 0.0,
        };
        mix(FREE_LOW_RGB, FREE_HIGH_RGB, t)
    });

    // Room boundaries: cells whose right or upper neighbour lies in another room.
    let rooms = &maps.rooms;
    draw_room_boundaries(&mut c, &window, |p| rooms.room_at(p).map(|id| id.0));

    // Corridors under everything that is a point.
    let corridor_half = (0.12 * c.pixels_per_m()).max(2.0);
    for h in maps.route.history_corridors() {
        c.polyline(
            &h.corridor.centreline_in_odom_m,
            corridor_half * 1.3,
            HISTORY_RGB,
            0.35,
        );
    }
    for s in maps.route.sessions() {
        let alpha = if s.is_completed() { 0.45 } else { 0.7 };
        c.polyline(
            &s.corridor.centreline_in_odom_m,
            corridor_half,
            ROUTE_RGB,
            alpha,
        );
    }

    // Graph.
    if let Some(g) = &maps.graph {
        let gg = g.geometry();
        for e in g.edges() {
            let points: Vec<DVec2> = e
                .cells
                .iter()
                .map(|cell| gg.odom_from_cell(*cell))
                .collect();
            c.polyline(&points, (px / 4.0).max(0.5), EDGE_RGB, 1.0);
        }
        for n in g.nodes() {
            match n.kind {
                NodeKind::Branch => c.disc(n.position_in_odom_m, (1.2 * px).max(3.0), BRANCH_RGB),
                NodeKind::Leaf => c.disc(n.position_in_odom_m, (0.8 * px).max(2.0), LEAF_RGB),
                NodeKind::Path => {}
            }
        }
    }

    // Room labels.
    for r in rooms.rooms() {
        let Some((name, _)) = r.label.as_ref().and_then(|l| l.best()) else {
            continue;
        };
        let colour = if rooms.target_room() == Some(r.id) {
            TARGET_ROOM_TEXT_RGB
        } else {
            ROOM_TEXT_RGB
        };
        let (x, y) = c.pixel_of_odom(r.peak_in_odom_m);
        let text = if rooms.target_room() == Some(r.id) {
            format!("{name} *")
        } else {
            name.to_string()
        };
        let w = text.chars().count() as i64 * 4 * FONT_PX;
        c.text_px(x - w / 2, y - 2 * FONT_PX, &text, FONT_PX, colour);
    }

    // Trajectory, coloured by time.
    let n = trajectory.len();
    for (k, pair) in trajectory.windows(2).enumerate() {
        if let [a, b] = *pair {
            let t = if n > 2 {
                k as f64 / (n - 2) as f64
            } else {
                0.0
            };
            c.segment(a, b, (px / 3.0).max(1.0), time_colour(t), 1.0);
        }
    }

    // Object candidates: their points, then a bordered centroid with the id.
    if let Some(objects) = run.agent.objects() {
        for o in objects.candidates() {
            let colour = label_colour(o.label);
            for q in &o.points_in_odom_m {
                c.dot(q.truncate(), i64::from(scale / 3), colour);
            }
        }
        for o in objects.candidates() {
            let colour = label_colour(o.label);
            let centre = o.centroid_in_odom_m.truncate();
            let (x, y) = c.pixel_of_odom(centre);
            let r = 2 * FONT_PX;
            c.rect_px(x - r - 1, y - r - 1, 2 * r + 3, 2 * r + 3, BLACK);
            c.rect_px(x - r, y - r, 2 * r + 1, 2 * r + 1, colour);
            c.text_px(x + r + 3, y - r, &o.id.0.to_string(), FONT_PX, BLACK);
        }
    }

    // Start, end and question markers on top, fanned out where they would overlap.
    let mut markers: Vec<(DVec2, Rgb, &str, Rgb)> = Vec::new();
    if let Some(start) = trajectory.first() {
        markers.push((*start, WHITE, "S", BLACK));
    }
    if let Some(end) = trajectory.last() {
        markers.push((*end, BLACK, "E", WHITE));
    }
    for q in &run.questions {
        let (fill, letter) = question_style(q.kind);
        markers.push((q.position_in_odom_m, fill, letter, BLACK));
    }
    let anchors: Vec<(i64, i64)> = markers.iter().map(|m| c.pixel_of_odom(m.0)).collect();
    for ((x, y), (_, fill, letter, ink)) in
        fan_out(&anchors, 6 * FONT_PX + 3).into_iter().zip(&markers)
    {
        marker_px(&mut c, x, y, *fill, letter, *ink);
    }
    draw_legend(&mut c, title);
    Ok(c)
}

/// Positions for markers of side `step` pixels anchored at `anchors`: each one moves right by
/// whole steps until it overlaps none placed before it.
fn fan_out(anchors: &[(i64, i64)], step: i64) -> Vec<(i64, i64)> {
    let mut placed: Vec<(i64, i64)> = Vec::with_capacity(anchors.len());
    for &(mut x, y) in anchors {
        while placed
            .iter()
            .any(|&(px, py)| (px - x).abs() < step && (py - y).abs() < step)
        {
            x += step;
        }
        placed.push((x, y));
    }
    placed
}

/// Paints every cell of `window` whose room differs from its right or upper neighbour's
/// (both being in some room).
fn draw_room_boundaries(
    c: &mut Canvas,
    window: &GridGeometry,
    room_of: impl Fn(DVec2) -> Option<u32>,
) {
    let scale = i64::from(c.scale());
    let (w, h) = (window.width_cells, window.height_cells);
    for row in 0..h {
        for col in 0..w {
            let here = window.odom_from_cell(CellIndex::new(col, row));
            let Some(a) = room_of(here) else { continue };
            let differs = |nc: u32, nr: u32| {
                nc < w
                    && nr < h
                    && room_of(window.odom_from_cell(CellIndex::new(nc, nr)))
                        .is_some_and(|b| b != a)
            };
            if differs(col + 1, row) || differs(col, row + 1) {
                let x0 = i64::from(col) * scale;
                let y0 = i64::from(h - 1 - row) * scale;
                c.rect_px(x0, y0, scale, scale, ROOM_EDGE_RGB);
            }
        }
    }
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
        for p in &PRESETS {
            assert!(short.contains(p.name), "{}", p.name);
            assert!(
                long.contains(p.name) && long.contains(p.label),
                "{}",
                p.name
            );
        }
    }

    #[test]
    fn scale_aims_at_a_thousand_pixels() {
        assert_eq!(pixels_per_cell(250, 100), 4);
        assert_eq!(pixels_per_cell(10, 10), MAX_PIXELS_PER_CELL);
        assert_eq!(pixels_per_cell(3000, 10), 1);
        assert_eq!(pixels_per_cell(0, 0), MAX_PIXELS_PER_CELL);
        let side = 333 * pixels_per_cell(333, 20);
        assert!((900..=1000).contains(&side), "{side}");
    }

    #[test]
    fn colours_tell_labels_kinds_and_time_apart() {
        let labels = [
            CandidateLabel::Confirmed,
            CandidateLabel::Pending,
            CandidateLabel::Rejected,
            CandidateLabel::Unverified,
        ];
        for (i, a) in labels.iter().enumerate() {
            for b in &labels[i + 1..] {
                assert_ne!(label_colour(*a), label_colour(*b));
            }
        }
        let kinds: Vec<_> = QuestionKind::ALL
            .iter()
            .map(|k| question_style(*k))
            .collect();
        assert_ne!(kinds[0], kinds[1]);
        assert_ne!(kinds[1], kinds[2]);
        assert_ne!(kinds[0], kinds[2]);
        assert_eq!(time_colour(0.0), TRAJ_START_RGB);
        assert_eq!(time_colour(1.0), TRAJ_END_RGB);
        assert_ne!(time_colour(0.5), TRAJ_START_RGB);
    }

    #[test]
    fn overlapping_markers_are_fanned_out() {
        let placed = fan_out(&[(10, 10), (12, 11), (100, 10), (10, 10)], 15);
        assert_eq!(placed, vec![(10, 10), (27, 11), (100, 10), (55, 10)]);
        for (i, a) in placed.iter().enumerate() {
            for b in &placed[i + 1..] {
                assert!((a.0 - b.0).abs() >= 15 || (a.1 - b.1).abs() >= 15);
            }
        }
    }

    #[test]
    fn value_range_ignores_unseen_cells() {
        assert_eq!(
            value_range(&[5.0, 0.2, 0.8], &[0.0, 1.0, 0.5]),
            Some((0.2, 0.8))
        );
        assert_eq!(value_range(&[5.0], &[0.0]), None);
        assert_eq!(value_range(&[f32::NAN, 0.3], &[1.0, 1.0]), Some((0.3, 0.3)));
    }

    #[test]
    fn room_boundaries_lie_between_rooms_only() {
        let g = GridGeometry::new(0.05, DVec2::ZERO, 10, 4).unwrap();
        let mut c = Canvas::scaled(g, 2);
        // Room 1 left of x = 0.25 m, room 2 right of it; the top row is in no room.
        draw_room_boundaries(&mut c, &g, |p| {
            if p.y > 0.15 {
                None
            } else if p.x < 0.25 {
                Some(1)
            } else {
                Some(2)
            }
        });
        let img = c.to_image().unwrap();
        let painted: Vec<(u32, u32)> = img
            .enumerate_pixels()
            .filter(|(_, _, p)| p.0 == ROOM_EDGE_RGB)
            .map(|(x, y, _)| (x, y))
            .collect();
        // Column 4 (the last of room 1), rows 0..3 (pixel rows 2..8), 2x2 pixels each.
        assert_eq!(painted.len(), 3 * 4, "{painted:?}");
        assert!(painted
            .iter()
            .all(|&(x, y)| (8..10).contains(&x) && (2..8).contains(&y)));
    }
}
