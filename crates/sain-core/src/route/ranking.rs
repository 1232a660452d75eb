//! The ranking key `rho` and branch-balanced Top-B selection.
//!
//! `rho(p)` is a weighted sum of four terms, each in `[0, 1]`:
//! - **target-length compatibility** `exp(-|L - L_target| / length_scale_m)`, where
//!   `L_target` is the distance the answer states, else `default_target_length_m`;
//! - **turn count** `1 / (1 + |turns - wanted|)`, where `wanted` is the number of later
//!   turns the answer states (0 when none: simpler paths first);
//! - **useful progress**: metres of the path weighted by the caller's novelty field (how
//!   unexplored or unvisited a point is, in `[0, 1]`), or without a field the straight-line
//!   displacement from the start, divided by `max_path_length_m` and clipped to 1;
//! - **turn evidence**: the fraction of the answer's later turns (left/right/around, in
//!   order) that the path's significant turns repeat; 0.5 when the answer states none.
//!
//! `P_local = union over branches u of Top_B(G_u; rho)`: the `B` best paths of every
//! outgoing branch, so every branch with a proposal stays a candidate.

use std::collections::BTreeMap;

use glam::DVec2;
use sain_models::{Heading, RouteIntent};
use serde::{Deserialize, Serialize};

use super::polyline::{polyline_length_m, resample};
use super::{PathId, PathProposal, RouteConfig};

/// Turn evidence when the answer states no later turn.
pub const NEUTRAL_TURN_EVIDENCE: f64 = 0.5;

/// How novel (unexplored, unvisited, far from explored area) a point is, in `[0, 1]`.
///
/// Implemented for closures `Fn(DVec2) -> f64`.
pub trait ProgressField {
    /// Novelty at a point of the odometry frame, in `[0, 1]` (values outside are clipped).
    fn novelty_at(&self, point_in_odom_m: DVec2) -> f64;
}

impl<F: Fn(DVec2) -> f64> ProgressField for F {
    fn novelty_at(&self, point_in_odom_m: DVec2) -> f64 {
        self(point_in_odom_m)
    }
}

/// What the answer says that ranking can use before matching.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RouteHints {
    /// The walking distance the answer states, metres.
    pub target_length_m: Option<f64>,
    /// Turns the answer states after the first heading, in order (never `Straight`).
    pub later_turns: Vec<TurnDirection>,
}

/// Direction of a turn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TurnDirection {
    /// Counter-clockwise.
    Left,
    /// Clockwise.
    Right,
    /// A half turn.
    Around,
}

impl TurnDirection {
    /// The direction of a heading change (CCW positive), or `None` for a straight one, with
    /// the route matcher's classes ([`Heading::of_angle`]).
    pub fn of_angle(angle_rad: f64) -> Option<TurnDirection> {
        Self::of_heading(Heading::of_angle(angle_rad))
    }

    /// The direction of a heading class (`None` for straight).
    pub fn of_heading(heading: Heading) -> Option<TurnDirection> {
        match heading {
            Heading::Left => Some(TurnDirection::Left),
            Heading::Right => Some(TurnDirection::Right),
            Heading::Around => Some(TurnDirection::Around),
            Heading::Straight => None,
        }
    }
}

impl RouteHints {
    /// The stated distance and later turns of a route answer's intent.
    pub fn from_intent(intent: &RouteIntent) -> Self {
        Self {
            target_length_m: intent.distance_m.filter(|d| d.is_finite() && *d > 0.0),
            later_turns: intent
                .later_turns
                .iter()
                .copied()
                .filter_map(TurnDirection::of_heading)
                .collect(),
        }
    }
}

/// The terms of `rho` for one path and their weighted sum.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RankKey {
    /// Target-length compatibility, `[0, 1]`.
    pub length: f64,
    /// Turn-count agreement, `[0, 1]`.
    pub turn_count: f64,
    /// Useful progress, `[0, 1]`.
    pub progress: f64,
    /// Turn evidence, `[0, 1]`.
    pub turn_evidence: f64,
    /// The weighted sum `rho` (higher ranks first).
    pub total: f64,
}

/// Useful progress of a path, metres: novelty-weighted length, or the net displacement
/// without a field.
pub fn useful_progress_m(
    path: &PathProposal,
    field: Option<&dyn ProgressField>,
    spacing_m: f64,
) -> f64 {
    match field {
        None => match (path.start_in_odom_m(), path.end_in_odom_m()) {
            (Some(a), Some(b)) => a.distance(b),
            _ => 0.0,
        },
        Some(field) => {
            let samples = resample(&path.polyline_in_odom_m, spacing_m);
            samples
                .windows(2)
                .map(|w| match w {
                    [a, b] => {
                        let novelty = field.novelty_at(a.lerp(*b, 0.5));
                        let novelty = if novelty.is_nan() {
                            0.0
                        } else {
                            novelty.clamp(0.0, 1.0)
                        };
                        novelty * polyline_length_m(w)
                    }
                    _ => 0.0,
                })
                .sum()
        }
    }
}

