//! `sain perception stats`: measured precision, recall, attribute accuracy, room accuracy and
//! exact-copy share of the built-in perception by distance band, over frames along a tour of
//! some episodes.

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use serde::Serialize;

use sain_perception_sim::stats::{band_label, measure_frame, BandCounts, PerceptionStats};
use sain_perception_sim::{FrameTruth, SimPerception};
use sain_sim::episode::read_episodes;
use sain_sim::world::EpisodeWorld;
use sain_sim::Category;
use sain_types::Action;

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

/// One band of the report.
#[derive(Debug, Serialize)]
struct BandReport {
    band: String,
    counts: BandCounts,
    precision: Option<f64>,
    recall: Option<f64>,
    attribute_accuracy: Option<f64>,
    room_accuracy: Option<f64>,
    exact_copy_share: Option<f64>,
}

/// The JSON report.
#[derive(Debug, Serialize)]
struct StatsReport {
    episodes: usize,
    frames: usize,
    detector_queries: usize,
    seed: u64,
    bands: Vec<BandReport>,
    total: BandReport,
}

fn band_report(band: String, counts: BandCounts) -> BandReport {
    BandReport {
        band,
        precision: counts.precision(),
        recall: counts.recall(),
        attribute_accuracy: counts.attribute_accuracy(),
        room_accuracy: counts.room_accuracy(),
        exact_copy_share: counts.exact_copy_share(),
        counts,
    }
}

/// The tour: 12 left turns, then towards the goal along the shortest path.
fn tour_action(world: &EpisodeWorld, step: usize) -> Option<Action> {
    const SPIN: usize = 12;
    if step < SPIN {
        return Some(Action::TurnLeft);
    }
    world.shortest_path_action(0.2)
}

/// Runs `sain perception stats`.
pub fn stats(args: &StatsArgs, config: &SainConfig) -> Result<()> {
    let episodes = read_episodes(&args.episodes)?;
    let mut perception_config = config.models.builtin_perception.clone();
    if let Some(seed) = args.seed {
        perception_config.seed = seed;
    }
    let mut total = PerceptionStats::default();
    let (mut frames, mut queries, mut used) = (0usize, 0usize, 0usize);
    for episode in episodes.iter().take(args.count) {
        used += 1;
        let mut world = EpisodeWorld::new(episode, &config.world)?;
        let backend = SimPerception::new(
            Arc::clone(world.house()),
            config.world.camera,
            perception_config.clone(),
        )
        .context("invalid [models.builtin_perception] settings")?;
        let mut observation = world.reset();
        for step in 0..args.frames_per_episode {
            backend.publish(FrameTruth::new(
                observation.frame_id,
                world.frame(),
                world.pose_in_world(),
            ));
            frames += 1;
            // Query the target and every category in view, so misses, look-alikes and
            // attribute mistakes of all visible objects are counted.
            let mut categories: Vec<Category> = backend
                .frame(observation.frame_id)?
                .views
                .iter()
                .map(|v| v.category)
                .collect();
            categories.push(episode.target_category);
            categories.sort_by_key(|c| c.name());
            categories.dedup();
            for category in categories {
                measure_frame(&backend, observation.frame_id, category, &mut total)
                    .with_context(|| format!("measuring episode {}", episode.episode_id))?;
                queries += 1;
            }
            if step + 1 == args.frames_per_episode || world.is_done() {
                break;
            }
            let Some(action) = tour_action(&world, step) else {
                break;
            };
            observation = world.step(&action)?.observation;
        }
    }
    let all = total.total();
    let report = StatsReport {
        episodes: used,
        frames,
        detector_queries: queries,
        seed: perception_config.seed,
        bands: total
            .bands
            .iter()
            .enumerate()
            .map(|(i, b)| band_report(band_label(i), *b))
            .collect(),
        total: band_report("all".into(), all),
    };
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

fn print_report(report: &StatsReport) -> Result<()> {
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
        let c = BandCounts {
            descriptions: 4,
            exact_copies: 1,
            rooms_compared: 2,
            rooms_correct: 1,
            ..BandCounts::default()
        };
        let r = band_report("all".into(), c);
        assert_eq!(r.exact_copy_share, Some(0.25));
        assert_eq!(r.room_accuracy, Some(0.5));
    }
}
