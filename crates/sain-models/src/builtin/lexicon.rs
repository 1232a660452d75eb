//! The built-in language backend's own vocabulary: tokenising, synonyms, numbers.
//!
//! Written for this backend, independently of the world generator's tables: it knows the words
//! people use for household objects, rooms and attributes, and maps each synonym to one
//! canonical value ("couch" -> "sofa", "gray" -> "grey", "fridge" -> "refrigerator").

use std::collections::HashMap;

use crate::builtin::colour_terms;
use crate::types::Attribute;

/// What a lexicon term names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum TermKind {
    /// An object category ("sofa").
    Category,
    /// An attribute value ("dark brown" is a colour).
    Attribute(Attribute),
}

/// A table of canonical values with their synonyms.
type SynonymTable = &'static [(&'static str, &'static [&'static str])];

/// Canonical material -> synonyms.
const MATERIALS: &[(&str, &[&str])] = &[
    (
        "wood",
        &[
            "wood", "wooden", "timber", "oak", "pine", "walnut", "hardwood", "plywood", "teak",
            "birch",
        ],
    ),
    (
        "metal",
        &[
            "metal",
            "metallic",
            "steel",
            "stainless steel",
            "iron",
            "aluminium",
            "aluminum",
            "brass",
            "wrought iron",
        ],
    ),
    ("plastic", &["plastic", "acrylic", "vinyl", "polypropylene"]),
    (
        "fabric",
        &[
            "fabric",
            "cloth",
            "upholstered",
            "textile",
            "cotton",
            "linen",
            "velvet",
            "wool",
            "woolen",
            "woollen",
            "fabric covered",
        ],
    ),
    (
        "leather",
        &[
            "leather",
            "leathery",
            "faux leather",
            "suede",
            "leatherette",
        ],
    ),
    (
        "glass",
        &["glass", "glassy", "glass topped", "tempered glass"],
    ),
    (
        "ceramic",
        &["ceramic", "porcelain", "enamel", "enamelled", "enameled"],
    ),
    ("marble", &["marble", "stone", "granite", "marbled"]),
    ("wicker", &["wicker", "rattan", "cane", "woven"]),
];

/// Canonical texture -> synonyms.
const TEXTURES: &[(&str, &[&str])] = &[
    (
        "smooth",
        &[
            "smooth",
            "plain",
            "glossy",
            "polished",
            "sleek",
            "matte",
            "solid colored",
            "solid coloured",
        ],
    ),
    (
        "striped",
        &["striped", "stripe", "stripy", "pinstriped", "lined pattern"],
    ),
    (
        "checkered",
        &[
            "checkered",
            "chequered",
            "checked",
            "plaid",
            "checkerboard",
            "gingham",
            "tartan",
        ],
    ),
    (
        "wood grain",
        &[
            "wood grain",
            "woodgrain",
            "grained",
            "grainy",
            "wood grained",
        ],
    ),
    (
        "dotted",
        &[
            "dotted",
            "polka dot",
            "spotted",
            "dot",
            "speckled",
            "spotty",
        ],
    ),
];

/// Canonical shape -> synonyms.
const SHAPES: &[(&str, &[&str])] = &[
    (
        "rectangular",
        &[
            "rectangular",
            "rectangle",
            "oblong",
            "boxy",
            "box shaped",
            "cuboid",
        ],
    ),
    (
        "square",
        &["square", "squared", "square shaped", "cube", "cubic"],
    ),
    (
        "round",
        &[
            "round",
            "circular",
            "rounded",
            "oval",
            "curved",
            "round shaped",
            "cylindrical",
        ],
    ),
    (
        "tall",
        &["tall", "high", "upright", "towering", "tall and narrow"],
    ),
    (
        "low",
        &["low", "low profile", "low slung", "squat", "low lying"],
    ),
];

/// Canonical size -> synonyms.
const SIZES: &[(&str, &[&str])] = &[
    (
        "small",
        &[
            "small",
            "little",
            "tiny",
            "compact",
            "mini",
            "petite",
            "small sized",
        ],
    ),
    (
        "medium",
        &[
            "medium",
            "medium sized",
            "mid sized",
            "average sized",
            "moderate",
            "regular sized",
            "standard sized",
        ],
    ),
    (
        "large",
        &[
            "large",
            "big",
            "huge",
            "oversized",
            "spacious",
            "massive",
            "giant",
            "large sized",
            "sizable",
            "sizeable",
        ],
    ),
];

