//! Tokenising free-form questions and matching word patterns in them.
//!
//! A question is lower-cased, contractions are expanded ("what's" -> "what is", "isn't" ->
//! "is not"), punctuation is dropped and a few spelling variants are folded onto one form
//! ("color" -> "colour", "gray" -> "grey"). Patterns are written as space-separated slots,
//! each slot a `|`-separated set of alternative words, or `*` for any one word:
//! `"where should|do|can i|we"` matches "where should i" and "where can we".

/// Words that carry no meaning at the start of a question ("ok so is this it").
const LEADING_FILLERS: &[&str] = &[
    "so", "ok", "okay", "hey", "hi", "hello", "and", "well", "now", "then", "oracle", "please",
    "um", "uh", "hmm", "sorry", "excuse", "me", "alright", "right", "oh", "but", "also",
];

/// Spelling variants folded onto one form before matching.
const FOLDS: &[(&str, &str)] = &[
    ("color", "colour"),
    ("colors", "colour"),
    ("colours", "colour"),
    ("colored", "coloured"),
    ("gray", "grey"),
    ("metres", "meters"),
    ("metre", "meter"),
    ("centre", "center"),
    ("neighbourhood", "neighborhood"),
    ("recognise", "recognize"),
];

/// Splits a question into normalised lower-case words.
pub(crate) fn tokens(text: &str) -> Vec<String> {
    let lowered = text
        .to_lowercase()
        .replace(['\u{2019}', '\u{2018}', '`'], "'");
    let mut out = Vec::new();
    for raw in lowered.split(|c: char| !(c.is_alphanumeric() || c == '\'')) {
        let word = raw.trim_matches('\'');
        if word.is_empty() {
            continue;
        }
        for part in expand_contraction(word) {
            let folded = FOLDS
                .iter()
                .find(|(from, _)| *from == part)
                .map(|(_, to)| (*to).to_string())
                .unwrap_or(part);
            out.push(folded);
        }
    }
    out
}

/// Expands one word with an apostrophe into the words it stands for.
fn expand_contraction(word: &str) -> Vec<String> {
    let special: &[(&str, &[&str])] = &[
        ("can't", &["can", "not"]),
        ("won't", &["will", "not"]),
        ("i'm", &["i", "am"]),
        ("let's", &["let", "us"]),
    ];
    if let Some((_, parts)) = special.iter().find(|(w, _)| *w == word) {
        return parts.iter().map(|p| (*p).to_string()).collect();
    }
    let suffixes: &[(&str, &str)] = &[
        ("n't", "not"),
        ("'re", "are"),
        ("'ve", "have"),
        ("'ll", "will"),
        ("'d", "would"),
        ("'m", "am"),
    ];
    for (suffix, expansion) in suffixes {
        if let Some(base) = word.strip_suffix(suffix) {
            if !base.is_empty() {
                return vec![base.to_string(), (*expansion).to_string()];
            }
        }
    }
    if let Some(base) = word.strip_suffix("'s") {
        const IS_BASES: &[&str] = &[
            "what", "where", "it", "that", "this", "there", "here", "who", "how", "which", "he",
            "she", "one",
        ];
        if IS_BASES.contains(&base) {
            return vec![base.to_string(), "is".to_string()];
        }
        // A possessive: "the chair's colour" -> "the chair colour".
        return vec![base.to_string()];
    }
    vec![word.replace('\'', "")]
}

/// The words of a question after dropping leading fillers ("ok so is this it" -> "is this it").
pub(crate) fn without_leading_fillers(tokens: &[String]) -> &[String] {
    let skip = tokens
        .iter()
        .take_while(|t| LEADING_FILLERS.contains(&t.as_str()))
        .count();
    tokens.get(skip..).unwrap_or(&[])
}

/// Whether `pattern` matches `tokens` starting exactly at word `start`.
fn matches_at(tokens: &[String], slots: &[Vec<&str>], start: usize) -> bool {
    if start + slots.len() > tokens.len() {
        return false;
    }
    slots.iter().enumerate().all(|(k, alternatives)| {
        tokens
            .get(start + k)
            .is_some_and(|t| alternatives.iter().any(|a| *a == "*" || *a == t))
    })
}

/// Parses a pattern into slots of alternatives.
fn slots(pattern: &str) -> Vec<Vec<&str>> {
    pattern
        .split_whitespace()
        .map(|slot| slot.split('|').collect())
        .collect()
}

