//! `sain perception stats`: measured precision, recall, attribute accuracy, room accuracy and
//! exact-copy share of the built-in perception by distance band, over frames along a tour of
//! some episodes.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, Subcommand};

use sain_eval::tools::perception_stats::{measure_perception, PerceptionStatsReport};
use sain_sim::episode::read_episodes;

use crate::config::SainConfig;

/// `sain perception ...`.
#[derive(Debug, Subcommand)]
pub enum PerceptionCommand {
    /// Precision, recall, attribute accuracy, room accuracy and the share of descriptions that
    /// state every annotated visual attribute exactly, by distance band, measured against the
    /// world's ground truth on frames along a tour of each episode
    /// (a 360-degree spin, then the shortest path towards the goal). Deterministic for a seed.
    Stats(StatsArgs),
}

/// Arguments of `sain perception stats`.
#[derive(Debug, Args)]
pub struct StatsArgs {
    /// Episode file.
    #[arg(long, default_value = "out/episodes.jsonl.gz")]
    pub episodes: PathBuf,
    /// Episodes to use (the first N of the file).
    #[arg(long, default_value_t = 10)]
    pub count: usize,
    /// Frames measured per episode, along the tour.
    #[arg(long, default_value_t = 24)]
    pub frames_per_episode: usize,
    /// Seed of the built-in perception's noise (default: `[models.builtin_perception] seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Also write the numbers as JSON to this file.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs `sain perception ...`.
pub fn run(command: &PerceptionCommand, config: &SainConfig) -> Result<()> {
    match command {
        PerceptionCommand::Stats(args) => stats(args, config),
    }
}

/// Runs `sain perception stats`.
pub fn stats(args: &StatsArgs, config: &SainConfig) -> Result<()> {
    let episodes = read_episodes(&args.episodes)?;
    let mut perception_config = config.models.builtin_perception.clone();
    if let Some(seed) = args.seed {
        perception_config.seed = seed;
    }
    let used = &episodes[..args.count.min(episodes.len())];
    let report = measure_perception(
        used,
        &config.world,
        &perception_config,
        args.frames_per_episode,
    )?;
    print_report(&report)?;
    if let Some(path) = &args.out {
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent)
                .with_context(|| format!("cannot create {}", parent.display()))?;
        }
        std::fs::write(path, serde_json::to_string_pretty(&report)?)
            .with_context(|| format!("cannot write {}", path.display()))?;
        outln!("wrote {}", path.display());
    }
    Ok(())
}

fn ratio(x: Option<f64>) -> String {
    x.map_or("-".into(), |v| format!("{v:.3}"))
}

fn print_report(report: &PerceptionStatsReport) -> Result<()> {
    outln!(
        "built-in perception, seed {}: {} episodes, {} frames, {} detector queries",
        report.seed,
        report.episodes,
        report.frames,
        report.detector_queries
    );
    outln!(
        "{:<8} {:>6} {:>6} {:>6} {:>9} {:>7} {:>7} {:>9} {:>8} {:>8} {:>10}",
        "band",
        "TP",
        "FP",
        "FN",
        "precision",
        "recall",
        "attrs",
        "attr acc",
        "missing",
        "room acc",
        "exact copy"
    );
    for b in report.bands.iter().chain(std::iter::once(&report.total)) {
        let c = &b.counts;
        outln!(
            "{:<8} {:>6} {:>6} {:>6} {:>9} {:>7} {:>7} {:>9} {:>8} {:>8} {:>10}",
            b.band,
            c.true_positives,
            c.false_positives,
            c.false_negatives,
            ratio(b.precision),
            ratio(b.recall),
            c.attributes_compared,
            ratio(b.attribute_accuracy),
            c.attributes_missing,
            ratio(b.room_accuracy),
            ratio(b.exact_copy_share)
        );
    }
    outln!("(distance: median depth of the instance's visible pixels; attrs: visual attributes (colour, material, shape, size, texture) stated plainly in descriptions of true detections, missing: left out or hedged; room acc: stated rooms naming the object's room type; exact copy: share of descriptions stating all five visual attributes exactly as annotated)");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ratios_print_with_three_decimals() {
        assert_eq!(ratio(None), "-");
        assert_eq!(ratio(Some(0.5)), "0.500");
        assert_eq!(ratio(Some(0.25)), "0.250");
    }
}
