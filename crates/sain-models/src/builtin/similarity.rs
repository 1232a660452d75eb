//! Weighted attribute agreement between candidate evidence and target facts.
//!
//! Each attribute the target facts know contributes its agreement in `[0, 1]` with a weight:
//! 1 for a matching value, a partial score for close values ("navy" vs "blue"), 0 for a
//! contradiction or a value the facts exclude ("not red"), and 0.5 when the evidence says
//! nothing about it. The score is the weighted mean, times a category factor (1 for the same
//! or an unnamed category, [`LOOK_ALIKE_FACTOR`] for a look-alike, [`OTHER_CATEGORY_FACTOR`]
//! otherwise). Facts without attributes give [`CATEGORY_ONLY_SCORE`].

use crate::builtin::colour_terms;
use crate::builtin::lexicon::are_look_alikes;
use crate::types::{Attribute, TargetFacts};

/// Score when the facts know nothing but the category and the evidence does not contradict it.
/// Between the default thresholds (0.35, 0.75): the instruction names only the category, and
/// every same-category instance fits it equally, so the candidate stays pending (re-observe or
/// ask) rather than being confirmed.
pub const CATEGORY_ONLY_SCORE: f32 = 0.6;
/// Agreement of an attribute the evidence does not mention.
pub const UNKNOWN_AGREEMENT: f32 = 0.5;
/// Agreement when the facts only exclude values and the evidence has another one.
pub const NOT_EXCLUDED_AGREEMENT: f32 = 0.75;
/// Category factor when the evidence names a look-alike category.
pub const LOOK_ALIKE_FACTOR: f32 = 0.6;
/// Category factor when the evidence names an unrelated category.
pub const OTHER_CATEGORY_FACTOR: f32 = 0.25;

/// Closeness from which a seen value counts as an excluded one ("not red" excludes "scarlet").
pub const EXCLUDED_CLOSENESS: f32 = 0.8;

/// Relative weight of an attribute in the similarity.
pub fn attribute_weight(attribute: Attribute) -> f32 {
    match attribute {
        Attribute::Colour => 3.0,
        Attribute::Room => 2.0,
        Attribute::Material => 2.0,
        Attribute::Shape => 1.5,
        Attribute::Size => 1.0,
        Attribute::Texture => 1.0,
        Attribute::Nearby => 1.0,
        Attribute::Placement => 0.75,
    }
}

/// Closeness of two canonical values of one attribute, in `[0, 1]` (1 when equal). Colours are
/// compared as colours: by their CIEDE2000 difference in CIELAB
/// ([`colour_terms::closeness`]), so "maroon" is close to "burgundy" and "light grey" to
/// "white"; a colour phrase this backend cannot read is close only to itself.
pub fn value_closeness(attribute: Attribute, a: &str, b: &str) -> f32 {
    if a == b {
        return 1.0;
    }
    if attribute == Attribute::Colour {
        return colour_terms::closeness(a, b).unwrap_or(0.0);
    }
    let pair = |x: &str, y: &str| (a == x && b == y) || (a == y && b == x);
    let close: &[(&str, &str, f32)] = match attribute {
        Attribute::Colour => &[],
        Attribute::Shape => &[("rectangular", "square", 0.5), ("low", "rectangular", 0.2)],
        Attribute::Size => &[("small", "medium", 0.5), ("medium", "large", 0.5)],
        Attribute::Material => &[
            ("wood", "wicker", 0.3),
            ("marble", "ceramic", 0.3),
            ("leather", "fabric", 0.2),
        ],
        Attribute::Texture => &[("smooth", "wood grain", 0.3)],
        Attribute::Room => &[
            ("living room", "dining room", 0.2),
            ("kitchen", "dining room", 0.2),
            ("laundry room", "storage room", 0.2),
        ],
        Attribute::Nearby | Attribute::Placement => &[],
    };
    close
        .iter()
        .find(|(x, y, _)| pair(x, y))
        .map_or(0.0, |(_, _, c)| *c)
}