/// Canonical room -> synonyms.
const ROOMS: &[(&str, &[&str])] = &[
    (
        "living room",
        &[
            "living room",
            "lounge",
            "sitting room",
            "family room",
            "living area",
            "den",
            "livingroom",
        ],
    ),
    ("kitchen", &["kitchen", "kitchenette", "cooking area"]),
    (
        "bedroom",
        &[
            "bedroom",
            "master bedroom",
            "guest bedroom",
            "guest room",
            "bed room",
            "kids room",
            "sleeping room",
            "nursery",
        ],
    ),
    (
        "bathroom",
        &[
            "bathroom",
            "restroom",
            "washroom",
            "bath room",
            "powder room",
            "ensuite",
            "toilet room",
            "wc room",
        ],
    ),
    (
        "dining room",
        &["dining room", "dining area", "dinning room", "eating area"],
    ),
    (
        "office",
        &[
            "office",
            "study",
            "home office",
            "workroom",
            "study room",
            "work room",
        ],
    ),
    (
        "hallway",
        &[
            "hallway",
            "corridor",
            "hall",
            "entryway",
            "entrance hall",
            "foyer",
            "passage",
            "passageway",
            "entrance",
        ],
    ),
    (
        "laundry room",
        &[
            "laundry room",
            "laundry",
            "utility room",
            "laundry area",
            "washing room",
        ],
    ),
    (
        "storage room",
        &[
            "storage room",
            "storage",
            "storeroom",
            "store room",
            "closet",
            "box room",
            "storage area",
            "junk room",
        ],
    ),
];

/// Canonical category -> synonyms. Includes objects that only appear as landmarks.
const CATEGORIES: &[(&str, &[&str])] = &[
    (
        "chair",
        &[
            "chair",
            "dining chair",
            "office chair",
            "desk chair",
            "kitchen chair",
            "side chair",
        ],
    ),
    (
        "armchair",
        &[
            "armchair",
            "arm chair",
            "recliner",
            "lounge chair",
            "easy chair",
            "accent chair",
            "club chair",
        ],
    ),
    (
        "stool",
        &[
            "stool",
            "bar stool",
            "barstool",
            "footstool",
            "foot stool",
            "ottoman",
            "counter stool",
        ],
    ),
    (
        "table",
        &[
            "table",
            "dining table",
            "side table",
            "kitchen table",
            "end table",
            "console table",
        ],
    ),
    (
        "coffee table",
        &["coffee table", "cocktail table", "tea table", "low table"],
    ),
    (
        "desk",
        &[
            "desk",
            "writing desk",
            "work desk",
            "computer desk",
            "workstation",
            "study desk",
        ],
    ),
    (
        "cabinet",
        &[
            "cabinet",
            "cupboard",
            "kitchen cabinet",
            "storage cabinet",
            "sideboard",
            "credenza",
            "filing cabinet",
        ],
    ),
    (
        "dresser",
        &[
            "dresser",
            "chest of drawers",
            "chest",
            "bureau",
            "drawer unit",
            "drawers",
        ],
    ),
    (
        "nightstand",
        &[
            "nightstand",
            "night stand",
            "bedside table",
            "night table",
            "bedside cabinet",
            "bedside",
        ],
    ),
    (
        "wardrobe",
        &["wardrobe", "armoire", "clothes closet", "closet unit"],
    ),
    (
        "bookshelf",
        &[
            "bookshelf",
            "bookcase",
            "book shelf",
            "shelf",
            "shelving unit",
            "shelves",
            "book case",
        ],
    ),
    (
        "bed",
        &[
            "bed",
            "double bed",
            "single bed",
            "queen bed",
            "king bed",
            "bunk bed",
        ],
    ),
    (
        "sofa",
        &[
            "sofa",
            "couch",
            "settee",
            "loveseat",
            "love seat",
            "sectional",
            "divan",
        ],
    ),
    ("toilet", &["toilet", "wc", "commode", "lavatory"]),
    (
        "sink",
        &["sink", "basin", "washbasin", "wash basin", "vanity sink"],
    ),
    ("bathtub", &["bathtub", "bath tub", "tub", "bath"]),
    (
        "refrigerator",
        &[
            "refrigerator",
            "fridge",
            "freezer",
            "icebox",
            "fridge freezer",
        ],
    ),
    ("oven", &["oven", "stove", "cooker", "range", "stovetop"]),
    (
        "washing machine",
        &[
            "washing machine",
            "washer",
            "laundry machine",
            "washer dryer",
            "clothes washer",
        ],
    ),
    (
        "tv",
        &[
            "tv",
            "television",
            "tv set",
            "telly",
            "flat screen",
            "flatscreen",
            "tv screen",
            "television set",
        ],
    ),
    (
        "plant",
        &[
            "plant",
            "potted plant",
            "houseplant",
            "house plant",
            "flower pot",
            "flowers",
            "flower",
            "pot plant",
        ],
    ),
    (
        "picture",
        &[
            "picture",
            "painting",
            "photo",
            "photograph",
            "artwork",
            "poster",
            "framed picture",
            "wall art",
            "canvas",
        ],
    ),
    ("mirror", &["mirror", "looking glass", "wall mirror"]),
    (
        "lamp",
        &[
            "lamp",
            "floor lamp",
            "table lamp",
            "desk lamp",
            "standing lamp",
            "reading lamp",
        ],
    ),
    ("window", &["window", "windows", "windowsill"]),
    ("door", &["door", "doorway", "door frame"]),
    ("rug", &["rug", "carpet", "mat"]),
    (
        "counter",
        &[
            "counter",
            "countertop",
            "kitchen counter",
            "worktop",
            "kitchen island",
            "island",
        ],
    ),
    (
        "fireplace",
        &["fireplace", "hearth", "mantel", "mantelpiece"],
    ),
    ("curtain", &["curtain", "curtains", "drapes", "blinds"]),
];

