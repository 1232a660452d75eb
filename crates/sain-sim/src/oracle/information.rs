//! Information answers: terse facts about the target, from its annotation.
//!
//! A question is read for the attributes it asks about (colour, material, texture, shape,
//! size, room, placement, nearby objects; "where" is room and placement). A specific question
//! gets those attributes; a yes/no question naming a value ("Is it red?") gets "Yes, ..." or
//! "No, ..." followed by the true value; a general one ("What does it look like?") gets a
//! description combining several attributes and the room; a question about something the
//! annotation does not hold ("How old is it?") gets a polite "I don't know". Wording is chosen
//! by the seeded rng. Answers never contain coordinates or other numbers.

use rand::Rng;

use super::colour_names::name_colour;
use super::phrasing::{capitalise, chance, join_list, pick, pick_index, with_article};
use super::text::{contains_any, mentioned_values, starts_with, tokens, without_leading_fillers};
use super::words::{FrameStyle, ValueKind, WordTables};
use crate::catalogue::{Category, Colour, Material, RoomType, Shape, SizeClass, Texture};
use crate::house::{House, Object};

/// An attribute of the target a question can ask about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) enum InfoTopic {
    /// Main colour.
    Colour,
    /// Main material.
    Material,
    /// Surface pattern.
    Texture,
    /// Overall shape.
    Shape,
    /// Size class.
    Size,
    /// Room type.
    Room,
    /// Where in the room.
    Placement,
    /// Nearby objects.
    Nearby,
}

/// What an information question asks for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum InfoRequest {
    /// A description combining several attributes.
    General,
    /// Something the annotation does not hold.
    Unknown,
    /// These attributes, in question order.
    Topics(Vec<InfoTopic>),
}

/// Words that ask for one attribute by name.
const TOPIC_CUES: &[(InfoTopic, &[&str])] = &[
    (
        InfoTopic::Colour,
        &["colour", "coloured", "hue", "shade", "tint"],
    ),
    (
        InfoTopic::Material,
        &[
            "material",
            "materials",
            "made of|from|out",
            "built|constructed of|from",
            "what is it made",
        ],
    ),
    (
        InfoTopic::Texture,
        &[
            "texture",
            "pattern",
            "patterned",
            "surface",
            "finish",
            "print",
        ],
    ),
    (InfoTopic::Shape, &["shape", "shaped", "form", "outline"]),
    (
        InfoTopic::Size,
        &[
            "size",
            "sized",
            "how big|large|small|tall|wide|high|long",
            "dimension|dimensions",
        ],
    ),
    (
        InfoTopic::Room,
        &["room", "rooms", "where", "location", "locate", "find"],
    ),
    (
        InfoTopic::Placement,
        &[
            "where",
            "location",
            "locate",
            "placed",
            "placement",
            "position",
            "positioned",
            "located",
            "wall",
            "corner",
            "against",
            "middle|center of",
            "which side",
        ],
    ),
    (
        InfoTopic::Nearby,
        &[
            "near",
            "nearby",
            "next to",
            "beside",
            "besides",
            "close to",
            "around it",
            "surrounded",
            "surrounding",
            "adjacent",
            "neighbor|neighbour|neighbors|neighbours",
            "by the|a",
            "what else",
            "objects|furniture|things around",
        ],
    ),
];

/// Words that ask for a description.
const GENERAL_CUES: &[&str] = &[
    "look|looks|looking like",
    "describe",
    "description",
    "appearance",
    "appear|appears",
    "tell me about|more",
    "more about",
    "detail|details",
    "what kind|type|sort",
    "feature|features",
    "distinguish|identify|recognize",
    "apart",
    "different|unique|special",
    "characteristics",
    "anything else",
    "information|info|hint|clue|clues",
];

/// Words that ask for something no annotation holds.
const UNKNOWN_CUES: &[&str] = &[
    "brand",
    "price|cost|costs|expensive|cheap",
    "how old",
    "age",
    "weight|weigh|weighs|heavy",
    "owner|owns|belong|belongs|whose",
    "drawer|drawers|legs|leg|doors|handle|handles|buttons|knobs|cushions|pillows",
    "manufacturer|model|made by",
    "smell|smells|temperature|sound",
    "year",
    "condition|broken|clean|dirty|comfortable|soft|hard",
    "how many",
    "how much",
    "when|why|who",
    "contents|inside it|on it|on top",
    "plugged|switched|working",
];

/// Colours as a question may name them.
const COLOUR_WORDS: &[(Colour, &str)] = &[
    (Colour::White, "white"),
    (Colour::Black, "black"),
    (Colour::Grey, "grey"),
    (Colour::Brown, "brown"),
    (Colour::DarkBrown, "dark brown"),
    (Colour::Beige, "beige"),
    (Colour::Beige, "cream"),
    (Colour::Red, "red"),
    (Colour::Blue, "blue"),
    (Colour::Navy, "navy"),
    (Colour::Navy, "navy blue"),
    (Colour::Green, "green"),
    (Colour::Yellow, "yellow"),
    (Colour::Orange, "orange"),
    (Colour::Pink, "pink"),
    (Colour::Purple, "purple"),
    (Colour::Purple, "violet"),
    (Colour::Silver, "silver"),
];

