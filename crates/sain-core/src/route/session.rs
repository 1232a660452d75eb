//! Route sessions `T = (p*, C*, C-bar, eta)` and the memory that keeps them.
//!
//! A session starts when a route answer is grounded to a path `p*`. Its short-term corridor
//! `C*` (the path) feeds the route mask while the session is active; its history corridor
//! `C-bar` (the path extended along its terminal direction) joins the list of history
//! corridors for the decaying history field and stays there for the whole episode. The
//! session completes (`eta`) when the agent comes within `completion_radius_m` of the
//! corridor's endpoint, or when a new session replaces it.

use glam::DVec2;
use serde::{Deserialize, Serialize};

use super::{Corridor, PathProposal, RouteConfig};

/// Id of a session within an episode (0, 1, 2, ... in start order).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct RouteSessionId(pub u32);

/// Why a session ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SessionEnd {
    /// The agent reached the corridor's endpoint.
    ReachedEnd,
    /// A newer session replaced it.
    Replaced,
    /// It ran out of steps before its end was reached (the end may be unreachable).
    Expired,
}

/// One route session.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RouteSession {
    /// Its id.
    pub id: RouteSessionId,
    /// The selected path `p*`.
    pub path: PathProposal,
    /// The short-term corridor `C*`.
    pub corridor: Corridor,
    /// The history corridor `C-bar`.
    pub history_corridor: Corridor,
    /// How it ended; `None` while active (the completion flag `eta` is `end.is_some()`).
    pub end: Option<SessionEnd>,
    /// Distance to the corridor's endpoint that completes it, metres.
    pub completion_radius_m: f64,
}

impl RouteSession {
    /// A new active session on a path.
    pub fn new(id: RouteSessionId, path: PathProposal, config: &RouteConfig) -> Self {
        Self {
            id,
            corridor: Corridor::of_path(&path),
            history_corridor: Corridor::history_of_path(&path, config),
            path,
            end: None,
            completion_radius_m: config.completion_radius_m,
        }
    }

    /// The completion flag `eta`.
    pub fn is_completed(&self) -> bool {
        self.end.is_some()
    }

    /// Whether a position is within the completion radius of the corridor's endpoint.
    pub fn reaches_end(&self, position_in_odom_m: DVec2) -> bool {
        self.corridor
            .end_in_odom_m()
            .is_some_and(|e| e.distance(position_in_odom_m) <= self.completion_radius_m)
    }
}

/// A history corridor with the session it came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HistoryCorridor {
    /// The session.
    pub session: RouteSessionId,
    /// Its history corridor `C-bar`.
    pub corridor: Corridor,
}

/// All route sessions of an episode: at most one active, every history corridor kept.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RouteMemory {
    sessions: Vec<RouteSession>,
    history: Vec<HistoryCorridor>,
}

impl RouteMemory {
    /// An empty memory.
    pub fn new() -> Self {
        Self::default()
    }

    /// Starts a session on `path`, ending the active one as replaced, and adds the new
    /// history corridor to the list.
    pub fn start(&mut self, path: PathProposal, config: &RouteConfig) -> RouteSessionId {
        if let Some(old) = self.sessions.last_mut() {
            if old.end.is_none() {
                old.end = Some(SessionEnd::Replaced);
            }
        }
        let id = RouteSessionId(self.sessions.len() as u32);
        let session = RouteSession::new(id, path, config);
        self.history.push(HistoryCorridor {
            session: id,
            corridor: session.history_corridor.clone(),
        });
        self.sessions.push(session);
        id
    }

    /// Completes the active session if the agent has reached its corridor's endpoint;
    /// returns `Some(SessionEnd::ReachedEnd)` on the step it completes.
    pub fn update(&mut self, agent_position_in_odom_m: DVec2) -> Option<SessionEnd> {
        let session = self.sessions.last_mut()?;
        if session.end.is_none() && session.reaches_end(agent_position_in_odom_m) {
            session.end = Some(SessionEnd::ReachedEnd);
            return session.end;
        }
        None
    }

    /// Ends the active session as [`SessionEnd::Expired`]; `true` if there was one.
    pub fn expire(&mut self) -> bool {
        match self.sessions.last_mut() {
            Some(s) if s.end.is_none() => {
                s.end = Some(SessionEnd::Expired);
                true
            }
            _ => false,
        }
    }

    /// The active session, if any.
    pub fn active(&self) -> Option<&RouteSession> {
        self.sessions.last().filter(|s| s.end.is_none())
    }

