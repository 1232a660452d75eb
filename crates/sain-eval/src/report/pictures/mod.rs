//! Pictures of an episode run, drawn with the drawing layer (`sain-draw`):
//!
//! - [`agent_maps::draw_agent_maps`]: the agent's own maps at the end of a run (odometry
//!   frame), with its trajectory, candidates, corridors, questions and a legend;
//! - [`ground_truth::draw_ground_truth`]: the world's plan of the house (world frame) with the
//!   episode overlay and the questions where they were asked (the evaluation may read the
//!   world; the agent may not).
//!
//! - [`video::EpisodeVideo`]: the episode as an animated GIF, one frame per step.
//!
//! [`map_canvas::MapCanvas`] is the picture of a map window both are drawn on.

pub mod agent_maps;
pub mod ground_truth;
pub mod map_canvas;
pub mod video;

pub use agent_maps::{draw_agent_map_layers, draw_agent_maps, draw_agent_maps_of, PictureTitle};
pub use ground_truth::draw_ground_truth;
pub use map_canvas::MapCanvas;
pub use video::EpisodeVideo;

use sain_draw::Rgb;
use sain_models::CandidateLabel;
use sain_types::QuestionKind;

/// Why a picture could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum PictureError {
    /// The agent never stepped, so it has no maps to draw.
    #[error("the agent has no maps (it never stepped)")]
    NoMaps,
    /// The agent's obstacle map has no explored cell.
    #[error("the agent explored nothing")]
    NothingExplored,
    /// The map window around the explored area could not be formed.
    #[error("cropping the maps to the explored area: {0}")]
    Window(#[from] sain_core::maps::MapError),
    /// The episode's world could not be rebuilt for the ground-truth picture.
    #[error("rebuilding the world for the ground-truth picture: {0}")]
    World(#[from] sain_sim::world::WorldError),
    /// A drawing step failed.
    #[error(transparent)]
    Draw(#[from] sain_draw::DrawError),
    /// The video could not be written.
    #[error("video: {0}")]
    Video(String),
}

/// Black ink.
pub(crate) const BLACK: Rgb = [0, 0, 0];
/// White.
pub(crate) const WHITE: Rgb = [255, 255, 255];
/// Route corridors C* (and route questions).
pub(crate) const ROUTE_RGB: Rgb = [0, 200, 230];
/// Line height of legend and label text, pixels.
pub(crate) const TEXT_PX: f32 = 14.0;
/// Half the side of a question or start/end marker, pixels.
pub(crate) const MARKER_HALF_PX: i64 = 7;

/// The colour of a candidate label: confirmed green, pending amber, rejected red,
/// unverified grey.
pub fn label_colour(label: CandidateLabel) -> Rgb {
    match label {
        CandidateLabel::Confirmed => [0, 175, 60],
        CandidateLabel::Pending => [255, 170, 0],
        CandidateLabel::Rejected => [220, 20, 20],
        CandidateLabel::Unverified => [140, 140, 140],
    }
}

/// Fill colour and letter of a question marker.
pub fn question_style(kind: QuestionKind) -> (Rgb, &'static str) {
    match kind {
        QuestionKind::Information => ([255, 235, 0], "I"),
        QuestionKind::Route => (ROUTE_RGB, "R"),
        QuestionKind::Disambiguation => ([255, 255, 255], "D"),
    }
}

/// A square marker with a border and a letter, centred on pixel `(cx, cy)`.
pub(crate) fn marker_px(c: &mut MapCanvas, cx: i64, cy: i64, fill: Rgb, letter: &str, ink: Rgb) {
    let half = MARKER_HALF_PX;
    c.rect_px(cx - half, cy - half, 2 * half + 1, 2 * half + 1, fill);
    c.frame_px(cx - half, cy - half, 2 * half + 1, 2 * half + 1, BLACK);
    let size = 2.0 * half as f32 - 1.0;
    let (w, h) = sain_draw::font::text_size(letter, size);
    c.text_px(
        cx - i64::from(w) / 2,
        cy - i64::from(h) / 2,
        letter,
        size,
        ink,
    );
}

/// Positions for markers of side `step` pixels anchored at `anchors`: each one moves right by
/// whole steps until it overlaps none placed before it.
pub(crate) fn fan_out(anchors: &[(i64, i64)], step: i64) -> Vec<(i64, i64)> {
    let mut placed: Vec<(i64, i64)> = Vec::with_capacity(anchors.len());
    for &(mut x, y) in anchors {
        while placed
            .iter()
            .any(|&(px, py)| (px - x).abs() < step && (py - y).abs() < step)
        {
            x += step;
        }
        placed.push((x, y));
    }
    placed
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_tell_labels_and_kinds_apart() {
        let labels = [
            CandidateLabel::Confirmed,
            CandidateLabel::Pending,
            CandidateLabel::Rejected,
            CandidateLabel::Unverified,
        ];
        for (i, a) in labels.iter().enumerate() {
            for b in &labels[i + 1..] {
                assert_ne!(label_colour(*a), label_colour(*b));
            }
        }
        let kinds: Vec<_> = QuestionKind::ALL
            .iter()
            .map(|k| question_style(*k))
            .collect();
        assert_ne!(kinds[0], kinds[1]);
        assert_ne!(kinds[1], kinds[2]);
        assert_ne!(kinds[0], kinds[2]);
    }

    #[test]
    fn overlapping_markers_are_fanned_out() {
        let placed = fan_out(&[(10, 10), (12, 11), (100, 10), (10, 10)], 15);
        assert_eq!(placed, vec![(10, 10), (27, 11), (100, 10), (55, 10)]);
        for (i, a) in placed.iter().enumerate() {
            for b in &placed[i + 1..] {
                assert!((a.0 - b.0).abs() >= 15 || (a.1 - b.1).abs() >= 15);
            }
        }
    }
}
