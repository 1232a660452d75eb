//! Graph map G: the skeleton of explored free space as a topological graph.
//!
//! Skeleton cells with one neighbour are **leaf** nodes (dead ends: where the explored space
//! stops), clusters of cells with three or more neighbours are **branch** nodes (junctions),
//! and long chains between them get **path** nodes every `path_node_spacing_m`. Edges carry
//! the metric length of their cell chain (1 or sqrt(2) cells per step). Short spurs (leaf
//! chains shorter than `min_spur_length_m` ending at a junction) are pruned first.

use std::collections::HashSet;

use glam::DVec2;
use serde::{Deserialize, Serialize};

use super::distance::{chamfer_distance, CHAMFER_UNITS_PER_CELL};
use super::grid::downsample_all;
use super::grid::RING_8;
use super::skeleton::{neighbour_counts, thin};
use super::{CellIndex, Grid, GridGeometry, MapError};

/// Settings of the graph map.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GraphConfig {
    /// Leaf chains shorter than this that end at a junction are removed, metres.
    pub min_spur_length_m: f64,
    /// Spacing of path nodes along long chains, metres.
    pub path_node_spacing_m: f64,
    /// The free-space grid is coarsened by this factor before thinning (a coarse cell is
    /// free when all its fine cells are): topology needs no 5 cm cells, and it is 4x cheaper.
    pub downsample: u32,
}

impl Default for GraphConfig {
    fn default() -> Self {
        Self {
            min_spur_length_m: 0.3,
            path_node_spacing_m: 1.0,
            downsample: 2,
        }
    }
}

impl GraphConfig {
    /// Checks every value; the error names the field.
    pub fn validate(&self) -> Result<(), MapError> {
        let bad =
            |field: &'static str, reason: String| Err(MapError::InvalidConfig { field, reason });
        if !(self.min_spur_length_m >= 0.0 && self.min_spur_length_m.is_finite()) {
            return bad(
                "min_spur_length_m",
                format!("must be >= 0, got {}", self.min_spur_length_m),
            );
        }
        if !(self.path_node_spacing_m > 0.0 && self.path_node_spacing_m.is_finite()) {
            return bad(
                "path_node_spacing_m",
                format!("must be positive, got {}", self.path_node_spacing_m),
            );
        }
        if self.downsample == 0 || self.downsample > 16 {
            return bad(
                "downsample",
                format!("must be in 1..=16, got {}", self.downsample),
            );
        }
        Ok(())
    }
}

/// Role of a node in the topological graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NodeKind {
    /// End of a skeleton branch.
    Leaf,
    /// Junction of three or more branches.
    Branch,
    /// A point along a branch.
    Path,
}

/// Index of a node in its graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct NodeId(pub u32);

/// One node.
#[derive(Debug, Clone, PartialEq)]
pub struct GraphNode {
    /// Its id (its index in [`TopologicalGraph::nodes`]).
    pub id: NodeId,
    /// Leaf, branch or path.
    pub kind: NodeKind,
    /// Its skeleton cell, in the graph's grid.
    pub cell: CellIndex,
    /// Centre of that cell in the odometry frame, metres.
    pub position_in_odom_m: DVec2,
}

/// One edge: a chain of skeleton cells between two nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct GraphEdge {
    /// One end.
    pub a: NodeId,
    /// The other end.
    pub b: NodeId,
    /// Length of the cell chain, metres.
    pub length_m: f64,
    /// The chain, from `a`'s cell to `b`'s cell.
    pub cells: Vec<CellIndex>,
}

/// The topological graph over the skeleton of free space.
#[derive(Debug, Clone)]
pub struct TopologicalGraph {
    skeleton: Grid<bool>,
    nodes: Vec<GraphNode>,
    edges: Vec<GraphEdge>,
    adjacency: Vec<Vec<usize>>,
}

fn step_len(a: (i64, i64), b: (i64, i64)) -> f64 {
    if a.0 != b.0 && a.1 != b.1 {
        std::f64::consts::SQRT_2
    } else {
        1.0
    }
}

struct Builder<'a> {
    sk: &'a Grid<bool>,
    w: i64,
    h: i64,
    counts: Vec<u8>,
    node_of: Vec<u32>,
    visited: Vec<bool>,
    nodes: Vec<GraphNode>,
    edges: Vec<GraphEdge>,
    spacing_cells: f64,
}

