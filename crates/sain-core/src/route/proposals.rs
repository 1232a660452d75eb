//! Path proposals: a bounded depth-first search over the graph map from the agent's nearest
//! node, emitting a path at every informative event.
//!
//! The search runs once per outgoing edge of the start node (an outgoing **branch**), so that
//! every branch gets its own proposals even when the emission cap is reached. Along a branch
//! it follows simple paths (no node twice) and emits the path so far when it reaches
//! - a **leaf** node (a dead end of explored space; the path stops there),
//! - a **branch** node (a junction; the search goes on through it),
//! - a node where the next edge turns by at least the significant-turn angle (a corner; the
//!   search goes on around it),
//! - the **length limit** or the **depth limit** (the path stops there),
//! - a node whose every neighbour is already on the path (a closed loop).
//!
//! Each proposal carries its node sequence, its polyline in the odometry frame (the node
//! positions joined by the skeleton cells of the edges), its metric length (sum of the edge
//! lengths), its significant turns with signed angles (CCW positive) and its first branch.

use glam::DVec2;
use serde::{Deserialize, Serialize};

use super::polyline::end_heading_rad;
use super::turns::significant_turns;
use super::{RouteConfig, RouteError};
use crate::maps::{GraphEdge, NodeId, NodeKind, TopologicalGraph};

/// Id of a proposal within one grounding: its index in the proposal list.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct PathId(pub u32);

/// An outgoing branch of the start node: the index of its first edge in
/// [`TopologicalGraph::edges`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct BranchId(pub u32);

/// The informative event at which a proposal ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PathEnd {
    /// At a leaf node (a dead end of the explored space).
    Leaf,
    /// At a branch node (a junction).
    Branch,
    /// At a node where the way on turns significantly (a corner).
    SignificantTurn,
    /// The path reached the length limit.
    LengthLimit,
    /// The path reached the depth limit (edge count).
    DepthLimit,
    /// Every neighbour of the last node is already on the path (a closed loop).
    Revisit,
}

impl PathEnd {
    /// A short phrase for descriptions ("a dead end").
    pub fn phrase(self) -> &'static str {
        match self {
            PathEnd::Leaf => "a dead end",
            PathEnd::Branch => "a junction",
            PathEnd::SignificantTurn => "a corner",
            PathEnd::LengthLimit | PathEnd::DepthLimit => "the search limit, continuing",
            PathEnd::Revisit => "a loop",
        }
    }
}

/// One node of a proposal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PathNode {
    /// The graph node.
    pub id: NodeId,
    /// Its kind.
    pub kind: NodeKind,
    /// Its position in the odometry frame, metres.
    pub position_in_odom_m: DVec2,
    /// Arc length along the proposal's polyline at this node, metres.
    pub arc_m: f64,
}

/// A significant heading change at an interior node of a proposal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PathTurn {
    /// The node where the path turns.
    pub node: NodeId,
    /// Arc length along the polyline at that node, metres.
    pub arc_m: f64,
    /// Signed heading change, radians, CCW (left) positive, in `(-pi, pi]`.
    pub angle_rad: f64,
}

/// One candidate path `p_k`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PathProposal {
    /// Its id (index in the proposal list).
    pub id: PathId,
    /// The outgoing branch of the start node it takes first.
    pub first_branch: BranchId,
    /// The node sequence, from the start node.
    pub nodes: Vec<PathNode>,
    /// The path in the odometry frame, metres, from the start node's position.
    pub polyline_in_odom_m: Vec<DVec2>,
    /// Sum of the metric lengths of its edges, metres.
    pub length_m: f64,
    /// Its significant turns, in order.
    pub turns: Vec<PathTurn>,
    /// The event it ends at.
    pub end: PathEnd,
}

impl PathProposal {
    /// Number of significant turns.
    pub fn turn_count(&self) -> usize {
        self.turns.len()
    }

    /// Signed angles of the significant turns, radians, CCW positive.
    pub fn turn_angles_rad(&self) -> Vec<f64> {
        self.turns.iter().map(|t| t.angle_rad).collect()
    }

    /// The node ids in order.
    pub fn node_ids(&self) -> Vec<NodeId> {
        self.nodes.iter().map(|n| n.id).collect()
    }

