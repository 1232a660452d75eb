//! Target-oriented execution: what the agent does when it does not ask.
//!
//! In order: a recovery when stuck; the initial 360 deg spin; the approach of a confirmed
//! candidate (point-goal navigation and the stop rule); the verification waypoint of the
//! nearest pending candidate (SAIN only); else the frontier goal ranked by the policy. With
//! nothing left to explore the agent goes to the most similar pending candidate, else stops.

use glam::DVec2;
use sain_models::CandidateLabel;
use sain_types::{Action, Pose2};

use super::candidates::CandidateTracker;
use super::config::{AgentConfig, Policy};
use super::exploration::Exploration;
use super::motion::{Motion, MoveStep};
use super::sain_agent::AgentMaps;
use super::trace::{GoalTrace, Phase};
use crate::control::approach::{confirmed_step, pending_waypoint};
use crate::control::controller::turn_towards_yaw;
use crate::control::ConfirmedStep;
use crate::maps::ObjectId;
use crate::scoring::{score_frontiers, FrontierPriors, FrontierRanking, FrontierScore, RoomMask};

/// What a pending candidate visit is doing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct PendingVisit {
    /// The candidate.
    pub candidate: ObjectId,
    /// Its verification waypoint, odometry frame.
    pub waypoint_in_odom_m: DVec2,
    /// The yaw to face it from there, radians.
    pub facing_yaw_rad: f64,
    /// Step the visit started at.
    pub started_at_step: u32,
}

/// Progress towards the current frontier goal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct GoalProgress {
    goal_in_odom_m: DVec2,
    best_distance_m: f64,
    best_at_step: u32,
}

/// The execution state of one episode: motion, exploration goal, spin, the candidate being
/// approached or visited.
pub(super) struct Execution {
    /// Planner, controller and stuck recovery.
    pub motion: Motion,
    /// The frontier goal and its blacklist.
    pub exploration: Exploration,
    /// Counted turns of the initial spin still to do.
    pub spin_left: u32,
    /// The pending candidate whose verification waypoint the agent heads to.
    pub pending_visit: Option<PendingVisit>,
    /// Progress towards the current frontier goal.
    pub goal_progress: Option<GoalProgress>,
    /// The confirmed candidate the agent is committed to.
    pub approach_target: Option<ObjectId>,
    /// Failed approach plans to it so far.
    pub approach_failures: u32,
    /// The frontier scores of the last ranking (for pictures and videos; empty for FBE).
    pub last_frontier_scores: Vec<FrontierScore>,
}

impl Execution {
    /// The state at the episode start: `spin_turns` of initial spin to do.
    pub fn new(motion: Motion, spin_turns: u32) -> Self {
        Self {
            motion,
            exploration: Exploration::default(),
            spin_left: spin_turns,
            pending_visit: None,
            goal_progress: None,
            approach_target: None,
            approach_failures: 0,
            last_frontier_scores: Vec::new(),
        }
    }

    /// Forgets the current goal (a route answer or a rejection changed what to go for).
    pub fn clear_goal(&mut self) {
        self.exploration.goal = None;
        self.motion.clear_goal();
    }
}

/// What one execution step works on: its state, the maps it reads and the candidates it may
/// relabel (the fallback confirms one) or take notes on.
pub(super) struct Executor<'a> {
    /// The execution state.
    pub state: &'a mut Execution,
    /// The maps.
    pub maps: &'a AgentMaps,
    /// The candidates.
    pub candidates: &'a mut CandidateTracker,
}

fn candidate_goal(point: DVec2, candidate: ObjectId) -> GoalTrace {
    GoalTrace {
        point_in_odom_m: point,
        score: None,
        factors: None,
        candidate: Some(candidate),
    }
}

