//! An episode as an animated GIF, one frame per agent step: the RGB view, the agent's map
//! (obstacles, value, rooms, corridors, graph, candidates, trajectory, questions) with every
//! frontier coloured by its score `s` and the chosen goal ringed, and a strip with the step,
//! the phase and action, the goal's score and its four factors, and the last question and
//! answer.
//!
//! Frames are encoded as they come (nothing but the encoder's state is kept), so an episode
//! of 500 steps needs no more memory than one of 5.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use image::codecs::gif::{GifEncoder, Repeat};
use image::{Delay, RgbImage, RgbaImage};
use sain_draw::colour::mix;
use sain_draw::{Canvas, Rgb};

use super::agent_maps::draw_agent_map_layers;
use super::{PictureError, BLACK};
use crate::run::agent_run::StepView;

/// Frame width, pixels.
pub const FRAME_WIDTH_PX: u32 = 960;
/// Height of the view and map panels, pixels.
pub const PANEL_HEIGHT_PX: u32 = 360;
/// Height of the text strip under them, pixels.
pub const STRIP_HEIGHT_PX: u32 = 120;
/// Time each frame is shown, milliseconds.
pub const FRAME_DELAY_MS: u32 = 120;
/// The GIF encoder's speed, 1 (best colours) to 30 (fastest); 20 keeps the map colours
/// legible at a few tens of milliseconds per frame.
pub const ENCODER_SPEED: i32 = 20;

const TEXT_PX: f32 = 15.0;
const STRIP_RGB: Rgb = [245, 245, 240];
const LOW_SCORE_RGB: Rgb = [90, 60, 170];
const HIGH_SCORE_RGB: Rgb = [255, 40, 200];
const GOAL_RGB: Rgb = [255, 255, 255];

/// An animated GIF being written, one frame per step.
pub struct EpisodeVideo {
    path: PathBuf,
    title: String,
    encoder: GifEncoder<BufWriter<File>>,
    frames: u32,
}

impl EpisodeVideo {
    /// Starts the video at `path`; `title` heads every frame's text strip.
    pub fn create(path: &Path, title: &str) -> Result<Self, PictureError> {
        let file = File::create(path)
            .map_err(|e| PictureError::Video(format!("cannot create {}: {e}", path.display())))?;
        let mut encoder = GifEncoder::new_with_speed(BufWriter::new(file), ENCODER_SPEED);
        encoder
            .set_repeat(Repeat::Infinite)
            .map_err(|e| PictureError::Video(e.to_string()))?;
        Ok(Self {
            path: path.to_path_buf(),
            title: title.to_string(),
            encoder,
            frames: 0,
        })
    }

    /// Adds the frame of one step.
    pub fn add_step(&mut self, step: &StepView) -> Result<(), PictureError> {
        let frame = draw_frame(step, &self.title)?;
        let rgba = RgbaImage::from_fn(frame.width(), frame.height(), |x, y| {
            let p = frame.get_pixel(x, y).0;
            image::Rgba([p[0], p[1], p[2], 255])
        });
        let delay = Delay::from_numer_denom_ms(FRAME_DELAY_MS, 1);
        self.encoder
            .encode_frame(image::Frame::from_parts(rgba, 0, 0, delay))
            .map_err(|e| PictureError::Video(format!("writing {}: {e}", self.path.display())))?;
        self.frames += 1;
        Ok(())
    }

    /// Frames written so far.
    pub fn frames(&self) -> u32 {
        self.frames
    }

    /// Ends the file; returns the number of frames.
    pub fn finish(self) -> Result<u32, PictureError> {
        let frames = self.frames;
        // Dropping the encoder writes the GIF trailer; flush errors surface here.
        let encoder = self.encoder;
        drop(encoder);
        Ok(frames)
    }
}

/// The frame of one step: view and map side by side, the text strip below.
pub fn draw_frame(step: &StepView, title: &str) -> Result<RgbImage, PictureError> {
    let half = FRAME_WIDTH_PX / 2;
    let mut frame = Canvas::new(FRAME_WIDTH_PX, PANEL_HEIGHT_PX + STRIP_HEIGHT_PX, STRIP_RGB);
    let view = &step.observation.rgb;
    if let Some(view) =
        RgbImage::from_raw(view.width_px(), view.height_px(), view.as_raw().to_vec())
    {
        paste_fitted(&mut frame, &view, 0, half, PANEL_HEIGHT_PX);
    }
    match draw_map(step) {
        Ok(map) => paste_fitted(&mut frame, &map, half, half, PANEL_HEIGHT_PX),
        Err(PictureError::NoMaps | PictureError::NothingExplored) => {
            frame.fill_rect(
                i64::from(half),
                0,
                i64::from(half),
                i64::from(PANEL_HEIGHT_PX),
                BLACK,
            );
        }
        Err(other) => return Err(other),
    }
    draw_strip(&mut frame, step, title);
    Ok(frame.into_image())
}

