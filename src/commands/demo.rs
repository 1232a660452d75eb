//! `sain demo`: the main job on the built-in world, from nothing: generate an episode set and
//! render the first episodes. (It grows into the benchmark.)

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use sain_sim::episode::{generate_episodes, write_episodes};

use crate::config::SainConfig;

/// Arguments of `sain demo`.
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Output folder.
    #[arg(long, short, default_value = "out/demo")]
    pub out: PathBuf,
    /// Number of episodes to generate.
    #[arg(long, default_value_t = 20)]
    pub count: usize,
    /// Number of episodes to render.
    #[arg(long, default_value_t = 3)]
    pub render: usize,
    /// Seed of the set.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// Runs `sain demo`.
pub fn run(args: &DemoArgs, config: &SainConfig) -> Result<()> {
    let started = std::time::Instant::now();
    let episodes = generate_episodes(args.count, args.seed, &config.episodes)?;
    let file = args.out.join("episodes.jsonl.gz");
    write_episodes(&file, &episodes)?;
    outln!(
        "generated {} episodes -> {}",
        episodes.len(),
        file.display()
    );
    for episode in episodes.iter().take(args.render) {
        let files = sain_eval::tools::episode_render::render_episode_files(
            episode,
            &config.world,
            &args.out.join("render"),
            40.0,
        )?;
        outln!(
            "rendered {} ({}, start distance {:.2} m):",
            episode.episode_id,
            episode.instruction,
            episode.start_distance_m
        );
        for f in files {
            outln!("  {}", f.display());
        }
    }
    outln!("done in {:.1} s", started.elapsed().as_secs_f64());
    Ok(())
}
