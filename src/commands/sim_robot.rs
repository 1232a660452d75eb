//! `sain sim-robot`: built-in episodes through the robot node's control loop against a
//! simulated robot in each episode's house (camera, odometry and continuous motion as ROS 2
//! messages through their CDR encoding), scored beside the native run of the same episodes.
//! A check of a `[robot]` configuration (speeds, tolerances, settle time) before a robot.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use sain_eval::run::eval_set::EvalSet;
use sain_robot::closed_loop::{run_closed_loop, Transport};
use sain_robot::sim_robot::SimRobotSettings;
use sain_sim::episode::read_episodes;

use crate::config::{load_robot, SainConfig};

/// Arguments of `sain sim-robot`.
#[derive(Debug, Args)]
pub struct SimRobotArgs {
    /// Built-in episode set (`ci` or `main`), unless --episodes is given.
    #[arg(long, default_value = "ci", conflicts_with = "episodes")]
    pub set: String,
    /// Episode file instead of a built-in set.
    #[arg(long, value_name = "FILE")]
    pub episodes: Option<PathBuf>,
    /// Episodes to run (the first N).
    #[arg(long, default_value_t = 5)]
    pub limit: usize,
    /// Agent variant.
    #[arg(long, default_value = "sain-d")]
    pub variant: String,
    /// Camera period of the simulated robot, seconds.
    #[arg(long, default_value_t = 0.1)]
    pub camera_period_s: f64,
    /// Connect the node and the simulated robot over DDS (two participants, the node's live
    /// link, in real time) instead of in-process on the simulated clock. Run it where DDS
    /// traffic may go (e.g. `scripts/in-netns`, a network namespace with only loopback).
    #[cfg(feature = "ros2")]
    #[arg(long)]
    pub over_dds: bool,
}

/// Runs `sain sim-robot`.
pub fn run(
    args: &SimRobotArgs,
    config: &SainConfig,
    config_path: Option<&std::path::Path>,
) -> Result<()> {
    let robot = load_robot(config_path)?;
    if !(args.camera_period_s > 0.0 && args.camera_period_s <= 1.0) {
        anyhow::bail!(
            "--camera-period-s must be in (0, 1], got {}",
            args.camera_period_s
        );
    }
    let episodes = match &args.episodes {
        Some(path) => read_episodes(path)?,
        None => args.set.parse::<EvalSet>()?.generate()?,
    };
    let settings = SimRobotSettings {
        camera_period_s: args.camera_period_s,
        ..SimRobotSettings::default()
    };
    #[cfg(feature = "ros2")]
    let transport = if args.over_dds {
        Transport::Dds
    } else {
        Transport::InProcess
    };
    #[cfg(not(feature = "ros2"))]
    let transport = Transport::InProcess;
    outln!(
        "{:<12} {:>8} {:>7} {:>6} {:>3} | {:>8} {:>7} {:>6} {:>3} | {:>10} {:>8}",
        "episode",
        "robot SR",
        "NE m",
        "steps",
        "Q",
        "native",
        "NE m",
        "steps",
        "Q",
        "same acts",
        "drift m"
    );
    let (mut robot_sr, mut native_sr, mut same_outcome, mut n) = (0, 0, 0, 0);
    for episode in episodes.iter().take(args.limit) {
        let out = run_closed_loop(
            episode,
            &args.variant,
            &config.world,
            &robot,
            settings.clone(),
            transport,
        )
        .with_context(|| format!("episode {}", episode.episode_id))?;
        let (r, v) = (&out.robot.metrics, &out.native.metrics);
        outln!(
            "{:<12} {:>8} {:>7.2} {:>6} {:>3} | {:>8} {:>7.2} {:>6} {:>3} | {:>10} {:>8.3}",
            episode.episode_id,
            r.success,
            r.ne_m,
            r.steps,
            r.questions.total(),
            v.success,
            v.ne_m,
            v.steps,
            v.questions.total(),
            out.same_actions_for_steps,
            out.max_drift_m
        );
        n += 1;
        robot_sr += u32::from(r.success);
        native_sr += u32::from(v.success);
        same_outcome += u32::from(r.success == v.success);
    }
    outln!(
        "{n} episodes: success {robot_sr} through the robot, {native_sr} native; the same outcome in {same_outcome}. Moves end within [robot.motion] position_tolerance_m and angle_tolerance_deg, so poses differ from the native run's exact steps by up to those and plans part after the first steps (\"same acts\")."
    );
    Ok(())
}
