//! Sorting a free-form question into information, route or disambiguation.
//!
//! The public oracle asks an LLM to do this; ours uses word patterns, checked in this order:
//! 1. route nouns ("which way", "the right path", "what direction") -> route, so that
//!    "Is this the right way?" is a route question and not a disambiguation one;
//! 2. strong disambiguation forms ("is this the chair you want?", "this one?", "am I looking
//!    at it?", "have I found it?") -> disambiguation;
//! 3. the agent asking where to move ("where should I go", "how do I get there", "should I
//!    turn left", "am I close") -> route;
//! 4. a pointer to what the agent sees ("in front of me", "I see", "over here") together with
//!    an identity word ("it", "one", "target", "you want", "correct") -> disambiguation;
//! 5. everything else -> information ("what colour is it", "where is it", "describe it").

use sain_types::QuestionKind;

use super::text::{contains_any, starts_with, tokens, without_leading_fillers};

/// Route questions recognised by a route noun; checked before disambiguation.
const ROUTE_NOUN_PATTERNS: &[&str] = &[
    "which|what way|path|route|direction|directions|corridor",
    "right|correct|wrong|best|shortest|quickest|fastest|good way|path|route|direction",
    "this|that way|path|route|direction",
    "the way to|there|out|forward",
    "in which direction",
    "directions",
    "path next",
    "route next",
    "next path|route|direction|move|step|turn",
];

/// Route questions recognised by the agent asking how to move.
const ROUTE_MOVE_PATTERNS: &[&str] = &[
    "where should|do|can|shall|must|would|could|will i|we",
    "where am i|we supposed|going",
    "where to",
    "where next",
    "where now",
    "where else",
    "how do|can|should|would|could|shall i|we get|reach|go|find|navigate|proceed|continue",
    "how to get|reach|go|find|navigate",
    "how far",
    "how close",
    "should|shall|must|can|do i|we go|turn|head|move|walk|continue|keep|enter|take|proceed|follow|explore|search|leave|exit|step|back|return|cross",
    "turn left|right|around|back",
    "go|head|move|walk|keep|continue left|right|straight|forward|back|backwards|ahead|on|going",
    "left or right",
    "forward or back|backward|backwards",
    "next step",
    "go next",
    "guide|lead|take|direct|navigate me",
    "show|tell me the way",
    "get there",
    "get to it|the|there",
    "am|are i|we close|closer|near|nearer|far|getting|going|heading|lost|on|there",
    "am|are i|we in the right",
    "is it far",
    "far away",
    "far from here",
    "from here",
    "close to me",
    "near me",
    "to|on my left|right",
    "is|are it|target|they|goal far|nearby",
    "what should|do|shall i|we do",
    "where is the door|exit|doorway",
    "which room should|do|must",
];

/// Strong disambiguation forms anchored at the start of the question (after fillers).
const DISAMBIGUATION_START_PATTERNS: &[&str] = &[
    "this|that one",
    "this|that|these|those is|are it|the|your|my|one|them",
    "is|was it this|that|these|those|here",
    "is|was it the one|same|right|correct|target",
    "is|was it the * you|i want|mean|meant|wanted|need|described|seek",
    "is|was it the * * you|i want|mean|meant|wanted|need|described|seek",
    "am i looking|facing|seeing|viewing|staring|watching|at",
    "have|did|has i|we found|find|reached|reach|located|locate|spotted|spot|got|get",
    "do|can|did i|we see it|the|your",
    "found it",
];

/// Strong disambiguation phrases anywhere in the question.
const DISAMBIGUATION_ANYWHERE_PATTERNS: &[&str] = &[
    "this|that one",
    "is this|that it",
    "i found|see|spotted|located|reached it",
    "i think this|that|it is|could|might",
    "mean|want|wanted|meant|seek|seeking|need this|that|these|those|it|them",
    "looking|searching for this|that|these|those",
    "talking|thinking about|of this|that|these|those",
    "am i looking at",
];

/// After "is this" / "is that", words that make it an attribute question about the target
/// rather than "is this [the one]?" (e.g. "is that in the kitchen", "is that red").
const NOT_IDENTITY_AFTER_DEICTIC: &[&str] = &[
    "in", "on", "at", "near", "next", "close", "by", "beside", "made", "under", "behind", "inside",
    "against", "room", "far", "how", "what", "where", "why", "when",
];

/// Words that keep "is this <noun> <attribute> ..." an identity question.
const IDENTITY_AFTER_DEICTIC: &[&str] = &[
    "the",
    "one",
    "it",
    "target",
    "goal",
    "want",
    "wanted",
    "mean",
    "meant",
    "correct",
    "right",
    "same",
    "yours",
    "your",
    "looking",
    "searching",
];