const NO_NODE: u32 = u32::MAX;

impl Builder<'_> {
    fn idx(&self, x: i64, y: i64) -> Option<usize> {
        (x >= 0 && y >= 0 && x < self.w && y < self.h).then(|| (y * self.w + x) as usize)
    }

    fn fg(&self, x: i64, y: i64) -> bool {
        self.sk.get_signed(x, y) == Some(&true)
    }

    fn node_at(&self, x: i64, y: i64) -> Option<u32> {
        self.idx(x, y)
            .and_then(|i| self.node_of.get(i).copied())
            .filter(|&n| n != NO_NODE)
    }

    fn add_node(&mut self, kind: NodeKind, x: i64, y: i64) -> u32 {
        let id = self.nodes.len() as u32;
        let cell = CellIndex::new(x as u32, y as u32);
        self.nodes.push(GraphNode {
            id: NodeId(id),
            kind,
            cell,
            position_in_odom_m: self.sk.geometry().odom_from_cell(cell),
        });
        id
    }

    /// Walks from node `start` through its pixel `q` into path pixel `r`, adds the edge(s).
    fn walk(&mut self, start: u32, q: (i64, i64), r: (i64, i64)) {
        let mut chain = vec![q, r];
        if let Some(i) = self.idx(r.0, r.1) {
            if let Some(v) = self.visited.get_mut(i) {
                *v = true;
            }
        }
        let (mut prev, mut cur) = (q, r);
        let limit = (self.w * self.h) as usize + 2;
        let end = loop {
            if chain.len() > limit {
                break None;
            }
            let mut next_path = None;
            let mut end_node = None;
            for (dx, dy) in RING_8 {
                let s = (cur.0 + dx, cur.1 + dy);
                if s == prev || !self.fg(s.0, s.1) {
                    continue;
                }
                if let Some(m) = self.node_at(s.0, s.1) {
                    if m != start || chain.len() > 3 {
                        end_node = Some((m, s));
                    }
                } else if let Some(i) = self.idx(s.0, s.1) {
                    if !self.visited.get(i).copied().unwrap_or(true) {
                        next_path = Some((s, i));
                    }
                }
            }
            if let Some((m, s)) = end_node {
                chain.push(s);
                break Some(m);
            }
            match next_path {
                Some((s, i)) => {
                    if let Some(v) = self.visited.get_mut(i) {
                        *v = true;
                    }
                    chain.push(s);
                    prev = cur;
                    cur = s;
                }
                None => break None,
            }
        };
        let end = match end {
            Some(m) => m,
            None => {
                // A dead end that is not a leaf (cannot happen on a thinned skeleton, but a
                // chain must end somewhere): end it with a leaf.
                let last = chain.last().copied().unwrap_or(cur);
                let id = self.add_node(NodeKind::Leaf, last.0, last.1);
                if let Some(i) = self.idx(last.0, last.1) {
                    if let Some(n) = self.node_of.get_mut(i) {
                        *n = id;
                    }
                }
                id
            }
        };
        self.add_chain(start, end, &chain);
    }

    /// Adds the edges of a chain from node `a` to node `b`, cut by path nodes.
    fn add_chain(&mut self, a: u32, b: u32, chain: &[(i64, i64)]) {
        let mut cum = Vec::with_capacity(chain.len());
        let mut total = 0.0;
        cum.push(0.0);
        for pair in chain.windows(2) {
            if let [p, q] = pair {
                total += step_len(*p, *q);
            }
            cum.push(total);
        }
        let res = self.sk.geometry().resolution_m;
        let spacing = self.spacing_cells;
        let mut from_node = a;
        let mut from_k = 0usize;
        let mut next_cut = spacing;
        for k in 1..chain.len().saturating_sub(1) {
            let c = cum.get(k).copied().unwrap_or(0.0);
            if spacing > 0.0 && c >= next_cut && total - c >= spacing / 2.0 {
                let (x, y) = chain.get(k).copied().unwrap_or((0, 0));
                let id = self.add_node(NodeKind::Path, x, y);
                self.push_edge(from_node, id, chain, from_k, k, &cum, res);
                from_node = id;
                from_k = k;
                next_cut = c + spacing;
            }
        }
        let last = chain.len().saturating_sub(1);
        if from_node == b && from_k == 0 {
            return; // a loop with no node on it: nothing to record
        }
        self.push_edge(from_node, b, chain, from_k, last, &cum, res);
    }

    #[allow(clippy::too_many_arguments)]
    fn push_edge(
        &mut self,
        a: u32,
        b: u32,
        chain: &[(i64, i64)],
        from: usize,
        to: usize,
        cum: &[f64],
        res: f64,
    ) {
        let length = cum.get(to).copied().unwrap_or(0.0) - cum.get(from).copied().unwrap_or(0.0);
        let cells = chain
            .get(from..=to)
            .unwrap_or(&[])
            .iter()
            .map(|&(x, y)| CellIndex::new(x as u32, y as u32))
            .collect();
        self.edges.push(GraphEdge {
            a: NodeId(a),
            b: NodeId(b),
            length_m: length * res,
            cells,
        });
    }
}

