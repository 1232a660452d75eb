//! The frontier score `s(xi) = s_val(xi) m_route(xi) m_hist(xi) m_room(xi)` and the goal
//! `xi* = argmax s`.
//!
//! `s_val`, `m_route` and `m_hist` are means over the same neighbourhood `N(xi)`: the map
//! cells within `neighbourhood_radius_m` of the frontier's waypoint. `m_room` follows
//! [`RoomFactor`](super::RoomFactor). A prior that is unavailable (no corridor yet, no
//! history, no R*, or the neighbourhood off the mask's map) or switched off by an ablation
//! is 1, and the breakdown says which.

use glam::DVec2;
use serde::{Deserialize, Serialize};

use super::neighbourhood::MAX_QUERY_DISTANCE_M;
use super::{HistoryField, RoomFactor, RoomMask, RouteMask, ScoringConfig};
use crate::maps::{Frontier, ValueMap};

/// Why a factor has the value it has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PriorState {
    /// Read from its mask.
    Applied,
    /// No mask (or the frontier lies off it): 1.
    Unavailable,
    /// Switched off by an ablation: 1.
    Disabled,
}

/// One prior factor with its state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PriorFactor {
    /// The multiplicative factor (1 unless applied).
    pub value: f64,
    /// Why.
    pub state: PriorState,
}

impl PriorFactor {
    fn resolve(enabled: bool, read: Option<f64>) -> Self {
        match (enabled, read) {
            (false, _) => Self {
                value: 1.0,
                state: PriorState::Disabled,
            },
            (true, Some(v)) if v.is_finite() => Self {
                value: v,
                state: PriorState::Applied,
            },
            (true, _) => Self {
                value: 1.0,
                state: PriorState::Unavailable,
            },
        }
    }
}

/// The masks available this step (each `None` when there is none).
#[derive(Debug, Clone, Copy, Default)]
pub struct FrontierPriors<'a> {
    /// The route mask of the current route session.
    pub route: Option<&'a RouteMask>,
    /// The route history field.
    pub history: Option<&'a HistoryField>,
    /// The room mask of R*.
    pub room: Option<&'a RoomMask<'a>>,
}

/// The score of one frontier with each factor, for the agent's trace.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FrontierScore {
    /// Index of the frontier in the scored slice (its id for this step).
    pub frontier_index: usize,
    /// The frontier's waypoint, odometry frame, metres.
    pub waypoint_in_odom_m: DVec2,
    /// `s_val`: mean value-map value over the neighbourhood (0 off the map).
    pub s_val: f64,
    /// `m_route`.
    pub m_route: PriorFactor,
    /// `m_hist`.
    pub m_hist: PriorFactor,
    /// `m_room`.
    pub m_room: PriorFactor,
    /// `s = s_val m_route m_hist m_room`.
    pub score: f64,
}

/// Scores of all frontiers of a step and the chosen goal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrontierRanking {
    /// One score per frontier, in the order given.
    pub scores: Vec<FrontierScore>,
    /// Index of the goal frontier (`argmax s`, ties to the lowest index); `None` without
    /// frontiers or without a finite score.
    pub goal_index: Option<usize>,
}

impl FrontierRanking {
    /// The goal frontier's score.
    pub fn goal(&self) -> Option<&FrontierScore> {
        self.scores.get(self.goal_index?)
    }
}

/// Index of the largest finite value, ties going to the lowest index; `None` when there is
/// none.
///
/// ```
/// use sain_core::scoring::frontier_score::argmax_lowest_index;
/// assert_eq!(argmax_lowest_index(&[0.2, 0.5, 0.5, f64::NAN]), Some(1));
/// assert_eq!(argmax_lowest_index(&[f64::NAN]), None);
/// assert_eq!(argmax_lowest_index(&[]), None);
/// ```
pub fn argmax_lowest_index(values: &[f64]) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for (i, &v) in values.iter().enumerate() {
        if v.is_finite() && best.is_none_or(|(_, b)| v > b) {
            best = Some((i, v));
        }
    }
    best.map(|(i, _)| i)
}

