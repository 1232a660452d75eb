//! The control loop against the simulated robot in an empty room: safety, limits, exits.

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use sain_core::agent::{variant_config, SainAgent};
use sain_eval::run::model_set::{ModelSource, ModelsConfig};
use sain_types::Pose2;

use crate::config::{MotionOutput, RobotConfig};
use crate::record::{RunEnd, RunRecorder};
use crate::session::{no_watch, RobotSession, SessionError, SessionOutcome, TopicAnswers};
use crate::sim_robot::{EmptyRoom, Faults, SimRobotSettings, SimulatedRobot};

fn config(max_steps: u32) -> RobotConfig {
    let mut c = RobotConfig {
        max_steps,
        ..RobotConfig::default()
    };
    c.camera.max_depth_m = 10.0;
    c.sync.startup_timeout_s = 2.0;
    c
}

fn agent(variant: &str) -> SainAgent {
    let models = ModelSource::builtin().with_perception(None).unwrap().models;
    SainAgent::new(variant_config(variant).unwrap(), models).unwrap()
}

fn robot(faults: Faults) -> SimulatedRobot<EmptyRoom> {
    SimulatedRobot::new(
        EmptyRoom::default(),
        Pose2::default(),
        SimRobotSettings::default(),
        faults,
    )
}

fn run(
    config: &RobotConfig,
    robot: &mut SimulatedRobot<EmptyRoom>,
    interrupt: Option<Arc<AtomicBool>>,
) -> Result<SessionOutcome, SessionError> {
    let mut answers = TopicAnswers;
    let mut watch = no_watch;
    let mut recorder = RunRecorder::new(&mut watch);
    let mut session = RobotSession::new(
        config,
        robot,
        &mut answers,
        Some("Search for the chair.".into()),
    );
    if let Some(flag) = interrupt {
        session = session.with_interrupt(flag);
    }
    session.run(agent("fbe"), &mut recorder)
}

fn moving_commands_between(robot: &SimulatedRobot<EmptyRoom>, from_s: f64, to_s: f64) -> usize {
    robot
        .commands
        .iter()
        .filter(|c| c.at_s >= from_s && c.at_s < to_s && !c.twist.is_zero())
        .count()
}

#[test]
fn a_run_moves_within_the_limits_and_ends_with_zero_velocity() {
    let c = config(12);
    let mut r = robot(Faults::default());
    let outcome = run(&c, &mut r, None).unwrap();
    assert_eq!(outcome.end, RunEnd::StepLimit);
    let max_w = c.motion.max_angular_degps.to_radians();
    assert!(
        r.commands.iter().any(|c| !c.twist.is_zero()),
        "the robot never moved"
    );
    for cmd in &r.commands {
        assert!(
            cmd.twist.linear.x.abs() <= c.motion.max_linear_mps + 1e-12,
            "{cmd:?}"
        );
        assert!(cmd.twist.angular.z.abs() <= max_w + 1e-12, "{cmd:?}");
    }
    assert!(r.commands.last().unwrap().twist.is_zero());
    // FBE starts with a spin: twelve turns of 30 degrees close to a full turn.
    let turned = r.pose().yaw_rad;
    assert!(
        turned.abs() < 0.12,
        "after a full spin the heading is {turned}"
    );
    // Each status is JSON with the phase.
    let (_, last) = r.statuses.last().unwrap();
    let status: serde_json::Value = serde_json::from_str(last).unwrap();
    assert!(status.get("phase").is_some(), "{last}");
}

#[test]
fn the_emergency_stop_halts_within_one_control_period_until_released() {
    let c = config(30);
    let period = c.motion.control_period_s;
    let mut r = robot(Faults {
        emergency_stops: vec![(3.0, true), (6.0, false)],
        ..Faults::default()
    });
    run(&c, &mut r, None).unwrap();
    assert!(
        moving_commands_between(&r, 0.0, 3.0) > 0,
        "it moved before the stop"
    );
    assert_eq!(
        moving_commands_between(&r, 3.0 + period, 6.0),
        0,
        "it moved while stopped"
    );
    assert!(
        moving_commands_between(&r, 6.0, f64::INFINITY) > 0,
        "it went on after the release"
    );
    let held = r
        .statuses
        .iter()
        .filter(|(t, s)| (3.0 + period..6.0).contains(t) && s.contains("emergency_stop"))
        .count();
    assert!(held > 10, "the status says why it is held ({held})");
}

#[test]
fn stale_odometry_stops_the_robot_and_it_waits() {
    let c = config(400);
    let flag = Arc::new(AtomicBool::new(false));
    let mut r = robot(Faults {
        odometry_stops_at_s: Some(3.0),
        interrupt: Some((8.0, Arc::clone(&flag))),
        ..Faults::default()
    });
    let outcome = run(&c, &mut r, Some(flag)).unwrap();
    assert_eq!(outcome.end, RunEnd::Interrupted);
    let stale_from = 3.0 + c.sync.max_sensor_age_s + c.motion.control_period_s;
    assert!(moving_commands_between(&r, 0.0, 3.0) > 0);
    assert_eq!(moving_commands_between(&r, stale_from, f64::INFINITY), 0);
    assert!(r.statuses.iter().any(|(_, s)| s.contains("stale_odometry")));
    assert!(r.commands.last().unwrap().twist.is_zero());
}