    /// The first point of the polyline (the start node), metres.
    pub fn start_in_odom_m(&self) -> Option<DVec2> {
        self.polyline_in_odom_m.first().copied()
    }

    /// The last point of the polyline (the end node), metres.
    pub fn end_in_odom_m(&self) -> Option<DVec2> {
        self.polyline_in_odom_m.last().copied()
    }

    /// The heading of the last `window_m` of the path (its terminal direction), radians.
    pub fn terminal_heading_rad(&self, window_m: f64) -> Option<f64> {
        end_heading_rad(&self.polyline_in_odom_m, window_m)
    }
}

/// Edge indices at every node (self-loops left out).
fn edge_lists(graph: &TopologicalGraph) -> Vec<Vec<usize>> {
    let mut lists = vec![Vec::new(); graph.nodes().len()];
    for (k, e) in graph.edges().iter().enumerate() {
        if e.a == e.b {
            continue;
        }
        for end in [e.a, e.b] {
            if let Some(list) = lists.get_mut(end.0 as usize) {
                list.push(k);
            }
        }
    }
    lists
}

fn other_end(edge: &GraphEdge, from: NodeId) -> NodeId {
    if edge.a == from {
        edge.b
    } else {
        edge.a
    }
}

/// The points of an edge walked from `from`: its cells' centres, then the far node.
fn edge_points(graph: &TopologicalGraph, edge: &GraphEdge, from: NodeId) -> Vec<DVec2> {
    let geometry = graph.geometry();
    let mut points: Vec<DVec2> = edge
        .cells
        .iter()
        .map(|&c| geometry.odom_from_cell(c))
        .collect();
    if edge.a != from {
        points.reverse();
    }
    if let Some(far) = graph.node(other_end(edge, from)) {
        points.push(far.position_in_odom_m);
    }
    points
}

/// Appends points to a polyline, skipping repeats of its last point.
fn extend_polyline(polyline: &mut Vec<DVec2>, points: impl IntoIterator<Item = DVec2>) {
    for p in points {
        if polyline.last().is_none_or(|q| q.distance(p) > 1e-9) {
            polyline.push(p);
        }
    }
}

/// The significant turns of a polyline, each attributed to the path node nearest along it.
fn path_turns(polyline: &[DVec2], nodes: &[PathNode], config: &RouteConfig) -> Vec<PathTurn> {
    significant_turns(
        polyline,
        config.turn_tolerance_m,
        config.turn_merge_distance_m,
        config.significant_turn_rad(),
    )
    .into_iter()
    .filter_map(|t| {
        let node = nodes.iter().min_by(|a, b| {
            (a.arc_m - t.arc_m)
                .abs()
                .total_cmp(&(b.arc_m - t.arc_m).abs())
        })?;
        Some(PathTurn {
            node: node.id,
            arc_m: t.arc_m,
            angle_rad: t.angle_rad,
        })
    })
    .collect()
}

fn turn_count(polyline: &[DVec2], config: &RouteConfig) -> usize {
    significant_turns(
        polyline,
        config.turn_tolerance_m,
        config.turn_merge_distance_m,
        config.significant_turn_rad(),
    )
    .len()
}

/// The end of a polyline: its last points spanning at least `length_m` (all of it when
/// shorter).
fn polyline_tail(polyline: &[DVec2], length_m: f64) -> &[DVec2] {
    let mut acc = 0.0;
    let mut start = polyline.len().saturating_sub(1);
    while start > 0 && acc < length_m {
        let (Some(a), Some(b)) = (polyline.get(start - 1), polyline.get(start)) else {
            break;
        };
        acc += a.distance(*b);
        start -= 1;
    }
    polyline.get(start..).unwrap_or(&[])
}

/// Where a depth-first frame stands: the remaining continuations of its node.
struct Frame {
    options: Vec<usize>,
    next: usize,
}