/// Materials as a question may name them.
const MATERIAL_WORDS: &[(Material, &str)] = &[
    (Material::Wood, "wood"),
    (Material::Wood, "wooden"),
    (Material::Wood, "timber"),
    (Material::Metal, "metal"),
    (Material::Metal, "metallic"),
    (Material::Metal, "steel"),
    (Material::Metal, "iron"),
    (Material::Plastic, "plastic"),
    (Material::Fabric, "fabric"),
    (Material::Fabric, "cloth"),
    (Material::Fabric, "upholstered"),
    (Material::Leather, "leather"),
    (Material::Glass, "glass"),
    (Material::Ceramic, "ceramic"),
    (Material::Ceramic, "porcelain"),
    (Material::Marble, "marble"),
    (Material::Wicker, "wicker"),
    (Material::Wicker, "rattan"),
];

/// Textures as a question may name them.
const TEXTURE_WORDS: &[(Texture, &str)] = &[
    (Texture::Smooth, "smooth"),
    (Texture::Smooth, "plain"),
    (Texture::Striped, "striped"),
    (Texture::Striped, "stripes"),
    (Texture::Striped, "stripe"),
    (Texture::Checkered, "checkered"),
    (Texture::Checkered, "checked"),
    (Texture::Checkered, "checkerboard"),
    (Texture::Checkered, "plaid"),
    (Texture::WoodGrain, "wood grain"),
    (Texture::WoodGrain, "grain"),
    (Texture::WoodGrain, "grained"),
    (Texture::Dotted, "dotted"),
    (Texture::Dotted, "dots"),
    (Texture::Dotted, "spotted"),
    (Texture::Dotted, "polka"),
];

/// Shapes as a question may name them.
const SHAPE_WORDS: &[(Shape, &str)] = &[
    (Shape::Rectangular, "rectangular"),
    (Shape::Rectangular, "rectangle"),
    (Shape::Rectangular, "oblong"),
    (Shape::Square, "square"),
    (Shape::Round, "round"),
    (Shape::Round, "circular"),
    (Shape::Round, "oval"),
    (Shape::Tall, "tall"),
    (Shape::Tall, "narrow"),
    (Shape::Low, "low"),
    (Shape::Low, "flat"),
];

/// Size classes as a question may name them.
const SIZE_WORDS: &[(SizeClass, &str)] = &[
    (SizeClass::Small, "small"),
    (SizeClass::Small, "little"),
    (SizeClass::Small, "tiny"),
    (SizeClass::Medium, "medium"),
    (SizeClass::Medium, "average"),
    (SizeClass::Large, "large"),
    (SizeClass::Large, "big"),
    (SizeClass::Large, "huge"),
];

/// Room types as a question may name them.
const ROOM_WORDS: &[(RoomType, &str)] = &[
    (RoomType::LivingRoom, "living room"),
    (RoomType::LivingRoom, "lounge"),
    (RoomType::Kitchen, "kitchen"),
    (RoomType::Bedroom, "bedroom"),
    (RoomType::Bathroom, "bathroom"),
    (RoomType::Bathroom, "restroom"),
    (RoomType::DiningRoom, "dining room"),
    (RoomType::Office, "office"),
    (RoomType::Office, "study"),
    (RoomType::Hallway, "hallway"),
    (RoomType::Hallway, "corridor"),
    (RoomType::Hallway, "hall"),
    (RoomType::Laundry, "laundry room"),
    (RoomType::Laundry, "laundry"),
    (RoomType::Storage, "storage room"),
    (RoomType::Storage, "storage"),
];

/// Extra names of categories in questions (besides each category's own name).
const CATEGORY_ALIASES: &[(Category, &str)] = &[
    (Category::Sofa, "couch"),
    (Category::Refrigerator, "fridge"),
    (Category::Tv, "television"),
    (Category::WashingMachine, "washer"),
    (Category::Bathtub, "tub"),
    (Category::Bathtub, "bath"),
    (Category::Plant, "plants"),
    (Category::Picture, "painting"),
    (Category::Picture, "frame"),
    (Category::Bookshelf, "bookcase"),
    (Category::Dresser, "drawers"),
    (Category::Nightstand, "bedside table"),
];

