//! Reading attribute statements out of free text: terms, negation scopes, hedged clauses, and
//! which object an adjective belongs to.

use crate::builtin::colour_terms;
use crate::builtin::lexicon::{
    is_clause_break, is_hedge, is_negator, parse_number, tokenize, Lexicon, TermKind, TermMatch,
};
use crate::types::{Attribute, Fact, TargetFacts};

/// How many tokens after a negator its scope reaches (within the clause).
const NEGATION_SCOPE_TOKENS: usize = 4;

/// One term found in a text, with its polarity and certainty.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Mention {
    /// What the term names.
    pub kind: TermKind,
    /// Canonical value (a colour with its modifiers: "pale grey", "reddish brown").
    pub value: String,
    /// Inside a negation scope ("not red").
    pub negated: bool,
    /// In a hedged clause ("maybe red", "red or orange").
    pub hedged: bool,
    /// Index of the clause (clauses are split at punctuation and contrast words).
    pub clause: usize,
    /// An attribute that describes another object than the subject ("next to a *red* sofa");
    /// always `false` for categories.
    pub modifies_other: bool,
    /// First token index.
    pub start: usize,
}

/// The mentions of a text, in order. `subject` is the canonical category the text is about
/// (`None`: the first category mentioned).
pub fn find_mentions(lexicon: &Lexicon, text: &str, subject: Option<&str>) -> Vec<Mention> {
    let tokens = tokenize(text);
    let (terms, values) = join_colour_phrases(&tokens, lexicon.find_terms(&tokens));
    // Clause index per token.
    let mut clause_of = Vec::with_capacity(tokens.len());
    let mut clause = 0usize;
    for t in &tokens {
        if is_clause_break(t) {
            clause += 1;
        }
        clause_of.push(clause);
    }
    let clause_at = |i: usize| clause_of.get(i).copied().unwrap_or(clause);
    // Hedged clauses: a hedge word, or "or" between two terms of the same kind.
    let mut hedged_clauses = vec![false; clause + 1];
    for (i, t) in tokens.iter().enumerate() {
        if is_hedge(t) {
            if let Some(h) = hedged_clauses.get_mut(clause_at(i)) {
                *h = true;
            }
        }
    }
    for pair in terms.windows(2) {
        if let [a, b] = pair {
            let between = tokens.get(a.end..b.start).unwrap_or(&[]);
            if a.kind == b.kind
                && a.kind != TermKind::Category
                && a.canonical != b.canonical
                && between.len() == 1
                && between.first().is_some_and(|t| t == "or")
            {
                if let Some(h) = hedged_clauses.get_mut(clause_at(a.start)) {
                    *h = true;
                }
            }
        }
    }
    // Negation: tokens covered by a negator's scope.
    let mut term_starts_at = vec![false; tokens.len() + 1];
    for t in &terms {
        if let Some(s) = term_starts_at.get_mut(t.start) {
            *s = true;
        }
    }
    let mut negated = vec![false; tokens.len()];
    for (i, t) in tokens.iter().enumerate() {
        let starts_scope = if t == "no" {
            // "no stripes" negates; "No, it is red" does not.
            term_starts_at.get(i + 1).copied().unwrap_or(false)
        } else {
            is_negator(t)
        };
        if !starts_scope {
            continue;
        }
        let c = clause_at(i);
        for j in (i + 1)..(i + 1 + NEGATION_SCOPE_TOKENS).min(tokens.len()) {
            if clause_at(j) != c {
                break;
            }
            if let Some(n) = negated.get_mut(j) {
                *n = true;
            }
        }
    }
    let subject = subject.map(str::to_string).or_else(|| {
        terms
            .iter()
            .find(|t| {
                t.kind == TermKind::Category && !negated.get(t.start).copied().unwrap_or(false)
            })
            .map(|t| t.canonical.to_string())
    });
    let modifies_other = modifies_other_objects(&terms, subject.as_deref());
    terms
        .iter()
        .enumerate()
        .map(|(k, term)| Mention {
            kind: term.kind,
            value: values.get(k).cloned().unwrap_or_default(),
            negated: negated.get(term.start).copied().unwrap_or(false),
            hedged: hedged_clauses
                .get(clause_at(term.start))
                .copied()
                .unwrap_or(false),
            clause: clause_at(term.start),
            modifies_other: modifies_other.get(k).copied().unwrap_or(false),
            start: term.start,
        })
        .collect()
}

