//! A built-in episode run through the robot node's control loop: a simulated robot in the
//! episode's house renders the camera, publishes odometry and executes the node's velocity
//! commands continuously (with sliding), the built-in perception sees the frames the robot
//! publishes, and the world's oracle answers the questions. The outcome is scored like a
//! native run, so that the two can be compared: where they differ, continuous motion is the
//! reason (a move ends within the tolerances, not at exactly 0.25 m or 30 degrees).

use std::sync::Arc;

use sain_core::agent::{apply_variant, AgentError, SainAgent};
use sain_eval::run::agent_run::StepView;
use sain_eval::run::model_set::{ModelSetError, ModelSource};
use sain_eval::run::outcome::{score_log, ScoredEpisode};
use sain_eval::SuccessConfig;
use sain_perception_sim::{FrameTruth, SimPerception};
use sain_sim::episode::Episode;
use sain_sim::world::{EpisodeLog, EpisodeWorld, WorldConfig, WorldError};
use sain_types::{CameraIntrinsics, DepthImage, Pose2, RgbImage};
use thiserror::Error;

use crate::config::RobotConfig;
use crate::link::{Inbound, LinkError, RobotLink};
use crate::msg::{CameraInfo, Flag, Image, Odometry, PoseStamped, RosMessage, Twist};
use crate::record::{RunRecorder, StepRecord};
use crate::session::{RobotSession, SessionError, TopicAnswers};
use crate::sim_robot::{Faults, Scene, SimRobotSettings, SimulatedRobot};

