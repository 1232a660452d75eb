//! `sain render`: the start view of one episode and a top-down map of its house
//! ([`sain_eval::tools::episode_render::render_episode_files`]).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use sain_eval::tools::episode_render::render_episode_files;

use crate::config::SainConfig;

/// Arguments of `sain render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// Episode file.
    #[arg(long, default_value = "out/episodes.jsonl.gz")]
    pub episodes: PathBuf,
    /// Episode index or id.
    #[arg(long, default_value = "0")]
    pub episode: String,
    /// Output folder.
    #[arg(long, short, default_value = "out/render")]
    pub out: PathBuf,
    /// Scale of the top-down map, pixels per metre.
    #[arg(long, default_value_t = 40.0)]
    pub pixels_per_m: f64,
}

/// Runs `sain render`.
pub fn run(args: &RenderArgs, config: &SainConfig) -> Result<()> {
    let episode = super::pick_episode(&args.episodes, &args.episode)?;
    let files = render_episode_files(&episode, &config.world, &args.out, args.pixels_per_m)?;
    outln!(
        "episode {} ({}; target {} #{}, start distance {:.2} m):",
        episode.episode_id,
        episode.instruction,
        episode.target_category.name(),
        episode.target_object_id,
        episode.start_distance_m
    );
    for f in files {
        outln!("  {}", f.display());
    }
    Ok(())
}