/// Joins each colour term with the modifiers before it and the colour terms right after it
/// ("very pale" + "grey", "reddish" + "brown", "grey" + "blue") into one term; returns the
/// terms and each term's value (a colour's is its phrase of modifiers and canonical heads).
fn join_colour_phrases(tokens: &[String], terms: Vec<TermMatch>) -> (Vec<TermMatch>, Vec<String>) {
    let colour = TermKind::Attribute(Attribute::Colour);
    let mut out: Vec<TermMatch> = Vec::with_capacity(terms.len());
    let mut values: Vec<String> = Vec::with_capacity(terms.len());
    for term in terms {
        if term.kind != colour {
            values.push(term.canonical.to_string());
            out.push(term);
            continue;
        }
        // A colour right after a colour: one compound ("grey blue", "reddish brown").
        if let (Some(prev), Some(value)) = (out.last_mut(), values.last_mut()) {
            if prev.kind == colour && prev.end == term.start {
                prev.end = term.end;
                value.push(' ');
                value.push_str(term.canonical);
                continue;
            }
        }
        // Modifiers before it, including a one-word term that is also a modifier ("medium").
        let mut start = term.start;
        let mut words: Vec<&str> = Vec::new();
        while let Some(t) = start.checked_sub(1).and_then(|i| tokens.get(i)) {
            if !colour_terms::is_modifier(t) {
                break;
            }
            match out.last() {
                Some(p) if p.end == start && p.start + 1 != p.end => break,
                Some(p) if p.end == start => {
                    out.pop();
                    values.pop();
                }
                _ => {}
            }
            start -= 1;
            words.insert(0, t.as_str());
        }
        words.push(term.canonical);
        values.push(words.join(" "));
        out.push(TermMatch { start, ..term });
    }
    (out, values)
}

/// For each term, whether it is an adjective-like term followed, through a chain of adjacent
/// adjective terms (one filler token allowed between them: "red and white sofa"), by a
/// category other than the subject. Computed right to left, so linear in the number of terms.
fn modifies_other_objects(terms: &[TermMatch], subject: Option<&str>) -> Vec<bool> {
    // chain[k]: what the chain starting after term k reaches.
    let mut chain = vec![false; terms.len()];
    for k in (0..terms.len()).rev() {
        let (Some(term), next) = (terms.get(k), terms.get(k + 1)) else {
            continue;
        };
        chain[k] = match next {
            Some(next) if next.start <= term.end + 1 => match next.kind {
                TermKind::Category => subject != Some(next.canonical),
                TermKind::Attribute(Attribute::Placement) => false,
                TermKind::Attribute(_) => chain.get(k + 1).copied().unwrap_or(false),
            },
            _ => false,
        };
    }
    terms
        .iter()
        .zip(chain)
        .map(|(term, reaches_other)| {
            let adjective_like = !matches!(
                term.kind,
                TermKind::Category
                    | TermKind::Attribute(Attribute::Placement)
                    | TermKind::Attribute(Attribute::Nearby)
            );
            adjective_like && reaches_other
        })
        .collect()
}

/// Turns mentions into facts about the subject: attributes of the subject become facts,
/// other categories become [`Attribute::Nearby`] facts, adjectives of other objects are
/// dropped. Hedged mentions are kept only if `keep_hedged`.
pub fn facts_from_mentions(
    mentions: &[Mention],
    subject: Option<&str>,
    keep_hedged: bool,
) -> TargetFacts {
    let mut facts = TargetFacts {
        category: subject.map(str::to_string),
        ..TargetFacts::default()
    };
    for m in mentions {
        if m.hedged && !keep_hedged {
            continue;
        }
        match m.kind {
            TermKind::Category => {
                if facts.category.is_none() && !m.negated {
                    facts.category = Some(m.value.to_string());
                } else if facts.category.as_deref() != Some(m.value.as_str()) {
                    facts.insert(fact(Attribute::Nearby, &m.value, m.negated));
                }
            }
            TermKind::Attribute(attribute) => {
                if !m.modifies_other {
                    facts.insert(fact(attribute, &m.value, m.negated));
                }
            }
        }
    }
    facts
}

