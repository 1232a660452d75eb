//! `sain frames`: run an episode along a given or a tour trajectory and export every frame
//! (depth `.npy` in metres, RGB PNG, pose and intrinsics JSON) for other tools and `sain maps`.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use sain_sim::world::EpisodeWorld;
use sain_types::Action;

use crate::config::SainConfig;
use crate::frames_folder::FramesWriter;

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
    let given: Option<Vec<Action>> = match &args.actions {
        Some(text) => Some(
            super::play::parse_actions(text)?
                .into_iter()
                .filter(Action::is_counted_step)
                .collect(),
        ),
        None => None,
    };
    let mut observation = world.reset();
    let mut written = 0usize;
    let mut step = 0usize;
    loop {
        writer
            .write(&observation, &masks(&world, args.masks))
            .with_context(|| format!("writing frame {written} to {}", args.out.display()))?;
        written += 1;
        if written >= args.max_frames || world.is_done() {
            break;
        }
        let next = match &given {
            Some(actions) => actions.get(step).cloned(),
            None => tour_action(&world, step),
        };
        step += 1;
        let Some(action) = next else { break };
        if action == Action::Stop {
            break;
        }
        observation = world.step(&action)?.observation;
    }
    outln!(
        "wrote {written} frames of episode {} to {}",
        episode.episode_id,
        args.out.display()
    );
    Ok(())
}

/// The tour: 12 left turns, then towards the goal along the shortest path, then 12 turns.
fn tour_action(world: &EpisodeWorld, step: usize) -> Option<Action> {
    const SPIN: usize = 12;
    if step < SPIN {
        return Some(Action::TurnLeft);
    }
    if let Some(action) = world.shortest_path_action(0.2) {
        return Some(action);
    }
    // At the goal: one more spin, counted from when the goal was reached.
    let turned = world
        .log()
        .trajectory
        .windows(2)
        .rev()
        .take_while(|w| w[0].position_m == w[1].position_m)
        .count();
    (turned < SPIN).then_some(Action::TurnLeft)
}

fn masks(world: &EpisodeWorld, source: MaskSource) -> Vec<(String, Vec<bool>)> {
    if source == MaskSource::None {
        return Vec::new();
    }
    let category = world.episode().target_category;
    let ids = world.frame().instance_ids.as_raw();
    let mut out = Vec::new();
    for object in world.house().objects_of(category) {
        let mask: Vec<bool> = ids.iter().map(|&id| id == object.id.0).collect();
        if mask.iter().filter(|&&m| m).count() >= 50 {
            out.push((category.name().to_string(), mask));
        }
    }
    out
}