/// Target-oriented execution and exploration: recovery, the initial spin, approach of a
/// confirmed candidate, the verification waypoint of a pending one, else the frontier goal.
pub(super) fn choose_action(
    ep: &mut Executor<'_>,
    config: &AgentConfig,
    pose: &Pose2,
    step_index: u32,
) -> (Phase, Action, Option<GoalTrace>) {
    if let Some(a) = ep.state.motion.recovery_action() {
        return (Phase::Recover, a, None);
    }
    if ep.state.spin_left > 0 {
        ep.state.spin_left -= 1;
        return (Phase::Spin, Action::TurnLeft, None);
    }
    let here = pose.position_m;
    // Confirmed: point-goal navigation and the stop rule, committed to one candidate.
    if ep
        .state
        .approach_target
        .is_some_and(|id| ep.candidates.label(id) != Some(CandidateLabel::Confirmed))
    {
        ep.state.approach_target = None;
    }
    if ep.state.approach_target.is_none() {
        ep.state.approach_target = ep
            .candidates
            .with_label(CandidateLabel::Confirmed, here)
            .first()
            .map(|(id, _)| *id);
        ep.state.approach_failures = 0;
    }
    if let Some(id) = ep.state.approach_target {
        if let Some(step) = approach(ep, id, pose, step_index) {
            return (Phase::Approach, step.0, step.1);
        }
    }
    // Pending: the nearest verification waypoint.
    if config.policy == Policy::Sain {
        if let Some(out) = visit_pending(ep, config, pose, step_index) {
            return out;
        }
    }
    // Frontiers: try goals until one can be walked towards.
    let attempts = ep.maps.obstacles.frontiers().len() + 1;
    for _ in 0..attempts {
        let ranking = frontier_ranking(ep, config);
        match &ranking {
            Some(r) => ep.state.last_frontier_scores.clone_from(&r.scores),
            None => ep.state.last_frontier_scores.clear(),
        }
        let goal = ep.state.exploration.choose(
            config.policy,
            ep.maps.obstacles.frontiers(),
            ranking.as_ref(),
            here,
            step_index,
            &config.exploration,
        );
        let Some(goal) = goal else { break };
        // Give up on a goal the agent has not got closer to for a while.
        let distance = here.distance(goal.point_in_odom_m);
        let progress = match ep.state.goal_progress {
            Some(p) if p.goal_in_odom_m.distance(goal.point_in_odom_m) < 0.5 => {
                if distance < p.best_distance_m - 0.25 {
                    GoalProgress {
                        goal_in_odom_m: goal.point_in_odom_m,
                        best_distance_m: distance,
                        best_at_step: step_index,
                    }
                } else {
                    p
                }
            }
            _ => GoalProgress {
                goal_in_odom_m: goal.point_in_odom_m,
                best_distance_m: distance,
                best_at_step: step_index,
            },
        };
        ep.state.goal_progress = Some(progress);
        if step_index.saturating_sub(progress.best_at_step) > config.exploration.no_progress_steps {
            ep.state.exploration.blacklist_goal();
            ep.state.goal_progress = None;
            continue;
        }
        let trace = Some(GoalTrace {
            point_in_odom_m: goal.point_in_odom_m,
            score: Some(goal.score),
            factors: goal.factors,
            candidate: None,
        });
        match ep.state.motion.step_towards(
            &ep.maps.obstacles,
            pose,
            goal.point_in_odom_m,
            config.exploration.frontier_reached_m * 0.5,
            step_index,
        ) {
            MoveStep::Act(a) => return (Phase::Explore, a, trace),
            MoveStep::Arrived | MoveStep::Unreachable => {
                ep.state.exploration.blacklist_goal();
                ep.state.goal_progress = None;
                ep.state.motion.clear_goal();
            }
        }
    }
    // Nothing left to explore: the most similar unresolved candidate, else stop.
    let fallback = ep
        .candidates
        .objects
        .candidates()
        .iter()
        .filter(|c| c.label == CandidateLabel::Pending)
        .max_by(|a, b| {
            let s = |id| {
                ep.candidates
                    .notes
                    .get(&id)
                    .and_then(|n| n.similarity)
                    .unwrap_or(0.0)
            };
            s(a.id).total_cmp(&s(b.id)).then(b.id.cmp(&a.id))
        })
        .map(|c| c.id);
    if let Some(id) = fallback {
        ep.candidates.set_label(id, CandidateLabel::Confirmed);
        ep.state.approach_target = Some(id);
        ep.state.approach_failures = 0;
        if let Some(step) = approach(ep, id, pose, step_index) {
            return (Phase::Fallback, step.0, step.1);
        }
    }
    (Phase::Stop, Action::Stop, None)
}

/// Planning failures tolerated during an approach before the agent stops where it is.
const MAX_APPROACH_FAILURES: u32 = 4;