fn fact(attribute: Attribute, value: &str, negated: bool) -> Fact {
    if negated {
        Fact::not(attribute, value)
    } else {
        Fact::new(attribute, value)
    }
}

/// Words that, just before a category, make it a neighbour rather than the described object.
const RELATION_WORDS: &[&str] = &[
    "near",
    "next",
    "beside",
    "by",
    "close",
    "to",
    "behind",
    "under",
    "below",
    "beneath",
    "above",
    "over",
    "front",
    "opposite",
    "between",
    "across",
    "from",
    "with",
    "on",
    "at",
    "alongside",
    "against",
    "nearby",
    "facing",
    "toward",
    "towards",
    "past",
    "of",
    "around",
    "into",
    "onto",
];

/// The category a text describes: the first non-negated category mention that is not the
/// object of a relation word ("a red chair next to the sofa" -> chair; "the candidate is near
/// the sofa" -> none).
pub fn described_category(lexicon: &Lexicon, text: &str) -> Option<&'static str> {
    let tokens = tokenize(text);
    let terms = lexicon.find_terms(&tokens);
    terms
        .iter()
        .filter(|t| t.kind == TermKind::Category)
        .find(|t| {
            // Look back over adjectives and filler up to three tokens for a relation or negator.
            let from = t.start.saturating_sub(3);
            let before = tokens.get(from..t.start).unwrap_or(&[]);
            let last_break = before.iter().rposition(|w| is_clause_break(w));
            let before = match last_break {
                Some(k) => before.get(k + 1..).unwrap_or(&[]),
                None => before,
            };
            !before
                .iter()
                .any(|w| RELATION_WORDS.contains(&w.as_str()) || is_negator(w) || w == "no")
        })
        .map(|t| t.canonical)
}

/// Words that carry no attribute (left out of the "unparsed remainder" note).
const FILLER: &[&str] = &[
    "it",
    "is",
    "this",
    "that",
    "these",
    "those",
    "there",
    "here",
    "located",
    "placed",
    "sits",
    "sitting",
    "stands",
    "standing",
    "in",
    "on",
    "at",
    "of",
    "to",
    "with",
    "and",
    "or",
    "its",
    "has",
    "have",
    "which",
    "you",
    "are",
    "be",
    "very",
    "quite",
    "looking",
    "for",
    "one",
    "object",
    "thing",
    "item",
    "made",
    "from",
    "near",
    "next",
    "by",
    "color",
    "colour",
    "colored",
    "coloured",
    "shape",
    "shaped",
    "size",
    "sized",
    "material",
    "texture",
    "room",
    "look",
    "looks",
    "like",
    "target",
    "yes",
    "no",
    "not",
    "can",
    "see",
    "find",
    "should",
    "would",
    "your",
    "my",
    "i",
    "we",
    "they",
    "them",
    "was",
    "were",
    "been",
    "also",
    "just",
    "really",
    "kind",
    "sort",
    "type",
    "some",
    "few",
    "close",
    "beside",
    "against",
    "under",
    "over",
    "above",
    "below",
    "behind",
    "side",
    "right",
    "left",
    "so",
    "as",
    "well",
    "pretty",
    "fairly",
    "unit",
    "pattern",
    "patterned",
    "piece",
    "furniture",
    "surface",
    "top",
    "finish",
    "appearance",
    "features",
    "feature",
    "design",
    "style",
    "called",
    "what",
    "where",
    "does",
    "do",
    "describe",
    "looking",
    "set",
    "wall",
    "floor",
    "corner",
];