/// Every category name and alias as `(value, words)`.
fn category_words() -> Vec<(Category, &'static str)> {
    let mut out: Vec<(Category, &'static str)> =
        Category::ALL.iter().map(|c| (*c, c.name())).collect();
    out.extend_from_slice(CATEGORY_ALIASES);
    out
}

/// Reads what an information question asks for. Returns the request and whether the
/// question is a yes/no one ("Is it ...?", "Does it ...?").
pub(crate) fn parse_request(words: &[String]) -> (InfoRequest, bool) {
    let yes_no = starts_with(
        words,
        "is|are|does|do|has|have|was|were|can|could|would|isn",
    );
    let mut topics: Vec<InfoTopic> = Vec::new();
    for (topic, cues) in TOPIC_CUES {
        if contains_any(words, cues) && !topics.contains(topic) {
            topics.push(*topic);
        }
    }
    if !topics.is_empty() {
        return (InfoRequest::Topics(topics), yes_no);
    }
    if contains_any(words, UNKNOWN_CUES) {
        return (InfoRequest::Unknown, yes_no);
    }
    if contains_any(words, GENERAL_CUES) {
        return (InfoRequest::General, yes_no);
    }
    let by_value = [
        (
            InfoTopic::Colour,
            !mentioned_values(words, COLOUR_WORDS).is_empty(),
        ),
        (
            InfoTopic::Material,
            !mentioned_values(words, MATERIAL_WORDS).is_empty(),
        ),
        (
            InfoTopic::Texture,
            !mentioned_values(words, TEXTURE_WORDS).is_empty(),
        ),
        (
            InfoTopic::Shape,
            !mentioned_values(words, SHAPE_WORDS).is_empty(),
        ),
        (
            InfoTopic::Size,
            !mentioned_values(words, SIZE_WORDS).is_empty(),
        ),
        (
            InfoTopic::Room,
            !mentioned_values(words, ROOM_WORDS).is_empty(),
        ),
    ];
    let topics: Vec<InfoTopic> = by_value
        .iter()
        .filter(|(_, hit)| *hit)
        .map(|(t, _)| *t)
        .collect();
    if topics.is_empty() {
        (InfoRequest::General, yes_no)
    } else {
        (InfoRequest::Topics(topics), yes_no)
    }
}

/// The target's facts in speakable form, worded by one phrasing table.
struct Facts<'a> {
    object: &'a Object,
    house: &'a House,
    words: &'a WordTables,
}

impl Facts<'_> {
    fn chatty(&self) -> bool {
        self.words.style == FrameStyle::Chatty
    }
    fn say<R: Rng>(&self, kind: ValueKind, name: &str, rng: &mut R) -> String {
        self.words.word(kind, name, rng)
    }
    fn category<R: Rng>(&self, rng: &mut R) -> String {
        self.say(
            ValueKind::Category,
            self.object.annotation.category.name(),
            rng,
        )
    }
    fn colour<R: Rng>(&self, rng: &mut R) -> String {
        self.colour_of(self.object, rng)
    }
    /// The survey name of an object's paint, as this table's speaker names colours.
    fn colour_of<R: Rng>(&self, object: &Object, rng: &mut R) -> String {
        name_colour(object.annotation.paint_rgb(), self.words.colour_habit, rng).to_string()
    }
    fn material<R: Rng>(&self, rng: &mut R) -> String {
        self.say(
            ValueKind::Material,
            self.object.annotation.material.name(),
            rng,
        )
    }
    fn texture<R: Rng>(&self, rng: &mut R) -> String {
        self.say(
            ValueKind::Texture,
            self.object.annotation.texture.name(),
            rng,
        )
    }
    fn shape<R: Rng>(&self, rng: &mut R) -> String {
        self.say(ValueKind::Shape, self.object.annotation.shape.name(), rng)
    }
    fn size<R: Rng>(&self, rng: &mut R) -> String {
        self.say(ValueKind::Size, self.object.annotation.size.name(), rng)
    }
    fn room<R: Rng>(&self, rng: &mut R) -> String {
        self.say(
            ValueKind::Room,
            self.object.annotation.room_type.name(),
            rng,
        )
    }
    /// The placement with its object names in the table's words.
    fn placement<R: Rng>(&self, rng: &mut R) -> Option<String> {
        let p = self.object.annotation.placement.trim();
        if p.is_empty() || p.chars().any(|c| c.is_ascii_digit()) {
            return None;
        }
        Some(reword_categories(p, self.words, rng))
    }

    /// Nearby objects as "a navy couch", nearest first, at most `max`.
    fn nearby<R: Rng>(&self, max: usize, rng: &mut R) -> Vec<String> {
        self.object
            .annotation
            .nearby
            .iter()
            .take(max)
            .map(|category| {
                let noun = self.say(ValueKind::Category, category.name(), rng);
                match self.nearest_other(*category) {
                    Some(o) if chance(rng, 0.6) => {
                        let colour = self.colour_of(o, rng);
                        with_article(&format!("{colour} {noun}"))
                    }
                    _ => with_article(&noun),
                }
            })
            .collect()
    }

    /// A relative phrase naming where the target is ("the one next to the couch"), from its
    /// nearest neighbour or its placement.
    fn relative<R: Rng>(&self, rng: &mut R) -> Option<String> {
        let first = self.object.annotation.nearby.first().copied();
        let placement = self.placement(rng);
        match (first, placement) {
            (Some(c), p) if p.is_none() || chance(rng, 0.5) => {
                let noun = self.say(ValueKind::Category, c.name(), rng);
                let rel = pick(rng, &["next to", "by", "beside", "close to"]);
                Some(format!("the one {rel} the {noun}"))
            }
            (_, Some(p)) => Some(format!("the one {p}")),
            _ => None,
        }
    }

    /// The object of `category` nearest to the target, other than the target.
    fn nearest_other(&self, category: Category) -> Option<&Object> {
        let centre = self.object.centre_m().truncate();
        self.house
            .objects_of(category)
            .filter(|o| o.id != self.object.id)
            .min_by(|a, b| {
                let da = a.floor_distance_to(centre);
                let db = b.floor_distance_to(centre);
                da.total_cmp(&db)
            })
    }
}

