//! Answer compilation: an oracle answer becomes state.
//!
//! - An information answer merges into the target facts `F_tar` (and drops the cached room
//!   relevance, which depends on them).
//! - A disambiguation answer labels its candidate (an oracle "no" is final and ends a visit
//!   to it); an answer that is neither yes nor no changes nothing.
//! - A route answer is grounded on a freshly built graph map: the matcher's path `p*`, or a
//!   corridor along the stated heading ([`super::route_fallback`]), becomes a route session
//!   with its corridor (the route mask) and history corridor (the history field). The
//!   answer's intent ([`sain_models::Language::parse_route_intent`]) gives the ranking hints
//!   and the stated heading; a failed parse is "no intent" (no hints, no heading).

use glam::DVec2;
use sain_models::{CandidateLabel, ModelSet, Operation, RouteIntentRequest};
use sain_types::{Pose2, QuestionKind};

use super::candidates::CandidateTracker;
use super::config::AgentConfig;
use super::dialogue::{label_of_yes_no, AwaitingAnswer, DialogueState};
use super::execution::Execution;
use super::frame_update::RoomBeliefs;
use super::route_fallback::{choose_route, heading_corridor, RouteChoice};
use super::sain_agent::AgentMaps;
use super::trace::{AnswerEffect, ModelFailure};
use crate::maps::{ObstacleMap, TopologicalGraph};
use crate::route::heading::{stated_heading, HEADING_PATH_ID};
use crate::route::{ground_route_answer, RouteContext, RouteHints};

/// What answer compilation works on: the parts of the episode an answer can change.
pub(super) struct AnswerCompiler<'a> {
    /// The maps and route memory: a route answer rebuilds the graph map and starts a route
    /// session with its corridors.
    pub maps: &'a mut AgentMaps,
    /// The candidates: a disambiguation answer labels one.
    pub candidates: &'a mut CandidateTracker,
    /// The target facts an information answer merges into.
    pub dialogue: &'a mut DialogueState,
    /// Goals and the pending visit: a "no" ends the visit, a route session clears the goal.
    pub execution: &'a mut Execution,
    /// The room relevance, dropped when the facts change.
    pub rooms: &'a mut RoomBeliefs,
    /// Times the heading fallback fired in this episode.
    pub heading_fallbacks: &'a mut u32,
    /// Step at which the current route session started.
    pub route_started_step: &'a mut u32,
}

/// An answer to compile: the question it answers, its text, and where and when the agent
/// heard it.
pub(super) struct HeardAnswer<'a> {
    /// The question.
    pub question: &'a AwaitingAnswer,
    /// The answer.
    pub text: &'a str,
    /// The agent's pose, odometry frame.
    pub pose: Pose2,
    /// The observation's counted-step index.
    pub step_index: u32,
}

/// Turns an answer into state: facts, a route session, or a candidate label.
pub(super) fn compile_answer(
    ep: &mut AnswerCompiler<'_>,
    config: &AgentConfig,
    models: &ModelSet,
    heard: &HeardAnswer<'_>,
    errors: &mut Vec<ModelFailure>,
) -> Option<AnswerEffect> {
    let (question, answer) = (heard.question, heard.text);
    match question.kind {
        QuestionKind::Information => {
            if let Err(e) =
                ep.dialogue
                    .compile_information(models.language.as_ref(), &question.text, answer)
            {
                errors.push(ModelFailure::new(Operation::AnswerToFacts, &e));
                return None;
            }
            ep.rooms.relevance = None;
            Some(AnswerEffect::Facts {
                facts: ep.dialogue.facts.to_line(),
            })
        }
        QuestionKind::Disambiguation => {
            let id = question.candidate?;
            let label = label_of_yes_no(answer)?;
            ep.candidates.set_label(id, label);
            if label == CandidateLabel::Rejected {
                ep.execution.pending_visit = None;
                ep.execution.motion.clear_goal();
            }
            Some(AnswerEffect::Label {
                candidate: id,
                label,
            })
        }
        QuestionKind::Route => compile_route_answer(ep, config, models, heard, errors),
    }
}