/// The key `rho` of one path.
pub fn rank_key(
    path: &PathProposal,
    hints: &RouteHints,
    field: Option<&dyn ProgressField>,
    config: &RouteConfig,
) -> RankKey {
    let target = hints
        .target_length_m
        .unwrap_or(config.default_target_length_m);
    let length = (-(path.length_m - target).abs() / config.length_scale_m).exp();
    let wanted = hints.later_turns.len();
    let turn_count = 1.0 / (1.0 + path.turn_count().abs_diff(wanted) as f64);
    let progress = (useful_progress_m(path, field, config.sample_spacing_m)
        / config.max_path_length_m)
        .clamp(0.0, 1.0);
    let turn_evidence = if hints.later_turns.is_empty() {
        NEUTRAL_TURN_EVIDENCE
    } else {
        let path_turns = path
            .turns
            .iter()
            .filter_map(|t| TurnDirection::of_angle(t.angle_rad));
        let matched = hints
            .later_turns
            .iter()
            .zip(path_turns)
            .filter(|(a, b)| **a == *b)
            .count();
        matched as f64 / hints.later_turns.len() as f64
    };
    let w = &config.weights;
    let total = w.length * length
        + w.turn_count * turn_count
        + w.progress * progress
        + w.turn_evidence * turn_evidence;
    RankKey {
        length,
        turn_count,
        progress,
        turn_evidence,
        total: if total.is_nan() { 0.0 } else { total },
    }
}

/// Branch-balanced Top-B: the indices of the `budget` highest-scored items of every group,
/// groups in ascending key order, each group best first (ties to the lower index).
pub fn top_per_group<T, G: Ord>(
    items: &[T],
    group: impl Fn(&T) -> G,
    score: impl Fn(&T) -> f64,
    budget: usize,
) -> Vec<usize> {
    let mut groups: BTreeMap<G, Vec<usize>> = BTreeMap::new();
    for (k, item) in items.iter().enumerate() {
        groups.entry(group(item)).or_default().push(k);
    }
    let mut out = Vec::new();
    for (_, mut members) in groups {
        members.sort_by(|&a, &b| {
            let (sa, sb) = (
                items.get(a).map(&score).unwrap_or(f64::MIN),
                items.get(b).map(&score).unwrap_or(f64::MIN),
            );
            sb.total_cmp(&sa).then(a.cmp(&b))
        });
        out.extend(members.into_iter().take(budget));
    }
    out
}

/// A proposal with its key.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RankedPath {
    /// The proposal.
    pub path: PathProposal,
    /// Its ranking key.
    pub key: RankKey,
}

