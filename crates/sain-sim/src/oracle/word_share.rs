//! How much of the oracle's attribute vocabulary is the catalogue's own: the share of the
//! attribute words in a set of answers that are (or contain) a canonical catalogue value.
//!
//! An answer is scanned, longest phrase first, for every word of both phrasing tables and
//! every catalogue name; a match of an attribute kind (colour, material, texture, shape,
//! size, room) counts as canonical when it contains the catalogue name of its value as a
//! whole word ("navy blue" for navy, "light brown" for brown), and as the oracle's own word
//! otherwise ("charcoal", "oak", "wooden"). Category words are matched so that they are not
//! counted ("low table" is a coffee table, not a shape).

use std::sync::Arc;

use super::words::{Phrasing, ValueKind, WordTables};
use super::{Oracle, OracleConfig, OracleContext};
use crate::catalogue::{Category, Colour, Material, RoomType, Shape, SizeClass, Texture};
use crate::house::House;

/// Attribute words found in a set of answers.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct AttributeWordCount {
    /// Attribute words found.
    pub total: usize,
    /// Of those, the ones that are or contain their catalogue value.
    pub canonical: usize,
}

impl AttributeWordCount {
    /// `canonical / total`, `None` when no attribute word was found.
    pub fn canonical_share(&self) -> Option<f64> {
        (self.total > 0).then(|| self.canonical as f64 / self.total as f64)
    }
}

/// One phrase the scanner knows, as lower-case tokens.
struct Phrase {
    tokens: Vec<String>,
    kind: ValueKind,
    canonical: bool,
}

fn words_of(text: &str) -> Vec<String> {
    text.to_lowercase()
        .split(|c: char| !c.is_alphanumeric())
        .filter(|w| !w.is_empty())
        .map(str::to_string)
        .collect()
}

fn contains_run(haystack: &[String], needle: &[String]) -> bool {
    !needle.is_empty() && haystack.windows(needle.len()).any(|w| w == needle)
}

