//! Route answers and path descriptions: movement cues, and matching an answer to a path.
//!
//! A route answer ("Turn around, walk about two meters and enter the kitchen") becomes a
//! [`RouteIntent`]: the initial heading (the first turn, unless a walk comes first), its angle
//! when given, the walked distance, later turns, rooms to enter and landmarks. Each candidate
//! path becomes a [`PathSummary`] (from its [`PathCues`] when present, else by parsing its
//! text with the same rules). The score combines heading, room, length and later-turn
//! agreement with the weights below; ties go to the earlier path in the request.

use std::f64::consts::PI;

use crate::builtin::lexicon::{parse_number, tokenize, Lexicon, TermKind};
use crate::builtin::priors::room_prior;
use crate::ops::{PathCues, PathDescription};
use crate::types::Attribute;

/// Weight of the initial-heading agreement.
pub const HEADING_WEIGHT: f64 = 3.0;
/// Weight of the room agreement.
pub const ROOM_WEIGHT: f64 = 2.0;
/// Weight of the length agreement.
pub const LENGTH_WEIGHT: f64 = 1.0;
/// Weight of the later-turns agreement.
pub const LATER_TURNS_WEIGHT: f64 = 1.0;
/// Weight of the target's room prior along the path (used when the answer names no room).
pub const ROOM_PRIOR_WEIGHT: f64 = 0.5;
/// Length mismatch (metres) at which the length agreement falls to `1/e`.
pub const LENGTH_SCALE_M: f64 = 3.0;
pub use crate::ops::{Heading, RouteIntent, AROUND_LIMIT_RAD, STRAIGHT_LIMIT_RAD};

/// One movement cue, in text order.
#[derive(Debug, Clone, PartialEq)]
pub enum RouteCue {
    /// A turn, with its angle (CCW positive, radians) when the text gives one.
    Turn {
        /// Direction class.
        heading: Heading,
        /// Signed angle, radians, if stated.
        angle_rad: Option<f64>,
    },
    /// Go straight / forward.
    Straight,
    /// Walk a distance, metres.
    Distance {
        /// Metres.
        metres: f64,
    },
    /// Enter or go to a room (canonical name).
    Room {
        /// Canonical room.
        room: &'static str,
    },
    /// An object passed or turned at (canonical category).
    Landmark {
        /// Canonical category.
        category: &'static str,
    },
}

/// Reads the movement cues of a route text.
pub fn parse_cues(lexicon: &Lexicon, text: &str) -> Vec<RouteCue> {
    let tokens = tokenize(text);
    let terms = lexicon.find_terms(&tokens);
    let mut cues: Vec<(usize, RouteCue)> = Vec::new();
    let mut i = 0;
    while i < tokens.len() {
        let t = tokens.get(i).map(String::as_str).unwrap_or("");
        let prev = |k: usize| {
            i.checked_sub(k)
                .and_then(|j| tokens.get(j))
                .map(String::as_str)
        };
        let next = |k: usize| tokens.get(i + k).map(String::as_str);
        // Numbers with units.
        if let Some((value, used)) = parse_number(&tokens, i) {
            let unit = tokens.get(i + used).map(String::as_str);
            match unit {
                Some("m" | "meter" | "meters" | "metre" | "metres" | "meter." | "mtr") => {
                    cues.push((i, RouteCue::Distance { metres: value }));
                    i += used + 1;
                    continue;
                }
                Some("step" | "steps") => {
                    // A step of the robot is 0.25 m; people's steps are longer. Use 0.5 m.
                    cues.push((
                        i,
                        RouteCue::Distance {
                            metres: value * 0.5,
                        },
                    ));
                    i += used + 1;
                    continue;
                }
                Some("degree" | "degrees" | "deg") => {
                    attach_angle(&mut cues, &tokens, i, value.to_radians());
                    i += used + 1;
                    continue;
                }
                _ => {}
            }
        }
        match t {
            "left" => push_turn(&mut cues, &tokens, i, Heading::Left),
            "right" => {
                let not_direction = matches!(
                    next(1),
                    Some("path" | "way" | "direction" | "one" | "answer" | "track" | "route")
                ) || matches!(prev(1), Some("all" | "is"))
                    && !matches!(prev(2), Some("turn"));
                if !not_direction {
                    push_turn(&mut cues, &tokens, i, Heading::Right);
                }
            }
            "around" | "back" | "behind" | "backwards" | "backward" => {
                let is_approx = t == "around" && parse_number(&tokens, i + 1).is_some();
                let turn_context = matches!(
                    prev(1),
                    Some(
                        "turn"
                            | "turning"
                            | "spin"
                            | "rotate"
                            | "go"
                            | "head"
                            | "walk"
                            | "come"
                            | "you"
                    )
                ) || t == "behind"
                    || t == "backwards"
                    || t == "backward";
                if !is_approx && turn_context {
                    cues.push((
                        i,
                        RouteCue::Turn {
                            heading: Heading::Around,
                            angle_rad: None,
                        },
                    ));
                }
            }
            "u" if matches!(next(1), Some("turn")) => {
                cues.push((
                    i,
                    RouteCue::Turn {
                        heading: Heading::Around,
                        angle_rad: None,
                    },
                ));
            }
            "straight" | "forward" | "forwards" | "ahead" => cues.push((i, RouteCue::Straight)),
            _ => {}
        }
        i += 1;
    }
    for term in &terms {
        let leaving = term
            .start
            .checked_sub(1)
            .and_then(|j| tokens.get(j))
            .is_some_and(|w| matches!(w.as_str(), "leave" | "exit" | "of" | "from"));
        match term.kind {
            TermKind::Attribute(Attribute::Room) if !leaving => {
                cues.push((
                    term.start,
                    RouteCue::Room {
                        room: term.canonical,
                    },
                ));
            }
            TermKind::Category => cues.push((
                term.start,
                RouteCue::Landmark {
                    category: term.canonical,
                },
            )),
            _ => {}
        }
    }
    cues.sort_by_key(|(pos, _)| *pos);
    cues.into_iter().map(|(_, c)| c).collect()
}

