//! Exploration goals: the frontier the agent heads to, chosen by the variant's policy, with
//! hysteresis and a blacklist of frontiers that could not be reached.

use glam::DVec2;

use super::config::{ExplorationConfig, Policy};
use crate::maps::Frontier;
use crate::scoring::FrontierRanking;

/// A chosen frontier.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrontierGoal {
    /// Waypoint, odometry frame, metres.
    pub point_in_odom_m: DVec2,
    /// Its score under the policy (negative distance for FBE).
    pub score: f64,
    /// `s_val`, `m_route`, `m_hist`, `m_room` (SAIN and VLFM).
    pub factors: Option<[f64; 4]>,
    /// Counted step it was chosen at.
    pub chosen_at_step: u32,
}

/// The exploration state.
#[derive(Debug, Clone, Default)]
pub struct Exploration {
    /// Current goal.
    pub goal: Option<FrontierGoal>,
    /// Waypoints given up on, odometry frame.
    pub blacklist_in_odom_m: Vec<DVec2>,
}

/// One frontier's candidate score.
struct Scored {
    point: DVec2,
    score: f64,
    factors: Option<[f64; 4]>,
}

impl Exploration {
    /// Whether a point lies near a blacklisted waypoint.
    pub fn is_blacklisted(&self, point_in_odom_m: DVec2, config: &ExplorationConfig) -> bool {
        self.blacklist_in_odom_m
            .iter()
            .any(|b| b.distance(point_in_odom_m) < config.blacklist_radius_m)
    }

    /// Gives up on the current goal.
    pub fn blacklist_goal(&mut self) {
        if let Some(g) = self.goal.take() {
            self.blacklist_in_odom_m.push(g.point_in_odom_m);
        }
    }

    /// Chooses (or keeps) a frontier goal. `ranking` holds the scored frontiers for VLFM and
    /// SAIN; FBE uses the distance from `base`.
    pub fn choose(
        &mut self,
        policy: Policy,
        frontiers: &[Frontier],
        ranking: Option<&FrontierRanking>,
        base_in_odom_m: DVec2,
        step_index: u32,
        config: &ExplorationConfig,
    ) -> Option<FrontierGoal> {
        let scored: Vec<Scored> = match (policy, ranking) {
            (Policy::Fbe, _) | (_, None) => frontiers
                .iter()
                .map(|f| Scored {
                    point: f.waypoint_in_odom_m,
                    score: -f.waypoint_in_odom_m.distance(base_in_odom_m),
                    factors: None,
                })
                .collect(),
            (_, Some(r)) => r
                .scores
                .iter()
                .map(|s| Scored {
                    point: s.waypoint_in_odom_m,
                    score: s.score,
                    factors: Some([s.s_val, s.m_route.value, s.m_hist.value, s.m_room.value]),
                })
                .collect(),
        };
        let open: Vec<&Scored> = scored
            .iter()
            .filter(|s| s.point.is_finite() && s.score.is_finite())
            .filter(|s| !self.is_blacklisted(s.point, config))
            .collect();
        let best = open
            .iter()
            .copied()
            .max_by(|a, b| a.score.total_cmp(&b.score))?;
        // Keep the current goal while a frontier stays near it and the best is not clearly
        // better (FBE: not clearly nearer).
        if let Some(current) = self.goal {
            let kept = open
                .iter()
                .filter(|s| s.point.distance(current.point_in_odom_m) < 1.0)
                .max_by(|a, b| a.score.total_cmp(&b.score));
            if let Some(k) = kept {
                let clearly_better = match policy {
                    Policy::Fbe => best.score > k.score + 1.0,
                    _ => best.score > k.score * config.switch_ratio + 1e-9,
                };
                if !clearly_better {
                    let goal = FrontierGoal {
                        point_in_odom_m: k.point,
                        score: k.score,
                        factors: k.factors,
                        chosen_at_step: current.chosen_at_step,
                    };
                    self.goal = Some(goal);
                    return Some(goal);
                }
            }
        }
        let goal = FrontierGoal {
            point_in_odom_m: best.point,
            score: best.score,
            factors: best.factors,
            chosen_at_step: step_index,
        };
        self.goal = Some(goal);
        Some(goal)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::maps::CellIndex;

    fn frontier(x: f64, y: f64) -> Frontier {
        Frontier {
            cells: vec![CellIndex::new(0, 0)],
            waypoint_cell: CellIndex::new(0, 0),
            waypoint_in_odom_m: DVec2::new(x, y),
            centroid_in_odom_m: DVec2::new(x, y),
        }
    }

    #[test]
    fn fbe_takes_the_nearest_and_skips_blacklisted_frontiers() {
        let fs = [frontier(5.0, 0.0), frontier(2.0, 0.0), frontier(0.0, -3.0)];
        let cfg = ExplorationConfig::default();
        let mut e = Exploration::default();
        let g = e
            .choose(Policy::Fbe, &fs, None, DVec2::ZERO, 0, &cfg)
            .unwrap();
        assert_eq!(g.point_in_odom_m, DVec2::new(2.0, 0.0));
        e.blacklist_goal();
        let g = e
            .choose(Policy::Fbe, &fs, None, DVec2::ZERO, 1, &cfg)
            .unwrap();
        assert_eq!(g.point_in_odom_m, DVec2::new(0.0, -3.0));
        e.blacklist_goal();
        e.blacklist_goal();
        let g = e
            .choose(Policy::Fbe, &fs, None, DVec2::ZERO, 2, &cfg)
            .unwrap();
        assert_eq!(g.point_in_odom_m, DVec2::new(5.0, 0.0));
        e.blacklist_goal();
        assert!(e
            .choose(Policy::Fbe, &fs, None, DVec2::ZERO, 3, &cfg)
            .is_none());
    }

    #[test]
    fn the_current_goal_is_kept_until_another_is_clearly_nearer() {
        let cfg = ExplorationConfig::default();
        let mut e = Exploration::default();
        let fs = [frontier(2.0, 0.0), frontier(-2.5, 0.0)];
        e.choose(Policy::Fbe, &fs, None, DVec2::ZERO, 0, &cfg)
            .unwrap();
        // Moved a little towards -x: the other frontier is nearer, but not by 1 m.
        let g = e
            .choose(Policy::Fbe, &fs, None, DVec2::new(-0.2, 0.0), 1, &cfg)
            .unwrap();
        assert_eq!(g.point_in_odom_m, DVec2::new(2.0, 0.0));
        let g = e
            .choose(Policy::Fbe, &fs, None, DVec2::new(-1.5, 0.0), 2, &cfg)
            .unwrap();
        assert_eq!(g.point_in_odom_m, DVec2::new(-2.5, 0.0));
    }
}