/// Canonical placement -> phrases (articles are dropped before matching).
const PLACEMENTS: &[(&str, &[&str])] = &[
    (
        "against the wall",
        &[
            "against wall",
            "along wall",
            "by wall",
            "next to wall",
            "beside wall",
            "near wall",
            "up against wall",
            "flush with wall",
            "against north wall",
            "against south wall",
            "against east wall",
            "against west wall",
            "against back wall",
            "against far wall",
            "against side wall",
            "along north wall",
            "along south wall",
            "along east wall",
            "along west wall",
        ],
    ),
    (
        "on the wall",
        &[
            "on wall",
            "wall mounted",
            "mounted on wall",
            "hanging on wall",
            "hung on wall",
            "mounted",
            "hanging",
        ],
    ),
    (
        "in the corner",
        &["in corner", "corner", "cornered", "tucked in corner"],
    ),
    (
        "in the middle of the room",
        &[
            "in middle",
            "middle of room",
            "center of room",
            "centre of room",
            "in center",
            "in centre",
            "centered",
            "centred",
            "center",
            "centre",
            "middle",
        ],
    ),
    ("on the floor", &["on floor", "floor standing", "on ground"]),
    (
        "free standing",
        &["free standing", "freestanding", "standalone", "stand alone"],
    ),
];

/// More material words: wood species, trade names, fabric weaves.
const MORE_MATERIALS: &[(&str, &[&str])] = &[
    (
        "wood",
        &[
            "beech",
            "maple",
            "cherry wood",
            "ash wood",
            "bamboo",
            "mdf",
            "veneer",
            "veneered",
            "cedar",
            "rosewood",
            "chipboard",
            "particle board",
            "solid wood",
            "wood built",
            "woodwork",
            "mango wood",
        ],
    ),
    (
        "metal",
        &[
            "cast iron",
            "chrome plated",
            "brushed steel",
            "brushed aluminium",
            "brushed aluminum",
            "tin",
            "zinc",
            "alloy",
            "metalwork",
        ],
    ),
    (
        "plastic",
        &[
            "resin",
            "moulded plastic",
            "molded plastic",
            "pvc",
            "melamine",
            "polycarbonate",
            "hard plastic",
            "perspex",
            "plexiglass",
        ],
    ),
    (
        "fabric",
        &[
            "tweed",
            "chenille",
            "corduroy",
            "felt",
            "microfiber",
            "microfibre",
            "polyester",
            "upholstery",
            "boucle",
            "jute",
            "suede like",
            "soft furnishing",
        ],
    ),
    (
        "leather",
        &[
            "hide",
            "nappa",
            "nappa leather",
            "bonded leather",
            "pleather",
            "vegan leather",
        ],
    ),
    (
        "glass",
        &[
            "frosted",
            "frosted glass",
            "smoked glass",
            "clear glass",
            "see through",
            "transparent",
            "translucent",
        ],
    ),
    (
        "ceramic",
        &[
            "stoneware",
            "earthenware",
            "china",
            "terracotta",
            "glazed",
            "clay",
            "tiled",
        ],
    ),
    (
        "marble",
        &[
            "travertine",
            "quartz",
            "limestone",
            "terrazzo",
            "polished stone",
            "marble topped",
            "granite like",
        ],
    ),
    (
        "wicker",
        &["seagrass", "woven cane", "raffia", "willow", "woven rattan"],
    ),
];

