//! `sain episode-stats`: the distributions of a built-in episode set's houses and episodes
//! (house area, extent, rooms, objects, same-category distractors, start distance).

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;

use glam::DVec2;
use sain_eval::eval_set::EvalSet;
use sain_sim::episode::{read_episodes, Episode};
use sain_sim::generator::{generate_house, GeneratorConfig};
use sain_sim::house::{Annotation, House};
use sain_sim::viewpoints::{object_hidden_share, ViewPointConfig};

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

/// Width of a doorway above which it is a left-out wall (open plan or L-shaped room) rather
/// than a door or passage, metres (the widest passage the default generator makes is 2.4 m).
const LEFT_OUT_WALL_MIN_WIDTH_M: f64 = 2.4;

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
    let config = GeneratorConfig::default();
    let mut houses: BTreeMap<u64, House> = BTreeMap::new();
    for e in &episodes {
        if let std::collections::btree_map::Entry::Vacant(slot) = houses.entry(e.house_seed) {
            let house = generate_house(e.house_seed, &config)
                .with_context(|| format!("house {} of {}", e.house_seed, e.episode_id))?;
            slot.insert(house);
        }
    }
    println!(
        "{label}: {} episodes in {} houses (episodes ready in {episodes_s:.1} s)",
        episodes.len(),
        houses.len()
    );
    let per_house = |f: &dyn Fn(&House) -> f64| houses.values().map(f).collect::<Vec<f64>>();
    let rows: Vec<(&str, Vec<f64>)> = vec![
        (
            "house area, m2",
            per_house(&|h| h.rooms.iter().map(|r| r.rect.area_m2()).sum()),
        ),
        (
            "house extent (longer side), m",
            per_house(&|h| h.bounds.size().max_element()),
        ),
        ("rooms per house", per_house(&|h| h.rooms.len() as f64)),
        (
            "walls left out per house",
            per_house(&|h| {
                h.doorways
                    .iter()
                    .filter(|d| {
                        d.lintel_height_m.is_none() && d.width_m > LEFT_OUT_WALL_MIN_WIDTH_M
                    })
                    .count() as f64
            }),
        ),
        ("objects per house", per_house(&|h| h.objects.len() as f64)),
        (
            "same-category distractors per target",
            per_episode(&episodes, &houses, |h, e| {
                h.objects_of(e.target_category).count().saturating_sub(1) as f64
            }),
        ),
        (
            "attributes the closest distractor differs in",
            per_episode(&episodes, &houses, closest_distractor_difference),
        ),
        (
            "target hidden from its view points, %",
            per_episode(&episodes, &houses, |h, e| 100.0 * hidden_share(h, e)),
        ),
        (
            "start distance (geodesic), m",
            episodes.iter().map(|e| e.start_distance_m).collect(),
        ),
    ];
    println!(
        "{:<46} {:>8} {:>8} {:>8} {:>8} {:>8}",
        "", "min", "median", "mean", "p90", "max"
    );
    for (name, values) in rows {
        let s = Summary::of(values);
        println!(
            "{name:<46} {:>8.1} {:>8.1} {:>8.1} {:>8.1} {:>8.1}",
            s.min, s.median, s.mean, s.p90, s.max
        );
    }
    Ok(())
}

fn per_episode(
    episodes: &[Episode],
    houses: &BTreeMap<u64, House>,
    f: impl Fn(&House, &Episode) -> f64,
) -> Vec<f64> {
    episodes
        .iter()
        .filter_map(|e| houses.get(&e.house_seed).map(|h| f(h, e)))
        .collect()
}

/// Mean over the episode's view points of the share of the target's sample points that other
/// objects or walls hide (see [`object_hidden_share`]).
fn hidden_share(house: &House, episode: &Episode) -> f64 {
    let Some(target) = house.object(episode.target()) else {
        return f64::NAN;
    };
    let height = ViewPointConfig::default().sensor_height_m;
    let shares: Vec<f64> = episode
        .view_points_m
        .iter()
        .map(|&[x, y]| object_hidden_share(house, target, DVec2::new(x, y), height))
        .collect();
    if shares.is_empty() {
        return f64::NAN;
    }
    shares.iter().sum::<f64>() / shares.len() as f64
}

/// Of colour, material, texture, shape, size and room type: how many differ between the
/// target and the same-category distractor most like it.
fn closest_distractor_difference(house: &House, episode: &Episode) -> f64 {
    let Some(target) = house.object(episode.target()) else {
        return f64::NAN;
    };
    house
        .objects_of(episode.target_category)
        .filter(|o| o.id != target.id)
        .map(|o| attribute_differences(&target.annotation, &o.annotation))
        .min()
        .map_or(f64::NAN, |n| n as f64)
}

fn attribute_differences(a: &Annotation, b: &Annotation) -> usize {
    [
        a.colour != b.colour,
        a.material != b.material,
        a.texture != b.texture,
        a.shape != b.shape,
        a.size != b.size,
        a.room_type != b.room_type,
    ]
    .into_iter()
    .filter(|d| *d)
    .count()
}

/// Order statistics of a sample (NaN values dropped; all NaN for an empty sample).
struct Summary {
    min: f64,
    median: f64,
    mean: f64,
    p90: f64,
    max: f64,
}

impl Summary {
    fn of(mut values: Vec<f64>) -> Self {
        values.retain(|v| v.is_finite());
        values.sort_by(f64::total_cmp);
        let at = |q: f64| -> f64 {
            if values.is_empty() {
                return f64::NAN;
            }
            let i = ((values.len() - 1) as f64 * q).round() as usize;
            values.get(i).copied().unwrap_or(f64::NAN)
        };
        let mean = if values.is_empty() {
            f64::NAN
        } else {
            values.iter().sum::<f64>() / values.len() as f64
        };
        Self {
            min: at(0.0),
            median: at(0.5),
            mean,
            p90: at(0.9),
            max: at(1.0),
        }
    }
}