/// Whether `pattern` occurs anywhere in `tokens`.
pub(crate) fn contains(tokens: &[String], pattern: &str) -> bool {
    let s = slots(pattern);
    if s.is_empty() {
        return false;
    }
    (0..tokens.len()).any(|start| matches_at(tokens, &s, start))
}

/// Whether any of `patterns` occurs anywhere in `tokens`.
pub(crate) fn contains_any(tokens: &[String], patterns: &[&str]) -> bool {
    patterns.iter().any(|p| contains(tokens, p))
}

/// Whether `tokens` begin with `pattern`.
pub(crate) fn starts_with(tokens: &[String], pattern: &str) -> bool {
    let s = slots(pattern);
    !s.is_empty() && matches_at(tokens, &s, 0)
}

/// Word positions where the multi-word `phrase` occurs (e.g. "washing machine").
pub(crate) fn phrase_positions(tokens: &[String], phrase: &str) -> Vec<usize> {
    let words: Vec<&str> = phrase.split_whitespace().collect();
    if words.is_empty() || words.len() > tokens.len() {
        return Vec::new();
    }
    (0..=tokens.len() - words.len())
        .filter(|&start| {
            words
                .iter()
                .enumerate()
                .all(|(k, w)| tokens.get(start + k).is_some_and(|t| t == w))
        })
        .collect()
}

/// Values whose names (or extra aliases) occur in `tokens`, longest names first so that a
/// word is claimed by at most one value ("dark brown" is not also "brown").
pub(crate) fn mentioned_values<T: Copy + PartialEq>(
    tokens: &[String],
    names: &[(T, &str)],
) -> Vec<T> {
    let mut sorted: Vec<(T, &str, usize)> = names
        .iter()
        .map(|(v, n)| (*v, *n, n.split_whitespace().count()))
        .collect();
    sorted.sort_by_key(|entry| std::cmp::Reverse(entry.2));
    let mut claimed = vec![false; tokens.len()];
    let mut found: Vec<(usize, T)> = Vec::new();
    for (value, name, len) in sorted {
        for start in phrase_positions(tokens, name) {
            let range = start..start + len;
            let free = claimed
                .get(range.clone())
                .is_some_and(|c| c.iter().all(|x| !x));
            if free {
                for c in claimed.get_mut(range).into_iter().flatten() {
                    *c = true;
                }
                found.push((start, value));
            }
        }
    }
    found.sort_by_key(|(pos, _)| *pos);
    let mut out: Vec<T> = Vec::new();
    for (_, v) in found {
        if !out.contains(&v) {
            out.push(v);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(s: &str) -> Vec<String> {
        tokens(s)
    }

    #[test]
    fn tokens_expand_contractions_and_fold_spellings() {
        assert_eq!(t("What's its color?"), ["what", "is", "its", "colour"]);
        assert_eq!(t("Isn't it GRAY"), ["is", "not", "it", "grey"]);
        assert_eq!(
            t("I'm lost, can't see it"),
            ["i", "am", "lost", "can", "not", "see", "it"]
        );
        assert_eq!(t("the chair's legs"), ["the", "chair", "legs"]);
        assert_eq!(t("that’s it!"), ["that", "is", "it"]);
        assert!(t("  ?!  ").is_empty());
    }

    #[test]
    fn fillers_are_dropped_only_at_the_start() {
        let words = t("OK so, is this it? so");
        assert_eq!(without_leading_fillers(&words), ["is", "this", "it", "so"]);
        let only = t("ok ok");
        assert!(without_leading_fillers(&only).is_empty());
    }

    #[test]
    fn patterns_match_alternatives_and_wildcards() {
        let words = t("Where can we go next?");
        assert!(contains(&words, "where should|can i|we"));
        assert!(contains(&words, "we * next"));
        assert!(!contains(&words, "where should i"));
        assert!(starts_with(&words, "where"));
        assert!(!starts_with(&words, "can"));
        assert!(!contains(&words, ""));
        assert!(!contains(&words, "where can we go next now"));
        assert!(contains_any(&words, &["nothing", "go next"]));
    }

    #[test]
    fn mentioned_values_prefer_longer_names() {
        let names = [(1, "brown"), (2, "dark brown"), (3, "red")];
        assert_eq!(
            mentioned_values(&t("is it dark brown or red"), &names),
            [2, 3]
        );
        assert_eq!(mentioned_values(&t("brown, dark brown"), &names), [1, 2]);
        assert!(mentioned_values(&t("blue"), &names).is_empty());
        assert_eq!(
            phrase_positions(&t("a washing machine"), "washing machine"),
            [1]
        );
    }
}