/// One step of the approach to a confirmed candidate; `None` if it has no points.
///
/// Stops within reach (see [`confirmed_step`]) or when no reachable cell is closer; a failed
/// plan turns the agent in place (a new view, a new plan) up to [`MAX_APPROACH_FAILURES`]
/// times before it stops.
fn approach(
    ep: &mut Executor<'_>,
    id: ObjectId,
    pose: &Pose2,
    step_index: u32,
) -> Option<(Action, Option<GoalTrace>)> {
    let candidate = ep.candidates.objects.get(id)?;
    let points = candidate.points_in_odom_m.clone();
    let centroid = DVec2::new(
        candidate.centroid_in_odom_m.x,
        candidate.centroid_in_odom_m.y,
    );
    let goal = Some(candidate_goal(centroid, id));
    let approach_config = ep.state.motion.config().approach;
    let failed = |ep: &mut Executor<'_>| {
        ep.state.approach_failures += 1;
        if ep.state.approach_failures > MAX_APPROACH_FAILURES {
            Action::Stop
        } else {
            Action::TurnLeft
        }
    };
    let Ok(nav) = ep
        .state
        .motion
        .planner_grid(&ep.maps.obstacles, &[pose.position_m, centroid])
    else {
        return Some((failed(ep), goal));
    };
    match confirmed_step(
        ep.state.motion.planner_mut(),
        &nav,
        pose,
        &points,
        &approach_config,
    ) {
        Ok(ConfirmedStep::Stop(_)) => Some((Action::Stop, goal)),
        Ok(ConfirmedStep::Face(a)) => Some((a, goal)),
        Ok(ConfirmedStep::Navigate(path)) => {
            match ep.state.motion.follow(&path, pose, step_index) {
                MoveStep::Act(a) => Some((a, goal)),
                // The path's end is reached but the stop rule is not met: look towards it, the
                // next step applies the rule again.
                MoveStep::Arrived => {
                    let bearing = (centroid - pose.position_m).to_angle();
                    let tolerance = approach_config.facing_tolerance_deg.to_radians();
                    match turn_towards_yaw(pose.yaw_rad, bearing, tolerance) {
                        Some(a) => Some((a, goal)),
                        None => Some((failed(ep), goal)),
                    }
                }
                MoveStep::Unreachable => Some((failed(ep), goal)),
            }
        }
        Err(_) => Some((failed(ep), goal)),
    }
}

/// Failed attempts to reach a pending candidate's waypoint before the agent gives up on it.
const MAX_VISIT_FAILURES: u32 = 2;

/// Heads to the verification waypoint of the nearest unresolved pending candidate; on
/// arrival faces it, then gives up on it if that view did not resolve it. A waypoint that
/// cannot be planned to, or reached within the step limit, counts as a failed visit.
fn visit_pending(
    ep: &mut Executor<'_>,
    config: &AgentConfig,
    pose: &Pose2,
    step_index: u32,
) -> Option<(Phase, Action, Option<GoalTrace>)> {
    let here = pose.position_m;
    // Drop a visit whose candidate is no longer pending.
    if let Some(v) = ep.state.pending_visit {
        if ep.candidates.label(v.candidate) != Some(CandidateLabel::Pending) {
            ep.state.pending_visit = None;
        }
    }
    let give_up = |ep: &mut Executor<'_>, id: ObjectId, failed: bool| {
        let notes = ep.candidates.notes.entry(id).or_default();
        if failed {
            notes.failed_visits += 1;
            notes.exhausted = notes.failed_visits >= MAX_VISIT_FAILURES;
        } else {
            notes.exhausted = true;
        }
        ep.state.pending_visit = None;
        ep.state.motion.clear_goal();
    };
    if ep.state.pending_visit.is_none() {
        let next = ep
            .candidates
            .with_label(CandidateLabel::Pending, here)
            .into_iter()
            .find(|(id, _)| ep.candidates.notes.get(id).is_none_or(|n| !n.exhausted))?;
        let id = next.0;
        let candidate = ep.candidates.objects.get(id)?;
        let points = candidate.points_in_odom_m.clone();
        let c2 = DVec2::new(
            candidate.centroid_in_odom_m.x,
            candidate.centroid_in_odom_m.y,
        );
        let approach_config = ep.state.motion.config().approach;
        let nav = ep
            .state
            .motion
            .planner_grid(&ep.maps.obstacles, &[here, c2])
            .ok();
        let waypoint = nav.and_then(|nav| {
            pending_waypoint(
                ep.state.motion.planner_mut(),
                &nav,
                here,
                &points,
                &approach_config,
            )
            .ok()
        });
        match waypoint {
            Some(w) => {
                ep.state.pending_visit = Some(PendingVisit {
                    candidate: id,
                    waypoint_in_odom_m: w.position_in_odom_m,
                    facing_yaw_rad: w.facing_yaw_rad,
                    started_at_step: step_index,
                });
            }
            None => {
                give_up(ep, id, true);
                return None;
            }
        }
    }
    let v = ep.state.pending_visit?;
    if step_index.saturating_sub(v.started_at_step) > config.exploration.max_steps_per_visit {
        give_up(ep, v.candidate, true);
        return None;
    }
    let goal = Some(candidate_goal(v.waypoint_in_odom_m, v.candidate));
    match ep.state.motion.step_towards(
        &ep.maps.obstacles,
        pose,
        v.waypoint_in_odom_m,
        0.2,
        step_index,
    ) {
        MoveStep::Act(a) => Some((Phase::VerifyPending, a, goal)),
        MoveStep::Unreachable => {
            give_up(ep, v.candidate, true);
            None
        }
        MoveStep::Arrived => {
            let tolerance = config.control.approach.facing_tolerance_deg.to_radians();
            if let Some(a) = turn_towards_yaw(pose.yaw_rad, v.facing_yaw_rad, tolerance) {
                return Some((Phase::VerifyPending, a, goal));
            }
            // Seen from the waypoint: if that did not resolve it, give up on it.
            give_up(ep, v.candidate, false);
            None
        }
    }
}

