//! The state of one episode, grouped by concept.

use glam::DVec2;
use sain_types::{Action, Pose2};

use super::answers::AnswerCompiler;
use super::candidates::CandidateTracker;
use super::config::AgentConfig;
use super::dialogue::DialogueState;
use super::execution::Execution;
use super::frame_update::{FrameUpdater, RoomBeliefs};
use super::motion::Motion;
use super::sain_agent::{AgentError, AgentMaps};
use crate::maps::{ObjectMap, ObstacleMap, RoomMap, ValueMap};
use crate::route::RouteMemory;
use crate::scoring::{HistoryField, RouteMask};

/// Everything the agent remembers within one episode.
pub(super) struct Episode {
    /// The maps and route memory.
    pub maps: AgentMaps,
    /// The object candidates and notes on them.
    pub candidates: CandidateTracker,
    /// Facts, questions asked and the answer awaited.
    pub dialogue: DialogueState,
    /// Motion, goals and the candidate being approached or visited.
    pub execution: Execution,
    /// Room labels and relevance.
    pub rooms: RoomBeliefs,
    /// The frame integrated last.
    pub last_frame_id: Option<u64>,
    /// The last action and the pose it was taken from.
    pub last_action: Option<(Action, Pose2)>,
    /// Frames integrated since the graph and room maps were rebuilt.
    pub steps_since_refresh: u32,
    /// Step at which the current route session started.
    pub route_started_step: u32,
    /// Base positions after each processed observation, odometry frame.
    pub trajectory_in_odom_m: Vec<DVec2>,
    /// Whether the episode-start information question was considered.
    pub start_question_tried: bool,
    /// Whether the agent has stopped.
    pub stopped: bool,
    /// Times the heading fallback replaced the matcher's choice or a failed grounding.
    pub heading_fallbacks: u32,
}

impl Episode {
    /// The state at the start of an episode whose target category is `category` (if known).
    pub fn new(c: &AgentConfig, category: Option<String>) -> Result<Self, AgentError> {
        let obstacles = ObstacleMap::new(c.maps.obstacle).map_err(|source| AgentError::Map {
            step_index: 0,
            source,
        })?;
        let geometry = *obstacles.geometry();
        let objects = ObjectMap::new(c.maps.object).map_err(|source| AgentError::Map {
            step_index: 0,
            source,
        })?;
        Ok(Self {
            maps: AgentMaps {
                value: ValueMap::new(geometry),
                graph: None,
                rooms: RoomMap::new(c.maps.room),
                route: RouteMemory::new(),
                route_mask: RouteMask::new(geometry),
                history: HistoryField::new(geometry),
                obstacles,
            },
            candidates: CandidateTracker::new(objects),
            dialogue: DialogueState::new(category),
            execution: Execution::new(Motion::new(c.control)?, c.exploration.spin_turns),
            rooms: RoomBeliefs::default(),
            last_frame_id: None,
            last_action: None,
            steps_since_refresh: 0,
            route_started_step: 0,
            trajectory_in_odom_m: Vec::new(),
            start_question_tried: false,
            stopped: false,
            heading_fallbacks: 0,
        })
    }

    /// What answer compilation works on.
    pub fn answer_compiler(&mut self) -> AnswerCompiler<'_> {
        AnswerCompiler {
            maps: &mut self.maps,
            candidates: &mut self.candidates,
            dialogue: &mut self.dialogue,
            execution: &mut self.execution,
            rooms: &mut self.rooms,
            heading_fallbacks: &mut self.heading_fallbacks,
            route_started_step: &mut self.route_started_step,
        }
    }

    /// What a frame update works on.
    pub fn frame_updater(&mut self) -> FrameUpdater<'_> {
        FrameUpdater {
            maps: &mut self.maps,
            candidates: &mut self.candidates,
            rooms: &mut self.rooms,
            steps_since_refresh: &mut self.steps_since_refresh,
            facts: &self.dialogue.facts,
        }
    }
}
