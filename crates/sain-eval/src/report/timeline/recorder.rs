//! Turns the agent's state after each step into timeline entities.

use std::collections::HashMap;
use std::hash::{Hash, Hasher};

use glam::DVec2;
use sain_core::agent::trace::AnswerEffect;
use sain_core::agent::{AgentMaps, Phase, SainAgent, StepTrace};
use sain_core::maps::obstacle::cell_flags::{EXPLORED, FRONTIER, INFLATED, OBSTACLE};
use sain_core::{CellIndex, CellRect, GridGeometry, NodeKind};
use sain_draw::Rgb;
use sain_models::CandidateLabel;
use sain_types::Action;

use super::{GridWindow, TimelineError, TimelineItem, TimelineSink, TimelineStep};
use crate::report::pictures::{label_colour, question_style};
use crate::run::agent_run::StepView;

/// Every entity [`StepRecorder`] logs, with what it holds.
pub const ENTITIES: &[(&str, &str)] = &[
    (
        "camera/rgb",
        "the RGB frame the agent stepped on (logged when the frame changes)",
    ),
    ("camera/depth", "its depth frame"),
    (
        "camera/detections",
        "the detector's boxes of this frame: score, gate entropy (nats) and verdict, candidate",
    ),
    (
        "map/obstacles",
        "unknown / free / inflated / obstacle / frontier cells of the obstacle map",
    ),
    ("map/value", "the value map V (cells never seen: none)"),
    ("map/rooms", "the room map R: one class per room"),
    (
        "map/rooms/labels",
        "each room's best label and probability (* target room)",
    ),
    ("map/graph/edges", "the graph map G's edges"),
    (
        "map/graph/nodes",
        "its branch (orange) and leaf (blue) nodes",
    ),
    (
        "map/objects",
        "the object map's candidate points, coloured by label",
    ),
    (
        "map/objects/centroids",
        "each candidate's id, category and label",
    ),
    (
        "map/frontiers",
        "every frontier's waypoint with s = s_val x m_route x m_hist x m_room",
    ),
    ("map/goal", "the goal steered to (frontier or candidate)"),
    ("map/corridors/route", "the route sessions' corridors C*"),
    ("map/corridors/history", "the history corridors C-bar"),
    ("map/route_mask", "the route bonus M_route over its window"),
    ("map/history", "the history field H_t over its window"),
    ("map/trajectory", "the path so far"),
    ("map/agent", "the agent's position"),
    ("map/questions", "where each question was asked (I, R, D)"),
    (
        "dialogue",
        "questions, answers and what each answer changed",
    ),
    (
        "agent/status",
        "step, phase, action, goal and its factors, model errors",
    ),
    ("agent/frontiers", "number of frontiers"),
    ("agent/questions", "questions asked so far"),
    ("agent/candidates", "object candidates"),
    ("agent/goal_score", "s of the chosen frontier"),
];

/// Cells around the explored area kept in the map windows.
const MARGIN_CELLS: u32 = 10;

const UNKNOWN: u16 = 0;
const FREE: u16 = 1;
const INFLATED_CLASS: u16 = 2;
const OBSTACLE_CLASS: u16 = 3;
const FRONTIER_CLASS: u16 = 4;

const ACCEPTED_RGB: Rgb = [0, 200, 80];
const REFUSED_RGB: Rgb = [230, 40, 40];
const UNGATED_RGB: Rgb = [240, 200, 0];
const EDGE_RGB: Rgb = [120, 120, 120];
const BRANCH_RGB: Rgb = [255, 140, 0];
const LEAF_RGB: Rgb = [40, 110, 255];
const ROUTE_RGB: Rgb = [0, 200, 230];
const HISTORY_RGB: Rgb = [200, 0, 200];
const TRAJECTORY_RGB: Rgb = [255, 60, 60];
const AGENT_RGB: Rgb = [255, 255, 255];
const GOAL_RGB: Rgb = [255, 0, 255];
const LOW_SCORE_RGB: Rgb = [90, 60, 170];
const HIGH_SCORE_RGB: Rgb = [255, 40, 200];

/// Records the agent's state after each step on a [`TimelineSink`].
///
/// Grids are logged only when they change (a viewer shows the last one logged), the camera
/// frames only when the frame changes (a question does not move the camera).
#[derive(Debug, Default)]
pub struct StepRecorder {
    agent_steps: u32,
    last_frame: Option<u64>,
    fingerprints: HashMap<&'static str, u64>,
    shown: HashMap<&'static str, bool>,
}

impl StepRecorder {
    /// A recorder before the first step.
    pub fn new() -> Self {
        Self::default()
    }

    /// Agent steps recorded so far.
    pub fn steps(&self) -> u32 {
        self.agent_steps
    }

