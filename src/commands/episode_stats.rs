//! `sain episode-stats`: the distributions of a built-in episode set's houses and episodes
//! (house area, extent, rooms, objects, same-category distractors, start distance).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use sain_eval::run::eval_set::EvalSet;
use sain_eval::tools::episode_stats::{distributions, houses_of, SampleSummary};
use sain_sim::episode::read_episodes;

/// Arguments of `sain episode-stats`.
#[derive(Debug, Args)]
pub struct EpisodeStatsArgs {
    /// Built-in set to measure (ignored when `--episodes` is given).
    #[arg(long, default_value = "main")]
    pub set: EvalSet,
    /// An episode file to measure instead of a built-in set.
    #[arg(long)]
    pub episodes: Option<PathBuf>,
}

/// Runs `sain episode-stats`.
pub fn run(args: &EpisodeStatsArgs) -> Result<()> {
    let started = Instant::now();
    let (label, episodes) = match &args.episodes {
        Some(path) => (
            path.display().to_string(),
            read_episodes(path).with_context(|| format!("reading {}", path.display()))?,
        ),
        None => (
            format!("built-in set {}", args.set),
            args.set
                .episodes()
                .with_context(|| format!("generating the {} set", args.set))?,
        ),
    };
    let episodes_s = started.elapsed().as_secs_f64();
    let houses = houses_of(&episodes)?;
    println!(
        "{label}: {} episodes in {} houses (episodes ready in {episodes_s:.1} s)",
        episodes.len(),
        houses.len()
    );
    let rows = distributions(&episodes, &houses);
    println!(
        "{:<46} {:>8} {:>8} {:>8} {:>8} {:>8}",
        "", "min", "median", "mean", "p90", "max"
    );
    for (name, values) in rows {
        let s = SampleSummary::of(values);
        println!(
            "{name:<46} {:>8.1} {:>8.1} {:>8.1} {:>8.1} {:>8.1}",
            s.min, s.median, s.mean, s.p90, s.max
        );
    }
    Ok(())
}
