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

use super::phrasing::{chance, join_list, pick, pick_index, with_article};
use super::text::{contains_any, mentioned_values, starts_with, tokens, without_leading_fillers};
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

/// The target's facts in speakable form.
struct Facts<'a> {
    object: &'a Object,
    house: &'a House,
}

impl Facts<'_> {
    fn category(&self) -> &'static str {
        self.object.annotation.category.name()
    }
    fn colour(&self) -> &'static str {
        self.object.annotation.colour.name()
    }
    fn material(&self) -> &'static str {
        self.object.annotation.material.name()
    }
    fn material_adjective(&self) -> &'static str {
        material_adjective(self.object.annotation.material)
    }
    fn texture(&self) -> &'static str {
        self.object.annotation.texture.name()
    }
    fn shape(&self) -> &'static str {
        self.object.annotation.shape.name()
    }
    fn size(&self) -> &'static str {
        self.object.annotation.size.name()
    }
    fn room(&self) -> &'static str {
        self.object.annotation.room_type.name()
    }
    fn placement(&self) -> Option<&str> {
        let p = self.object.annotation.placement.trim();
        (!p.is_empty() && !p.chars().any(|c| c.is_ascii_digit())).then_some(p)
    }

    /// Nearby objects as "a brown table", nearest first, at most `max`.
    fn nearby(&self, max: usize) -> Vec<String> {
        self.object
            .annotation
            .nearby
            .iter()
            .take(max)
            .map(|category| match self.nearest_other(*category) {
                Some(o) => with_article(&format!(
                    "{} {}",
                    o.annotation.colour.name(),
                    category.name()
                )),
                None => with_article(category.name()),
            })
            .collect()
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

/// The adjective of a material ("wooden" for wood).
pub(crate) fn material_adjective(material: Material) -> &'static str {
    match material {
        Material::Wood => "wooden",
        other => other.name(),
    }
}

/// The adjective of a size class ("medium-sized" for medium).
fn size_adjective(size: SizeClass) -> &'static str {
    match size {
        SizeClass::Medium => "medium-sized",
        other => other.name(),
    }
}

/// Answers an information question about `target`.
pub(crate) fn answer_information<R: Rng>(
    house: &House,
    target: &Object,
    question: &str,
    rng: &mut R,
) -> String {
    let all = tokens(question);
    let words = without_leading_fillers(&all);
    let facts = Facts {
        object: target,
        house,
    };
    let (request, yes_no) = parse_request(words);
    match request {
        InfoRequest::General => describe(&facts, rng),
        InfoRequest::Unknown => dont_know(&facts, rng),
        InfoRequest::Topics(topics) => {
            let mut topics = topics;
            // "Where is it?" names both room and placement; keep them together.
            if topics.contains(&InfoTopic::Room) && topics.contains(&InfoTopic::Placement) {
                topics.retain(|t| *t != InfoTopic::Placement);
                let parts: Vec<String> = topics
                    .iter()
                    .map(|t| {
                        if *t == InfoTopic::Room {
                            where_answer(&facts, rng)
                        } else {
                            topic_answer(&facts, *t, words, yes_no, rng)
                        }
                    })
                    .collect();
                return parts.join(" ");
            }
            let parts: Vec<String> = topics
                .iter()
                .map(|t| topic_answer(&facts, *t, words, yes_no, rng))
                .collect();
            parts.join(" ")
        }
    }
}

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

