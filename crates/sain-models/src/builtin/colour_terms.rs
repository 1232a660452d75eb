//! The built-in language backend's colour words and their colours: a colour phrase ("light
//! grey", "reddish brown", "mustard") is read as a point in CIELAB, and two phrases are
//! compared by their CIEDE2000 difference, not by their names.
//!
//! Written for this backend (the values are its own estimates of what people mean by each
//! word): head words with an sRGB value, modifiers that move lightness and chroma
//! ("pale", "deep"), "-ish" forms that tint a following head ("greenish blue"), and compounds
//! of two heads ("grey blue": mostly the last).

use sain_types::colour::parse_hex_rgb;
use sain_types::LabColour;

/// Colour head words: canonical word, sRGB, other spellings and forms.
const HEADS: &[(&str, &str, &[&str])] = &[
    // Neutrals.
    ("white", "#f4f4f0", &["snow", "snow white", "bright white"]),
    (
        "off white",
        "#ecebe2",
        &["offwhite", "eggshell", "chalk", "chalk white"],
    ),
    ("ivory", "#f0ead2", &["pearl", "alabaster", "bone"]),
    ("cream", "#efe4c4", &["creamy", "vanilla", "buttermilk"]),
    (
        "black",
        "#202022",
        &["jet", "jet black", "pitch black", "ebony", "onyx"],
    ),
    ("grey", "#8a8a8a", &["gray"]),
    ("charcoal", "#3c3d40", &["graphite", "anthracite"]),
    ("silver", "#bfc1c5", &["silvery"]),
    ("slate", "#5f6a72", &[]),
    ("ash", "#b2b0aa", &[]),
    ("gunmetal", "#4a4f55", &[]),
    ("smoke", "#8e9093", &["smoky"]),
    // Browns and beiges.
    ("brown", "#7b5134", &[]),
    ("chocolate", "#4b2e1e", &[]),
    ("coffee", "#5e4230", &["mocha"]),
    ("espresso", "#3a261b", &[]),
    ("chestnut", "#824a2d", &[]),
    ("caramel", "#a9713a", &["toffee", "butterscotch"]),
    ("tan", "#c09a6b", &[]),
    ("beige", "#d8c8a8", &[]),
    ("sand", "#cdb78e", &["sandy"]),
    ("taupe", "#8f8070", &[]),
    ("khaki", "#b9ad80", &[]),
    ("camel", "#b5895a", &[]),
    ("cinnamon", "#9c5b32", &[]),
    ("cocoa", "#6b4a39", &[]),
    ("umber", "#6a4a30", &[]),
    ("sepia", "#704c30", &[]),
    ("rust", "#a4461f", &["rusty"]),
    ("brick", "#9c3b2b", &[]),
    ("ochre", "#c48a2c", &["ocher"]),
    ("mushroom", "#a39383", &[]),
    ("oatmeal", "#d6c9ae", &["oat"]),
    ("biscuit", "#d2b48f", &[]),
    ("nude", "#d8b39c", &[]),
    // Reds.
    ("red", "#c32b2b", &[]),
    ("scarlet", "#d62a1f", &[]),
    ("crimson", "#b0182f", &[]),
    ("cherry", "#a51b2d", &[]),
    ("ruby", "#9b1230", &[]),
    ("maroon", "#6e1a23", &[]),
    ("burgundy", "#6d1a2b", &[]),
    ("wine", "#6f2434", &["claret", "oxblood"]),
    ("tomato", "#e0442e", &[]),
    ("coral", "#f0765e", &[]),
    ("salmon", "#f08a73", &[]),
    // Oranges and yellows.
    ("orange", "#e57d24", &["orangey"]),
    ("tangerine", "#f28a1d", &[]),
    ("amber", "#e09a1a", &[]),
    ("apricot", "#f1b07d", &[]),
    ("peach", "#f4bc96", &[]),
    ("yellow", "#e8cf3a", &[]),
    ("lemon", "#f2e34c", &[]),
    ("mustard", "#c9a22a", &[]),
    ("gold", "#cfa73b", &["golden"]),
    ("honey", "#d49e3d", &[]),
    ("butter", "#f1df8a", &["buttery"]),
    ("canary", "#f5e04a", &[]),
    // Greens.
    ("green", "#3f8f47", &[]),
    ("olive", "#727036", &[]),
    ("sage", "#9aa78a", &[]),
    ("mint", "#a3d9b7", &[]),
    ("lime", "#9ccc3a", &[]),
    ("emerald", "#1f8a5b", &[]),
    ("jade", "#3a9b75", &[]),
    ("forest green", "#2d5535", &["forest"]),
    ("bottle green", "#1d4a34", &["racing green", "hunter green"]),
    ("pea green", "#86a24c", &[]),
    ("moss", "#6f7a3e", &["moss green"]),
    ("khaki green", "#7d7b4c", &["army green"]),
    ("pistachio", "#b3c98e", &[]),
    ("teal", "#237b7b", &[]),
    ("turquoise", "#35b9ae", &[]),
    ("aqua", "#4fd1c5", &[]),
    ("cyan", "#38c6d8", &[]),
    // Blues.
    ("blue", "#3560c0", &[]),
    ("navy", "#222c55", &["navy blue"]),
    ("royal blue", "#2f4ab0", &[]),
    ("cobalt", "#1f4aa8", &[]),
    ("sky blue", "#86bde6", &["sky"]),
    ("baby blue", "#a8cbeb", &[]),
    ("powder blue", "#b3cde0", &[]),
    ("denim", "#4a6a94", &[]),
    ("indigo", "#3b3a7a", &[]),
    ("midnight blue", "#1c2340", &["midnight"]),
    ("cornflower", "#6d8fdc", &["cornflower blue"]),
    ("azure", "#3f8fdb", &[]),
    ("cerulean", "#2c7fba", &[]),
    ("steel blue", "#4f7193", &[]),
    ("duck egg", "#b6d3cc", &["duck egg blue"]),
    ("petrol", "#245a66", &["petrol blue"]),
    // Purples and pinks.
    ("purple", "#70358f", &[]),
    ("violet", "#7f4bb5", &[]),
    ("lilac", "#c0a2d6", &[]),
    ("lavender", "#b5a6dc", &[]),
    ("plum", "#6c3461", &[]),
    ("aubergine", "#45233f", &["eggplant"]),
    ("mauve", "#b08497", &[]),
    ("magenta", "#c3307e", &[]),
    ("fuchsia", "#d2359a", &[]),
    ("pink", "#e98fb0", &[]),
    ("rose", "#d66d86", &[]),
    ("blush", "#e6aeb0", &[]),
    ("hot pink", "#f0489a", &[]),
    ("raspberry", "#b02a5b", &[]),
];