fn push_turn(cues: &mut Vec<(usize, RouteCue)>, tokens: &[String], i: usize, heading: Heading) {
    // "turn 90 degrees to the left": an angle just before, with no turn yet, belongs here.
    if let Some((
        _,
        RouteCue::Turn {
            heading: h,
            angle_rad,
        },
    )) = cues.last_mut()
    {
        if *h == Heading::Straight {
            *h = heading;
            if let Some(a) = angle_rad.as_mut() {
                *a = signed(heading, *a);
            }
            return;
        }
    }
    let _ = tokens;
    cues.push((
        i,
        RouteCue::Turn {
            heading,
            angle_rad: None,
        },
    ));
}

fn signed(heading: Heading, angle_rad: f64) -> f64 {
    match heading {
        Heading::Right => -angle_rad.abs(),
        Heading::Around => PI.copysign(angle_rad),
        _ => angle_rad.abs(),
    }
}

/// Gives an angle to the nearest turn within six tokens before it; otherwise the angle starts
/// a turn whose direction comes later ("rotate ninety degrees to the left").
fn attach_angle(cues: &mut Vec<(usize, RouteCue)>, tokens: &[String], i: usize, angle_rad: f64) {
    let _ = tokens;
    if let Some((
        pos,
        RouteCue::Turn {
            heading,
            angle_rad: a,
        },
    )) = cues.last_mut()
    {
        if a.is_none() && i.saturating_sub(*pos) <= 6 && *heading != Heading::Around {
            *a = Some(signed(*heading, angle_rad));
            return;
        }
    }
    // Direction not known yet: record as a provisional straight-classed turn to be fixed by
    // the next direction word (see `push_turn`).
    cues.push((
        i,
        RouteCue::Turn {
            heading: Heading::Straight,
            angle_rad: Some(angle_rad),
        },
    ));
}

