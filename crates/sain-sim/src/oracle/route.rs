//! Route answers: a [`RoutePlan`] put into words, with seeded synonyms and either numbered
//! steps ("1. Turn around. 2. Walk forward about 2 meters and enter the kitchen.") or one
//! chained sentence ("Turn around, then walk forward about 2 meters and enter the kitchen.").
//!
//! Distances are rounded to half metres and angles to 10 degrees; the words "left" and
//! "right" appear only as turn directions (and in "It is right here", the at-goal answer
//! PROTOCOL.md quotes), so a parser can read them.

use rand::Rng;

use super::phrasing::{capitalise, chance, metres_phrase, pick, pick_index};
use super::route_plan::{InitialTurn, Landmark, RouteEvent, RoutePlan, Side};
use super::words::{ValueKind, WordTables};

/// A leg shorter than this is not spoken as a distance, metres.
const MIN_SPOKEN_LEG_M: f64 = 0.5;

/// Words the route answers choose among.
const VERBS: &[&str] = &["walk", "go", "head", "move"];
const DIRECTIONS: &[&str] = &["straight", "forward", "straight ahead"];
const ABOUT: &[&str] = &["about", "around", "roughly"];

/// Puts a route plan into words. `category` names the target ("chair"); rooms and landmarks
/// are named with the oracle's own `words` ("the lounge", "the navy couch").
pub(crate) fn phrase_route<R: Rng>(
    plan: &RoutePlan,
    category: &str,
    words: &WordTables,
    rng: &mut R,
) -> String {
    match plan {
        RoutePlan::NoPath => pick(
            rng,
            &[
                "Sorry, I cannot find a way there from here.",
                "I don't see a way to get there from where you are.",
            ],
        )
        .to_string(),
        RoutePlan::AtGoal => match pick_index(rng, 3) {
            0 => "It is right here, close to you.".to_string(),
            1 => format!("You are already there; the {category} is very close to you."),
            _ => format!("The {category} is here, just around you."),
        },
        RoutePlan::Route {
            initial,
            events,
            described_m,
            reaches_goal,
        } => {
            let steps = RouteSteps {
                initial: *initial,
                events,
                described_m: *described_m,
                reaches_goal: *reaches_goal,
            };
            phrase_steps(&steps, category, words, rng)
        }
    }
}

/// The parts of a [`RoutePlan::Route`] that the words follow.
struct RouteSteps<'a> {
    initial: InitialTurn,
    events: &'a [RouteEvent],
    described_m: f64,
    reaches_goal: bool,
}

fn phrase_steps<R: Rng>(
    steps: &RouteSteps<'_>,
    category: &str,
    words: &WordTables,
    rng: &mut R,
) -> String {
    let RouteSteps {
        initial,
        events,
        described_m,
        reaches_goal,
    } = *steps;
    // The paper's example wording for "turn around and go straight".
    if initial == InitialTurn::Around && events.is_empty() && !reaches_goal && chance(rng, 0.3) {
        return "Step forward along the direction after you turn around from your current view."
            .to_string();
    }
    let mut clauses: Vec<String> = Vec::new();
    match initial {
        InitialTurn::Straight => {}
        InitialTurn::Around => clauses.push(
            pick(
                rng,
                &[
                    "turn around",
                    "turn back",
                    "turn around from your current view",
                ],
            )
            .to_string(),
        ),
        InitialTurn::Turn { side, degrees } => {
            let s = side.word();
            clauses.push(match pick_index(rng, 3) {
                0 => format!("turn {s} about {degrees} degrees"),
                1 => format!("turn about {degrees} degrees to your {s}"),
                _ => format!("turn {s} roughly {degrees} degrees"),
            });
        }
    }
    // One adjective kind per answer, and a landmark is named once in a row: the same object
    // with two adjectives would read as two objects.
    let by_colour = chance(rng, 0.7);
    let mut last_landmark = None;
    let mut previous_m = 0.0;
    for event in events {
        let leg_m = (event.at_m() - previous_m).max(0.0);
        let landmark = match event {
            RouteEvent::Turn {
                landmark: Some(l), ..
            } if last_landmark != Some(l.id) => {
                last_landmark = Some(l.id);
                Some(landmark_phrase(l, by_colour, words, rng))
            }
            _ => None,
        };
        clauses.push(event_clause(event, leg_m, landmark, words, rng));
        previous_m = event.at_m();
    }
    let last_leg_m = (described_m - previous_m).max(0.0);
    let goal = |rng: &mut R| match pick_index(rng, 3) {
        0 => format!("you will find the {category} there"),
        1 => format!("the {category} will be in front of you"),
        _ => format!("you will reach the {category}"),
    };
    if last_leg_m >= MIN_SPOKEN_LEG_M || clauses.is_empty() {
        let walk = walk_clause(last_leg_m, rng);
        if reaches_goal {
            let g = goal(rng);
            clauses.push(format!("{walk} and {g}"));
        } else {
            clauses.push(walk);
        }
    } else if reaches_goal {
        clauses.push(goal(rng));
    }
    join_clauses(&clauses, rng)
}

