//! The oracle's own phrasing tables: the words it uses for catalogue values.
//!
//! Written for the oracle alone (the agent side has its own, independently written lexicon):
//! each catalogue value, keyed by its catalogue name, maps to the words a person might use
//! for it: synonyms ("couch"), material names ("oak", "timber"). Colours are not here: the
//! oracle names an object's paint from a published survey of colour names
//! ([`super::colour_names`]), each table with its own naming habit. A value the table has no entry for (a catalogue value added
//! later) is spoken by its plain catalogue name. Two tables exist: [`Phrasing::Default`],
//! the benchmark's, and [`Phrasing::TestAlternate`], a second one with other synonyms and
//! sentence frames that tests use to check that the agent's parser is not tuned to the first.

use rand::Rng;
use serde::{Deserialize, Serialize};

use super::colour_names::NamingHabit;
use super::phrasing::pick;

/// Which phrasing table the oracle speaks with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Phrasing {
    /// The benchmark's table.
    #[default]
    Default,
    /// A second table with other synonyms and sentence frames, for tests only (checks that
    /// the agent's answer parser is not tuned to the default table).
    TestAlternate,
}

/// What kind of catalogue value a word names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ValueKind {
    /// A colour.
    Colour,
    /// A material, as an adjective ("wooden", "oak").
    Material,
    /// A surface pattern, as an adjective.
    Texture,
    /// A shape, as an adjective.
    Shape,
    /// A size class, as an adjective.
    Size,
    /// A room type, as a noun phrase.
    Room,
    /// An object category, as a noun phrase.
    Category,
}

impl ValueKind {
    /// The kinds that count as attributes in [`count_attribute_words`](super::count_attribute_words).
    pub const ATTRIBUTES: [ValueKind; 6] = [
        ValueKind::Colour,
        ValueKind::Material,
        ValueKind::Texture,
        ValueKind::Shape,
        ValueKind::Size,
        ValueKind::Room,
    ];
}

/// Catalogue name -> the words used for it.
type WordTable = &'static [(&'static str, &'static [&'static str])];

/// Sentence-frame family of a table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum FrameStyle {
    /// Plain, complete sentences.
    Plain,
    /// Chatty, fragmentary sentences.
    Chatty,
}

/// One phrasing table.
#[derive(Debug)]
pub(crate) struct WordTables {
    /// How colours are named (from the survey, [`super::colour_names`]).
    pub(crate) colour_habit: NamingHabit,
    materials: WordTable,
    textures: WordTable,
    shapes: WordTable,
    sizes: WordTable,
    rooms: WordTable,
    categories: WordTable,
    /// Sentences that carry no fact about the target.
    pub(crate) asides: &'static [&'static str],
    /// Frame family.
    pub(crate) style: FrameStyle,
}

impl WordTables {
    /// The table for `phrasing`.
    pub(crate) fn of(phrasing: Phrasing) -> &'static WordTables {
        match phrasing {
            Phrasing::Default => &DEFAULT_TABLES,
            Phrasing::TestAlternate => &ALTERNATE_TABLES,
        }
    }

    fn table(&self, kind: ValueKind) -> WordTable {
        match kind {
            ValueKind::Colour => &[],
            ValueKind::Material => self.materials,
            ValueKind::Texture => self.textures,
            ValueKind::Shape => self.shapes,
            ValueKind::Size => self.sizes,
            ValueKind::Room => self.rooms,
            ValueKind::Category => self.categories,
        }
    }

    /// The words for the catalogue value named `name` (empty when the table has none).
    pub(crate) fn words_for(&self, kind: ValueKind, name: &str) -> &'static [&'static str] {
        self.table(kind)
            .iter()
            .find(|(n, _)| *n == name)
            .map_or(&[], |(_, w)| *w)
    }

    /// A word for the catalogue value named `name`, chosen by `rng`; the plain name when the
    /// table has no entry for it.
    pub(crate) fn word<R: Rng>(&self, kind: ValueKind, name: &str, rng: &mut R) -> String {
        let words = self.words_for(kind, name);
        if words.is_empty() {
            name.to_string()
        } else {
            pick(rng, words).to_string()
        }
    }

    /// Every `(kind, catalogue name, word)` of the table.
    pub(crate) fn all_words(&self) -> Vec<(ValueKind, &'static str, &'static str)> {
        let kinds = [
            ValueKind::Colour,
            ValueKind::Material,
            ValueKind::Texture,
            ValueKind::Shape,
            ValueKind::Size,
            ValueKind::Room,
            ValueKind::Category,
        ];
        let mut out = Vec::new();
        for kind in kinds {
            for (name, words) in self.table(kind) {
                for w in *words {
                    out.push((kind, *name, *w));
                }
            }
        }
        out
    }
}

