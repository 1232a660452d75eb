//! `sain frames`: run an episode along a given or a tour trajectory and export every frame
//! (depth `.npy` in metres, RGB PNG, pose and intrinsics JSON) for other tools and `sain maps`.

use std::path::PathBuf;

use anyhow::Result;
use clap::{Args, ValueEnum};
use sain_eval::tools::action_script::parse_moves;
use sain_eval::tools::frames_folder::FramesWriter;
use sain_eval::tools::frames_tour::export_frames;
use sain_sim::world::EpisodeWorld;

use crate::config::SainConfig;

/// Which masks to export beside each frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MaskSource {
    /// No masks.
    None,
    /// Ground-truth masks of every visible instance of the target's category, from the world's
    /// instance ids (for inspecting the object map; the agent never gets these).
    TargetCategory,
}

/// Arguments of `sain frames`.
#[derive(Debug, Args)]
pub struct FramesArgs {
    /// Episode file.
    #[arg(long, default_value = "out/episodes.jsonl.gz")]
    pub episodes: PathBuf,
    /// Episode index or id.
    #[arg(long, default_value = "0")]
    pub episode: String,
    /// Output folder.
    #[arg(long, short, default_value = "out/frames")]
    pub out: PathBuf,
    /// Actions as for `sain play` (questions are skipped). Without it: a tour that spins 360
    /// degrees, walks the shortest path to the goal and spins again.
    #[arg(long)]
    pub actions: Option<String>,
    /// Most frames to write.
    #[arg(long, default_value_t = 200)]
    pub max_frames: usize,
    /// Masks to export with each frame.
    #[arg(long, value_enum, default_value_t = MaskSource::TargetCategory)]
    pub masks: MaskSource,
}

/// Runs `sain frames`.
pub fn run(args: &FramesArgs, config: &SainConfig) -> Result<()> {
    let episode = super::pick_episode(&args.episodes, &args.episode)?;
    let mut world = EpisodeWorld::new(&episode, &config.world)?;
    let camera = config.world.camera;
    let mut writer = FramesWriter::create(&args.out, camera.min_depth_m, camera.max_depth_m)?;
    let given = parse_moves(args.actions.as_deref())?;
    let written = export_frames(
        &mut world,
        &mut writer,
        given.as_deref(),
        args.max_frames,
        args.masks == MaskSource::TargetCategory,
    )?;
    outln!(
        "wrote {written} frames of episode {} to {}",
        episode.episode_id,
        args.out.display()
    );
    Ok(())
}
