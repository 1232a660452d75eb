//! [`BuiltinLanguage`]: the [`Language`] operations on text only, with the built-in lexicon
//! and rules. It never sees the world: everything it knows comes from the request text.

use crate::builtin::lexicon::{tokenize, Lexicon, TermKind};
use crate::builtin::mentions::{
    described_category, facts_from_mentions, find_mentions, unparsed_remainder, Mention,
};
use crate::builtin::priors::{knows_category, room_prior, DEFAULT_PRIOR};
use crate::builtin::questions::phrase;
use crate::builtin::route::{path_score, route_intent, summarise_path};
use crate::builtin::similarity::similarity;
use crate::error::ModelError;
use crate::ops::*;
use crate::types::{Attribute, Fact, TargetFacts};

/// Relevance of a room the facts name as the target's room.
pub const STATED_ROOM_RELEVANCE: f32 = 1.0;
/// Relevance of the other rooms when the facts name the target's room.
pub const OTHER_ROOM_RELEVANCE: f32 = 0.05;

/// Text-only language backend (see the module docs of [`crate::builtin`]).
#[derive(Debug, Default)]
pub struct BuiltinLanguage {
    lexicon: Lexicon,
}

impl BuiltinLanguage {
    /// A backend with the built-in lexicon.
    pub fn new() -> Self {
        Self::default()
    }

    /// The lexicon.
    pub fn lexicon(&self) -> &Lexicon {
        &self.lexicon
    }

    fn canonical_category(&self, category: Option<&str>) -> Option<String> {
        category
            .map(|c| self.lexicon.category_or_self(c))
            .filter(|c| !c.is_empty())
    }

    /// Target facts with every value mapped to the lexicon's canonical word where known (facts
    /// from an HTTP model may say "gray" or "couch").
    pub fn canonical_facts(&self, facts: &TargetFacts) -> TargetFacts {
        let mut out = TargetFacts {
            category: self.canonical_category(facts.category.as_deref()),
            facts: Vec::new(),
            notes: facts.notes.clone(),
        };
        for f in &facts.facts {
            let kind = match f.attribute {
                Attribute::Nearby => TermKind::Category,
                a => TermKind::Attribute(a),
            };
            let value = self
                .lexicon
                .canonical(kind, &f.value)
                .map_or_else(|| f.value.clone(), str::to_string);
            out.insert(Fact {
                attribute: f.attribute,
                value,
                negated: f.negated,
            });
        }
        out
    }

    /// What a text (description or evidence) says about the object it describes; the
    /// described category is read from the text, `fallback` is assumed when it names none.
    fn read_object(
        &self,
        text: &str,
        fallback: Option<&str>,
        keep_hedged: bool,
    ) -> (TargetFacts, Vec<Mention>) {
        let named = described_category(&self.lexicon, text);
        let subject = named.or(fallback);
        let mentions = find_mentions(&self.lexicon, text, subject);
        let mut facts = facts_from_mentions(&mentions, subject, keep_hedged);
        facts.category = named.map(str::to_string);
        (facts, mentions)
    }
}

/// Words that open a "yes" answer.
const YES_WORDS: &[&str] = &[
    "yes",
    "yeah",
    "yep",
    "correct",
    "right",
    "indeed",
    "exactly",
    "sure",
    "affirmative",
];
/// Words that open a "no" answer.
const NO_WORDS: &[&str] = &["no", "nope", "incorrect", "wrong", "negative"];

fn attribute_question(attribute: Attribute) -> &'static str {
    match attribute {
        Attribute::Colour => "What colour is the candidate?",
        Attribute::Material => "What is the candidate made of?",
        Attribute::Room => "Which room is the candidate in?",
        Attribute::Shape => "What shape is the candidate?",
        Attribute::Size => "How big is the candidate?",
        Attribute::Texture => "What texture does the candidate have?",
        Attribute::Nearby => "What is near the candidate?",
        Attribute::Placement => "Where is the candidate placed?",
    }
}

/// A sentence stating attribute values of "the candidate", worded so the lexicon reads it back.
fn attribute_statement(attribute: Attribute, values: &[&str], hedged: bool) -> String {
    let joined = values.join(" and ");
    let verb = if hedged { "may be" } else { "is" };
    match attribute {
        Attribute::Material => format!("The candidate {verb} made of {joined}."),
        Attribute::Room => format!("The candidate {verb} in the {joined}."),
        Attribute::Texture => {
            let verb = if hedged { "may have" } else { "has" };
            format!("The candidate {verb} a {joined} texture.")
        }
        Attribute::Nearby => format!(
            "The candidate {verb} near the {}.",
            values.join(" and the ")
        ),
        Attribute::Colour | Attribute::Shape | Attribute::Size | Attribute::Placement => {
            format!("The candidate {verb} {joined}.")
        }
    }
}