static DEFAULT_TABLES: WordTables = WordTables {
    colour_habit: NamingHabit::PLAIN,
    materials: &[
        (
            "wood",
            &["wooden", "oak", "timber", "walnut", "pine", "wood"],
        ),
        (
            "metal",
            &["metal", "steel", "metallic", "iron", "aluminium"],
        ),
        (
            "plastic",
            &["plastic", "moulded plastic", "acrylic", "resin"],
        ),
        (
            "fabric",
            &["fabric", "upholstered", "cloth", "linen", "velvet", "tweed"],
        ),
        (
            "leather",
            &["leather", "faux-leather", "leatherette", "hide"],
        ),
        (
            "glass",
            &["glass", "glass-topped", "frosted glass", "see-through"],
        ),
        ("ceramic", &["ceramic", "porcelain", "glazed", "stoneware"]),
        (
            "marble",
            &["marble", "marble-topped", "stone", "granite-like"],
        ),
        ("wicker", &["wicker", "rattan", "woven cane", "woven"]),
    ],
    textures: &[
        (
            "smooth",
            &["plain", "smooth", "sleek", "glossy", "matte", "solid"],
        ),
        ("striped", &["striped", "pinstriped", "stripy", "banded"]),
        (
            "checkered",
            &["checked", "plaid", "chequered", "gingham", "checkered"],
        ),
        (
            "wood grain",
            &["grainy", "wood-grain", "natural grain", "knotty"],
        ),
        ("dotted", &["spotted", "polka-dot", "dotted", "speckled"]),
    ],
    shapes: &[
        (
            "rectangular",
            &["rectangular", "oblong", "long, straight-edged", "boxy"],
        ),
        ("square", &["square", "squarish", "cube-like", "boxlike"]),
        ("round", &["round", "circular", "oval", "rounded"]),
        ("tall", &["tall", "high", "towering", "tall, narrow"]),
        ("low", &["low", "low-slung", "squat", "low-profile"]),
    ],
    sizes: &[
        ("small", &["small", "little", "compact", "tiny", "smallish"]),
        (
            "medium",
            &[
                "medium-sized",
                "mid-sized",
                "average-sized",
                "regular-sized",
                "midsize",
            ],
        ),
        ("large", &["large", "big", "oversized", "huge", "hefty"]),
    ],
    rooms: &[
        (
            "living room",
            &[
                "living room",
                "lounge",
                "sitting room",
                "family room",
                "lounge room",
            ],
        ),
        (
            "kitchen",
            &["kitchen", "cooking area", "galley", "kitchenette"],
        ),
        (
            "bedroom",
            &["bedroom", "guest room", "sleeping room", "spare room"],
        ),
        ("bathroom", &["bathroom", "washroom", "restroom", "bath"]),
        (
            "dining room",
            &[
                "dining room",
                "dining area",
                "eating area",
                "breakfast room",
            ],
        ),
        ("office", &["office", "study", "workroom", "library"]),
        ("hallway", &["hallway", "corridor", "hall", "passage"]),
        ("laundry room", &["laundry room", "utility room", "utility"]),
        (
            "storage room",
            &[
                "storage room",
                "storeroom",
                "box room",
                "junk room",
                "pantry",
            ],
        ),
    ],
    categories: &[
        ("sofa", &["sofa", "couch", "settee"]),
        ("tv", &["tv", "television", "telly"]),
        ("refrigerator", &["fridge", "refrigerator"]),
        ("armchair", &["armchair", "easy chair", "recliner"]),
        ("bookshelf", &["bookshelf", "bookcase", "shelving unit"]),
        (
            "nightstand",
            &["nightstand", "bedside table", "night table"],
        ),
        ("washing machine", &["washing machine", "washer"]),
        ("bathtub", &["bathtub", "tub", "bath tub"]),
        ("picture", &["picture", "painting", "framed print"]),
        ("plant", &["plant", "potted plant", "houseplant"]),
        ("lamp", &["lamp", "light"]),
        ("dresser", &["dresser", "chest of drawers"]),
        ("wardrobe", &["wardrobe", "closet"]),
        ("cabinet", &["cabinet", "cupboard"]),
        ("coffee table", &["coffee table", "low table"]),
        ("stool", &["stool", "bar stool"]),
    ],
    asides: &[
        "It was a gift, I think.",
        "It's been there for years.",
        "Someone moved it last week.",
        "The light in there is nice in the morning.",
        "I keep meaning to tidy around it.",
        "It's one of my favourites.",
    ],
    style: FrameStyle::Plain,
};

