//! Route-answer grounding and route sessions (paper Sec. IV-E1).
//!
//! A route answer `alpha_t` ("turn around and go into the kitchen") is grounded to a path of
//! the graph map G:
//! 1. [`proposals`]: a bounded depth-first search from the nearest node `v_t` emits paths that
//!    end at informative events (leaf, branch, significant turn, length or depth limit);
//! 2. [`ranking`]: the key `rho` (target-length compatibility, turn count, useful progress,
//!    turn evidence) and the branch-balanced Top-B shortlist `P_local`;
//! 3. [`describe`]: the descriptions `phi(p_k)` (initial turn, node sequence, length, room
//!    trace) as text and as [`sain_models::PathCues`];
//! 4. [`grounding`]: the matcher ([`sain_models::Language::match_route`]) selects `p*`;
//! 5. [`session`]: the route session `(p*, C*, C-bar, eta)` and the list of history
//!    corridors ([`corridor`]) that the route and history masks are drawn from.
//!
//! Everything is in the odometry frame (metres, radians); nothing here does I/O.

pub mod config;
pub mod corridor;
pub mod describe;
pub mod error;
pub mod grounding;
pub mod heading;
pub mod polyline;
pub mod proposals;
pub mod ranking;
pub mod session;
pub mod turns;

pub use config::{HeadingFallback, RankingWeights, RouteConfig};
pub use corridor::Corridor;
pub use describe::{describe_path, initial_turn_rad, room_trace, RoomLookup};
pub use error::RouteError;
pub use grounding::{ground_route_answer, Grounding, RouteContext};
pub use proposals::{propose_paths, BranchId, PathEnd, PathId, PathNode, PathProposal, PathTurn};
pub use ranking::{
    rank_and_select, rank_key, top_per_group, ProgressField, RankKey, RankedPath, RouteHints,
    TurnDirection,
};
pub use session::{HistoryCorridor, RouteMemory, RouteSession, RouteSessionId, SessionEnd};
pub use turns::{significant_turns, PolylineTurn};