/// Builds the intent of a route answer; rooms equal to `current_room` are ignored.
pub fn route_intent(lexicon: &Lexicon, answer: &str, current_room: Option<&str>) -> RouteIntent {
    let cues = parse_cues(lexicon, answer);
    let mut intent = RouteIntent::default();
    let mut walked_before_turn = false;
    let mut total = 0.0;
    let mut any_distance = false;
    let mut saw_straight = false;
    for cue in &cues {
        match cue {
            RouteCue::Turn { heading, angle_rad } => {
                let heading = match angle_rad {
                    Some(a) if *heading == Heading::Straight => Heading::of_angle(*a),
                    _ => *heading,
                };
                if intent.initial.is_none() && !walked_before_turn {
                    intent.initial = Some(heading);
                    intent.initial_angle_rad = *angle_rad;
                } else {
                    if intent.initial.is_none() {
                        intent.initial = Some(Heading::Straight);
                    }
                    intent.later_turns.push(heading);
                }
            }
            RouteCue::Straight => saw_straight = true,
            RouteCue::Distance { metres } => {
                walked_before_turn = true;
                any_distance = true;
                total += metres;
            }
            RouteCue::Room { room } => {
                if Some(*room) != current_room && !intent.rooms.iter().any(|r| r == room) {
                    intent.rooms.push(room.to_string());
                }
            }
            RouteCue::Landmark { category } => intent.landmarks.push(category.to_string()),
        }
    }
    if intent.initial.is_none() && (saw_straight || walked_before_turn) {
        intent.initial = Some(Heading::Straight);
    }
    if any_distance {
        intent.distance_m = Some(total);
    }
    intent.first_leg_m = first_leg_m(&cues);
    intent
}

/// The first leg: the distances walked after the initial turn, up to the next turn; `None`
/// when no distance comes before a later turn.
fn first_leg_m(cues: &[RouteCue]) -> Option<f64> {
    let mut first_leg = 0.0;
    let mut walked = false;
    for cue in cues {
        match cue {
            RouteCue::Distance { metres } if metres.is_finite() && *metres > 0.0 => {
                first_leg += metres;
                walked = true;
            }
            RouteCue::Turn { .. } if walked => break,
            _ => {}
        }
    }
    walked.then_some(first_leg)
}

/// A candidate path as the matcher sees it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PathSummary {
    /// Initial heading change (CCW positive), radians, when known.
    pub initial_turn_rad: Option<f64>,
    /// Initial heading class, when known.
    pub initial: Option<Heading>,
    /// Length, metres, when known.
    pub length_m: Option<f64>,
    /// Later turn classes.
    pub later_turns: Vec<Heading>,
    /// Rooms along the path (canonical where the lexicon knows them).
    pub rooms: Vec<String>,
}

/// Summarises a path: its cues if given, else its text parsed with the route rules.
pub fn summarise_path(lexicon: &Lexicon, path: &PathDescription) -> PathSummary {
    match &path.cues {
        Some(cues) => from_cues(lexicon, cues),
        None => {
            let intent = route_intent(lexicon, &path.text, None);
            let initial_turn_rad = intent.initial_angle_rad.or(match intent.initial {
                Some(Heading::Straight) => Some(0.0),
                _ => None,
            });
            PathSummary {
                initial_turn_rad,
                initial: intent.initial,
                length_m: intent.distance_m,
                later_turns: intent.later_turns,
                rooms: intent.rooms,
            }
        }
    }
}

fn from_cues(lexicon: &Lexicon, cues: &PathCues) -> PathSummary {
    PathSummary {
        initial_turn_rad: Some(cues.initial_turn_rad),
        initial: Some(Heading::of_angle(cues.initial_turn_rad)),
        length_m: Some(cues.length_m),
        later_turns: cues
            .turns_rad
            .iter()
            .map(|a| Heading::of_angle(*a))
            .filter(|h| *h != Heading::Straight)
            .collect(),
        rooms: cues.rooms.iter().map(|r| lexicon.room_or_self(r)).collect(),
    }
}