/// How one attribute agrees, with a phrase for the reason.
#[derive(Debug, Clone, PartialEq)]
pub struct AttributeAgreement {
    /// The attribute.
    pub attribute: Attribute,
    /// Agreement in `[0, 1]`.
    pub agreement: f32,
    /// Whether the evidence said anything about the attribute.
    pub known: bool,
    /// Short explanation ("colour white matches").
    pub reason: String,
}

/// Agreement of one attribute between evidence and facts.
pub fn attribute_agreement(
    attribute: Attribute,
    evidence: &TargetFacts,
    facts: &TargetFacts,
) -> AttributeAgreement {
    let wanted: Vec<&str> = facts.values(attribute).collect();
    let excluded: Vec<&str> = facts.negated_values(attribute).collect();
    let seen: Vec<&str> = evidence.values(attribute).collect();
    let name = attribute.name();
    if seen.is_empty() {
        return AttributeAgreement {
            attribute,
            agreement: UNKNOWN_AGREEMENT,
            known: false,
            reason: format!("{name} unknown"),
        };
    }
    let is_excluded = |s: &&str| {
        excluded
            .iter()
            .any(|x| value_closeness(attribute, s, x) >= EXCLUDED_CLOSENESS)
    };
    if let Some(bad) = seen.iter().find(|s| is_excluded(s)) {
        return AttributeAgreement {
            attribute,
            agreement: 0.0,
            known: true,
            reason: format!("{name} {bad} is excluded"),
        };
    }
    if wanted.is_empty() {
        return AttributeAgreement {
            attribute,
            agreement: NOT_EXCLUDED_AGREEMENT,
            known: true,
            reason: format!("{name} {} is not excluded", seen.join("/")),
        };
    }
    let agreement = if attribute == Attribute::Nearby {
        // Fraction of the wanted neighbours that the evidence mentions.
        let hits = wanted.iter().filter(|w| seen.contains(w)).count();
        hits as f32 / wanted.len() as f32
    } else {
        seen.iter()
            .flat_map(|s| wanted.iter().map(move |w| value_closeness(attribute, s, w)))
            .fold(0.0f32, f32::max)
    };
    let verdict = if agreement >= 0.99 {
        "matches"
    } else if agreement > 0.0 {
        "is close to"
    } else {
        "contradicts"
    };
    AttributeAgreement {
        attribute,
        agreement,
        known: true,
        reason: format!("{name} {} {verdict} {}", seen.join("/"), wanted.join("/")),
    }
}

/// The category factor of the evidence against the facts' category.
pub fn category_factor(evidence: &TargetFacts, facts: &TargetFacts) -> (f32, String) {
    match (evidence.category.as_deref(), facts.category.as_deref()) {
        (Some(e), Some(f)) if e != f => {
            if are_look_alikes(e, f) {
                (LOOK_ALIKE_FACTOR, format!("{e} is a look-alike of {f}"))
            } else {
                (OTHER_CATEGORY_FACTOR, format!("{e} is not a {f}"))
            }
        }
        _ => (1.0, String::new()),
    }
}

