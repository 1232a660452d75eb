//! Detection of being stuck, and recovery.
//!
//! Only FORWARD actions are watched (turns never move the base). A FORWARD that moved the
//! base less than `collision_displacement_m` is a **collision**, inferred from odometry: the
//! caller should block the cells just ahead in its [`BlockedOverlay`] (see
//! [`mark_blocked_ahead`]) and replan. The agent is **stuck** when `collisions_to_trigger` of
//! the last `window_forwards` FORWARDs collided, or when those FORWARDs moved the base less
//! than `min_progress_m` net (oscillation, sliding in a corner). Then a [`Recovery`] runs a
//! fixed sequence, turn away by `recovery_turn_deg` towards the freer side and move
//! `recovery_forwards` steps, after which the caller replans. The window is cleared after
//! each stuck event so that it fires again only after new evidence.

use std::collections::VecDeque;

use glam::DVec2;
use sain_types::{Action, Pose2};

use super::{BlockedOverlay, ControlError, PlannerGrid, StuckConfig};

/// A side to turn to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TurnSide {
    /// Counter-clockwise.
    Left,
    /// Clockwise.
    Right,
}

/// Why the detector declared the agent stuck.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StuckReason {
    /// Too many FORWARDs did not move the base.
    Collisions {
        /// Collisions within the window.
        count: usize,
    },
    /// The last FORWARDs moved the base too little, net.
    NoProgress {
        /// Net displacement over the window, metres.
        displacement_m: f64,
        /// FORWARDs in the window.
        forwards: usize,
    },
}

/// What one action revealed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StuckEvent {
    /// Nothing wrong.
    Clear,
    /// A FORWARD did not move the base: something blocks the point ahead.
    Collision {
        /// The point ahead to block, odometry frame, metres.
        blocked_ahead_in_odom_m: DVec2,
    },
    /// Recovery is needed.
    Stuck(StuckReason),
}

/// Watches actions and odometry for collisions and lack of progress.
#[derive(Debug, Clone, PartialEq)]
pub struct StuckDetector {
    config: StuckConfig,
    forwards: VecDeque<(DVec2, bool)>,
}

impl StuckDetector {
    /// A detector with an empty history.
    pub fn new(config: StuckConfig) -> Result<Self, ControlError> {
        config.validate()?;
        Ok(Self {
            config,
            forwards: VecDeque::new(),
        })
    }

    /// Forgets the history (after a recovery or a new goal).
    pub fn reset(&mut self) {
        self.forwards.clear();
    }

    /// Records one action with the poses before and after it.
    pub fn update(&mut self, action: &Action, before: &Pose2, after: &Pose2) -> StuckEvent {
        if *action != Action::Forward {
            return StuckEvent::Clear;
        }
        let moved_m = after.position_m.distance(before.position_m);
        // NaN odometry counts as a collision.
        let collided = moved_m.is_nan() || moved_m < self.config.collision_displacement_m;
        self.forwards.push_back((before.position_m, collided));
        while self.forwards.len() > self.config.window_forwards {
            self.forwards.pop_front();
        }
        let count = self.forwards.iter().filter(|f| f.1).count();
        if count >= self.config.collisions_to_trigger {
            self.reset();
            return StuckEvent::Stuck(StuckReason::Collisions { count });
        }
        if self.forwards.len() == self.config.window_forwards {
            if let Some(&(first, _)) = self.forwards.front() {
                let displacement_m = after.position_m.distance(first);
                if displacement_m.is_nan() || displacement_m < self.config.min_progress_m {
                    let forwards = self.forwards.len();
                    self.reset();
                    return StuckEvent::Stuck(StuckReason::NoProgress {
                        displacement_m,
                        forwards,
                    });
                }
            }
        }
        if collided {
            StuckEvent::Collision {
                blocked_ahead_in_odom_m: before.position_m
                    + self.config.block_ahead_m * before.heading(),
            }
        } else {
            StuckEvent::Clear
        }
    }
}