/// The score of one path for an intent, in `[0, 1]`, or `None` if nothing could be compared.
pub fn path_score(intent: &RouteIntent, path: &PathSummary, target: Option<&str>) -> Option<f64> {
    let mut sum = 0.0;
    let mut weights = 0.0;
    if let Some(wanted) = intent.initial {
        let agreement = match (intent.initial_angle_rad, path.initial_turn_rad) {
            (Some(a), Some(p)) => {
                let diff = wrap_angle(a - p).abs();
                (1.0 - diff / (PI / 2.0)).max(0.0)
            }
            (None, Some(p)) => {
                let class = Heading::of_angle(p);
                if wanted == Heading::Around {
                    // Closer to a half turn is better.
                    class
                        .agreement(wanted)
                        .max((p.abs() - PI / 2.0).max(0.0) / (PI / 2.0))
                } else {
                    class.agreement(wanted)
                }
            }
            (_, None) => path.initial.map_or(0.5, |h| h.agreement(wanted)),
        };
        sum += HEADING_WEIGHT * agreement;
        weights += HEADING_WEIGHT;
    }
    if !intent.rooms.is_empty() {
        let agreement = if path.rooms.is_empty() {
            0.5
        } else {
            let hits = intent
                .rooms
                .iter()
                .filter(|r| path.rooms.iter().any(|p| p == *r))
                .count();
            hits as f64 / intent.rooms.len() as f64
        };
        sum += ROOM_WEIGHT * agreement;
        weights += ROOM_WEIGHT;
    } else if let Some(target) = target {
        if !path.rooms.is_empty() {
            let best = path
                .rooms
                .iter()
                .map(|r| f64::from(room_prior(target, r)))
                .fold(0.0, f64::max);
            sum += ROOM_PRIOR_WEIGHT * best;
            weights += ROOM_PRIOR_WEIGHT;
        }
    }
    if let (Some(d), Some(l)) = (intent.distance_m, path.length_m) {
        sum += LENGTH_WEIGHT * (-(d - l).abs() / LENGTH_SCALE_M).exp();
        weights += LENGTH_WEIGHT;
    }
    if !intent.later_turns.is_empty() {
        let matched = intent
            .later_turns
            .iter()
            .zip(&path.later_turns)
            .filter(|(a, b)| a == b)
            .count();
        sum += LATER_TURNS_WEIGHT * matched as f64 / intent.later_turns.len() as f64;
        weights += LATER_TURNS_WEIGHT;
    }
    (weights > 0.0).then(|| sum / weights)
}

/// Wraps an angle to `(-pi, pi]`, radians.
pub fn wrap_angle(angle_rad: f64) -> f64 {
    let mut a = angle_rad % (2.0 * PI);
    if a > PI {
        a -= 2.0 * PI;
    } else if a <= -PI {
        a += 2.0 * PI;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    fn intent(text: &str) -> RouteIntent {
        route_intent(&Lexicon::new(), text, None)
    }

    #[test]
    fn initial_heading_from_turns_and_walks() {
        assert_eq!(
            intent("Turn around and go straight.").initial,
            Some(Heading::Around)
        );
        assert_eq!(
            intent("Step forward along the direction after you turn around from your current view")
                .initial,
            Some(Heading::Around)
        );
        let w = intent("Walk forward about 2 meters, then turn right near the sofa.");
        assert_eq!(w.initial, Some(Heading::Straight));
        assert_eq!(w.later_turns, vec![Heading::Right]);
        assert_eq!(w.distance_m, Some(2.0));
        assert_eq!(w.landmarks, vec!["sofa"]);
        let l = intent(
            "1. Turn left about ninety degrees. 2. Walk around three metres and enter the kitchen.",
        );
        assert_eq!(l.initial, Some(Heading::Left));
        assert!((l.initial_angle_rad.unwrap() - PI / 2.0).abs() < 1e-9);
        assert_eq!(l.distance_m, Some(3.0));
        assert_eq!(l.rooms, vec!["kitchen"]);
    }

    #[test]
    fn angles_in_words_and_digits_and_either_order() {
        let a = intent("rotate 60 degrees to the right");
        assert_eq!(a.initial, Some(Heading::Right));
        assert!((a.initial_angle_rad.unwrap() + 60f64.to_radians()).abs() < 1e-9);
        let b = intent("turn right about sixty degrees");
        assert_eq!(b.initial_angle_rad, a.initial_angle_rad);
        // "the right path" is not a direction.
        assert_eq!(
            intent("That is the right path, keep going straight").initial,
            Some(Heading::Straight)
        );
        assert!(intent("I am not sure").is_empty());
    }

    #[test]
    fn heading_classes() {
        assert_eq!(Heading::of_angle(0.1), Heading::Straight);
        assert_eq!(Heading::of_angle(1.0), Heading::Left);
        assert_eq!(Heading::of_angle(-1.0), Heading::Right);
        assert_eq!(Heading::of_angle(-2.5), Heading::Around);
        assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
    }
}