/// Frontier scores for VLFM (value only) and SAIN (value with route, history and room priors).
fn frontier_ranking(ep: &Executor<'_>, config: &AgentConfig) -> Option<FrontierRanking> {
    let frontiers = ep.maps.obstacles.frontiers();
    match config.policy {
        Policy::Fbe => None,
        Policy::Vlfm => Some(score_frontiers(
            frontiers,
            &ep.maps.value,
            &FrontierPriors::default(),
            &config.scoring,
        )),
        Policy::Sain => {
            let geometry = *ep.maps.obstacles.geometry();
            let room = RoomMask::of_target_room(geometry, &ep.maps.rooms, config.scoring.beta_room);
            let priors = FrontierPriors {
                route: ep
                    .maps
                    .route_mask
                    .has_corridor()
                    .then_some(&ep.maps.route_mask),
                history: (!ep.maps.history.is_empty()).then_some(&ep.maps.history),
                room: room.as_ref(),
            };
            Some(score_frontiers(
                frontiers,
                &ep.maps.value,
                &priors,
                &config.scoring,
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::episode::Episode;
    use crate::maps::ObjectId;
    use glam::DVec2;

    fn step(ep: &mut Episode, config: &AgentConfig) -> (Phase, Action, Option<GoalTrace>) {
        let pose = Pose2::new(DVec2::ZERO, 0.0);
        let mut executor = Executor {
            state: &mut ep.execution,
            maps: &ep.maps,
            candidates: &mut ep.candidates,
        };
        choose_action(&mut executor, config, &pose, 3)
    }

    #[test]
    fn the_episode_starts_with_the_spin() {
        let config = AgentConfig::default();
        let mut ep = Episode::new(&config, None).unwrap();
        let turns = ep.execution.spin_left;
        assert!(turns > 0);
        for _ in 0..turns {
            let (phase, action, _) = step(&mut ep, &config);
            assert_eq!((phase, action), (Phase::Spin, Action::TurnLeft));
        }
        assert_eq!(ep.execution.spin_left, 0);
    }

    #[test]
    fn with_nothing_to_explore_and_no_candidate_the_agent_stops() {
        let config = AgentConfig::default();
        let mut ep = Episode::new(&config, None).unwrap();
        ep.execution.spin_left = 0;
        let (phase, action, goal) = step(&mut ep, &config);
        assert_eq!((phase, action, goal), (Phase::Stop, Action::Stop, None));
    }

    #[test]
    fn an_approach_target_that_is_no_longer_confirmed_is_dropped() {
        let config = AgentConfig::default();
        let mut ep = Episode::new(&config, None).unwrap();
        ep.execution.spin_left = 0;
        // A target the object map does not hold (so not confirmed): dropped, then nothing.
        ep.execution.approach_target = Some(ObjectId(7));
        let (phase, _, _) = step(&mut ep, &config);
        assert_eq!(phase, Phase::Stop);
        assert_eq!(ep.execution.approach_target, None);
    }
}
