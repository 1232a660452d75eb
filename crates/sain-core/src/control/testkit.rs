//! A tiny kinematic model of the IIGN agent for the tests: 0.25 m forwards, 30 deg turns,
//! forwards blocked by the cells of a grid.

use glam::DVec2;
use sain_types::{Action, Pose2};

use super::PlannerGrid;

/// Forward step, metres.
pub const STEP_M: f64 = 0.25;
/// Turn angle, radians.
pub const TURN_RAD: f64 = std::f64::consts::FRAC_PI_6;

/// The pose after an action in free space.
pub fn apply(pose: &Pose2, action: &Action) -> Pose2 {
    match action {
        Action::Forward => Pose2::new(pose.position_m + STEP_M * pose.heading(), pose.yaw_rad),
        Action::TurnLeft => Pose2::new(pose.position_m, pose.yaw_rad + TURN_RAD),
        Action::TurnRight => Pose2::new(pose.position_m, pose.yaw_rad - TURN_RAD),
        Action::Stop | Action::Ask { .. } => *pose,
    }
}

/// The pose after an action where a FORWARD into a non-free cell of `world` (checked every
/// 2.5 cm along the step) does not move at all.
pub fn apply_in(world: &PlannerGrid, pose: &Pose2, action: &Action) -> Pose2 {
    let next = apply(pose, action);
    if *action != Action::Forward {
        return next;
    }
    for k in 1..=10 {
        let p: DVec2 = pose.position_m + (k as f64 / 10.0) * (next.position_m - pose.position_m);
        match world.cell_of(p) {
            Some(c) if world.passable(c, false) => {}
            _ => return *pose,
        }
    }
    next
}