/// Scores a frontier at `waypoint_in_odom_m` with a known `s_val`.
pub fn score_waypoint(
    frontier_index: usize,
    waypoint_in_odom_m: DVec2,
    s_val: f64,
    priors: &FrontierPriors<'_>,
    config: &ScoringConfig,
) -> FrontierScore {
    let r = config.neighbourhood_radius_m;
    let p = waypoint_in_odom_m;
    let m_route = PriorFactor::resolve(
        config.route_bonus,
        priors
            .route
            .filter(|m| m.has_corridor())
            .and_then(|m| m.mean_around(p, r)),
    );
    let m_hist = PriorFactor::resolve(
        config.history_bonus,
        priors
            .history
            .filter(|h| !h.is_empty())
            .and_then(|h| h.mean_mask_around(p, r)),
    );
    let m_room = PriorFactor::resolve(
        config.room_bonus,
        priors.room.and_then(|m| match config.room_factor {
            RoomFactor::AtWaypoint => p.is_finite().then(|| m.value_at_odom(p)),
            RoomFactor::NeighbourhoodMean => m.mean_around(p, r),
        }),
    );
    let s_val = if s_val.is_finite() { s_val } else { 0.0 };
    FrontierScore {
        frontier_index,
        waypoint_in_odom_m,
        s_val,
        m_route,
        m_hist,
        m_room,
        score: s_val * m_route.value * m_hist.value * m_room.value,
    }
}