/// More texture, shape and size words.
const MORE_TEXTURES: &[(&str, &[&str])] = &[
    (
        "smooth",
        &[
            "uniform",
            "unpatterned",
            "patternless",
            "satin",
            "solid",
            "shiny",
            "lacquered",
        ],
    ),
    (
        "striped",
        &[
            "banded",
            "pinstripe",
            "stripe patterned",
            "with stripes",
            "stripey",
        ],
    ),
    (
        "checkered",
        &[
            "checks",
            "windowpane",
            "houndstooth",
            "chessboard",
            "checkerboard patterned",
        ],
    ),
    (
        "wood grain",
        &["knotty", "natural grain", "visible grain", "grain"],
    ),
    (
        "dotted",
        &["dots", "dotty", "polka", "spots", "flecked", "speckles"],
    ),
];

/// More shape words.
const MORE_SHAPES: &[(&str, &[&str])] = &[
    (
        "rectangular",
        &["rectangle shaped", "long and rectangular", "straight edged"],
    ),
    (
        "square",
        &[
            "squarish",
            "square ish",
            "cube like",
            "boxlike square",
            "four square",
        ],
    ),
    (
        "round",
        &[
            "circle",
            "circle shaped",
            "roundish",
            "ovoid",
            "elliptical",
            "disc shaped",
        ],
    ),
    (
        "tall",
        &["lanky", "slender", "high and narrow", "tall and thin"],
    ),
    (
        "low",
        &[
            "low to ground",
            "low to the ground",
            "flat and low",
            "stubby",
            "low profile",
        ],
    ),
];

/// More size words.
const MORE_SIZES: &[(&str, &[&str])] = &[
    (
        "small",
        &[
            "smallish",
            "pint sized",
            "miniature",
            "diminutive",
            "undersized",
        ],
    ),
    (
        "medium",
        &[
            "normal sized",
            "average",
            "mid size",
            "midsize",
            "medium size",
            "mid sized",
        ],
    ),
    (
        "large",
        &[
            "hefty", "roomy", "enormous", "bulky", "generous", "jumbo", "oversize",
        ],
    ),
];

/// More room names.
const MORE_ROOMS: &[(&str, &[&str])] = &[
    (
        "living room",
        &["front room", "tv room", "lounge room", "great room"],
    ),
    ("kitchen", &["kitchen area", "kitchen space", "galley"]),
    ("bedroom", &["spare bedroom", "spare room", "bedchamber"]),
    ("bathroom", &["shower room", "loo", "lavatory room"]),
    (
        "dining room",
        &["dinette", "dining space", "breakfast room"],
    ),
    ("office", &["home study", "library"]),
    ("hallway", &["landing", "vestibule", "mudroom"]),
    ("laundry room", &["utility", "utility area"]),
    ("storage room", &["closet room", "pantry", "lumber room"]),
];

/// More object names.
const LANDMARK_CATEGORIES: &[(&str, &[&str])] = &[
    ("sofa", &["chesterfield", "daybed"]),
    (
        "nightstand",
        &["bedside cabinet", "night table", "bedside stand"],
    ),
    ("dresser", &["chest of drawers", "chest"]),
    ("picture", &["framed print", "art print", "wall hanging"]),
    ("bookshelf", &["book shelves", "bookshelves"]),
    ("refrigerator", &["fridge freezer"]),
    ("window", &["window seat", "bay window"]),
];

/// Pairs of look-alike categories (a real detector confuses them).
const LOOK_ALIKES: &[(&str, &str)] = &[
    ("chair", "armchair"),
    ("chair", "stool"),
    ("armchair", "sofa"),
    ("cabinet", "dresser"),
    ("cabinet", "nightstand"),
    ("dresser", "nightstand"),
    ("cabinet", "wardrobe"),
    ("table", "desk"),
    ("table", "coffee table"),
    ("desk", "coffee table"),
    ("bookshelf", "cabinet"),
    ("picture", "mirror"),
    ("tv", "picture"),
    ("sink", "bathtub"),
];

/// Words that start a negation scope.
const NEGATORS: &[&str] = &[
    "not", "never", "neither", "nor", "without", "non", "none", "nothing",
];

/// Words that end a clause (beside punctuation).
const CLAUSE_BREAKS: &[&str] = &[
    ".", ",", ";", ":", "!", "?", "but", "however", "whereas", "although", "though", "while",
    "instead", "rather", "then", "after", "before",
];

/// Words that make a clause uncertain.
const HEDGES: &[&str] = &[
    "maybe",
    "perhaps",
    "possibly",
    "probably",
    "might",
    "could",
    "may",
    "seems",
    "seem",
    "seemingly",
    "appears",
    "appear",
    "apparently",
    "unclear",
    "uncertain",
    "unsure",
    "likely",
    "somewhat",
    "guess",
    "presumably",
    "ambiguous",
    "partially",
    "partly",
    "hard",
    "difficult",
];