/// "walk forward about 2 meters".
fn walk_clause<R: Rng>(leg_m: f64, rng: &mut R) -> String {
    let verb = pick(rng, VERBS);
    let direction = pick(rng, DIRECTIONS);
    let about = pick(rng, ABOUT);
    format!("{verb} {direction} {about} {}", metres_phrase(leg_m))
}

/// "the olive couch" or "the oak table", in the oracle's own words.
fn landmark_phrase<R: Rng>(
    landmark: &Landmark,
    by_colour: bool,
    words: &WordTables,
    rng: &mut R,
) -> String {
    let adjective = if by_colour {
        super::colour_names::name_colour(landmark.paint_rgb, words.colour_habit, rng).to_string()
    } else {
        words.word(ValueKind::Material, landmark.material.name(), rng)
    };
    let noun = words.word(ValueKind::Category, landmark.category.name(), rng);
    format!("the {adjective} {noun}")
}

/// One event in words; `landmark` is the phrase naming the turn's landmark, if any.
fn event_clause<R: Rng>(
    event: &RouteEvent,
    leg_m: f64,
    landmark: Option<String>,
    words: &WordTables,
    rng: &mut R,
) -> String {
    let spoken_leg = leg_m >= MIN_SPOKEN_LEG_M;
    match event {
        RouteEvent::Turn { side, around, .. } => {
            let turn = turn_words(*side, *around);
            match landmark {
                Some(lm) => {
                    if !spoken_leg {
                        return format!("{turn} near {lm}");
                    }
                    match pick_index(rng, 3) {
                        0 => format!("{} and {turn} near {lm}", walk_clause(leg_m, rng)),
                        1 => format!(
                            "{turn} near {lm}, {} {} ahead",
                            pick(rng, ABOUT),
                            metres_phrase(leg_m)
                        ),
                        _ => format!(
                            "{} {} until you are near {lm}, then {turn}",
                            pick(rng, VERBS),
                            pick(rng, DIRECTIONS)
                        ),
                    }
                }
                None => {
                    if !spoken_leg {
                        return turn;
                    }
                    let d = metres_phrase(leg_m);
                    match pick_index(rng, 3) {
                        0 => format!("{turn} after walking around {d}"),
                        1 => format!("after walking around {d}, {turn}"),
                        _ => format!("{} and then {turn}", walk_clause(leg_m, rng)),
                    }
                }
            }
        }
        RouteEvent::EnterRoom {
            room_type,
            same_type_as_previous,
            ..
        } => {
            let room_words = words.word(ValueKind::Room, room_type.name(), rng);
            let room = if *same_type_as_previous {
                format!("the other {room_words}")
            } else {
                format!("the {room_words}")
            };
            if !spoken_leg {
                return format!("{} {room}", pick(rng, &["enter", "go into", "walk into"]));
            }
            match pick_index(rng, 3) {
                0 => format!("{} and enter {room}", walk_clause(leg_m, rng)),
                1 => format!(
                    "{} {} {} {} into {room}",
                    pick(rng, VERBS),
                    pick(rng, DIRECTIONS),
                    pick(rng, ABOUT),
                    metres_phrase(leg_m)
                ),
                _ => format!(
                    "go through the doorway {} {} ahead and enter {room}",
                    pick(rng, ABOUT),
                    metres_phrase(leg_m)
                ),
            }
        }
    }
}

/// "turn left", "turn right" or "turn around".
fn turn_words(side: Side, around: bool) -> String {
    if around {
        "turn around".to_string()
    } else {
        format!("turn {}", side.word())
    }
}