    /// Records one step.
    pub fn record(
        &mut self,
        sink: &mut dyn TimelineSink,
        view: &StepView,
    ) -> Result<(), TimelineError> {
        if self.agent_steps == 0 {
            sink.log("map/obstacles", obstacle_classes())?;
        }
        sink.set_step(TimelineStep {
            agent_step: self.agent_steps,
            counted_step: view.trace.step_index,
        });
        self.record_camera(sink, view)?;
        if let Some(maps) = view.agent.maps() {
            self.record_maps(sink, view.agent, maps, view.trace)?;
        }
        record_dialogue(sink, view)?;
        sink.log("agent/status", TimelineItem::Document(status(view)))?;
        sink.log(
            "agent/frontiers",
            TimelineItem::Scalar(view.trace.frontier_count as f64),
        )?;
        sink.log(
            "agent/questions",
            TimelineItem::Scalar(view.agent.questions().len() as f64),
        )?;
        let candidates = view.agent.objects().map_or(0, |o| o.candidates().len());
        sink.log("agent/candidates", TimelineItem::Scalar(candidates as f64))?;
        if let Some(s) = view.trace.goal.and_then(|g| g.score) {
            sink.log("agent/goal_score", TimelineItem::Scalar(s))?;
        }
        self.agent_steps += 1;
        Ok(())
    }

    fn record_camera(
        &mut self,
        sink: &mut dyn TimelineSink,
        view: &StepView,
    ) -> Result<(), TimelineError> {
        let obs = view.observation;
        if self.last_frame != Some(obs.frame_id) {
            self.last_frame = Some(obs.frame_id);
            sink.log("camera/rgb", TimelineItem::Image(obs.rgb.clone()))?;
            sink.log("camera/depth", TimelineItem::Depth(obs.depth_m.clone()))?;
        }
        let proposals = &view.trace.proposals;
        let boxed: Vec<_> = proposals
            .iter()
            .filter_map(|p| p.box_px.map(|b| (p, b)))
            .collect();
        if boxed.is_empty() {
            return self.clear_if_shown(sink, "camera/detections");
        }
        let mut boxes_px = Vec::new();
        let mut labels = Vec::new();
        let mut colours = Vec::new();
        for (p, b) in boxed {
            boxes_px.push([b.u_min_px, b.v_min_px, b.u_max_px, b.v_max_px]);
            let verdict = match p.gate_accepted {
                Some(true) => "accepted",
                Some(false) => "refused",
                None => "no gate",
            };
            let mut label = format!("{:.2}", p.score);
            if let Some(h) = p.entropy_nats {
                label += &format!(" | H {h:.2} nats");
            }
            label += &format!(" | {verdict}");
            if let Some(c) = p.candidate {
                label += &format!(" | #{}", c.0);
            }
            labels.push(label);
            colours.push(match p.gate_accepted {
                Some(true) => ACCEPTED_RGB,
                Some(false) => REFUSED_RGB,
                None => UNGATED_RGB,
            });
        }
        self.shown.insert("camera/detections", true);
        sink.log(
            "camera/detections",
            TimelineItem::Boxes {
                boxes_px,
                labels,
                colours,
            },
        )
    }

    /// Records every map layer, in the order of [`ENTITIES`].
    fn record_maps(
        &mut self,
        sink: &mut dyn TimelineSink,
        agent: &SainAgent,
        maps: &AgentMaps,
        trace: &StepTrace,
    ) -> Result<(), TimelineError> {
        let Some(layers) = MapLayers::new(agent, maps, trace) else {
            return Ok(());
        };
        self.record_obstacles(sink, &layers)?;
        self.record_value(sink, &layers)?;
        self.record_rooms(sink, &layers)?;
        self.record_graph(sink, &layers)?;
        self.record_objects(sink, &layers)?;
        record_frontiers(sink, &layers)?;
        self.record_goal(sink, &layers)?;
        self.record_corridors(sink, &layers)?;
        self.record_route_mask(sink, &layers)?;
        self.record_history(sink, &layers)?;
        record_trajectory(sink, &layers)?;
        record_agent(sink, &layers)?;
        self.record_questions(sink, &layers)
    }

    /// Obstacles, explored cells and frontier cells.
    fn record_obstacles(
        &mut self,
        sink: &mut dyn TimelineSink,
        layers: &MapLayers<'_>,
    ) -> Result<(), TimelineError> {
        let obstacles = &layers.maps.obstacles;
        let classes = grid_of(&layers.window, |cell| {
            let f = obstacles.flags_at(cell).unwrap_or(0);
            if f & OBSTACLE != 0 {
                OBSTACLE_CLASS
            } else if f & FRONTIER != 0 {
                FRONTIER_CLASS
            } else if f & INFLATED != 0 && f & EXPLORED != 0 {
                INFLATED_CLASS
            } else if f & EXPLORED != 0 {
                FREE
            } else {
                UNKNOWN
            }
        });
        self.log_grid(
            sink,
            "map/obstacles",
            TimelineItem::ClassGrid {
                window: layers.window,
                classes,
            },
        )
    }

    /// The value map: none where never seen.
    fn record_value(
        &mut self,
        sink: &mut dyn TimelineSink,
        layers: &MapLayers<'_>,
    ) -> Result<(), TimelineError> {
        let (value, geometry) = (&layers.maps.value, &layers.geometry);
        let values = grid_of(&layers.window, |cell| {
            let p = geometry.odom_from_cell(cell);
            value
                .geometry()
                .cell_from_odom(p)
                .and_then(|c| Some((value.value(c)?, value.confidence(c)?)))
                .filter(|(_, conf)| *conf > 0.0)
                .map_or(f32::NAN, |(v, _)| v)
        });
        let range = finite_range(&values).unwrap_or([0.0, 1.0]);
        self.log_grid(
            sink,
            "map/value",
            TimelineItem::FieldGrid {
                window: layers.window,
                values,
                range,
            },
        )
    }