/// Articles, dropped by the tokeniser.
const ARTICLES: &[&str] = &["the", "a", "an"];

/// One matched term in a token stream.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TermMatch {
    /// First token index.
    pub start: usize,
    /// One past the last token index.
    pub end: usize,
    /// What the term names.
    pub kind: TermKind,
    /// Its canonical value.
    pub canonical: &'static str,
}

struct Entry {
    tokens: Vec<&'static str>,
    kind: TermKind,
    canonical: &'static str,
}

/// The vocabulary with its multi-word phrases split, longest phrases first, indexed by first
/// word so that finding the terms of a text takes time linear in its length.
pub struct Lexicon {
    entries: Vec<Entry>,
    /// First word of a phrase -> indices into `entries`, ascending (longest phrases first).
    by_first_word: HashMap<&'static str, Vec<usize>>,
}

impl Default for Lexicon {
    fn default() -> Self {
        Self::new()
    }
}

impl std::fmt::Debug for Lexicon {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Lexicon({} phrases)", self.entries.len())
    }
}

impl Lexicon {
    /// Builds the lexicon from the tables above.
    pub fn new() -> Self {
        let mut entries = Vec::new();
        let groups: [(SynonymTable, TermKind); 13] = [
            (CATEGORIES, TermKind::Category),
            (ROOMS, TermKind::Attribute(Attribute::Room)),
            (MATERIALS, TermKind::Attribute(Attribute::Material)),
            (TEXTURES, TermKind::Attribute(Attribute::Texture)),
            (SHAPES, TermKind::Attribute(Attribute::Shape)),
            (SIZES, TermKind::Attribute(Attribute::Size)),
            (PLACEMENTS, TermKind::Attribute(Attribute::Placement)),
            (MORE_ROOMS, TermKind::Attribute(Attribute::Room)),
            (MORE_MATERIALS, TermKind::Attribute(Attribute::Material)),
            (MORE_TEXTURES, TermKind::Attribute(Attribute::Texture)),
            (MORE_SHAPES, TermKind::Attribute(Attribute::Shape)),
            (MORE_SIZES, TermKind::Attribute(Attribute::Size)),
            (LANDMARK_CATEGORIES, TermKind::Category),
        ];
        for (table, kind) in groups {
            for (canonical, phrases) in table {
                for phrase in phrases.iter().copied().chain(std::iter::once(*canonical)) {
                    let tokens: Vec<&'static str> = phrase
                        .split_whitespace()
                        .filter(|w| !ARTICLES.contains(w))
                        .collect();
                    if !tokens.is_empty() {
                        entries.push(Entry {
                            tokens,
                            kind,
                            canonical,
                        });
                    }
                }
            }
        }
        // Colours: the head words of `colour_terms`, each its own canonical value (modifiers and
        // compounds are joined to them by the mention reader).
        for (canonical, phrase) in colour_terms::head_forms() {
            let tokens: Vec<&'static str> = phrase.split_whitespace().collect();
            entries.push(Entry {
                tokens,
                kind: TermKind::Attribute(Attribute::Colour),
                canonical,
            });
        }
        // Longest phrases first; a stable sort keeps the table order among equals.
        entries.sort_by_key(|e| std::cmp::Reverse(e.tokens.len()));
        let mut by_first_word: HashMap<&'static str, Vec<usize>> = HashMap::new();
        for (k, e) in entries.iter().enumerate() {
            if let Some(first) = e.tokens.first() {
                by_first_word.entry(first).or_default().push(k);
            }
        }
        Self {
            entries,
            by_first_word,
        }
    }

    /// The first entry (in longest-first order) that matches the tokens at `tokens[0..]`.
    fn entry_at(&self, tokens: &[String]) -> Option<&Entry> {
        let first = tokens.first()?;
        // A token matches a first word as itself or with a plural "-s" / "-es" removed.
        let keys = [
            Some(first.as_str()),
            first.strip_suffix('s'),
            first.strip_suffix("es"),
        ];
        let mut best: Option<usize> = None;
        for key in keys.into_iter().flatten() {
            for &k in self.by_first_word.get(key).map_or(&[][..], Vec::as_slice) {
                if best.is_some_and(|b| b <= k) {
                    break;
                }
                let Some(e) = self.entries.get(k) else {
                    continue;
                };
                let matches = e.tokens.len() <= tokens.len()
                    && e.tokens.iter().zip(tokens).all(|(w, t)| word_matches(t, w));
                if matches {
                    best = Some(k);
                    break;
                }
            }
        }
        best.and_then(|k| self.entries.get(k))
    }