fn topic_answer<R: Rng>(
    f: &Facts,
    topic: InfoTopic,
    words: &[String],
    yes_no: bool,
    rng: &mut R,
) -> String {
    let a = &f.object.annotation;
    let cat = f.category();
    match topic {
        InfoTopic::Colour => {
            let v = verdict(words, yes_no, COLOUR_WORDS, a.colour);
            let s = match pick_index(rng, 4) {
                0 => format!("It is {}.", f.colour()),
                1 => format!("The {cat} is {}.", f.colour()),
                2 => format!("Its colour is {}.", f.colour()),
                _ => format!("It's mostly {}.", f.colour()),
            };
            with_verdict(v, s)
        }
        InfoTopic::Material => {
            let v = verdict(words, yes_no, MATERIAL_WORDS, a.material);
            let s = match pick_index(rng, 3) {
                0 => format!("It is made of {}.", f.material()),
                1 => format!("The {cat} is {}.", f.material_adjective()),
                _ => format!("It's {} one.", with_article(f.material_adjective())),
            };
            with_verdict(v, s)
        }
        InfoTopic::Texture => {
            let v = verdict(words, yes_no, TEXTURE_WORDS, a.texture);
            let s = match pick_index(rng, 3) {
                0 => format!("It has {} surface.", with_article(f.texture())),
                1 => format!("Its surface is {}.", f.texture()),
                _ => format!("The {cat} has {} finish.", with_article(f.texture())),
            };
            with_verdict(v, s)
        }
        InfoTopic::Shape => {
            let v = verdict(words, yes_no, SHAPE_WORDS, a.shape);
            let s = match a.shape {
                Shape::Tall => {
                    pick(rng, &["It is tall and narrow.", "It's a tall, narrow one."]).to_string()
                }
                Shape::Low => {
                    pick(rng, &["It is low and wide.", "It's a low, wide one."]).to_string()
                }
                _ => match pick_index(rng, 3) {
                    0 => format!("It is {}.", f.shape()),
                    1 => format!("It has {} shape.", with_article(f.shape())),
                    _ => format!("The {cat} is {} in shape.", f.shape()),
                },
            };
            with_verdict(v, s)
        }
        InfoTopic::Size => {
            let v = verdict(words, yes_no, SIZE_WORDS, a.size);
            let s = match a.size {
                SizeClass::Medium => {
                    pick(rng, &["It is medium-sized.", "It's of medium size."]).to_string()
                }
                _ => match pick_index(rng, 3) {
                    0 => format!("It is {}.", f.size()),
                    1 => format!("It's {} {cat}.", with_article(f.size())),
                    _ => format!("The {cat} is fairly {}.", f.size()),
                },
            };
            with_verdict(v, s)
        }
        InfoTopic::Room => {
            let v = verdict(words, yes_no, ROOM_WORDS, a.room_type);
            with_verdict(v, room_sentence(f, rng))
        }
        InfoTopic::Placement => match f.placement() {
            Some(p) => match pick_index(rng, 3) {
                0 => format!("It is {p}."),
                1 => format!("It stands {p} in the {}.", f.room()),
                _ => format!("The {cat} is {p}."),
            },
            None => room_sentence(f, rng),
        },
        InfoTopic::Nearby => nearby_answer(f, words, yes_no, rng),
    }
}

fn room_sentence<R: Rng>(f: &Facts, rng: &mut R) -> String {
    let room = f.room();
    match pick_index(rng, 4) {
        0 => format!("It is in the {room}."),
        1 => format!("You can find it in the {room}."),
        2 => format!("The {} is in the {room}.", f.category()),
        _ => format!("It's in the {room}."),
    }
}