    /// The room map, and (when the rooms changed) its classes and labels.
    fn record_rooms(
        &mut self,
        sink: &mut dyn TimelineSink,
        layers: &MapLayers<'_>,
    ) -> Result<(), TimelineError> {
        let (rooms, geometry) = (&layers.maps.rooms, &layers.geometry);
        let room_ids = grid_of(&layers.window, |cell| {
            rooms
                .room_at(geometry.odom_from_cell(cell))
                .map_or(0, |id| u16::try_from(id.0).unwrap_or(u16::MAX))
        });
        if self.changed("map/rooms/classes", &rooms_fingerprint(layers.maps)) {
            let mut classes = vec![(0u16, "no room".to_string(), [0, 0, 0])];
            for r in rooms.rooms() {
                let name = r
                    .label
                    .as_ref()
                    .and_then(|l| l.best())
                    .map_or("unlabelled".to_string(), |(n, _)| n.to_string());
                let id = u16::try_from(r.id.0).unwrap_or(u16::MAX);
                classes.push((id, format!("room {id}: {name}"), room_colour(id)));
            }
            sink.log("map/rooms", TimelineItem::Classes(classes))?;
            let mut positions_px = Vec::new();
            let mut labels = Vec::new();
            for r in rooms.rooms() {
                if let Some((name, p)) = r.label.as_ref().and_then(|l| l.best()) {
                    let star = if rooms.target_room() == Some(r.id) {
                        " *"
                    } else {
                        ""
                    };
                    positions_px.push(layers.px(r.peak_in_odom_m));
                    labels.push(format!("{name} {p:.2}{star}"));
                }
            }
            let colours = vec![[30, 30, 30]; positions_px.len()];
            sink.log(
                "map/rooms/labels",
                TimelineItem::Points {
                    positions_px,
                    colours,
                    labels,
                    radius_px: 0.5,
                },
            )?;
        }
        self.log_grid(
            sink,
            "map/rooms",
            TimelineItem::ClassGrid {
                window: layers.window,
                classes: room_ids,
            },
        )
    }

    /// The graph map's edges and its branch and leaf nodes (once there is a graph).
    fn record_graph(
        &mut self,
        sink: &mut dyn TimelineSink,
        layers: &MapLayers<'_>,
    ) -> Result<(), TimelineError> {
        let Some(g) = &layers.maps.graph else {
            return Ok(());
        };
        let gg = g.geometry();
        let strips: Vec<Vec<[f32; 2]>> = g
            .edges()
            .iter()
            .map(|e| {
                e.cells
                    .iter()
                    .map(|c| layers.px(gg.odom_from_cell(*c)))
                    .collect()
            })
            .collect();
        let colours = vec![EDGE_RGB; strips.len()];
        self.log_grid(
            sink,
            "map/graph/edges",
            TimelineItem::Strips {
                strips,
                colours,
                labels: Vec::new(),
                radius_px: 0.3,
            },
        )?;
        let nodes: Vec<_> = g
            .nodes()
            .iter()
            .filter(|n| n.kind != NodeKind::Path)
            .collect();
        let item = TimelineItem::Points {
            positions_px: nodes
                .iter()
                .map(|n| layers.px(n.position_in_odom_m))
                .collect(),
            colours: nodes
                .iter()
                .map(|n| match n.kind {
                    NodeKind::Branch => BRANCH_RGB,
                    _ => LEAF_RGB,
                })
                .collect(),
            labels: Vec::new(),
            radius_px: 1.2,
        };
        self.log_grid(sink, "map/graph/nodes", item)
    }

    /// The object map's candidate points and centroids, coloured by label.
    fn record_objects(
        &mut self,
        sink: &mut dyn TimelineSink,
        layers: &MapLayers<'_>,
    ) -> Result<(), TimelineError> {
        let Some(objects) = layers.agent.objects() else {
            return Ok(());
        };
        let mut positions_px = Vec::new();
        let mut colours = Vec::new();
        for o in objects.candidates() {
            for q in &o.points_in_odom_m {
                positions_px.push(layers.px(q.truncate()));
                colours.push(label_colour(o.label));
            }
        }
        let item = TimelineItem::Points {
            positions_px,
            colours,
            labels: Vec::new(),
            radius_px: 0.4,
        };
        self.log_grid(sink, "map/objects", item)?;
        let c = objects.candidates();
        let item = TimelineItem::Points {
            positions_px: c
                .iter()
                .map(|o| layers.px(o.centroid_in_odom_m.truncate()))
                .collect(),
            colours: c.iter().map(|o| label_colour(o.label)).collect(),
            labels: c
                .iter()
                .map(|o| format!("#{} {} {}", o.id.0, o.category, label_name(o.label)))
                .collect(),
            radius_px: 1.5,
        };
        self.log_grid(sink, "map/objects/centroids", item)
    }