/// The path being extended and the proposals found so far along one branch.
struct BranchSearch<'a> {
    graph: &'a TopologicalGraph,
    lists: &'a [Vec<usize>],
    config: &'a RouteConfig,
    branch: BranchId,
    nodes: Vec<PathNode>,
    polyline: Vec<DVec2>,
    /// Polyline length before each node was added (for backtracking).
    polyline_marks: Vec<usize>,
    length_m: f64,
    edge_lengths: Vec<f64>,
    on_path: Vec<bool>,
    emitted: usize,
    out: &'a mut Vec<PathProposal>,
}

impl BranchSearch<'_> {
    fn polyline_arc_m(&self) -> f64 {
        super::polyline::polyline_length_m(&self.polyline)
    }

    /// Appends a node (false, and nothing changes, for an unknown node).
    fn push_node(&mut self, id: NodeId, points: Vec<DVec2>, edge_length_m: f64) -> bool {
        let Some(node) = self.graph.node(id) else {
            return false;
        };
        self.polyline_marks.push(self.polyline.len());
        extend_polyline(&mut self.polyline, points);
        let arc_m = self.polyline_arc_m();
        self.nodes.push(PathNode {
            id,
            kind: node.kind,
            position_in_odom_m: node.position_in_odom_m,
            arc_m,
        });
        self.length_m += edge_length_m;
        self.edge_lengths.push(edge_length_m);
        if let Some(flag) = self.on_path.get_mut(id.0 as usize) {
            *flag = true;
        }
        true
    }

    fn pop_node(&mut self) {
        if let Some(n) = self.nodes.pop() {
            if let Some(flag) = self.on_path.get_mut(n.id.0 as usize) {
                *flag = false;
            }
        }
        if let Some(mark) = self.polyline_marks.pop() {
            self.polyline.truncate(mark);
        }
        if let Some(l) = self.edge_lengths.pop() {
            self.length_m -= l;
        }
    }

    fn advance(&mut self, edge_index: usize) -> bool {
        let Some(from) = self.nodes.last().map(|n| n.id) else {
            return false;
        };
        let Some(edge) = self.graph.edges().get(edge_index) else {
            return false;
        };
        let to = other_end(edge, from);
        if self.on_path.get(to.0 as usize).copied().unwrap_or(true) {
            return false;
        }
        let points = edge_points(self.graph, edge, from);
        self.push_node(to, points, edge.length_m)
    }

    fn emit(&mut self, end: PathEnd) {
        let turns = path_turns(&self.polyline, &self.nodes, self.config);
        self.out.push(PathProposal {
            id: PathId(self.out.len() as u32),
            first_branch: self.branch,
            nodes: self.nodes.clone(),
            polyline_in_odom_m: self.polyline.clone(),
            length_m: self.length_m,
            turns,
            end,
        });
        self.emitted += 1;
    }

    /// Emits the path if its last node is an event; returns the continuations to explore.
    fn visit(&mut self) -> Option<Frame> {
        let last = *self.nodes.last()?;
        let depth = self.nodes.len().saturating_sub(1);
        let options: Vec<usize> = self
            .lists
            .get(last.id.0 as usize)
            .into_iter()
            .flatten()
            .copied()
            .filter(|&k| {
                self.graph.edges().get(k).is_some_and(|e| {
                    let to = other_end(e, last.id);
                    !self.on_path.get(to.0 as usize).copied().unwrap_or(true)
                })
            })
            .collect();
        if last.kind == NodeKind::Leaf {
            self.emit(PathEnd::Leaf);
            return None;
        }
        if self.length_m >= self.config.max_path_length_m {
            self.emit(PathEnd::LengthLimit);
            return None;
        }
        let mut emitted_here = false;
        if last.kind == NodeKind::Branch {
            self.emit(PathEnd::Branch);
            emitted_here = true;
        }
        if depth >= self.config.max_depth_edges {
            if !emitted_here {
                self.emit(PathEnd::DepthLimit);
            }
            return None;
        }
        if options.is_empty() {
            if !emitted_here {
                self.emit(PathEnd::Revisit);
            }
            return None;
        }
        if !emitted_here {
            // A corner: some continuation adds a significant turn to the path. Only the end
            // of the path can merge with a new turn, so only its tail is examined.
            let tail = polyline_tail(&self.polyline, 2.0 * self.config.turn_merge_distance_m);
            let before = turn_count(tail, self.config);
            let turns = options.iter().any(|&k| {
                let Some(edge) = self.graph.edges().get(k) else {
                    return false;
                };
                let mut extended = tail.to_vec();
                extend_polyline(&mut extended, edge_points(self.graph, edge, last.id));
                turn_count(&extended, self.config) > before
            });
            if turns {
                self.emit(PathEnd::SignificantTurn);
            }
        }
        Some(Frame { options, next: 0 })
    }

    fn run(&mut self, start: NodeId, first_edge: usize) {
        let Some(node) = self.graph.node(start) else {
            return;
        };
        if !self.push_node(start, vec![node.position_in_odom_m], 0.0) || !self.advance(first_edge) {
            return;
        }
        let mut stack: Vec<Frame> = Vec::new();
        match self.visit() {
            Some(frame) => stack.push(frame),
            None => return,
        }
        while self.emitted < self.config.max_proposals_per_branch {
            let Some(top) = stack.last_mut() else { break };
            let Some(&edge) = top.options.get(top.next) else {
                stack.pop();
                self.pop_node();
                continue;
            };
            top.next += 1;
            if !self.advance(edge) {
                continue;
            }
            match self.visit() {
                Some(frame) => stack.push(frame),
                None => self.pop_node(),
            }
        }
    }
}