/// `text` with every catalogue category name in it replaced by a word of the table (longest
/// names first, whole words only).
fn reword_categories<R: Rng>(text: &str, words: &WordTables, rng: &mut R) -> String {
    let mut names: Vec<&'static str> = Category::ALL.iter().map(|c| c.name()).collect();
    names.sort_by_key(|n| std::cmp::Reverse(n.len()));
    let mut out = text.to_string();
    for name in names {
        if let Some(at) = find_word(&out, name) {
            let word = words.word(ValueKind::Category, name, rng);
            out.replace_range(at..at + name.len(), &word);
        }
    }
    out
}

/// Byte offset of the first whole-word occurrence of `word` in `text`.
fn find_word(text: &str, word: &str) -> Option<usize> {
    let mut from = 0;
    while let Some(rel) = text.get(from..)?.find(word) {
        let at = from + rel;
        let end = at + word.len();
        let before_ok = text[..at]
            .chars()
            .next_back()
            .is_none_or(|c| !c.is_alphanumeric());
        let after_ok = text[end..]
            .chars()
            .next()
            .is_none_or(|c| !c.is_alphanumeric());
        if before_ok && after_ok {
            return Some(at);
        }
        from = end;
    }
    None
}

/// Answers an information question about `target`, worded with `words`.
pub(crate) fn answer_information<R: Rng>(
    house: &House,
    target: &Object,
    question: &str,
    words: &WordTables,
    rng: &mut R,
) -> String {
    let all = tokens(question);
    let question_words = without_leading_fillers(&all);
    let facts = Facts {
        object: target,
        house,
        words,
    };
    let (request, yes_no) = parse_request(question_words);
    let mut text = match request {
        InfoRequest::General => describe(&facts, rng),
        InfoRequest::Unknown => dont_know(&facts, rng),
        InfoRequest::Topics(topics) => {
            let mut topics = topics;
            // "Where is it?" names both room and placement; keep them together.
            let joined =
                topics.contains(&InfoTopic::Room) && topics.contains(&InfoTopic::Placement);
            if joined {
                topics.retain(|t| *t != InfoTopic::Placement);
            }
            let parts: Vec<String> = topics
                .iter()
                .map(|t| {
                    if joined && *t == InfoTopic::Room {
                        where_answer(&facts, rng)
                    } else {
                        topic_answer(&facts, *t, question_words, yes_no, rng)
                    }
                })
                .collect();
            parts.join(" ")
        }
    };
    if chance(rng, ASIDE_PROBABILITY) {
        text.push(' ');
        text.push_str(pick(rng, words.asides));
    }
    text.trim_end().to_string()
}

/// Chance that an answer ends with a sentence that says nothing about the target.
const ASIDE_PROBABILITY: f64 = 0.2;

/// "Yes, ..." / "No, ..." when a yes/no question names exactly one value of the topic.
fn verdict<T: Copy + PartialEq>(
    words: &[String],
    yes_no: bool,
    names: &[(T, &str)],
    truth: T,
) -> Option<&'static str> {
    if !yes_no {
        return None;
    }
    match mentioned_values(words, names).as_slice() {
        [one] => Some(if *one == truth { "Yes" } else { "No" }),
        _ => None,
    }
}

/// Puts "Yes, " / "No, " in front of a sentence.
fn with_verdict(verdict: Option<&str>, sentence: String) -> String {
    match verdict {
        Some(v) => {
            let mut chars = sentence.chars();
            let rest: String = match chars.next() {
                Some(first) => first.to_lowercase().chain(chars).collect(),
                None => String::new(),
            };
            format!("{v}, {rest}")
        }
        None => sentence,
    }
}