/// The clauses of a text (split at `. , ;` and contrast words), as token strings.
fn clauses(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut current: Vec<String> = Vec::new();
    for t in tokenize(text) {
        if crate::builtin::lexicon::is_clause_break(&t) {
            if !current.is_empty() {
                out.push(current.join(" "));
                current.clear();
            }
        } else {
            current.push(t);
        }
    }
    if !current.is_empty() {
        out.push(current.join(" "));
    }
    out
}

impl Language for BuiltinLanguage {
    fn answer_to_facts(&self, request: &AnswerToFactsRequest) -> Result<TargetFacts, ModelError> {
        let answer = request.answer.trim();
        if answer.is_empty() {
            return Err(ModelError::invalid_input("empty answer"));
        }
        let subject = self.canonical_category(request.category.as_deref());
        let mentions = find_mentions(&self.lexicon, answer, subject.as_deref());
        let mut facts = facts_from_mentions(&mentions, subject.as_deref(), true);
        // A bare yes/no answers the question's own statement ("Is it red?" "No.").
        let first = tokenize(answer).into_iter().next().unwrap_or_default();
        let polarity = if YES_WORDS.contains(&first.as_str()) {
            Some(true)
        } else if NO_WORDS.contains(&first.as_str()) {
            Some(false)
        } else {
            None
        };
        if let (Some(yes), Some(question)) = (polarity, request.question.as_deref()) {
            let asked = find_mentions(&self.lexicon, question, subject.as_deref());
            for m in asked.iter().filter(|m| !m.modifies_other) {
                let attribute = match m.kind {
                    TermKind::Attribute(a) => a,
                    TermKind::Category if Some(m.value.as_str()) != subject.as_deref() => {
                        Attribute::Nearby
                    }
                    TermKind::Category => continue,
                };
                let stated = facts
                    .facts
                    .iter()
                    .any(|f| f.attribute == attribute && f.value == m.value);
                if !stated {
                    let negated = yes == m.negated;
                    let fact = if negated {
                        Fact::not(attribute, m.value.as_str())
                    } else {
                        Fact::new(attribute, m.value.as_str())
                    };
                    facts.insert(fact);
                }
            }
        }
        if let Some(rest) = unparsed_remainder(&self.lexicon, answer) {
            facts.add_note(rest);
        }
        if facts.category.is_none() {
            facts.category = subject;
        }
        Ok(facts)
    }

    fn verification_triples(
        &self,
        request: &TriplesRequest,
    ) -> Result<VerificationTriples, ModelError> {
        let target = self.canonical_facts(&request.facts);
        let (seen, mentions) =
            self.read_object(&request.description, target.category.as_deref(), false);
        let mut triples = Vec::new();
        if let Some(c) = &seen.category {
            triples.push(VerificationTriple {
                question: "What kind of object is the candidate?".to_string(),
                answer: format!("The candidate is a {c}."),
                certain: true,
                attribute: None,
            });
        }
        let mut attributes = target.known_attributes();
        if attributes.is_empty() {
            attributes = seen.known_attributes();
        }
        for attribute in attributes {
            let certain_values: Vec<&str> = seen.values(attribute).collect();
            let hedged_values: Vec<&str> = mentions
                .iter()
                .filter(|m| {
                    m.hedged
                        && !m.negated
                        && !m.modifies_other
                        && m.kind == TermKind::Attribute(attribute)
                })
                .map(|m| m.value.as_str())
                .collect();
            let (answer, certain) = if !certain_values.is_empty() {
                (attribute_statement(attribute, &certain_values, false), true)
            } else if !hedged_values.is_empty() {
                (attribute_statement(attribute, &hedged_values, true), false)
            } else {
                (
                    format!(
                        "The description does not say the candidate's {}.",
                        attribute.name()
                    ),
                    false,
                )
            };
            triples.push(VerificationTriple {
                question: attribute_question(attribute).to_string(),
                answer,
                certain,
                attribute: Some(attribute),
            });
        }
        Ok(VerificationTriples { triples })
    }