/// Why a closed-loop run failed.
#[derive(Debug, Error)]
pub enum ClosedLoopError {
    /// The world refused the episode or a pose.
    #[error(transparent)]
    World(#[from] WorldError),
    /// The models could not be built.
    #[error(transparent)]
    Models(#[from] ModelSetError),
    /// The variant or the agent's settings.
    #[error(transparent)]
    Agent(#[from] AgentError),
    /// No such variant.
    #[error(transparent)]
    Variant(#[from] sain_core::agent::UnknownVariant),
    /// The node stopped.
    #[error(transparent)]
    Session(#[from] SessionError),
    /// The episode could not be scored.
    #[error("scoring: {0}")]
    Score(String),
}

/// The episode's house as the simulated robot's scene.
pub struct WorldScene {
    world: EpisodeWorld,
    perception: Option<Arc<SimPerception>>,
    intrinsics: CameraIntrinsics,
}

impl Scene for WorldScene {
    fn view(&mut self, base: Pose2, stamp_ns: u64) -> (RgbImage, DepthImage, CameraIntrinsics) {
        // The robot's poses come from the navigator's sliding, so they are navigable.
        let _ = self.world.place(base);
        if let Some(sim) = &self.perception {
            sim.publish(FrameTruth::new(stamp_ns, self.world.frame(), base));
        }
        let frame = self.world.frame();
        (frame.rgb.clone(), frame.depth_m.clone(), self.intrinsics)
    }

    fn drive(&mut self, from: Pose2, forward_m: f64, turn_rad: f64) -> Pose2 {
        let position = if forward_m > 0.0 {
            self.world
                .navigator()
                .slide(from.position_m, from.heading(), forward_m)
        } else {
            from.position_m
        };
        Pose2::new(
            position,
            sain_types::pose::wrap_angle_rad(from.yaw_rad + turn_rad),
        )
    }

    fn answer(&mut self, base: Pose2, question: &str) -> String {
        let _ = self.world.place(base);
        self.world.ask_here(question)
    }
}

/// Every message through its CDR encoding, as it would cross the wire.
struct OverTheWire<L: RobotLink>(L);

fn round_trip<M: RosMessage>(m: &M) -> Result<M, LinkError> {
    M::decode(&m.encode()).map_err(|e| LinkError::Malformed {
        topic: "(simulated)".into(),
        type_name: M::TYPE_NAME,
        reason: e.to_string(),
    })
}

impl<L: RobotLink> RobotLink for OverTheWire<L> {
    fn now_s(&self) -> f64 {
        self.0.now_s()
    }
    fn receive(&mut self, timeout_s: f64) -> Result<Vec<Inbound>, LinkError> {
        self.0
            .receive(timeout_s)?
            .into_iter()
            .map(|m| {
                Ok(match m {
                    Inbound::Rgb(i) => Inbound::Rgb(round_trip::<Image>(&i)?),
                    Inbound::Depth(i) => Inbound::Depth(round_trip::<Image>(&i)?),
                    Inbound::CameraInfo(c) => {
                        Inbound::CameraInfo(Box::new(round_trip::<CameraInfo>(&c)?))
                    }
                    Inbound::Odometry(o) => {
                        Inbound::Odometry(Box::new(round_trip::<Odometry>(&o)?))
                    }
                    Inbound::EmergencyStop(on) => {
                        Inbound::EmergencyStop(round_trip(&Flag { data: on })?.data)
                    }
                    other => other,
                })
            })
            .collect()
    }
    fn send_velocity(&mut self, twist: &Twist) -> Result<(), LinkError> {
        self.0.send_velocity(&round_trip(twist)?)
    }
    fn send_goal(&mut self, goal: &PoseStamped) -> Result<(), LinkError> {
        self.0.send_goal(&round_trip(goal)?)
    }
    fn send_question(&mut self, text: &str) -> Result<(), LinkError> {
        self.0.send_question(text)
    }
    fn send_status(&mut self, json: &str) -> Result<(), LinkError> {
        self.0.send_status(json)
    }
}

/// A closed-loop run and the native run of the same episode.
#[derive(Debug, Clone)]
pub struct ClosedLoopOutcome {
    /// Through the node and the simulated robot.
    pub robot: ScoredEpisode,
    /// The built-in world's own run (discrete actions).
    pub native: ScoredEpisode,
    /// Simulated time of the robot run, seconds.
    pub robot_time_s: f64,
    /// Moves that ended by timeout (blocked by an obstacle).
    pub moves_timed_out: u32,
    /// Largest gap between a counted step's pose in the two runs while their actions were
    /// the same, metres (how far continuous motion drifted before they parted).
    pub max_drift_m: f64,
    /// Counted steps after which both runs took the same actions.
    pub same_actions_for_steps: usize,
}

/// How the node and the simulated robot are connected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Transport {
    /// In this thread, on the simulated clock (every message through its CDR encoding).
    InProcess,
    /// Over DDS between two participants, in real time (the node's live link).
    #[cfg(feature = "ros2")]
    Dds,
}

/// The node's control loop over `link`; returns its log and steps.
fn run_node(
    config: &RobotConfig,
    link: &mut dyn RobotLink,
    agent: SainAgent,
    instruction: String,
) -> Result<(EpisodeLog, Vec<StepRecord>), ClosedLoopError> {
    let mut answers = TopicAnswers;
    let mut watch = |_: &StepView| {};
    let mut recorder = RunRecorder::new(&mut watch);
    RobotSession::new(config, link, &mut answers, Some(instruction)).run(agent, &mut recorder)?;
    Ok((recorder.log.clone(), recorder.steps.clone()))
}

/// The node on its DDS link in a thread of its own, the robot's side in this one.
#[cfg(feature = "ros2")]
fn run_over_dds<S: Scene>(
    config: &RobotConfig,
    robot: &mut SimulatedRobot<S>,
    agent: SainAgent,
    instruction: String,
) -> Result<(EpisodeLog, Vec<StepRecord>), ClosedLoopError> {
    use std::sync::atomic::{AtomicBool, Ordering};
    let stop = AtomicBool::new(false);
    let mut side = crate::dds_robot::DdsRobotSide::new(config)
        .map_err(|e| ClosedLoopError::Session(e.into()))?;
    std::thread::scope(|scope| {
        let node = scope.spawn(|| {
            let result = crate::dds::DdsLink::new(config)
                .map_err(|e| ClosedLoopError::Session(e.into()))
                .and_then(|mut link| run_node(config, &mut link, agent, instruction));
            stop.store(true, Ordering::SeqCst);
            result
        });
        let driven = side.drive(robot, &stop);
        stop.store(true, Ordering::SeqCst);
        let node = node
            .join()
            .map_err(|_| ClosedLoopError::Score("the node's thread panicked".into()))?;
        driven.map_err(|e| ClosedLoopError::Session(e.into()))?;
        node
    })
}

/// Runs `episode` with `variant` through the node's control loop against a simulated robot
/// connected by `transport`, and natively, and scores both.
pub fn run_closed_loop(
    episode: &Episode,
    variant: &str,
    world_config: &WorldConfig,
    robot_config: &RobotConfig,
    settings: SimRobotSettings,
    transport: Transport,
) -> Result<ClosedLoopOutcome, ClosedLoopError> {
    let success = SuccessConfig::default();
    let native = sain_eval::run::agent_run::run_variant(
        episode,
        variant,
        world_config,
        &sain_eval::run::agent_run::RunOptions {
            keep_traces: true,
            ..Default::default()
        },
    )
    .map_err(|e| ClosedLoopError::Score(e.to_string()))?;
    let native_scored = score_log(&episode.episode_id, &native.log, &success)
        .map_err(|e| ClosedLoopError::Score(e.to_string()))?;

    let mut world = EpisodeWorld::new(episode, world_config)?;
    let source = ModelSource::builtin();
    let models = source.for_episode(&world, world_config.camera, episode)?;
    let mut agent_config = apply_variant(variant, &sain_core::agent::AgentConfig::default())?;
    if let Some(cap) = world_config.max_questions {
        agent_config.dialogue.budget.total = Some(
            agent_config
                .dialogue
                .budget
                .total
                .map_or(cap, |t| t.min(cap)),
        );
    }
    let agent = SainAgent::new(agent_config, models.models.clone())?;
    let start = episode.start_pose();
    world.reset();
    let scene = WorldScene {
        world,
        perception: models.perception.clone(),
        intrinsics: world_config.camera.intrinsics(),
    };
    let robot = SimulatedRobot::new(scene, start, settings, Faults::default());
    let mut config = robot_config.clone();
    config.max_steps = world_config.max_steps;
    config.camera.translation_m = [0.0, 0.0, world_config.camera.sensor_height_m];
    config.camera.rpy_deg = [0.0; 3];
    config.camera.min_depth_m = world_config.camera.min_depth_m;
    config.camera.max_depth_m = world_config.camera.max_depth_m;
    let instruction = episode.instruction.clone();
    let (node_log, steps, mut robot) = match transport {
        Transport::InProcess => {
            let mut link = OverTheWire(robot);
            let (log, steps) = run_node(&config, &mut link, agent, instruction)?;
            (log, steps, link.0)
        }
        #[cfg(feature = "ros2")]
        Transport::Dds => {
            let mut robot = robot;
            let (log, steps) = run_over_dds(&config, &mut robot, agent, instruction)?;
            (log, steps, robot)
        }
    };
    let robot_time_s = robot.elapsed_s();

    // The robot's trajectory in the world frame, one pose per counted step.
    let world_poses: Vec<Pose2> = node_log
        .trajectory
        .iter()
        .map(|p| compose(start, *p))
        .collect();
    let scene = robot.scene();
    let mut distances = Vec::with_capacity(world_poses.len());
    for p in &world_poses {
        scene.world.place(*p)?;
        distances.push(scene.world.distance_to_goal_m());
    }
    let log = EpisodeLog {
        start_distance_m: native.log.start_distance_m,
        distance_to_goal_m: distances,
        trajectory: world_poses.clone(),
        dialogue: scene.world.log().dialogue.clone(),
        ..node_log.clone()
    };
    let robot_scored = score_log(&episode.episode_id, &log, &success)
        .map_err(|e| ClosedLoopError::Score(e.to_string()))?;

    let robot_actions: Vec<_> = steps
        .iter()
        .filter(|s| s.action.is_counted_step())
        .map(|s| s.action.clone())
        .collect();
    let native_actions: Vec<_> = native
        .traces
        .iter()
        .filter(|t| t.action.is_counted_step())
        .map(|t| t.action.clone())
        .collect();
    let same = robot_actions
        .iter()
        .zip(&native_actions)
        .take_while(|(a, b)| a == b)
        .count();
    let max_drift_m = world_poses
        .iter()
        .zip(&native.log.trajectory)
        .take(same + 1)
        .map(|(a, b)| (a.position_m - b.position_m).length())
        .fold(0.0, f64::max);
    Ok(ClosedLoopOutcome {
        robot: robot_scored,
        native: native_scored,
        robot_time_s,
        moves_timed_out: node_log.collisions,
        max_drift_m,
        same_actions_for_steps: same,
    })
}

/// `local` (expressed in `frame`'s frame) in the frame `frame` is expressed in.
fn compose(frame: Pose2, local: Pose2) -> Pose2 {
    let (s, c) = frame.yaw_rad.sin_cos();
    let p = local.position_m;
    Pose2::new(
        frame.position_m + glam::DVec2::new(c * p.x - s * p.y, s * p.x + c * p.y),
        sain_types::pose::wrap_angle_rad(frame.yaw_rad + local.yaw_rad),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use sain_eval::run::eval_set::EvalSet;

    #[test]
    fn built_in_episodes_complete_through_the_node_as_their_native_runs_begin() {
        let episodes = EvalSet::Ci.generate().unwrap();
        let mut world = WorldConfig::default();
        world.camera.width_px = 160;
        world.camera.height_px = 120;
        world.max_steps = 150;
        let robot = RobotConfig::default();
        let settings = SimRobotSettings {
            camera_period_s: 0.2,
            ..SimRobotSettings::default()
        };
        let mut successes = (0, 0);
        for episode in episodes.iter().take(3) {
            let out = run_closed_loop(
                episode,
                "sain-d",
                &world,
                &robot,
                settings.clone(),
                Transport::InProcess,
            )
            .unwrap();
            // The spin and the first moves are the same actions; the poses then differ by
            // the moves' tolerances (0.01 m, 0.5 degrees) and the plans part.
            assert!(
                out.same_actions_for_steps >= 12,
                "{}: {out:?}",
                episode.episode_id
            );
            assert!(out.max_drift_m < 0.05, "{}: {out:?}", episode.episode_id);
            assert!(
                out.robot.metrics.steps > 0 && out.moves_timed_out == 0,
                "{out:?}"
            );
            successes.0 += u32::from(out.robot.metrics.success);
            successes.1 += u32::from(out.native.metrics.success);
        }
        assert_eq!(successes, (1, 1), "episode h0000-e00 succeeds both ways");
    }
}