/// Scores every frontier (`s_val` from the value map over the neighbourhood of radius
/// `config.neighbourhood_radius_m`) and picks the goal.
///
/// ```
/// use glam::DVec2;
/// use sain_core::{CellIndex, Frontier, GridGeometry, ValueMap};
/// use sain_core::scoring::{score_frontiers, FrontierPriors, RouteMask, ScoringConfig};
/// let g = GridGeometry::centred(0.05, 20.0).unwrap();
/// let frontier = |x: f64, y: f64| {
///     let cell = g.cell_from_odom(DVec2::new(x, y)).unwrap();
///     Frontier { cells: vec![cell], waypoint_cell: cell, waypoint_in_odom_m: g.odom_from_cell(cell),
///                centroid_in_odom_m: g.odom_from_cell(cell) }
/// };
/// let frontiers = [frontier(3.0, 3.0), frontier(3.0, -3.0)];
/// let cfg = ScoringConfig::default();
/// let mut route = RouteMask::new(g);
/// route.set_corridor(&[DVec2::ZERO, DVec2::new(3.0, -3.0)], &cfg);
/// let priors = FrontierPriors { route: Some(&route), ..Default::default() };
/// // An empty value map scores 0 everywhere; the tie goes to the lowest index.
/// let ranking = score_frontiers(&frontiers, &ValueMap::new(g), &priors, &cfg);
/// assert_eq!(ranking.goal_index, Some(0));
/// assert!(ranking.scores[1].m_route.value > 3.0);
/// ```
pub fn score_frontiers(
    frontiers: &[Frontier],
    value: &ValueMap,
    priors: &FrontierPriors<'_>,
    config: &ScoringConfig,
) -> FrontierRanking {
    let r = config.neighbourhood_radius_m;
    let origin = value.geometry().origin_in_odom_m;
    let scores: Vec<FrontierScore> = frontiers
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let p = f.waypoint_in_odom_m;
            let near = p.is_finite() && (p - origin).abs().max_element() <= MAX_QUERY_DISTANCE_M;
            let s_val = if near && r.is_finite() {
                value.frontier_value(f, r) as f64
            } else {
                0.0
            };
            score_waypoint(i, p, s_val, priors, config)
        })
        .collect();
    let values: Vec<f64> = scores.iter().map(|s| s.score).collect();
    FrontierRanking {
        goal_index: argmax_lowest_index(&values),
        scores,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::maps::{CellIndex, Grid, GridGeometry};
    use proptest::prelude::*;

    fn g() -> GridGeometry {
        GridGeometry::centred(0.05, 20.0).unwrap()
    }

    fn frontier_at(p: DVec2) -> Frontier {
        let geo = g();
        let cell = geo.cell_from_odom(p).unwrap_or(CellIndex::new(0, 0));
        Frontier {
            cells: vec![cell],
            waypoint_cell: cell,
            waypoint_in_odom_m: p,
            centroid_in_odom_m: p,
        }
    }

    #[test]
    fn the_score_is_the_product_of_the_factors() {
        let geo = g();
        let cfg = ScoringConfig::default();
        let mut route = RouteMask::new(geo);
        route.set_corridor(&[DVec2::new(-2.0, 1.025), DVec2::new(2.0, 1.025)], &cfg);
        let mut hist = HistoryField::new(geo);
        hist.add_corridor(&[DVec2::new(0.025, -3.0), DVec2::new(0.025, 3.0)], &cfg);
        let region = Grid::filled(GridGeometry::new(0.1, DVec2::ZERO, 20, 20).unwrap(), true);
        let room = RoomMask::new(geo, &region, cfg.beta_room);
        let priors = FrontierPriors {
            route: Some(&route),
            history: Some(&hist),
            room: Some(&room),
        };
        let p = DVec2::new(0.525, 0.725);
        let s = score_waypoint(7, p, 0.6, &priors, &cfg);
        assert_eq!(s.frontier_index, 7);
        for f in [s.m_route, s.m_hist, s.m_room] {
            assert_eq!(f.state, PriorState::Applied);
            assert!(f.value > 1.0);
        }
        assert_eq!(s.m_route.value, route.mean_around(p, 0.5).unwrap());
        assert_eq!(s.m_hist.value, hist.mean_mask_around(p, 0.5).unwrap());
        assert_eq!(s.m_room.value, room.mean_around(p, 0.5).unwrap());
        let product = 0.6 * s.m_route.value * s.m_hist.value * s.m_room.value;
        assert!((s.score - product).abs() < 1e-12);
        // At the waypoint instead of averaged: the point is inside R*.
        let at = ScoringConfig {
            room_factor: RoomFactor::AtWaypoint,
            ..cfg
        };
        assert_eq!(score_waypoint(0, p, 0.6, &priors, &at).m_room.value, 1.25);
    }

    #[test]
    fn unavailable_priors_are_one() {
        let geo = g();
        let cfg = ScoringConfig::default();
        let route = RouteMask::new(geo); // no corridor
        let hist = HistoryField::new(geo); // nothing added
        for priors in [
            FrontierPriors::default(),
            FrontierPriors {
                route: Some(&route),
                history: Some(&hist),
                room: None,
            },
        ] {
            let s = score_waypoint(0, DVec2::new(1.0, 1.0), 0.4, &priors, &cfg);
            for f in [s.m_route, s.m_hist, s.m_room] {
                assert_eq!(
                    f,
                    PriorFactor {
                        value: 1.0,
                        state: PriorState::Unavailable
                    }
                );
            }
            assert_eq!(s.score, 0.4);
        }
    }

    #[test]
    fn ablations_turn_factors_to_one() {
        let geo = g();
        let cfg = ScoringConfig::default();
        let mut route = RouteMask::new(geo);
        route.set_corridor(&[DVec2::ZERO, DVec2::new(2.0, 0.0)], &cfg);
        let mut hist = HistoryField::new(geo);
        hist.add_corridor(&[DVec2::ZERO, DVec2::new(2.0, 0.0)], &cfg);
        let region = Grid::filled(geo, true);
        let room = RoomMask::new(geo, &region, cfg.beta_room);
        let priors = FrontierPriors {
            route: Some(&route),
            history: Some(&hist),
            room: Some(&room),
        };
        let p = DVec2::new(1.0, 0.0);
        let full = score_waypoint(0, p, 1.0, &priors, &cfg);
        let cases = [
            (cfg.with_bonuses(false, true, true), [false, true, true]),
            (cfg.with_bonuses(true, false, true), [true, false, true]),
            (cfg.with_bonuses(true, true, false), [true, true, false]),
            (cfg.with_bonuses(false, false, false), [false, false, false]),
        ];
        for (c, on) in cases {
            let s = score_waypoint(0, p, 1.0, &priors, &c);
            let got = [s.m_route, s.m_hist, s.m_room];
            let want = [full.m_route, full.m_hist, full.m_room];
            for k in 0..3 {
                if on[k] {
                    assert_eq!(got[k], want[k]);
                } else {
                    assert_eq!(
                        got[k],
                        PriorFactor {
                            value: 1.0,
                            state: PriorState::Disabled
                        }
                    );
                }
            }
            assert!(s.score < full.score || on == [true; 3]);
        }
    }

    /// Explicit `s_val`s through `score_waypoint` (a value map needs camera frames).
    #[test]
    fn argmax_prefers_the_corridor_when_values_are_equal() {
        let geo = g();
        let cfg = ScoringConfig::default();
        let mut route = RouteMask::new(geo);
        route.set_corridor(&[DVec2::ZERO, DVec2::new(0.0, -4.0)], &cfg);
        let priors = FrontierPriors {
            route: Some(&route),
            ..Default::default()
        };
        let points = [
            DVec2::new(3.0, 3.0),
            DVec2::new(0.0, -4.0),
            DVec2::new(-3.0, 0.0),
        ];
        let scores: Vec<f64> = points
            .iter()
            .enumerate()
            .map(|(i, &p)| score_waypoint(i, p, 0.5, &priors, &cfg).score)
            .collect();
        assert_eq!(argmax_lowest_index(&scores), Some(1));
        // Without a corridor the highest value wins.
        let none = FrontierPriors::default();
        let scores: Vec<f64> = points
            .iter()
            .zip([0.3, 0.5, 0.7])
            .enumerate()
            .map(|(i, (&p, v))| score_waypoint(i, p, v, &none, &cfg).score)
            .collect();
        assert_eq!(argmax_lowest_index(&scores), Some(2));
        // The route bonus can outweigh a higher value, as in the paper (up to 1 + beta_r).
        let scores: Vec<f64> = points
            .iter()
            .zip([0.3, 0.5, 0.7])
            .enumerate()
            .map(|(i, (&p, v))| score_waypoint(i, p, v, &priors, &cfg).score)
            .collect();
        assert_eq!(argmax_lowest_index(&scores), Some(1));
    }

    #[test]
    fn score_frontiers_uses_the_value_map_and_ranks() {
        let geo = g();
        let cfg = ScoringConfig::default();
        let value = ValueMap::new(geo);
        let frontiers = [
            frontier_at(DVec2::new(1.0, 1.0)),
            frontier_at(DVec2::new(-1.0, 1.0)),
        ];
        let r = score_frontiers(&frontiers, &value, &FrontierPriors::default(), &cfg);
        assert_eq!(r.scores.len(), 2);
        assert_eq!(r.goal_index, Some(0)); // all zero: lowest index
        assert_eq!(r.goal().map(|s| s.frontier_index), Some(0));
        let empty = score_frontiers(&[], &value, &FrontierPriors::default(), &cfg);
        assert!(empty.scores.is_empty() && empty.goal().is_none());
    }

    proptest! {
        #[test]
        fn never_panics_and_factors_stay_bounded(
            waypoints in prop::collection::vec((-1e6f64..1e6, -1e6f64..1e6), 0..6),
            near in prop::collection::vec((-12.0f64..12.0, -12.0f64..12.0), 0..6),
            corridor in prop::collection::vec((-15.0f64..15.0, -15.0f64..15.0), 0..5),
            weird in 0usize..4,
            radius in 0.0f64..2.0,
        ) {
            let geo = g();
            let cfg = ScoringConfig { neighbourhood_radius_m: radius, ..Default::default() };
            let corridor: Vec<DVec2> = corridor.iter().map(|&(x, y)| DVec2::new(x, y)).collect();
            let mut route = RouteMask::new(geo);
            route.set_corridor(&corridor, &cfg);
            let mut hist = HistoryField::new(geo);
            hist.add_corridor(&corridor, &cfg);
            hist.add_corridor(&corridor, &cfg);
            let region = Grid::filled(GridGeometry::new(0.1, DVec2::ZERO, 30, 30).unwrap(), true);
            let room = RoomMask::new(geo, &region, cfg.beta_room);
            let priors = FrontierPriors { route: Some(&route), history: Some(&hist), room: Some(&room) };
            let specials = [DVec2::new(f64::NAN, 0.0), DVec2::splat(f64::INFINITY), DVec2::splat(1e300), DVec2::ZERO];
            let mut frontiers: Vec<Frontier> = waypoints
                .iter()
                .chain(near.iter())
                .map(|&(x, y)| frontier_at(DVec2::new(x, y)))
                .collect();
            frontiers.push(frontier_at(specials[weird]));
            let ranking = score_frontiers(&frontiers, &ValueMap::new(geo), &priors, &cfg);
            prop_assert_eq!(ranking.scores.len(), frontiers.len());
            for s in &ranking.scores {
                prop_assert!(s.m_route.value >= 1.0 && s.m_route.value <= 1.0 + cfg.beta_r + 1e-6);
                prop_assert!(s.m_hist.value >= 1.0 && s.m_hist.value <= 1.0 + cfg.beta_h * 1.8 + 1e-6);
                prop_assert!(s.m_room.value >= 1.0 && s.m_room.value <= 1.0 + cfg.beta_room);
                prop_assert!(s.score.is_finite());
            }
            prop_assert!(ranking.goal_index.is_some());
        }
    }
}