/// Ranks every proposal and returns them (in id order) with the Top-B shortlist `P_local`.
pub fn rank_and_select(
    proposals: Vec<PathProposal>,
    hints: &RouteHints,
    field: Option<&dyn ProgressField>,
    config: &RouteConfig,
) -> (Vec<RankedPath>, Vec<PathId>) {
    let ranked: Vec<RankedPath> = proposals
        .into_iter()
        .map(|path| {
            let key = rank_key(&path, hints, field, config);
            RankedPath { path, key }
        })
        .collect();
    let shortlist = top_per_group(
        &ranked,
        |r| r.path.first_branch,
        |r| r.key.total,
        config.per_branch_budget,
    )
    .into_iter()
    .filter_map(|k| ranked.get(k).map(|r| r.path.id))
    .collect();
    (ranked, shortlist)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::route::proposals::tests::{branch_node, t_junction};
    use crate::route::{propose_paths, BranchId, PathEnd, PathTurn};
    use crate::NodeId;
    use sain_models::Language;
    use std::collections::BTreeSet;

    fn straight_path(id: u32, branch: u32, length_m: f64, turns: &[f64]) -> PathProposal {
        PathProposal {
            id: PathId(id),
            first_branch: BranchId(branch),
            nodes: Vec::new(),
            polyline_in_odom_m: vec![DVec2::ZERO, DVec2::new(length_m, 0.0)],
            length_m,
            turns: turns
                .iter()
                .map(|&a| PathTurn {
                    node: NodeId(0),
                    arc_m: 1.0,
                    angle_rad: a,
                })
                .collect(),
            end: PathEnd::Leaf,
        }
    }

    #[test]
    fn top_b_keeps_every_group_best_first() {
        let items = [(0, 1.0), (0, 3.0), (1, 0.1), (0, 2.0), (2, 5.0), (2, 5.0)];
        let picked = top_per_group(&items, |i| i.0, |i| i.1, 2);
        assert_eq!(picked, vec![1, 3, 2, 4, 5]);
        assert_eq!(top_per_group(&items, |i| i.0, |i| i.1, 1), vec![1, 2, 4]);
    }

    #[test]
    fn length_compatibility_follows_the_stated_distance() {
        let config = RouteConfig::default();
        let short = straight_path(0, 0, 2.0, &[]);
        let long = straight_path(1, 0, 6.0, &[]);
        let two = RouteHints {
            target_length_m: Some(2.0),
            ..Default::default()
        };
        let six = RouteHints {
            target_length_m: Some(6.0),
            ..Default::default()
        };
        assert!(
            rank_key(&short, &two, None, &config).length
                > rank_key(&long, &two, None, &config).length
        );
        assert!(
            rank_key(&long, &six, None, &config).length
                > rank_key(&short, &six, None, &config).length
        );
        assert!((rank_key(&short, &two, None, &config).length - 1.0).abs() < 1e-12);
    }

    #[test]
    fn turn_terms_follow_the_answer() {
        let config = RouteConfig::default();
        let left = 90f64.to_radians();
        let plain = straight_path(0, 0, 4.0, &[]);
        let then_left = straight_path(1, 0, 4.0, &[left]);
        let then_right = straight_path(2, 0, 4.0, &[-left]);
        let none = RouteHints::default();
        // No stated turn: fewer turns rank higher; evidence is neutral.
        let (a, b) = (
            rank_key(&plain, &none, None, &config),
            rank_key(&then_left, &none, None, &config),
        );
        assert!(a.turn_count > b.turn_count && a.total > b.total);
        assert_eq!(a.turn_evidence, NEUTRAL_TURN_EVIDENCE);
        // "... then turn left": the path turning left has the evidence and the count.
        let intent = sain_models::BuiltinLanguage::new()
            .parse_route_intent(&sain_models::RouteIntentRequest {
                answer: "walk 2 meters, then turn left".into(),
                current_room: None,
            })
            .unwrap();
        let hints = RouteHints::from_intent(&intent);
        assert_eq!(hints.later_turns, vec![TurnDirection::Left]);
        let keys: Vec<RankKey> = [&plain, &then_left, &then_right]
            .iter()
            .map(|p| rank_key(p, &hints, None, &config))
            .collect();
        assert_eq!(keys[1].turn_evidence, 1.0);
        assert_eq!(keys[2].turn_evidence, 0.0);
        assert!(keys[1].total > keys[0].total && keys[1].total > keys[2].total);
    }

    #[test]
    fn progress_reads_the_callers_field() {
        let config = RouteConfig::default();
        let p = straight_path(0, 0, 4.0, &[]);
        // Novel only beyond x = 3 m: one metre of useful progress.
        let field = |q: DVec2| if q.x > 3.0 { 1.0 } else { 0.0 };
        let m = useful_progress_m(&p, Some(&field), config.sample_spacing_m);
        assert!((m - 1.0).abs() < 0.2, "{m}");
        assert!((useful_progress_m(&p, None, 0.25) - 4.0).abs() < 1e-12);
        let k = rank_key(&p, &RouteHints::default(), Some(&field), &config);
        assert!((k.progress - m / config.max_path_length_m).abs() < 1e-12);
    }

    #[test]
    fn top_b_on_a_t_junction_keeps_every_branch() {
        let graph = t_junction();
        // From the west arm there are two branches: west (1 path) and east (3 paths through
        // the junction).
        let start = graph.nearest_node(DVec2::new(1.5, 0.75)).unwrap();
        let config = RouteConfig {
            per_branch_budget: 1,
            ..Default::default()
        };
        let proposals = propose_paths(&graph, start, &config).unwrap();
        let all_branches: BTreeSet<BranchId> = proposals.iter().map(|p| p.first_branch).collect();
        let (ranked, shortlist) = rank_and_select(proposals, &RouteHints::default(), None, &config);
        assert!(ranked.len() > shortlist.len());
        let kept: BTreeSet<BranchId> = shortlist
            .iter()
            .map(|id| ranked[id.0 as usize].path.first_branch)
            .collect();
        assert_eq!(kept, all_branches);
        assert_eq!(shortlist.len(), all_branches.len());
        // Each kept path is the best of its branch.
        for id in &shortlist {
            let r = &ranked[id.0 as usize];
            for other in ranked
                .iter()
                .filter(|o| o.path.first_branch == r.path.first_branch)
            {
                assert!(other.key.total <= r.key.total);
            }
        }
        // From the junction itself, with B = 2, all three arms stay.
        let start = branch_node(&graph);
        let config = RouteConfig::default();
        let proposals = propose_paths(&graph, start, &config).unwrap();
        let (ranked, shortlist) = rank_and_select(proposals, &RouteHints::default(), None, &config);
        let kept: BTreeSet<BranchId> = shortlist
            .iter()
            .map(|id| ranked[id.0 as usize].path.first_branch)
            .collect();
        assert_eq!(kept.len(), 3);
    }
}
