//! Target facts: what the dialogue has established about the goal instance.

use serde::{Deserialize, Serialize};

/// An attribute of an object instance that answers and descriptions talk about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Attribute {
    /// Colour ("white", "dark brown").
    Colour,
    /// Material ("wood", "leather").
    Material,
    /// Room the object is in ("kitchen").
    Room,
    /// Shape ("rectangular", "round").
    Shape,
    /// Size ("small", "large").
    Size,
    /// Surface texture or pattern ("striped", "wood grain").
    Texture,
    /// A nearby object ("near the window" gives "window").
    Nearby,
    /// Placement ("against the wall", "in the corner").
    Placement,
}

impl Attribute {
    /// Every attribute, in declaration order.
    pub const ALL: [Attribute; 8] = [
        Attribute::Colour,
        Attribute::Material,
        Attribute::Room,
        Attribute::Shape,
        Attribute::Size,
        Attribute::Texture,
        Attribute::Nearby,
        Attribute::Placement,
    ];

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Attribute::Colour => "colour",
            Attribute::Material => "material",
            Attribute::Room => "room",
            Attribute::Shape => "shape",
            Attribute::Size => "size",
            Attribute::Texture => "texture",
            Attribute::Nearby => "nearby",
            Attribute::Placement => "placement",
        }
    }

    /// Parses a name (also "color").
    pub fn from_name(text: &str) -> Option<Self> {
        let t = text.trim().to_ascii_lowercase();
        if t == "color" {
            return Some(Attribute::Colour);
        }
        Self::ALL.iter().copied().find(|a| a.name() == t)
    }
}

impl std::fmt::Display for Attribute {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One attribute-value statement, possibly negated ("not red").
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Fact {
    /// Which attribute.
    pub attribute: Attribute,
    /// Its value, lower-case canonical words ("dark brown", "storage room").
    pub value: String,
    /// Whether the statement is "the target is *not* this".
    #[serde(default)]
    pub negated: bool,
}

impl Fact {
    /// A positive fact.
    pub fn new(attribute: Attribute, value: impl Into<String>) -> Self {
        Self {
            attribute,
            value: value.into().trim().to_lowercase(),
            negated: false,
        }
    }

    /// A negated fact ("not red").
    pub fn not(attribute: Attribute, value: impl Into<String>) -> Self {
        Self {
            negated: true,
            ..Self::new(attribute, value)
        }
    }
}

/// The facts known about the target (or said about a candidate): attribute-value pairs plus
/// free text that did not fit an attribute.
///
/// Several values per attribute are allowed ("white-gray" is white and grey; several nearby
/// objects). Inserting a fact removes the same value with the opposite polarity, so the latest
/// statement wins.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TargetFacts {
    /// The object category, when known ("washing machine").
    #[serde(default)]
    pub category: Option<String>,
    /// The attribute statements, in insertion order, without duplicates.
    #[serde(default)]
    pub facts: Vec<Fact>,
    /// Free text that no attribute captured (a caption, a remark).
    #[serde(default)]
    pub notes: Vec<String>,
}

impl TargetFacts {
    /// Empty facts for a category.
    pub fn for_category(category: impl Into<String>) -> Self {
        Self {
            category: Some(category.into()),
            ..Self::default()
        }
    }

    /// Adds a fact (see the type's docs for duplicates and contradictions).
    pub fn insert(&mut self, fact: Fact) {
        self.facts
            .retain(|f| !(f.attribute == fact.attribute && f.value == fact.value));
        self.facts.push(fact);
    }

    /// Builder form of [`TargetFacts::insert`].
    pub fn with(mut self, fact: Fact) -> Self {
        self.insert(fact);
        self
    }

    /// Adds a free-text note (ignored if empty or already present).
    pub fn add_note(&mut self, note: impl Into<String>) {
        let note = note.into().trim().to_string();
        if !note.is_empty() && !self.notes.contains(&note) {
            self.notes.push(note);
        }
    }