/// Numbered steps or one chained sentence.
fn join_clauses<R: Rng>(clauses: &[String], rng: &mut R) -> String {
    match clauses {
        [] => String::new(),
        [one] => format!("{}.", capitalise(one)),
        _ if chance(rng, 0.5) => clauses
            .iter()
            .enumerate()
            .map(|(k, c)| format!("{}. {}.", k + 1, capitalise(c)))
            .collect::<Vec<_>>()
            .join(" "),
        [first, rest @ ..] => {
            let mut text = capitalise(first);
            for c in rest {
                text.push_str(pick(
                    rng,
                    &[", then ", "; then ", ", and after that ", "; next, "],
                ));
                text.push_str(c);
            }
            text.push('.');
            text
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalogue::{Colour, RoomType};
    use crate::oracle::colour_names::NamingHabit;
    use crate::oracle::config::OracleConfig;
    use crate::oracle::route_plan::plan_route;
    use crate::oracle::test_scenes::two_chairs;
    use crate::oracle::text::tokens;
    use glam::DVec2;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use sain_types::Pose2;
    use std::f64::consts::{FRAC_PI_2, PI};

    fn v(x: f64, y: f64) -> DVec2 {
        DVec2::new(x, y)
    }

    /// Route answers over several seeds for an agent at `pose` with `path`, in
    /// [`two_chairs`] (plus optional extra objects built by the caller).
    fn route_answers(pose: Pose2, path: &[DVec2]) -> Vec<String> {
        let (house, target, _) = two_chairs();
        let t = house.object(target).unwrap();
        let plan = plan_route(
            &house,
            t,
            &OracleConfig::default(),
            pose,
            path,
            f64::INFINITY,
        );
        (0..16)
            .map(|seed| {
                phrase_route(
                    &plan,
                    "chair",
                    default_words(),
                    &mut ChaCha8Rng::seed_from_u64(seed),
                )
            })
            .collect()
    }

    fn default_words() -> &'static WordTables {
        WordTables::of(crate::oracle::words::Phrasing::Default)
    }

    /// Whether `text` contains one of the default table's words for the value `name`.
    fn names_value(text: &str, kind: ValueKind, name: &str) -> bool {
        if kind == ValueKind::Colour {
            // A survey name that fits the catalogue colour's reference paint.
            let rgb = Colour::from_name(name).map_or([0; 3], Colour::rgb);
            return crate::oracle::colour_names::fitting_names(rgb, NamingHabit::PLAIN)
                .iter()
                .any(|(c, _)| text.contains(c.name));
        }
        default_words()
            .words_for(kind, name)
            .iter()
            .any(|w| text.contains(w))
    }

    fn has_word(text: &str, word: &str) -> bool {
        tokens(text).iter().any(|t| t == word)
    }

    /// Sum of the distances spoken as "N meter(s)".
    fn spoken_metres(text: &str) -> f64 {
        let words: Vec<&str> = text.split_whitespace().collect();
        words
            .windows(2)
            .filter(|w| w[1].starts_with("meter"))
            .filter_map(|w| w[0].parse::<f64>().ok())
            .sum()
    }

    #[test]
    fn l_shaped_ccw_path_says_turn_left() {
        let answers = route_answers(
            Pose2::new(v(0.5, 0.5), 0.0),
            &[v(0.5, 0.5), v(2.5, 0.5), v(2.5, 2.5)],
        );
        for a in &answers {
            assert!(has_word(a, "left"), "{a}");
            assert!(!has_word(a, "right"), "{a}");
            assert!(a.contains("2 meters"), "{a}");
            assert!((spoken_metres(a) - 4.0).abs() < 1e-9, "{a}");
        }
        let distinct: std::collections::BTreeSet<&String> = answers.iter().collect();
        assert!(distinct.len() >= 4, "little variety: {distinct:?}");
    }

    #[test]
    fn initial_heading_becomes_a_rounded_turn() {
        // Facing +x, the path leaves along +y: a 90 degree left turn first.
        let answers = route_answers(Pose2::new(v(1.0, 0.5), 0.0), &[v(1.0, 0.5), v(1.0, 3.0)]);
        for a in &answers {
            assert!(a.contains("90 degrees") && has_word(a, "left"), "{a}");
            assert!(!has_word(a, "right"), "{a}");
        }
        // Facing +y, the path leaves 30 degrees clockwise of it: "right about 30 degrees".
        let dir = v((60f64).to_radians().cos(), (60f64).to_radians().sin());
        let answers = route_answers(
            Pose2::new(v(1.0, 0.5), FRAC_PI_2),
            &[v(1.0, 0.5), v(1.0, 0.5) + 2.5 * dir],
        );
        for a in &answers {
            assert!(a.contains("30 degrees") && has_word(a, "right"), "{a}");
        }
        // 15 degrees off: just go straight.
        let dir = v((15f64).to_radians().cos(), (15f64).to_radians().sin());
        let answers = route_answers(
            Pose2::new(v(1.0, 0.5), 0.0),
            &[v(1.0, 0.5), v(1.0, 0.5) + 2.5 * dir],
        );
        for a in &answers {
            assert!(!a.contains("turn") && !a.contains("degrees"), "{a}");
        }
    }

    #[test]
    fn path_behind_the_agent_says_turn_around() {
        let answers = route_answers(Pose2::new(v(1.0, 2.0), PI), &[v(1.0, 2.0), v(3.5, 2.0)]);
        for a in &answers {
            assert!(
                a.contains("turn around") || a.contains("Turn around") || a.contains("Turn back"),
                "{a}"
            );
            assert!(!has_word(a, "left") && !has_word(a, "right"), "{a}");
        }
        // The paper's wording shows up for a long path behind the agent.
        let answers = route_answers(
            Pose2::new(v(0.5, 2.0), PI),
            &[v(0.5, 2.0), v(3.5, 2.0), v(3.5, 3.9)],
        );
        assert!(answers.iter().all(|a| a.to_lowercase().contains("turn")));
    }

    #[test]
    fn room_change_says_enter_the_kitchen() {
        let answers = route_answers(Pose2::new(v(2.0, 2.0), 0.0), &[v(2.0, 2.0), v(6.0, 2.0)]);
        for a in &answers {
            assert!(
                names_value(a, ValueKind::Room, RoomType::Kitchen.name()),
                "{a}"
            );
            assert!(a.contains("enter") || a.contains("into"), "{a}");
            assert!(a.contains("chair"), "the path ends at the goal: {a}");
        }
        // The oracle's own words: the room is not always called by its catalogue name.
        assert!(
            answers.iter().any(|a| !a.contains("kitchen")),
            "{answers:?}"
        );
    }

    #[test]
    fn landmark_at_the_turn_is_named() {
        // Walk along y = 1.0 in the kitchen towards the green sofa at (7, 1.6), turn left (+y).
        let answers = route_answers(
            Pose2::new(v(4.5, 1.0), 0.0),
            &[v(4.5, 1.0), v(6.0, 1.0), v(6.0, 3.5)],
        );
        for a in &answers {
            let (_, landmark) = a.split_once("near the ").unwrap_or_default();
            assert!(
                names_value(landmark, ValueKind::Colour, "green")
                    || names_value(landmark, ValueKind::Material, "wood"),
                "{a}"
            );
            assert!(names_value(landmark, ValueKind::Category, "sofa"), "{a}");
            assert!(has_word(a, "left") && !has_word(a, "right"), "{a}");
        }
        let canonical = answers
            .iter()
            .filter(|a| a.contains("green sofa") || a.contains("wooden sofa"))
            .count();
        assert!(canonical < answers.len(), "{answers:?}");
    }

    #[test]
    fn a_landmark_is_named_once_in_a_row() {
        // Two turns, both within reach of the green sofa.
        let answers = route_answers(
            Pose2::new(v(4.5, 1.0), 0.0),
            &[v(4.5, 1.0), v(6.0, 1.0), v(6.0, 2.6), v(4.6, 2.6)],
        );
        for a in &answers {
            assert_eq!(a.matches("near the ").count(), 1, "{a}");
            assert!(has_word(a, "left"), "{a}");
        }
    }

    #[test]
    fn long_paths_describe_only_the_horizon() {
        let answers = route_answers(
            Pose2::new(v(0.2, 1.0), 0.0),
            &[v(0.2, 1.0), v(7.8, 1.0), v(7.8, 3.8)],
        );
        for a in &answers {
            let m = spoken_metres(a);
            assert!((3.5..=4.5).contains(&m), "{m} m in {a}");
            assert!(!a.contains("chair"), "the goal is beyond the horizon: {a}");
        }
    }

    #[test]
    fn at_goal_and_no_path() {
        let at_goal = route_answers(Pose2::new(v(6.0, 1.0), 0.0), &[v(6.0, 1.0), v(6.2, 1.0)]);
        for a in &at_goal {
            assert!(a.contains("here") || a.contains("already there"), "{a}");
        }
        let none = route_answers(Pose2::new(v(6.0, 1.0), 0.0), &[]);
        for a in &none {
            assert!(a.contains("way"), "{a}");
        }
    }

    #[test]
    fn numbered_and_chained_forms_both_occur() {
        let answers = route_answers(
            Pose2::new(v(2.0, 2.0), PI),
            &[v(2.0, 2.0), v(4.5, 2.0), v(4.5, 0.5)],
        );
        assert!(answers
            .iter()
            .any(|a| a.starts_with("1. ") && a.contains(" 2. ")));
        assert!(answers.iter().any(|a| !a.starts_with("1. ")));
    }
}
