//! `sain episodes`: generate, check and list episode files.

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use sain_sim::episode::{generate_episodes, read_episodes, write_episodes};
use sain_sim::generator::generate_house;
use sain_sim::navigation::Navigator;

use crate::config::SainConfig;

/// Episode file commands.
#[derive(Debug, Subcommand)]
pub enum EpisodesCommand {
    /// Generate a seeded episode set and write it as JSON Lines (gzip if the name ends in .gz).
    Generate(GenerateArgs),
    /// Check every episode of a file against the world (house, target, navigable start).
    Check(CheckArgs),
    /// List the episodes of a file.
    List(CheckArgs),
}

/// Arguments of `sain episodes generate`.
#[derive(Debug, Args)]
pub struct GenerateArgs {
    /// Number of episodes.
    #[arg(long, default_value_t = 50)]
    pub count: usize,
    /// Seed of the set (houses and episodes derive from it).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output file (.jsonl or .jsonl.gz).
    #[arg(long, short, default_value = "out/episodes.jsonl.gz")]
    pub out: PathBuf,
    /// Episodes per house (overrides [episodes] episodes_per_house).
    #[arg(long)]
    pub per_house: Option<usize>,
    /// Smallest geodesic start distance, metres (overrides the config).
    #[arg(long)]
    pub min_distance_m: Option<f64>,
    /// Largest geodesic start distance, metres (overrides the config).
    #[arg(long)]
    pub max_distance_m: Option<f64>,
    /// Replace the output file if it exists.
    #[arg(long)]
    pub force: bool,
}

/// Arguments naming an episode file.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// Episode file.
    pub file: PathBuf,
}

/// Runs an episodes subcommand.
pub fn run(command: &EpisodesCommand, config: &SainConfig) -> Result<()> {
    match command {
        EpisodesCommand::Generate(args) => generate(args, config),
        EpisodesCommand::Check(args) => check(args, config),
        EpisodesCommand::List(args) => list(args),
    }
}

fn generate(args: &GenerateArgs, config: &SainConfig) -> Result<()> {
    let mut gen = config.episodes.clone();
    if let Some(n) = args.per_house {
        gen.episodes_per_house = n;
    }
    if let Some(d) = args.min_distance_m {
        gen.min_start_distance_m = d;
    }
    if let Some(d) = args.max_distance_m {
        gen.max_start_distance_m = d;
    }
    if args.count == 0 {
        bail!("--count must be at least 1 (an episode file with no episode is refused by every reader)");
    }
    if args.out.exists() && !args.force {
        bail!(
            "{} exists; pass --force to replace it, or choose another --out",
            args.out.display()
        );
    }
    let started = std::time::Instant::now();
    let episodes = generate_episodes(args.count, args.seed, &gen)?;
    write_episodes(&args.out, &episodes)?;
    let houses: std::collections::BTreeSet<u64> = episodes.iter().map(|e| e.house_seed).collect();
    let mean_d = episodes.iter().map(|e| e.start_distance_m).sum::<f64>() / episodes.len() as f64;
    outln!(
        "wrote {} episodes over {} houses to {} (mean start distance {:.2} m, {:.1} s)",
        episodes.len(),
        houses.len(),
        args.out.display(),
        mean_d,
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

fn check(args: &CheckArgs, config: &SainConfig) -> Result<()> {
    let episodes = read_episodes(&args.file)?;
    let mut houses: std::collections::HashMap<u64, Arc<sain_sim::House>> = Default::default();
    for (index, episode) in episodes.iter().enumerate() {
        let house = match houses.get(&episode.house_seed) {
            Some(h) => h.clone(),
            None => {
                let h = Arc::new(generate_house(episode.house_seed, &config.world.generator)?);
                houses.insert(episode.house_seed, h.clone());
                h
            }
        };
        let navigator = Navigator::new(&house, config.world.navigation.clone())?;
        sain_sim::episode::check_episode(episode, &house, &navigator).with_context(|| {
            format!(
                "{}: episode {index} ({}) does not fit its house",
                args.file.display(),
                episode.episode_id
            )
        })?;
    }
    outln!(
        "{}: all {} episodes are consistent with the world",
        args.file.display(),
        episodes.len()
    );
    Ok(())
}

fn list(args: &CheckArgs) -> Result<()> {
    let episodes = read_episodes(&args.file)?;
    outln!(
        "{:<5} {:<12} {:>20} {:>7} {:<16} {:>8}",
        "index",
        "id",
        "house seed",
        "target",
        "category",
        "d0 [m]"
    );
    for (i, e) in episodes.iter().enumerate() {
        outln!(
            "{:<5} {:<12} {:>20} {:>7} {:<16} {:>8.2}",
            i,
            e.episode_id,
            e.house_seed,
            e.target_object_id,
            e.target_category.name(),
            e.start_distance_m
        );
    }
    Ok(())
}
