//! A built-in episode as a rosbag2 bag: the frames along the tour of `sain frames` (or given
//! actions), with odometry and camera info, on the robot's topics.

use std::path::{Path, PathBuf};

use sain_eval::tools::frames_tour::tour_action;
use sain_sim::world::{EpisodeWorld, WorldError};
use sain_types::{Action, Observation};
use thiserror::Error;

use super::writer::BagWriter;
use super::BagError;
use crate::config::TopicNames;
use crate::msg::{Header, Time};
use crate::sensors::{camera_info_from_intrinsics, odometry_from_pose};
use crate::sim_robot::{frame_messages, SimRobotSettings};

/// Why an episode could not be exported.
#[derive(Debug, Error)]
pub enum ExportError {
    /// The bag could not be written.
    #[error(transparent)]
    Bag(#[from] BagError),
    /// The world refused a step.
    #[error(transparent)]
    World(#[from] WorldError),
}

/// What to export.
#[derive(Debug, Clone)]
pub struct ExportOptions {
    /// Topic names (the robot's configuration).
    pub topics: TopicNames,
    /// `32FC1` (metres) or `16UC1` (millimetres).
    pub depth_encoding: &'static str,
    /// Most frames written.
    pub max_frames: usize,
    /// Time between frames, seconds.
    pub frame_period_s: f64,
    /// Stamp of the first frame, nanoseconds since the epoch.
    pub start_ns: u64,
    /// The actions to walk (questions skipped); `None`: the tour of `sain frames`.
    pub actions: Option<Vec<Action>>,
}

impl Default for ExportOptions {
    fn default() -> Self {
        Self {
            topics: TopicNames::default(),
            depth_encoding: "32FC1",
            max_frames: 200,
            frame_period_s: 0.5,
            start_ns: 1_700_000_000_000_000_000,
            actions: None,
        }
    }
}

/// The optical frame's name in the exported messages.
pub const OPTICAL_FRAME: &str = "camera_color_optical_frame";

/// Writes the frames of `world`'s episode into the bag folder `out`; returns the folder and
/// the number of frames.
pub fn export_episode(
    world: &mut EpisodeWorld,
    out: &Path,
    options: &ExportOptions,
) -> Result<(PathBuf, usize), ExportError> {
    let mut bag = BagWriter::create(out)?;
    let settings = SimRobotSettings {
        depth_encoding: options.depth_encoding,
        ..SimRobotSettings::default()
    };
    let mut observation = world.reset();
    let mut frames = 0;
    let period_ns = (options.frame_period_s * 1e9).round() as u64;
    loop {
        let stamp_ns = options.start_ns + frames as u64 * period_ns;
        write_frame(&mut bag, &options.topics, &observation, stamp_ns, &settings)?;
        frames += 1;
        if frames >= options.max_frames || world.is_done() {
            break;
        }
        let action = match &options.actions {
            Some(list) => list.get(frames - 1).cloned(),
            None => tour_action(world, frames - 1),
        };
        let Some(action) = action else { break };
        observation = world.step(&action)?.observation;
    }
    Ok((bag.finish()?, frames))
}

fn write_frame(
    bag: &mut BagWriter,
    topics: &TopicNames,
    observation: &Observation,
    stamp_ns: u64,
    settings: &SimRobotSettings,
) -> Result<(), BagError> {
    let stamp = Time::from_ns(stamp_ns);
    let (rgb, depth) = frame_messages(&observation.rgb, &observation.depth_m, stamp, settings);
    let mut info = camera_info_from_intrinsics(&observation.intrinsics);
    info.header = Header::new(stamp, OPTICAL_FRAME);
    let odometry = odometry_from_pose(observation.odom_pose, stamp);
    bag.write(&topics.odometry, &odometry, stamp_ns)?;
    bag.write(&topics.camera_info, &info, stamp_ns)?;
    bag.write(&topics.rgb, &rgb, stamp_ns)?;
    bag.write(&topics.depth, &depth, stamp_ns)?;
    Ok(())
}