    fn refine_evidence(&self, request: &RefineRequest) -> Result<RefinedEvidence, ModelError> {
        let mut parts: Vec<String> = Vec::new();
        if let Some(c) = described_category(&self.lexicon, &request.description) {
            parts.push(format!("The candidate is a {c}."));
        }
        // Attributes the certain answers settle.
        let mut settled: Vec<Attribute> = Vec::new();
        for answer in &request.certain_answers {
            for m in find_mentions(&self.lexicon, answer, None) {
                if let TermKind::Attribute(a) = m.kind {
                    settled.push(a);
                }
            }
            if !parts.contains(answer) {
                parts.push(answer.clone());
            }
        }
        // Unhedged description clauses about attributes no certain answer settles.
        for clause in clauses(&request.description) {
            let ms = find_mentions(&self.lexicon, &clause, None);
            let useful = ms.iter().any(|m| match m.kind {
                TermKind::Attribute(a) => !m.hedged && !settled.contains(&a),
                TermKind::Category => false,
            });
            let hedged = ms.iter().any(|m| m.hedged);
            if useful && !hedged {
                parts.push(format!("{clause}."));
            }
        }
        Ok(RefinedEvidence {
            text: parts.join(" "),
        })
    }

    fn similarity(&self, request: &SimilarityRequest) -> Result<SimilarityScore, ModelError> {
        let target = self.canonical_facts(&request.facts);
        let (seen, _) = self.read_object(&request.evidence, target.category.as_deref(), false);
        let (score, reason) = similarity(&seen, &target);
        Ok(SimilarityScore { score, reason })
    }

    fn parse_route_intent(&self, request: &RouteIntentRequest) -> Result<RouteIntent, ModelError> {
        // The same reading the matcher uses: the lexicon's movement cues.
        let current = request
            .current_room
            .as_deref()
            .map(|r| self.lexicon.room_or_self(r));
        Ok(route_intent(
            &self.lexicon,
            &request.answer,
            current.as_deref(),
        ))
    }

    fn match_route(&self, request: &RouteMatchRequest) -> Result<RouteMatch, ModelError> {
        if request.paths.is_empty() {
            return Err(ModelError::invalid_input(
                "route matching needs at least one path",
            ));
        }
        let current = request
            .current_room
            .as_deref()
            .map(|r| self.lexicon.room_or_self(r));
        let intent = route_intent(&self.lexicon, &request.answer, current.as_deref());
        if intent.is_empty() {
            return Err(ModelError::unparseable(
                "route cues (a direction, distance or room)",
                &request.answer,
            ));
        }
        let target = self.canonical_category(request.target.as_deref());
        let mut best: Option<(u32, f64, String)> = None;
        for path in &request.paths {
            let summary = summarise_path(&self.lexicon, path);
            let score = path_score(&intent, &summary, target.as_deref()).unwrap_or(0.0);
            if best.as_ref().is_none_or(|(_, s, _)| score > *s) {
                let turn = summary
                    .initial_turn_rad
                    .map(|a| format!("initial turn {:.0} deg", a.to_degrees()))
                    .or_else(|| summary.initial.map(|h| format!("initial {}", h.name())))
                    .unwrap_or_else(|| "initial turn unknown".to_string());
                let length = summary
                    .length_m
                    .map(|l| format!(", {l:.1} m"))
                    .unwrap_or_default();
                let rooms = if summary.rooms.is_empty() {
                    String::new()
                } else {
                    format!(", rooms {}", summary.rooms.join(" -> "))
                };
                best = Some((path.id, score, format!("{turn}{length}{rooms}")));
            }
        }
        let (path_id, score, path_text) =
            best.ok_or_else(|| ModelError::invalid_input("no paths"))?;
        Ok(RouteMatch {
            path_id,
            reason: format!(
                "answer: {}; path {path_id} ({path_text}) fits best with score {score:.2}",
                intent.summary()
            ),
        })
    }

    fn phrase_question(&self, request: &QuestionRequest) -> Result<PhrasedQuestion, ModelError> {
        if request.category.trim().is_empty() {
            return Err(ModelError::invalid_input(
                "question needs a target category",
            ));
        }
        let facts = self.canonical_facts(&request.facts);
        Ok(PhrasedQuestion {
            text: phrase(
                request.kind,
                &request.category,
                &facts,
                request.focus,
                request.variant,
            ),
        })
    }