/// Blocks the overlay disc `block_ahead_m` ahead of the pose; returns the cells added.
pub fn mark_blocked_ahead(
    overlay: &mut BlockedOverlay,
    pose: &Pose2,
    config: &StuckConfig,
) -> usize {
    overlay.mark_disc(
        pose.position_m + config.block_ahead_m * pose.heading(),
        config.block_radius_m,
    )
}

/// The side with more passable cells within `radius_m` of the pose (left on a tie).
pub fn freer_side(
    nav: &PlannerGrid,
    pose: &Pose2,
    radius_m: f64,
    unknown_traversable: bool,
) -> TurnSide {
    let Some(c) = nav.cell_of(pose.position_m) else {
        return TurnSide::Left;
    };
    let res = nav.geometry().resolution_m;
    let r = (radius_m.clamp(0.0, 20.0) / res).ceil() as i64;
    let h = pose.heading();
    let left_normal = DVec2::new(-h.y, h.x);
    let (mut left, mut right) = (0usize, 0usize);
    for y in c.y as i64 - r..=c.y as i64 + r {
        for x in c.x as i64 - r..=c.x as i64 + r {
            if x < 0 || y < 0 || !nav.passable_signed(x, y, unknown_traversable) {
                continue;
            }
            let d =
                nav.centre_of(crate::maps::CellIndex::new(x as u32, y as u32)) - pose.position_m;
            if d.length() > radius_m {
                continue;
            }
            let side = d.dot(left_normal);
            if side > res {
                left += 1;
            } else if side < -res {
                right += 1;
            }
        }
    }
    if right > left {
        TurnSide::Right
    } else {
        TurnSide::Left
    }
}

/// A fixed recovery sequence: turns away, then FORWARDs.
#[derive(Debug, Clone, PartialEq)]
pub struct Recovery {
    actions: VecDeque<Action>,
}

impl Recovery {
    /// Turn by `recovery_turn_deg` (in turns of `turn_deg`, rounded) to `side`, then
    /// `recovery_forwards` FORWARDs.
    pub fn new(config: &StuckConfig, turn_deg: f64, side: TurnSide) -> Self {
        let turns = if turn_deg.is_finite() && turn_deg > 0.0 {
            (config.recovery_turn_deg / turn_deg)
                .round()
                .clamp(0.0, 12.0) as usize
        } else {
            0
        };
        let turn = match side {
            TurnSide::Left => Action::TurnLeft,
            TurnSide::Right => Action::TurnRight,
        };
        let mut actions: VecDeque<Action> = std::iter::repeat_n(turn, turns).collect();
        actions.extend(std::iter::repeat_n(
            Action::Forward,
            config.recovery_forwards,
        ));
        Self { actions }
    }

    /// The next action, or `None` when the sequence is over (replan then).
    pub fn next_action(&mut self) -> Option<Action> {
        self.actions.pop_front()
    }

