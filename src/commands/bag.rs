//! `sain bag run` and `sain bag export`: the agent open-loop on a recorded rosbag2 bag, and a
//! built-in episode written as one.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand, ValueEnum};
use sain_eval::tools::action_script::parse_moves;
use sain_robot::bag::export::{export_episode, ExportOptions};
use sain_robot::bag::replay::{replay_bag, ScriptedAnswers};
use sain_robot::outputs::RunHeader;
use sain_robot::record::RunRecorder;
use sain_robot::session::AnswerSource;
use sain_sim::world::EpisodeWorld;

use super::robot_run::{build_agent, finish_run, AgentRunArgs, StepRecorders, TerminalAnswers};
use crate::config::{load_robot, SainConfig};

/// `sain bag ...`.
#[derive(Debug, Subcommand)]
pub enum BagCommand {
    /// Run the agent open-loop on a recorded bag (MCAP or SQLite3) of the [robot.topics]:
    /// every synchronised frame is one step; actions are logged, not executed. Writes the
    /// outputs of `sain run` (robot_run.json, trace.jsonl, topdown.png, maps/).
    Run(BagRunArgs),
    /// Write a built-in episode (frames along the tour of `sain frames`, odometry, camera
    /// info) as a rosbag2 MCAP bag folder on the [robot.topics].
    Export(BagExportArgs),
}

/// Arguments of `sain bag run`.
#[derive(Debug, Args)]
pub struct BagRunArgs {
    /// The bag: a rosbag2 folder, or one .mcap or .db3 file.
    pub bag: PathBuf,
    /// The instruction.
    #[arg(long, default_value = "Search for the chair.")]
    pub instruction: String,
    /// Answers to the agent's questions, in order (repeat the flag); once they run out, and
    /// without --terminal, a question gets "I don't know.".
    #[arg(long = "answer", value_name = "TEXT")]
    pub answers: Vec<String>,
    /// Answer the questions yourself at this terminal (the view is saved as
    /// OUT/question_NN.png).
    #[arg(long, conflicts_with = "answers")]
    pub terminal: bool,
    #[command(flatten)]
    pub run: AgentRunArgs,
}

/// Depth encodings of an exported bag.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DepthEncoding {
    /// float32 metres.
    #[value(name = "32FC1")]
    Metres,
    /// uint16 millimetres (RealSense's).
    #[value(name = "16UC1")]
    Millimetres,
}

/// Arguments of `sain bag export`.
#[derive(Debug, Args)]
pub struct BagExportArgs {
    /// Episode file.
    #[arg(long, default_value = "out/episodes.jsonl.gz")]
    pub episodes: PathBuf,
    /// Episode index or id.
    #[arg(long, default_value = "0")]
    pub episode: String,
    /// The bag folder to create (must not exist).
    #[arg(long, short)]
    pub out: PathBuf,
    /// Actions as for `sain play` (questions are skipped). Without it: the tour of `sain
    /// frames` (a spin, the shortest path to the goal, a spin).
    #[arg(long)]
    pub actions: Option<String>,
    /// Most frames to write.
    #[arg(long, default_value_t = 200)]
    pub max_frames: usize,
    /// Depth encoding.
    #[arg(long, value_enum, default_value_t = DepthEncoding::Metres)]
    pub depth_encoding: DepthEncoding,
    /// Seconds between frames.
    #[arg(long, default_value_t = 0.5)]
    pub frame_period_s: f64,
}

/// Runs `sain bag ...`.
pub fn run(command: &BagCommand, config: &SainConfig, config_path: Option<&Path>) -> Result<()> {
    let robot = load_robot(config_path)?;
    match command {
        BagCommand::Run(args) => run_bag(args, config, &robot),
        BagCommand::Export(args) => export(args, config, &robot),
    }
}

fn run_bag(args: &BagRunArgs, config: &SainConfig, robot: &sain_robot::RobotConfig) -> Result<()> {
    let (agent, models, preset) = build_agent(&args.run, config)?;
    let source = args.bag.display().to_string();
    let mut recorders = StepRecorders::create(&args.run, &format!("{} {source}", preset.label))?;
    let mut scripted = ScriptedAnswers::new(args.answers.clone());
    let mut terminal;
    let answers: &mut dyn AnswerSource = if args.terminal {
        terminal = TerminalAnswers::stdin(&args.run.out);
        &mut terminal
    } else {
        &mut scripted
    };
    let mut watch = |step: &sain_eval::run::agent_run::StepView| recorders.watch(step);
    let mut recorder = RunRecorder::new(&mut watch);
    outln!("bag {source}: {} ({})", args.instruction, preset.label);
    let outcome = replay_bag(
        &args.bag,
        robot,
        agent,
        &args.instruction,
        answers,
        &mut recorder,
    )
    .with_context(|| format!("replaying {source}"))?;
    let cost = models.meter.snapshot();
    let header = RunHeader {
        source: &source,
        instruction: &args.instruction,
        variant: preset.name,
        variant_label: preset.label,
        end: outcome.end,
        model_cost: &cost,
        extra: serde_json::json!({
            "frames_used": outcome.frames_used,
            "rgb_messages": outcome.rgb_messages,
        }),
    };
    outln!(
        "{} of {} colour frames synchronised and stepped on",
        outcome.frames_used,
        outcome.rgb_messages
    );
    finish_run(&args.run, &header, &outcome.agent, &recorder)?;
    drop(recorder);
    recorders.finish(&args.run)
}

fn export(
    args: &BagExportArgs,
    config: &SainConfig,
    robot: &sain_robot::RobotConfig,
) -> Result<()> {
    if !(args.frame_period_s > 0.0 && args.frame_period_s.is_finite()) {
        bail!(
            "--frame-period-s must be positive, got {}",
            args.frame_period_s
        );
    }
    let episode = super::pick_episode(&args.episodes, &args.episode)?;
    let mut world = EpisodeWorld::new(&episode, &config.world)?;
    let actions = parse_moves(args.actions.as_deref())?;
    let options = ExportOptions {
        topics: robot.topics.clone(),
        depth_encoding: match args.depth_encoding {
            DepthEncoding::Metres => "32FC1",
            DepthEncoding::Millimetres => "16UC1",
        },
        max_frames: args.max_frames,
        frame_period_s: args.frame_period_s,
        actions,
        ..ExportOptions::default()
    };
    let (dir, frames) = export_episode(&mut world, &args.out, &options)
        .with_context(|| format!("exporting episode {}", episode.episode_id))?;
    outln!(
        "wrote {frames} frames of episode {} as a rosbag2 bag in {} (camera {:.2} m above the base: [robot.camera] translation_m = [0.0, 0.0, {}])",
        episode.episode_id,
        dir.display(),
        config.world.camera.sensor_height_m,
        config.world.camera.sensor_height_m
    );
    Ok(())
}