/// Grounds a route answer and starts a route session on the chosen path (`None` only if the
/// session store lost the session it just started).
fn compile_route_answer(
    ep: &mut AnswerCompiler<'_>,
    config: &AgentConfig,
    models: &ModelSet,
    heard: &HeardAnswer<'_>,
    errors: &mut Vec<ModelFailure>,
) -> Option<AnswerEffect> {
    let (pose, answer) = (&heard.pose, heard.text);
    let Some(free) = ep.maps.obstacles.navigable_window(2) else {
        return Some(AnswerEffect::RouteUngrounded {
            reason: "nothing explored yet".into(),
        });
    };
    let graph = TopologicalGraph::build(&free, &config.maps.graph);
    let rooms = &ep.maps.rooms;
    let room_name = |p: DVec2| -> Option<String> {
        let r = rooms.room(rooms.room_at(p)?)?;
        r.label.as_ref()?.best().map(|(n, _)| n.to_string())
    };
    let obstacles = &ep.maps.obstacles;
    let novelty = |p: DVec2| -> f64 { unexplored_fraction(obstacles, p, 1.5) };
    let current_room = room_name(pose.position_m);
    // The answer's intent, as the language model reads it: ranking hints and the stated
    // heading. A failure reads as "no intent".
    let intent = match models.language.parse_route_intent(&RouteIntentRequest {
        answer: answer.to_string(),
        current_room: current_room.clone(),
    }) {
        Ok(intent) => Some(intent),
        Err(e) => {
            errors.push(ModelFailure::new(Operation::ParseRouteIntent, &e));
            None
        }
    };
    let hints = intent
        .as_ref()
        .map(RouteHints::from_intent)
        .unwrap_or_default();
    let context = RouteContext {
        rooms: Some(&room_name),
        progress: Some(&novelty),
        current_room: current_room.as_deref(),
        target_category: ep.dialogue.facts.category.as_deref(),
        hints: Some(&hints),
    };
    let grounding = ground_route_answer(
        &graph,
        pose,
        answer,
        models.language.as_ref(),
        &context,
        &config.route,
    );
    ep.maps.graph = Some(graph);
    let stated = intent.as_ref().and_then(stated_heading);
    let (path, reason) = match choose_route(grounding, stated, config.route.heading_fallback) {
        RouteChoice::Matched { path, reason } => (path, reason),
        RouteChoice::AlongHeading { heading, reason } => {
            *ep.heading_fallbacks += 1;
            (
                heading_corridor(&heading, &ep.maps.obstacles, pose, &config.route),
                reason,
            )
        }
        RouteChoice::Ungrounded { reason } => {
            return Some(AnswerEffect::RouteUngrounded { reason })
        }
    };
    let path_id = (path.id != HEADING_PATH_ID).then_some(path.id.0);
    let id = ep.maps.route.start(path, &config.route);
    *ep.route_started_step = heard.step_index;
    let session = ep.maps.route.sessions().get(id.0 as usize)?;
    let corridor = session.corridor.centreline_in_odom_m.clone();
    let history = session.history_corridor.centreline_in_odom_m.clone();
    let corridor_length_m = session.corridor.length_m();
    ep.maps.route_mask.set_corridor(&corridor, &config.scoring);
    ep.maps.history.add_corridor(&history, &config.scoring);
    ep.execution.clear_goal();
    Some(AnswerEffect::Route {
        path_id,
        reason,
        corridor_length_m,
    })
}