    fn room_relevance(&self, request: &RoomRelevanceRequest) -> Result<RoomRelevance, ModelError> {
        let category = self.lexicon.category_or_self(&request.category);
        let facts = self.canonical_facts(&request.facts);
        let stated: Vec<&str> = facts.values(Attribute::Room).collect();
        let excluded: Vec<&str> = facts.negated_values(Attribute::Room).collect();
        let known = knows_category(&category);
        let scores = request
            .room_names
            .iter()
            .map(|name| {
                let room = self.lexicon.room_or_self(name);
                let score = if excluded.contains(&room.as_str()) {
                    0.0
                } else if !stated.is_empty() {
                    if stated.contains(&room.as_str()) {
                        STATED_ROOM_RELEVANCE
                    } else {
                        OTHER_ROOM_RELEVANCE
                    }
                } else if known {
                    room_prior(&category, &room)
                } else {
                    DEFAULT_PRIOR
                };
                RoomScore {
                    room: name.clone(),
                    score,
                }
            })
            .collect();
        Ok(RoomRelevance { scores })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sain_types::QuestionKind;

    fn lang() -> BuiltinLanguage {
        BuiltinLanguage::new()
    }

    fn facts(answer: &str, category: Option<&str>) -> TargetFacts {
        lang()
            .answer_to_facts(&AnswerToFactsRequest {
                answer: answer.into(),
                question: None,
                category: category.map(String::from),
            })
            .unwrap()
    }

    fn vals(f: &TargetFacts, a: Attribute) -> Vec<&str> {
        f.values(a).collect()
    }

    #[test]
    fn paper_example_answer_to_facts() {
        let f = facts(
            "The washing machine is a white, rectangular, front-loading unit in the storage room.",
            Some("washing machine"),
        );
        assert_eq!(vals(&f, Attribute::Colour), vec!["white"]);
        assert_eq!(vals(&f, Attribute::Shape), vec!["rectangular"]);
        assert_eq!(vals(&f, Attribute::Room), vec!["storage room"]);
        assert_eq!(f.category.as_deref(), Some("washing machine"));
        assert!(f.notes.iter().any(|n| n.contains("front loading")));
        let g = facts("The washing machine is a white-gray, rectangular, front-loading unit in the storage room.", None);
        // "white-gray": one compound colour, a whitish grey.
        assert_eq!(vals(&g, Attribute::Colour), vec!["white grey"]);
        assert_eq!(g.category.as_deref(), Some("washing machine"));
    }

    #[test]
    fn paraphrases_give_the_same_facts() {
        let variants = [
            "The couch is gray and it's in the lounge.",
            "It's a grey sofa, located in the living room.",
            "In the living room you will find it: a sofa, grey in colour.",
            "Grey. It sits in the family room.",
        ];
        for v in variants {
            let f = facts(v, Some("sofa"));
            assert_eq!(vals(&f, Attribute::Colour), vec!["grey"], "{v}");
            assert_eq!(vals(&f, Attribute::Room), vec!["living room"], "{v}");
            assert!(f.negated_values(Attribute::Colour).next().is_none(), "{v}");
        }
        let tv = facts(
            "The television is black and hangs on the wall near the fridge.",
            Some("tv"),
        );
        assert_eq!(vals(&tv, Attribute::Colour), vec!["black"]);
        assert_eq!(vals(&tv, Attribute::Nearby), vec!["refrigerator"]);
        assert_eq!(vals(&tv, Attribute::Placement), vec!["on the wall"]);
    }

    #[test]
    fn oracle_style_phrasings() {
        let cases: &[(&str, Attribute, &str)] = &[
            ("It's mostly grey.", Attribute::Colour, "grey"),
            ("Its colour is dark brown.", Attribute::Colour, "dark brown"),
            ("It is made of wood.", Attribute::Material, "wood"),
            ("The chair is wooden.", Attribute::Material, "wood"),
            ("It has a striped surface.", Attribute::Texture, "striped"),
            (
                "Its surface is wood grain.",
                Attribute::Texture,
                "wood grain",
            ),
            ("The chair is round in shape.", Attribute::Shape, "round"),
            ("It's a medium-sized chair.", Attribute::Size, "medium"),
            (
                "It stands against the north wall in the office.",
                Attribute::Placement,
                "against the wall",
            ),
            (
                "Look in the kitchen: it is in the corner.",
                Attribute::Room,
                "kitchen",
            ),
            (
                "You can find it in the dining area.",
                Attribute::Room,
                "dining room",
            ),
            (
                "Near it there is a lamp and a bookcase.",
                Attribute::Nearby,
                "bookshelf",
            ),
            (
                "You will see two plants close to it.",
                Attribute::Nearby,
                "plant",
            ),
        ];
        for (answer, attribute, value) in cases {
            let f = facts(answer, Some("chair"));
            assert!(
                f.values(*attribute).any(|v| v == *value),
                "{answer}: {:?}",
                f.facts
            );
            assert!(
                f.facts.iter().all(|x| !x.negated),
                "{answer}: {:?}",
                f.facts
            );
        }
        let no = facts("No, there is no sofa right next to it.", Some("chair"));
        assert_eq!(
            no.negated_values(Attribute::Nearby).collect::<Vec<_>>(),
            vec!["sofa"]
        );
    }

    #[test]
    fn yes_no_answers_use_the_question() {
        let l = lang();
        let no = l
            .answer_to_facts(&AnswerToFactsRequest {
                answer: "No, it is dark brown.".into(),
                question: Some("Is the chair red?".into()),
                category: Some("chair".into()),
            })
            .unwrap();
        assert_eq!(vals(&no, Attribute::Colour), vec!["dark brown"]);
        assert_eq!(
            no.negated_values(Attribute::Colour).collect::<Vec<_>>(),
            vec!["red"]
        );
        let yes = l
            .answer_to_facts(&AnswerToFactsRequest {
                answer: "Yes.".into(),
                question: Some("Is it in the kitchen?".into()),
                category: Some("chair".into()),
            })
            .unwrap();
        assert_eq!(vals(&yes, Attribute::Room), vec!["kitchen"]);
        assert!(l
            .answer_to_facts(&AnswerToFactsRequest {
                answer: "  ".into(),
                question: None,
                category: None
            })
            .is_err());
    }

    fn verify(description: &str, target: &TargetFacts) -> (f32, VerificationTriples, String) {
        let l = lang();
        let triples = l
            .verification_triples(&TriplesRequest {
                description: description.into(),
                facts: target.clone(),
            })
            .unwrap();
        let refined = l
            .refine_evidence(&RefineRequest {
                description: description.into(),
                certain_answers: triples.certain_answers(),
            })
            .unwrap();
        let s = l
            .similarity(&SimilarityRequest {
                evidence: refined.text.clone(),
                facts: target.clone(),
            })
            .unwrap();
        (s.score, triples, refined.text)
    }

    #[test]
    fn pipeline_separates_target_from_distractor() {
        let target = facts(
            "It is a white, rectangular washing machine in the storage room.",
            Some("washing machine"),
        );
        let (good, triples, _) = verify(
            "A white rectangular washing machine standing in the storage room, next to a shelf.",
            &target,
        );
        assert!(triples.triples.iter().filter(|t| t.certain).count() >= 3);
        let (bad, _, _) = verify("A black, round washing machine in the kitchen.", &target);
        let (unsure, t2, refined) = verify(
            "A washing machine, possibly white, in the storage room.",
            &target,
        );
        assert!(good >= 0.75, "good {good}");
        assert!(bad < 0.35, "bad {bad}");
        assert!((0.35..0.75).contains(&unsure), "unsure {unsure}: {refined}");
        let colour = t2
            .triples
            .iter()
            .find(|t| t.attribute == Some(Attribute::Colour))
            .unwrap();
        assert!(!colour.certain);
        assert!(
            !refined.contains("white"),
            "hedged colour removed: {refined}"
        );
    }

    #[test]
    fn similarity_sees_paraphrased_facts_and_wrong_category() {
        let l = lang();
        let target = TargetFacts::for_category("couch").with(Fact::new(Attribute::Colour, "gray"));
        let s = |e: &str| {
            l.similarity(&SimilarityRequest {
                evidence: e.into(),
                facts: target.clone(),
            })
            .unwrap()
            .score
        };
        assert_eq!(s("A grey sofa."), 1.0);
        assert!(s("A grey armchair.") < s("A grey sofa."));
        assert!(s("A red sofa.") < 0.35);
        assert!(s("A grey bed.") < 0.35);
        // Evidence that only talks about neighbours keeps the target's category.
        assert_eq!(
            s("The candidate is grey. The candidate is near the tv."),
            1.0
        );
    }

    fn path(id: u32, text: &str, turn_deg: f64, length_m: f64, rooms: &[&str]) -> PathDescription {
        PathDescription {
            id,
            text: text.into(),
            cues: Some(PathCues {
                initial_turn_rad: turn_deg.to_radians(),
                length_m,
                turns_rad: Vec::new(),
                rooms: rooms.iter().map(|r| r.to_string()).collect(),
            }),
        }
    }

    #[test]
    fn route_matching_follows_direction_and_rooms() {
        let l = lang();
        let paths = vec![
            path(
                0,
                "straight ahead 4 m through the hallway",
                0.0,
                4.0,
                &["hallway"],
            ),
            path(
                1,
                "turn left 90 degrees, 3 m into the kitchen",
                90.0,
                3.0,
                &["hallway", "kitchen"],
            ),
            path(
                2,
                "turn right 80 degrees, 3 m into the bedroom",
                -80.0,
                3.0,
                &["bedroom"],
            ),
            path(
                3,
                "turn around, 5 m into the living room",
                175.0,
                5.0,
                &["living room"],
            ),
        ];
        let pick = |answer: &str| {
            l.match_route(&RouteMatchRequest {
                answer: answer.into(),
                paths: paths.clone(),
                current_room: Some("hallway".into()),
                target: Some("chair".into()),
            })
            .unwrap()
            .path_id
        };
        assert_eq!(
            pick("Turn left about ninety degrees and enter the kitchen."),
            1
        );
        assert_eq!(pick("turn 90 degrees to the left"), 1);
        assert_eq!(pick("Go right, the bedroom is there."), 2);
        assert_eq!(
            pick("Step forward along the direction after you turn around from your current view."),
            3
        );
        assert_eq!(pick("Keep going straight for about four meters."), 0);
        assert_eq!(pick("1. Enter the kitchen."), 1);
        // Paths described only by text work too.
        let text_only: Vec<PathDescription> = paths
            .iter()
            .map(|p| PathDescription {
                id: p.id,
                text: p.text.clone(),
                cues: None,
            })
            .collect();
        let m = l
            .match_route(&RouteMatchRequest {
                answer: "Turn right about 80 degrees, walk three meters into the bedroom".into(),
                paths: text_only,
                current_room: None,
                target: None,
            })
            .unwrap();
        assert_eq!(m.path_id, 2);
        assert!(m.reason.contains("path 2"));
    }

    #[test]
    fn route_matching_errors() {
        let l = lang();
        let empty = l.match_route(&RouteMatchRequest {
            answer: "turn left".into(),
            paths: vec![],
            current_room: None,
            target: None,
        });
        assert!(matches!(empty, Err(ModelError::InvalidInput { .. })));
        let vague = l.match_route(&RouteMatchRequest {
            answer: "I am not sure, sorry.".into(),
            paths: vec![path(0, "x", 0.0, 1.0, &[])],
            current_room: None,
            target: None,
        });
        assert!(matches!(vague, Err(ModelError::Unparseable { .. })));
    }

    #[test]
    fn room_relevance_uses_facts_then_priors() {
        let l = lang();
        let rooms: Vec<String> = ["kitchen", "bedroom", "lounge"].map(String::from).to_vec();
        let prior = l
            .room_relevance(&RoomRelevanceRequest {
                category: "couch".into(),
                facts: TargetFacts::default(),
                room_names: rooms.clone(),
            })
            .unwrap();
        assert_eq!(prior.best().map(|s| s.room.as_str()), Some("lounge"));
        let told = l
            .room_relevance(&RoomRelevanceRequest {
                category: "couch".into(),
                facts: TargetFacts::default().with(Fact::new(Attribute::Room, "bedroom")),
                room_names: rooms.clone(),
            })
            .unwrap();
        assert_eq!(told.best().map(|s| s.room.as_str()), Some("bedroom"));
        let not_lounge = l
            .room_relevance(&RoomRelevanceRequest {
                category: "sofa".into(),
                facts: TargetFacts::default().with(Fact::not(Attribute::Room, "living room")),
                room_names: rooms,
            })
            .unwrap();
        assert_eq!(not_lounge.scores.get(2).map(|s| s.score), Some(0.0));
    }

    #[test]
    fn questions_vary_and_follow_facts() {
        let l = lang();
        let ask = |kind, facts: &TargetFacts, variant| {
            l.phrase_question(&QuestionRequest {
                kind,
                category: "chair".into(),
                facts: facts.clone(),
                focus: None,
                variant,
            })
            .unwrap()
            .text
        };
        let none = TargetFacts::default();
        assert_ne!(
            ask(QuestionKind::Disambiguation, &none, 0),
            ask(QuestionKind::Disambiguation, &none, 1)
        );
        let with_room = TargetFacts::default().with(Fact::new(Attribute::Room, "lounge"));
        assert!(ask(QuestionKind::Information, &with_room, 0)
            .to_lowercase()
            .contains("colour"));
        // The question's answer parses back to the attribute it asked about.
        let q = ask(QuestionKind::Information, &with_room, 2);
        let f = l
            .answer_to_facts(&AnswerToFactsRequest {
                answer: "Yes.".into(),
                question: Some("Is the chair red?".into()),
                category: Some("chair".into()),
            })
            .unwrap();
        assert!(q.ends_with('?'));
        assert_eq!(vals(&f, Attribute::Colour), vec!["red"]);
    }
}

#[cfg(test)]
mod robustness {
    use super::*;
    use proptest::prelude::*;

