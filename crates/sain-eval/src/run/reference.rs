//! The `expert` reference runner: a ground-truth shortest-path follower.
//!
//! **Not an agent.** It reads the world's ground truth (the goal's view points and the
//! navigable grid), which no agent may do. It gives an upper bound of what a navigator can
//! reach on an episode set (SR near 100 %, SPL near 1) and a fast, deterministic runner for
//! testing the benchmark machinery.
//!
//! It steers like [`EpisodeWorld::shortest_path_action`] (turn towards the next path vertex
//! when the heading is off by more than half a turn, else forward), but along the geodesic
//! path to the *nearest* view point, the goal the metrics measure (the world's helper follows
//! the path to the view point nearest the object centre, which the route oracle describes).

use glam::DVec2;
use sain_sim::episode::Episode;
use sain_sim::geodesic::GeodesicField;
use sain_sim::world::{EpisodeWorld, WorldConfig};
use sain_types::pose::wrap_angle_rad;
use sain_types::{Action, Pose2};

use crate::run::batch::{EpisodeRun, EpisodeRunner, RunError};

/// Name of the reference variant.
pub const EXPERT_VARIANT: &str = "expert";

/// Follows the shortest path to the goal's nearest view point and calls STOP when within
/// `goal_radius_m` of it, when no path exists, or after `patience_steps` counted steps
/// without getting closer. Asks nothing; makes no model call.
#[derive(Debug, Clone)]
pub struct ExpertRunner {
    /// The world the episodes run in.
    pub world: WorldConfig,
    /// STOP once the geodesic distance to the nearest view point is at most this, metres.
    /// Must stay below the success radius (0.25 m) for STOP to count as a success.
    pub goal_radius_m: f64,
    /// STOP after this many counted steps without a new smallest distance (a guard against
    /// circling a goal that the 0.25 m steps cannot hit).
    pub patience_steps: u32,
}

impl ExpertRunner {
    /// The default stop radius, metres: inside the 0.25 m success radius.
    pub const DEFAULT_GOAL_RADIUS_M: f64 = 0.2;
    /// The default patience, counted steps (a full turn on the spot is 12 steps of 30 deg).
    pub const DEFAULT_PATIENCE_STEPS: u32 = 16;

    /// An expert in `world` with the default stop radius and patience.
    pub fn new(world: WorldConfig) -> Self {
        Self {
            world,
            goal_radius_m: Self::DEFAULT_GOAL_RADIUS_M,
            patience_steps: Self::DEFAULT_PATIENCE_STEPS,
        }
    }
}

/// The follower's next action from `pose` along `path_m` (which starts at the agent): turn
/// towards the first vertex more than 5 cm away when the heading is off by more than
/// `half_turn_rad`, else forward; `None` when no such vertex exists.
pub fn follow_path_action(pose: Pose2, path_m: &[DVec2], half_turn_rad: f64) -> Option<Action> {
    let next = path_m
        .iter()
        .skip(1)
        .find(|p| p.distance(pose.position_m) > 0.05)?;
    let error = wrap_angle_rad((*next - pose.position_m).to_angle() - pose.yaw_rad);
    Some(if error > half_turn_rad {
        Action::TurnLeft
    } else if error < -half_turn_rad {
        Action::TurnRight
    } else {
        Action::Forward
    })
}

impl EpisodeRunner for ExpertRunner {
    fn run(&self, episode: &Episode, variant: &str) -> Result<EpisodeRun, RunError> {
        if variant != EXPERT_VARIANT {
            return Err(RunError::failed(
                variant,
                episode,
                format!("the reference runner only runs variant {EXPERT_VARIANT:?}"),
            ));
        }
        let mut world = EpisodeWorld::new(episode, &self.world)
            .map_err(|e| RunError::world(variant, episode, e))?;
        world.reset();
        let field = GeodesicField::from_sources(world.navigator().grid(), &episode.view_points())
            .map_err(|e| RunError::failed(variant, episode, format!("goal field: {e}")))?;
        let half_turn_rad = self.world.navigation.turn_angle_deg.to_radians() / 2.0;
        let mut best_m = f64::INFINITY;
        let mut since_best = 0u32;
        // The world ends the episode at STOP or at its step limit; the bound is a second guard.
        let max_actions = u64::from(self.world.max_steps) + 1;
        let mut actions = 0u64;
        while !world.is_done() && actions < max_actions {
            let distance_m = world.distance_to_goal_m();
            if distance_m < best_m {
                best_m = distance_m;
                since_best = 0;
            } else {
                since_best += 1;
            }
            let pose = world.pose_in_world();
            let action = if distance_m <= self.goal_radius_m || since_best > self.patience_steps {
                Action::Stop
            } else {
                field
                    .path_m(pose.position_m)
                    .and_then(|path| follow_path_action(pose, &path, half_turn_rad))
                    .unwrap_or(Action::Stop)
            };
            world
                .step(&action)
                .map_err(|e| RunError::world(variant, episode, e))?;
            actions += 1;
        }
        Ok(EpisodeRun {
            log: world.log().clone(),
            model_calls: 0,
            model_cost: Default::default(),
            heading_fallbacks: 0,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::metrics::SuccessConfig;
    use crate::store::records::EpisodeRecord;
    use sain_sim::episode::{generate_episodes, EpisodeGeneratorConfig};

    #[test]
    fn the_expert_reaches_the_goal_deterministically_and_refuses_other_variants() {
        let config = EpisodeGeneratorConfig {
            episodes_per_house: 2,
            ..EpisodeGeneratorConfig::default()
        };
        let episodes = generate_episodes(2, 11, &config).unwrap();
        let runner = ExpertRunner::new(WorldConfig::default());
        for episode in &episodes {
            let run = runner.run(episode, EXPERT_VARIANT).unwrap();
            assert_eq!(run.model_calls, 0);
            assert!(run.log.called_stop);
            assert!(run.log.dialogue.is_empty());
            let record = EpisodeRecord::from_run(
                EXPERT_VARIANT,
                episode,
                &run,
                0,
                &SuccessConfig::default(),
            )
            .unwrap();
            assert!(
                record.success,
                "{}: NE {:?}",
                episode.episode_id, record.ne_m
            );
            assert!(
                record.spl > 0.5,
                "{}: SPL {}",
                episode.episode_id,
                record.spl
            );
            assert_eq!(runner.run(episode, EXPERT_VARIANT).unwrap(), run);
        }
        let err = runner.run(&episodes[0], "sain-d").unwrap_err().to_string();
        assert!(err.contains("sain-d") && err.contains("expert"), "{err}");
    }

    #[test]
    fn path_following_turns_towards_the_next_vertex() {
        let half = 15f64.to_radians();
        let pose = Pose2::new(DVec2::ZERO, 0.0);
        let ahead = [DVec2::ZERO, DVec2::new(1.0, 0.02)];
        assert_eq!(
            follow_path_action(pose, &ahead, half),
            Some(Action::Forward)
        );
        let left = [DVec2::ZERO, DVec2::new(0.0, 1.0)];
        assert_eq!(
            follow_path_action(pose, &left, half),
            Some(Action::TurnLeft)
        );
        let right = [DVec2::ZERO, DVec2::new(0.2, -1.0)];
        assert_eq!(
            follow_path_action(pose, &right, half),
            Some(Action::TurnRight)
        );
        let here = [DVec2::ZERO, DVec2::new(0.01, 0.0)];
        assert_eq!(follow_path_action(pose, &here, half), None);
        assert_eq!(follow_path_action(pose, &[], half), None);
    }
}
