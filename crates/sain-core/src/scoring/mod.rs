//! SAIN's masks and frontier score (the paper's "Route Mask and Frontier Scoring").
//!
//! Three priors multiply the value map's frontier value `s_val(xi)`:
//! - [`RouteMask`] `M_route(x) = 1 + beta_r exp(-dist(x, C*)^2 / (2 sigma_r^2))` around the
//!   current short-term corridor `C*`;
//! - [`HistoryField`] `H_t = gamma H_{t-1} + beta_h exp(-dist(x, C-bar)^2 / (2 sigma_h^2))`,
//!   updated each time a history corridor `C-bar` is added, with `M_hist = 1 + H_t`;
//! - [`RoomMask`] `M_room(x) = 1 + beta_room 1[x in R*]` for the target-relevant room.
//!
//! [`score_frontiers`] gives `s(xi) = s_val(xi) m_route(xi) m_hist(xi) m_room(xi)` for every
//! frontier, with each factor and why it is what it is, and the goal `argmax s`.
//! Corridors are polylines in the odometry frame (`&[DVec2]`, metres); all masks live on the
//! maps' [`GridGeometry`](crate::maps::GridGeometry).

pub mod config;
pub mod corridor_distance;
pub mod error;
pub mod frontier_score;
pub mod history_field;
pub mod neighbourhood;
pub mod room_mask;
pub mod route_mask;

pub use config::{RoomFactor, ScoringConfig};
pub use corridor_distance::CorridorDistance;
pub use error::ScoringError;
pub use frontier_score::{
    score_frontiers, FrontierPriors, FrontierRanking, FrontierScore, PriorFactor, PriorState,
};
pub use history_field::HistoryField;
pub use room_mask::RoomMask;
pub use route_mask::RouteMask;