/// Pointers to what the agent currently sees.
const DEICTIC_PATTERNS: &[&str] = &[
    "in front of me|us",
    "ahead of me|us",
    "before me",
    "i|we see|spot|spotted|detected|noticed|found|observe|observed",
    "i|we can see",
    "i|we am|are looking|staring at",
    "i|we am|are facing|seeing|watching|viewing",
    "right|over here|there",
    "in my|our view",
    "in view",
    "visible",
    "next to me",
    "here",
];

/// Nouns after "this" that name a place rather than a sighting ("is the target in this room").
const PLACE_NOUNS: &[&str] = &[
    "room",
    "house",
    "floor",
    "area",
    "side",
    "way",
    "direction",
    "corner",
    "hallway",
    "part",
    "level",
    "space",
    "place",
    "apartment",
    "flat",
    "home",
];

/// Words that ask whether something is the target itself.
const IDENTITY_PATTERNS: &[&str] = &[
    "it",
    "one",
    "target",
    "goal",
    "want",
    "wanted",
    "mean",
    "meant",
    "correct",
    "same",
    "yours",
    "your",
    "looking for",
    "searching for",
    "thinking",
    "talking",
    "described",
    "asked",
    "right",
];

/// Sorts a free-form question into the three kinds of the IIGN oracle.
///
/// ```
/// use sain_sim::oracle::classify_question;
/// use sain_types::QuestionKind;
/// assert_eq!(classify_question("Is this the table you want?"), QuestionKind::Disambiguation);
/// assert_eq!(classify_question("What is the right path next?"), QuestionKind::Route);
/// assert_eq!(classify_question("What colour is it?"), QuestionKind::Information);
/// ```
pub fn classify_question(question: &str) -> QuestionKind {
    let all = tokens(question);
    let words = without_leading_fillers(&all);
    if contains_any(words, ROUTE_NOUN_PATTERNS) {
        return QuestionKind::Route;
    }
    if is_strong_disambiguation(words) {
        return QuestionKind::Disambiguation;
    }
    if contains_any(words, ROUTE_MOVE_PATTERNS) || asks_if_close(words) {
        return QuestionKind::Route;
    }
    if points_at_a_sighting(words) && contains_any(words, IDENTITY_PATTERNS) {
        return QuestionKind::Disambiguation;
    }
    QuestionKind::Information
}

/// "Is it close?", "Is the target nearby?": a yes/no question ending in a nearness word (but
/// not "Is it close to the window?", which asks about the target's surroundings).
fn asks_if_close(words: &[String]) -> bool {
    starts_with(words, "is|are|am")
        && words
            .last()
            .is_some_and(|w| matches!(w.as_str(), "close" | "near" | "nearby" | "far" | "around"))
}

/// Whether the question points at something the agent sees ("the chair in front of me", "this
/// sofa", "over here"). A bare "that" is not enough: it is too often a relative pronoun ("the
/// chair that you want").
fn points_at_a_sighting(words: &[String]) -> bool {
    if contains_any(words, DEICTIC_PATTERNS) {
        return true;
    }
    words.iter().enumerate().any(|(k, w)| {
        matches!(w.as_str(), "this" | "these" | "those")
            && !words
                .get(k + 1)
                .is_some_and(|next| PLACE_NOUNS.contains(&next.as_str()))
    })
}

/// Whether the words form an unmistakable "is this the one?" question.
fn is_strong_disambiguation(words: &[String]) -> bool {
    if words.is_empty() {
        return false;
    }
    if words.len() <= 2 && starts_with(words, "this|that|here|these|those") {
        return true;
    }
    if DISAMBIGUATION_START_PATTERNS
        .iter()
        .any(|p| starts_with(words, p))
    {
        return true;
    }
    if contains_any(words, DISAMBIGUATION_ANYWHERE_PATTERNS) {
        return true;
    }
    // "Is this the chair?", "Could that be your lamp?", "Is this it?" but not "Is that red?".
    let deictic_question = starts_with(
        words,
        "is|was|could|can|would|might|may|isn|does this|that|these|those",
    ) || starts_with(words, "are these|those");
    if deictic_question {
        let rest = words.get(2..).unwrap_or(&[]);
        return match rest.first() {
            None => true,
            Some(next) if NOT_IDENTITY_AFTER_DEICTIC.contains(&next.as_str()) => false,
            Some(next) if is_attribute_word(next) => false,
            // "Is this chair red?" checks an attribute of the sighting; "Is this red chair the
            // one?" asks about identity.
            Some(_) => {
                !rest.iter().any(|w| is_attribute_word(w))
                    || contains_any(rest, IDENTITY_AFTER_DEICTIC)
            }
        };
    }
    false
}

