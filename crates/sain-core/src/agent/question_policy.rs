//! The question policy: which question, if any, the agent asks this step.

use glam::DVec2;
use sain_models::CandidateLabel;
use sain_types::{Pose2, QuestionKind};

use super::config::{AgentConfig, Policy};
use super::episode::Episode;
use crate::maps::{NodeKind, ObjectId};

/// A question the policy wants to ask.
pub(super) struct QuestionPlan {
    /// Its kind.
    pub kind: QuestionKind,
    /// The candidate a disambiguation question is about.
    pub candidate: Option<ObjectId>,
    /// The branch node a route question is asked at, odometry frame.
    pub node_in_odom_m: Option<DVec2>,
}

/// The dialogue policy: information at the start (or when the facts are insufficient),
/// disambiguation for a close, stable, visible pending candidate, route at an unqueried branch
/// node while nothing is confirmed.
pub(super) fn choose_question(
    ep: &Episode,
    config: &AgentConfig,
    pose: &Pose2,
    step_index: u32,
    seen: &[ObjectId],
) -> Option<QuestionPlan> {
    if config.policy != Policy::Sain || ep.dialogue.awaiting.is_some() {
        return None;
    }
    let d = &config.dialogue;
    let ledger = &ep.dialogue.ledger;
    let can = |kind| ledger.can_ask(kind, &d.budget);
    let here = pose.position_m;
    let confirmed = !ep
        .candidates
        .with_label(CandidateLabel::Confirmed, here)
        .is_empty();
    // Information.
    if can(QuestionKind::Information) && !confirmed {
        let first = ledger.information == 0;
        let insufficient = ep.dialogue.facts.known_attributes().len() < d.min_known_attributes;
        if first || insufficient {
            return Some(QuestionPlan {
                kind: QuestionKind::Information,
                candidate: None,
                node_in_odom_m: None,
            });
        }
    }
    // Disambiguation.
    if can(QuestionKind::Disambiguation) && !confirmed {
        let close = ep
            .candidates
            .with_label(CandidateLabel::Pending, here)
            .into_iter()
            .find(|(id, dist)| {
                let notes = ep.candidates.notes.get(id);
                *dist <= d.disambiguation_range_m
                    && seen.contains(id)
                    && notes
                        .is_some_and(|n| !n.asked && n.frames_seen >= d.disambiguation_min_frames)
            });
        if let Some((id, _)) = close {
            return Some(QuestionPlan {
                kind: QuestionKind::Disambiguation,
                candidate: Some(id),
                node_in_odom_m: None,
            });
        }
    }
    // Route.
    if can(QuestionKind::Route) && !confirmed && ep.execution.spin_left == 0 {
        let gap_ok = ep
            .dialogue
            .last_route_step
            .is_none_or(|s| step_index.saturating_sub(s) >= d.route_min_gap_steps);
        let session_ok = !d.route_waits_for_session_end || ep.maps.route.active().is_none();
        let heading_to_pending = ep.execution.pending_visit.is_some();
        if gap_ok && session_ok && !heading_to_pending {
            let graph = ep.maps.graph.as_ref()?;
            let node = graph.nearest_node_where(here, |n| n.kind == NodeKind::Branch)?;
            let p = graph.node(node)?.position_in_odom_m;
            let unqueried = ep
                .dialogue
                .queried_nodes_in_odom_m
                .iter()
                .all(|q| q.distance(p) > d.queried_node_radius_m);
            if p.distance(here) <= d.branch_radius_m && unqueried {
                return Some(QuestionPlan {
                    kind: QuestionKind::Route,
                    candidate: None,
                    node_in_odom_m: Some(p),
                });
            }
        }
    }
    None
}
