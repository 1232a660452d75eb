//! Room map R: explored free space split into room-like regions.
//!
//! A watershed over the distance-to-obstacle field: markers are the regional maxima of the
//! distance (room centres), basins meet at narrow passages (doors). Over-segmentation is
//! merged afterwards by the saddle between adjacent regions: two regions merge when the
//! passage between them is nearly as wide as the smaller one (`saddle >= merge_saddle_ratio *
//! min(peaks)`) or the smaller peak rises less than `merge_depth_m` above the saddle (h-maxima
//! dynamics); regions smaller than `min_room_area_m2` join their widest neighbour.
//!
//! Each room keeps its mask, representative view (the frame that saw most of it), frontier
//! count, adjacency, and a label with probabilities supplied by the caller (a vision-language
//! model). Ids are carried over between refreshes by overlap, so labels survive.

use std::collections::HashMap;

use glam::DVec2;
use serde::{Deserialize, Serialize};

use super::coverage::CoverageHistory;
use super::distance::{chamfer_distance, CHAMFER_UNITS_PER_CELL};
use super::grid::downsample_all;
use super::watershed::{priority_flood, regional_maxima};
use super::{CellIndex, CellRect, Frontier, Grid, GridGeometry, MapError};

/// Settings of the room segmentation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RoomMapConfig {
    /// Adjacent regions merge when their saddle clearance is at least this fraction of the
    /// smaller region's peak clearance.
    pub merge_saddle_ratio: f64,
    /// Adjacent regions merge when the smaller peak clearance exceeds the saddle by less than
    /// this, metres.
    pub merge_depth_m: f64,
    /// Regions smaller than this join a neighbour, square metres.
    pub min_room_area_m2: f64,
    /// The free-space grid is coarsened by this factor before segmentation (a coarse cell
    /// is free when all its fine cells are).
    pub downsample: u32,
}

impl Default for RoomMapConfig {
    fn default() -> Self {
        Self {
            merge_saddle_ratio: 0.75,
            merge_depth_m: 0.15,
            min_room_area_m2: 1.0,
            downsample: 2,
        }
    }
}

