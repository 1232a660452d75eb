//! `sain models check` and `sain models call`: reach the configured model backends, run one
//! call of each operation on a rendered frame, or one operation by hand (the work is
//! [`sain_eval::tools::model_calls`]; this reads the input, prints the table and the result).

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use serde_json::Value;

use sain_eval::tools::model_calls::{
    build_backends, call_operation, check_operations, check_oracle, failure_message,
    fill_region_mask, merge_request, render_start_view, subject_category, validate_request,
    CheckRow, CheckStatus, Samples,
};
use sain_models::{FrameRef, Operation};
use sain_sim::episode::{generate_episodes, Episode};

use crate::config::SainConfig;

/// `sain models ...`.
#[derive(Debug, Subcommand)]
pub enum ModelsCommand {
    /// Reach each configured backend and run one call of every operation on the start view
    /// of an episode; prints operation, backend, status (ok, fallback: the answer was
    /// unusable and the operation's fallback applies, or error), latency and a short result.
    /// Exits non-zero unless every operation is ok.
    Check(CheckArgs),
    /// Run one operation by hand and print its JSON result.
    #[command(after_help = CALL_EXAMPLES)]
    Call(CallArgs),
}

const CALL_EXAMPLES: &str = "\
The input is the operation's request as JSON; keys left out take sample values (print them
with --show-input). Image operations run on the start view of --episode; a `region` given as
{\"box_px\": {...}} without a `mask` gets the box as its mask.

Examples:
  sain models call answer-to-facts --input '{\"answer\": \"It is a white rectangular washing machine in the storage room.\"}'
  sain models call answer-to-facts --input '{\"answer\": \"The blue one, next to the bed.\", \"question\": \"What does it look like?\", \"category\": \"chair\"}'
  sain models call similarity --input '{\"evidence\": \"A red wooden chair.\", \"facts\": {\"category\": \"chair\", \"facts\": [{\"attribute\": \"colour\", \"value\": \"red\"}]}}'
  sain models call match-route --input '{\"answer\": \"Turn left.\", \"paths\": [{\"id\": 1, \"text\": \"turn left 90 degrees, 4 m\"}, {\"id\": 2, \"text\": \"turn right 90 degrees, 3 m\"}]}'
  sain models call phrase-question --input '{\"kind\": \"route\", \"category\": \"sofa\"}'
  sain models call detect --input '{\"phrases\": [\"chair\", \"sofa\"]}' --episode 2
  sain models call verify-region --input '{\"region\": {\"box_px\": {\"u_min_px\": 100, \"v_min_px\": 120, \"u_max_px\": 300, \"v_max_px\": 400}}, \"target\": \"chair\"}'

Operations: image_text_score, detect, segment, label_room, verify_region, describe_candidate,
judge_candidate, verification_triples, refine_evidence, similarity, match_route,
parse_route_intent, answer_to_facts, phrase_question, room_relevance (dashes work too).";

/// Which episode's start view the image operations see.
#[derive(Debug, Args)]
pub struct EpisodeArgs {
    /// Episode file; when it does not exist one episode is generated in memory (seed 0).
    #[arg(long, default_value = "out/episodes.jsonl.gz")]
    pub episodes: PathBuf,
    /// Episode index or id.
    #[arg(long, default_value = "0")]
    pub episode: String,
}

/// Arguments of `sain models check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The episode whose start view is used.
    #[command(flatten)]
    pub scene: EpisodeArgs,
}

/// Arguments of `sain models call`.
#[derive(Debug, Args)]
pub struct CallArgs {
    /// The operation, e.g. `answer-to-facts`, `detect`, `verify_region`.
    pub operation: String,
    /// The request as JSON (an object; missing keys take sample values).
    #[arg(long, conflicts_with = "input_file")]
    pub input: Option<String>,
    /// A file holding the request as JSON.
    #[arg(long)]
    pub input_file: Option<PathBuf>,
    /// Print the request actually sent (after filling in sample values) before the result.
    #[arg(long)]
    pub show_input: bool,
    /// The episode whose start view image operations use.
    #[command(flatten)]
    pub scene: EpisodeArgs,
}

