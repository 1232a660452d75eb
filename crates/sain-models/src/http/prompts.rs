//! The prompts of the OpenAI-compatible backend, one per operation, following the paper.
//!
//! Each operation has a system text (a documented constant), a function that fills in the
//! user text, and, where the answer is JSON, a JSON schema (sent as `response_format` in
//! [`super::openai::JsonMode::JsonSchema`] and shown in the prompt in every mode, so that
//! servers without structured output can follow it). Answers that need reasoning
//! (verification triples, similarity, route matching, the ablation's judgment) ask for a
//! `"reasoning"` field *first*, so the model reasons step by step before committing to
//! the answer fields.
//!
//! The entropy gate's prompt ([`verify_region`]) is the exception: its answer must be the
//! very first token, so it asks for one of `Yes`, `No`, `I don't know` and nothing else.

use serde_json::{json, Value};

use sain_types::QuestionKind;

use crate::ops::PathDescription;
use crate::types::{Attribute, TargetFacts};

/// Shared system prompt: a careful assistant of an indoor navigation robot.
pub const SYSTEM: &str = "You are the perception and reasoning module of a robot that searches \
an indoor house for one specific object instance. Be literal and careful: report only what the \
image or text supports, and say when something cannot be told. When asked for JSON, answer with \
one JSON object and nothing else.";

fn facts_text(facts: &TargetFacts) -> String {
    let line = facts.to_line();
    if line.is_empty() {
        "(nothing known yet)".to_owned()
    } else {
        line
    }
}

