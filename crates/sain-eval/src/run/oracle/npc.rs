//! The LLM oracle in the manner of the public IIGN benchmark's NPC (VL-LN's `SimpleNPC` in
//! its `two_turn` mode, as InternNav's `habitat_dialog_evaluator.py` calls it), selected
//! with `[oracle] http_mode = "npc"`. What it does, from that code:
//!
//! 1. **Classify**: one text-only chat completion asks for the question's type; the reply
//!    is read by substring, in this order: "path", then "disambiguation", then
//!    "information". A reply that names none of them is itself the answer, as there.
//! 2. **Path**: the answer is the rule-based route description (here the rules oracle's
//!    route answer from the agent's pose); no LLM call words it.
//! 3. **Disambiguation**: a fixed phrase chosen at random, a "yes" phrase if and only if
//!    the target shows in the current view (one pixel is enough) and the path to it is
//!    shorter than [`NPC_DONE_MAX_PATH_M`]; else a "no" phrase. No LLM call.
//! 4. **Information**: the LLM answers from what the NPC knows (whether the task is done,
//!    the target's room, colour, texture, material, shape and placement, the nearby
//!    objects and the caption, lower-cased; the route description) with the instruction to
//!    answer only the question, briefly. Then, as the NPC's code does, the same prompt is
//!    sent a second time with the first answer in place of the route description, and the
//!    second answer is the one given.
//!
//! The prompts' wording is this project's ([`classify_prompt`], [`information_prompt`],
//! [`YES_PHRASES`], [`NO_PHRASES`]). Where this mode departs from the NPC: a failed call
//! (after the transport's retries) or an empty reply is answered by the rules oracle and
//! noted in the dialogue turn's `fallback` (the public evaluator answers "it cannot answer
//! now"); the sampling settings are `[oracle.http]`'s.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sain_models::http::openai::{ChatMessage, ChatOptions};
use sain_models::http::OpenAiClient;
use sain_sim::house::Annotation;
use sain_sim::oracle::{AnswererError, OracleBriefing, Reply};
use sain_types::QuestionKind;

/// The task counts as done for a disambiguation answer below this path length, metres (the
/// NPC's `pl < 3`).
pub const NPC_DONE_MAX_PATH_M: f64 = 3.0;

/// Phrases for a "yes" to a disambiguation question (one is chosen at random).
pub const YES_PHRASES: [&str; 8] = [
    "Yes, this is the place you want.",
    "Yes, you have found it.",
    "Right, you are where you should be.",
    "Yes, you are at the right spot now.",
    "Correct, this is the one.",
    "You have arrived at the right place.",
    "Yes, you are in the correct position.",
    "That is right, you made it.",
];

/// Phrases for a "no" to a disambiguation question (one is chosen at random).
pub const NO_PHRASES: [&str; 8] = [
    "No, this is not the place.",
    "You are not there yet.",
    "No, that is not the right spot.",
    "This is the wrong place.",
    "No, you have not found it yet.",
    "Not here, you are in the wrong position.",
    "No, this is not where you need to be.",
    "That is not it.",
];

/// The question's type as the NPC reads the classification reply: by substring, "path"
/// first, then "disambiguation", then "information"; `None` when it names none.
pub fn read_question_type(reply: &str) -> Option<QuestionKind> {
    let reply = reply.to_lowercase();
    if reply.contains("path") {
        Some(QuestionKind::Route)
    } else if reply.contains("disambiguation") {
        Some(QuestionKind::Disambiguation)
    } else if reply.contains("information") {
        Some(QuestionKind::Information)
    } else {
        None
    }
}

/// The prompt that asks for `question`'s type.
pub fn classify_prompt(question: &str) -> String {
    format!(
        "A robot is searching a house for one particular object and asks you a question. \
Decide which of three types the question is:\n\
- disambiguation: it asks whether what it has found or is looking at is the object it seeks \
(for example \"Is this the one?\");\n\
- path: it asks where to go or how to reach the object (for example \"Which way now?\");\n\
- information: it asks about the object itself or where it is (for example \"What colour is \
it?\", \"Which room is it in?\").\n\
Reply with the type's name only, nothing else.\n\n\
Question: {question}"
    )
}

/// What the NPC knows of the target: the room, the colour, texture, material, shape and
/// placement that are not empty, the nearby objects and the caption, lower-cased.
pub fn goal_facts(annotation: &Annotation) -> String {
    let mut lines = vec![format!("room: {}", annotation.room_type.name())];
    let attributes = [
        (
            "colour",
            sain_sim::oracle::colour_names::usual_name(annotation.paint_rgb()).to_string(),
        ),
        ("texture", annotation.texture.name().to_string()),
        ("material", annotation.material.name().to_string()),
        ("shape", annotation.shape.name().to_string()),
        ("placement", annotation.placement.clone()),
    ];
    for (name, value) in attributes {
        if !value.trim().is_empty() {
            lines.push(format!("{name}: {}", value.to_lowercase()));
        }
    }
    if !annotation.nearby.is_empty() {
        let nearby: Vec<&str> = annotation.nearby.iter().map(|c| c.name()).collect();
        lines.push(format!("nearby objects: {}", nearby.join(", ")));
    }
    lines.push(format!("caption: {}", annotation.caption.to_lowercase()));
    lines.join("\n")
}