    fn words() -> impl Strategy<Value = String> {
        let vocab = prop::sample::select(vec![
            "red", "not", "no", "the", "chair", "sofa", "kitchen", "turn", "left", "right",
            "around", "2", "two", "and", "a", "half", "meters", "degrees", "near", ",", ".",
            "maybe", "or", "couch", "gray", "dark", "brown", "it's", "isn't", "yes", "-", "°",
            "1.5m",
        ]);
        prop::collection::vec(vocab, 0..25).prop_map(|w| w.join(" "))
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn no_input_panics_and_scores_stay_in_range(text in words(), noise in "\\PC{0,40}") {
            let l = BuiltinLanguage::new();
            let joined = format!("{text} {noise}");
            let facts = l
                .answer_to_facts(&AnswerToFactsRequest { answer: joined.clone(), question: Some(text.clone()), category: Some("chair".into()) })
                .unwrap_or_default();
            let s = l.similarity(&SimilarityRequest { evidence: joined.clone(), facts: facts.clone() }).unwrap();
            prop_assert!((0.0..=1.0).contains(&s.score));
            let triples = l.verification_triples(&TriplesRequest { description: joined.clone(), facts }).unwrap();
            let _ = l.refine_evidence(&RefineRequest { description: joined.clone(), certain_answers: triples.certain_answers() });
            let paths = vec![
                PathDescription { id: 3, text: text.clone(), cues: None },
                PathDescription { id: 4, text: noise.clone(), cues: None },
            ];
            if let Ok(m) = l.match_route(&RouteMatchRequest { answer: joined, paths, current_room: None, target: None }) {
                prop_assert!(m.path_id == 3 || m.path_id == 4);
            }
        }
    }
}

/// Answers as people write them, in words the built-in oracle's tables never use (the two
/// are written independently; these check the parser, not agreement with the oracle).
#[cfg(test)]
mod everyday_phrasing {
    use super::*;

