//! `sain robot`: one SAIN episode on a robot over ROS 2. RGB-D frames, camera info and
//! odometry come in on the `[robot.topics]`; moves leave as velocity commands closed on
//! odometry (or goal poses for a local planner); questions go out on a topic and answers come
//! back on one or are typed here. Zero velocity on every exit, Ctrl-C included.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use anyhow::{Context, Result};
use clap::Args;
use sain_robot::config::AnswerSource as AnswerKind;
use sain_robot::dds::DdsLink;
use sain_robot::outputs::RunHeader;
use sain_robot::record::RunRecorder;
use sain_robot::session::{AnswerSource, RobotSession, TopicAnswers};

use super::robot_run::{build_agent, finish_run, AgentRunArgs, StepRecorders, TerminalAnswers};
use crate::config::{load_robot, SainConfig};

/// Arguments of `sain robot`.
#[derive(Debug, Args)]
pub struct RobotArgs {
    /// The instruction; without it the node waits for one on `[robot.topics] instruction`.
    #[arg(long)]
    pub instruction: Option<String>,
    #[command(flatten)]
    pub run: AgentRunArgs,
}

/// Set by SIGINT and SIGTERM.
static STOP_REQUESTED: AtomicBool = AtomicBool::new(false);

extern "C" fn request_stop(_: libc::c_int) {
    STOP_REQUESTED.store(true, Ordering::SeqCst);
}

/// Ctrl-C and SIGTERM end the episode (robot stopped) instead of the process.
fn interrupt_flag() -> Arc<AtomicBool> {
    // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
    unsafe {
        libc::signal(
            libc::SIGINT,
            request_stop as *const () as libc::sighandler_t,
        );
        libc::signal(
            libc::SIGTERM,
            request_stop as *const () as libc::sighandler_t,
        );
    }
    let flag = Arc::new(AtomicBool::new(false));
    let watcher = Arc::clone(&flag);
    std::thread::spawn(move || loop {
        if STOP_REQUESTED.load(Ordering::SeqCst) {
            watcher.store(true, Ordering::SeqCst);
            return;
        }
        std::thread::sleep(Duration::from_millis(10));
    });
    flag
}

/// Runs `sain robot`.
pub fn run(args: &RobotArgs, config: &SainConfig, config_path: Option<&Path>) -> Result<()> {
    let robot = load_robot(config_path)?;
    let (agent, models, preset) = build_agent(&args.run, config)?;
    let mut link = DdsLink::new(&robot).context("cannot join the ROS 2 network")?;
    let mut recorders = StepRecorders::create(&args.run, &format!("{} robot", preset.label))?;
    let mut topic_answers = TopicAnswers;
    let mut terminal;
    let answers: &mut dyn AnswerSource = match robot.dialogue.answers {
        AnswerKind::Terminal => {
            terminal = TerminalAnswers::stdin(&args.run.out);
            &mut terminal
        }
        AnswerKind::Topic => &mut topic_answers,
    };
    eprintln!(
        "sain robot: {} ({}), frames from {} and {}, odometry from {}, commands on {}",
        args.instruction
            .as_deref()
            .unwrap_or("instruction from the topic"),
        preset.label,
        robot.topics.rgb,
        robot.topics.depth,
        robot.topics.odometry,
        robot.topics.cmd_vel
    );
    let mut watch = |step: &sain_eval::run::agent_run::StepView| recorders.watch(step);
    let mut recorder = RunRecorder::new(&mut watch);
    let outcome = RobotSession::new(&robot, &mut link, answers, args.instruction.clone())
        .with_failure_limit(std::sync::Arc::clone(&models.meter), config.models.failure)
        .with_interrupt(interrupt_flag())
        .run(agent, &mut recorder)
        .context("the robot episode stopped (the robot was sent zero velocity)")?;
    let cost = models.meter.snapshot();
    let header = RunHeader {
        source: "robot",
        instruction: args.instruction.as_deref().unwrap_or(""),
        variant: preset.name,
        variant_label: preset.label,
        end: outcome.end,
        model_cost: &cost,
        extra: serde_json::json!({ "holds": outcome.holds }),
    };
    finish_run(&args.run, &header, &outcome.agent, &recorder)?;
    drop(recorder);
    recorders.finish(&args.run)
}
