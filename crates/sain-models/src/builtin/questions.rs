//! Phrasing questions of each kind, with several equivalent wordings.

use sain_types::QuestionKind;

use crate::types::{Attribute, TargetFacts};

/// Order in which information questions ask about missing attributes.
pub const INFORMATION_PRIORITY: [Attribute; 8] = [
    Attribute::Room,
    Attribute::Colour,
    Attribute::Material,
    Attribute::Shape,
    Attribute::Nearby,
    Attribute::Size,
    Attribute::Texture,
    Attribute::Placement,
];

/// The attribute an information question should ask about: `focus` if given, else the first
/// unknown attribute in [`INFORMATION_PRIORITY`]; `None` when nothing is known yet (ask for a
/// general description) or everything is.
pub fn next_attribute(facts: &TargetFacts, focus: Option<Attribute>) -> Option<Attribute> {
    if focus.is_some() {
        return focus;
    }
    if facts.facts.is_empty() {
        return None;
    }
    INFORMATION_PRIORITY
        .iter()
        .copied()
        .find(|a| !facts.knows(*a))
}

fn pick<'a>(options: &[&'a str], variant: u32) -> &'a str {
    let n = options.len().max(1);
    options.get(variant as usize % n).copied().unwrap_or("")
}

/// Phrases a question about `category`; `variant` picks among equivalent wordings.
pub fn phrase(
    kind: QuestionKind,
    category: &str,
    facts: &TargetFacts,
    focus: Option<Attribute>,
    variant: u32,
) -> String {
    let template = match kind {
        QuestionKind::Information => match next_attribute(facts, focus) {
            None if facts.facts.is_empty() => pick(
                &[
                    "What does the {c} look like?",
                    "Could you describe the {c} you want me to find?",
                    "Can you tell me what the {c} looks like and where it is?",
                    "How would you describe the {c}?",
                ],
                variant,
            ),
            None => pick(
                &[
                    "Is there anything else that sets the {c} apart from the others?",
                    "What else can you tell me about the {c}?",
                ],
                variant,
            ),
            Some(Attribute::Room) => pick(
                &[
                    "Which room is the {c} in?",
                    "In what room can I find the {c}?",
                    "What room should I look in for the {c}?",
                ],
                variant,
            ),
            Some(Attribute::Colour) => pick(
                &[
                    "What colour is the {c}?",
                    "What is the colour of the {c}?",
                    "Which colour does the {c} have?",
                ],
                variant,
            ),
            Some(Attribute::Material) => pick(
                &[
                    "What is the {c} made of?",
                    "What material is the {c}?",
                    "Which material is the {c} made from?",
                ],
                variant,
            ),
            Some(Attribute::Shape) => pick(
                &["What shape is the {c}?", "What is the shape of the {c}?"],
                variant,
            ),
            Some(Attribute::Size) => pick(
                &["How big is the {c}?", "Is the {c} small or large?"],
                variant,
            ),
            Some(Attribute::Texture) => pick(
                &[
                    "What texture or pattern does the {c} have?",
                    "Does the {c} have a pattern?",
                ],
                variant,
            ),
            Some(Attribute::Nearby) => pick(
                &[
                    "What objects are near the {c}?",
                    "What is next to the {c}?",
                    "What is the {c} close to?",
                ],
                variant,
            ),
            Some(Attribute::Placement) => pick(
                &[
                    "Where exactly is the {c} placed in the room?",
                    "Is the {c} against a wall, in a corner or in the middle of the room?",
                ],
                variant,
            ),
        },
        QuestionKind::Route => pick(
            &[
                "Which way should I go to find the {c}?",
                "What is the right path next to reach the {c}?",
                "Where should I head from here to get to the {c}?",
                "Can you tell me which direction the {c} is from here?",
            ],
            variant,
        ),
        QuestionKind::Disambiguation => pick(
            &[
                "Is this the {c} you are looking for?",
                "Is the {c} in front of me the one you mean?",
                "Is this {c} the target?",
                "Am I looking at the right {c}?",
            ],
            variant,
        ),
    };
    template.replace("{c}", category.trim())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::types::Fact;

    #[test]
    fn information_asks_about_what_is_missing() {
        let none = TargetFacts::for_category("chair");
        assert!(phrase(QuestionKind::Information, "chair", &none, None, 0).contains("look like"));
        let room_known = none.clone().with(Fact::new(Attribute::Room, "kitchen"));
        assert_eq!(next_attribute(&room_known, None), Some(Attribute::Colour));
        assert!(
            phrase(QuestionKind::Information, "chair", &room_known, None, 0).contains("colour")
        );
        assert!(phrase(
            QuestionKind::Information,
            "chair",
            &room_known,
            Some(Attribute::Material),
            1
        )
        .contains("material"));
    }

    #[test]
    fn variants_differ_and_wrap() {
        let f = TargetFacts::default();
        let a = phrase(QuestionKind::Route, "sofa", &f, None, 0);
        let b = phrase(QuestionKind::Route, "sofa", &f, None, 1);
        assert_ne!(a, b);
        assert_eq!(a, phrase(QuestionKind::Route, "sofa", &f, None, 4));
        for kind in QuestionKind::ALL {
            for v in 0..5 {
                let q = phrase(kind, "sofa", &f, None, v);
                assert!(q.contains("sofa") && q.ends_with('?'), "{q}");
            }
        }
    }
}
