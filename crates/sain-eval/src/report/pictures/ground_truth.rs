//! The ground-truth plan of the episode's house (world frame) with the episode overlay and the
//! questions where they were asked.

use glam::DVec2;
use sain_core::GridGeometry;
use sain_draw::Rgb;
use sain_sim::episode::Episode;
use sain_sim::topdown::{draw_top_down, TopDownOverlay};
use sain_sim::world::{EpisodeWorld, WorldConfig};

use super::{fan_out, marker_px, question_style, MapCanvas, PictureError, BLACK, MARKER_HALF_PX};
use crate::run::agent_run::AgentRun;

/// Draws the ground-truth plan of `episode`'s house with the run's trajectory, the shortest
/// path, the target and its view points, start and end poses, and the questions where they
/// were asked.
pub fn draw_ground_truth(
    episode: &Episode,
    run: &AgentRun,
    world: &WorldConfig,
) -> Result<MapCanvas, PictureError> {
    let mut world = EpisodeWorld::new(episode, world)?;
    world.reset();
    let house = world.house();
    let size = house.bounds.size();
    let side_m = size.x.max(size.y);
    let pixels_per_m = if side_m.is_finite() && side_m > 0.0 {
        (1000.0 / side_m).clamp(20.0, 100.0)
    } else {
        40.0
    };
    let overlay = TopDownOverlay {
        start: Some(episode.start_pose()),
        agent: run.log.trajectory.last().copied(),
        target: Some(episode.target()),
        view_points_m: episode.view_points(),
        path_m: world.path_to_goal_m(),
        trajectory_m: run.log.trajectory.iter().map(|p| p.position_m).collect(),
        ..Default::default()
    };
    let picture = draw_top_down(house, &overlay, pixels_per_m);
    let (w, h) = (picture.width_px(), picture.height_px());
    // The plan's pixel grid in the world frame: the house bounds plus the same margin on
    // every side (estimated from the picture's width, within half a pixel).
    let margin_m = ((f64::from(w) / pixels_per_m - size.x) / 2.0).max(0.0);
    let top_left_m = DVec2::new(house.bounds.min.x - margin_m, house.bounds.max.y + margin_m);
    let geometry = GridGeometry::new(
        1.0 / pixels_per_m,
        DVec2::new(top_left_m.x, top_left_m.y - f64::from(h) / pixels_per_m),
        w,
        h,
    )?;
    let mut canvas = MapCanvas::from_rgb(geometry, 1, picture.as_raw().to_vec())?;
    // Questions where they were asked: the base position after `step_index` counted steps.
    let mut markers: Vec<(DVec2, Rgb, &str)> = Vec::new();
    for turn in &run.log.dialogue {
        let Some(pose) = run.log.trajectory.get(turn.step_index as usize) else {
            continue;
        };
        let (fill, letter) = turn.kind.map_or(([150, 150, 150], "?"), question_style);
        markers.push((pose.position_m, fill, letter));
    }
    let anchors: Vec<(i64, i64)> = markers.iter().map(|m| canvas.pixel_of_odom(m.0)).collect();
    for ((x, y), (_, fill, letter)) in fan_out(&anchors, 2 * MARKER_HALF_PX + 3)
        .into_iter()
        .zip(&markers)
    {
        marker_px(&mut canvas, x, y, *fill, letter, BLACK);
    }
    Ok(canvas)
}

// ---------------------------------------------------------------------------------------
