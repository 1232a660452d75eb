//! `sain maps`: rebuilds every map from a folder of frames and draws them (the work is
//! [`sain_eval::tools::maps_from_frames::rebuild_maps`]); writes PNG drawings, `.npy` grids and a
//! `maps.json` summary, and prints the summary's counts and median times.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use sain_core::agent::config::MapsConfig;
use sain_eval::tools::frames_folder::{FramesFolder, MAX_FRAME_META_BYTES};
use sain_eval::tools::maps_from_frames::{
    rebuild_maps, selected_frames, FrameScores, RebuildOptions,
};

/// Where each frame's image-text score for the value map comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ScoreSource {
    /// The same score (0.5) for every frame: the value map then shows confidence coverage.
    Constant,
    /// Mean brightness of the RGB frame in [0, 1]: a stand-in until a matcher is plugged in.
    Brightness,
}

/// Arguments of `sain maps`.
#[derive(Debug, Clone, clap::Args)]
pub struct MapsArgs {
    /// Folder of frames (as written by `sain frames`).
    #[arg(long)]
    pub frames: PathBuf,
    /// Output folder for PNGs, .npy grids and maps.json (created if needed).
    #[arg(long)]
    pub out: PathBuf,
    /// Refresh the graph and room maps every N frames (0 = only at the end); default: the
    /// agent's `maps.refresh_every_steps`.
    #[arg(long)]
    pub refresh_every: Option<usize>,
    /// Source of the per-frame value score.
    #[arg(long, value_enum, default_value_t = ScoreSource::Brightness)]
    pub score: ScoreSource,
    /// JSON array with one score per frame (in folder order); overrides --score.
    #[arg(long)]
    pub scores: Option<PathBuf>,
    /// Use only the first N frames.
    #[arg(long)]
    pub limit: Option<usize>,
}

/// Reads `--scores`: a JSON array with at least one score per frame.
fn read_scores(path: &Path, frame_count: usize) -> Result<Vec<f32>> {
    let text =
        crate::config::read_bounded_text(path, MAX_FRAME_META_BYTES, "MAX_FRAME_META_BYTES")?;
    let scores: Vec<f32> = serde_json::from_str(&text).with_context(|| {
        format!(
            "parsing {} (expected a JSON array of numbers)",
            path.display()
        )
    })?;
    if scores.len() < frame_count {
        bail!(
            "{} holds {} scores for {} frames",
            path.display(),
            scores.len(),
            frame_count
        );
    }
    Ok(scores)
}

/// Runs `sain maps` with the agent's map settings `maps` (the folder's depth range replaces
/// the depth limits: they describe the camera that took the frames).
pub fn run(args: &MapsArgs, maps_config: &MapsConfig) -> Result<()> {
    let folder = FramesFolder::open(&args.frames)?;
    let frame_count = selected_frames(&folder, args.limit).len();
    let scores = match (&args.scores, args.score) {
        (Some(path), _) => FrameScores::Given(read_scores(path, frame_count)?),
        (None, ScoreSource::Constant) => FrameScores::Constant,
        (None, ScoreSource::Brightness) => FrameScores::Brightness,
    };
    let options = RebuildOptions {
        limit: args.limit,
        refresh_every_frames: args.refresh_every,
        scores,
    };
    let summary = rebuild_maps(&folder, &options, maps_config, &args.out)?;
    outln!(
        "{} frames: explored {:.1} m2, {} frontiers, graph {} leaf / {} branch / {} path nodes, {} rooms, {} objects",
        summary.frames,
        summary.explored_area_m2,
        summary.frontiers.len(),
        summary.leaf_nodes,
        summary.branch_nodes,
        summary.path_nodes,
        summary.rooms.len(),
        summary.objects.len()
    );
    let (f, r) = (&summary.median_frame_ms, &summary.median_refresh_ms);
    outln!(
        "median per frame ({} frames): obstacle + explored + frontiers {:.3} ms, value {:.3} ms, objects {:.3} ms, all {:.3} ms",
        f.count, f.obstacle_ms, f.value_ms, f.object_ms, f.total_ms
    );
    outln!(
        "median per refresh ({} refreshes): graph {:.3} ms, rooms {:.3} ms, both {:.3} ms",
        r.count,
        r.graph_ms,
        r.room_ms,
        r.total_ms
    );
    outln!("wrote {}", args.out.display());
    Ok(())
}