#[test]
fn frames_that_stop_hold_the_robot_too() {
    let c = config(400);
    let flag = Arc::new(AtomicBool::new(false));
    let mut r = robot(Faults {
        frames_stop_at_s: Some(3.0),
        interrupt: Some((7.0, Arc::clone(&flag))),
        ..Faults::default()
    });
    run(&c, &mut r, Some(flag)).unwrap();
    let stale_from = 3.0 + c.sync.max_sensor_age_s + c.motion.control_period_s;
    assert_eq!(moving_commands_between(&r, stale_from, f64::INFINITY), 0);
    assert!(r.statuses.iter().any(|(_, s)| s.contains("stale_frames")));
}

#[test]
fn a_missing_topic_is_named_and_the_robot_never_moved() {
    let c = config(10);
    let mut r = robot(Faults {
        no_camera_info: true,
        ..Faults::default()
    });
    let e = run(&c, &mut r, None).err().unwrap().to_string();
    assert!(
        e.contains("/camera/camera/color/camera_info") && e.contains("camera_info"),
        "{e}"
    );
    assert!(r.commands.iter().all(|c| c.twist.is_zero()));
    assert!(!r.commands.is_empty());
}

#[test]
fn an_unusable_encoding_ends_the_run_with_zero_velocity() {
    let c = config(10);
    let mut r = SimulatedRobot::new(
        EmptyRoom::default(),
        Pose2::default(),
        SimRobotSettings {
            rgb_encoding: "mono8",
            ..SimRobotSettings::default()
        },
        Faults::default(),
    );
    let e = run(&c, &mut r, None).err().unwrap().to_string();
    assert!(
        e.contains("mono8") && e.contains("/camera/camera/color/image_raw"),
        "{e}"
    );
    assert!(r.commands.last().unwrap().twist.is_zero());
}

#[test]
fn bgr_and_millimetre_depth_run_like_rgb_and_metres() {
    let c = config(6);
    let mut r = SimulatedRobot::new(
        EmptyRoom::default(),
        Pose2::default(),
        SimRobotSettings {
            rgb_encoding: "bgr8",
            depth_encoding: "16UC1",
            ..SimRobotSettings::default()
        },
        Faults::default(),
    );
    assert_eq!(run(&c, &mut r, None).unwrap().end, RunEnd::StepLimit);
}

#[test]
fn failing_model_servers_end_the_run_by_the_failure_policy_with_the_robot_stopped() {
    let port = {
        let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        l.local_addr().unwrap().port()
    };
    let models: ModelsConfig = serde_json::from_value(serde_json::json!({
        "language": "http",
        "http": {"openai": {"base_url": format!("http://127.0.0.1:{port}/v1"), "model": "m",
                            "transport": {"backoff": {"max_retries": 0}}}},
        "failure": {"max_failure_share": 0.2, "min_calls_for_limit": 3}
    }))
    .unwrap();
    let source = ModelSource::new(&models).unwrap();
    let built = source.with_perception(None).unwrap();
    let agent = SainAgent::new(variant_config("sain-d").unwrap(), built.models.clone()).unwrap();
    let c = config(200);
    let mut r = robot(Faults::default());
    let mut answers = TopicAnswers;
    let mut watch = no_watch;
    let mut recorder = RunRecorder::new(&mut watch);
    let e = RobotSession::new(
        &c,
        &mut r,
        &mut answers,
        Some("Search for the chair.".into()),
    )
    .with_failure_limit(Arc::clone(&built.meter), models.failure)
    .run(agent, &mut recorder)
    .err()
    .unwrap()
    .to_string();
    assert!(
        e.contains("max_failure_share") && e.contains("robot was stopped"),
        "{e}"
    );
    assert!(r.commands.last().unwrap().twist.is_zero());
}

#[test]
fn waypoint_output_sends_goal_poses_and_no_velocity() {
    let mut c = config(4);
    c.motion.output = MotionOutput::Waypoint;
    let mut r = robot(Faults::default());
    assert_eq!(run(&c, &mut r, None).unwrap().end, RunEnd::StepLimit);
    assert_eq!(r.goals.len(), 4, "one goal per move");
    assert!(r.commands.iter().all(|c| c.twist.is_zero()));
    // The first move of FBE is a turn of 30 degrees in place.
    let g = &r.goals[0];
    assert!(g.pose.orientation.yaw_rad().abs() > 0.4, "{g:?}");
    assert_eq!(g.header.frame_id, "odom");
}

#[test]
fn without_an_instruction_the_node_waits_for_one_on_its_topic_and_stays_still() {
    let c = config(6);
    let mut r = robot(Faults {
        instruction: Some((4.0, "Search for the bed.".into())),
        ..Faults::default()
    });
    let mut answers = TopicAnswers;
    let mut watch = no_watch;
    let mut recorder = RunRecorder::new(&mut watch);
    let outcome = RobotSession::new(&c, &mut r, &mut answers, None)
        .run(agent("fbe"), &mut recorder)
        .unwrap();
    assert_eq!(outcome.end, RunEnd::StepLimit);
    assert_eq!(moving_commands_between(&r, 0.0, 4.0), 0);
    assert!(r
        .statuses
        .iter()
        .filter(|(t, _)| *t < 4.0)
        .all(|(_, s)| s.contains("waiting_for_instruction")));
    assert!(moving_commands_between(&r, 4.0, f64::INFINITY) > 0);
}