    /// The active session's short-term corridor `C*` (for the route mask), if any.
    pub fn route_corridor(&self) -> Option<&Corridor> {
        self.active().map(|s| &s.corridor)
    }

    /// Every session so far, in start order.
    pub fn sessions(&self) -> &[RouteSession] {
        &self.sessions
    }

    /// Every history corridor so far, oldest first (for the history field).
    pub fn history_corridors(&self) -> &[HistoryCorridor] {
        &self.history
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::route::{BranchId, PathEnd, PathId};

    fn path_to(end: DVec2) -> PathProposal {
        PathProposal {
            id: PathId(0),
            first_branch: BranchId(0),
            nodes: Vec::new(),
            polyline_in_odom_m: vec![DVec2::ZERO, end],
            length_m: end.length(),
            turns: Vec::new(),
            end: PathEnd::Leaf,
        }
    }

    #[test]
    fn a_session_completes_at_the_corridor_endpoint() {
        let config = RouteConfig::default();
        let mut memory = RouteMemory::new();
        assert_eq!(memory.update(DVec2::ZERO), None);
        let id = memory.start(path_to(DVec2::new(4.0, 0.0)), &config);
        assert_eq!(memory.active().unwrap().id, id);
        assert!(memory.route_corridor().is_some());
        // Walking along the corridor does not complete it...
        for x in [0.5, 1.5, 2.5] {
            assert_eq!(memory.update(DVec2::new(x, 0.1)), None);
            assert!(!memory.sessions()[0].is_completed());
        }
        // ... arriving within the radius does, once.
        let near_end = DVec2::new(4.0 - config.completion_radius_m * 0.9, 0.0);
        assert_eq!(memory.update(near_end), Some(SessionEnd::ReachedEnd));
        assert_eq!(memory.update(near_end), None);
        assert!(memory.sessions()[0].is_completed());
        assert!(memory.active().is_none() && memory.route_corridor().is_none());
        // The history corridor stays.
        assert_eq!(memory.history_corridors().len(), 1);
        assert_eq!(memory.history_corridors()[0].session, id);
    }

    #[test]
    fn a_new_session_replaces_the_old_one_and_keeps_its_history() {
        let config = RouteConfig::default();
        let mut memory = RouteMemory::new();
        let first = memory.start(path_to(DVec2::new(4.0, 0.0)), &config);
        let second = memory.start(path_to(DVec2::new(0.0, -3.0)), &config);
        assert_ne!(first, second);
        assert_eq!(memory.sessions()[0].end, Some(SessionEnd::Replaced));
        assert_eq!(memory.active().unwrap().id, second);
        // The active corridor is the new one: reaching the old endpoint completes nothing.
        assert_eq!(memory.update(DVec2::new(4.0, 0.0)), None);
        assert!(memory.active().is_some());
        let history = memory.history_corridors();
        assert_eq!(history.len(), 2);
        assert_eq!(history[0].session, first);
        assert_eq!(history[0].corridor, memory.sessions()[0].history_corridor);
        // The old history corridor runs on beyond the old path's end along +x.
        let old_end = history[0].corridor.end_in_odom_m().unwrap();
        assert!((old_end.x - (4.0 + config.history_extension_m)).abs() < 1e-9);
        assert_eq!(history[1].session, second);
        // A session that completed keeps its end when a new one starts.
        assert_eq!(
            memory.update(DVec2::new(0.0, -3.0)),
            Some(SessionEnd::ReachedEnd)
        );
        let third = memory.start(path_to(DVec2::new(-2.0, 0.0)), &config);
        assert_eq!(memory.sessions()[1].end, Some(SessionEnd::ReachedEnd));
        assert_eq!(memory.active().unwrap().id, third);
        assert_eq!(memory.history_corridors().len(), 3);
    }

    #[test]
    fn an_expired_session_is_no_longer_active_but_keeps_its_history() {
        let config = RouteConfig::default();
        let mut memory = RouteMemory::new();
        assert!(!memory.expire());
        memory.start(path_to(DVec2::new(4.0, 0.0)), &config);
        assert!(memory.expire());
        assert!(memory.active().is_none());
        assert_eq!(memory.sessions()[0].end, Some(SessionEnd::Expired));
        assert_eq!(memory.history_corridors().len(), 1);
        // Reaching the end later completes nothing.
        assert_eq!(memory.update(DVec2::new(4.0, 0.0)), None);
        assert!(!memory.expire());
    }
}
