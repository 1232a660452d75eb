//! The PNG drawings of maps rebuilt from frames: obstacle map with frontiers and
//! trajectory, value map, graph, rooms and objects, one pixel per cell of the window.

use std::path::Path;

use glam::DVec2;
use sain_core::maps::obstacle::cell_flags;
use sain_core::{GridGeometry, NodeKind, ObstacleMap};
use sain_draw::colour::{heat, id_colour};

use super::{MapLayers, MapsFromFramesError};
use crate::report::pictures::MapCanvas;

fn base_colour(obstacles: &ObstacleMap, p: DVec2) -> [u8; 3] {
    let Some(cell) = obstacles.geometry().cell_from_odom(p) else {
        return [40, 40, 40];
    };
    let f = obstacles.flags_at(cell).unwrap_or(0);
    if f & cell_flags::OBSTACLE != 0 {
        [0, 0, 0]
    } else if f & cell_flags::EXPLORED == 0 {
        [40, 40, 40]
    } else if f & cell_flags::INFLATED != 0 {
        [150, 150, 150]
    } else {
        [225, 225, 225]
    }
}

fn save(canvas: &MapCanvas, path: &Path) -> Result<(), MapsFromFramesError> {
    canvas
        .save(path)
        .map_err(|source| MapsFromFramesError::Draw {
            path: path.to_path_buf(),
            source,
        })
}

/// Draws every map over the window `wg` into `out`: `obstacle.png`, `value.png`,
/// `graph.png`, `rooms.png` and `objects.png`.
pub(super) fn draw_all(
    out: &Path,
    maps: &MapLayers<'_>,
    wg: &GridGeometry,
    trajectory: &[DVec2],
) -> Result<(), MapsFromFramesError> {
    let obstacles = maps.obstacles;
    // Obstacle / explored / frontiers.
    let mut c = MapCanvas::new(*wg);
    c.fill(|p| base_colour(obstacles, p));
    for f in obstacles.frontiers() {
        for cell in &f.cells {
            c.dot(obstacles.geometry().odom_from_cell(*cell), 0, [220, 30, 30]);
        }
    }
    for p in trajectory {
        c.dot(*p, 1, [255, 160, 0]);
    }
    for f in obstacles.frontiers() {
        c.dot(f.waypoint_in_odom_m, 2, [30, 60, 230]);
    }
    save(&c, &out.join("obstacle.png"))?;

    // Value map: heat over seen cells, scaled to the observed range.
    let value = maps.value;
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for (v, conf) in value.values().iter().zip(value.confidences()) {
        if *conf > 0.0 {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
    }
    let span = if hi > lo { hi - lo } else { 1.0 };
    let mut c = MapCanvas::new(*wg);
    c.fill(|p| {
        let Some(cell) = value.geometry().cell_from_odom(p) else {
            return [40, 40, 40];
        };
        if obstacles.is_obstacle(cell) {
            return [0, 0, 0];
        }
        match (value.value(cell), value.confidence(cell)) {
            (Some(v), Some(conf)) if conf > 0.0 => heat((v - lo) / span),
            _ => [40, 40, 40],
        }
    });
    save(&c, &out.join("value.png"))?;

    // Graph: skeleton, edges, nodes.
    let mut c = MapCanvas::new(*wg);
    c.fill(|p| base_colour(obstacles, p));
    if let Some(g) = maps.graph {
        let sk = g.skeleton();
        for py in 0..c.height() {
            for px in 0..c.width() {
                let p = c.odom_of_pixel(px, py);
                if sk.at_odom(p) == Some(&true) {
                    c.set_pixel(px as i64, py as i64, [120, 120, 120]);
                }
            }
        }
        for e in g.edges() {
            for cell in &e.cells {
                c.dot(g.geometry().odom_from_cell(*cell), 0, [40, 90, 220]);
            }
        }
        for n in g.nodes() {
            let colour = match n.kind {
                NodeKind::Leaf => [20, 170, 40],
                NodeKind::Branch => [220, 20, 20],
                NodeKind::Path => [250, 160, 0],
            };
            c.dot(n.position_in_odom_m, 2, colour);
        }
    }
    save(&c, &out.join("graph.png"))?;

    // Rooms.
    let rooms = maps.rooms;
    let mut c = MapCanvas::new(*wg);
    c.fill(|p| match rooms.room_at(p) {
        Some(id) => id_colour(id.0),
        None => base_colour(obstacles, p).map(|v| v / 3),
    });
    for r in rooms.rooms() {
        c.dot(r.peak_in_odom_m, 2, [255, 255, 255]);
    }
    save(&c, &out.join("rooms.png"))?;

    // Objects: points top-down over the obstacle map.
    let mut c = MapCanvas::new(*wg);
    c.fill(|p| base_colour(obstacles, p));
    for o in maps.objects.candidates() {
        let colour = id_colour(o.id.0);
        for q in &o.points_in_odom_m {
            c.dot(q.truncate(), 0, colour);
        }
        c.dot(o.centroid_in_odom_m.truncate(), 2, [255, 0, 255]);
    }
    save(&c, &out.join("objects.png"))
}