fn catalogue_names() -> Vec<(ValueKind, &'static str)> {
    let mut out: Vec<(ValueKind, &'static str)> = Vec::new();
    out.extend(Colour::ALL.iter().map(|v| (ValueKind::Colour, v.name())));
    out.extend(
        Material::ALL
            .iter()
            .map(|v| (ValueKind::Material, v.name())),
    );
    out.extend(Texture::ALL.iter().map(|v| (ValueKind::Texture, v.name())));
    out.extend(Shape::ALL.iter().map(|v| (ValueKind::Shape, v.name())));
    out.extend(SizeClass::ALL.iter().map(|v| (ValueKind::Size, v.name())));
    out.extend(RoomType::ALL.iter().map(|v| (ValueKind::Room, v.name())));
    out.extend(
        Category::ALL
            .iter()
            .map(|v| (ValueKind::Category, v.name())),
    );
    out
}

fn phrases() -> Vec<Phrase> {
    let mut out: Vec<Phrase> = Vec::new();
    let mut push = |kind: ValueKind, name: &str, word: &str| {
        let tokens = words_of(word);
        let canonical = contains_run(&tokens, &words_of(name));
        if !tokens.is_empty() && !out.iter().any(|p| p.tokens == tokens && p.kind == kind) {
            out.push(Phrase {
                tokens,
                kind,
                canonical,
            });
        }
    };
    for (kind, name) in catalogue_names() {
        push(kind, name, name);
    }
    for phrasing in [Phrasing::Default, Phrasing::TestAlternate] {
        for (kind, name, word) in WordTables::of(phrasing).all_words() {
            push(kind, name, word);
        }
    }
    // Colour names come from the survey; canonical when they contain a catalogue colour.
    for named in super::colour_names::survey() {
        let catalogue = Colour::ALL
            .iter()
            .find(|c| contains_run(&words_of(named.name), &words_of(c.name())))
            .map_or("", |c| c.name());
        push(ValueKind::Colour, catalogue, named.name);
    }
    out.sort_by_key(|p| std::cmp::Reverse(p.tokens.len()));
    out
}

/// Counts the attribute words of `answers` (see the module docs).
pub fn count_attribute_words<S: AsRef<str>>(answers: &[S]) -> AttributeWordCount {
    count_words_of_kinds(answers, &ValueKind::ATTRIBUTES)
}

/// Counts the words of `answers` that name values of `kinds`.
pub fn count_words_of_kinds<S: AsRef<str>>(
    answers: &[S],
    kinds: &[ValueKind],
) -> AttributeWordCount {
    let phrases = phrases();
    let mut count = AttributeWordCount::default();
    for answer in answers {
        let tokens = words_of(answer.as_ref());
        let mut i = 0;
        while i < tokens.len() {
            let rest = tokens.get(i..).unwrap_or(&[]);
            match phrases.iter().find(|p| rest.starts_with(&p.tokens)) {
                Some(p) => {
                    if kinds.contains(&p.kind) {
                        count.total += 1;
                        count.canonical += usize::from(p.canonical);
                    }
                    i += p.tokens.len();
                }
                None => i += 1,
            }
        }
    }
    count
}

/// Questions a describing agent asks (the built-in agent's first questions and follow-ups).
pub const SAMPLE_QUESTIONS: &[&str] = &[
    "What does it look like?",
    "Can you describe the target?",
    "What colour is it?",
    "What is it made of?",
    "Which room is it in?",
    "What shape and size is it?",
    "What texture does it have?",
    "Where is it?",
    "What is near it?",
];

/// The information answers of the oracle with `phrasing` about every object of `house`,
/// each asked every [`SAMPLE_QUESTIONS`] question, with seeds `0..seeds`.
pub fn sample_information_answers(
    house: &Arc<House>,
    phrasing: Phrasing,
    seeds: u64,
) -> Vec<String> {
    let config = OracleConfig {
        phrasing,
        ..OracleConfig::default()
    };
    let context = OracleContext {
        agent_pose: sain_types::Pose2::new(glam::DVec2::ZERO, 0.0),
        path_to_target_m: &[],
        distance_to_target_m: f64::INFINITY,
        target_visible_pixels: 0,
    };
    let mut out = Vec::new();
    for object in &house.objects {
        for seed in 0..seeds {
            let Ok(mut oracle) = Oracle::new(house.clone(), object.id, config.clone(), seed) else {
                continue;
            };
            for q in SAMPLE_QUESTIONS {
                out.push(oracle.answer(q, &context).text);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generator::{generate_house, GeneratorConfig};

    #[test]
    fn counting_separates_catalogue_words_from_the_oracles_own() {
        let c = count_attribute_words(&["It's a navy blue couch in the lounge, made of oak."]);
        // navy blue (canonical: contains "navy"), lounge, oak.
        assert_eq!(
            c,
            AttributeWordCount {
                total: 3,
                canonical: 1
            }
        );
        let d = count_attribute_words(&["A red wood chair in the kitchen, next to a low table."]);
        assert_eq!(
            d,
            AttributeWordCount {
                total: 3,
                canonical: 3
            }
        );
        assert_eq!(count_attribute_words(&["Hello."]).canonical_share(), None);
    }

    #[test]
    fn most_attribute_words_of_the_oracle_are_its_own() {
        // Colours are named from the xkcd survey, whose common names include the basic terms
        // the catalogue also uses ("red", "navy blue"); `colour_names` tests their variety.
        let not_colours: Vec<ValueKind> = ValueKind::ATTRIBUTES
            .into_iter()
            .filter(|k| *k != ValueKind::Colour)
            .collect();
        let mut default = AttributeWordCount::default();
        let mut alternate = AttributeWordCount::default();
        for seed in [3u64, 17] {
            let house = Arc::new(generate_house(seed, &GeneratorConfig::default()).unwrap());
            let plain = sample_information_answers(&house, Phrasing::Default, 2);
            let a = count_words_of_kinds(&plain, &not_colours);
            let b = count_words_of_kinds(
                &sample_information_answers(&house, Phrasing::TestAlternate, 2),
                &not_colours,
            );
            for (sum, part) in [(&mut default, a), (&mut alternate, b)] {
                sum.total += part.total;
                sum.canonical += part.canonical;
            }
        }
        assert!(default.total > 400, "{default:?}");
        let share = default.canonical_share().unwrap();
        println!("default phrasing: {default:?}, canonical share {share:.3}");
        assert!(share < 0.33, "canonical share {share:.3} ({default:?})");
        let alt = alternate.canonical_share().unwrap();
        println!("test-alternate phrasing: {alternate:?}, canonical share {alt:.3}");
        assert!(alt < 0.4, "canonical share {alt:.3} ({alternate:?})");
    }
}
