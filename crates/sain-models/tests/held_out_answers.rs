//! The answer parser on answers it was not written against: `data/held_out_answers.jsonl`,
//! 240 oracle-style answers with the facts a careful reader takes from them, written for this
//! test by someone who had seen neither the parser's word lists nor the built-in oracle's
//! phrasing, and frozen (committed) before any tuning. Colours are scored as colours: a
//! parsed colour matches an expected one within [`COLOUR_MATCH_DELTA_E`] of its sRGB.
//!
//! The measured rates are reported in docs/results.md; the floors below sit a little under
//! them, so that a change that makes the parser worse on unseen words fails here.

#![allow(clippy::unwrap_used, clippy::expect_used)] // An integration test may unwrap.

use std::collections::BTreeMap;

use sain_models::builtin::colour_terms::lab_of;
use sain_models::{AnswerToFactsRequest, Attribute, BuiltinLanguage, Language};
use sain_types::colour::parse_hex_rgb;
use sain_types::LabColour;
use serde::Deserialize;

const CORPUS: &str = include_str!("data/held_out_answers.jsonl");

/// Largest CIEDE2000 difference at which a parsed colour counts as the expected one.
const COLOUR_MATCH_DELTA_E: f32 = 15.0;

#[derive(Deserialize)]
struct Entry {
    id: String,
    category: String,
    question: Option<String>,
    answer: String,
    facts: Vec<ExpectedFact>,
}

#[derive(Deserialize)]
struct ExpectedFact {
    attribute: String,
    value: String,
    #[serde(default)]
    srgb: Option<String>,
    #[serde(default)]
    negated: bool,
}

/// Found / expected per attribute, and right / stated over all.
#[derive(Default)]
struct Score {
    recall: BTreeMap<&'static str, (usize, usize)>,
    stated: usize,
    stated_right: usize,
}

fn same_colour(parsed: &str, expected: &ExpectedFact) -> bool {
    let Some(want) = expected.srgb.as_deref().and_then(parse_hex_rgb) else {
        return parsed == expected.value;
    };
    lab_of(parsed)
        .is_some_and(|lab| lab.delta_e_2000(LabColour::from_srgb8(want)) <= COLOUR_MATCH_DELTA_E)
}

fn matches(attribute: Attribute, value: &str, negated: bool, e: &ExpectedFact) -> bool {
    Attribute::from_name(&e.attribute) == Some(attribute)
        && e.negated == negated
        && if attribute == Attribute::Colour {
            same_colour(value, e)
        } else {
            value == e.value
        }
}

fn score() -> Score {
    let language = BuiltinLanguage::new();
    let mut score = Score::default();
    for line in CORPUS.lines().filter(|l| !l.trim().is_empty()) {
        let entry: Entry = serde_json::from_str(line).unwrap();
        let parsed = language
            .answer_to_facts(&AnswerToFactsRequest {
                answer: entry.answer.clone(),
                question: entry.question.clone(),
                category: Some(entry.category.clone()),
            })
            .unwrap_or_else(|e| panic!("{}: {e}", entry.id));
        for e in &entry.facts {
            let attribute = Attribute::from_name(&e.attribute).unwrap();
            let found = parsed
                .facts
                .iter()
                .any(|f| matches(f.attribute, &f.value, f.negated, e));
            let slot = score.recall.entry(attribute.name()).or_default();
            slot.0 += usize::from(found);
            slot.1 += 1;
        }
        for f in &parsed.facts {
            score.stated += 1;
            score.stated_right += usize::from(
                entry
                    .facts
                    .iter()
                    .any(|e| matches(f.attribute, &f.value, f.negated, e)),
            );
        }
    }
    score
}

#[test]
fn the_parser_reads_answers_it_was_not_written_against() {
    let s = score();
    let (found, expected) = s
        .recall
        .values()
        .fold((0, 0), |(a, b), (f, e)| (a + f, b + e));
    let recall = found as f64 / expected as f64;
    let precision = s.stated_right as f64 / s.stated.max(1) as f64;
    println!("held-out answers: recall {recall:.3} ({found} of {expected} facts), precision {precision:.3} ({} of {} stated)", s.stated_right, s.stated);
    for (attribute, (f, e)) in &s.recall {
        println!(
            "  {attribute:<10} {:.3} ({f} of {e})",
            *f as f64 / *e as f64
        );
    }
    assert!(expected > 500, "{expected} expected facts");
    assert!(recall > 0.88, "recall {recall:.3}");
    assert!(precision > 0.87, "precision {precision:.3}");
    let colour = s.recall.get("colour").copied().unwrap_or_default();
    assert!(
        colour.0 as f64 > 0.85 * colour.1 as f64,
        "colour {colour:?}"
    );
}