    /// Finds the non-overlapping terms of a token stream, longest match first, left to right,
    /// in time linear in the number of tokens.
    pub fn find_terms(&self, tokens: &[String]) -> Vec<TermMatch> {
        let mut found = Vec::new();
        let mut i = 0;
        while i < tokens.len() {
            match self.entry_at(tokens.get(i..).unwrap_or(&[])) {
                Some(e) => {
                    found.push(TermMatch {
                        start: i,
                        end: i + e.tokens.len(),
                        kind: e.kind,
                        canonical: e.canonical,
                    });
                    i += e.tokens.len();
                }
                None => i += 1,
            }
        }
        found
    }

    /// The canonical value of a phrase of the given kind ("couch" -> "sofa"), if the whole
    /// phrase is one term of that kind.
    pub fn canonical(&self, kind: TermKind, phrase: &str) -> Option<&'static str> {
        let tokens = tokenize(phrase);
        let terms = self.find_terms(&tokens);
        match terms.as_slice() {
            [t] if t.kind == kind && t.start == 0 && t.end == tokens.len() => Some(t.canonical),
            _ => None,
        }
    }

    /// The canonical category of a phrase, or the phrase itself lower-cased when unknown.
    pub fn category_or_self(&self, phrase: &str) -> String {
        self.canonical(TermKind::Category, phrase)
            .map(str::to_string)
            .unwrap_or_else(|| phrase.trim().to_lowercase())
    }

    /// The canonical room of a name, or the name itself lower-cased when unknown.
    pub fn room_or_self(&self, name: &str) -> String {
        self.canonical(TermKind::Attribute(Attribute::Room), name)
            .map(str::to_string)
            .unwrap_or_else(|| name.trim().to_lowercase())
    }
}

/// Whether a token matches a lexicon word, allowing the plural "-s" / "-es".
fn word_matches(token: &str, word: &str) -> bool {
    token == word
        || token
            .strip_suffix('s')
            .is_some_and(|t| t == word || t.strip_suffix('e') == Some(word))
}

/// Whether two canonical categories are look-alikes (symmetric; a category is not its own).
pub fn are_look_alikes(a: &str, b: &str) -> bool {
    LOOK_ALIKES
        .iter()
        .any(|(x, y)| (*x == a && *y == b) || (*x == b && *y == a))
}

/// Whether a token starts a negation scope.
pub fn is_negator(token: &str) -> bool {
    NEGATORS.contains(&token)
}

/// Whether a token ends a clause.
pub fn is_clause_break(token: &str) -> bool {
    CLAUSE_BREAKS.contains(&token)
}

/// Whether a token hedges its clause.
pub fn is_hedge(token: &str) -> bool {
    HEDGES.contains(&token)
}

/// Splits text into lower-case tokens: words, numbers (with decimals) and clause punctuation
/// (`. , ; : ! ?` as their own tokens). Hyphens and slashes split words; "n't" becomes "not";
/// articles are dropped; "°" becomes "degrees".
///
/// ```
/// use sain_models::builtin::lexicon::tokenize;
/// assert_eq!(tokenize("It isn't white-gray, 1.5 m."), ["it", "is", "not", "white", "gray", ",", "1.5", "m", "."]);
/// ```
pub fn tokenize(text: &str) -> Vec<String> {
    let lower = text
        .to_lowercase()
        .replace("n't", " not")
        .replace("cannot", "can not")
        .replace('°', " degrees ")
        .replace(['\u{2019}', '`'], "'");
    let chars: Vec<char> = lower.chars().collect();
    let mut tokens = Vec::new();
    let mut word = String::new();
    let flush = |word: &mut String, tokens: &mut Vec<String>| {
        if !word.is_empty() {
            let w = std::mem::take(word);
            if !ARTICLES.contains(&w.as_str()) {
                tokens.push(w);
            }
        }
    };
    for (i, &c) in chars.iter().enumerate() {
        let prev_digit = i > 0 && chars.get(i - 1).is_some_and(char::is_ascii_digit);
        let next_digit = chars.get(i + 1).is_some_and(char::is_ascii_digit);
        if c.is_alphanumeric() {
            // "2.5m" -> "2.5", "m".
            if c.is_alphabetic() && word.chars().last().is_some_and(|l| l.is_ascii_digit()) {
                flush(&mut word, &mut tokens);
            }
            word.push(c);
        } else if c == '.' && prev_digit && next_digit {
            word.push(c);
        } else if c == '\'' {
            // "it's" -> "it", "s" is dropped; possessive "chair's" -> "chair".
            flush(&mut word, &mut tokens);
            if chars.get(i + 1) == Some(&'s')
                && !chars.get(i + 2).is_some_and(|c| c.is_alphanumeric())
            {
                tokens.push("is".to_string());
            }
        } else {
            flush(&mut word, &mut tokens);
            if matches!(c, '.' | ',' | ';' | ':' | '!' | '?') {
                tokens.push(c.to_string());
            }
        }
    }
    flush(&mut word, &mut tokens);
    // Drop the stray "s" left by "it's" handling.
    let mut out: Vec<String> = Vec::with_capacity(tokens.len());
    for t in tokens {
        if t == "s" && out.last().is_some_and(|p| p == "is") {
            continue;
        }
        out.push(t);
    }
    out
}