    /// The goal steered to, cleared when there is none.
    fn record_goal(
        &mut self,
        sink: &mut dyn TimelineSink,
        layers: &MapLayers<'_>,
    ) -> Result<(), TimelineError> {
        let Some(goal) = layers.trace.goal else {
            return self.clear_if_shown(sink, "map/goal");
        };
        let label = match (goal.candidate, goal.score) {
            (Some(c), _) => format!("goal: candidate #{}", c.0),
            (None, Some(s)) => format!("goal: frontier, s {s:.3}"),
            (None, None) => "goal".to_string(),
        };
        self.shown.insert("map/goal", true);
        sink.log(
            "map/goal",
            TimelineItem::Points {
                positions_px: vec![layers.px(goal.point_in_odom_m)],
                colours: vec![GOAL_RGB],
                labels: vec![label],
                radius_px: 3.0,
            },
        )
    }

    /// The route sessions' corridors C* and the history corridors C-bar.
    fn record_corridors(
        &mut self,
        sink: &mut dyn TimelineSink,
        layers: &MapLayers<'_>,
    ) -> Result<(), TimelineError> {
        let route_memory = &layers.maps.route;
        let route: Vec<_> = route_memory
            .sessions()
            .iter()
            .map(|s| {
                let state = if s.is_completed() { "done" } else { "active" };
                let label = format!("route session {} ({state})", s.id.0);
                (s.corridor.centreline_in_odom_m.as_slice(), label)
            })
            .collect();
        let item = corridor_strips(&layers.geometry, &route, ROUTE_RGB, 1.0);
        self.log_grid(sink, "map/corridors/route", item)?;
        let history: Vec<_> = route_memory
            .history_corridors()
            .iter()
            .map(|h| {
                let label = format!("history of session {}", h.session.0);
                (h.corridor.centreline_in_odom_m.as_slice(), label)
            })
            .collect();
        let item = corridor_strips(&layers.geometry, &history, HISTORY_RGB, 1.3);
        self.log_grid(sink, "map/corridors/history", item)
    }

    /// The route bonus M_route over its window, cleared without a corridor.
    fn record_route_mask(
        &mut self,
        sink: &mut dyn TimelineSink,
        layers: &MapLayers<'_>,
    ) -> Result<(), TimelineError> {
        let mask = &layers.maps.route_mask;
        if !mask.has_corridor() {
            return self.clear_grid_if_shown(sink, "map/route_mask");
        }
        let item = field_over(
            &layers.window,
            &layers.geometry,
            mask.geometry(),
            mask.window(),
            |c| mask.value_at_cell(c),
        );
        self.log_grid(sink, "map/route_mask", item)
    }

    /// The history field H_t over its window, cleared while it is empty.
    fn record_history(
        &mut self,
        sink: &mut dyn TimelineSink,
        layers: &MapLayers<'_>,
    ) -> Result<(), TimelineError> {
        let field = &layers.maps.history;
        if field.is_empty() {
            return self.clear_grid_if_shown(sink, "map/history");
        }
        let item = field_over(
            &layers.window,
            &layers.geometry,
            field.geometry(),
            field.window(),
            |c| field.value_at_cell(c),
        );
        self.log_grid(sink, "map/history", item)
    }

    /// Where each question was asked.
    fn record_questions(
        &mut self,
        sink: &mut dyn TimelineSink,
        layers: &MapLayers<'_>,
    ) -> Result<(), TimelineError> {
        let questions = layers.agent.questions();
        let item = TimelineItem::Points {
            positions_px: questions
                .iter()
                .map(|q| layers.px(q.position_in_odom_m))
                .collect(),
            colours: questions.iter().map(|q| question_style(q.kind).0).collect(),
            labels: questions
                .iter()
                .map(|q| question_style(q.kind).1.to_string())
                .collect(),
            radius_px: 2.0,
        };
        self.log_grid(sink, "map/questions", item)
    }

    /// Logs a slow-changing item only when it differs from the last one of its entity.
    fn log_grid(
        &mut self,
        sink: &mut dyn TimelineSink,
        entity: &'static str,
        item: TimelineItem,
    ) -> Result<(), TimelineError> {
        if self.changed(entity, &item_fingerprint(&item)) {
            self.shown.insert(entity, true);
            sink.log(entity, item)?;
        }
        Ok(())
    }

    /// Whether `fingerprint` differs from the last one seen for `key` (remembering it).
    fn changed(&mut self, key: &'static str, fingerprint: &u64) -> bool {
        self.fingerprints.insert(key, *fingerprint) != Some(*fingerprint)
    }

    fn clear_if_shown(
        &mut self,
        sink: &mut dyn TimelineSink,
        entity: &'static str,
    ) -> Result<(), TimelineError> {
        if self.shown.insert(entity, false) == Some(true) {
            sink.log(entity, TimelineItem::Clear)?;
        }
        Ok(())
    }

