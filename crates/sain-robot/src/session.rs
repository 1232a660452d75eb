//! One SAIN episode on a robot: the control loop that turns synchronised frames into agent
//! steps, executes each move closed on odometry (or hands it to a local planner as a goal
//! pose), relays questions and answers, publishes the status, and keeps the robot still
//! whenever it must be: emergency stop, stale sensors, waiting, asking, thinking, exit.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use sain_core::agent::{AgentError, SainAgent};
use sain_eval::run::agent_run::StepView;
use sain_eval::run::model_set::FailurePolicy;
use sain_models::CostMeter;
use sain_types::{Action, Observation, Pose2, RgbImage};
use serde_json::json;
use thiserror::Error;

use crate::config::{MotionOutput, RobotConfig};
use crate::link::{Inbound, LinkError, RobotLink, SENSOR_TOPICS};
use crate::motion::{Move, MoveCommand, MoveKind};
use crate::msg::{Header, Pose, PoseStamped, Quaternion, Time, Twist, Vector3};
use crate::observe::{ObservationBuilder, ObserveError};
use crate::record::{RunEnd, RunRecorder};
use crate::safety::{Freshness, Hold, SafetyGate};
use crate::sensors::pose_from_odometry;
use crate::sync::FrameSync;

/// Why a robot episode stopped early. The robot has been sent zero velocity.
#[derive(Debug, Error)]
pub enum SessionError {
    /// A sensor topic delivered nothing within `sync.startup_timeout_s`.
    #[error("no message on {topic} ({key}) within {timeout_s} s: {diagnosis}")]
    NoData {
        /// Config key of the topic.
        key: &'static str,
        /// The topic.
        topic: String,
        /// The startup timeout.
        timeout_s: f64,
        /// What the link found (no publisher, incompatible QoS, ...).
        diagnosis: String,
    },
    /// A message that cannot be used.
    #[error(transparent)]
    Observe(#[from] ObserveError),
    /// The link failed.
    #[error(transparent)]
    Link(#[from] LinkError),
    /// The agent refused an observation.
    #[error("the agent: {0}")]
    Agent(#[from] AgentError),
    /// Too many model calls failed (`[models.failure].max_failure_share`).
    #[error("{failures} of {calls} model calls failed ({:.0} %), more than models.failure.max_failure_share = {limit}; the robot was stopped", 100.0 * *failures as f64 / *calls as f64)]
    FailureLimit {
        /// Failed calls.
        failures: u64,
        /// All calls.
        calls: u64,
        /// The limit.
        limit: f64,
    },
    /// The agent asked more questions in a row than any dialogue needs.
    #[error("the agent asked {0} questions in a row without moving")]
    EndlessQuestions(u32),
}

/// Where answers come from, besides the answer topic.
pub trait AnswerSource {
    /// A question was asked (`index` from 0) while the agent saw `view`.
    fn asked(&mut self, index: u32, question: &str, view: &RgbImage);
    /// The answer, once there is one; `topic` holds the answers that arrived on the topic.
    fn answer(&mut self, topic: &mut VecDeque<String>) -> Option<String>;
}

/// Answers from the answer topic only.
#[derive(Debug, Default)]
pub struct TopicAnswers;

impl AnswerSource for TopicAnswers {
    fn asked(&mut self, _: u32, _: &str, _: &RgbImage) {}
    fn answer(&mut self, topic: &mut VecDeque<String>) -> Option<String> {
        topic.pop_front()
    }
}

/// The answer given when none came within `dialogue.answer_timeout_s`.
pub const NO_ANSWER: &str = "I don't know.";

/// The same question limit as the built-in runs: a dialogue never needs more in a row.
const MAX_QUESTIONS_IN_A_ROW: u32 = 20;

/// What a finished robot episode returns.
pub struct SessionOutcome {
    /// Why it ended.
    pub end: RunEnd,
    /// The agent as it ended (maps, candidates, questions).
    pub agent: SainAgent,
    /// The base pose at the end, in the odometry's own frame.
    pub final_pose_in_odometry: Option<Pose2>,
    /// The start pose, in the odometry's own frame.
    pub start_pose_in_odometry: Option<Pose2>,
    /// Control periods in which the robot was held, by reason.
    pub holds: Vec<(&'static str, u32)>,
}

#[derive(Debug, Clone)]
enum Phase {
    WaitingForInstruction,
    Observing {
        not_before_s: f64,
        answer: Option<String>,
    },
    Moving(Move),
    Settling {
        until_s: f64,
    },
    Asking {
        since_s: f64,
    },
    Done(RunEnd),
}

impl Phase {
    fn name(&self) -> &'static str {
        match self {
            Phase::WaitingForInstruction => "waiting_for_instruction",
            Phase::Observing { .. } => "observing",
            Phase::Moving(_) => "moving",
            Phase::Settling { .. } => "settling",
            Phase::Asking { .. } => "asking",
            Phase::Done(_) => "done",
        }
    }
}

/// One robot episode.
pub struct RobotSession<'a> {
    config: &'a RobotConfig,
    link: &'a mut dyn RobotLink,
    answers: &'a mut dyn AnswerSource,
    meter: Option<(Arc<CostMeter>, FailurePolicy)>,
    interrupt: Arc<AtomicBool>,
    instruction: Option<String>,
}

/// Sensor bookkeeping of the loop.
struct Sensors {
    sync: FrameSync,
    freshness: Freshness,
    first_seen: [bool; 4],
    answers: VecDeque<String>,
    instruction: Option<String>,
    odometry_pose: Option<Pose2>,
    odometry_frame: String,
}

impl<'a> RobotSession<'a> {
    /// A session over `link`; the instruction comes from the command line (`Some`) or the
    /// instruction topic.
    pub fn new(
        config: &'a RobotConfig,
        link: &'a mut dyn RobotLink,
        answers: &'a mut dyn AnswerSource,
        instruction: Option<String>,
    ) -> Self {
        Self {
            config,
            link,
            answers,
            meter: None,
            interrupt: Arc::new(AtomicBool::new(false)),
            instruction,
        }
    }

    /// Counts model failures against `policy` (the episode ends, robot stopped, past it).
    pub fn with_failure_limit(mut self, meter: Arc<CostMeter>, policy: FailurePolicy) -> Self {
        self.meter = Some((meter, policy));
        self
    }

    /// Ends the episode (robot stopped) once `flag` is set, e.g. by Ctrl-C.
    pub fn with_interrupt(mut self, flag: Arc<AtomicBool>) -> Self {
        self.interrupt = flag;
        self
    }

    /// Runs the episode. Whatever happens, the last command sent is zero velocity.
    pub fn run(
        mut self,
        mut agent: SainAgent,
        recorder: &mut RunRecorder,
    ) -> Result<SessionOutcome, SessionError> {
        let mut holds: Vec<(&'static str, u32)> = Vec::new();
        let mut builder = ObservationBuilder::new(&self.config.topics, &self.config.camera);
        let result = self.control_loop(&mut agent, recorder, &mut builder, &mut holds);
        let stopped = self.link.send_velocity(&Twist::default());
        let end = result?;
        stopped?;
        Ok(SessionOutcome {
            end,
            agent,
            final_pose_in_odometry: recorder
                .log
                .trajectory
                .last()
                .map(|p| builder.to_odometry(*p)),
            start_pose_in_odometry: builder.start(),
            holds,
        })
    }

    fn control_loop(
        &mut self,
        agent: &mut SainAgent,
        recorder: &mut RunRecorder,
        builder: &mut ObservationBuilder,
        holds: &mut Vec<(&'static str, u32)>,
    ) -> Result<RunEnd, SessionError> {
        let c = self.config;
        let period = c.motion.control_period_s;
        let gate = SafetyGate::new(&c.sync, &c.motion);
        let started_s = self.link.now_s();
        let mut sensors = Sensors {
            sync: FrameSync::new(c.sync.slop_s, c.sync.odometry_slop_s),
            freshness: Freshness::default(),
            first_seen: [false; 4],
            answers: VecDeque::new(),
            instruction: self.instruction.clone(),
            odometry_pose: None,
            odometry_frame: "odom".into(),
        };
        let mut phase = Phase::WaitingForInstruction;
        let mut questions_in_a_row = 0u32;
        let mut questions_asked = 0u32;
        let mut last_action = String::from("none");
        let mut next_tick_s = started_s + period;
        loop {
            if self.interrupt.load(Ordering::SeqCst) {
                phase = Phase::Done(RunEnd::Interrupted);
            }
            if let Phase::Done(end) = phase {
                return Ok(end);
            }
            // One control step per period, whatever the rate of the incoming messages.
            let mut inbound = Vec::new();
            loop {
                let remaining_s = next_tick_s - self.link.now_s();
                if remaining_s <= 1e-6 {
                    break;
                }
                inbound.extend(self.link.receive(remaining_s)?);
            }
            let now_s = self.link.now_s();
            // After a long agent step, start the next period from now instead of catching up.
            next_tick_s = (next_tick_s + period).max(now_s);
            self.absorb(&mut sensors, inbound, now_s)?;
            self.check_startup(&sensors, started_s, now_s)?;
            sensors.freshness.now_s = now_s;
            let hold = gate.hold(&sensors.freshness);
            if let Some(h) = hold {
                match holds.iter_mut().find(|(n, _)| *n == h.name()) {
                    Some((_, n)) => *n += 1,
                    None => holds.push((h.name(), 1)),
                }
            }
            let mut command = Twist::default();
            phase = match phase {
                Phase::WaitingForInstruction => match sensors.instruction.clone() {
                    Some(text) => {
                        agent.reset(&text)?;
                        Phase::Observing {
                            not_before_s: now_s,
                            answer: None,
                        }
                    }
                    None => Phase::WaitingForInstruction,
                },
                Phase::Observing {
                    not_before_s,
                    answer,
                } => {
                    let frame = if hold.is_none() {
                        sensors.sync.take_frame(not_before_s)
                    } else {
                        None
                    };
                    match frame {
                        None => Phase::Observing {
                            not_before_s,
                            answer,
                        },
                        Some(frame) => {
                            let observation =
                                builder.observe(&frame, recorder.log.steps, answer)?;
                            if let Some(a) = &observation.answer {
                                recorder.answered(a, None);
                            }
                            let t0 = Instant::now();
                            let step = agent.step(&observation)?;
                            let agent_ms = t0.elapsed().as_secs_f64() * 1e3;
                            self.check_failures()?;
                            let action = step.action.clone();
                            last_action = action_name(&action).to_string();
                            recorder.record(
                                agent,
                                &observation,
                                step.trace,
                                frame.stamp.as_ns(),
                                agent_ms,
                            );
                            let now_s = self.link.now_s();
                            self.start_action(
                                &action,
                                &observation,
                                &sensors,
                                builder,
                                now_s,
                                recorder,
                                &mut questions_in_a_row,
                                &mut questions_asked,
                            )?
                        }
                    }
                }
                Phase::Moving(m) => match (hold, sensors.odometry_pose) {
                    (Some(_), _) | (_, None) => {
                        // Held: the move's clock stops too, so that a hold is not a timeout.
                        let mut m = m;
                        m.started_s += period;
                        if c.motion.output == MotionOutput::Waypoint {
                            self.send_goal(sensors.odometry_pose.unwrap_or(m.start), &sensors)?;
                        }
                        Phase::Moving(m)
                    }
                    (None, Some(pose)) => match m.command(pose, now_s, &c.motion) {
                        MoveCommand::Drive(twist) => {
                            if c.motion.output == MotionOutput::Velocity {
                                command = twist;
                            }
                            Phase::Moving(m)
                        }
                        end => {
                            let how = if end == MoveCommand::Done {
                                "done"
                            } else {
                                "timed_out"
                            };
                            if how == "timed_out" && c.motion.output == MotionOutput::Waypoint {
                                // Withdraw the goal: the planner holds where the base is.
                                self.send_goal(pose, &sensors)?;
                            }
                            recorder.moved(how, builder.to_agent(pose));
                            if recorder.log.steps >= c.max_steps {
                                Phase::Done(RunEnd::StepLimit)
                            } else {
                                Phase::Settling {
                                    until_s: now_s + c.motion.settle_s,
                                }
                            }
                        }
                    },
                },
                Phase::Settling { until_s } => {
                    if now_s >= until_s {
                        Phase::Observing {
                            not_before_s: until_s,
                            answer: None,
                        }
                    } else {
                        Phase::Settling { until_s }
                    }
                }
                Phase::Asking { since_s } => {
                    let answer = self.answers.answer(&mut sensors.answers).or_else(|| {
                        (now_s - since_s > c.dialogue.answer_timeout_s)
                            .then(|| NO_ANSWER.to_string())
                    });
                    match answer {
                        Some(text) => Phase::Observing {
                            not_before_s: now_s,
                            answer: Some(text),
                        },
                        None => Phase::Asking { since_s },
                    }
                }
                Phase::Done(end) => Phase::Done(end),
            };
            let (sent, _) = gate.filter(&command, &sensors.freshness);
            if c.motion.output == MotionOutput::Velocity || hold.is_some() || !sent.is_zero() {
                self.link.send_velocity(&sent)?;
            }
            let status = json!({
                "phase": phase.name(),
                "hold": hold.map(Hold::name),
                "steps": recorder.log.steps,
                "questions": questions_asked,
                "last_action": last_action,
                "goal_in_agent_odom_m": recorder.steps.last().and_then(|s| s.goal_in_agent_odom_m),
                "model_failures": self.meter.as_ref().map_or(0, |(m, _)| m.snapshot().total().failures),
                "command": [sent.linear.x, sent.angular.z],
            });
            self.link.send_status(&status.to_string())?;
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn start_action(
        &mut self,
        action: &Action,
        observation: &Observation,
        sensors: &Sensors,
        builder: &ObservationBuilder,
        now_s: f64,
        recorder: &mut RunRecorder,
        questions_in_a_row: &mut u32,
        questions_asked: &mut u32,
    ) -> Result<Phase, SessionError> {
        let c = self.config;
        if let Action::Ask { question } = action {
            *questions_in_a_row += 1;
            if *questions_in_a_row > MAX_QUESTIONS_IN_A_ROW {
                return Err(SessionError::EndlessQuestions(*questions_in_a_row));
            }
            self.link.send_question(question)?;
            self.answers
                .asked(*questions_asked, question, &observation.rgb);
            *questions_asked += 1;
            return Ok(Phase::Asking { since_s: now_s });
        }
        *questions_in_a_row = 0;
        let Some(kind) = MoveKind::of(action) else {
            recorder.moved("stopped", observation.odom_pose);
            return Ok(Phase::Done(RunEnd::Stopped));
        };
        let start = sensors
            .odometry_pose
            .unwrap_or_else(|| builder.to_odometry(observation.odom_pose));
        let m = Move::new(kind, start, now_s, &c.motion);
        if c.motion.output == MotionOutput::Waypoint {
            self.send_goal(m.goal, sensors)?;
        }
        Ok(Phase::Moving(m))
    }

    fn send_goal(&mut self, goal: Pose2, sensors: &Sensors) -> Result<(), SessionError> {
        let stamp = Time::from_ns((self.link.now_s().max(0.0) * 1e9) as u64);
        self.link.send_goal(&PoseStamped {
            header: Header::new(stamp, &sensors.odometry_frame),
            pose: Pose {
                position: Vector3 {
                    x: goal.position_m.x,
                    y: goal.position_m.y,
                    z: 0.0,
                },
                orientation: Quaternion::from_yaw(goal.yaw_rad),
            },
        })?;
        Ok(())
    }

    fn absorb(
        &mut self,
        sensors: &mut Sensors,
        inbound: Vec<Inbound>,
        now_s: f64,
    ) -> Result<(), SessionError> {
        let topics = &self.config.topics;
        for message in inbound {
            match message {
                Inbound::Rgb(image) => {
                    sensors.first_seen[0] = true;
                    sensors.freshness.rgb_s = Some(now_s);
                    sensors.sync.add_rgb(image, now_s);
                }
                Inbound::Depth(image) => {
                    sensors.first_seen[1] = true;
                    sensors.freshness.depth_s = Some(now_s);
                    sensors.sync.add_depth(image, now_s);
                }
                Inbound::CameraInfo(info) => {
                    sensors.first_seen[2] = true;
                    sensors.sync.set_camera_info(*info);
                }
                Inbound::Odometry(odometry) => {
                    let pose = pose_from_odometry(&topics.odometry, &odometry)
                        .map_err(ObserveError::from)?;
                    sensors.first_seen[3] = true;
                    sensors.freshness.odometry_s = Some(now_s);
                    sensors.odometry_pose = Some(pose);
                    if !odometry.header.frame_id.is_empty() {
                        sensors.odometry_frame = odometry.header.frame_id.clone();
                    }
                    sensors.sync.add_odometry(odometry.header.stamp, pose);
                }
                Inbound::Answer(text) => sensors.answers.push_back(text),
                Inbound::Instruction(text) => {
                    if sensors.instruction.is_none() {
                        sensors.instruction = Some(text);
                    }
                }
                Inbound::EmergencyStop(on) => sensors.freshness.emergency_stop = on,
            }
        }
        Ok(())
    }

    fn check_startup(
        &self,
        sensors: &Sensors,
        started_s: f64,
        now_s: f64,
    ) -> Result<(), SessionError> {
        let timeout_s = self.config.sync.startup_timeout_s;
        if now_s - started_s < timeout_s {
            return Ok(());
        }
        let topics = &self.config.topics;
        for (k, key) in SENSOR_TOPICS.iter().enumerate() {
            if sensors.first_seen[k] {
                continue;
            }
            let topic = match *key {
                "rgb" => &topics.rgb,
                "depth" => &topics.depth,
                "camera_info" => &topics.camera_info,
                _ => &topics.odometry,
            };
            return Err(SessionError::NoData {
                key,
                topic: topic.clone(),
                timeout_s,
                diagnosis: self
                    .link
                    .diagnose(key)
                    .unwrap_or_else(|| "nothing was received".into()),
            });
        }
        Ok(())
    }

    fn check_failures(&self) -> Result<(), SessionError> {
        let Some((meter, policy)) = &self.meter else {
            return Ok(());
        };
        let total = meter.snapshot().total();
        if total.calls >= policy.min_calls_for_limit.max(1) {
            let share = total.failures as f64 / total.calls as f64;
            if share > policy.max_failure_share {
                return Err(SessionError::FailureLimit {
                    failures: total.failures,
                    calls: total.calls,
                    limit: policy.max_failure_share,
                });
            }
        }
        Ok(())
    }
}

/// The action's name in the status and records.
pub fn action_name(action: &Action) -> &'static str {
    match action {
        Action::Stop => "stop",
        Action::Forward => "forward",
        Action::TurnLeft => "turn_left",
        Action::TurnRight => "turn_right",
        Action::Ask { .. } => "ask",
    }
}

/// A watcher that ignores every step.
pub fn no_watch(_: &StepView) {}
