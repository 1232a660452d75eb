//! The start view of an episode (RGB, depth as 16-bit millimetres with a colour preview,
//! instance ids) and a top-down map of its house, as PNG files (`sain render`, `sain demo`).

use std::path::{Path, PathBuf};

use sain_sim::episode::Episode;
use sain_sim::topdown::{draw_top_down, TopDownOverlay};
use sain_sim::world::{EpisodeWorld, WorldConfig, WorldError};
use sain_types::{DepthImage, RgbImage};
use thiserror::Error;

/// Why the pictures could not be written.
#[derive(Debug, Error)]
pub enum EpisodeRenderError {
    /// The output folder could not be created.
    #[error("cannot create {path}: {source}")]
    CreateDir {
        /// The folder.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The episode's world failed.
    #[error(transparent)]
    World(#[from] WorldError),
    /// An image buffer does not fit its size.
    #[error("{0}")]
    Buffer(&'static str),
    /// An image's pixels do not fit its size.
    #[error(transparent)]
    Pixels(#[from] sain_types::ImageError),
    /// A PNG could not be written.
    #[error("cannot write {path}: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: image::ImageError,
    },
}

fn write_error(path: &Path) -> impl FnOnce(image::ImageError) -> EpisodeRenderError + '_ {
    move |source| EpisodeRenderError::Write {
        path: path.to_path_buf(),
        source,
    }
}

/// Saves an RGB image as PNG.
fn save_rgb(path: &Path, image: &RgbImage) -> Result<(), EpisodeRenderError> {
    let buf =
        image::RgbImage::from_raw(image.width_px(), image.height_px(), image.as_raw().to_vec())
            .ok_or(EpisodeRenderError::Buffer("RGB buffer has the wrong size"))?;
    buf.save(path).map_err(write_error(path))
}

/// Saves a depth image as a 16-bit PNG in millimetres (the usual RGB-D convention, read by
/// OpenCV with `IMREAD_UNCHANGED`), and a colour preview beside it.
fn save_depth(
    path_mm: &Path,
    preview: &Path,
    depth: &DepthImage,
    max_depth_m: f64,
) -> Result<(), EpisodeRenderError> {
    let mm: Vec<u16> = depth
        .as_raw_m()
        .iter()
        .map(|d| (f64::from(*d) * 1000.0).round().clamp(0.0, 65535.0) as u16)
        .collect();
    let buf = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_raw(
        depth.width_px(),
        depth.height_px(),
        mm,
    )
    .ok_or(EpisodeRenderError::Buffer(
        "depth buffer has the wrong size",
    ))?;
    buf.save(path_mm).map_err(write_error(path_mm))?;
    let mut rgb = Vec::with_capacity(depth.as_raw_m().len() * 3);
    for d in depth.as_raw_m() {
        let t = (f64::from(*d) / max_depth_m).clamp(0.0, 1.0);
        rgb.extend_from_slice(&sain_draw::colour::depth_ramp(t));
    }
    save_rgb(
        preview,
        &RgbImage::from_raw(depth.width_px(), depth.height_px(), rgb)?,
    )
}

/// Saves an instance-id image with one distinct colour per id (0 = black).
fn save_instances(
    path: &Path,
    width_px: u32,
    height_px: u32,
    ids: &[u32],
) -> Result<(), EpisodeRenderError> {
    let mut rgb = Vec::with_capacity(ids.len() * 3);
    for id in ids {
        rgb.extend_from_slice(&instance_colour(*id));
    }
    save_rgb(path, &RgbImage::from_raw(width_px, height_px, rgb)?)
}

/// A stable, well-spread colour for an instance id (0, no instance, is black).
fn instance_colour(id: u32) -> [u8; 3] {
    if id == 0 {
        [0, 0, 0]
    } else {
        sain_draw::colour::id_colour(id)
    }
}

/// Renders the start view and the top-down map (`pixels_per_m`) of `episode` into `out`
/// (created if needed), returning the files: RGB, depth in millimetres, depth preview,
/// instance ids, top-down map.
pub fn render_episode_files(
    episode: &Episode,
    world_config: &WorldConfig,
    out: &Path,
    pixels_per_m: f64,
) -> Result<Vec<PathBuf>, EpisodeRenderError> {
    std::fs::create_dir_all(out).map_err(|source| EpisodeRenderError::CreateDir {
        path: out.to_path_buf(),
        source,
    })?;
    let mut world = EpisodeWorld::new(episode, world_config)?;
    let observation = world.reset();
    let frame = world.frame();
    let prefix = episode.episode_id.clone();
    let rgb = out.join(format!("{prefix}_start_rgb.png"));
    let depth = out.join(format!("{prefix}_start_depth_mm.png"));
    let depth_preview = out.join(format!("{prefix}_start_depth_preview.png"));
    let ids = out.join(format!("{prefix}_start_instances.png"));
    let top = out.join(format!("{prefix}_topdown.png"));
    save_rgb(&rgb, &observation.rgb)?;
    save_depth(
        &depth,
        &depth_preview,
        &observation.depth_m,
        world_config.camera.max_depth_m,
    )?;
    save_instances(
        &ids,
        frame.instance_ids.width_px(),
        frame.instance_ids.height_px(),
        frame.instance_ids.as_raw(),
    )?;
    let overlay = TopDownOverlay {
        start: Some(episode.start_pose()),
        agent: Some(world.pose_in_world()),
        target: Some(episode.target()),
        view_points_m: episode.view_points(),
        path_m: world.path_to_goal_m(),
        ..Default::default()
    };
    let picture = draw_top_down(world.house(), &overlay, pixels_per_m);
    save_rgb(&top, &picture)?;
    Ok(vec![rgb, depth, depth_preview, ids, top])
}
