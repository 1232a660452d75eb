//! IIGN episodes: a house (by seed), a start pose, a target instance and its view points.
//!
//! - [`io`]: JSON Lines files (optionally gzip) with a schema version and precise errors.
//! - [`generate`]: a seeded episode generator.
//! - [`check`]: consistency of an episode with the world it names.

pub mod check;
pub mod generate;
pub mod io;

use glam::DVec2;
use sain_types::Pose2;
use serde::{Deserialize, Serialize};

use crate::catalogue::Category;
use crate::house::{House, ObjectId};

pub use check::{check_episode, check_episode_set, EpisodeInconsistency, EpisodeProblem};
pub use generate::{generate_episodes, EpisodeGeneratorConfig};
pub use io::{
    read_bounded_line, read_episodes, write_episodes, BoundedLine, EpisodeFileError,
    MAX_EPISODE_LINE_BYTES, MAX_INSTRUCTION_CHARS,
};

/// Version of the episode file schema written by this build.
pub const EPISODE_SCHEMA_VERSION: u32 = 1;

/// One IIGN episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Episode {
    /// Schema version of the record; must equal [`EPISODE_SCHEMA_VERSION`].
    pub schema_version: u32,
    /// Unique id within its file, e.g. `"h0003-e01"`.
    pub episode_id: String,
    /// Seed of the procedural house (with the default generator configuration).
    pub house_seed: u64,
    /// Fingerprint of the generated house ([`house_fingerprint`]), to detect a file made with
    /// another generator version.
    pub house_fingerprint: String,
    /// Start position of the agent's base, world frame, metres.
    pub start_position_m: [f64; 2],
    /// Start heading, radians, counter-clockwise from world `+x`.
    pub start_yaw_rad: f64,
    /// Instance id of the goal object.
    pub target_object_id: u32,
    /// Category of the goal object (the instruction names only this).
    pub target_category: Category,
    /// The instruction given to the agent, e.g. "Search for the chair.".
    pub instruction: String,
    /// Geodesic distance from the start to the nearest view point, metres.
    pub start_distance_m: f64,
    /// Navigable positions from which the goal is seen up close, world frame, metres.
    pub view_points_m: Vec<[f64; 2]>,
}

impl Episode {
    /// The start pose in the world frame.
    pub fn start_pose(&self) -> Pose2 {
        Pose2::new(DVec2::from_array(self.start_position_m), self.start_yaw_rad)
    }

    /// The goal object's id.
    pub fn target(&self) -> ObjectId {
        ObjectId(self.target_object_id)
    }

    /// View points as vectors.
    pub fn view_points(&self) -> Vec<DVec2> {
        self.view_points_m
            .iter()
            .map(|p| DVec2::from_array(*p))
            .collect()
    }
}

/// The instruction for a category, as in the benchmark: "Search for the chair.".
pub fn instruction_for(category: Category) -> String {
    format!("Search for the {}.", category.name())
}

/// A short, stable fingerprint of a house: FNV-1a (64 bit) over its JSON serialisation.
pub fn house_fingerprint(house: &House) -> String {
    let bytes = serde_json::to_vec(house).unwrap_or_default();
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        hash ^= u64::from(b);
        hash = hash.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{hash:016x}")
}
