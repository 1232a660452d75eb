//! `sain play`: run a given list of actions and questions in one episode.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;
use sain_eval::tools::action_script::parse_actions;
use sain_sim::world::EpisodeWorld;
use sain_types::Action;

use crate::config::SainConfig;

/// Arguments of `sain play`.
#[derive(Debug, Args)]
pub struct PlayArgs {
    /// Episode file.
    #[arg(long, default_value = "out/episodes.jsonl.gz")]
    pub episodes: PathBuf,
    /// Episode index or id.
    #[arg(long, default_value = "0")]
    pub episode: String,
    /// Actions separated by ';' : forward|f, left|l, right|r, stop|s, "ask: <question>";
    /// a count repeats an action: "f*4". Example: "ask: What does it look like?; l*3; f*8; stop".
    #[arg(long, conflicts_with = "script")]
    pub actions: Option<String>,
    /// A file with one action per line (same syntax; '#' starts a comment).
    #[arg(long)]
    pub script: Option<PathBuf>,
}

/// The largest action script read, bytes (MAX_SCRIPT_BYTES).
pub const MAX_SCRIPT_BYTES: u64 = 1 << 20;

/// Runs `sain play`.
pub fn run(args: &PlayArgs, config: &SainConfig) -> Result<()> {
    let text = match (&args.actions, &args.script) {
        (Some(a), None) => a.clone(),
        (None, Some(p)) => {
            crate::config::read_bounded_text(p, MAX_SCRIPT_BYTES, "MAX_SCRIPT_BYTES")
                .context("cannot read the action script")?
        }
        _ => bail!("give the actions with --actions \"...\" or --script FILE"),
    };
    let actions = parse_actions(&text)?;
    let episode = super::pick_episode(&args.episodes, &args.episode)?;
    let mut world = EpisodeWorld::new(&episode, &config.world)?;
    world.reset();
    outln!("episode {}: {}", episode.episode_id, episode.instruction);
    for action in &actions {
        if world.is_done() {
            outln!("(episode ended; the remaining actions are ignored)");
            break;
        }
        let outcome = world.step(action)?;
        if let Action::Ask { question } = action {
            let kind = world
                .log()
                .dialogue
                .last()
                .and_then(|t| t.kind)
                .map(|k| k.name())
                .unwrap_or("refused");
            outln!("Q ({kind}): {question}");
            outln!("A: {}", outcome.observation.answer.unwrap_or_default());
        }
    }
    let metrics = sain_eval::run::outcome::score_log(
        &episode.episode_id,
        world.log(),
        &sain_eval::SuccessConfig::default(),
    )?;
    outln!("{}", serde_json::to_string_pretty(&metrics)?);
    Ok(())
}