/// Runs `sain models ...`.
pub fn run(command: &ModelsCommand, config: &SainConfig) -> Result<()> {
    match command {
        ModelsCommand::Check(args) => check(args, config),
        ModelsCommand::Call(args) => call(args, config),
    }
}

fn load_episode(args: &EpisodeArgs, config: &SainConfig) -> Result<Episode> {
    if args.episodes.exists() {
        return super::pick_episode(&args.episodes, &args.episode);
    }
    eprintln!(
        "note: {} does not exist; using one episode generated in memory (seed 0)",
        args.episodes.display()
    );
    generate_episodes(1, 0, &config.episodes)
        .context("cannot generate an episode")?
        .into_iter()
        .next()
        .context("the generator made no episode")
}

/// Runs `sain models check`.
pub fn check(args: &CheckArgs, config: &SainConfig) -> Result<()> {
    let episode = load_episode(&args.scene, config)?;
    let backends = build_backends(&config.models, &config.world, Some(&episode))?;
    let view = render_start_view(&episode, &config.world, backends.sim.as_deref())?;
    let frame = FrameRef::new(&view.rgb, view.frame_id);
    let subject = subject_category(Some(&view), Some(&episode));
    let mut samples = Samples::new(&subject, Some(&view));
    outln!(
        "episode {} (target {}), start view {}x{} px; sample requests ask about: {subject}",
        episode.episode_id,
        episode.target_category.name(),
        view.rgb.width_px(),
        view.rgb.height_px()
    );
    outln!(
        "backends: perception = {}, vlm = {}, language = {}",
        config.models.perception.name(),
        config.models.vlm.name(),
        config.models.language.name()
    );
    let mut rows = check_operations(&backends, frame, &mut samples, &config.agent);
    rows.extend(check_oracle(&episode, &config.world, &config.oracle)?);
    print_table(&rows)?;
    let with = |status| rows.iter().filter(move |row| row.status == status);
    let (failed, fell_back) = (
        with(CheckStatus::Error).count(),
        with(CheckStatus::Fallback).count(),
    );
    if failed + fell_back == 0 {
        outln!("all {} operations ok", rows.len());
        return Ok(());
    }
    for row in with(CheckStatus::Error) {
        eprintln!("failed: {}: {}", row.operation, row.result);
    }
    for row in with(CheckStatus::Fallback) {
        eprintln!("fell back: {}: {}", row.operation, row.result);
    }
    let total = rows.len();
    match (failed, fell_back) {
        (_, 0) => bail!("{failed} of {total} operations failed"),
        (0, _) => {
            bail!("{fell_back} of {total} operations fell back (their answers were unusable)")
        }
        _ => bail!("{failed} of {total} operations failed and {fell_back} fell back"),
    }
}

/// Prints the check's rows as a table under a header.
fn print_table(rows: &[CheckRow]) -> Result<()> {
    let header = ["operation", "backend", "status", "latency", "result"];
    let cells: Vec<[String; 5]> = rows
        .iter()
        .map(|row| {
            [
                row.operation.clone(),
                row.backend.clone(),
                row.status.name().into(),
                row.latency_ms
                    .map_or("-".into(), |ms| format!("{ms:.1} ms")),
                row.result.clone(),
            ]
        })
        .collect();
    let mut widths = header.map(|h| h.chars().count());
    for row in &cells {
        for (w, cell) in widths.iter_mut().zip(row) {
            *w = (*w).max(cell.chars().count());
        }
    }
    let line = |cells: [&str; 5]| {
        let mut out = String::new();
        for (i, (cell, w)) in cells.iter().zip(widths).enumerate() {
            if i + 1 == cells.len() {
                out.push_str(cell);
            } else {
                out.push_str(&format!("{cell:<w$}  "));
            }
        }
        outln!("{}", out.trim_end());
        anyhow::Ok(())
    };
    line(header)?;
    for row in &cells {
        line([&row[0], &row[1], &row[2], &row[3], &row[4]])?;
    }
    Ok(())
}

