//! What a robot or bag run writes into its output folder, as `sain run` does for the built-in
//! world: `robot_run.json` (the steps with their decisions, the dialogue, the model cost, why
//! it ended), `trace.jsonl` (one agent step trace per line), `topdown.png` (the agent's maps)
//! and `maps/` (drawings, `.npy` grids and `maps.json`, the layout of `sain maps`).

use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use glam::DVec2;
use sain_core::agent::SainAgent;
use sain_eval::report::pictures::{draw_agent_maps_of, PictureTitle};
use sain_eval::tools::maps_from_frames::{write_maps, MapCosts, MapLayers, MapsFromFramesError};
use sain_models::CostSnapshot;
use serde::Serialize;
use thiserror::Error;

use crate::record::{RunEnd, RunRecorder, StepRecord};

/// The run record's file name.
pub const RUN_RECORD_FILE: &str = "robot_run.json";

/// Why the outputs could not be written.
#[derive(Debug, Error)]
pub enum OutputError {
    /// A file could not be written.
    #[error("writing {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A record could not be serialised.
    #[error("serialising {0}")]
    Json(#[from] serde_json::Error),
    /// The maps could not be written.
    #[error("writing the maps: {0}")]
    Maps(#[from] MapsFromFramesError),
    /// The picture could not be drawn.
    #[error("drawing the maps: {0}")]
    Picture(#[from] sain_eval::report::pictures::PictureError),
    /// The picture could not be saved.
    #[error("saving the maps' picture: {0}")]
    Draw(#[from] sain_draw::DrawError),
}

/// `robot_run.json`.
#[derive(Serialize)]
struct RunRecordFile<'a> {
    source: &'a str,
    instruction: &'a str,
    variant: &'a str,
    end: RunEnd,
    counted_steps: u32,
    questions: usize,
    called_stop: bool,
    path_length_m: f64,
    moves_timed_out: u32,
    model_cost: &'a CostSnapshot,
    dialogue: &'a [sain_sim::world::DialogueTurn],
    steps: &'a [StepRecord],
    extra: &'a serde_json::Value,
}

/// What the run was, for the record and the picture's title.
pub struct RunHeader<'a> {
    /// `robot` or the bag's path.
    pub source: &'a str,
    /// The instruction.
    pub instruction: &'a str,
    /// The agent variant's name.
    pub variant: &'a str,
    /// The variant's row label.
    pub variant_label: &'a str,
    /// Why it ended.
    pub end: RunEnd,
    /// The model calls.
    pub model_cost: &'a CostSnapshot,
    /// Anything else to keep (holds, frames used, ...).
    pub extra: serde_json::Value,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
    move |source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes the outputs of a finished run into `out` (created if needed); returns the paths
/// written.
pub fn write_outputs(
    out: &Path,
    header: &RunHeader,
    agent: &SainAgent,
    recorder: &RunRecorder,
) -> Result<Vec<PathBuf>, OutputError> {
    fs::create_dir_all(out).map_err(io(out))?;
    let mut written = Vec::new();
    let log = &recorder.log;
    let record = RunRecordFile {
        source: header.source,
        instruction: header.instruction,
        variant: header.variant,
        end: header.end,
        counted_steps: log.steps,
        questions: log.dialogue.len(),
        called_stop: log.called_stop,
        path_length_m: log.path_length_m,
        moves_timed_out: log.collisions,
        model_cost: header.model_cost,
        dialogue: &log.dialogue,
        steps: &recorder.steps,
        extra: &header.extra,
    };
    let path = out.join(RUN_RECORD_FILE);
    fs::write(&path, serde_json::to_string_pretty(&record)?).map_err(io(&path))?;
    written.push(path);

    let path = out.join("trace.jsonl");
    let mut file = BufWriter::new(File::create(&path).map_err(io(&path))?);
    for trace in &recorder.traces {
        serde_json::to_writer(&mut file, trace)?;
        file.write_all(b"\n").map_err(io(&path))?;
    }
    file.flush().map_err(io(&path))?;
    written.push(path);

    if let (Some(maps), Some(objects)) = (agent.maps(), agent.objects()) {
        if maps.obstacles.explored_rect().is_some() {
            let title = PictureTitle {
                variant: header.variant_label.to_string(),
                episode_id: header.source.to_string(),
                outcome: format!("{:?}", header.end).to_uppercase(),
                spl: 0.0,
                steps: log.steps,
                questions: log.dialogue.len() as u32,
            };
            let path = out.join("topdown.png");
            draw_agent_maps_of(agent, &title)?.save(&path)?;
            written.push(path);
            let layers = MapLayers {
                obstacles: &maps.obstacles,
                value: &maps.value,
                graph: maps.graph.as_ref(),
                rooms: &maps.rooms,
                objects,
            };
            let trajectory: Vec<DVec2> = log.trajectory.iter().map(|p| p.position_m).collect();
            let costs = MapCosts {
                frames: maps.obstacles.frame_count() as usize,
                median_frame_ms: Default::default(),
                median_refresh_ms: Default::default(),
            };
            let dir = out.join("maps");
            write_maps(
                &dir,
                &layers,
                &trajectory,
                &costs,
                agent.config().maps.frontier_radius_m,
            )?;
            written.push(dir);
        }
    }
    Ok(written)
}
