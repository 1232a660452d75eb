//! What `sain bag run` and `sain robot` share: the agent of a variant with the configured
//! models, the video and timeline recorders, answers typed at the terminal, the outputs and
//! the summary printed at the end.

use std::collections::VecDeque;
use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{self, Receiver, TryRecvError};

use anyhow::{Context, Result};
use clap::Args;
use sain_core::agent::{apply_variant, find_variant, SainAgent, Variant};
use sain_eval::report::pictures::EpisodeVideo;
use sain_eval::report::timeline::EpisodeTimeline;
use sain_eval::run::agent_run::StepView;
use sain_eval::run::model_set::{EpisodeModels, ModelSource};
use sain_robot::outputs::{write_outputs, RunHeader};
use sain_robot::record::RunRecorder;
use sain_robot::session::{AnswerSource, NO_ANSWER};
use sain_types::RgbImage;

use crate::config::SainConfig;

/// Arguments shared by the runs on recorded or live robot data.
#[derive(Debug, Clone, Args)]
pub struct AgentRunArgs {
    /// Agent variant (as `sain run --variant`).
    #[arg(long, value_name = "NAME", default_value = "sain-d")]
    pub variant: String,
    /// Output folder (created if needed).
    #[arg(long, short)]
    pub out: PathBuf,
    /// Also write the episode as an animated GIF, one frame per step.
    #[arg(long, value_name = "FILE.gif")]
    pub video: Option<PathBuf>,
    /// Also write the step timeline to DIR, for rerun (`python -m sain_nav.timeline`).
    #[arg(long, value_name = "DIR")]
    pub timeline: Option<PathBuf>,
}

/// The agent of `variant` over the configured models (robot frames: no built-in world).
pub fn build_agent(
    args: &AgentRunArgs,
    config: &SainConfig,
) -> Result<(SainAgent, EpisodeModels, &'static Variant)> {
    let agent_config = apply_variant(&args.variant, &config.agent)?;
    let preset = find_variant(&args.variant).context("variant vanished from the presets")?;
    let source = ModelSource::new(&config.models).context("cannot build the model backends")?;
    source.reach()?;
    let models = source
        .with_perception(None)
        .context("cannot build the model backends")?;
    if config.models.needs_builtin_perception() {
        eprintln!(
            "note: [models] perception/vlm are built-in, which needs the built-in world's frames; on robot data every detection and VLM call fails and takes its fallback (set them to \"http\" with [models.http])"
        );
    }
    let agent = SainAgent::new(agent_config, models.models.clone())?;
    Ok((agent, models, preset))
}

/// The optional video and timeline of a run.
pub struct StepRecorders {
    video: Option<EpisodeVideo>,
    timeline: Option<EpisodeTimeline>,
    error: Option<anyhow::Error>,
}

impl StepRecorders {
    /// The recorders `args` asks for, titled `title`.
    pub fn create(args: &AgentRunArgs, title: &str) -> Result<Self> {
        std::fs::create_dir_all(&args.out)
            .with_context(|| format!("cannot create the output folder {}", args.out.display()))?;
        if let Some(parent) = args.video.as_deref().and_then(Path::parent) {
            std::fs::create_dir_all(parent).with_context(|| {
                format!("cannot create the folder of --video {}", parent.display())
            })?;
        }
        let video = match &args.video {
            Some(path) => Some(EpisodeVideo::create(path, title).context("--video")?),
            None => None,
        };
        let timeline = match &args.timeline {
            Some(dir) => Some(EpisodeTimeline::create(dir, title).context("--timeline")?),
            None => None,
        };
        Ok(Self {
            video,
            timeline,
            error: None,
        })
    }

    /// Adds a step to each recorder (the first error is kept for [`StepRecorders::finish`]).
    pub fn watch(&mut self, step: &StepView) {
        if self.error.is_some() {
            return;
        }
        if let Some(v) = self.video.as_mut() {
            if let Err(e) = v.add_step(step) {
                self.error = Some(anyhow::Error::new(e).context("writing the --video"));
            }
        }
        if let Some(t) = self.timeline.as_mut() {
            if let Err(e) = t.add_step(step) {
                self.error = Some(anyhow::Error::new(e).context("writing the --timeline"));
            }
        }
    }

    /// Finishes the files and prints where they are.
    pub fn finish(self, args: &AgentRunArgs) -> Result<()> {
        if let Some(error) = self.error {
            return Err(error);
        }
        if let (Some(v), Some(path)) = (self.video, &args.video) {
            let frames = v.finish().context("writing the --video")?;
            outln!("wrote {} ({frames} frames)", path.display());
        }
        if let (Some(t), Some(dir)) = (self.timeline, &args.timeline) {
            let (steps, items) = t.finish().context("writing the --timeline")?;
            outln!("wrote {} ({steps} steps, {items} items)", dir.display());
        }
        Ok(())
    }
}

/// Writes the run's outputs and prints the summary.
pub fn finish_run(
    args: &AgentRunArgs,
    header: &RunHeader,
    agent: &SainAgent,
    recorder: &RunRecorder,
) -> Result<()> {
    for turn in &recorder.log.dialogue {
        outln!("  Q ({} steps): {}", turn.step_index, turn.question);
        outln!("  A: {}", turn.answer);
    }
    let written = write_outputs(&args.out, header, agent, recorder)?;
    let total = header.model_cost.total();
    outln!(
        "{:?} after {} counted steps, {} questions, {:.2} m travelled; {} model calls ({} failed)",
        header.end,
        recorder.log.steps,
        recorder.log.dialogue.len(),
        recorder.log.path_length_m,
        total.calls,
        total.failures
    );
    for path in written {
        outln!("wrote {}", path.display());
    }
    Ok(())
}

/// A person answers at this terminal: each question is printed with the agent's view saved
/// as `OUT/question_NN.png`, and the next line typed is the answer.
pub struct TerminalAnswers {
    out: PathBuf,
    lines: Receiver<String>,
}

impl TerminalAnswers {
    /// Reads answers from standard input; views are saved in `out`.
    pub fn stdin(out: &Path) -> Self {
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            for line in std::io::stdin().lock().lines() {
                let Ok(line) = line else { break };
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        Self {
            out: out.to_path_buf(),
            lines: rx,
        }
    }
}

impl AnswerSource for TerminalAnswers {
    fn asked(&mut self, index: u32, question: &str, view: &RgbImage) {
        let path = self.out.join(format!("question_{index:02}.png"));
        let saved = std::fs::create_dir_all(&self.out).is_ok()
            && image::RgbImage::from_raw(view.width_px(), view.height_px(), view.as_raw().to_vec())
                .is_some_and(|img| img.save(&path).is_ok());
        eprintln!("\nThe agent asks: {question}");
        if saved {
            eprintln!("(its view: {})", path.display());
        }
        eprint!("Your answer: ");
    }

    fn answer(&mut self, _: &mut VecDeque<String>) -> Option<String> {
        match self.lines.try_recv() {
            Ok(line) => Some(line.trim().to_string()).filter(|l| !l.is_empty()),
            Err(TryRecvError::Empty) => None,
            // Standard input has ended: nobody is left to answer.
            Err(TryRecvError::Disconnected) => {
                eprintln!("(standard input has ended: \"{NO_ANSWER}\")");
                Some(NO_ANSWER.to_string())
            }
        }
    }
}