/// The similarity of evidence and facts in `[0, 1]` with its reason (see the module docs).
pub fn similarity(evidence: &TargetFacts, facts: &TargetFacts) -> (f32, String) {
    let (factor, category_reason) = category_factor(evidence, facts);
    let attributes = facts.known_attributes();
    let (base, mut reasons) = if attributes.is_empty() {
        (
            CATEGORY_ONLY_SCORE,
            vec!["no target attributes known".to_string()],
        )
    } else {
        let mut sum = 0.0;
        let mut weights = 0.0;
        let mut reasons = Vec::new();
        for a in attributes {
            let ag = attribute_agreement(a, evidence, facts);
            let w = attribute_weight(a);
            sum += w * ag.agreement;
            weights += w;
            reasons.push(ag.reason);
        }
        let base = if weights > 0.0 {
            sum / weights
        } else {
            CATEGORY_ONLY_SCORE
        };
        (base, reasons)
    };
    if !category_reason.is_empty() {
        reasons.push(category_reason);
    }
    ((base * factor).clamp(0.0, 1.0), reasons.join("; "))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::types::Fact;

    fn target() -> TargetFacts {
        TargetFacts::for_category("washing machine")
            .with(Fact::new(Attribute::Colour, "white"))
            .with(Fact::new(Attribute::Shape, "rectangular"))
            .with(Fact::new(Attribute::Room, "storage room"))
    }

    fn evidence(colour: &str, shape: &str, room: &str) -> TargetFacts {
        let mut e = TargetFacts::for_category("washing machine");
        for (a, v) in [
            (Attribute::Colour, colour),
            (Attribute::Shape, shape),
            (Attribute::Room, room),
        ] {
            if !v.is_empty() {
                e.insert(Fact::new(a, v));
            }
        }
        e
    }

    #[test]
    fn full_match_is_one_and_full_mismatch_is_zero() {
        assert_eq!(
            similarity(&evidence("white", "rectangular", "storage room"), &target()).0,
            1.0
        );
        assert_eq!(
            similarity(&evidence("black", "round", "kitchen"), &target()).0,
            0.0
        );
    }

    #[test]
    fn more_agreement_scores_higher() {
        let t = target();
        let one_wrong = similarity(&evidence("black", "rectangular", "storage room"), &t).0;
        let colour_only = similarity(&evidence("white", "", ""), &t).0;
        let nothing = similarity(&evidence("", "", ""), &t).0;
        let all = similarity(&evidence("white", "rectangular", "storage room"), &t).0;
        assert!(all > colour_only && colour_only > nothing);
        assert!((nothing - 0.5).abs() < 1e-6);
        assert!(
            (0.35..0.75).contains(&one_wrong),
            "one wrong colour is pending: {one_wrong}"
        );
    }

    #[test]
    fn exclusions_and_categories() {
        let t = TargetFacts::for_category("chair").with(Fact::not(Attribute::Colour, "red"));
        let red = TargetFacts::for_category("chair").with(Fact::new(Attribute::Colour, "red"));
        let blue = TargetFacts::for_category("chair").with(Fact::new(Attribute::Colour, "blue"));
        assert_eq!(similarity(&red, &t).0, 0.0);
        assert_eq!(similarity(&blue, &t).0, NOT_EXCLUDED_AGREEMENT);
        let stool = TargetFacts::for_category("stool");
        let bed = TargetFacts::for_category("bed");
        let only_cat = TargetFacts::for_category("chair");
        assert_eq!(similarity(&only_cat, &only_cat).0, CATEGORY_ONLY_SCORE);
        assert!(
            (similarity(&stool, &only_cat).0 - CATEGORY_ONLY_SCORE * LOOK_ALIKE_FACTOR).abs()
                < 1e-6
        );
        assert!(
            (similarity(&bed, &only_cat).0 - CATEGORY_ONLY_SCORE * OTHER_CATEGORY_FACTOR).abs()
                < 1e-6
        );
    }

    #[test]
    fn close_colours_score_partially() {
        let t = TargetFacts::default().with(Fact::new(Attribute::Colour, "blue"));
        let navy = TargetFacts::default().with(Fact::new(Attribute::Colour, "navy"));
        let (s, reason) = similarity(&navy, &t);
        assert!(s > 0.1 && s < 0.9, "{s}");
        assert!(reason.contains("close"));
        let red = TargetFacts::default().with(Fact::new(Attribute::Colour, "red"));
        assert!(similarity(&red, &t).0 < s);
        let cobalt = TargetFacts::default().with(Fact::new(Attribute::Colour, "cobalt"));
        assert!(similarity(&cobalt, &t).0 > s);
        // Multi-valued target colours take the best pair.
        let wg = TargetFacts::default()
            .with(Fact::new(Attribute::Colour, "white"))
            .with(Fact::new(Attribute::Colour, "grey"));
        let grey = TargetFacts::default().with(Fact::new(Attribute::Colour, "grey"));
        assert_eq!(similarity(&grey, &wg).0, 1.0);
    }
}