/// The content words of a text that no term or filler word covers ("front loading"), in
/// order, or `None` if there are none.
pub fn unparsed_remainder(lexicon: &Lexicon, text: &str) -> Option<String> {
    let tokens = tokenize(text);
    let terms = lexicon.find_terms(&tokens);
    let mut covered_at = vec![false; tokens.len()];
    for t in &terms {
        for c in covered_at.iter_mut().take(t.end).skip(t.start) {
            *c = true;
        }
    }
    let covered = |i: usize| covered_at.get(i).copied().unwrap_or(false);
    let words: Vec<&str> = tokens
        .iter()
        .enumerate()
        .filter(|(i, t)| {
            !covered(*i)
                && parse_number(&tokens, *i).is_none()
                && t.chars().all(char::is_alphabetic)
                && !FILLER.contains(&t.as_str())
                && !is_clause_break(t)
                && !is_negator(t)
                && !is_hedge(t)
        })
        .map(|(_, t)| t.as_str())
        .collect();
    (!words.is_empty()).then(|| words.join(" "))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn facts(text: &str, subject: Option<&str>) -> TargetFacts {
        let lex = Lexicon::new();
        let m = find_mentions(&lex, text, subject);
        facts_from_mentions(&m, subject, true)
    }

    fn vals(f: &TargetFacts, a: Attribute) -> Vec<&str> {
        f.values(a).collect()
    }

    #[test]
    fn negation_scopes() {
        let f = facts("The chair is not red, it is blue.", Some("chair"));
        assert_eq!(vals(&f, Attribute::Colour), vec!["blue"]);
        assert_eq!(
            f.negated_values(Attribute::Colour).collect::<Vec<_>>(),
            vec!["red"]
        );
        let g = facts("It's red, not blue", Some("chair"));
        assert_eq!(vals(&g, Attribute::Colour), vec!["red"]);
        assert_eq!(
            g.negated_values(Attribute::Colour).collect::<Vec<_>>(),
            vec!["blue"]
        );
        let h = facts("It isn't in the kitchen.", Some("chair"));
        assert_eq!(
            h.negated_values(Attribute::Room).collect::<Vec<_>>(),
            vec!["kitchen"]
        );
        let n = facts("No, it is wooden and has no stripes.", Some("table"));
        assert_eq!(vals(&n, Attribute::Material), vec!["wood"]);
        assert_eq!(
            n.negated_values(Attribute::Texture).collect::<Vec<_>>(),
            vec!["striped"]
        );
    }

    #[test]
    fn adjectives_of_other_objects_are_dropped() {
        let f = facts(
            "A white chair next to a red sofa in the living room.",
            Some("chair"),
        );
        assert_eq!(vals(&f, Attribute::Colour), vec!["white"]);
        assert_eq!(vals(&f, Attribute::Nearby), vec!["sofa"]);
        assert_eq!(vals(&f, Attribute::Room), vec!["living room"]);
    }

    #[test]
    fn subject_defaults_to_first_category() {
        let f = facts("The couch is grey and sits by the TV.", None);
        assert_eq!(f.category.as_deref(), Some("sofa"));
        assert_eq!(vals(&f, Attribute::Colour), vec!["grey"]);
        assert_eq!(vals(&f, Attribute::Nearby), vec!["tv"]);
    }

    #[test]
    fn hedges_mark_clauses() {
        let lex = Lexicon::new();
        let m = find_mentions(
            &lex,
            "The chair is wooden, and maybe red or orange.",
            Some("chair"),
        );
        let wood = m.iter().find(|x| x.value == "wood").unwrap();
        let red = m.iter().find(|x| x.value == "red").unwrap();
        assert!(!wood.hedged);
        assert!(red.hedged);
        let certain = facts_from_mentions(&m, Some("chair"), false);
        assert_eq!(vals(&certain, Attribute::Colour), Vec::<&str>::new());
        let either = find_mentions(&lex, "It is red or orange", Some("chair"));
        assert!(either.iter().all(|x| x.hedged));
    }

    #[test]
    fn described_category_skips_neighbours() {
        let lex = Lexicon::new();
        assert_eq!(
            described_category(&lex, "A red chair next to the sofa."),
            Some("chair")
        );
        assert_eq!(
            described_category(&lex, "The candidate is near the sofa."),
            None
        );
        assert_eq!(
            described_category(&lex, "Next to the bed stands a small wooden nightstand."),
            Some("nightstand")
        );
        assert_eq!(
            described_category(&lex, "It is not a couch, it is an armchair."),
            Some("armchair")
        );
    }

    #[test]
    fn remainder_keeps_unknown_words() {
        let lex = Lexicon::new();
        assert_eq!(
            unparsed_remainder(&lex, "The washing machine is a white, rectangular, front-loading unit in the storage room."),
            Some("front loading".to_string())
        );
        assert_eq!(unparsed_remainder(&lex, "It is red."), None);
    }
}