/// The prompt of an information answer: whether the task is done, the target's facts, the
/// way to it (`route`) and the question.
pub fn information_prompt(task_done: bool, facts: &str, route: &str, question: &str) -> String {
    format!(
        "You help a robot that is searching a house for one particular object. You know more \
than the robot does:\n\n\
Has the robot found the object? {}\n\n\
The object:\n{facts}\n\n\
The way from the robot to the object:\n{route}\n\n\
Answer the robot's question and nothing more; keep it short.\n\n\
Question: {question}",
        if task_done { "yes" } else { "no" }
    )
}

/// True when the NPC counts the task as done: the target in view and near.
pub fn task_done(briefing: &OracleBriefing) -> bool {
    briefing.target_visible_pixels > 0 && briefing.distance_to_target_m < NPC_DONE_MAX_PATH_M
}

/// A disambiguation answer: a random phrase of [`YES_PHRASES`] or [`NO_PHRASES`].
pub fn disambiguation_answer(yes: bool, choice_seed: u64) -> String {
    let phrases = if yes { &YES_PHRASES } else { &NO_PHRASES };
    let mut rng = ChaCha8Rng::seed_from_u64(choice_seed);
    phrases[rng.random_range(0..phrases.len())].to_string()
}

/// Answers one question as the NPC does, on `client`.
pub fn answer(client: &OpenAiClient, briefing: &OracleBriefing) -> Result<Reply, AnswererError> {
    let classification = ask(client, &classify_prompt(briefing.question))?;
    let Some(kind) = read_question_type(&classification) else {
        return Ok(Reply::Text {
            kind: briefing.kind_by_rules,
            text: classification,
        });
    };
    let text = match kind {
        QuestionKind::Route => route_description(briefing)?.to_string(),
        QuestionKind::Disambiguation => {
            disambiguation_answer(task_done(briefing), briefing.choice_seed)
        }
        QuestionKind::Information => {
            let facts = goal_facts(briefing.target);
            let done = task_done(briefing);
            let route = route_description(briefing)?;
            let first = ask(
                client,
                &information_prompt(done, &facts, route, briefing.question),
            )?;
            ask(
                client,
                &information_prompt(done, &facts, &first, briefing.question),
            )?
        }
    };
    Ok(Reply::Text { kind, text })
}

fn route_description<'a>(briefing: &OracleBriefing<'a>) -> Result<&'a str, AnswererError> {
    briefing
        .route_description
        .ok_or_else(|| AnswererError("the world gave no route description".into()))
}

/// One user message, the reply's text trimmed; an empty reply is an error.
fn ask(client: &OpenAiClient, prompt: &str) -> Result<String, AnswererError> {
    let options = ChatOptions {
        max_tokens: client.config().max_tokens,
        top_logprobs: None,
        json_schema: None,
    };
    let outcome = client
        .chat(&[ChatMessage::user(prompt.to_string())], &options)
        .map_err(|e| AnswererError(e.to_string()))?;
    let text = outcome.text.trim();
    if text.is_empty() {
        return Err(AnswererError("an empty reply".into()));
    }
    Ok(super::http::shorten(text, super::http::MAX_ANSWER_CHARS))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_type_is_read_by_substring_path_first() {
        assert_eq!(read_question_type("Path"), Some(QuestionKind::Route));
        assert_eq!(
            read_question_type("disambiguation."),
            Some(QuestionKind::Disambiguation)
        );
        assert_eq!(
            read_question_type("Type: INFORMATION"),
            Some(QuestionKind::Information)
        );
        // "path" wins over the others wherever it appears.
        assert_eq!(
            read_question_type("information about the path"),
            Some(QuestionKind::Route)
        );
        assert_eq!(read_question_type("I am not sure."), None);
    }

    #[test]
    fn disambiguation_phrases_follow_the_truth_and_the_seed() {
        for seed in 0..40 {
            assert!(YES_PHRASES.contains(&disambiguation_answer(true, seed).as_str()));
            assert!(NO_PHRASES.contains(&disambiguation_answer(false, seed).as_str()));
            assert_eq!(
                disambiguation_answer(true, seed),
                disambiguation_answer(true, seed)
            );
        }
        let chosen: std::collections::BTreeSet<String> =
            (0..40).map(|s| disambiguation_answer(true, s)).collect();
        assert!(chosen.len() >= 5, "{chosen:?}");
    }

    #[test]
    fn the_information_prompt_carries_the_facts_and_the_route() {
        let prompt = information_prompt(false, "room: kitchen\ncolour: red", "go left", "Colour?");
        assert!(prompt.contains("found the object? no"), "{prompt}");
        assert!(prompt.contains("colour: red") && prompt.contains("go left"));
        assert!(prompt.ends_with("Question: Colour?"));
    }
}