/// The longest `answer` (and `question`) a request may carry, characters
/// (MAX_ANSWER_CHARS): an oracle's answer is a sentence or two.
pub const MAX_ANSWER_CHARS: usize = 10_000;

/// The largest request file read, bytes (MAX_REQUEST_BYTES).
pub const MAX_REQUEST_BYTES: u64 = 64 << 20;

/// Reads the user's request JSON: an object, or nothing.
fn read_input(args: &CallArgs) -> Result<Option<serde_json::Map<String, Value>>> {
    let (text, origin) = match (&args.input, &args.input_file) {
        (Some(t), _) => (t.clone(), "--input".to_string()),
        (None, Some(p)) => (
            crate::config::read_bounded_text(p, MAX_REQUEST_BYTES, "MAX_REQUEST_BYTES")?,
            p.display().to_string(),
        ),
        (None, None) => return Ok(None),
    };
    let value: Value =
        serde_json::from_str(&text).with_context(|| format!("{origin} is not valid JSON"))?;
    match value {
        Value::Object(map) => {
            for field in ["answer", "question"] {
                if let Some(Value::String(t)) = map.get(field) {
                    let chars = t.chars().count();
                    if chars > MAX_ANSWER_CHARS {
                        bail!("{origin}: `{field}` is {chars} characters, more than MAX_ANSWER_CHARS ({MAX_ANSWER_CHARS})");
                    }
                }
            }
            Ok(Some(map))
        }
        other => bail!("{origin} must be a JSON object (the operation's request), got {other}"),
    }
}

/// Runs `sain models call`.
pub fn call(args: &CallArgs, config: &SainConfig) -> Result<()> {
    let Some(operation) = Operation::from_name(&args.operation) else {
        let names: Vec<&str> = Operation::ALL.iter().map(|o| o.name()).collect();
        bail!(
            "unknown operation {:?}; valid operations: {}",
            args.operation,
            names.join(", ")
        );
    };
    let user = read_input(args)?;
    let episode = if operation.needs_image() {
        Some(load_episode(&args.scene, config)?)
    } else {
        None
    };
    let backends = build_backends(&config.models, &config.world, episode.as_ref())?;
    let view = match &episode {
        Some(e) => Some(render_start_view(
            e,
            &config.world,
            backends.sim.as_deref(),
        )?),
        None => None,
    };
    let category = subject_category(view.as_ref(), episode.as_ref());
    let samples = Samples::new(&category, view.as_ref());
    let sample = samples.request(operation);
    let mut input = merge_request(operation, &sample, user)?;
    if let Some(v) = &view {
        fill_region_mask(&mut input, v.rgb.width_px(), v.rgb.height_px())
            .map_err(anyhow::Error::msg)?;
    }
    if args.show_input {
        eprintln!("{}", serde_json::to_string(&input)?);
    }
    let frame = view.as_ref().map(|v| FrameRef::new(&v.rgb, v.frame_id));
    let label = backends.source.backend_label(operation);
    validate_request(operation, &input, &sample)?;
    let called = call_operation(operation, &backends.models, frame, input, &config.agent)
        .map_err(|e| anyhow::anyhow!(failure_message(&label, &e)))?;
    outln!("{}", serde_json::to_string_pretty(&called.json)?);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_call_help_lists_every_operation() {
        let listed = CALL_EXAMPLES
            .split_once("Operations:")
            .map(|(_, list)| list)
            .unwrap_or_default();
        for operation in Operation::ALL {
            assert!(
                listed.contains(operation.name()),
                "{operation} is not listed"
            );
        }
    }
}