/// Whether a word names an attribute value ("red", "wooden", "round", "big").
fn is_attribute_word(word: &str) -> bool {
    use crate::catalogue::{Colour, Material, Shape, SizeClass, Texture};
    const EXTRA: &[&str] = &[
        "wooden",
        "metallic",
        "big",
        "huge",
        "tiny",
        "little",
        "circular",
        "striped",
        "colourful",
        "dark",
        "light",
        "bright",
        "soft",
        "old",
        "new",
        "open",
        "closed",
    ];
    EXTRA.contains(&word)
        || Colour::ALL.iter().any(|c| c.name() == word)
        || Material::ALL.iter().any(|m| m.name() == word)
        || Shape::ALL.iter().any(|s| s.name() == word)
        || SizeClass::ALL.iter().any(|s| s.name() == word)
        || Texture::ALL.iter().any(|t| t.name() == word)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(kind: QuestionKind, questions: &[&str]) {
        let wrong: Vec<(&str, QuestionKind)> = questions
            .iter()
            .map(|q| (*q, classify_question(q)))
            .filter(|(_, got)| *got != kind)
            .collect();
        assert!(wrong.is_empty(), "expected {kind:?}, got {wrong:?}");
    }

    #[test]
    fn paper_examples() {
        check(
            QuestionKind::Information,
            &["What does the washing machine look like?"],
        );
        check(
            QuestionKind::Route,
            &["What is the right path next?", "Where should I go next?"],
        );
        check(
            QuestionKind::Disambiguation,
            &["Is this the table you want?"],
        );
    }

    #[test]
    fn disambiguation_paraphrases() {
        check(
            QuestionKind::Disambiguation,
            &[
                "Is this the chair you want?",
                "Is that the chair you want?",
                "Is it the chair you want?",
                "is this the one?",
                "Is this it?",
                "Is that it?",
                "Am I looking at it?",
                "am i looking at the right sofa",
                "Is the chair in front of me the target?",
                "this one?",
                "This one",
                "That one?",
                "Is this one correct?",
                "Could this be the lamp you mean?",
                "Is that your bed?",
                "Is this the correct table?",
                "Have I found it?",
                "Did I find the target?",
                "I think I found it, is that right?",
                "Is the sofa I see the one you mean?",
                "Is the red chair I'm looking at the right one?",
                "Do you mean this chair?",
                "ok, is this the one you want?",
                "Is it this one?",
                "Are these the ones?",
                "Is the object ahead of me the target?",
                "Is the cabinet over here the correct one?",
                "Is this your refrigerator?",
                "That's it?",
                "This is the one, right?",
                "Is it here?",
                "Is this the same chair you described?",
                "Have I reached the target?",
                "Can I see it?",
                "Is this what you are looking for?",
                "What about this chair, is it correct?",
                "I see a red chair, is it the target?",
                "Is this red chair the one?",
                "Is this wooden table the right one?",
                "Is the one I'm looking at the target?",
            ],
        );
    }

    #[test]
    fn route_paraphrases() {
        check(
            QuestionKind::Route,
            &[
                "Where should I go?",
                "Where do I go now?",
                "which way?",
                "Which way should I head?",
                "What is the right path next?",
                "How do I get there?",
                "How can I reach it?",
                "Which direction?",
                "In which direction is the chair?",
                "Should I turn left?",
                "Should I go right or left?",
                "left or right?",
                "Is this the right way?",
                "Am I going the right way?",
                "Which room should I go to?",
                "How far is it?",
                "Am I close?",
                "Am I getting closer?",
                "Where to next?",
                "Can you guide me there?",
                "Tell me the way to the sofa.",
                "Should I keep going straight?",
                "What is the next step?",
                "Give me directions please",
                "What path should I take?",
                "Should I enter the kitchen?",
                "Is it far from here?",
                "Where can I find the toilet?",
                "how to get to the bed",
                "Which way is the bathroom?",
                "Should I turn around?",
                "Is it on my left or right?",
                "Is the target nearby?",
                "What should I do next?",
                "Any advice on where to look?",
                "Which way is it from here?",
            ],
        );
    }

    #[test]
    fn information_paraphrases() {
        check(
            QuestionKind::Information,
            &[
                "What does it look like?",
                "What colour is it?",
                "What color is the chair?",
                "Which room is it in?",
                "Describe the target.",
                "What is near it?",
                "What is it made of?",
                "Is it red?",
                "Is it in the kitchen?",
                "Is it in this room?",
                "Where is the chair?",
                "Where is it?",
                "Is the chair you want in the kitchen?",
                "What shape is the table?",
                "How big is it?",
                "Is it next to the sofa?",
                "Tell me more about the lamp.",
                "What material is the bed made of?",
                "Does it have stripes?",
                "Is that wooden?",
                "Is that in the bedroom?",
                "What is next to the target?",
                "Which room is the target in?",
                "How many legs does it have?",
                "Any other details?",
                "",
                "?",
                "What is the texture of the sofa?",
                "Can you describe it?",
                "Is it close to the window?",
                "What is the colour of the chair that you want?",
                "Is the target in this room?",
                "What does the chair you're looking for look like?",
                "What is in front of it?",
                "What colour is the bed I'm looking for?",
                "Is this chair red?",
                "Can you tell me what the target looks like?",
                "Where might it be?",
                "Could you describe the target's appearance?",
            ],
        );
    }
}
