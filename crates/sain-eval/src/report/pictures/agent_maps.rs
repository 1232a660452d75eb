//! The agent's own maps at the end of a run (odometry frame), cropped to the explored area
//! and scaled up: explored free space tinted by the value map V, obstacles, unknown space,
//! room boundaries and labels, graph edges and branch/leaf nodes, route corridors C* and
//! history corridors C-bar, object candidates by label, the trajectory coloured by time,
//! question markers by kind where they were asked, start and end, and a legend.

use glam::DVec2;
use sain_core::maps::obstacle::cell_flags;
use sain_core::{CellIndex, GridGeometry, NodeKind};
use sain_draw::colour::mix;
use sain_draw::labels::{place_labels, LabelBox};
use sain_draw::Rgb;
use sain_models::CandidateLabel;
use sain_types::QuestionKind;

use super::{
    fan_out, label_colour, marker_px, question_style, MapCanvas, PictureError, BLACK,
    MARKER_HALF_PX, ROUTE_RGB, TEXT_PX, WHITE,
};
use crate::run::agent_run::AgentRun;
use sain_core::agent::SainAgent;

/// Unknown (never seen) space.
const UNKNOWN_RGB: Rgb = [70, 70, 74];
/// Obstacles.
const OBSTACLE_RGB: Rgb = [15, 15, 15];
/// The obstacle inflation band (free but too close to an obstacle to stand on).
const INFLATED_RGB: Rgb = [165, 165, 165];
/// Explored free space of the lowest value.
const FREE_LOW_RGB: Rgb = [228, 228, 228];
/// Explored free space of the highest value.
const FREE_HIGH_RGB: Rgb = [255, 196, 120];
/// Boundaries between rooms.
const ROOM_EDGE_RGB: Rgb = [150, 90, 40];
/// Room labels.
const ROOM_TEXT_RGB: Rgb = [120, 60, 20];
/// The target-relevant room's label.
const TARGET_ROOM_TEXT_RGB: Rgb = [200, 0, 120];
/// Graph edges.
const EDGE_RGB: Rgb = [110, 130, 190];
/// Branch nodes.
const BRANCH_RGB: Rgb = [20, 30, 150];
/// Leaf nodes.
const LEAF_RGB: Rgb = [80, 150, 230];
/// History corridors C-bar.
const HISTORY_RGB: Rgb = [190, 110, 255];
/// Trajectory at its start.
const TRAJ_START_RGB: Rgb = [20, 60, 255];
/// Trajectory at its end.
const TRAJ_END_RGB: Rgb = [255, 0, 140];
/// Behind room labels.
const LABEL_HALO_RGB: Rgb = [255, 250, 235];
/// Line height of room labels, pixels.
const ROOM_TEXT_PX: f32 = 15.0;
/// Legend background.
const PANEL_RGB: Rgb = [250, 250, 250];
/// Legend text.
const TEXT_RGB: Rgb = [20, 20, 20];

/// Target side of the map part of the picture, pixels.
const TARGET_SIDE_PX: u32 = 1000;
/// Largest pixels per cell.
const MAX_PIXELS_PER_CELL: u32 = 8;
/// Cells of margin around the explored area.
const MARGIN_CELLS: u32 = 12;

/// Pixels per cell that bring the longer side of `width_cells` x `height_cells` near
/// [`TARGET_SIDE_PX`], between 1 and [`MAX_PIXELS_PER_CELL`].
pub fn pixels_per_cell(width_cells: u32, height_cells: u32) -> u32 {
    let side = width_cells.max(height_cells).max(1);
    (TARGET_SIDE_PX / side).clamp(1, MAX_PIXELS_PER_CELL)
}

/// The trajectory colour at time fraction `t` in `[0, 1]` (start to end).
fn time_colour(t: f64) -> Rgb {
    mix(TRAJ_START_RGB, TRAJ_END_RGB, t)
}

/// The lowest and highest value over cells with confidence; `None` when nothing is seen.
fn value_range(values: &[f32], confidences: &[f32]) -> Option<(f32, f32)> {
    let mut range: Option<(f32, f32)> = None;
    for (v, c) in values.iter().zip(confidences) {
        if *c > 0.0 && v.is_finite() {
            range = Some(match range {
                None => (*v, *v),
                Some((lo, hi)) => (lo.min(*v), hi.max(*v)),
            });
        }
    }
    range
}