/// One sentence stating `value` (an adjective) about the target, in the table's frames.
fn adjective_sentence<R: Rng>(f: &Facts, value: &str, noun: &str, rng: &mut R) -> String {
    let cat = f.category(rng);
    if f.chatty() {
        match pick_index(rng, 4) {
            0 => format!("Oh, that one's {value}."),
            1 => format!("{}, I'd say.", capitalise(value)),
            2 => format!("Mostly {value}, the whole {cat}."),
            _ => format!("You're after {} {cat}.", with_article(value)),
        }
    } else {
        match pick_index(rng, 4) {
            0 => format!("It is {value}."),
            1 => format!("The {cat} is {value}."),
            2 => format!("Its {noun} is {value}."),
            _ => format!("It's {} {cat}.", with_article(value)),
        }
    }
}

fn topic_answer<R: Rng>(
    f: &Facts,
    topic: InfoTopic,
    words: &[String],
    yes_no: bool,
    rng: &mut R,
) -> String {
    let a = &f.object.annotation;
    match topic {
        InfoTopic::Colour => {
            let v = verdict(words, yes_no, COLOUR_WORDS, a.colour);
            let colour = f.colour(rng);
            with_verdict(v, adjective_sentence(f, &colour, "colour", rng))
        }
        InfoTopic::Material => {
            let v = verdict(words, yes_no, MATERIAL_WORDS, a.material);
            let material = f.material(rng);
            let s = match pick_index(rng, 3) {
                0 if !f.chatty() => format!("It is {} piece.", with_article(&material)),
                0 => format!("It's a {material} thing."),
                _ => adjective_sentence(f, &material, "material", rng),
            };
            with_verdict(v, s)
        }
        InfoTopic::Texture => {
            let v = verdict(words, yes_no, TEXTURE_WORDS, a.texture);
            let texture = f.texture(rng);
            let s = match pick_index(rng, 3) {
                0 => format!("It has {} surface.", with_article(&texture)),
                1 if f.chatty() => format!("{} all over.", capitalise(&texture)),
                1 => format!("Its surface is {texture}."),
                _ => format!(
                    "The {} has {} finish.",
                    f.category(rng),
                    with_article(&texture)
                ),
            };
            with_verdict(v, s)
        }
        InfoTopic::Shape => {
            let v = verdict(words, yes_no, SHAPE_WORDS, a.shape);
            let shape = f.shape(rng);
            let s = match pick_index(rng, 3) {
                0 => format!("It is {shape} in shape."),
                _ => adjective_sentence(f, &shape, "shape", rng),
            };
            with_verdict(v, s)
        }
        InfoTopic::Size => {
            let v = verdict(words, yes_no, SIZE_WORDS, a.size);
            let size = f.size(rng);
            let s = match pick_index(rng, 3) {
                0 => format!("The {} is fairly {size}.", f.category(rng)),
                _ => adjective_sentence(f, &size, "size", rng),
            };
            with_verdict(v, s)
        }
        InfoTopic::Room => {
            let v = verdict(words, yes_no, ROOM_WORDS, a.room_type);
            with_verdict(v, room_sentence(f, rng))
        }
        InfoTopic::Placement => match f.placement(rng) {
            Some(p) => match pick_index(rng, 3) {
                0 => format!("It is {p}."),
                1 => format!("It stands {p} in the {}.", f.room(rng)),
                _ => format!("It's {}.", relative_or(f, &p, rng)),
            },
            None => room_sentence(f, rng),
        },
        InfoTopic::Nearby => nearby_answer(f, words, yes_no, rng),
    }
}

/// The target's relative phrase, or `fallback` placement words.
fn relative_or<R: Rng>(f: &Facts, fallback: &str, rng: &mut R) -> String {
    f.relative(rng)
        .unwrap_or_else(|| format!("the one {fallback}"))
}

fn room_sentence<R: Rng>(f: &Facts, rng: &mut R) -> String {
    let room = f.room(rng);
    if f.chatty() {
        return match pick_index(rng, 3) {
            0 => format!("Try the {room}."),
            1 => format!("It lives in the {room}."),
            _ => format!("Over in the {room}."),
        };
    }
    match pick_index(rng, 4) {
        0 => format!("It is in the {room}."),
        1 => format!("You can find it in the {room}."),
        2 => format!("The {} is in the {room}.", f.category(rng)),
        _ => format!("It's in the {room}."),
    }
}

fn where_answer<R: Rng>(f: &Facts, rng: &mut R) -> String {
    let room = f.room(rng);
    match f.placement(rng) {
        Some(p) => match pick_index(rng, 3) {
            0 => format!("It is in the {room}, {p}."),
            1 => format!("Look in the {room}: it is {p}."),
            _ => format!("In the {room}; it's {}.", relative_or(f, &p, rng)),
        },
        None => room_sentence(f, rng),
    }
}