    fn clear_grid_if_shown(
        &mut self,
        sink: &mut dyn TimelineSink,
        entity: &'static str,
    ) -> Result<(), TimelineError> {
        self.fingerprints.remove(entity);
        self.clear_if_shown(sink, entity)
    }
}

/// What the map layers of one step are drawn from, and the part of the map they cover.
struct MapLayers<'a> {
    agent: &'a SainAgent,
    maps: &'a AgentMaps,
    trace: &'a StepTrace,
    /// The obstacle map's grid, which every layer's pixels refer to.
    geometry: GridGeometry,
    /// The explored area and the trajectory, grown by [`MARGIN_CELLS`].
    window: GridWindow,
}

impl<'a> MapLayers<'a> {
    /// The layers of a step, or `None` while nothing is explored and the agent has not moved.
    fn new(agent: &'a SainAgent, maps: &'a AgentMaps, trace: &'a StepTrace) -> Option<Self> {
        let geometry = *maps.obstacles.geometry();
        let (gw, gh) = (geometry.width_cells, geometry.height_cells);
        let mut rect = maps.obstacles.explored_rect();
        for p in agent.trajectory_in_odom_m() {
            if let Some(cell) = geometry.cell_from_odom(*p) {
                let r = CellRect::of_cell(cell);
                rect = Some(rect.map_or(r, |a| a.union(&r)));
            }
        }
        let rect = rect?.expanded(MARGIN_CELLS, gw, gh);
        let window = GridWindow {
            x0: rect.x0,
            y0: rect.y0,
            x1: rect.x1,
            y1: rect.y1,
            grid_height: gh,
        };
        Some(Self {
            agent,
            maps,
            trace,
            geometry,
            window,
        })
    }

    /// An odometry point in map pixels.
    fn px(&self, point_in_odom_m: DVec2) -> [f32; 2] {
        map_px(&self.geometry, point_in_odom_m)
    }
}

/// Every frontier's waypoint with its score and factors.
fn record_frontiers(
    sink: &mut dyn TimelineSink,
    layers: &MapLayers<'_>,
) -> Result<(), TimelineError> {
    let scores = layers.agent.frontier_scores();
    let best = scores.iter().map(|s| s.score).fold(0.0f64, f64::max);
    let item = TimelineItem::Points {
        positions_px: scores
            .iter()
            .map(|s| layers.px(s.waypoint_in_odom_m))
            .collect(),
        colours: scores
            .iter()
            .map(|s| {
                let t = if best > 0.0 { s.score / best } else { 0.0 };
                sain_draw::colour::mix(LOW_SCORE_RGB, HIGH_SCORE_RGB, t)
            })
            .collect(),
        labels: scores
            .iter()
            .map(|s| {
                format!(
                    "s {:.3} = {:.3} x {:.2} x {:.2} x {:.2}",
                    s.score, s.s_val, s.m_route.value, s.m_hist.value, s.m_room.value
                )
            })
            .collect(),
        radius_px: 2.0,
    };
    sink.log("map/frontiers", item)
}

/// The path so far.
fn record_trajectory(
    sink: &mut dyn TimelineSink,
    layers: &MapLayers<'_>,
) -> Result<(), TimelineError> {
    let trajectory = layers.agent.trajectory_in_odom_m();
    sink.log(
        "map/trajectory",
        TimelineItem::Strips {
            strips: vec![trajectory.iter().map(|p| layers.px(*p)).collect()],
            colours: vec![TRAJECTORY_RGB],
            labels: Vec::new(),
            radius_px: 0.4,
        },
    )
}

/// The agent's position.
fn record_agent(sink: &mut dyn TimelineSink, layers: &MapLayers<'_>) -> Result<(), TimelineError> {
    let trace = layers.trace;
    sink.log(
        "map/agent",
        TimelineItem::Points {
            positions_px: vec![layers.px(trace.position_in_odom_m)],
            colours: vec![AGENT_RGB],
            labels: vec![format!("step {}", trace.step_index)],
            radius_px: 2.5,
        },
    )
}

/// An odometry point in map pixels of the grid (see the module docs of
/// [`crate::report::timeline`]).
pub fn map_px(geometry: &GridGeometry, point_in_odom_m: DVec2) -> [f32; 2] {
    let c = (point_in_odom_m - geometry.origin_in_odom_m) / geometry.resolution_m;
    [c.x as f32, (f64::from(geometry.height_cells) - c.y) as f32]
}

/// Corridor centrelines (odometry frame) with their labels, as strips of one colour.
fn corridor_strips(
    geometry: &GridGeometry,
    corridors: &[(&[DVec2], String)],
    colour: Rgb,
    radius_px: f32,
) -> TimelineItem {
    TimelineItem::Strips {
        strips: corridors
            .iter()
            .map(|(line, _)| line.iter().map(|p| map_px(geometry, *p)).collect())
            .collect(),
        colours: vec![colour; corridors.len()],
        labels: corridors.iter().map(|(_, l)| l.clone()).collect(),
        radius_px,
    }
}