/// Removes leaf chains that end at a junction and are shorter than `min_len_cells` plus the
/// junction's clearance (in cells, when a clearance grid is given): such a chain does not
/// reach beyond the free disc around the junction, so it is an artefact of a wall bump.
fn prune_spurs(sk: &mut Grid<bool>, min_len_cells: f64, clearance: Option<&Grid<u16>>) {
    if min_len_cells <= 0.0 && clearance.is_none() {
        return;
    }
    let counts = neighbour_counts(sk);
    let (w, h) = (sk.width_cells() as i64, sk.height_cells() as i64);
    let mut to_delete: Vec<(i64, i64)> = Vec::new();
    let max_clearance = clearance
        .map(|c| c.as_slice().iter().copied().max().unwrap_or(0) as f64)
        .unwrap_or(0.0)
        / CHAMFER_UNITS_PER_CELL as f64;
    for (i, &c) in counts.iter().enumerate() {
        if c != 1 {
            continue;
        }
        let start = ((i as i64) % w, (i as i64) / w);
        let mut path = vec![start];
        let (mut prev, mut cur) = (start, start);
        let mut len = 0.0;
        let mut junction = false;
        let mut junction_clearance = 0.0;
        while len <= min_len_cells + max_clearance {
            let mut next = None;
            for (dx, dy) in RING_8 {
                let s = (cur.0 + dx, cur.1 + dy);
                if s != prev && s != cur && sk.get_signed(s.0, s.1) == Some(&true) {
                    next = Some(s);
                    let si = (s.1 * w + s.0) as usize;
                    if counts.get(si).copied().unwrap_or(0) >= 3 {
                        break;
                    }
                }
            }
            let Some(s) = next else { break };
            if s.0 < 0 || s.1 < 0 || s.0 >= w || s.1 >= h {
                break;
            }
            len += step_len(cur, s);
            if counts.get((s.1 * w + s.0) as usize).copied().unwrap_or(0) >= 3 {
                junction = true;
                junction_clearance = clearance
                    .and_then(|c| c.get(CellIndex::new(s.0 as u32, s.1 as u32)))
                    .map(|&d| d as f64 / CHAMFER_UNITS_PER_CELL as f64)
                    .unwrap_or(0.0);
                break;
            }
            path.push(s);
            prev = cur;
            cur = s;
        }
        if junction && len < min_len_cells + junction_clearance {
            to_delete.extend(path);
        }
    }
    for (x, y) in to_delete {
        if let Some(p) = sk.get_mut(CellIndex::new(x as u32, y as u32)) {
            *p = false;
        }
    }
}

impl TopologicalGraph {
    /// Thins `free` (explored navigable space) and builds the graph of its skeleton.
    /// Spurs are pruned when shorter than `min_spur_length_m` plus the clearance at their
    /// junction.
    pub fn build(free: &Grid<bool>, config: &GraphConfig) -> Self {
        let coarse = downsample_all(free, config.downsample).unwrap_or_else(|_| free.clone());
        let mut sk = coarse.clone();
        thin(&mut sk);
        let clearance = chamfer_distance(&coarse);
        Self::from_skeleton_with_clearance(sk, config, Some(&clearance))
    }