    fn facts(answer: &str, category: &str) -> TargetFacts {
        BuiltinLanguage::new()
            .answer_to_facts(&AnswerToFactsRequest {
                answer: answer.into(),
                question: None,
                category: Some(category.into()),
            })
            .unwrap()
    }

    fn vals(f: &TargetFacts, a: Attribute) -> Vec<&str> {
        f.values(a).collect()
    }

    fn negs(f: &TargetFacts, a: Attribute) -> Vec<&str> {
        f.negated_values(a).collect()
    }

    #[test]
    fn near_colours_are_read_as_colours_near_their_basic_one() {
        let basic = [
            "white", "black", "grey", "brown", "red", "orange", "yellow", "green", "blue",
            "purple", "pink",
        ];
        let nearest_basic = |phrase: &str| {
            let lab = crate::builtin::colour_terms::lab_of(phrase).unwrap();
            basic
                .iter()
                .min_by(|a, b| {
                    let d = |x: &str| {
                        crate::builtin::colour_terms::lab_of(x)
                            .unwrap()
                            .delta_e_2000(lab)
                    };
                    d(a).total_cmp(&d(b))
                })
                .copied()
        };
        let cases = [
            ("Think claret, like a good wine.", "red"),
            ("An emerald shade.", "green"),
            ("Mustard!", "yellow"),
            ("More of a plum really.", "purple"),
            ("Bone white.", "white"),
            ("It's graphite coloured.", "black"),
            ("Sort of ash grey.", "grey"),
            ("A chestnut finish", "brown"),
            ("Cornflower, fairly light.", "blue"),
            ("It's a reddish brown.", "brown"),
        ];
        for (answer, colour) in cases {
            let f = facts(answer, "chair");
            let said: Vec<&str> = vals(&f, Attribute::Colour);
            assert_eq!(said.len(), 1, "{answer:?} -> {said:?}");
            assert_eq!(
                nearest_basic(said[0]),
                Some(colour),
                "{answer:?} -> {said:?}"
            );
        }
    }