/// The values of `cell_value` over a window, row-major from the top row.
fn grid_of<T>(window: &GridWindow, mut cell_value: impl FnMut(CellIndex) -> T) -> Vec<T> {
    let mut out = Vec::with_capacity(window.cell_count());
    for y in (window.y0..window.y1).rev() {
        for x in window.x0..window.x1 {
            out.push(cell_value(CellIndex::new(x, y)));
        }
    }
    out
}

/// A field of another grid (`field_geometry`, defined over `field_window`) resampled on
/// the obstacle grid's `window`: NaN outside the field's window.
fn field_over(
    window: &GridWindow,
    geometry: &GridGeometry,
    field_geometry: &GridGeometry,
    field_window: CellRect,
    value_at: impl Fn(CellIndex) -> f64,
) -> TimelineItem {
    let values = grid_of(window, |cell| {
        let p = geometry.odom_from_cell(cell);
        match field_geometry.cell_from_odom(p) {
            Some(c) if field_window.contains(c) => value_at(c) as f32,
            _ => f32::NAN,
        }
    });
    let range = finite_range(&values).unwrap_or([0.0, 1.0]);
    TimelineItem::FieldGrid {
        window: *window,
        values,
        range,
    }
}

/// The smallest and largest finite value, or `None` when there is none.
fn finite_range(values: &[f32]) -> Option<[f32; 2]> {
    let mut finite = values.iter().copied().filter(|v| v.is_finite());
    let first = finite.next()?;
    let (lo, hi) = finite.fold((first, first), |(lo, hi), v| (lo.min(v), hi.max(v)));
    Some(if hi > lo { [lo, hi] } else { [lo, lo + 1.0] })
}

fn obstacle_classes() -> TimelineItem {
    TimelineItem::Classes(vec![
        (UNKNOWN, "unknown".to_string(), [60, 60, 60]),
        (FREE, "free".to_string(), [235, 235, 225]),
        (INFLATED_CLASS, "inflated".to_string(), [170, 170, 170]),
        (OBSTACLE_CLASS, "obstacle".to_string(), [20, 20, 20]),
        (FRONTIER_CLASS, "frontier".to_string(), [255, 40, 200]),
    ])
}

/// A distinct colour per room id (golden-angle hues).
fn room_colour(id: u16) -> Rgb {
    let h = (f64::from(id) * 137.508).rem_euclid(360.0) / 60.0;
    let x = 1.0 - (h.rem_euclid(2.0) - 1.0).abs();
    let (r, g, b) = match h as u32 {
        0 => (1.0, x, 0.0),
        1 => (x, 1.0, 0.0),
        2 => (0.0, 1.0, x),
        3 => (0.0, x, 1.0),
        4 => (x, 0.0, 1.0),
        _ => (1.0, 0.0, x),
    };
    let channel = |v: f64| (90.0 + 140.0 * v) as u8;
    [channel(r), channel(g), channel(b)]
}

fn rooms_fingerprint(maps: &AgentMaps) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    for r in maps.rooms.rooms() {
        r.id.0.hash(&mut h);
        r.peak_in_odom_m.x.to_bits().hash(&mut h);
        r.peak_in_odom_m.y.to_bits().hash(&mut h);
        if let Some((name, p)) = r.label.as_ref().and_then(|l| l.best()) {
            name.hash(&mut h);
            p.to_bits().hash(&mut h);
        }
    }
    maps.rooms.target_room().map(|id| id.0).hash(&mut h);
    h.finish()
}

/// A hash of an item's content (deterministic: the hasher has fixed keys).
fn item_fingerprint(item: &TimelineItem) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    let floats = |h: &mut std::collections::hash_map::DefaultHasher, v: &[f32]| {
        for x in v {
            x.to_bits().hash(h);
        }
    };
    match item {
        TimelineItem::ClassGrid { window, classes } => {
            (window.x0, window.y0, window.x1, window.y1).hash(&mut h);
            classes.hash(&mut h);
        }
        TimelineItem::FieldGrid { window, values, .. } => {
            (window.x0, window.y0, window.x1, window.y1).hash(&mut h);
            floats(&mut h, values);
        }
        TimelineItem::Points {
            positions_px,
            colours,
            labels,
            ..
        } => {
            floats(&mut h, &positions_px.concat());
            colours.hash(&mut h);
            labels.hash(&mut h);
        }
        TimelineItem::Strips {
            strips,
            colours,
            labels,
            ..
        } => {
            for s in strips {
                floats(&mut h, &s.concat());
                s.len().hash(&mut h);
            }
            colours.hash(&mut h);
            labels.hash(&mut h);
        }
        other => format!("{other:?}").hash(&mut h),
    }
    h.finish()
}

fn record_dialogue(sink: &mut dyn TimelineSink, view: &StepView) -> Result<(), TimelineError> {
    let trace = view.trace;
    if let Some(effect) = &trace.answer_effect {
        sink.log(
            "dialogue",
            TimelineItem::Text(format!("  -> {}", effect_text(effect))),
        )?;
    }
    if let Some(q) = &trace.question {
        sink.log(
            "dialogue",
            TimelineItem::Text(format!("Q ({}): {}", q.kind.name(), q.text)),
        )?;
        if let Some(turn) = view.log.dialogue.last().filter(|t| t.question == q.text) {
            let mut line = format!("A: {}", turn.answer);
            if let Some(why) = &turn.fallback {
                line += &format!(" [rules answered: {why}]");
            }
            sink.log("dialogue", TimelineItem::Text(line))?;
        }
    }
    Ok(())
}