static ALTERNATE_TABLES: WordTables = WordTables {
    colour_habit: NamingHabit::SPECIFIC,
    materials: &[
        (
            "wood",
            &["hardwood", "teak", "beech", "birch", "wood-built"],
        ),
        (
            "metal",
            &[
                "stainless steel",
                "brushed aluminium",
                "cast iron",
                "wrought iron",
            ],
        ),
        ("plastic", &["vinyl", "polypropylene", "hard plastic"]),
        ("fabric", &["cotton", "wool", "textile", "chenille"]),
        ("leather", &["suede", "bonded leather", "nappa leather"]),
        ("glass", &["tempered glass", "clear glass", "smoked glass"]),
        ("ceramic", &["enamel", "earthenware", "china"]),
        ("marble", &["polished stone", "marbled", "travertine"]),
        ("wicker", &["cane", "seagrass", "woven rattan"]),
    ],
    textures: &[
        ("smooth", &["polished", "uniform", "unpatterned"]),
        ("striped", &["stripe-patterned", "with stripes", "lined"]),
        ("checkered", &["tartan", "checkerboard", "windowpane-check"]),
        ("wood grain", &["woodgrain", "wood grained", "grained"]),
        ("dotted", &["dotty", "spotty", "polka dot"]),
    ],
    shapes: &[
        (
            "rectangular",
            &["rectangle-shaped", "long and rectangular", "cuboid"],
        ),
        ("square", &["square-shaped", "squared", "cubic"]),
        ("round", &["circle-shaped", "curved", "cylindrical"]),
        ("tall", &["upright", "high and narrow", "tall and thin"]),
        ("low", &["low-lying", "low to the ground", "flat and low"]),
    ],
    sizes: &[
        ("small", &["petite", "mini", "pint-sized"]),
        ("medium", &["moderate", "standard sized", "normal-sized"]),
        ("large", &["massive", "giant", "sizeable", "roomy"]),
    ],
    rooms: &[
        ("living room", &["den", "living area", "front room"]),
        ("kitchen", &["kitchen space", "kitchen nook", "scullery"]),
        ("bedroom", &["bed room", "kids room", "bedchamber"]),
        ("bathroom", &["powder room", "ensuite", "bath room"]),
        ("dining room", &["dinette", "dining space"]),
        ("office", &["study room", "work room", "den office"]),
        ("hallway", &["entrance hall", "foyer", "passageway"]),
        ("laundry room", &["laundry area", "washing room"]),
        (
            "storage room",
            &["store room", "storage area", "closet room"],
        ),
    ],
    categories: &[
        ("sofa", &["couch", "loveseat"]),
        ("tv", &["television set", "flat screen"]),
        ("refrigerator", &["fridge freezer", "fridge"]),
        ("bookshelf", &["bookcase", "book shelves"]),
        ("nightstand", &["bedside table", "bedside cabinet"]),
        ("picture", &["painting", "artwork"]),
        ("plant", &["potted plant", "pot plant"]),
    ],
    asides: &[
        "My aunt bought it ages ago.",
        "We almost threw it out once.",
        "It gets dusty quickly.",
        "The kids love it.",
    ],
    style: FrameStyle::Chatty,
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalogue::{Category, Material, RoomType, Shape, SizeClass, Texture};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn every_catalogue_value_has_words_in_the_default_table() {
        let t = WordTables::of(Phrasing::Default);
        let check = |kind, name: &str| {
            assert!(!t.words_for(kind, name).is_empty(), "{kind:?} {name}");
        };
        Material::ALL
            .iter()
            .for_each(|c| check(ValueKind::Material, c.name()));
        Texture::ALL
            .iter()
            .for_each(|c| check(ValueKind::Texture, c.name()));
        Shape::ALL
            .iter()
            .for_each(|c| check(ValueKind::Shape, c.name()));
        SizeClass::ALL
            .iter()
            .for_each(|c| check(ValueKind::Size, c.name()));
        RoomType::ALL
            .iter()
            .for_each(|c| check(ValueKind::Room, c.name()));
        assert!(Category::ALL.len() > 3);
    }

    #[test]
    fn unknown_values_fall_back_to_their_name() {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let t = WordTables::of(Phrasing::TestAlternate);
        assert_eq!(t.word(ValueKind::Colour, "teal", &mut rng), "teal");
        assert_eq!(t.word(ValueKind::Category, "chair", &mut rng), "chair");
    }

    #[test]
    fn the_two_tables_share_no_attribute_word() {
        let a = WordTables::of(Phrasing::Default).all_words();
        let b = WordTables::of(Phrasing::TestAlternate).all_words();
        for (kind, _, w) in &b {
            if *kind == ValueKind::Category {
                continue;
            }
            assert!(!a.iter().any(|(_, _, x)| x == w), "{w} is in both tables");
        }
    }
}