    /// Builds the graph of an already thinned skeleton (pruning spurs shorter than
    /// `min_spur_length_m` first).
    pub fn from_skeleton(skeleton: Grid<bool>, config: &GraphConfig) -> Self {
        Self::from_skeleton_with_clearance(skeleton, config, None)
    }

    fn from_skeleton_with_clearance(
        mut skeleton: Grid<bool>,
        config: &GraphConfig,
        clearance: Option<&Grid<u16>>,
    ) -> Self {
        let res = skeleton.geometry().resolution_m;
        prune_spurs(&mut skeleton, config.min_spur_length_m / res, clearance);
        // Pruning can leave staircase cells at former junctions.
        thin(&mut skeleton);
        let counts = neighbour_counts(&skeleton);
        let (w, h) = (
            skeleton.width_cells() as i64,
            skeleton.height_cells() as i64,
        );
        let n = counts.len();
        let mut b = Builder {
            sk: &skeleton,
            w,
            h,
            counts,
            node_of: vec![NO_NODE; n],
            visited: vec![false; n],
            nodes: Vec::new(),
            edges: Vec::new(),
            spacing_cells: (config.path_node_spacing_m / res).max(0.0),
        };
        // Leaves and isolated cells.
        for i in 0..n {
            let (x, y) = ((i as i64) % w, (i as i64) / w);
            if !b.fg(x, y) {
                continue;
            }
            let c = b.counts.get(i).copied().unwrap_or(0);
            if c <= 1 {
                let id = b.add_node(NodeKind::Leaf, x, y);
                if let Some(m) = b.node_of.get_mut(i) {
                    *m = id;
                }
            }
        }
        // Junction clusters.
        let mut cluster_pixels: Vec<Vec<(i64, i64)>> = Vec::new();
        for i in 0..n {
            let (x, y) = ((i as i64) % w, (i as i64) / w);
            if b.counts.get(i).copied().unwrap_or(0) < 3 || b.node_at(x, y).is_some() {
                continue;
            }
            let mut cluster = vec![(x, y)];
            let mut stack = vec![(x, y)];
            let id = b.nodes.len() as u32;
            if let Some(m) = b.node_of.get_mut(i) {
                *m = id;
            }
            while let Some((cx, cy)) = stack.pop() {
                for (dx, dy) in RING_8 {
                    let (nx, ny) = (cx + dx, cy + dy);
                    let Some(j) = b.idx(nx, ny) else { continue };
                    if b.counts.get(j).copied().unwrap_or(0) >= 3
                        && b.node_of.get(j) == Some(&NO_NODE)
                    {
                        if let Some(m) = b.node_of.get_mut(j) {
                            *m = id;
                        }
                        cluster.push((nx, ny));
                        stack.push((nx, ny));
                    }
                }
            }
            let centre = cluster
                .iter()
                .fold((0.0, 0.0), |s, p| (s.0 + p.0 as f64, s.1 + p.1 as f64));
            let centre = (
                centre.0 / cluster.len() as f64,
                centre.1 / cluster.len() as f64,
            );
            let rep = cluster
                .iter()
                .copied()
                .min_by(|p, q| {
                    let dp = (p.0 as f64 - centre.0).powi(2) + (p.1 as f64 - centre.1).powi(2);
                    let dq = (q.0 as f64 - centre.0).powi(2) + (q.1 as f64 - centre.1).powi(2);
                    dp.total_cmp(&dq)
                })
                .unwrap_or((x, y));
            b.add_node(NodeKind::Branch, rep.0, rep.1);
            cluster_pixels.push(cluster);
        }
        // Pixels of each node so far (leaves: their cell; branches: their cluster).
        let mut node_pixels: Vec<Vec<(i64, i64)>> = Vec::new();
        let mut clusters = cluster_pixels.into_iter();
        for node in &b.nodes {
            match node.kind {
                NodeKind::Branch => node_pixels.push(clusters.next().unwrap_or_default()),
                _ => node_pixels.push(vec![(node.cell.x as i64, node.cell.y as i64)]),
            }
        }
        let mut direct: HashSet<(u32, u32)> = HashSet::new();
        for (id, pixels) in node_pixels.iter().enumerate() {
            let id = id as u32;
            for &q in pixels {
                for (dx, dy) in RING_8 {
                    let r = (q.0 + dx, q.1 + dy);
                    if !b.fg(r.0, r.1) {
                        continue;
                    }
                    match b.node_at(r.0, r.1) {
                        Some(m) if m != id => {
                            let key = (id.min(m), id.max(m));
                            if direct.insert(key) {
                                b.add_chain(id, m, &[q, r]);
                            }
                        }
                        Some(_) => {}
                        None => {
                            let visited = b
                                .idx(r.0, r.1)
                                .and_then(|i| b.visited.get(i).copied())
                                .unwrap_or(true);
                            if !visited {
                                b.walk(id, q, r);
                            }
                        }
                    }
                }
            }
        }
        // Closed loops without any node.
        for i in 0..n {
            let (x, y) = ((i as i64) % w, (i as i64) / w);
            if !b.fg(x, y) || b.node_at(x, y).is_some() || b.visited.get(i) != Some(&false) {
                continue;
            }
            let id = b.add_node(NodeKind::Path, x, y);
            if let Some(m) = b.node_of.get_mut(i) {
                *m = id;
            }
            if let Some(v) = b.visited.get_mut(i) {
                *v = true;
            }
            for (dx, dy) in RING_8 {
                let r = (x + dx, y + dy);
                let free = b.fg(r.0, r.1)
                    && b.node_at(r.0, r.1).is_none()
                    && b.idx(r.0, r.1).and_then(|j| b.visited.get(j).copied()) == Some(false);
                if free {
                    b.walk(id, (x, y), r);
                }
            }
        }
        let Builder { nodes, edges, .. } = b;
        let mut adjacency = vec![Vec::new(); nodes.len()];
        for (k, e) in edges.iter().enumerate() {
            if let Some(list) = adjacency.get_mut(e.a.0 as usize) {
                list.push(k);
            }
            if e.b != e.a {
                if let Some(list) = adjacency.get_mut(e.b.0 as usize) {
                    list.push(k);
                }
            }
        }
        Self {
            skeleton,
            nodes,
            edges,
            adjacency,
        }
    }