fn effect_text(effect: &AnswerEffect) -> String {
    match effect {
        AnswerEffect::Facts { facts } => format!("target facts: {facts}"),
        AnswerEffect::Route {
            path_id,
            reason,
            corridor_length_m,
        } => {
            let path = path_id.map_or("the stated heading".to_string(), |p| format!("path {p}"));
            format!("route grounded to {path}: corridor {corridor_length_m:.1} m ({reason})")
        }
        AnswerEffect::RouteUngrounded { reason } => format!("route not grounded: {reason}"),
        AnswerEffect::Label { candidate, label } => {
            format!("candidate #{} is now {}", candidate.0, label_name(*label))
        }
    }
}

fn label_name(label: CandidateLabel) -> &'static str {
    match label {
        CandidateLabel::Unverified => "unverified",
        CandidateLabel::Pending => "pending",
        CandidateLabel::Confirmed => "confirmed",
        CandidateLabel::Rejected => "rejected",
    }
}

fn action_text(action: &Action) -> String {
    match action {
        Action::Stop => "stop".to_string(),
        Action::Forward => "forward".to_string(),
        Action::TurnLeft => "turn left".to_string(),
        Action::TurnRight => "turn right".to_string(),
        Action::Ask { question } => format!("ask \"{question}\""),
    }
}

fn phase_name(phase: Phase) -> &'static str {
    match phase {
        Phase::Spin => "spin",
        Phase::Ask => "ask",
        Phase::Explore => "explore",
        Phase::VerifyPending => "verify pending",
        Phase::Approach => "approach",
        Phase::Recover => "recover",
        Phase::Fallback => "fallback",
        Phase::Stop => "stop",
    }
}