fn where_answer<R: Rng>(f: &Facts, rng: &mut R) -> String {
    let room = f.room();
    match f.placement() {
        Some(p) => match pick_index(rng, 3) {
            0 => format!("It is in the {room}, {p}."),
            1 => format!("Look in the {room}: it is {p}."),
            _ => format!("The {} is in the {room}, {p}.", f.category()),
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
    let near = f.nearby(3);
    if yes_no {
        if let [one] = asked.as_slice() {
            return if f.object.annotation.nearby.contains(one) {
                format!("Yes, there is {} next to it.", with_article(one.name()))
            } else if near.is_empty() {
                format!("No, there is no {} right next to it.", one.name())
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

/// A description combining several attributes and the room.
fn describe<R: Rng>(f: &Facts, rng: &mut R) -> String {
    let cat = f.category();
    let room = f.room();
    let colour = f.colour();
    let madj = f.material_adjective();
    let shape = f.shape();
    let noun = pick(rng, &["one", "piece", "unit"]);
    let caption = caption_phrase(f);
    let templates = if caption.is_some() { 5 } else { 4 };
    let mut text = match pick_index(rng, templates) {
        0 => format!(
            "The {cat} is {}, {shape}, {madj} {noun} in the {room}.",
            with_article(colour)
        ),
        1 => format!(
            "It is {} {colour} {madj} {cat} in the {room}.",
            with_article(size_adjective(f.object.annotation.size))
        ),
        2 => format!(
            "Look for {} {cat} made of {}; it is {shape} and has {} surface. It is in the {room}.",
            with_article(colour),
            f.material(),
            with_article(f.texture())
        ),
        3 => format!("It's {colour} and {madj}, {shape}, and it stands in the {room}."),
        _ => {
            let c = caption.unwrap_or_default();
            let mut t = format!("It is {c}");
            if !c.contains(room) {
                t.push_str(&format!(" in the {room}"));
            }
            t.push('.');
            let mut missing: Vec<String> = Vec::new();
            if !c.contains(colour) {
                missing.push(colour.to_string());
            }
            if !c.contains(madj) && !c.contains(f.material()) {
                missing.push(madj.to_string());
            }
            if !c.contains(shape) {
                missing.push(shape.to_string());
            }
            if !missing.is_empty() {
                t.push_str(&format!(" It is {}.", join_list(&missing)));
            }
            t
        }
    };
    if chance(rng, 0.5) {
        if let Some(p) = f.placement() {
            text.push_str(&format!(" It is {p}."));
        }
    } else if let Some(first) = f.nearby(1).first() {
        text.push_str(&format!(" It is next to {first}."));
    }
    text
}

/// The caption as a noun phrase ("a white front-loading washing machine"), when it is usable
/// (not empty, no digits).
fn caption_phrase(f: &Facts) -> Option<String> {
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
    let mut words = c.split_whitespace();
    let first = words.next()?;
    let rest: Vec<&str> = words.collect();
    let first = match first {
        "A" | "An" | "The" => first.to_lowercase(),
        other => other.to_string(),
    };
    let phrase = std::iter::once(first.as_str())
        .chain(rest.iter().copied())
        .collect::<Vec<_>>()
        .join(" ");
    let starts_with_article = ["a ", "an ", "the "].iter().any(|a| phrase.starts_with(a));
    Some(if starts_with_article {
        phrase
    } else {
        with_article(&phrase)
    })
}

fn dont_know<R: Rng>(f: &Facts, rng: &mut R) -> String {
    match pick_index(rng, 4) {
        0 => "Sorry, I don't know that.".to_string(),
        1 => format!("I don't know that about the {}, sorry.", f.category()),
        2 => "I'm not sure about that; I can tell you its colour, material, shape or room."
            .to_string(),
        _ => "I can't tell you that, I'm afraid.".to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::oracle::test_scenes::two_chairs;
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
            out.0
                .push(answer_information(&house, t, question, &mut rng));
            out.1
                .push(answer_information(&house, d, question, &mut rng));
        }
        out
    }

    fn assert_mentions(question: &str, target_value: &str, distractor_value: &str) {
        let (for_target, for_distractor) = answers(question);
        for a in &for_target {
            let l = a.to_lowercase();
            assert!(
                l.contains(target_value),
                "{question:?} -> {a:?} lacks {target_value}"
            );
            assert!(
                !l.contains(distractor_value),
                "{question:?} -> {a:?} has {distractor_value}"
            );
        }
        for a in &for_distractor {
            let l = a.to_lowercase();
            assert!(
                l.contains(distractor_value),
                "{question:?} -> {a:?} lacks {distractor_value}"
            );
            assert!(
                !l.contains(target_value),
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
            (
                &["Where is it?", "Where is the chair located?"],
                "corner",
                "north wall",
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
        assert!(
            for_target.iter().all(|a| a.contains("green sofa")),
            "{for_target:?}"
        );
    }

    #[test]
    fn where_gives_room_and_placement() {
        let (for_target, _) = answers("Where is the chair?");
        for a in for_target {
            assert!(a.contains("kitchen") && a.contains("corner"), "{a}");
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
                assert!(a.to_lowercase().contains(truth), "{q:?} -> {a:?}");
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
                assert!(a.contains("red") && a.contains("kitchen"), "{q:?} -> {a:?}");
                assert!(a.contains("wood") || a.contains("round"), "{q:?} -> {a:?}");
                assert!(!a.contains("blue"), "{a}");
            }
            for a in &for_distractor {
                assert!(
                    a.contains("blue") && a.contains("living room"),
                    "{q:?} -> {a:?}"
                );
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
                assert!(!l.contains("red"), "{a}");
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