fn nearby_answer<R: Rng>(f: &Facts, words: &[String], yes_no: bool, rng: &mut R) -> String {
    let target_category = f.object.annotation.category;
    let asked: Vec<Category> = mentioned_values(words, &category_words())
        .into_iter()
        .filter(|c| *c != target_category)
        .collect();
    let near = f.nearby(3, rng);
    if yes_no {
        if let [one] = asked.as_slice() {
            let noun = f.say(ValueKind::Category, one.name(), rng);
            return if f.object.annotation.nearby.contains(one) {
                format!("Yes, there is {} next to it.", with_article(&noun))
            } else if near.is_empty() {
                format!("No, there is no {noun} right next to it.")
            } else {
                format!("No, it is next to {}.", join_list(&near))
            };
        }
    }
    if near.is_empty() {
        return pick(
            rng,
            &[
                "There is nothing else right next to it.",
                "Nothing stands right next to it.",
            ],
        )
        .to_string();
    }
    let list = join_list(&near);
    match pick_index(rng, 3) {
        0 => format!("It is next to {list}."),
        1 => format!("Near it there is {list}."),
        _ => format!("You will see {list} close to it."),
    }
}

/// The target's visual attributes other than colour, worded by the table, in random order,
/// smooth texture left out (people rarely say "plain").
fn visual_words<R: Rng>(f: &Facts, rng: &mut R) -> Vec<String> {
    let a = &f.object.annotation;
    let mut out = vec![f.material(rng), f.shape(rng), f.size(rng)];
    if a.texture != Texture::Smooth {
        out.push(f.texture(rng));
    }
    // Fisher-Yates with the episode's rng.
    for i in (1..out.len()).rev() {
        let j = pick_index(rng, i + 1);
        out.swap(i, j);
    }
    out
}

/// A description naming one or two attributes, the caption in the oracle's words, or a
/// relative phrase, usually with the room.
fn describe<R: Rng>(f: &Facts, rng: &mut R) -> String {
    let cat = f.category(rng);
    let room = f.room(rng);
    let colour = f.colour(rng);
    let others = visual_words(f, rng);
    let count = 1 + pick_index(rng, 2);
    let mut text = match pick_index(rng, 5) {
        // One or two attributes, colour first.
        0 => {
            let mut adjs = vec![colour.clone()];
            adjs.extend(others.iter().take(count - 1).cloned());
            if f.chatty() {
                format!(
                    "{} {cat}, over in the {room}.",
                    capitalise(&with_article(&adjs.join(", ")))
                )
            } else {
                format!(
                    "It's {} {cat} in the {room}.",
                    with_article(&adjs.join(" "))
                )
            }
        }
        // One or two attributes that are not the colour, then the colour.
        1 => {
            let adjs: Vec<String> = others.iter().take(count).cloned().collect();
            format!(
                "The {cat} is {}, and it's {colour}. It is in the {room}.",
                join_list(&adjs)
            )
        }
        // The caption, in the oracle's words.
        2 => match caption_phrase(f, rng) {
            Some(c) if caption_names_room(f) => format!("It is {c}."),
            Some(c) => format!("It is {c} in the {room}."),
            None => format!("It's {} {cat} in the {room}.", with_article(&colour)),
        },
        // A relative phrase.
        3 => match f.relative(rng) {
            Some(rel) => format!("It's {rel}, the {colour} {cat} in the {room}."),
            None => format!("It's the {colour} {cat} in the {room}."),
        },
        // Several attributes.
        _ => {
            let adjs: Vec<String> = others.iter().take(count + 1).cloned().collect();
            format!(
                "Look for {} {cat}: {}. You'll find it in the {room}.",
                with_article(&colour),
                join_list(&adjs)
            )
        }
    };
    if chance(rng, 0.4) {
        if let Some(first) = f.nearby(1, rng).first() {
            text.push_str(&format!(" It is next to {first}."));
        }
    }
    text
}

/// Whether the caption names the target's room type.
fn caption_names_room(f: &Facts) -> bool {
    let a = &f.object.annotation;
    find_word(&a.caption.to_lowercase(), a.room_type.name()).is_some()
}