/// The step's status as markdown.
fn status(view: &StepView) -> String {
    let t = view.trace;
    let mut s = format!(
        "**Step {}** (counted), phase **{}**, action **{}**\n\n",
        t.step_index,
        phase_name(t.phase),
        action_text(&t.action)
    );
    match t.goal {
        Some(g) => {
            if let Some(c) = g.candidate {
                s += &format!("Goal: candidate #{}\n\n", c.0);
            } else if let (Some(score), Some([v, r, h, m])) = (g.score, g.factors) {
                s += &format!(
                    "Goal: frontier, s = {score:.3} = s_val {v:.3} x m_route {r:.2} x m_hist \
                     {h:.2} x m_room {m:.2}\n\n"
                );
            } else {
                s += "Goal: a point\n\n";
            }
        }
        None => s += "Goal: none\n\n",
    }
    s += &format!("Frontiers: {}\n\n", t.frontier_count);
    for v in &t.verifications {
        let sim = v.similarity.map_or("-".to_string(), |x| format!("{x:.2}"));
        s += &format!(
            "Verified #{}: similarity {sim}, {} ({})\n\n",
            v.candidate.0,
            label_name(v.label),
            v.reason
        );
    }
    for e in &t.model_errors {
        s += &format!("Model error: {e}\n\n");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::timeline::{LoggedItem, MemorySink};
    use crate::run::agent_run::{run_variant_watched, RunOptions};
    use crate::run::eval_set::EvalSet;
    use sain_sim::world::WorldConfig;

    fn record_episode(index: usize) -> (MemorySink, u32, u32) {
        let episodes = EvalSet::Ci.generate().unwrap();
        let mut sink = MemorySink::new();
        let mut recorder = StepRecorder::new();
        let mut failed = None;
        let run = run_variant_watched(
            &episodes[index],
            "sain-d",
            &WorldConfig::default(),
            &RunOptions::default(),
            &mut |view| {
                if failed.is_none() {
                    failed = recorder.record(&mut sink, view).err();
                }
            },
        )
        .unwrap();
        assert!(failed.is_none(), "{failed:?}");
        let steps = run.log.trajectory.len() as u32 - 1;
        (sink, steps, run.log.dialogue.len() as u32)
    }

    fn step_of(item: &LoggedItem) -> u32 {
        item.step.unwrap().agent_step
    }

    /// Parses "s 0.412 = 0.620 x 1.30 x 0.80 x 1.00".
    fn factors(label: &str) -> [f64; 5] {
        let numbers: Vec<f64> = label
            .split([' ', '=', 'x', 's'])
            .filter_map(|t| t.parse().ok())
            .collect();
        numbers.try_into().unwrap()
    }

    #[test]
    fn every_step_of_an_episode_is_on_the_timeline_with_its_layers() {
        let (sink, steps, questions) = record_episode(0);
        let agent_steps: std::collections::BTreeSet<u32> = sink
            .items
            .iter()
            .filter_map(|i| i.step.map(|s| s.agent_step))
            .collect();
        // The maps show from the first step that saw a frame on (SAIN-D asks its first
        // question before it has integrated one).
        let first_map_step = sink.of("map/agent").map(step_of).min().unwrap();
        assert!(first_map_step <= 1, "maps first at step {first_map_step}");
        // One timeline step per agent step: every counted action and every question.
        assert_eq!(agent_steps.len() as u32, steps + questions);
        assert!(questions > 0);
        for entity in [
            "agent/status",
            "map/frontiers",
            "map/trajectory",
            "map/agent",
        ] {
            let logged: std::collections::BTreeSet<u32> = sink.of(entity).map(step_of).collect();
            let missing: Vec<_> = agent_steps
                .iter()
                .filter(|s| **s >= first_map_step || entity == "agent/status")
                .filter(|s| !logged.contains(s))
                .collect();
            assert!(
                missing.is_empty(),
                "{entity} missing at {missing:?} of {}",
                steps + questions
            );
        }
        // The obstacle classes are static, then the grid comes with the first map.
        let obstacles: Vec<_> = sink.of("map/obstacles").collect();
        assert!(obstacles[0].step.is_none());
        assert!(matches!(obstacles[0].item, TimelineItem::Classes(_)));
        assert_eq!(step_of(obstacles[1]), first_map_step);
        // Camera frames: one per rendered frame, so fewer than steps when questions were asked.
        let frames: Vec<_> = sink.of("camera/rgb").collect();
        assert!(frames.len() as u32 <= steps + 1 && frames.len() as u32 >= steps);
        match &frames[0].item {
            TimelineItem::Image(rgb) => assert_eq!((rgb.width_px(), rgb.height_px()), (640, 480)),
            other => panic!("{other:?}"),
        }
        // Slow layers are logged only when they change.
        let graphs = sink.of("map/graph/edges").count() as u32;
        assert!(
            graphs > 0 && graphs < steps / 2,
            "{graphs} graph logs in {steps} steps"
        );
        // Every frontier's label holds s and its four factors, and s is their product.
        let mut checked = 0;
        for item in sink.of("map/frontiers") {
            let TimelineItem::Points { labels, .. } = &item.item else {
                panic!("{:?}", item.item)
            };
            for label in labels {
                let [s, v, r, h, m] = factors(label);
                let product = v * r * h * m;
                assert!(
                    (s - product).abs() <= 0.002 + 0.02 * s,
                    "{label}: {product}"
                );
                checked += 1;
            }
        }
        assert!(checked > 50, "{checked} frontier labels");
        // The value map's values lie in the range it is shown over.
        for item in sink.of("map/value") {
            let TimelineItem::FieldGrid { values, range, .. } = &item.item else {
                panic!()
            };
            assert!(values
                .iter()
                .filter(|v| v.is_finite())
                .all(|v| *v >= range[0] && *v <= range[1]));
        }
        // Each question is followed by its answer in the same step, and the answer's
        // effect shows at a later step.
        let dialogue: Vec<(u32, String)> = sink
            .of("dialogue")
            .map(|i| match &i.item {
                TimelineItem::Text(t) => (step_of(i), t.clone()),
                other => panic!("{other:?}"),
            })
            .collect();
        let asked: Vec<_> = dialogue
            .iter()
            .filter(|(_, t)| t.starts_with("Q ("))
            .collect();
        assert_eq!(asked.len() as u32, questions, "{dialogue:?}");
        for (step, _) in &asked {
            assert!(dialogue
                .iter()
                .any(|(s, t)| s == step && t.starts_with("A: ")));
        }
        let first_question = asked[0].0;
        assert!(dialogue
            .iter()
            .any(|(s, t)| *s > first_question && t.starts_with("  -> ")));
    }

    #[test]
    fn detections_carry_their_gate_entropy_and_verdict() {
        let (sink, _, _) = record_episode(0);
        let labels: Vec<String> = sink
            .of("camera/detections")
            .filter_map(|i| match &i.item {
                TimelineItem::Boxes {
                    labels, boxes_px, ..
                } => {
                    assert!(boxes_px.iter().all(|b| b[0] <= b[2] && b[1] <= b[3]));
                    Some(labels.clone())
                }
                TimelineItem::Clear => None,
                other => panic!("{other:?}"),
            })
            .flatten()
            .collect();
        assert!(!labels.is_empty());
        assert!(
            labels
                .iter()
                .all(|l| l.contains(" | H ") && l.contains("nats")),
            "{labels:?}"
        );
        assert!(labels.iter().any(|l| l.contains("accepted")), "{labels:?}");
    }

    #[test]
    fn map_pixels_put_the_grid_top_row_at_zero() {
        let g = GridGeometry::new(0.1, DVec2::new(-1.0, -2.0), 20, 40).unwrap();
        assert_eq!(map_px(&g, DVec2::new(-1.0, 2.0)), [0.0, 0.0]);
        assert_eq!(map_px(&g, DVec2::new(0.0, -2.0)), [10.0, 40.0]);
        let w = GridWindow {
            x0: 2,
            y0: 3,
            x1: 4,
            y1: 5,
            grid_height: 40,
        };
        let cells = grid_of(&w, |c| (c.x, c.y));
        assert_eq!(cells, vec![(2, 4), (3, 4), (2, 3), (3, 3)], "top row first");
    }
}