/// "-ish" forms and the head they tint with.
const ISH_FORMS: &[(&str, &str)] = &[
    ("reddish", "red"),
    ("greenish", "green"),
    ("bluish", "blue"),
    ("blueish", "blue"),
    ("brownish", "brown"),
    ("greyish", "grey"),
    ("grayish", "grey"),
    ("yellowish", "yellow"),
    ("pinkish", "pink"),
    ("purplish", "purple"),
    ("purply", "purple"),
    ("orangish", "orange"),
    ("whitish", "white"),
    ("blackish", "black"),
];

/// Modifiers: word, lightness change (L*), chroma factor.
const MODIFIERS: &[(&str, f32, f32)] = &[
    ("light", 16.0, 0.75),
    ("pale", 20.0, 0.5),
    ("pastel", 18.0, 0.55),
    ("soft", 8.0, 0.75),
    ("dark", -18.0, 0.9),
    ("deep", -14.0, 1.15),
    ("rich", -8.0, 1.15),
    ("bright", 6.0, 1.3),
    ("vivid", 2.0, 1.35),
    ("strong", 0.0, 1.2),
    ("dusty", -2.0, 0.6),
    ("muted", -2.0, 0.6),
    ("dull", -4.0, 0.6),
    ("faded", 8.0, 0.6),
    ("washed", 10.0, 0.55),
    ("mid", 0.0, 1.0),
    ("warm", 0.0, 1.05),
    ("cool", 0.0, 0.95),
];

/// Tokens a modifier may be followed by before its head, skipped ("very pale", "pale-ish").
const FILLERS: &[&str] = &["very", "quite", "rather", "slightly", "fairly", "ish"];

/// Weight of the first of two heads ("grey blue": a blue, a little grey).
const FIRST_HEAD_WEIGHT: f32 = 0.35;
/// Weight of an "-ish" tint on its head ("reddish brown").
const ISH_WEIGHT: f32 = 0.3;

/// Colour differences (CIEDE2000) at which two colours still count as the same, and beyond
/// which they are different colours; closeness falls linearly between them.
pub const SAME_COLOUR_DELTA_E: f32 = 6.0;
/// See [`SAME_COLOUR_DELTA_E`].
pub const OTHER_COLOUR_DELTA_E: f32 = 30.0;

/// Every head word with its canonical form ("gray" -> "grey"), for the lexicon.
pub fn head_forms() -> impl Iterator<Item = (&'static str, &'static str)> {
    HEADS
        .iter()
        .flat_map(|(canonical, _, forms)| {
            std::iter::once((*canonical, *canonical)).chain(forms.iter().map(|f| (*canonical, *f)))
        })
        .chain(ISH_FORMS.iter().map(|(ish, _)| (*ish, *ish)))
}

/// Whether a token is a colour modifier ("pale") or a filler that may sit in a colour phrase.
pub fn is_modifier(token: &str) -> bool {
    MODIFIERS.iter().any(|(m, _, _)| *m == token) || FILLERS.contains(&token)
}