impl RoomMapConfig {
    /// Checks every value; the error names the field.
    pub fn validate(&self) -> Result<(), MapError> {
        let bad =
            |field: &'static str, reason: String| Err(MapError::InvalidConfig { field, reason });
        if !(0.0..=1.0).contains(&self.merge_saddle_ratio) {
            return bad(
                "merge_saddle_ratio",
                format!("must be in [0, 1], got {}", self.merge_saddle_ratio),
            );
        }
        if !(self.merge_depth_m >= 0.0 && self.merge_depth_m.is_finite()) {
            return bad(
                "merge_depth_m",
                format!("must be >= 0, got {}", self.merge_depth_m),
            );
        }
        if !(self.min_room_area_m2 >= 0.0 && self.min_room_area_m2.is_finite()) {
            return bad(
                "min_room_area_m2",
                format!("must be >= 0, got {}", self.min_room_area_m2),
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

/// Stable id of a room across refreshes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct RoomId(pub u32);

/// A distribution over room names, e.g. from a vision-language model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RoomLabel {
    probabilities: Vec<(String, f64)>,
}

impl RoomLabel {
    /// Checks that every probability is finite and non-negative with a positive sum, then
    /// normalises them to sum to one and sorts them, most likely first.
    pub fn new(probabilities: Vec<(String, f64)>) -> Result<Self, MapError> {
        let sum: f64 = probabilities.iter().map(|(_, p)| *p).sum();
        if probabilities
            .iter()
            .any(|(_, p)| !(p.is_finite() && *p >= 0.0))
            || sum.is_nan()
            || sum <= 0.0
        {
            return Err(MapError::InvalidConfig {
                field: "room label probabilities",
                reason: "must be finite, non-negative and not all zero".to_string(),
            });
        }
        let mut probabilities: Vec<(String, f64)> = probabilities
            .into_iter()
            .map(|(n, p)| (n, p / sum))
            .collect();
        probabilities.sort_by(|a, b| b.1.total_cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
        Ok(Self { probabilities })
    }

    /// `(name, probability)`, most likely first, summing to one.
    pub fn probabilities(&self) -> &[(String, f64)] {
        &self.probabilities
    }

    /// The most likely name and its probability.
    pub fn best(&self) -> Option<(&str, f64)> {
        self.probabilities.first().map(|(n, p)| (n.as_str(), *p))
    }

    /// Probability of a name (0 when absent).
    pub fn probability(&self, name: &str) -> f64 {
        self.probabilities
            .iter()
            .find(|(n, _)| n == name)
            .map_or(0.0, |(_, p)| *p)
    }
}

/// One room-like region.
#[derive(Debug, Clone, PartialEq)]
pub struct Room {
    /// Stable id.
    pub id: RoomId,
    /// The region's cells over its bounding rectangle (same cell alignment as the map).
    pub mask: Grid<bool>,
    /// Area, square metres.
    pub area_m2: f64,
    /// The cell farthest from obstacles (the region's centre), odometry frame, metres.
    pub peak_in_odom_m: DVec2,
    /// Its distance to the nearest obstacle or unexplored cell, metres.
    pub peak_clearance_m: f64,
    /// The frame that saw most of the region, with how many of its cells it saw.
    pub representative_view: Option<(u64, u32)>,
    /// Frontiers whose waypoint lies in the region.
    pub frontier_count: usize,
    /// Rooms sharing a boundary with this one.
    pub adjacent: Vec<RoomId>,
    /// Label from a vision-language model, once given.
    pub label: Option<RoomLabel>,
}

/// The room map.
#[derive(Debug, Clone)]
pub struct RoomMap {
    config: RoomMapConfig,
    rooms: Vec<Room>,
    labels: Option<Grid<u32>>,
    next_id: u32,
    target: Option<RoomId>,
}

/// The result of segmenting a free-space grid.
#[derive(Debug, Clone)]
pub struct Segmentation {
    /// Region label of every cell, 1..=count (0 outside free space).
    pub labels: Grid<u32>,
    /// Number of regions.
    pub count: u32,
    /// Chamfer distance field (see [`chamfer_distance`]).
    pub distance: Grid<u16>,
    /// `((a, b), saddle)` for adjacent regions `a < b`, saddle in chamfer units.
    pub saddles: Vec<((u32, u32), u16)>,
}

fn find(parent: &mut [u32], mut a: u32) -> u32 {
    while let Some(&p) = parent.get(a as usize) {
        if p == a {
            break;
        }
        let gp = parent.get(p as usize).copied().unwrap_or(p);
        if let Some(s) = parent.get_mut(a as usize) {
            *s = gp;
        }
        a = gp;
    }
    a
}

fn saddles_of(labels: &Grid<u32>, distance: &Grid<u16>) -> HashMap<(u32, u32), u16> {
    let (w, h) = (
        labels.width_cells() as usize,
        labels.height_cells() as usize,
    );
    let l = labels.as_slice();
    let d = distance.as_slice();
    let mut out: HashMap<(u32, u32), u16> = HashMap::new();
    let mut consider = |i: usize, j: usize| {
        let (a, b) = (
            l.get(i).copied().unwrap_or(0),
            l.get(j).copied().unwrap_or(0),
        );
        if a == 0 || b == 0 || a == b {
            return;
        }
        let s = d
            .get(i)
            .copied()
            .unwrap_or(0)
            .min(d.get(j).copied().unwrap_or(0));
        let e = out.entry((a.min(b), a.max(b))).or_insert(0);
        *e = (*e).max(s);
    };
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            if x + 1 < w {
                consider(i, i + 1);
            }
            if y + 1 < h {
                consider(i, i + w);
            }
        }
    }
    out
}

/// Splits free space into room-like regions (watershed of the distance field, then merging).
pub fn segment_rooms(free: &Grid<bool>, config: &RoomMapConfig) -> Result<Segmentation, MapError> {
    let res = free.geometry().resolution_m;
    let distance = chamfer_distance(free);
    let (mut labels, count) = regional_maxima(&distance, free)?;
    let max_d = distance.as_slice().iter().copied().max().unwrap_or(0);
    let prio_data: Vec<u16> = distance.as_slice().iter().map(|&d| max_d - d).collect();
    let priority = Grid::from_raw(*free.geometry(), prio_data)?;
    priority_flood(&priority, free, &mut labels)?;

    // Peaks and areas of the raw regions.
    let n = count as usize + 1;
    let mut peak = vec![0u16; n];
    let mut area = vec![0u64; n];
    for (&l, &d) in labels.as_slice().iter().zip(distance.as_slice()) {
        if let (Some(p), Some(a)) = (peak.get_mut(l as usize), area.get_mut(l as usize)) {
            *p = (*p).max(d);
            *a += 1;
        }
    }
    let raw_saddles = saddles_of(&labels, &distance);
    let mut edges: Vec<((u32, u32), u16)> = raw_saddles.into_iter().collect();
    edges.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    let mut parent: Vec<u32> = (0..n as u32).collect();
    let depth_units = config.merge_depth_m / res * CHAMFER_UNITS_PER_CELL as f64;
    for &((a, b), s) in &edges {
        let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
        if ra == rb {
            continue;
        }
        let pa = peak.get(ra as usize).copied().unwrap_or(0);
        let pb = peak.get(rb as usize).copied().unwrap_or(0);
        let m = pa.min(pb) as f64;
        let s = s as f64;
        if m - s <= depth_units || s >= config.merge_saddle_ratio * m {
            let (keep, gone) = if pa >= pb { (ra, rb) } else { (rb, ra) };
            if let Some(p) = parent.get_mut(gone as usize) {
                *p = keep;
            }
            let ga = area.get(gone as usize).copied().unwrap_or(0);
            if let Some(a) = area.get_mut(keep as usize) {
                *a += ga;
            }
        }
    }
    // Small regions join the neighbour with the widest passage.
    let min_cells = (config.min_room_area_m2 / (res * res)).ceil() as u64;
    loop {
        let mut best: Option<(u32, u32, u16)> = None;
        for &((a, b), s) in &edges {
            let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
            if ra == rb {
                continue;
            }
            let (aa, ab) = (
                area.get(ra as usize).copied().unwrap_or(0),
                area.get(rb as usize).copied().unwrap_or(0),
            );
            let small = if aa < min_cells && aa <= ab {
                Some((ra, rb))
            } else if ab < min_cells {
                Some((rb, ra))
            } else {
                None
            };
            if let Some((gone, keep)) = small {
                if best.is_none_or(|(_, _, bs)| s > bs) {
                    best = Some((gone, keep, s));
                }
            }
        }
        let Some((gone, keep, _)) = best else { break };
        if let Some(p) = parent.get_mut(gone as usize) {
            *p = keep;
        }
        let ga = area.get(gone as usize).copied().unwrap_or(0);
        if let Some(a) = area.get_mut(keep as usize) {
            *a += ga;
        }
    }
    // Compact labels.
    let mut compact = vec![0u32; n];
    let mut next = 0u32;
    for l in 1..n as u32 {
        let r = find(&mut parent, l);
        if compact.get(r as usize) == Some(&0) {
            next += 1;
            if let Some(c) = compact.get_mut(r as usize) {
                *c = next;
            }
        }
        let c = compact.get(r as usize).copied().unwrap_or(0);
        if let Some(cl) = compact.get_mut(l as usize) {
            *cl = c;
        }
    }
    for l in labels.as_mut_slice() {
        *l = compact.get(*l as usize).copied().unwrap_or(0);
    }
    let saddles: Vec<((u32, u32), u16)> = {
        let mut v: Vec<_> = saddles_of(&labels, &distance).into_iter().collect();
        v.sort();
        v
    };
    Ok(Segmentation {
        labels,
        count: next,
        distance,
        saddles,
    })
}

impl RoomMap {
    /// An empty room map.
    pub fn new(config: RoomMapConfig) -> Self {
        Self {
            config,
            rooms: Vec::new(),
            labels: None,
            next_id: 1,
            target: None,
        }
    }

    /// The rooms after the last refresh.
    pub fn rooms(&self) -> &[Room] {
        &self.rooms
    }

    /// One room.
    pub fn room(&self, id: RoomId) -> Option<&Room> {
        self.rooms.iter().find(|r| r.id == id)
    }

    /// Room id of every cell of the last refresh's window (0 = none).
    pub fn label_grid(&self) -> Option<&Grid<u32>> {
        self.labels.as_ref()
    }

    /// The room holding an odometry-frame point.
    pub fn room_at(&self, point_in_odom_m: DVec2) -> Option<RoomId> {
        let id = *self.labels.as_ref()?.at_odom(point_in_odom_m)?;
        (id != 0).then_some(RoomId(id))
    }

    /// Stores a label for a room (e.g. the VLM's answer on its representative view).
    pub fn set_label(&mut self, id: RoomId, label: RoomLabel) -> Result<(), MapError> {
        let room = self
            .rooms
            .iter_mut()
            .find(|r| r.id == id)
            .ok_or(MapError::UnknownRoom(id.0))?;
        room.label = Some(label);
        Ok(())
    }

    /// Selects the target-relevant room R*: the labelled room whose label scores highest
    /// under `score` (ties go to the lower id). Remembers and returns it.
    pub fn select_target_room(&mut self, score: impl Fn(&RoomLabel) -> f64) -> Option<RoomId> {
        let mut best: Option<(RoomId, f64)> = None;
        for r in &self.rooms {
            let Some(label) = &r.label else { continue };
            let s = score(label);
            if !s.is_finite() {
                continue;
            }
            if best.is_none_or(|(_, bs)| s > bs) {
                best = Some((r.id, s));
            }
        }
        self.target = best.map(|(id, _)| id);
        self.target
    }

    /// The last selected R*, if it still exists.
    pub fn target_room(&self) -> Option<RoomId> {
        self.target.filter(|id| self.room(*id).is_some())
    }

    /// Re-segments `free` (explored navigable space, a window of the map grid
    /// `map_geometry`), counts frontiers per room, finds representative views from the
    /// coverage history, and carries ids and labels over from the previous refresh.
    pub fn refresh(
        &mut self,
        free: &Grid<bool>,
        frontiers: &[Frontier],
        coverage: &CoverageHistory,
        map_geometry: &GridGeometry,
    ) -> Result<(), MapError> {
        let coarse = downsample_all(free, self.config.downsample)?;
        let seg = segment_rooms(&coarse, &self.config)?;
        let g = *coarse.geometry();
        let n = seg.count as usize + 1;
        let (w, h) = (g.width_cells as usize, g.height_cells as usize);
        let labels = seg.labels.as_slice();
        let dist = seg.distance.as_slice();

        // Per-region statistics.
        let mut rects: Vec<Option<CellRect>> = vec![None; n];
        let mut areas = vec![0u64; n];
        let mut peaks: Vec<(u16, usize)> = vec![(0, 0); n];
        for (i, &l) in labels.iter().enumerate() {
            if l == 0 {
                continue;
            }
            let c = g.cell_of_linear(i);
            let r = CellRect::of_cell(c);
            if let Some(slot) = rects.get_mut(l as usize) {
                *slot = Some(slot.map_or(r, |a| a.union(&r)));
            }
            if let Some(a) = areas.get_mut(l as usize) {
                *a += 1;
            }
            let d = dist.get(i).copied().unwrap_or(0);
            if let Some(p) = peaks.get_mut(l as usize) {
                if d > p.0 {
                    *p = (d, i);
                }
            }
        }

        // Ids carried over by overlap with the previous refresh.
        let old_ids: Vec<RoomId> = self.rooms.iter().map(|r| r.id).collect();
        let mut assigned: Vec<Option<RoomId>> = vec![None; n];
        if let Some(old) = &self.labels {
            if let Some((dx, dy)) = old.geometry().offset_of(&g) {
                let mut index_of: HashMap<u32, usize> = HashMap::new();
                for (k, id) in old_ids.iter().enumerate() {
                    index_of.insert(id.0, k);
                }
                let no = old_ids.len();
                let mut overlap = vec![0u32; n * no.max(1)];
                let ow = old.width_cells() as i64;
                let oh = old.height_cells() as i64;
                let old_data = old.as_slice();
                for y in 0..h {
                    let oy_ = y as i64 + dy;
                    if oy_ < 0 || oy_ >= oh {
                        continue;
                    }
                    for x in 0..w {
                        let ox_ = x as i64 + dx;
                        if ox_ < 0 || ox_ >= ow {
                            continue;
                        }
                        let l = labels.get(y * w + x).copied().unwrap_or(0);
                        if l == 0 {
                            continue;
                        }
                        let oid = old_data
                            .get((oy_ * ow + ox_) as usize)
                            .copied()
                            .unwrap_or(0);
                        if let Some(&k) = index_of.get(&oid) {
                            if let Some(o) = overlap.get_mut(l as usize * no + k) {
                                *o += 1;
                            }
                        }
                    }
                }
                let mut pairs: Vec<(u32, usize, usize)> = Vec::new();
                for l in 1..n {
                    for k in 0..no {
                        let o = overlap.get(l * no + k).copied().unwrap_or(0);
                        if o > 0 {
                            pairs.push((o, l, k));
                        }
                    }
                }
                pairs.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
                let mut old_taken = vec![false; no];
                for (o, l, k) in pairs {
                    let old_area = self
                        .rooms
                        .get(k)
                        .map_or(0.0, |r| r.area_m2 / (g.resolution_m * g.resolution_m));
                    let new_area = areas.get(l).copied().unwrap_or(0) as f64;
                    let enough = o as f64 >= 0.5 * old_area.min(new_area);
                    if enough && assigned.get(l) == Some(&None) && old_taken.get(k) == Some(&false)
                    {
                        if let Some(a) = assigned.get_mut(l) {
                            *a = old_ids.get(k).copied();
                        }
                        if let Some(t) = old_taken.get_mut(k) {
                            *t = true;
                        }
                    }
                }
            }
        }
        for a in assigned.iter_mut().skip(1) {
            if a.is_none() {
                *a = Some(RoomId(self.next_id));
                self.next_id += 1;
            }
        }
        let id_of = |l: u32| assigned.get(l as usize).copied().flatten();

        // Frontiers per room.
        let mut frontier_counts = vec![0usize; n];
        for f in frontiers {
            if let Some(&l) = seg.labels.at_odom(f.waypoint_in_odom_m) {
                if let Some(c) = frontier_counts.get_mut(l as usize) {
                    *c += 1;
                }
            }
        }

        // Representative views: each coverage block takes the majority label of five
        // sample points.
        let b = coverage.block_cells();
        let bw = coverage.blocks_w().max(1);
        let mut best_view: Vec<Option<(u64, u32)>> = vec![None; n];
        let mut scores = vec![0u32; n];
        let mut touched: Vec<usize> = Vec::new();
        let mut block_label = vec![u32::MAX; bw as usize * coverage.blocks_h() as usize];
        let samples = [
            (b / 2, b / 2),
            (b / 4, b / 4),
            (3 * b / 4, b / 4),
            (b / 4, 3 * b / 4),
            (3 * b / 4, 3 * b / 4),
        ];
        for frame in coverage.frames() {
            for &(block, count) in &frame.blocks {
                let Some(slot) = block_label.get_mut(block as usize) else {
                    continue;
                };
                if *slot == u32::MAX {
                    let (bx, by) = ((block % bw) * b, (block / bw) * b);
                    let mut votes: [(u32, u32); 5] = [(0, 0); 5];
                    for (sx, sy) in samples {
                        let p = map_geometry.odom_from_cell(CellIndex::new(bx + sx, by + sy));
                        let l = seg.labels.at_odom(p).copied().unwrap_or(0);
                        if l == 0 {
                            continue;
                        }
                        if let Some(v) = votes.iter_mut().find(|v| v.0 == l || v.1 == 0) {
                            v.0 = l;
                            v.1 += 1;
                        }
                    }
                    *slot = votes.iter().max_by_key(|v| v.1).map_or(0, |v| v.0);
                }
                let l = *slot;
                if l == 0 {
                    continue;
                }
                if let Some(s) = scores.get_mut(l as usize) {
                    if *s == 0 {
                        touched.push(l as usize);
                    }
                    *s += count;
                }
            }
            for &l in &touched {
                let s = scores.get(l).copied().unwrap_or(0);
                if let Some(bv) = best_view.get_mut(l) {
                    if bv.is_none_or(|(_, bs)| s > bs) {
                        *bv = Some((frame.frame_id, s));
                    }
                }
                if let Some(sc) = scores.get_mut(l) {
                    *sc = 0;
                }
            }
            touched.clear();
        }

        // Assemble rooms.
        let mut old_labels: HashMap<RoomId, Option<RoomLabel>> =
            self.rooms.drain(..).map(|r| (r.id, r.label)).collect();
        let mut adjacent: Vec<Vec<RoomId>> = vec![Vec::new(); n];
        for &((a, bb), _) in &seg.saddles {
            if let (Some(ia), Some(ib)) = (id_of(a), id_of(bb)) {
                if let Some(v) = adjacent.get_mut(a as usize) {
                    v.push(ib);
                }
                if let Some(v) = adjacent.get_mut(bb as usize) {
                    v.push(ia);
                }
            }
        }
        let res = g.resolution_m;
        let mut rooms = Vec::with_capacity(seg.count as usize);
        for l in 1..n {
            let (Some(id), Some(rect)) = (id_of(l as u32), rects.get(l).copied().flatten()) else {
                continue;
            };
            let mg = g.window(&rect)?;
            let mut mask = Vec::with_capacity(mg.cell_count());
            for y in rect.y0..rect.y1 {
                for x in rect.x0..rect.x1 {
                    mask.push(labels.get(y as usize * w + x as usize) == Some(&(l as u32)));
                }
            }
            let (pd, pi) = peaks.get(l).copied().unwrap_or((0, 0));
            let mut adj = adjacent.get(l).cloned().unwrap_or_default();
            adj.sort();
            adj.dedup();
            rooms.push(Room {
                id,
                mask: Grid::from_raw(mg, mask)?,
                area_m2: areas.get(l).copied().unwrap_or(0) as f64 * res * res,
                peak_in_odom_m: g.odom_from_cell(g.cell_of_linear(pi)),
                peak_clearance_m: pd as f64 / CHAMFER_UNITS_PER_CELL as f64 * res,
                representative_view: best_view.get(l).copied().flatten(),
                frontier_count: frontier_counts.get(l).copied().unwrap_or(0),
                adjacent: adj,
                label: old_labels.remove(&id).flatten(),
            });
        }
        rooms.sort_by_key(|r| r.id);
        let id_grid: Vec<u32> = labels
            .iter()
            .map(|&l| {
                if l == 0 {
                    0
                } else {
                    id_of(l).map_or(0, |i| i.0)
                }
            })
            .collect();
        self.labels = Some(Grid::from_raw(g, id_grid)?);
        self.rooms = rooms;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::maps::GridGeometry;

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

    /// Two 4 m x 4 m rooms side by side, joined by a 0.7 m door through a 0.2 m wall.
    fn two_rooms() -> Grid<bool> {
        free(
            180,
            90,
            &[(5, 5, 85, 85), (89, 5, 169, 85), (85, 38, 89, 52)],
        )
    }

    #[test]
    fn two_rooms_joined_by_a_door_are_two_regions() {
        let seg = segment_rooms(&two_rooms(), &RoomMapConfig::default()).unwrap();
        assert_eq!(seg.count, 2);
        let at = |x, y| *seg.labels.get(CellIndex::new(x, y)).unwrap();
        assert_ne!(at(40, 40), 0);
        assert_ne!(at(40, 40), at(130, 40));
        assert_eq!(at(10, 80), at(40, 40));
        assert_eq!(at(160, 10), at(130, 40));
        assert_eq!(seg.saddles.len(), 1);
    }

    #[test]
    fn a_single_room_with_a_bump_stays_one_region() {
        let img = free(100, 90, &[(5, 5, 85, 85), (85, 30, 90, 60)]);
        let seg = segment_rooms(&img, &RoomMapConfig::default()).unwrap();
        assert_eq!(seg.count, 1);
    }

    #[test]
    fn rooms_keep_ids_and_labels_and_find_views_and_frontiers() {
        let img = two_rooms();
        let map_geometry = GridGeometry::new(0.05, DVec2::new(-1.0, -1.0), 300, 200).unwrap();
        // The free-space window sits at cell (20, 20) of the map.
        let g = map_geometry
            .window(&CellRect {
                x0: 20,
                y0: 20,
                x1: 200,
                y1: 110,
            })
            .unwrap();
        let img = Grid::from_raw(g, img.into_raw()).unwrap();
        let mut coverage = CoverageHistory::new(&map_geometry, 8);
        // Frame 5 sees much of the left room, frame 6 a little of it and all of the right one.
        for y in 25..105 {
            for x in 25..80 {
                coverage.add(x, y);
            }
        }
        coverage.finish_frame(5);
        for y in 25..105 {
            for x in 25..30 {
                coverage.add(x, y);
            }
            for x in 110..190 {
                coverage.add(x, y);
            }
        }
        coverage.finish_frame(6);
        let frontier = Frontier {
            cells: vec![CellIndex::new(150, 60)],
            waypoint_cell: CellIndex::new(150, 60),
            waypoint_in_odom_m: map_geometry.odom_from_cell(CellIndex::new(150, 60)),
            centroid_in_odom_m: map_geometry.odom_from_cell(CellIndex::new(150, 60)),
        };
        let mut rooms = RoomMap::new(RoomMapConfig::default());
        rooms
            .refresh(
                &img,
                std::slice::from_ref(&frontier),
                &coverage,
                &map_geometry,
            )
            .unwrap();
        assert_eq!(rooms.rooms().len(), 2);
        let left = rooms
            .room_at(g.odom_from_cell(CellIndex::new(40, 40)))
            .unwrap();
        let right = rooms
            .room_at(g.odom_from_cell(CellIndex::new(130, 40)))
            .unwrap();
        let l = rooms.room(left).unwrap();
        let r = rooms.room(right).unwrap();
        assert_eq!(l.representative_view.map(|v| v.0), Some(5));
        assert_eq!(r.representative_view.map(|v| v.0), Some(6));
        assert_eq!((l.frontier_count, r.frontier_count), (0, 1));
        assert_eq!(l.adjacent, vec![right]);
        // Coarsening by two may lose one fine cell along each side.
        assert!((l.area_m2 - 16.0).abs() < 1.0, "{}", l.area_m2);
        assert!(
            (l.peak_clearance_m - 2.0).abs() < 0.2,
            "{}",
            l.peak_clearance_m
        );
        assert!(l.mask.at_odom(l.peak_in_odom_m) == Some(&true));

        let kitchen =
            RoomLabel::new(vec![("kitchen".into(), 3.0), ("bedroom".into(), 1.0)]).unwrap();
        let bedroom =
            RoomLabel::new(vec![("bedroom".into(), 0.9), ("kitchen".into(), 0.1)]).unwrap();
        assert_eq!(kitchen.best(), Some(("kitchen", 0.75)));
        rooms.set_label(left, kitchen).unwrap();
        rooms.set_label(right, bedroom).unwrap();
        assert!(rooms
            .set_label(
                RoomId(999),
                RoomLabel::new(vec![("x".into(), 1.0)]).unwrap()
            )
            .is_err());
        // "Where would a bed be?" scores rooms by P(bedroom).
        assert_eq!(
            rooms.select_target_room(|lab| lab.probability("bedroom")),
            Some(right)
        );
        assert_eq!(rooms.target_room(), Some(right));

        // Refreshing again (a grown window) keeps ids and labels.
        let big = map_geometry
            .window(&CellRect {
                x0: 10,
                y0: 10,
                x1: 210,
                y1: 120,
            })
            .unwrap();
        let mut grown = Grid::filled(big, false);
        for y in 0..90 {
            for x in 0..180 {
                if *img.get(CellIndex::new(x, y)).unwrap() {
                    *grown.get_mut(CellIndex::new(x + 10, y + 10)).unwrap() = true;
                }
            }
        }
        rooms
            .refresh(&grown, &[frontier], &coverage, &map_geometry)
            .unwrap();
        assert_eq!(
            rooms.room_at(g.odom_from_cell(CellIndex::new(40, 40))),
            Some(left)
        );
        assert_eq!(
            rooms
                .room(right)
                .unwrap()
                .label
                .as_ref()
                .and_then(|l| l.best())
                .map(|b| b.0),
            Some("bedroom")
        );
    }

    #[test]
    fn bad_label_probabilities_are_refused() {
        assert!(RoomLabel::new(vec![]).is_err());
        assert!(RoomLabel::new(vec![("a".into(), f64::NAN)]).is_err());
        assert!(RoomLabel::new(vec![("a".into(), -1.0), ("b".into(), 2.0)]).is_err());
    }
}
