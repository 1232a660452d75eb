//! Frames of an episode for other tools (`sain frames`): the world walked along given
//! actions or the tour (a spin, the shortest path to the goal, a spin), every observation
//! written to a [frames folder](crate::tools::frames_folder).

use std::path::PathBuf;

use sain_sim::world::{EpisodeWorld, WorldError};
use sain_types::Action;
use thiserror::Error;

use crate::tools::frames_folder::{FramesFolderError, FramesWriter};

/// Left turns of each spin of the tour (12 x 30 degrees).
pub const TOUR_SPIN_TURNS: usize = 12;

/// Visible pixels an instance needs for its mask to be exported.
pub const MIN_MASK_PX: usize = 50;

/// Why the frames could not be exported.
#[derive(Debug, Error)]
pub enum FramesTourError {
    /// A frame could not be written.
    #[error("writing frame {frame} to {dir}: {source}")]
    Write {
        /// Frames written before it.
        frame: usize,
        /// The output folder.
        dir: PathBuf,
        /// The cause.
        source: FramesFolderError,
    },
    /// The world refused a step.
    #[error(transparent)]
    World(#[from] WorldError),
}

/// The first part of the tour at `step`: 12 left turns, then towards the goal along the
/// shortest path; `None` at the goal.
pub fn spin_then_goal_action(world: &EpisodeWorld, step: usize) -> Option<Action> {
    if step < TOUR_SPIN_TURNS {
        return Some(Action::TurnLeft);
    }
    world.shortest_path_action(0.2)
}

/// The tour's action at `step`: [`spin_then_goal_action`], then 12 left turns counted from
/// when the goal was reached; `None` when done.
pub fn tour_action(world: &EpisodeWorld, step: usize) -> Option<Action> {
    if let Some(action) = spin_then_goal_action(world, step) {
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
    (turned < TOUR_SPIN_TURNS).then_some(Action::TurnLeft)
}

/// Ground-truth masks of every visible instance of the target's category in the world's
/// current frame (at least [`MIN_MASK_PX`] pixels), from its instance ids: for inspecting
/// the object map; the agent never gets these.
pub fn target_category_masks(world: &EpisodeWorld) -> Vec<(String, Vec<bool>)> {
    let category = world.episode().target_category;
    let ids = world.frame().instance_ids.as_raw();
    let mut out = Vec::new();
    for object in world.house().objects_of(category) {
        let mask: Vec<bool> = ids.iter().map(|&id| id == object.id.0).collect();
        if mask.iter().filter(|&&m| m).count() >= MIN_MASK_PX {
            out.push((category.name().to_string(), mask));
        }
    }
    out
}

/// Resets `world` and writes its observations into `writer`, the start view first, then
/// one per step of `actions` (the tour when `None`) until `max_frames` are written, the
/// episode ends, the actions run out or one is `Stop`; with `target_masks`, each frame gets
/// [`target_category_masks`]. Returns the frames written.
pub fn export_frames(
    world: &mut EpisodeWorld,
    writer: &mut FramesWriter,
    actions: Option<&[Action]>,
    max_frames: usize,
    target_masks: bool,
) -> Result<usize, FramesTourError> {
    let mut observation = world.reset();
    let mut written = 0usize;
    let mut step = 0usize;
    loop {
        let masks = if target_masks {
            target_category_masks(world)
        } else {
            Vec::new()
        };
        writer
            .write(&observation, &masks)
            .map_err(|source| FramesTourError::Write {
                frame: written,
                dir: writer.dir().to_path_buf(),
                source,
            })?;
        written += 1;
        if written >= max_frames || world.is_done() {
            break;
        }
        let next = match actions {
            Some(actions) => actions.get(step).cloned(),
            None => tour_action(world, step),
        };
        step += 1;
        let Some(action) = next else { break };
        if action == Action::Stop {
            break;
        }
        observation = world.step(&action)?.observation;
    }
    Ok(written)
}