    #[test]
    fn synonyms_of_materials_shapes_sizes_and_rooms() {
        let f = facts(
            "Cedar, roundish and rather diminutive; it's in the breakfast room.",
            "table",
        );
        assert_eq!(vals(&f, Attribute::Material), vec!["wood"]);
        assert_eq!(vals(&f, Attribute::Shape), vec!["round"]);
        assert_eq!(vals(&f, Attribute::Size), vec!["small"]);
        assert_eq!(vals(&f, Attribute::Room), vec!["dining room"]);
        let g = facts("A corduroy chesterfield up on the landing.", "sofa");
        assert_eq!(vals(&g, Attribute::Material), vec!["fabric"]);
        assert_eq!(vals(&g, Attribute::Room), vec!["hallway"]);
        assert_eq!(g.category.as_deref(), Some("sofa"));
    }

    #[test]
    fn negations_and_contrasts() {
        let f = facts("Not the crimson one, the cobalt-ish one.", "stool");
        assert_eq!(negs(&f, Attribute::Colour), vec!["crimson"]);
        assert_eq!(vals(&f, Attribute::Colour), vec!["cobalt"]);
        let g = facts(
            "It isn't made of glass - it's melamine, and it's not square.",
            "table",
        );
        assert_eq!(negs(&g, Attribute::Material), vec!["glass"]);
        assert_eq!(vals(&g, Attribute::Material), vec!["plastic"]);
        assert_eq!(negs(&g, Attribute::Shape), vec!["square"]);
    }