/// What the legend's title says.
#[derive(Debug, Clone, PartialEq)]
pub struct PictureTitle {
    /// The variant's label.
    pub variant: String,
    /// The episode.
    pub episode_id: String,
    /// `SUCCESS` or `FAIL` with the failure kind.
    pub outcome: String,
    /// SPL of the episode.
    pub spl: f64,
    /// Counted steps.
    pub steps: u32,
    /// Questions asked.
    pub questions: u32,
}

/// A legend swatch.
enum Swatch {
    Block(Rgb),
    Line(Rgb),
    Gradient(Rgb, Rgb),
    Marker(Rgb, &'static str, Rgb),
}

/// Draws the legend in a panel to the right of the map and pads the picture for it.
fn draw_legend(c: &mut MapCanvas, title: &PictureTitle) {
    let entries: [(Swatch, &str); 21] = [
        (Swatch::Block(FREE_LOW_RGB), "free, low value"),
        (Swatch::Block(FREE_HIGH_RGB), "free, high value"),
        (Swatch::Block(INFLATED_RGB), "near obstacle"),
        (Swatch::Block(OBSTACLE_RGB), "obstacle"),
        (Swatch::Block(UNKNOWN_RGB), "unknown"),
        (Swatch::Line(ROOM_EDGE_RGB), "room boundary"),
        (Swatch::Line(EDGE_RGB), "graph edge"),
        (Swatch::Block(BRANCH_RGB), "branch node"),
        (Swatch::Block(LEAF_RGB), "leaf node"),
        (Swatch::Line(ROUTE_RGB), "route corridor"),
        (Swatch::Line(HISTORY_RGB), "history corridor"),
        (
            Swatch::Block(label_colour(CandidateLabel::Confirmed)),
            "confirmed",
        ),
        (
            Swatch::Block(label_colour(CandidateLabel::Pending)),
            "pending",
        ),
        (
            Swatch::Block(label_colour(CandidateLabel::Rejected)),
            "rejected",
        ),
        (
            Swatch::Block(label_colour(CandidateLabel::Unverified)),
            "unverified",
        ),
        (
            Swatch::Gradient(TRAJ_START_RGB, TRAJ_END_RGB),
            "trajectory (time)",
        ),
        (
            Swatch::Marker(question_style(QuestionKind::Information).0, "I", BLACK),
            "info question",
        ),
        (
            Swatch::Marker(question_style(QuestionKind::Route).0, "R", BLACK),
            "route question",
        ),
        (
            Swatch::Marker(question_style(QuestionKind::Disambiguation).0, "D", BLACK),
            "disamb question",
        ),
        (Swatch::Marker(WHITE, "S", BLACK), "start"),
        (Swatch::Marker(BLACK, "E", WHITE), "end"),
    ];
    let line_h = TEXT_PX as i64 + 6;
    let panel_w: i64 = 250;
    let x0 = i64::from(c.width());
    let header = [
        title.variant.clone(),
        title.episode_id.clone(),
        title.outcome.clone(),
        format!("SPL {:.2}  steps {}", title.spl, title.steps),
        format!("questions {}", title.questions),
    ];
    let scale_bar_h = 3 * line_h;
    let needed_h = 10 + (header.len() as i64 + 1 + entries.len() as i64) * line_h + scale_bar_h;
    c.pad(
        (x0 + panel_w).clamp(0, i64::from(u32::MAX)) as u32,
        needed_h.clamp(0, i64::from(u32::MAX)) as u32,
        PANEL_RGB,
    );
    let mut y = 8;
    for line in &header {
        c.text_px(x0 + 10, y, line, TEXT_PX, TEXT_RGB);
        y += line_h;
    }
    y += line_h / 2;
    let sw = 22;
    for (swatch, label) in &entries {
        let (sx, sy, sh) = (x0 + 10, y, TEXT_PX as i64 - 2);
        match swatch {
            Swatch::Block(rgb) => {
                c.rect_px(sx, sy, sw, sh, *rgb);
                c.frame_px(sx, sy, sw, sh, [120, 120, 120]);
            }
            Swatch::Line(rgb) => c.rect_px(sx, sy + sh / 2 - 2, sw, 4, *rgb),
            Swatch::Gradient(a, b) => {
                for k in 0..sw {
                    let t = k as f64 / (sw - 1) as f64;
                    c.rect_px(sx + k, sy + sh / 2 - 2, 1, 4, mix(*a, *b, t));
                }
            }
            Swatch::Marker(fill, letter, ink) => {
                marker_px(c, sx + sw / 2, sy + sh / 2, *fill, letter, *ink);
            }
        }
        c.text_px(sx + sw + 8, y, label, TEXT_PX, TEXT_RGB);
        y += line_h;
    }
    // Scale bar: one metre.
    y += line_h / 2;
    let metre_px = c.pixels_per_m().round().clamp(1.0, (panel_w - 60) as f64) as i64;
    c.rect_px(x0 + 10, y + 2, metre_px, 4, TEXT_RGB);
    c.rect_px(x0 + 10, y - 2, 2, 12, TEXT_RGB);
    c.rect_px(x0 + 8 + metre_px, y - 2, 2, 12, TEXT_RGB);
    c.text_px(x0 + 16 + metre_px, y - 3, "1 m", TEXT_PX, TEXT_RGB);
}

/// Draws the agent's maps at the end of the run, with its trajectory and questions, and a
/// legend headed by `title`.
pub fn draw_agent_maps(run: &AgentRun, title: &PictureTitle) -> Result<MapCanvas, PictureError> {
    draw_agent_maps_of(&run.agent, title)
}

/// [`draw_agent_maps`] of an agent that ran outside the built-in world (on a robot, on a
/// bag).
pub fn draw_agent_maps_of(
    agent: &SainAgent,
    title: &PictureTitle,
) -> Result<MapCanvas, PictureError> {
    let mut c = draw_agent_map_layers(agent)?;
    draw_legend(&mut c, title);
    Ok(c)
}

/// Draws the agent's maps as they are now (obstacles, value, rooms, corridors, graph,
/// trajectory, candidates, start, end and question markers), cropped to the explored area,
/// without a legend.
pub fn draw_agent_map_layers(agent: &SainAgent) -> Result<MapCanvas, PictureError> {
    let maps = agent.maps().ok_or(PictureError::NoMaps)?;
    let obstacles = &maps.obstacles;
    let geometry = obstacles.geometry();
    let (gw, gh) = (geometry.width_cells, geometry.height_cells);
    let trajectory = agent.trajectory_in_odom_m();
    let mut rect = obstacles
        .explored_rect()
        .ok_or(PictureError::NothingExplored)?;
    for p in trajectory {
        if let Some(cell) = geometry.cell_from_odom(*p) {
            rect = rect.union(&sain_core::CellRect::of_cell(cell));
        }
    }
    let window = geometry.window(&rect.expanded(MARGIN_CELLS, gw, gh))?;
    let scale = pixels_per_cell(window.width_cells, window.height_cells);
    let mut c = MapCanvas::scaled(window, scale);
    let px = f64::from(scale);

    // Base: obstacles, unknown, free space tinted by the value map.
    let value = &maps.value;
    let (lo, hi) = value_range(value.values(), value.confidences()).unwrap_or((0.0, 1.0));
    let span = if hi > lo { hi - lo } else { 1.0 };
    c.fill(|p| {
        let Some(cell) = geometry.cell_from_odom(p) else {
            return UNKNOWN_RGB;
        };
        let f = obstacles.flags_at(cell).unwrap_or(0);
        if f & cell_flags::OBSTACLE != 0 {
            return OBSTACLE_RGB;
        }
        if f & cell_flags::EXPLORED == 0 {
            return UNKNOWN_RGB;
        }
        if f & cell_flags::INFLATED != 0 {
            return INFLATED_RGB;
        }
        let vc = value.geometry().cell_from_odom(p);
        let t = match vc.and_then(|vc| Some((value.value(vc)?, value.confidence(vc)?))) {
            Some((v, conf)) if conf > 0.0 => f64::from((v - lo) / span),
            _ => 0.0,
        };
        mix(FREE_LOW_RGB, FREE_HIGH_RGB, t)
    });

    // Room boundaries: cells whose right or upper neighbour lies in another room.
    let rooms = &maps.rooms;
    draw_room_boundaries(&mut c, &window, |p| rooms.room_at(p).map(|id| id.0));

    // Corridors under everything that is a point.
    let corridor_half = (0.12 * c.pixels_per_m()).max(2.0);
    for h in maps.route.history_corridors() {
        c.polyline(
            &h.corridor.centreline_in_odom_m,
            corridor_half * 1.3,
            HISTORY_RGB,
            0.35,
        );
    }
    for s in maps.route.sessions() {
        let alpha = if s.is_completed() { 0.45 } else { 0.7 };
        c.polyline(
            &s.corridor.centreline_in_odom_m,
            corridor_half,
            ROUTE_RGB,
            alpha,
        );
    }

    // Graph.
    if let Some(g) = &maps.graph {
        let gg = g.geometry();
        for e in g.edges() {
            let points: Vec<DVec2> = e
                .cells
                .iter()
                .map(|cell| gg.odom_from_cell(*cell))
                .collect();
            c.polyline(&points, (px / 4.0).max(0.5), EDGE_RGB, 1.0);
        }
        for n in g.nodes() {
            match n.kind {
                NodeKind::Branch => c.disc(n.position_in_odom_m, (1.2 * px).max(3.0), BRANCH_RGB),
                NodeKind::Leaf => c.disc(n.position_in_odom_m, (0.8 * px).max(2.0), LEAF_RGB),
                NodeKind::Path => {}
            }
        }
    }

    // Room labels, moved apart where they would overlap.
    let mut texts: Vec<(String, Rgb)> = Vec::new();
    let mut wanted: Vec<LabelBox> = Vec::new();
    for r in rooms.rooms() {
        let Some((name, _)) = r.label.as_ref().and_then(|l| l.best()) else {
            continue;
        };
        let target = rooms.target_room() == Some(r.id);
        let (text, colour) = if target {
            (format!("{name} *"), TARGET_ROOM_TEXT_RGB)
        } else {
            (name.to_string(), ROOM_TEXT_RGB)
        };
        let (x, y) = c.pixel_point_of_odom(r.peak_in_odom_m);
        let (w, h) = sain_draw::font::text_size(&text, ROOM_TEXT_PX);
        wanted.push(LabelBox::centred(x, y, f64::from(w), f64::from(h)));
        texts.push((text, colour));
    }
    let placed = place_labels(&wanted, f64::from(c.width()), f64::from(c.height()), &[]);
    for ((text, colour), b) in texts.iter().zip(&placed) {
        let (x, y) = (b.x.round() as i64, b.y.round() as i64);
        // A light halo keeps the text readable over any map colour.
        c.canvas()
            .fill_rect(x - 2, y - 1, b.w as i64 + 4, b.h as i64 + 2, LABEL_HALO_RGB);
        c.text_px(x, y, text, ROOM_TEXT_PX, *colour);
    }

    // Trajectory, coloured by time.
    let n = trajectory.len();
    for (k, pair) in trajectory.windows(2).enumerate() {
        if let [a, b] = *pair {
            let t = if n > 2 {
                k as f64 / (n - 2) as f64
            } else {
                0.0
            };
            c.segment(a, b, (px / 3.0).max(1.0), time_colour(t), 1.0);
        }
    }

    // Object candidates: their points, then a bordered centroid with the id.
    if let Some(objects) = agent.objects() {
        for o in objects.candidates() {
            let colour = label_colour(o.label);
            for q in &o.points_in_odom_m {
                c.dot(q.truncate(), i64::from(scale / 3), colour);
            }
        }
        for o in objects.candidates() {
            let colour = label_colour(o.label);
            let centre = o.centroid_in_odom_m.truncate();
            let (x, y) = c.pixel_of_odom(centre);
            let r = 4;
            c.rect_px(x - r - 1, y - r - 1, 2 * r + 3, 2 * r + 3, BLACK);
            c.rect_px(x - r, y - r, 2 * r + 1, 2 * r + 1, colour);
            c.text_px(
                x + r + 3,
                y - r - 3,
                &o.id.0.to_string(),
                TEXT_PX - 2.0,
                BLACK,
            );
        }
    }

    // Start, end and question markers on top, fanned out where they would overlap.
    let mut markers: Vec<(DVec2, Rgb, &str, Rgb)> = Vec::new();
    if let Some(start) = trajectory.first() {
        markers.push((*start, WHITE, "S", BLACK));
    }
    if let Some(end) = trajectory.last() {
        markers.push((*end, BLACK, "E", WHITE));
    }
    for q in agent.questions() {
        let (fill, letter) = question_style(q.kind);
        markers.push((q.position_in_odom_m, fill, letter, BLACK));
    }
    let anchors: Vec<(i64, i64)> = markers.iter().map(|m| c.pixel_of_odom(m.0)).collect();
    for ((x, y), (_, fill, letter, ink)) in fan_out(&anchors, 2 * MARKER_HALF_PX + 3)
        .into_iter()
        .zip(&markers)
    {
        marker_px(&mut c, x, y, *fill, letter, *ink);
    }
    Ok(c)
}

/// Paints every cell of `window` whose room differs from its right or upper neighbour's
/// (both being in some room).
fn draw_room_boundaries(
    c: &mut MapCanvas,
    window: &GridGeometry,
    room_of: impl Fn(DVec2) -> Option<u32>,
) {
    let scale = i64::from(c.scale());
    let (w, h) = (window.width_cells, window.height_cells);
    for row in 0..h {
        for col in 0..w {
            let here = window.odom_from_cell(CellIndex::new(col, row));
            let Some(a) = room_of(here) else { continue };
            let differs = |nc: u32, nr: u32| {
                nc < w
                    && nr < h
                    && room_of(window.odom_from_cell(CellIndex::new(nc, nr)))
                        .is_some_and(|b| b != a)
            };
            if differs(col + 1, row) || differs(col, row + 1) {
                let x0 = i64::from(col) * scale;
                let y0 = i64::from(h - 1 - row) * scale;
                c.rect_px(x0, y0, scale, scale, ROOM_EDGE_RGB);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scale_aims_at_a_thousand_pixels() {
        assert_eq!(pixels_per_cell(250, 100), 4);
        assert_eq!(pixels_per_cell(10, 10), MAX_PIXELS_PER_CELL);
        assert_eq!(pixels_per_cell(3000, 10), 1);
        assert_eq!(pixels_per_cell(0, 0), MAX_PIXELS_PER_CELL);
        let side = 333 * pixels_per_cell(333, 20);
        assert!((900..=1000).contains(&side), "{side}");
    }

    #[test]
    fn time_colours_run_from_start_to_end() {
        assert_eq!(time_colour(0.0), TRAJ_START_RGB);
        assert_eq!(time_colour(1.0), TRAJ_END_RGB);
        assert_ne!(time_colour(0.5), TRAJ_START_RGB);
    }

    #[test]
    fn value_range_ignores_unseen_cells() {
        assert_eq!(
            value_range(&[5.0, 0.2, 0.8], &[0.0, 1.0, 0.5]),
            Some((0.2, 0.8))
        );
        assert_eq!(value_range(&[5.0], &[0.0]), None);
        assert_eq!(value_range(&[f32::NAN, 0.3], &[1.0, 1.0]), Some((0.3, 0.3)));
    }

    #[test]
    fn room_boundaries_lie_between_rooms_only() {
        let g = GridGeometry::new(0.05, DVec2::ZERO, 10, 4).expect("geometry");
        let mut c = MapCanvas::scaled(g, 2);
        // Room 1 left of x = 0.25 m, room 2 right of it; the top row is in no room.
        draw_room_boundaries(&mut c, &g, |p| {
            if p.y > 0.15 {
                None
            } else if p.x < 0.25 {
                Some(1)
            } else {
                Some(2)
            }
        });
        let img = c.to_image();
        let painted: Vec<(u32, u32)> = img
            .enumerate_pixels()
            .filter(|(_, _, p)| p.0 == ROOM_EDGE_RGB)
            .map(|(x, y, _)| (x, y))
            .collect();
        // Column 4 (the last of room 1), rows 0..3 (pixel rows 2..8), 2x2 pixels each.
        assert_eq!(painted.len(), 3 * 4, "{painted:?}");
        assert!(painted
            .iter()
            .all(|&(x, y)| (8..10).contains(&x) && (2..8).contains(&y)));
    }
}