    /// Positive values of an attribute.
    pub fn values(&self, attribute: Attribute) -> impl Iterator<Item = &str> + '_ {
        self.facts
            .iter()
            .filter(move |f| f.attribute == attribute && !f.negated)
            .map(|f| f.value.as_str())
    }

    /// Negated values of an attribute ("not red" gives "red").
    pub fn negated_values(&self, attribute: Attribute) -> impl Iterator<Item = &str> + '_ {
        self.facts
            .iter()
            .filter(move |f| f.attribute == attribute && f.negated)
            .map(|f| f.value.as_str())
    }

    /// Whether any statement (positive or negated) is known about the attribute.
    pub fn knows(&self, attribute: Attribute) -> bool {
        self.facts.iter().any(|f| f.attribute == attribute)
    }

    /// Attributes with at least one statement, sorted, without duplicates.
    pub fn known_attributes(&self) -> Vec<Attribute> {
        let mut attrs: Vec<Attribute> = self.facts.iter().map(|f| f.attribute).collect();
        attrs.sort_unstable();
        attrs.dedup();
        attrs
    }

    /// Whether there are no facts and no notes (the category does not count).
    pub fn is_empty(&self) -> bool {
        self.facts.is_empty() && self.notes.is_empty()
    }

    /// Adds everything from `other`; its category fills ours only if ours is unknown.
    pub fn merge(&mut self, other: &TargetFacts) {
        if self.category.is_none() {
            self.category.clone_from(&other.category);
        }
        for fact in &other.facts {
            self.insert(fact.clone());
        }
        for note in &other.notes {
            self.add_note(note.clone());
        }
    }

    /// A compact one-line rendering for prompts and logs, e.g.
    /// `category: chair; colour: red; colour: not blue; room: kitchen`.
    pub fn to_line(&self) -> String {
        let mut parts = Vec::new();
        if let Some(c) = &self.category {
            parts.push(format!("category: {c}"));
        }
        for f in &self.facts {
            let not = if f.negated { "not " } else { "" };
            parts.push(format!("{}: {not}{}", f.attribute, f.value));
        }
        for n in &self.notes {
            parts.push(format!("note: {n}"));
        }
        parts.join("; ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn insert_dedupes_and_latest_polarity_wins() {
        let mut f = TargetFacts::for_category("chair");
        f.insert(Fact::new(Attribute::Colour, "Red"));
        f.insert(Fact::new(Attribute::Colour, "red"));
        assert_eq!(f.values(Attribute::Colour).collect::<Vec<_>>(), vec!["red"]);
        f.insert(Fact::not(Attribute::Colour, "red"));
        assert_eq!(f.values(Attribute::Colour).count(), 0);
        assert_eq!(
            f.negated_values(Attribute::Colour).collect::<Vec<_>>(),
            vec!["red"]
        );
        assert!(f.knows(Attribute::Colour));
        assert!(!f.knows(Attribute::Room));
    }

    #[test]
    fn merge_and_json_round_trip() {
        let mut a = TargetFacts::default().with(Fact::new(Attribute::Room, "kitchen"));
        let b = TargetFacts::for_category("sofa")
            .with(Fact::new(Attribute::Colour, "grey"))
            .with(Fact::new(Attribute::Room, "kitchen"));
        a.merge(&b);
        assert_eq!(a.category.as_deref(), Some("sofa"));
        assert_eq!(a.facts.len(), 2);
        assert_eq!(
            a.known_attributes(),
            vec![Attribute::Colour, Attribute::Room]
        );
        let json = serde_json::to_string(&a).unwrap();
        assert_eq!(serde_json::from_str::<TargetFacts>(&json).unwrap(), a);
        let minimal: TargetFacts =
            serde_json::from_str(r#"{"facts":[{"attribute":"colour","value":"red"}]}"#).unwrap();
        assert_eq!(minimal.values(Attribute::Colour).next(), Some("red"));
    }

    #[test]
    fn to_line_lists_negations() {
        let f = TargetFacts::for_category("tv").with(Fact::not(Attribute::Colour, "black"));
        assert_eq!(f.to_line(), "category: tv; colour: not black");
        assert_eq!(Attribute::from_name("Color"), Some(Attribute::Colour));
    }
}