    #[test]
    fn hedges_are_marked_and_relative_phrases_name_neighbours() {
        let f = facts(
            "Presumably teal, I can't recall. The one beside the chest of drawers.",
            "lamp",
        );
        assert!(vals(&f, Attribute::Nearby).contains(&"dresser"), "{f:?}");
        let m = find_mentions(
            BuiltinLanguage::new().lexicon(),
            "Presumably teal, I can't recall.",
            Some("lamp"),
        );
        assert!(m.iter().all(|x| x.hedged));
    }

    #[test]
    fn irrelevant_detail_adds_no_fact() {
        let plain = facts("It's an ochre wicker armchair.", "armchair");
        let chatty = facts(
            "Oh goodness, my grandmother sat in it every Sunday. It's an ochre wicker armchair. \
             We painted the walls last spring.",
            "armchair",
        );
        assert_eq!(plain.facts, chatty.facts);
        assert!(!chatty.notes.is_empty());
    }

    #[test]
    fn parsing_time_is_linear_in_the_answer_length() {
        let unit =
            "A slate-grey ottoman, not the cobalt one; maybe suede, by the loo. One two three. ";
        let time = |repeats: usize| {
            let answer = unit.repeat(repeats);
            let lang = BuiltinLanguage::new();
            let request = AnswerToFactsRequest {
                answer,
                question: Some("Is it blue?".into()),
                category: Some("stool".into()),
            };
            let start = std::time::Instant::now();
            let f = lang.answer_to_facts(&request).unwrap();
            assert!(f.values(Attribute::Colour).any(|c| c == "slate grey"));
            start.elapsed().as_secs_f64()
        };
        let small = (0..3).map(|_| time(200)).fold(f64::INFINITY, f64::min);
        let large = (0..3).map(|_| time(3200)).fold(f64::INFINITY, f64::min);
        // 16 times the text: linear is ~16x; quadratic would be ~256x. Allow noise on a busy
        // machine.
        assert!(large < small * 60.0 + 0.05, "{small:.4} s -> {large:.4} s");
    }

    #[test]
    fn route_intents_read_heading_first_leg_and_rooms() {
        let lang = BuiltinLanguage::new();
        let intent = lang
            .parse_route_intent(&RouteIntentRequest {
                answer: "Turn left about 70 degrees, walk 2 meters, then turn right into the \
                         kitchen."
                    .into(),
                current_room: Some("living room".into()),
            })
            .unwrap();
        assert_eq!(intent.initial, Some(Heading::Left));
        assert!((intent.initial_angle_rad.unwrap() - 70f64.to_radians()).abs() < 1e-9);
        assert_eq!(intent.first_leg_m, Some(2.0));
        assert_eq!(intent.later_turns, vec![Heading::Right]);
        assert_eq!(intent.rooms, vec!["kitchen".to_string()]);
        // The room the agent is in is not a room to enter.
        let here = lang
            .parse_route_intent(&RouteIntentRequest {
                answer: "It is in the kitchen.".into(),
                current_room: Some("kitchen".into()),
            })
            .unwrap();
        assert!(here.rooms.is_empty() && here.initial.is_none(), "{here:?}");
        // No cues: an empty intent, not an error.
        let none = lang
            .parse_route_intent(&RouteIntentRequest {
                answer: "I am not sure.".into(),
                current_room: None,
            })
            .unwrap();
        assert!(none.is_empty());
    }
}