fn quoted_list(items: &[String]) -> String {
    items
        .iter()
        .map(|s| format!("\"{s}\""))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Room labelling: a probability for each allowed room name.
pub fn label_room(room_names: &[String]) -> String {
    format!(
        "The image is the robot's current view of a room in a house. Which kind of room is it? \
Choose among exactly these names: {}. Consider the furniture, fixtures and floor. Answer in JSON: \
{{\"probabilities\": {{<room name>: <probability in [0, 1]>, ...}}}} with one entry per name, \
summing to 1.",
        quoted_list(room_names)
    )
}

/// Schema of [`label_room`]'s answer.
pub fn label_room_schema(room_names: &[String]) -> Value {
    let properties: serde_json::Map<String, Value> = room_names
        .iter()
        .map(|r| {
            (
                r.clone(),
                json!({"type": "number", "minimum": 0, "maximum": 1}),
            )
        })
        .collect();
    json!({
        "type": "object",
        "properties": {"probabilities": {"type": "object", "properties": properties}},
        "required": ["probabilities"]
    })
}

/// The entropy gate's verification prompt `p_det`: does the marked region contain the
/// target? The answer is exactly `Yes`, `No` or `I don't know`, first token first.
pub fn verify_region(target: &str) -> String {
    format!(
        "The region outlined in red in the image is an object proposal from a detector. Does the \
outlined region contain a {target}? Answer with exactly one of: Yes, No, I don't know. Write \
nothing else."
    )
}

/// The object-centric description prompt `p_i`.
pub fn describe_candidate(category: &str) -> String {
    format!(
        "The object outlined in red in the image is a candidate {category}. Describe this one \
object in 2 to 4 plain sentences: its colour, material, shape, size, surface texture or pattern, \
the room it appears to be in, the objects next to it, and where it is placed (against a wall, in \
a corner, on something). Mention only what is visible; say \"unclear\" for what cannot be seen. \
Describe the outlined object, not other objects."
    )
}

/// The ablation's direct prompt: is the marked candidate the target, given the facts?
pub fn judge_candidate(facts: &TargetFacts) -> String {
    format!(
        "The robot is looking for one specific object. Known facts about it: {}. Is the object \
outlined in red in the image that specific object? Think step by step, comparing each known fact \
with what is visible, then answer in JSON: {{\"reasoning\": <your step-by-step comparison>, \
\"verdict\": \"yes\" | \"uncertain\" | \"no\", \"reason\": <one sentence>}}.",
        facts_text(facts)
    )
}

/// Schema of [`judge_candidate`]'s answer.
pub fn judge_candidate_schema() -> Value {
    json!({
        "type": "object",
        "properties": {
            "reasoning": {"type": "string"},
            "verdict": {"type": "string", "enum": ["yes", "uncertain", "no"]},
            "reason": {"type": "string"}
        },
        "required": ["reasoning", "verdict", "reason"]
    })
}

fn attribute_names() -> String {
    Attribute::ALL
        .iter()
        .map(|a| a.name())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Verification triples `(q, a, u)` from a description `d_i` and the target facts.
pub fn verification_triples(description: &str, facts: &TargetFacts) -> String {
    format!(
        "Candidate description: \"{description}\"\nTarget facts: {}\n\nFor each attribute \
mentioned in the target facts, write one verification triple about the candidate: an attribute \
question, the answer that the candidate description gives, and whether the description states \
that answer with certainty (true) or is vague, silent or hedging about it (false). Reason step \
by step first. Attributes: {}. Answer in JSON: {{\"reasoning\": <step by step>, \"triples\": \
[{{\"attribute\": <attribute>, \"question\": <question>, \"answer\": <answer grounded in the \
candidate description>, \"certain\": true | false}}, ...]}}.",
        facts_text(facts),
        attribute_names()
    )
}

/// Schema of [`verification_triples`]'s answer.
pub fn verification_triples_schema() -> Value {
    json!({
        "type": "object",
        "properties": {
            "reasoning": {"type": "string"},
            "triples": {"type": "array", "items": {
                "type": "object",
                "properties": {
                    "attribute": {"type": "string"},
                    "question": {"type": "string"},
                    "answer": {"type": "string"},
                    "certain": {"type": "boolean"}
                },
                "required": ["question", "answer", "certain"]
            }}
        },
        "required": ["reasoning", "triples"]
    })
}

/// Evidence refinement `Psi(d_i, F^_i)`: keep what the certain answers support.
pub fn refine_evidence(description: &str, certain_answers: &[String]) -> String {
    let answers = if certain_answers.is_empty() {
        "(none)".to_owned()
    } else {
        certain_answers
            .iter()
            .map(|a| format!("- {a}"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    format!(
        "Candidate description: \"{description}\"\nAnswers known with certainty:\n{answers}\n\n\
Rewrite the description as refined evidence: keep the attributes that the certain answers \
support, and remove ambiguous, hedged or weakly supported attributes. Do not add anything new. \
Answer in JSON: {{\"evidence\": <the refined description>}}."
    )
}

/// Schema of [`refine_evidence`]'s answer.
pub fn refine_evidence_schema() -> Value {
    json!({
        "type": "object",
        "properties": {"evidence": {"type": "string"}},
        "required": ["evidence"]
    })
}

/// Similarity `S(d~_i, F_tar)` in `[0, 1]`.
pub fn similarity(evidence: &str, facts: &TargetFacts) -> String {
    format!(
        "Refined evidence about a candidate: \"{evidence}\"\nTarget facts: {}\n\nHow likely is \
the candidate the target? Compare step by step: a contradicted fact (different colour, different \
room, a negated fact that holds) counts strongly against; a matching specific fact counts for; \
facts the evidence does not mention count neither way. Then give a similarity score in [0, 1] \
(below 0.3: clearly not the target; 0.3 to 0.7: cannot tell; above 0.7: very likely the target). \
Answer in JSON: {{\"reasoning\": <step by step>, \"score\": <number in [0, 1]>, \"reason\": <one \
sentence>}}.",
        facts_text(facts)
    )
}

/// Schema of [`similarity`]'s answer.
pub fn similarity_schema() -> Value {
    json!({
        "type": "object",
        "properties": {
            "reasoning": {"type": "string"},
            "score": {"type": "number", "minimum": 0, "maximum": 1},
            "reason": {"type": "string"}
        },
        "required": ["reasoning", "score", "reason"]
    })
}

/// Route matching `LMMatch(alpha_t, phi(p_k))`, following the paper's structured prompt.
pub fn match_route(
    answer: &str,
    paths: &[PathDescription],
    current_room: Option<&str>,
    target: Option<&str>,
) -> String {
    let listing = paths
        .iter()
        .map(|p| format!("- path {}: {}", p.id, p.text))
        .collect::<Vec<_>>()
        .join("\n");
    let room = current_room.unwrap_or("unknown");
    let target = target.unwrap_or("the target object");
    format!(
        "The robot asked for directions to {target} and received this route answer: \
\"{answer}\"\nThe robot is in the {room}. Candidate paths from its position (initial turn, node \
sequence, length, room trace):\n{listing}\n\nSelect the path the answer describes, step by \
step: (1) parse the route intent and list the ordered movement cues of the answer (turns, \
distances, rooms, landmarks); (2) keep only candidates whose earliest movement direction and \
initial turn agree with the first cue; (3) compare the remaining paths by path compatibility \
(later turns, length) and room-level plausibility; (4) output the selected path id. Answer in \
JSON: {{\"reasoning\": <steps 1 to 3>, \"path_id\": <one of the ids above>, \"reason\": <one \
sentence>}}."
    )
}

/// Schema of [`match_route`]'s answer, the ids restricted to the candidates'.
pub fn match_route_schema(paths: &[PathDescription]) -> Value {
    let ids: Vec<u32> = paths.iter().map(|p| p.id).collect();
    json!({
        "type": "object",
        "properties": {
            "reasoning": {"type": "string"},
            "path_id": {"type": "integer", "enum": ids},
            "reason": {"type": "string"}
        },
        "required": ["reasoning", "path_id", "reason"]
    })
}

/// Reading a route answer's intent: the ordered movement cues as fields. Angles are in
/// degrees, counter-clockwise positive (left turns positive, right turns negative), relative
/// to the robot's current view; distances in metres; `null` where the answer says nothing.
pub fn parse_route_intent(answer: &str, current_room: Option<&str>) -> String {
    let room = current_room.unwrap_or("unknown");
    format!(
        "The robot asked for directions and received this route answer: \"{answer}\"\nThe robot \
is in the {room}. Read the answer's movement cues in order. The initial heading is the first \
turn, unless the answer first says to walk or go straight (then it is \"straight\"); one of \
\"straight\", \"left\", \"right\", \"around\", or null if the answer gives no direction. Give the \
first turn's angle in degrees if stated (left positive, right negative), the distance walked \
after the first turn up to the next turn, the total distance, the later turns in order (each \
\"left\", \"right\" or \"around\"), the rooms to enter in order (not the room the robot is in) \
and the landmarks (objects passed or turned at). Answer in JSON: {{\"reasoning\": <the cues in \
order>, \"initial_heading\": <heading or null>, \"initial_angle_deg\": <number or null>, \
\"first_leg_m\": <number or null>, \"distance_m\": <number or null>, \"later_turns\": [<heading>, \
...], \"rooms\": [<room>, ...], \"landmarks\": [<object>, ...]}}."
    )
}

/// Schema of [`parse_route_intent`]'s answer.
pub fn parse_route_intent_schema() -> Value {
    let heading =
        json!({"type": ["string", "null"], "enum": ["straight", "left", "right", "around", null]});
    let number = json!({"type": ["number", "null"]});
    json!({
        "type": "object",
        "properties": {
            "reasoning": {"type": "string"},
            "initial_heading": heading,
            "initial_angle_deg": number,
            "first_leg_m": number,
            "distance_m": number,
            "later_turns": {"type": "array", "items": {"type": "string", "enum": ["left", "right", "around"]}},
            "rooms": {"type": "array", "items": {"type": "string"}},
            "landmarks": {"type": "array", "items": {"type": "string"}}
        },
        "required": ["reasoning", "initial_heading", "initial_angle_deg", "first_leg_m", "distance_m", "later_turns", "rooms", "landmarks"]
    })
}

/// Turning an oracle answer into target facts.
pub fn answer_to_facts(answer: &str, question: Option<&str>, category: Option<&str>) -> String {
    let question = question.map_or(String::new(), |q| format!("Question: \"{q}\"\n"));
    let category = category.unwrap_or("unknown");
    format!(
        "{question}Answer about the target object (category: {category}): \"{answer}\"\n\nExtract \
the facts the answer states about the target. Attributes: {}. Use short lower-case values \
(\"dark brown\", \"living room\"); a fact stated as \"not X\" has \"negated\": true; several \
values of one attribute are separate facts; what fits no attribute goes to \"notes\". Answer in \
JSON: {{\"category\": <category or null>, \"facts\": [{{\"attribute\": <attribute>, \"value\": \
<value>, \"negated\": false}}, ...], \"notes\": [<text>, ...]}}.",
        attribute_names()
    )
}

/// Schema of [`answer_to_facts`]'s answer.
pub fn answer_to_facts_schema() -> Value {
    let attributes: Vec<&str> = Attribute::ALL.iter().map(|a| a.name()).collect();
    json!({
        "type": "object",
        "properties": {
            "category": {"type": ["string", "null"]},
            "facts": {"type": "array", "items": {
                "type": "object",
                "properties": {
                    "attribute": {"type": "string", "enum": attributes},
                    "value": {"type": "string"},
                    "negated": {"type": "boolean"}
                },
                "required": ["attribute", "value"]
            }},
            "notes": {"type": "array", "items": {"type": "string"}}
        },
        "required": ["facts"]
    })
}

/// Phrasing a question of one kind.
pub fn phrase_question(
    kind: QuestionKind,
    category: &str,
    facts: &TargetFacts,
    focus: Option<Attribute>,
    variant: u32,
) -> String {
    let goal = match kind {
        QuestionKind::Information => match focus {
            Some(attribute) => {
                format!("an information question asking about the {category}'s {attribute}")
            }
            None => format!(
                "an information question asking for an attribute of the {category} that is not \
known yet"
            ),
        },
        QuestionKind::Route => {
            format!("a route question asking which way to go to reach the {category}")
        }
        QuestionKind::Disambiguation => format!(
            "a disambiguation question asking whether the {category} in front of the robot is \
the one it is looking for"
        ),
    };
    format!(
        "Known facts about the target: {}.\nWrite {goal}, addressed to a person who knows the \
house. One short sentence ending with a question mark. Wording variant number {variant} (use a \
different wording for different numbers). Answer in JSON: {{\"question\": <the question>}}.",
        facts_text(facts)
    )
}

/// Schema of [`phrase_question`]'s answer.
pub fn phrase_question_schema() -> Value {
    json!({
        "type": "object",
        "properties": {"question": {"type": "string"}},
        "required": ["question"]
    })
}

/// Room relevance: how likely the target is in each kind of room.
pub fn room_relevance(category: &str, facts: &TargetFacts, room_names: &[String]) -> String {
    format!(
        "Target: a {category}. Known facts: {}.\nFor each of these kinds of room: {}, how likely is \
the target to be found there? Use common sense about where such objects are kept; a room stated \
in the facts dominates. Answer in JSON: {{\"scores\": {{<room name>: <score in [0, 1]>, ...}}}} \
with one entry per name.",
        facts_text(facts),
        quoted_list(room_names)
    )
}

/// Schema of [`room_relevance`]'s answer.
pub fn room_relevance_schema(room_names: &[String]) -> Value {
    let properties: serde_json::Map<String, Value> = room_names
        .iter()
        .map(|r| {
            (
                r.clone(),
                json!({"type": "number", "minimum": 0, "maximum": 1}),
            )
        })
        .collect();
    json!({
        "type": "object",
        "properties": {"scores": {"type": "object", "properties": properties}},
        "required": ["scores"]
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::types::Fact;

    #[test]
    fn verify_prompt_names_the_three_answers_and_the_target() {
        let p = verify_region("washing machine");
        assert!(p.contains("washing machine"));
        for answer in ["Yes", "No", "I don't know"] {
            assert!(p.contains(answer));
        }
    }

    #[test]
    fn route_prompt_lists_every_path_and_the_paper_steps() {
        let paths = vec![
            PathDescription {
                id: 4,
                text: "turn left 90 deg, 3 m, kitchen".into(),
                cues: None,
            },
            PathDescription {
                id: 9,
                text: "straight 5 m, hallway".into(),
                cues: None,
            },
        ];
        let p = match_route(
            "turn left and enter the kitchen",
            &paths,
            Some("hallway"),
            Some("fridge"),
        );
        assert!(p.contains("path 4: turn left 90 deg"));
        assert!(p.contains("path 9: straight"));
        assert!(p.contains("earliest movement direction"));
        assert!(p.contains("room-level plausibility"));
        assert_eq!(
            match_route_schema(&paths)["properties"]["path_id"]["enum"],
            json!([4, 9])
        );
    }

    #[test]
    fn facts_are_rendered_and_empty_facts_say_so() {
        let facts = TargetFacts::for_category("chair").with(Fact::not(Attribute::Colour, "red"));
        assert!(similarity("a blue chair", &facts).contains("colour: not red"));
        assert!(judge_candidate(&TargetFacts::default()).contains("nothing known yet"));
    }

    #[test]
    fn information_question_mentions_the_focus() {
        let p = phrase_question(
            QuestionKind::Information,
            "sofa",
            &TargetFacts::default(),
            Some(Attribute::Material),
            2,
        );
        assert!(p.contains("sofa's material"));
        assert!(p.contains("variant number 2"));
    }
}
