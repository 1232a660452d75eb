//! Route-answer grounding: from a route answer to the selected path `p*`.
//!
//! [`ground_route_answer`] takes the nearest graph node `v_t`, builds the proposals by the
//! bounded depth-first search ([`propose_paths`]), ranks them by `rho` and keeps the
//! branch-balanced Top-B ([`rank_and_select`]), describes the kept ones ([`describe_path`])
//! and lets the matcher pick one (`p* = argmax_k LMMatch(alpha_t, phi(p_k))`). Any error
//! means "no grounding": the agent goes on without a route prior.

use sain_models::{Language, PathDescription, RouteIntentRequest, RouteMatchRequest};
use sain_types::Pose2;
use serde::{Deserialize, Serialize};

use super::describe::{describe_path, RoomLookup};
use super::ranking::{rank_and_select, ProgressField, RankedPath, RouteHints};
use super::{propose_paths, PathId, PathProposal, RouteConfig, RouteError};
use crate::maps::{NodeId, TopologicalGraph};

/// What the caller knows beside the graph and the answer. Every part is optional.
#[derive(Clone, Copy, Default)]
pub struct RouteContext<'a> {
    /// Room names along paths (the room map, or a caller's table), for the room traces.
    pub rooms: Option<&'a dyn RoomLookup>,
    /// Novelty of points (unexplored, unvisited), for the useful-progress term.
    pub progress: Option<&'a dyn ProgressField>,
    /// The room the agent is in; looked up at the agent's position when `None`.
    pub current_room: Option<&'a str>,
    /// The target category, for the matcher's room-level plausibility.
    pub target_category: Option<&'a str>,
    /// Ranking hints; read from the answer's intent ([`Language::parse_route_intent`] of the
    /// matcher) when `None`, none if that fails.
    pub hints: Option<&'a RouteHints>,
}

/// The outcome of grounding one route answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Grounding {
    /// The start node `v_t` (nearest to the agent).
    pub start_node: NodeId,
    /// The ranking hints used.
    pub hints: RouteHints,
    /// Every proposal with its key, in id order (for the trace and for drawing).
    pub proposals: Vec<RankedPath>,
    /// The Top-B shortlist `P_local`, in the order shown to the matcher.
    pub shortlist: Vec<PathId>,
    /// The descriptions `phi(p_k)` of the shortlist, as sent to the matcher.
    pub descriptions: Vec<PathDescription>,
    /// The selected path `p*`.
    pub selected: PathProposal,
    /// The matcher's reason.
    pub reason: String,
}

impl Grounding {
    /// A proposal by id.
    pub fn proposal(&self, id: PathId) -> Option<&RankedPath> {
        self.proposals
            .get(id.0 as usize)
            .filter(|r| r.path.id == id)
    }

    /// The description of the selected path.
    pub fn selected_description(&self) -> Option<&PathDescription> {
        self.descriptions
            .iter()
            .find(|d| d.id == self.selected.id.0)
    }
}