    /// The actions still to run.
    pub fn remaining(&self) -> impl Iterator<Item = &Action> {
        self.actions.iter()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::testkit::{apply, apply_in};
    use crate::control::{CellClass, ControllerConfig, FollowStep, PathFollower};
    use crate::maps::{CellIndex, Grid, GridGeometry};

    fn wall_world() -> PlannerGrid {
        // 4 x 4 m, a wall at x in [2.0, 2.1) m across the lower 3 m.
        let g = GridGeometry::new(0.05, DVec2::ZERO, 80, 80).unwrap();
        let mut nav = PlannerGrid::new(Grid::filled(g, CellClass::Free));
        for y in 0..60 {
            nav.set(CellIndex::new(40, y), CellClass::Blocked);
            nav.set(CellIndex::new(41, y), CellClass::Blocked);
        }
        nav
    }

    #[test]
    fn fires_when_forwards_do_not_move_and_recovery_differs() {
        let world = wall_world();
        let mut det = StuckDetector::new(StuckConfig::default()).unwrap();
        let mut follower = PathFollower::new(ControllerConfig::default()).unwrap();
        // The agent's map misses the wall: it drives straight at it.
        follower.set_path(&[DVec2::new(3.5, 1.0)]);
        let mut pose = Pose2::new(DVec2::new(1.0, 1.0), 0.0);
        let mut events = Vec::new();
        let mut driven = Vec::new();
        for _ in 0..12 {
            let FollowStep::Act(a) = follower.next_action(&pose) else {
                break;
            };
            let after = apply_in(&world, &pose, &a);
            let e = det.update(&a, &pose, &after);
            driven.push(a.clone());
            pose = after;
            events.push(e);
            if matches!(e, StuckEvent::Stuck(_)) {
                break;
            }
        }
        let collisions = events
            .iter()
            .filter(|e| matches!(e, StuckEvent::Collision { .. }))
            .count();
        assert_eq!(collisions, 2, "{events:?}");
        assert_eq!(
            events.last(),
            Some(&StuckEvent::Stuck(StuckReason::Collisions { count: 3 }))
        );
        // The last collision points just ahead, at the wall.
        if let Some(StuckEvent::Collision {
            blocked_ahead_in_odom_m: p,
        }) = events
            .iter()
            .rev()
            .find(|e| matches!(e, StuckEvent::Collision { .. }))
        {
            assert!((p.x - 2.0).abs() < 0.3, "{p}");
        }
        assert!(driven.iter().all(|a| *a == Action::Forward));
        // Recovery: more room on the left (+y, the wall's gap is there).
        let side = freer_side(&world, &pose, 1.5, false);
        assert_eq!(side, TurnSide::Left);
        let mut rec = Recovery::new(&StuckConfig::default(), 30.0, side);
        let seq: Vec<Action> = std::iter::from_fn(|| rec.next_action()).collect();
        assert_eq!(
            seq,
            vec![
                Action::TurnLeft,
                Action::TurnLeft,
                Action::TurnLeft,
                Action::Forward,
                Action::Forward
            ]
        );
        assert_ne!(seq, driven[..seq.len()].to_vec());
        for a in &seq {
            let after = apply_in(&world, &pose, a);
            assert_ne!(
                det.update(a, &pose, &after),
                StuckEvent::Stuck(StuckReason::Collisions { count: 3 })
            );
            pose = after;
        }
        assert!(
            pose.position_m.y > 1.4,
            "recovery moved away: {}",
            pose.position_m
        );
        // The overlay blocks the wall ahead, not the agent's own cell.
        let mut overlay = BlockedOverlay::new(*world.geometry());
        let stuck_pose = Pose2::new(DVec2::new(1.85, 1.0), 0.0);
        assert!(mark_blocked_ahead(&mut overlay, &stuck_pose, &StuckConfig::default()) > 0);
        assert!(!overlay.contains(world.cell_of(stuck_pose.position_m).unwrap()));
        assert!(overlay.contains(world.cell_of(DVec2::new(2.1, 1.0)).unwrap()));
    }

    #[test]
    fn fires_on_no_progress_but_not_while_moving() {
        let config = StuckConfig::default();
        let mut det = StuckDetector::new(config).unwrap();
        let mut pose = Pose2::new(DVec2::ZERO, 0.0);
        for _ in 0..40 {
            let after = apply(&pose, &Action::Forward);
            assert_eq!(
                det.update(&Action::Forward, &pose, &after),
                StuckEvent::Clear
            );
            let turned = apply(&after, &Action::TurnLeft);
            assert_eq!(
                det.update(&Action::TurnLeft, &after, &turned),
                StuckEvent::Clear
            );
            pose = Pose2::new(turned.position_m, 0.0);
        }
        // Back and forth: each forward moves, but the net progress is nil.
        let mut det = StuckDetector::new(config).unwrap();
        let mut pose = Pose2::new(DVec2::ZERO, 0.0);
        let mut fired = None;
        for k in 0..config.window_forwards {
            let after = apply(&pose, &Action::Forward);
            if let StuckEvent::Stuck(r) = det.update(&Action::Forward, &pose, &after) {
                fired = Some((k, r));
                break;
            }
            pose = Pose2::new(after.position_m, pose.yaw_rad + std::f64::consts::PI);
        }
        let (k, r) = fired.expect("no progress detected");
        assert_eq!(k + 1, config.window_forwards);
        assert!(
            matches!(r, StuckReason::NoProgress { displacement_m, .. } if displacement_m < 0.5)
        );
    }
}