/// All proposals from `start`, branch by branch (in the order of the start node's edges).
///
/// Fails with [`RouteError::NoProposals`] when `start` has no edge (or is not in the graph).
pub fn propose_paths(
    graph: &TopologicalGraph,
    start: NodeId,
    config: &RouteConfig,
) -> Result<Vec<PathProposal>, RouteError> {
    config.validate()?;
    let lists = edge_lists(graph);
    let first_edges = lists.get(start.0 as usize).cloned().unwrap_or_default();
    let mut out = Vec::new();
    for first_edge in first_edges {
        let mut search = BranchSearch {
            graph,
            lists: &lists,
            config,
            branch: BranchId(first_edge as u32),
            nodes: Vec::new(),
            polyline: Vec::new(),
            polyline_marks: Vec::new(),
            length_m: 0.0,
            edge_lengths: Vec::new(),
            on_path: vec![false; graph.nodes().len()],
            emitted: 0,
            out: &mut out,
        };
        search.run(start, first_edge);
    }
    if out.is_empty() {
        return Err(RouteError::NoProposals { start });
    }
    Ok(out)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::maps::{CellIndex, GraphConfig, Grid, GridGeometry};
    use std::collections::BTreeSet;

    /// A free-space grid at 5 cm with the given cell rectangles `(x0, y0, x1, y1)` free.
    pub(crate) fn free(w: u32, h: u32, rects: &[(u32, u32, u32, u32)]) -> Grid<bool> {
        let g = GridGeometry::new(0.05, DVec2::ZERO, w, h).unwrap();
        let mut img = Grid::filled(g, false);
        for &(x0, y0, x1, y1) in rects {
            for y in y0..y1 {
                for x in x0..x1 {
                    *img.get_mut(CellIndex::new(x, y)).unwrap() = true;
                }
            }
        }
        img
    }

    /// A T junction: a 6 m corridor along x (y in 0.25..1.25 m) and a 5 m stem going +y
    /// from its middle (x in 2.75..3.75 m). The junction lies near (3.25, 0.75).
    pub(crate) fn t_junction() -> TopologicalGraph {
        let img = free(130, 110, &[(5, 5, 125, 25), (55, 5, 75, 105)]);
        TopologicalGraph::build(&img, &GraphConfig::default())
    }

    pub(crate) fn branch_node(graph: &TopologicalGraph) -> NodeId {
        graph
            .nodes()
            .iter()
            .find(|n| n.kind == NodeKind::Branch)
            .unwrap()
            .id
    }

    #[test]
    fn a_t_junction_gives_proposals_on_every_branch() {
        let graph = t_junction();
        let start = branch_node(&graph);
        let paths = propose_paths(&graph, start, &RouteConfig::default()).unwrap();
        let branches: BTreeSet<BranchId> = paths.iter().map(|p| p.first_branch).collect();
        assert_eq!(branches.len(), 3);
        for p in &paths {
            assert_eq!(p.nodes.first().unwrap().id, start);
            assert_eq!(p.end, PathEnd::Leaf, "{p:?}");
            assert_eq!(p.nodes.last().unwrap().kind, NodeKind::Leaf);
            assert_eq!(p.turn_count(), 0);
            assert_eq!(
                p.id,
                PathId(paths.iter().position(|q| q == p).unwrap() as u32)
            );
            // The polyline starts at the start node and ends at the leaf.
            let start_pos = graph.node(start).unwrap().position_in_odom_m;
            assert!(p.start_in_odom_m().unwrap().distance(start_pos) < 1e-9);
            let end = p.end_in_odom_m().unwrap();
            assert!(end.distance(p.nodes.last().unwrap().position_in_odom_m) < 1e-9);
            // The metric length matches the polyline within the skeleton's staircase.
            let poly = super::super::polyline::polyline_length_m(&p.polyline_in_odom_m);
            assert!((poly - p.length_m).abs() < 0.3, "{poly} vs {}", p.length_m);
        }
        // One path goes +x, one -x and one +y.
        let mut dirs: Vec<(i64, i64)> = paths
            .iter()
            .map(|p| {
                let d = p.end_in_odom_m().unwrap() - p.start_in_odom_m().unwrap();
                ((d.x / 2.0).round() as i64, (d.y / 2.0).round() as i64)
            })
            .collect();
        dirs.sort();
        assert_eq!(dirs, vec![(-1, 0), (0, 2), (1, 0)]);
    }

    #[test]
    fn length_and_depth_limits_end_paths() {
        let graph = t_junction();
        let start = branch_node(&graph);
        let short = RouteConfig {
            max_path_length_m: 0.9,
            ..Default::default()
        };
        let paths = propose_paths(&graph, start, &short).unwrap();
        assert_eq!(paths.len(), 3);
        for p in &paths {
            assert_eq!(p.end, PathEnd::LengthLimit);
            assert!(p.length_m >= 0.9 && p.length_m < 2.0, "{}", p.length_m);
            assert_eq!(p.nodes.last().unwrap().kind, NodeKind::Path);
        }
        let shallow = RouteConfig {
            max_depth_edges: 1,
            ..Default::default()
        };
        let paths = propose_paths(&graph, start, &shallow).unwrap();
        assert_eq!(paths.len(), 3);
        for p in &paths {
            assert_eq!(p.nodes.len(), 2);
            assert_ne!(p.end, PathEnd::Leaf);
            assert_eq!(p.end, PathEnd::DepthLimit);
        }
    }

    #[test]
    fn from_an_arm_the_search_goes_through_the_junction() {
        let graph = t_junction();
        // The node nearest to (1.5, 0.75), on the west arm.
        let start = graph.nearest_node(DVec2::new(1.5, 0.75)).unwrap();
        assert_eq!(graph.node(start).unwrap().kind, NodeKind::Path);
        let paths = propose_paths(&graph, start, &RouteConfig::default()).unwrap();
        let ends: Vec<PathEnd> = paths.iter().map(|p| p.end).collect();
        assert!(ends.contains(&PathEnd::Branch), "{ends:?}");
        // West leaf, the junction, then the east leaf and the stem's leaf.
        assert_eq!(paths.iter().filter(|p| p.end == PathEnd::Leaf).count(), 3);
        let branches: BTreeSet<BranchId> = paths.iter().map(|p| p.first_branch).collect();
        assert_eq!(branches.len(), 2);
        // The path into the stem turns left (+y after +x) by about 90 degrees at the junction.
        let stem = paths
            .iter()
            .find(|p| p.end == PathEnd::Leaf && p.end_in_odom_m().unwrap().y > 4.0)
            .unwrap();
        assert_eq!(stem.turn_count(), 1, "{:?}", stem.turns);
        let a = stem.turns[0].angle_rad;
        assert!((a - std::f64::consts::FRAC_PI_2).abs() < 0.35, "{a}");
        let east = paths
            .iter()
            .find(|p| p.end == PathEnd::Leaf && p.end_in_odom_m().unwrap().x > 5.0)
            .unwrap();
        assert_eq!(east.turn_count(), 0, "{:?}", east.turns);
    }

    #[test]
    fn an_l_corner_ends_a_path_with_a_significant_turn() {
        // A corridor along x that turns +y at its east end.
        let img = free(110, 110, &[(5, 5, 105, 25), (85, 5, 105, 105)]);
        let graph = TopologicalGraph::build(&img, &GraphConfig::default());
        assert_eq!(graph.count(NodeKind::Branch), 0);
        let start = graph
            .nearest_node_where(DVec2::ZERO, |n| n.kind == NodeKind::Leaf)
            .unwrap();
        let paths = propose_paths(&graph, start, &RouteConfig::default()).unwrap();
        let corner = paths
            .iter()
            .find(|p| p.end == PathEnd::SignificantTurn)
            .expect("a corner proposal");
        assert!(corner.end_in_odom_m().unwrap().x > 3.5);
        let full = paths.iter().find(|p| p.end == PathEnd::Leaf).unwrap();
        assert_eq!(full.turn_count(), 1);
        assert!(full.turns[0].angle_rad > 1.0, "{:?}", full.turns);
        assert!(full.length_m > corner.length_m);
    }

    /// A lattice of 0.8 m corridors every 2 m over 10 m by 10 m: many junctions and loops.
    pub(crate) fn lattice() -> TopologicalGraph {
        let mut rects = Vec::new();
        for k in 0..5u32 {
            let lo = 10 + k * 40;
            rects.push((10, lo, 190, lo + 16));
            rects.push((lo, 10, lo + 16, 190));
        }
        TopologicalGraph::build(&free(200, 200, &rects), &GraphConfig::default())
    }

    #[test]
    fn a_dense_graph_gives_simple_bounded_paths() {
        let graph = lattice();
        assert!(
            graph.count(NodeKind::Branch) >= 16,
            "{}",
            graph.count(NodeKind::Branch)
        );
        let start = graph.nearest_node(DVec2::new(5.0, 5.0)).unwrap();
        let config = RouteConfig::default();
        let t0 = std::time::Instant::now();
        let paths = propose_paths(&graph, start, &config).unwrap();
        let elapsed = t0.elapsed();
        let branches: BTreeSet<BranchId> = paths.iter().map(|p| p.first_branch).collect();
        assert!(branches.len() >= 2);
        assert!(paths.len() <= branches.len() * config.max_proposals_per_branch);
        let longest_edge = graph.edges().iter().map(|e| e.length_m).fold(0.0, f64::max);
        for p in &paths {
            let ids: BTreeSet<NodeId> = p.node_ids().into_iter().collect();
            assert_eq!(ids.len(), p.nodes.len(), "a node twice: {:?}", p.node_ids());
            assert!(p.nodes.len() - 1 <= config.max_depth_edges);
            assert!(p.length_m < config.max_path_length_m + longest_edge + 1e-9);
            // Consecutive nodes are joined by an edge.
            for w in p.nodes.windows(2) {
                assert!(graph.neighbours(w[0].id).any(|(n, _)| n == w[1].id));
            }
        }
        assert!(
            elapsed.as_millis() < 500,
            "{elapsed:?} for {} paths",
            paths.len()
        );
    }

    #[test]
    fn tails_span_the_asked_length() {
        let p: Vec<DVec2> = (0..=10).map(|k| DVec2::new(k as f64, 0.0)).collect();
        assert_eq!(polyline_tail(&p, 2.5).len(), 4);
        assert_eq!(polyline_tail(&p, 2.0).len(), 3);
        assert_eq!(polyline_tail(&p, 50.0).len(), 11);
        assert_eq!(polyline_tail(&p, 0.0).len(), 1);
        assert!(polyline_tail(&[], 1.0).is_empty());
    }

    #[test]
    fn an_isolated_or_unknown_node_has_no_proposals() {
        let graph = t_junction();
        let err = propose_paths(&graph, NodeId(9999), &RouteConfig::default()).unwrap_err();
        assert_eq!(
            err,
            RouteError::NoProposals {
                start: NodeId(9999)
            }
        );
    }
}
