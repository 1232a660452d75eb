//! `sain render`: the start view of one episode and a top-down map of its house.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;
use sain_sim::topdown::{draw_top_down, TopDownOverlay};
use sain_sim::world::EpisodeWorld;

use crate::config::SainConfig;
use crate::images;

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
    let files = render_episode(&episode, config, &args.out, args.pixels_per_m)?;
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

/// Renders the start view and the top-down map of `episode` into `out`, returning the files.
pub fn render_episode(
    episode: &sain_sim::episode::Episode,
    config: &SainConfig,
    out: &Path,
    pixels_per_m: f64,
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut world = EpisodeWorld::new(episode, &config.world)?;
    let observation = world.reset();
    let frame = world.frame();
    let prefix = episode.episode_id.clone();
    let rgb = out.join(format!("{prefix}_start_rgb.png"));
    let depth = out.join(format!("{prefix}_start_depth_mm.png"));
    let depth_preview = out.join(format!("{prefix}_start_depth_preview.png"));
    let ids = out.join(format!("{prefix}_start_instances.png"));
    let top = out.join(format!("{prefix}_topdown.png"));
    images::save_rgb(&rgb, &observation.rgb)?;
    images::save_depth(
        &depth,
        &depth_preview,
        &observation.depth_m,
        config.world.camera.max_depth_m,
    )?;
    images::save_instances(
        &ids,
        frame.instance_ids.width_px(),
        frame.instance_ids.height_px(),
        frame.instance_ids.as_raw(),
    )?;
    let overlay = TopDownOverlay {
        start: Some(episode.start_pose()),
        agent: Some(world.pose_in_world()),
        target: Some(episode.target()),
        view_points_m: episode.view_points(),
        path_m: world.path_to_goal_m(),
        ..Default::default()
    };
    let picture = draw_top_down(world.house(), &overlay, pixels_per_m);
    images::save_rgb(&top, &picture)?;
    Ok(vec![rgb, depth, depth_preview, ids, top])
}