/// The caption as a noun phrase, its catalogue words replaced by the table's ("a compact
/// ivory oak square cabinet in the lounge, ..."), when it is usable (not empty, no digits).
fn caption_phrase<R: Rng>(f: &Facts, rng: &mut R) -> Option<String> {
    let c = f
        .object
        .annotation
        .caption
        .trim()
        .trim_end_matches('.')
        .trim();
    if c.is_empty() || c.chars().any(|ch| ch.is_ascii_digit()) {
        return None;
    }
    let a = &f.object.annotation;
    let mut text = c.to_string();
    // The target's own values, longest first so "dark brown" goes before "brown".
    let mut values: Vec<(ValueKind, &'static str, &'static str)> = vec![
        (ValueKind::Colour, a.colour.name(), a.colour.name()),
        (
            ValueKind::Material,
            a.material.name(),
            a.material.adjective(),
        ),
        (ValueKind::Texture, a.texture.name(), a.texture.name()),
        (ValueKind::Shape, a.shape.name(), a.shape.name()),
        (ValueKind::Size, a.size.name(), a.size.name()),
        (ValueKind::Room, a.room_type.name(), a.room_type.name()),
    ];
    values.sort_by_key(|(_, _, spoken)| std::cmp::Reverse(spoken.len()));
    for (kind, name, spoken) in values {
        if let Some(at) = find_word(&text, spoken) {
            let word = match kind {
                ValueKind::Colour => f.colour(rng),
                _ => f.say(kind, name, rng),
            };
            text.replace_range(at..at + spoken.len(), &word);
        }
    }
    let text = reword_categories(&text, f.words, rng);
    let mut words = text.split_whitespace();
    let first = words.next()?;
    let rest: Vec<&str> = words.collect();
    let first = match first {
        "A" | "An" | "The" => first.to_lowercase(),
        other => other.to_string(),
    };
    let rest = rest.join(" ");
    Some(match first.as_str() {
        "a" | "an" => match rest.split_whitespace().next() {
            Some(next) => format!("{} {rest}", super::phrasing::article(next)),
            None => rest,
        },
        "the" => format!("the {rest}"),
        _ => with_article(&format!("{first} {rest}")),
    })
}

