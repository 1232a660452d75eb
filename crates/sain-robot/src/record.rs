//! What a robot or bag run keeps of each step: the decision, where it was taken, and the
//! episode log that the video and timeline recorders read.

use sain_core::agent::{ModelFailure, SainAgent, StepTrace};
use sain_eval::run::agent_run::StepView;
use sain_sim::world::{DialogueTurn, EpisodeLog};
use sain_types::{Action, Observation, Pose2};
use serde::Serialize;

/// One agent step on a robot.
#[derive(Debug, Clone, Serialize)]
pub struct StepRecord {
    /// Counted steps before this one.
    pub step_index: u32,
    /// The frame's stamp, nanoseconds.
    pub stamp_ns: u64,
    /// The base pose in the agent's frame (start = origin), metres and radians.
    pub pose_in_agent_odom: [f64; 3],
    /// The action.
    pub action: Action,
    /// The agent's phase.
    pub phase: sain_core::agent::Phase,
    /// The agent's goal point (agent frame), when it had one.
    pub goal_in_agent_odom_m: Option<[f64; 2]>,
    /// How the move ended (`done`, `timed_out`, `logged` for bag runs), for moves.
    pub motion: Option<&'static str>,
    /// Wall time of the agent's step, milliseconds.
    pub agent_ms: f64,
    /// Model errors of the step (each written as its text).
    pub model_errors: Vec<ModelFailure>,
}

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RunEnd {
    /// The agent called STOP.
    Stopped,
    /// The step limit was reached.
    StepLimit,
    /// Ctrl-C or a stop request.
    Interrupted,
    /// The bag has no more frames.
    BagEnded,
}

/// The steps and dialogue of a run, and the observers of each step.
pub struct RunRecorder<'w> {
    /// Every step.
    pub steps: Vec<StepRecord>,
    /// Every step's trace.
    pub traces: Vec<StepTrace>,
    /// The episode log (agent frame: the trajectory starts at the origin).
    pub log: EpisodeLog,
    watch: &'w mut dyn FnMut(&StepView),
}

impl<'w> RunRecorder<'w> {
    /// A recorder calling `watch` after each step.
    pub fn new(watch: &'w mut dyn FnMut(&StepView)) -> Self {
        Self {
            steps: Vec::new(),
            traces: Vec::new(),
            log: EpisodeLog {
                start_distance_m: f64::NAN,
                distance_to_goal_m: Vec::new(),
                path_length_m: 0.0,
                steps: 0,
                called_stop: false,
                dialogue: Vec::new(),
                trajectory: vec![Pose2::default()],
                collisions: 0,
            },
            watch,
        }
    }

    /// Records a step the agent took on `observation`; `answer` is the answer to its
    /// question, when it asked and the answer is already known (bag runs).
    pub fn record(
        &mut self,
        agent: &SainAgent,
        observation: &Observation,
        trace: StepTrace,
        stamp_ns: u64,
        agent_ms: f64,
    ) {
        let pose = observation.odom_pose;
        if let Action::Ask { question } = &trace.action {
            self.log.dialogue.push(DialogueTurn {
                step_index: self.log.steps,
                question: question.clone(),
                kind: trace.question.as_ref().map(|q| q.kind),
                answer: String::new(),
                fallback: None,
            });
        } else {
            self.log.steps += 1;
            if trace.action == Action::Stop {
                self.log.called_stop = true;
            }
        }
        self.steps.push(StepRecord {
            step_index: trace.step_index,
            stamp_ns,
            pose_in_agent_odom: [pose.position_m.x, pose.position_m.y, pose.yaw_rad],
            action: trace.action.clone(),
            phase: trace.phase,
            goal_in_agent_odom_m: trace.goal.map(|g| g.point_in_odom_m.to_array()),
            motion: None,
            agent_ms,
            model_errors: trace.model_errors.clone(),
        });
        (self.watch)(&StepView {
            agent,
            observation,
            trace: &trace,
            log: &self.log,
        });
        self.traces.push(trace);
    }

    /// Sets the answer of the last question.
    pub fn answered(&mut self, answer: &str, fallback: Option<String>) {
        if let Some(turn) = self.log.dialogue.last_mut() {
            turn.answer = answer.to_string();
            turn.fallback = fallback;
        }
    }

    /// Notes how the last move ended and where the base is after it (agent frame).
    pub fn moved(&mut self, how: &'static str, pose: Pose2) {
        if let Some(step) = self.steps.last_mut() {
            step.motion = Some(how);
        }
        if let Some(last) = self.log.trajectory.last() {
            self.log.path_length_m += (pose.position_m - last.position_m).length();
        }
        if how == "timed_out" {
            self.log.collisions += 1;
        }
        self.log.trajectory.push(pose);
    }
}