/// The longest run of number words [`parse_number`] reads ("two hundred and fifty five" is
/// five); longer runs are cut there, which keeps reading a text linear in its length.
pub const MAX_NUMBER_TOKENS: usize = 8;

fn small_number(word: &str) -> Option<f64> {
    let n = match word {
        "zero" => 0.0,
        "one" => 1.0,
        "two" => 2.0,
        "three" => 3.0,
        "four" => 4.0,
        "five" => 5.0,
        "six" => 6.0,
        "seven" => 7.0,
        "eight" => 8.0,
        "nine" => 9.0,
        "ten" => 10.0,
        "eleven" => 11.0,
        "twelve" => 12.0,
        "thirteen" => 13.0,
        "fourteen" => 14.0,
        "fifteen" => 15.0,
        "sixteen" => 16.0,
        "seventeen" => 17.0,
        "eighteen" => 18.0,
        "nineteen" => 19.0,
        "twenty" => 20.0,
        "thirty" => 30.0,
        "forty" | "fourty" => 40.0,
        "fifty" => 50.0,
        "sixty" => 60.0,
        "seventy" => 70.0,
        "eighty" => 80.0,
        "ninety" => 90.0,
        "couple" => 2.0,
        "few" => 3.0,
        "half" => 0.5,
        _ => return None,
    };
    Some(n)
}