/// Grounds a route answer to a path of the graph map (see the module docs).
///
/// ```
/// use glam::DVec2;
/// use sain_core::route::{ground_route_answer, RouteConfig, RouteContext};
/// use sain_core::{CellIndex, GraphConfig, Grid, GridGeometry, TopologicalGraph};
/// use sain_models::BuiltinLanguage;
/// use sain_types::Pose2;
///
/// // A corridor along x (y 0.25..1.25 m) with a stem going +y from x = 3.25 m.
/// let mut free = Grid::filled(GridGeometry::new(0.05, DVec2::ZERO, 130, 110).unwrap(), false);
/// for (x0, y0, x1, y1) in [(5, 5, 125, 25), (55, 5, 75, 105)] {
///     for y in y0..y1 {
///         for x in x0..x1 {
///             *free.get_mut(CellIndex::new(x, y)).unwrap() = true;
///         }
///     }
/// }
/// let graph = TopologicalGraph::build(&free, &GraphConfig::default());
/// // Walking east along the corridor, before the junction.
/// let pose = Pose2::new(DVec2::new(1.5, 0.75), 0.0);
/// let grounding = ground_route_answer(
///     &graph,
///     &pose,
///     "walk two meters, then turn left",
///     &BuiltinLanguage::new(),
///     &RouteContext::default(),
///     &RouteConfig::default(),
/// )
/// .unwrap();
/// // The selected path runs up the stem.
/// assert!(grounding.selected.end_in_odom_m().unwrap().y > 4.0);
/// assert_eq!(grounding.selected.turn_count(), 1);
/// ```
pub fn ground_route_answer(
    graph: &TopologicalGraph,
    agent_pose_odom: &Pose2,
    answer_text: &str,
    matcher: &dyn Language,
    context: &RouteContext<'_>,
    config: &RouteConfig,
) -> Result<Grounding, RouteError> {
    config.validate()?;
    if !(agent_pose_odom.position_m.is_finite() && agent_pose_odom.yaw_rad.is_finite()) {
        return Err(RouteError::NonFinitePose);
    }
    let start_node = graph
        .nearest_node(agent_pose_odom.position_m)
        .ok_or(RouteError::EmptyGraph)?;
    let proposals = propose_paths(graph, start_node, config)?;
    let hints = match context.hints {
        Some(h) => h.clone(),
        None => matcher
            .parse_route_intent(&RouteIntentRequest {
                answer: answer_text.to_string(),
                current_room: context.current_room.map(str::to_string),
            })
            .map(|intent| RouteHints::from_intent(&intent))
            .unwrap_or_default(),
    };
    let (ranked, shortlist) = rank_and_select(proposals, &hints, context.progress, config);
    let descriptions: Vec<PathDescription> = shortlist
        .iter()
        .filter_map(|id| ranked.get(id.0 as usize))
        .map(|r| describe_path(&r.path, agent_pose_odom, context.rooms, config))
        .collect();
    let current_room = context.current_room.map(str::to_string).or_else(|| {
        context
            .rooms
            .and_then(|r| r.room_label_at(agent_pose_odom.position_m))
    });
    let request = RouteMatchRequest {
        answer: answer_text.to_string(),
        paths: descriptions.clone(),
        current_room,
        target: context.target_category.map(str::to_string),
    };
    let matched = matcher.match_route(&request)?;
    let chosen = PathId(matched.path_id);
    if !shortlist.contains(&chosen) {
        return Err(RouteError::UnknownPathId(matched.path_id));
    }
    let selected = ranked
        .get(chosen.0 as usize)
        .filter(|r| r.path.id == chosen)
        .map(|r| r.path.clone())
        .ok_or(RouteError::UnknownPathId(matched.path_id))?;
    Ok(Grounding {
        start_node,
        hints,
        proposals: ranked,
        shortlist,
        descriptions,
        selected,
        reason: matched.reason,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::maps::{GraphConfig, Grid, GridGeometry};
    use crate::route::proposals::tests::{branch_node, t_junction};
    use crate::route::{RouteMemory, SessionEnd};
    use glam::DVec2;
    use sain_models::BuiltinLanguage;
    use std::f64::consts::FRAC_PI_2;

    fn ground(
        graph: &TopologicalGraph,
        pose: &Pose2,
        answer: &str,
        context: &RouteContext<'_>,
    ) -> Grounding {
        ground_route_answer(
            graph,
            pose,
            answer,
            &BuiltinLanguage::new(),
            context,
            &RouteConfig::default(),
        )
        .unwrap()
    }

    #[test]
    fn turn_left_selects_the_left_branch_of_a_t_junction() {
        // At the junction facing the bar (-y): +x is left, -x is right.
        let graph = t_junction();
        let start = branch_node(&graph);
        let pose = Pose2::new(graph.node(start).unwrap().position_in_odom_m, -FRAC_PI_2);
        let context = RouteContext::default();
        let g = ground(
            &graph,
            &pose,
            "turn left and go down the corridor",
            &context,
        );
        assert_eq!(g.start_node, start);
        assert_eq!(g.shortlist.len(), 3);
        assert_eq!(g.descriptions.len(), 3);
        assert!(
            g.selected.end_in_odom_m().unwrap().x > 5.0,
            "{:?}",
            g.selected
        );
        assert!(g
            .selected_description()
            .unwrap()
            .text
            .contains("initial turn left"));
        assert_eq!(g.proposal(g.selected.id).unwrap().path, g.selected);
        let g = ground(
            &graph,
            &pose,
            "turn right and go down the corridor",
            &context,
        );
        assert!(
            g.selected.end_in_odom_m().unwrap().x < 1.5,
            "{:?}",
            g.selected
        );
        let g = ground(&graph, &pose, "turn around and walk to the end", &context);
        assert!(
            g.selected.end_in_odom_m().unwrap().y > 4.0,
            "{:?}",
            g.selected
        );
    }

    /// Rooms of the T junction: a kitchen at the west end of the bar, a bathroom at its east
    /// end, the rest (junction and stem) a hallway.
    fn rooms(p: DVec2) -> Option<String> {
        let name = if p.y < 1.5 && p.x < 2.0 {
            "kitchen"
        } else if p.y < 1.5 && p.x > 4.5 {
            "bathroom"
        } else {
            "hallway"
        };
        Some(name.to_string())
    }

    #[test]
    fn turn_around_into_the_kitchen_selects_the_path_that_reaches_it() {
        // In the stem facing away from the junction (+y): both arms of the bar lie behind.
        let graph = t_junction();
        let pose = Pose2::new(DVec2::new(3.25, 2.5), FRAC_PI_2);
        let context = RouteContext {
            rooms: Some(&rooms),
            target_category: Some("cup"),
            ..Default::default()
        };
        let g = ground(
            &graph,
            &pose,
            "turn around and go into the kitchen",
            &context,
        );
        let cues = g.selected_description().unwrap().cues.clone().unwrap();
        assert!(cues.rooms.contains(&"kitchen".to_string()), "{cues:?}");
        assert!(cues.initial_turn_rad.abs() > 2.5, "{cues:?}");
        assert!(g.selected.end_in_odom_m().unwrap().x < 2.0);
        // Both arms were candidates, and the other room selects the other arm.
        let g = ground(
            &graph,
            &pose,
            "turn around and go into the bathroom",
            &context,
        );
        assert!(
            g.selected.end_in_odom_m().unwrap().x > 4.5,
            "{:?}",
            g.selected
        );
        // Going on ahead selects the stem.
        let g = ground(&graph, &pose, "keep going straight", &context);
        assert!(
            g.selected.end_in_odom_m().unwrap().y > 4.0,
            "{:?}",
            g.selected
        );
        // Every proposal is kept for the trace, more than were shown.
        assert!(g.proposals.len() > g.shortlist.len());
    }

    #[test]
    fn grounding_starts_a_session_that_completes_at_the_end() {
        let graph = t_junction();
        let start = branch_node(&graph);
        let pose = Pose2::new(graph.node(start).unwrap().position_in_odom_m, -FRAC_PI_2);
        let config = RouteConfig::default();
        let g = ground(&graph, &pose, "turn left", &RouteContext::default());
        let mut memory = RouteMemory::new();
        memory.start(g.selected.clone(), &config);
        let end = g.selected.end_in_odom_m().unwrap();
        assert_eq!(memory.update(pose.position_m), None);
        assert_eq!(memory.update(end), Some(SessionEnd::ReachedEnd));
    }

    #[test]
    fn a_dense_graph_is_grounded_with_every_branch_shown() {
        let graph = crate::route::proposals::tests::lattice();
        let pose = Pose2::new(DVec2::new(5.0, 5.0), 0.0);
        let novelty = |p: DVec2| if p.x > 7.0 { 1.0 } else { 0.0 };
        let context = RouteContext {
            progress: Some(&novelty),
            ..Default::default()
        };
        let g = ground(
            &graph,
            &pose,
            "turn right and walk about three meters",
            &context,
        );
        let branches: std::collections::BTreeSet<_> =
            g.proposals.iter().map(|r| r.path.first_branch).collect();
        let shown: std::collections::BTreeSet<_> = g
            .shortlist
            .iter()
            .map(|id| g.proposal(*id).unwrap().path.first_branch)
            .collect();
        assert_eq!(branches, shown);
        assert!(g.shortlist.len() <= 2 * branches.len());
        let cues = g.selected_description().unwrap().cues.clone().unwrap();
        assert_eq!(
            sain_models::Heading::of_angle(cues.initial_turn_rad),
            sain_models::Heading::Right
        );
        assert_eq!(g.hints.target_length_m, Some(3.0));
    }

    #[test]
    fn failures_mean_no_grounding() {
        let graph = t_junction();
        let pose = Pose2::new(DVec2::new(3.25, 0.75), 0.0);
        let builtin = BuiltinLanguage::new();
        let config = RouteConfig::default();
        let context = RouteContext::default();
        // An answer without route cues.
        let err = ground_route_answer(&graph, &pose, "I am not sure", &builtin, &context, &config)
            .unwrap_err();
        assert!(matches!(err, RouteError::Matcher(_)), "{err:?}");
        // An empty graph.
        let empty = TopologicalGraph::build(
            &Grid::filled(GridGeometry::new(0.05, DVec2::ZERO, 20, 20).unwrap(), false),
            &GraphConfig::default(),
        );
        let err = ground_route_answer(&empty, &pose, "turn left", &builtin, &context, &config)
            .unwrap_err();
        assert_eq!(err, RouteError::EmptyGraph);
        let bad_pose = Pose2::new(DVec2::new(f64::NAN, 0.0), 0.0);
        let err = ground_route_answer(&graph, &bad_pose, "turn left", &builtin, &context, &config)
            .unwrap_err();
        assert_eq!(err, RouteError::NonFinitePose);
    }
}