fn head_lab(word: &str) -> Option<LabColour> {
    HEADS
        .iter()
        .find(|(c, _, forms)| *c == word || forms.contains(&word))
        .and_then(|(_, hex, _)| parse_hex_rgb(hex))
        .map(LabColour::from_srgb8)
}

fn ish_base(word: &str) -> Option<&'static str> {
    ISH_FORMS.iter().find(|(w, _)| *w == word).map(|(_, h)| *h)
}

/// The colour of a phrase of modifiers, "-ish" forms and heads ("very pale dusty rose",
/// "reddish brown", "grey blue"), or `None` when it holds no head or an unknown word.
pub fn lab_of(phrase: &str) -> Option<LabColour> {
    let words: Vec<&str> = phrase
        .split(|c: char| !c.is_alphanumeric())
        .filter(|w| !w.is_empty())
        .collect();
    let mut shift = (0.0f32, 1.0f32);
    let mut colour: Option<LabColour> = None;
    let mut tint: Option<LabColour> = None;
    let mut i = 0;
    while i < words.len() {
        let rest = words.get(i..).unwrap_or(&[]);
        // Longest head first (two-word heads such as "sky blue").
        let two = rest.get(..2).map(|w| w.join(" "));
        let (lab, used) = match two.as_deref().and_then(head_lab) {
            Some(lab) => (Some(lab), 2),
            None => (rest.first().and_then(|w| head_lab(w)), 1),
        };
        let word = rest.first().copied().unwrap_or("");
        if let Some(lab) = lab {
            colour = Some(match colour {
                Some(first) => lab.mix(first, FIRST_HEAD_WEIGHT),
                None => lab,
            });
            i += used;
        } else if let Some(base) = ish_base(word) {
            let lab = head_lab(base)?;
            match colour {
                // "brown, reddish": the tint still applies.
                Some(c) => colour = Some(c.mix(lab, ISH_WEIGHT)),
                None => tint = Some(lab),
            }
            i += 1;
        } else if let Some((_, dl, dc)) = MODIFIERS.iter().find(|(m, _, _)| *m == word) {
            shift = (shift.0 + dl, shift.1 * dc);
            i += 1;
        } else if FILLERS.contains(&word)
            || matches!(
                word,
                "coloured" | "colored" | "color" | "colour" | "tone" | "toned" | "shade" | "and"
            )
        {
            i += 1;
        } else {
            return None;
        }
    }
    let base = match (colour, tint) {
        (Some(c), Some(t)) => c.mix(t, ISH_WEIGHT),
        (Some(c), None) => c,
        // "greenish" alone: a muted green.
        (None, Some(t)) => t.shifted(0.0, 0.8),
        (None, None) => return None,
    };
    Some(base.shifted(shift.0, shift.1))
}

/// How alike two colour phrases are, in `[0, 1]`: 1 up to [`SAME_COLOUR_DELTA_E`], 0 from
/// [`OTHER_COLOUR_DELTA_E`]; `None` when either phrase is not a colour this backend knows.
pub fn closeness(a: &str, b: &str) -> Option<f32> {
    let de = lab_of(a)?.delta_e_2000(lab_of(b)?);
    Some(
        ((OTHER_COLOUR_DELTA_E - de) / (OTHER_COLOUR_DELTA_E - SAME_COLOUR_DELTA_E))
            .clamp(0.0, 1.0),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_head_value_parses_and_forms_are_unique() {
        let mut seen = std::collections::BTreeSet::new();
        for (canonical, hex, forms) in HEADS {
            assert!(parse_hex_rgb(hex).is_some(), "{canonical}");
            for f in std::iter::once(canonical).chain(forms.iter()) {
                assert!(seen.insert(*f), "{f} twice");
            }
        }
        for (ish, base) in ISH_FORMS {
            assert!(head_lab(base).is_some(), "{ish}");
        }
    }

    #[test]
    fn phrases_are_read_as_colours() {
        let near = |a: &str, b: &str| closeness(a, b).unwrap();
        assert_eq!(near("gray", "grey"), 1.0);
        assert!(near("navy blue", "navy") > 0.99);
        assert!(near("light grey", "white") > near("dark grey", "white"));
        assert!(near("maroon", "burgundy") > 0.8);
        assert!(near("red", "blue") == 0.0);
        assert!(near("reddish brown", "rust") > near("brown", "rust"));
        let pale = lab_of("very pale pink").unwrap();
        let pink = lab_of("pink").unwrap();
        assert!(pale.l > pink.l && pale.chroma() < pink.chroma());
        assert!(lab_of("greenish").is_some());
        assert!(lab_of("sky").is_some());
        assert_eq!(lab_of("wooden"), None);
        assert_eq!(lab_of("light"), None);
        assert_eq!(closeness("red", "velvet"), None);
    }
}