    /// The pruned skeleton the graph was traced on.
    pub fn skeleton(&self) -> &Grid<bool> {
        &self.skeleton
    }

    /// The grid of the skeleton.
    pub fn geometry(&self) -> &GridGeometry {
        self.skeleton.geometry()
    }

    /// All nodes; a node's id is its index.
    pub fn nodes(&self) -> &[GraphNode] {
        &self.nodes
    }

    /// All edges.
    pub fn edges(&self) -> &[GraphEdge] {
        &self.edges
    }

    /// One node, or `None` for an unknown id.
    pub fn node(&self, id: NodeId) -> Option<&GraphNode> {
        self.nodes.get(id.0 as usize)
    }

    /// Number of nodes of a kind.
    pub fn count(&self, kind: NodeKind) -> usize {
        self.nodes.iter().filter(|n| n.kind == kind).count()
    }

    /// The nodes joined to `id` by an edge, with the edge lengths in metres.
    pub fn neighbours(&self, id: NodeId) -> impl Iterator<Item = (NodeId, f64)> + '_ {
        self.adjacency
            .get(id.0 as usize)
            .into_iter()
            .flatten()
            .filter_map(move |&k| {
                let e = self.edges.get(k)?;
                Some((if e.a == id { e.b } else { e.a }, e.length_m))
            })
    }

    /// The node nearest to a point of the odometry frame (straight-line distance).
    pub fn nearest_node(&self, point_in_odom_m: DVec2) -> Option<NodeId> {
        self.nearest_node_where(point_in_odom_m, |_| true)
    }

    /// The nearest node among those for which `keep` holds.
    pub fn nearest_node_where(
        &self,
        point_in_odom_m: DVec2,
        keep: impl Fn(&GraphNode) -> bool,
    ) -> Option<NodeId> {
        self.nodes
            .iter()
            .filter(|n| keep(n))
            .min_by(|a, b| {
                let da = a.position_in_odom_m.distance_squared(point_in_odom_m);
                let db = b.position_in_odom_m.distance_squared(point_in_odom_m);
                da.total_cmp(&db)
            })
            .map(|n| n.id)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn free(w: u32, h: u32, rects: &[(u32, u32, u32, u32)]) -> Grid<bool> {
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

    fn total_length(g: &TopologicalGraph) -> f64 {
        g.edges().iter().map(|e| e.length_m).sum()
    }

    #[test]
    fn corridor_is_a_line_with_two_leaves() {
        // 5 m by 1 m corridor.
        let graph =
            TopologicalGraph::build(&free(110, 30, &[(5, 5, 105, 25)]), &GraphConfig::default());
        assert_eq!(graph.count(NodeKind::Leaf), 2);
        assert_eq!(graph.count(NodeKind::Branch), 0);
        // Path nodes every metre along the ~4 m skeleton.
        let paths = graph.count(NodeKind::Path);
        assert!((3..=4).contains(&paths), "{paths} path nodes");
        assert_eq!(graph.edges().len(), paths + 1);
        let len = total_length(&graph);
        assert!(len > 3.8 && len < 5.0, "skeleton length {len}");
        // Every node's degree matches its kind.
        for n in graph.nodes() {
            let d = graph.neighbours(n.id).count();
            match n.kind {
                NodeKind::Leaf => assert_eq!(d, 1),
                NodeKind::Path => assert_eq!(d, 2),
                NodeKind::Branch => assert!(d >= 3),
            }
        }
    }

    #[test]
    fn t_junction_has_one_branch_node() {
        // A horizontal corridor and a vertical one meeting it in the middle.
        let img = free(130, 110, &[(5, 5, 125, 25), (55, 5, 75, 105)]);
        let graph = TopologicalGraph::build(&img, &GraphConfig::default());
        assert_eq!(graph.count(NodeKind::Branch), 1, "{:?}", graph.nodes());
        assert_eq!(graph.count(NodeKind::Leaf), 3);
        let branch = graph
            .nodes()
            .iter()
            .find(|n| n.kind == NodeKind::Branch)
            .unwrap();
        assert_eq!(graph.neighbours(branch.id).count(), 3);
        // The junction lies where the corridors cross (x = 3.25 m, y about 0.75 m).
        let p = branch.position_in_odom_m;
        assert!((p.x - 3.25).abs() < 0.15 && (p.y - 0.75).abs() < 0.3, "{p}");
        // Nearest-node query: a point at the far end of the vertical corridor finds its leaf.
        let id = graph.nearest_node(DVec2::new(3.25, 5.3)).unwrap();
        let leaf = graph.node(id).unwrap();
        assert_eq!(leaf.kind, NodeKind::Leaf);
        assert!(leaf.position_in_odom_m.y > 4.5);
    }

    #[test]
    fn short_spurs_are_pruned() {
        // A corridor with a 0.15 m bump on one side.
        let img = free(110, 40, &[(5, 5, 105, 25), (50, 25, 56, 28)]);
        let graph = TopologicalGraph::build(&img, &GraphConfig::default());
        assert_eq!(graph.count(NodeKind::Branch), 0);
        assert_eq!(graph.count(NodeKind::Leaf), 2);
    }

    #[test]
    fn a_ring_is_a_cycle_of_path_nodes() {
        let g = GridGeometry::new(0.05, DVec2::ZERO, 80, 80).unwrap();
        let mut img = Grid::filled(g, false);
        for y in 0..80i64 {
            for x in 0..80i64 {
                let r = (((x - 40).pow(2) + (y - 40).pow(2)) as f64).sqrt();
                if (25.0..32.0).contains(&r) {
                    *img.get_mut(CellIndex::new(x as u32, y as u32)).unwrap() = true;
                }
            }
        }
        let graph = TopologicalGraph::build(&img, &GraphConfig::default());
        assert_eq!(graph.count(NodeKind::Leaf), 0);
        assert_eq!(graph.count(NodeKind::Branch), 0);
        assert!(graph.count(NodeKind::Path) >= 3);
        assert_eq!(graph.edges().len(), graph.nodes().len());
        let len = total_length(&graph);
        let expected = 2.0 * std::f64::consts::PI * 28.5 * 0.05;
        assert!(
            (len - expected).abs() < 0.15 * expected,
            "{len} vs {expected}"
        );
    }

    #[test]
    fn empty_space_gives_an_empty_graph() {
        let graph = TopologicalGraph::build(&free(20, 20, &[]), &GraphConfig::default());
        assert!(graph.nodes().is_empty() && graph.edges().is_empty());
        assert_eq!(graph.nearest_node(DVec2::ZERO), None);
    }
}