/// The agent's map with its frontiers coloured by score and the goal ringed.
fn draw_map(step: &StepView) -> Result<RgbImage, PictureError> {
    let mut map = draw_agent_map_layers(step.agent)?;
    let scores = step.agent.frontier_scores();
    let best = scores.iter().map(|s| s.score).fold(0.0_f64, f64::max);
    for s in scores {
        let t = if best > 0.0 { s.score / best } else { 0.0 };
        let (x, y) = map.pixel_point_of_odom(s.waypoint_in_odom_m);
        let c = map.canvas();
        c.disc(x, y, 6.0, BLACK);
        c.disc(x, y, 4.5, mix(LOW_SCORE_RGB, HIGH_SCORE_RGB, t));
    }
    if let Some(goal) = &step.trace.goal {
        let (x, y) = map.pixel_point_of_odom(goal.point_in_odom_m);
        let c = map.canvas();
        c.ring(x, y, 8.0, 11.0, BLACK);
        c.ring(x, y, 9.0, 10.0, GOAL_RGB);
    }
    Ok(map.canvas().image().clone())
}

/// Pastes `image` scaled to fit a `width` x `height` box at (`x0`, 0), centred.
fn paste_fitted(frame: &mut Canvas, image: &RgbImage, x0: u32, width: u32, height: u32) {
    let (w, h) = (image.width().max(1), image.height().max(1));
    let scale = (f64::from(width) / f64::from(w)).min(f64::from(height) / f64::from(h));
    let (sw, sh) = (
        ((f64::from(w) * scale).round() as u32).clamp(1, width),
        ((f64::from(h) * scale).round() as u32).clamp(1, height),
    );
    let scaled = image::imageops::resize(image, sw, sh, image::imageops::FilterType::Triangle);
    let (ox, oy) = (x0 + (width - sw) / 2, (height - sh) / 2);
    frame.fill_rect(i64::from(x0), 0, i64::from(width), i64::from(height), BLACK);
    for (x, y, p) in scaled.enumerate_pixels() {
        frame.set_pixel(i64::from(ox + x), i64::from(oy + y), p.0);
    }
}

/// The text strip: title and step, phase, action and goal, then the last question and answer.
fn draw_strip(frame: &mut Canvas, step: &StepView, title: &str) {
    let trace = step.trace;
    let mut lines = vec![format!(
        "{title}   step {}   {:?}   {:?}",
        trace.step_index, trace.phase, trace.action
    )];
    if let Some(goal) = &trace.goal {
        let mut goal_line = match (goal.candidate, goal.score) {
            (Some(id), _) => format!("goal: candidate {}", id.0),
            (None, Some(s)) => format!("goal: frontier, s = {s:.3}"),
            (None, None) => "goal: frontier".to_string(),
        };
        if let Some([v, route, hist, room]) = goal.factors {
            goal_line.push_str(&format!(
                "  (s_val {v:.3} x m_route {route:.2} x m_hist {hist:.2} x m_room {room:.2})"
            ));
        }
        lines.push(goal_line);
    } else {
        lines.push(format!("{} frontiers", trace.frontier_count));
    }
    if let Some(turn) = step.log.dialogue.last() {
        let kind = turn.kind.map_or("refused", |k| k.name());
        lines.push(shorten(
            &format!("Q ({kind}, step {}): {}", turn.step_index, turn.question),
            110,
        ));
        lines.push(shorten(&format!("A: {}", turn.answer), 110));
    }
    let y0 = i64::from(PANEL_HEIGHT_PX) + 8;
    for (k, line) in lines.iter().enumerate() {
        frame.text(10, y0 + 26 * k as i64, line, TEXT_PX, BLACK);
    }
}

fn shorten(text: &str, max_chars: usize) -> String {
    if text.chars().count() <= max_chars {
        return text.to_string();
    }
    let cut: String = text.chars().take(max_chars.saturating_sub(3)).collect();
    format!("{cut}...")
}
