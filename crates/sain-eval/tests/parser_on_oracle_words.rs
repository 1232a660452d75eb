//! The answer parser on the built-in oracle's own words: each object of a few generated houses
//! is asked one question per attribute by the oracle with each phrasing table, and the parsed
//! answer is checked against the object's annotation (a colour within
//! [`COLOUR_MATCH_DELTA_E`] of its paint). The rate is reported in docs/results.md beside the
//! parser's rate on held-out answers (`crates/sain-models/tests/held_out_answers.rs`), which
//! is the one that says how it reads words it was not written against.

#![allow(clippy::unwrap_used, clippy::expect_used)] // An integration test may unwrap.

use std::collections::BTreeMap;
use std::sync::Arc;

use glam::DVec2;
use sain_models::builtin::colour_terms::lab_of;
use sain_models::{AnswerToFactsRequest, Attribute, BuiltinLanguage, Language};
use sain_sim::generator::{generate_house, GeneratorConfig};
use sain_sim::oracle::{Oracle, OracleConfig, OracleContext, Phrasing};
use sain_sim::Annotation;
use sain_types::{LabColour, Pose2};

/// Largest CIEDE2000 difference at which a parsed colour counts as the paint.
const COLOUR_MATCH_DELTA_E: f32 = 15.0;

const QUESTIONS: [(&str, Attribute); 6] = [
    ("What colour is it?", Attribute::Colour),
    ("What is it made of?", Attribute::Material),
    ("Which room is it in?", Attribute::Room),
    ("What shape is it?", Attribute::Shape),
    ("What texture does it have?", Attribute::Texture),
    ("How big is it?", Attribute::Size),
];

fn right(attribute: Attribute, value: &str, a: &Annotation) -> bool {
    match attribute {
        Attribute::Colour => lab_of(value).is_some_and(|lab| {
            lab.delta_e_2000(LabColour::from_srgb8(a.paint_rgb())) <= COLOUR_MATCH_DELTA_E
        }),
        Attribute::Material => value == a.material.name(),
        Attribute::Room => value == a.room_type.name(),
        Attribute::Shape => value == a.shape.name(),
        Attribute::Texture => value == a.texture.name(),
        Attribute::Size => value == a.size.name(),
        Attribute::Nearby | Attribute::Placement => false,
    }
}

/// Right / asked per attribute for one phrasing table.
fn decoding_rates(phrasing: Phrasing) -> (BTreeMap<&'static str, (usize, usize)>, Vec<String>) {
    let language = BuiltinLanguage::new();
    let context = OracleContext {
        agent_pose: Pose2::new(DVec2::ZERO, 0.0),
        path_to_target_m: &[],
        distance_to_target_m: f64::INFINITY,
        target_visible_pixels: 0,
    };
    let mut rates: BTreeMap<&'static str, (usize, usize)> = BTreeMap::new();
    let mut missed_colours = Vec::new();
    for seed in [3u64, 17, 29] {
        let house = Arc::new(generate_house(seed, &GeneratorConfig::default()).unwrap());
        for object in house.objects.iter().take(40) {
            let config = OracleConfig {
                phrasing,
                ..OracleConfig::default()
            };
            let mut oracle = Oracle::new(house.clone(), object.id, config, seed).unwrap();
            let a = &object.annotation;
            for (question, attribute) in QUESTIONS {
                let answer = oracle.answer(question, &context).text;
                let facts = language
                    .answer_to_facts(&AnswerToFactsRequest {
                        answer: answer.clone(),
                        question: Some(question.to_string()),
                        category: Some(a.category.name().to_string()),
                    })
                    .unwrap();
                let hit = facts.values(attribute).any(|v| right(attribute, v, a));
                if !hit && attribute == Attribute::Colour {
                    let read: Vec<&str> = facts.values(attribute).collect();
                    missed_colours.push(format!("{answer:?} read as {read:?}"));
                }
                let slot = rates.entry(attribute.name()).or_default();
                slot.0 += usize::from(hit);
                slot.1 += 1;
            }
        }
    }
    (rates, missed_colours)
}

#[test]
fn the_parser_decodes_the_oracles_words() {
    for phrasing in [Phrasing::Default, Phrasing::TestAlternate] {
        let (rates, missed_colours) = decoding_rates(phrasing);
        let (right, asked) = rates.values().fold((0, 0), |(r, n), (a, b)| (r + a, n + b));
        let overall = right as f64 / asked as f64;
        println!("oracle words ({phrasing:?}): {overall:.3} ({right} of {asked})");
        for (attribute, (r, n)) in &rates {
            println!(
                "  {attribute:<10} {:.3} ({r} of {n})",
                *r as f64 / *n as f64
            );
        }
        for m in missed_colours.iter().take(8) {
            println!("  colour missed: {m}");
        }
        assert!(asked >= 600, "{asked}");
        assert!(overall > 0.93, "{phrasing:?}: {overall:.3}");
        let colour = rates.get("colour").copied().unwrap_or_default();
        assert!(
            colour.0 as f64 > 0.75 * colour.1 as f64,
            "{phrasing:?} colour {colour:?}"
        );
    }
}