/// Share of unexplored cells in a square of half-side `radius_m` around a point (sampled
/// every 0.25 m).
fn unexplored_fraction(map: &ObstacleMap, centre_in_odom_m: DVec2, radius_m: f64) -> f64 {
    let g = map.geometry();
    let n = (radius_m / 0.25).round().max(1.0) as i32;
    let (mut total, mut unknown) = (0u32, 0u32);
    for dy in -n..=n {
        for dx in -n..=n {
            let p = centre_in_odom_m + 0.25 * DVec2::new(dx as f64, dy as f64);
            total += 1;
            match g.cell_from_odom(p) {
                Some(c) if map.is_explored(c) => {}
                _ => unknown += 1,
            }
        }
    }
    if total == 0 {
        0.0
    } else {
        unknown as f64 / total as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::episode::Episode;
    use crate::agent::execution::PendingVisit;
    use crate::agent::test_support::{blank_observation, language_only};
    use crate::maps::ObjectId;

    fn episode() -> Episode {
        Episode::new(&AgentConfig::default(), Some("chair".into())).unwrap()
    }

    fn asked(kind: QuestionKind, candidate: Option<ObjectId>) -> AwaitingAnswer {
        AwaitingAnswer {
            kind,
            text: "a question".into(),
            candidate,
        }
    }

    fn compile(ep: &mut Episode, question: &AwaitingAnswer, answer: &str) -> Option<AnswerEffect> {
        let obs = blank_observation(5);
        let heard = HeardAnswer {
            question,
            text: answer,
            pose: obs.odom_pose,
            step_index: obs.step_index,
        };
        let mut errors = Vec::new();
        compile_answer(
            &mut ep.answer_compiler(),
            &AgentConfig::default(),
            &language_only(),
            &heard,
            &mut errors,
        )
    }

    #[test]
    fn an_information_answer_merges_facts_and_drops_the_room_relevance() {
        let mut ep = episode();
        ep.rooms.relevance = Some(vec![("kitchen".into(), 1.0)]);
        let effect = compile(
            &mut ep,
            &asked(QuestionKind::Information, None),
            "It is a red chair in the kitchen.",
        );
        match effect {
            Some(AnswerEffect::Facts { facts }) => assert!(facts.contains("red"), "{facts}"),
            other => panic!("{other:?}"),
        }
        assert!(ep.rooms.relevance.is_none());
    }

    #[test]
    fn a_disambiguation_answer_needs_a_candidate_and_a_yes_or_no() {
        let mut ep = episode();
        let no_candidate = asked(QuestionKind::Disambiguation, None);
        assert_eq!(compile(&mut ep, &no_candidate, "Yes."), None);
        let about = asked(QuestionKind::Disambiguation, Some(ObjectId(0)));
        assert_eq!(compile(&mut ep, &about, "Perhaps, I cannot tell."), None);
    }

    #[test]
    fn a_no_ends_the_visit_to_its_candidate() {
        let mut ep = episode();
        ep.execution.pending_visit = Some(PendingVisit {
            candidate: ObjectId(0),
            waypoint_in_odom_m: DVec2::new(1.0, 0.0),
            facing_yaw_rad: 0.0,
            started_at_step: 1,
        });
        let about = asked(QuestionKind::Disambiguation, Some(ObjectId(0)));
        let effect = compile(&mut ep, &about, "No, that is not it.");
        assert_eq!(
            effect,
            Some(AnswerEffect::Label {
                candidate: ObjectId(0),
                label: CandidateLabel::Rejected
            })
        );
        assert!(ep.execution.pending_visit.is_none());
    }

    #[test]
    fn a_route_answer_before_anything_is_explored_opens_no_session() {
        let mut ep = episode();
        let effect = compile(
            &mut ep,
            &asked(QuestionKind::Route, None),
            "Turn left and walk two meters.",
        );
        assert_eq!(
            effect,
            Some(AnswerEffect::RouteUngrounded {
                reason: "nothing explored yet".into()
            })
        );
        assert!(ep.maps.route.active().is_none());
        assert!(ep.maps.graph.is_none());
    }
}