/// Reads a number at `tokens[start..]`: digits ("2", "2.5") or words ("two", "twenty five",
/// "one hundred and twenty", "two and a half", "a couple" (articles are already dropped)).
/// Returns the value and the number of tokens used.
///
/// ```
/// use sain_models::builtin::lexicon::{parse_number, tokenize};
/// let t = tokenize("about two and a half meters");
/// assert_eq!(parse_number(&t, 1), Some((2.5, 3))); // "a" is dropped by the tokeniser
/// ```
pub fn parse_number(tokens: &[String], start: usize) -> Option<(f64, usize)> {
    let first = tokens.get(start)?;
    if let Ok(v) = first.parse::<f64>() {
        if !v.is_finite() {
            return None;
        }
        // "2 and a half" / "2 and half".
        if tokens.get(start + 1).is_some_and(|t| t == "and")
            && tokens.get(start + 2).is_some_and(|t| t == "half")
        {
            return Some((v + 0.5, 3));
        }
        return Some((v, 1));
    }
    let mut current = 0.0;
    let mut used = 0;
    let mut i = start;
    let mut any = false;
    while let Some(t) = tokens.get(i).filter(|_| i - start < MAX_NUMBER_TOKENS) {
        if let Some(v) = small_number(t) {
            if v == 0.5 {
                // "half" alone or after "and".
                current += 0.5;
            } else if v >= 20.0 && v % 10.0 == 0.0 && current % 100.0 != 0.0 && current != 0.0 {
                break;
            } else {
                current += v;
            }
            any = true;
            i += 1;
            used = i - start;
        } else if t == "hundred" {
            current = if current == 0.0 {
                100.0
            } else {
                current * 100.0
            };
            any = true;
            i += 1;
            used = i - start;
        } else if t == "and" && any {
            // Continue only if a number word follows ("hundred and twenty", "two and a half").
            let next_is_number = tokens.get(i + 1).is_some_and(|n| small_number(n).is_some());
            if !next_is_number {
                break;
            }
            i += 1;
        } else {
            break;
        }
    }
    (any && used > 0).then_some((current, used))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colour_words_name_nothing_else() {
        let lex = Lexicon::new();
        let clashes: Vec<String> = lex
            .entries
            .iter()
            .filter(|e| e.kind == TermKind::Attribute(Attribute::Colour))
            .filter_map(|c| {
                lex.entries
                    .iter()
                    .find(|o| o.kind != c.kind && o.tokens == c.tokens)
                    .map(|o| format!("{} ({:?})", c.tokens.join(" "), o.kind))
            })
            .collect();
        assert!(clashes.is_empty(), "{clashes:?}");
    }

    fn canon(lex: &Lexicon, text: &str) -> Vec<(TermKind, &'static str)> {
        lex.find_terms(&tokenize(text))
            .into_iter()
            .map(|m| (m.kind, m.canonical))
            .collect()
    }

    #[test]
    fn synonyms_map_to_one_canonical_value() {
        let lex = Lexicon::new();
        let colour = TermKind::Attribute(Attribute::Colour);
        assert_eq!(lex.canonical(TermKind::Category, "couch"), Some("sofa"));
        assert_eq!(lex.canonical(TermKind::Category, "Sofa"), Some("sofa"));
        assert_eq!(lex.canonical(TermKind::Category, "television"), Some("tv"));
        assert_eq!(lex.canonical(TermKind::Category, "TV"), Some("tv"));
        assert_eq!(
            lex.canonical(TermKind::Category, "fridge"),
            Some("refrigerator")
        );
        assert_eq!(lex.canonical(colour, "gray"), Some("grey"));
        assert_eq!(lex.canonical(colour, "grey"), Some("grey"));
        assert_eq!(lex.canonical(colour, "navy blue"), Some("navy"));
        assert_eq!(lex.canonical(colour, "brown"), Some("brown"));
        // A modified colour is a phrase, not one term ("dark" joins it when reading mentions).
        assert_eq!(lex.canonical(colour, "dark brown"), None);
        assert_eq!(lex.canonical(TermKind::Category, "purple"), None);
        assert_eq!(lex.room_or_self("Lounge"), "living room");
        assert_eq!(lex.room_or_self("garage"), "garage");
    }

    #[test]
    fn longest_match_wins() {
        let lex = Lexicon::new();
        assert_eq!(
            canon(&lex, "the bedside table"),
            vec![(TermKind::Category, "nightstand")]
        );
        assert_eq!(
            canon(&lex, "a coffee table"),
            vec![(TermKind::Category, "coffee table")]
        );
        assert_eq!(
            canon(&lex, "chest of drawers in the dining room"),
            vec![
                (TermKind::Category, "dresser"),
                (TermKind::Attribute(Attribute::Room), "dining room")
            ]
        );
        assert_eq!(
            canon(&lex, "two chairs"),
            vec![(TermKind::Category, "chair")]
        );
        assert_eq!(
            canon(&lex, "near the windows"),
            vec![(TermKind::Category, "window")]
        );
    }

    #[test]
    fn tokenizer_handles_contractions_and_decimals() {
        assert_eq!(tokenize("It's red."), ["it", "is", "red", "."]);
        assert_eq!(
            tokenize("Don't go; 2.5m"),
            ["do", "not", "go", ";", "2.5", "m"]
        );
        assert_eq!(tokenize("turn 90° left"), ["turn", "90", "degrees", "left"]);
        assert_eq!(tokenize("walk 2.5 m."), ["walk", "2.5", "m", "."]);
        assert_eq!(tokenize("the chair's leg"), ["chair", "is", "leg"]);
    }

    #[test]
    fn numbers_in_words_and_digits() {
        let n = |s: &str| parse_number(&tokenize(s), 0).map(|(v, _)| v);
        assert_eq!(n("2"), Some(2.0));
        assert_eq!(n("two"), Some(2.0));
        assert_eq!(n("twenty five"), Some(25.0));
        assert_eq!(n("twenty-five"), Some(25.0));
        assert_eq!(n("ninety"), Some(90.0));
        assert_eq!(n("one hundred and twenty"), Some(120.0));
        assert_eq!(n("a hundred twenty"), Some(120.0));
        assert_eq!(n("a couple of"), Some(2.0));
        assert_eq!(n("one and a half"), Some(1.5));
        assert_eq!(n("3 and a half"), Some(3.5));
        assert_eq!(n("1.5"), Some(1.5));
        assert_eq!(n("meters"), None);
        assert_eq!(n("no"), None);
        assert_eq!(parse_number(&tokenize("two meters"), 0), Some((2.0, 1)));
    }

    #[test]
    fn look_alikes_are_symmetric() {
        assert!(are_look_alikes("chair", "stool"));
        assert!(are_look_alikes("dresser", "cabinet"));
        assert!(are_look_alikes("coffee table", "table"));
        assert!(!are_look_alikes("chair", "chair"));
        assert!(!are_look_alikes("bed", "toilet"));
    }
}