fn dont_know<R: Rng>(f: &Facts, rng: &mut R) -> String {
    let cat = f.category(rng);
    match pick_index(rng, 4) {
        0 => "Sorry, I don't know that.".to_string(),
        1 => format!("I don't know that about the {cat}, sorry."),
        2 => "I'm not sure about that; I can tell you its colour, material, shape or room."
            .to_string(),
        _ => "I can't tell you that, I'm afraid.".to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::oracle::test_scenes::two_chairs;
    use crate::oracle::words::Phrasing;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// Answers for `question` about the target of [`two_chairs`] and about the distractor,
    /// over several seeds.
    fn answers(question: &str) -> (Vec<String>, Vec<String>) {
        let (house, target, distractor) = two_chairs();
        let mut out = (Vec::new(), Vec::new());
        for seed in 0..12 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let t = house.object(target).unwrap();
            let d = house.object(distractor).unwrap();
            out.0.push(answer_information(
                &house,
                t,
                question,
                WordTables::of(Phrasing::Default),
                &mut rng,
            ));
            out.1.push(answer_information(
                &house,
                d,
                question,
                WordTables::of(Phrasing::Default),
                &mut rng,
            ));
        }
        out
    }

    /// Whether `text` names the catalogue value `value` in any word of the default table
    /// (or by its name), as whole words.
    fn says(text: &str, value: &str) -> bool {
        let lower = text.to_lowercase();
        if let Some(colour) = Colour::from_name(value) {
            // Colours: a survey name that fits the catalogue colour's reference paint.
            return crate::oracle::colour_names::fitting_names(
                colour.rgb(),
                crate::oracle::colour_names::NamingHabit::PLAIN,
            )
            .iter()
            .any(|(c, _)| find_word(&lower, c.name).is_some());
        }
        let mut words: Vec<&str> = WordTables::of(Phrasing::Default)
            .all_words()
            .into_iter()
            .filter(|(_, name, _)| *name == value)
            .map(|(_, _, w)| w)
            .collect();
        words.push(value);
        words.iter().any(|w| find_word(&lower, w).is_some())
    }

    fn assert_mentions(question: &str, target_value: &str, distractor_value: &str) {
        let (for_target, for_distractor) = answers(question);
        for a in &for_target {
            assert!(
                says(a, target_value),
                "{question:?} -> {a:?} lacks {target_value}"
            );
            assert!(
                !says(a, distractor_value),
                "{question:?} -> {a:?} has {distractor_value}"
            );
        }
        for a in &for_distractor {
            assert!(
                says(a, distractor_value),
                "{question:?} -> {a:?} lacks {distractor_value}"
            );
            assert!(
                !says(a, target_value),
                "{question:?} -> {a:?} has {target_value}"
            );
        }
    }

    #[test]
    fn specific_questions_answer_the_asked_attribute_of_this_instance() {
        let cases: &[(&[&str], &str, &str)] = &[
            (
                &[
                    "What colour is it?",
                    "What color is the chair?",
                    "Tell me its colour.",
                    "Which hue does it have?",
                ],
                "red",
                "blue",
            ),
            (
                &[
                    "What is it made of?",
                    "What material is the chair?",
                    "which material",
                ],
                "wood",
                "metal",
            ),
            (
                &["Which room is it in?", "In what room is the chair?"],
                "kitchen",
                "living room",
            ),
            (
                &["What shape is it?", "Describe its shape."],
                "round",
                "square",
            ),
            (
                &["How big is it?", "What size is the chair?"],
                "small",
                "large",
            ),
            (
                &[
                    "What texture does it have?",
                    "What pattern is on its surface?",
                ],
                "striped",
                "checkered",
            ),
            (
                &[
                    "What is near it?",
                    "What is next to the chair?",
                    "Which objects are around it?",
                ],
                "sofa",
                "table",
            ),
        ];
        for (questions, t, d) in cases {
            for q in *questions {
                assert_mentions(q, t, d);
            }
        }
    }

    #[test]
    fn nearby_objects_carry_their_own_colour() {
        let (for_target, _) = answers("What is near it?");
        assert!(for_target.iter().all(|a| says(a, "sofa")), "{for_target:?}");
        assert!(
            for_target.iter().any(|a| says(a, "green")),
            "{for_target:?}"
        );
        assert!(!for_target.iter().any(|a| says(a, "red")), "{for_target:?}");
    }

    #[test]
    fn where_gives_room_and_placement() {
        let (for_target, _) = answers("Where is the chair?");
        for a in for_target {
            assert!(says(&a, "kitchen"), "{a}");
            assert!(a.contains("corner") || says(&a, "sofa"), "{a}");
        }
    }

    #[test]
    fn yes_no_questions_start_with_the_verdict_and_give_the_truth() {
        let cases = [
            ("Is it red?", "Yes", "red"),
            ("Is it blue?", "No", "red"),
            ("Is the chair wooden?", "Yes", "wood"),
            ("Is it made of plastic?", "No", "wood"),
            ("Is it in the living room?", "No", "kitchen"),
            ("Is it in the kitchen?", "Yes", "kitchen"),
            ("Is it next to a sofa?", "Yes", "sofa"),
            ("Is it next to a couch?", "Yes", "sofa"),
            ("Is it near a bed?", "No", "sofa"),
            ("Is it a big chair?", "No", "small"),
            ("Does it have stripes?", "Yes", "striped"),
        ];
        for (q, verdict, truth) in cases {
            let (for_target, _) = answers(q);
            for a in for_target {
                assert!(a.starts_with(verdict), "{q:?} -> {a:?}");
                assert!(says(&a, truth), "{q:?} -> {a:?}");
            }
        }
    }

    #[test]
    fn general_questions_combine_attributes_and_room_with_varied_wording() {
        for q in [
            "What does the chair look like?",
            "Describe the target.",
            "Can you tell me more?",
            "hello?",
        ] {
            let (for_target, for_distractor) = answers(q);
            for a in &for_target {
                assert!(says(a, "red") && says(a, "kitchen"), "{q:?} -> {a:?}");
                assert!(!says(a, "blue"), "{a}");
            }
            for a in &for_distractor {
                assert!(says(a, "blue") && says(a, "living room"), "{q:?} -> {a:?}");
            }
            let distinct: std::collections::BTreeSet<&String> = for_target.iter().collect();
            assert!(distinct.len() >= 3, "too little variety: {distinct:?}");
        }
    }

    #[test]
    fn unknown_attributes_get_a_polite_i_do_not_know() {
        for q in [
            "How old is it?",
            "What brand is the chair?",
            "How many legs does it have?",
            "Who owns it?",
        ] {
            let (for_target, _) = answers(q);
            for a in for_target {
                let l = a.to_lowercase();
                assert!(
                    l.contains("don't know") || l.contains("not sure") || l.contains("can't tell"),
                    "{q:?} -> {a:?}"
                );
                assert!(!says(&l, "red"), "{a}");
            }
        }
    }

    #[test]
    fn several_attributes_in_one_question() {
        assert_mentions("What colour and material is it?", "red", "blue");
        assert_mentions("What colour and material is it?", "wood", "metal");
    }

    #[test]
    fn answers_never_contain_numbers() {
        let questions = [
            "What does it look like?",
            "Where is it?",
            "What is near it?",
            "What size is it?",
            "Where exactly is it placed?",
            "How old is it?",
        ];
        for q in questions {
            let (a, b) = answers(q);
            for text in a.iter().chain(b.iter()) {
                assert!(
                    !text.chars().any(|c| c.is_ascii_digit()),
                    "{q:?} -> {text:?}"
                );
            }
        }
    }

    #[test]
    fn requests_are_parsed_into_topics() {
        let parse = |q: &str| parse_request(&tokens(q));
        assert_eq!(
            parse("What colour is it?"),
            (InfoRequest::Topics(vec![InfoTopic::Colour]), false)
        );
        assert_eq!(
            parse("Is it red?"),
            (InfoRequest::Topics(vec![InfoTopic::Colour]), true)
        );
        assert_eq!(parse("What does it look like?").0, InfoRequest::General);
        assert_eq!(parse("How much does it cost?").0, InfoRequest::Unknown);
        assert_eq!(
            parse("Where is it?").0,
            InfoRequest::Topics(vec![InfoTopic::Room, InfoTopic::Placement])
        );
    }
}
