//! Candidate descriptions with attribute mistakes, hedges and omissions that grow as the
//! evidence falls, and the ablation's direct judgment built on them.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use sain_models::{BuiltinLanguage, JudgeVerdict, Language, SimilarityRequest, TargetFacts};
use sain_sim::{Category, Colour, House, Material, Object, RoomType, Shape, SizeClass, Texture};

use crate::config::{DescriptionConfig, SimPerceptionConfig};
use crate::frame_truth::ObjectView;
use crate::seeding::chance;

/// How one attribute came out of the noisy perception.
#[derive(Debug, Clone, PartialEq)]
pub enum Perceived<T> {
    /// Stated plainly (right or wrong).
    Stated(T),
    /// Stated with a hedge ("possibly").
    Hedged(T),
    /// Left out.
    Omitted,
}

impl<T> Perceived<T> {
    fn map<U>(self, f: impl FnOnce(T) -> U) -> Perceived<U> {
        match self {
            Perceived::Stated(x) => Perceived::Stated(f(x)),
            Perceived::Hedged(x) => Perceived::Hedged(f(x)),
            Perceived::Omitted => Perceived::Omitted,
        }
    }
}

/// What the simulated VLM perceived about one object.
#[derive(Debug, Clone, PartialEq)]
pub struct PerceivedObject {
    /// The category it names.
    pub category: Category,
    /// Colour.
    pub colour: Perceived<Colour>,
    /// Material.
    pub material: Perceived<Material>,
    /// Shape.
    pub shape: Perceived<Shape>,
    /// Size.
    pub size: Perceived<SizeClass>,
    /// Texture.
    pub texture: Perceived<Texture>,
    /// Room (type of the room the object is in).
    pub room: Perceived<RoomType>,
    /// Placement text from the annotation.
    pub placement: Perceived<String>,
    /// Neighbour categories.
    pub nearby: Vec<Category>,
}

/// A colour a model plausibly reports instead of `c`.
fn colour_confusion(c: Colour) -> &'static [Colour] {
    use Colour::*;
    match c {
        White => &[Beige, Grey, Silver],
        Black => &[Navy, DarkBrown, Grey],
        Grey => &[Silver, White, Black],
        Brown => &[DarkBrown, Beige, Orange],
        DarkBrown => &[Brown, Black],
        Beige => &[White, Brown, Yellow],
        Red => &[Orange, Pink, DarkBrown],
        Blue => &[Navy, Purple, Grey],
        Navy => &[Blue, Black],
        Green => &[Grey, Blue, Yellow],
        Yellow => &[Beige, Orange],
        Orange => &[Red, Yellow, Brown],
        Pink => &[Red, Purple, Beige],
        Purple => &[Blue, Pink, Navy],
        Silver => &[Grey, White],
    }
}

/// Draws one attribute: wrong with `p_error` (from `confusions`, or any other value), else
/// hedged with `p_hedge`, else right.
fn draw<T: Copy + PartialEq>(
    rng: &mut ChaCha8Rng,
    truth: T,
    all: &[T],
    confusions: &[T],
    p_error: f64,
    p_hedge: f64,
    p_omit: f64,
) -> Perceived<T> {
    if chance(rng, p_omit) {
        return Perceived::Omitted;
    }
    let value = if chance(rng, p_error) {
        let pool: Vec<T> = if confusions.is_empty() {
            all.iter().copied().filter(|x| *x != truth).collect()
        } else {
            confusions.to_vec()
        };
        if pool.is_empty() {
            truth
        } else {
            pool.get(rng.random_range(0..pool.len()))
                .copied()
                .unwrap_or(truth)
        }
    } else {
        truth
    };
    if chance(rng, p_hedge) {
        Perceived::Hedged(value)
    } else {
        Perceived::Stated(value)
    }
}

/// Perceives an object: category (a look-alike of `queried` may be named instead), attributes
/// with evidence-dependent mistakes. With `allow_hedge = false` hedges become plain statements
/// (a model forced to commit, as in the direct judgment).
pub fn perceive(
    config: &SimPerceptionConfig,
    house: &House,
    object: &Object,
    view: &ObjectView,
    queried: Option<Category>,
    allow_hedge: bool,
    rng: &mut ChaCha8Rng,
) -> PerceivedObject {
    let d: &DescriptionConfig = &config.description;
    let miss = 1.0 - view.evidence;
    let p_error = d.error_near + (d.error_far - d.error_near) * miss;
    let p_hedge = if allow_hedge { d.hedge_max * miss } else { 0.0 };
    let p_omit = d.omit_max * miss;
    let a = &object.annotation;
    let category = match queried {
        Some(q) if q != a.category => {
            let r = config.look_alike_rate(a.category, q);
            if chance(rng, r * d.category_confusion_scale * miss) {
                q
            } else {
                a.category
            }
        }
        _ => a.category,
    };
    let room_type = house.room(object.room).map_or(a.room_type, |r| r.room_type);
    let room = if chance(rng, d.room_error_max * miss) {
        let others: Vec<RoomType> = RoomType::ALL
            .iter()
            .copied()
            .filter(|r| *r != room_type)
            .collect();
        others
            .get(rng.random_range(0..others.len().max(1)))
            .copied()
            .unwrap_or(room_type)
    } else {
        room_type
    };
    let colour = draw(
        rng,
        a.colour,
        Colour::ALL,
        colour_confusion(a.colour),
        p_error,
        p_hedge,
        0.0,
    );
    let material = draw(
        rng,
        a.material,
        Material::ALL,
        &[],
        p_error,
        p_hedge,
        p_omit * 0.5,
    );
    let shape = draw(
        rng,
        a.shape,
        Shape::ALL,
        &[],
        p_error,
        p_hedge,
        p_omit * 0.5,
    );
    let size = draw(rng, a.size, SizeClass::ALL, &[], p_error, p_hedge, p_omit);
    let texture = draw(rng, a.texture, Texture::ALL, &[], p_error, p_hedge, p_omit);
    let placement = if chance(rng, p_omit) {
        Perceived::Omitted
    } else {
        Perceived::Stated(a.placement.clone())
    };
    let nearby = a
        .nearby
        .iter()
        .copied()
        .take(d.max_nearby)
        .filter(|_| !chance(rng, p_omit))
        .collect();
    PerceivedObject {
        category,
        colour,
        material,
        shape,
        size,
        texture,
        room: if allow_hedge && chance(rng, p_hedge) {
            Perceived::Hedged(room)
        } else {
            Perceived::Stated(room)
        },
        placement,
        nearby,
    }
}

fn material_adjective(m: Material) -> &'static str {
    match m {
        Material::Wood => "wooden",
        other => other.name(),
    }
}

/// The description text of a perceived object, worded like a VLM's answer.
pub fn describe_text(p: &PerceivedObject, rng: &mut ChaCha8Rng) -> String {
    let mut lead: Vec<&str> = Vec::new();
    let mut sentences: Vec<String> = Vec::new();
    let hedge = |rng: &mut ChaCha8Rng| {
        ["possibly", "probably", "perhaps"]
            .get(rng.random_range(0..3))
            .copied()
            .unwrap_or("possibly")
    };
    let size = p.size.clone().map(|s| s.name());
    if let Perceived::Stated(s) = size {
        lead.push(s);
    }
    match p.colour {
        Perceived::Stated(c) => lead.push(c.name()),
        Perceived::Hedged(c) => {
            let h = hedge(rng);
            sentences.push(format!("Its colour is {h} {}", c.name()));
        }
        Perceived::Omitted => {}
    }
    match p.material {
        Perceived::Stated(m) => lead.push(material_adjective(m)),
        Perceived::Hedged(m) => {
            let h = hedge(rng);
            sentences.push(format!("It is {h} made of {}", m.name()));
        }
        Perceived::Omitted => {}
    }
    let first_word = lead.first().copied().unwrap_or(p.category.name());
    let article = if first_word.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "An"
    } else {
        "A"
    };
    let mut first = format!("{article} {}", lead.join(" "));
    if !lead.is_empty() {
        first.push(' ');
    }
    first.push_str(p.category.name());
    let mut out = vec![first.replace("  ", " ")];
    match p.shape {
        Perceived::Stated(s) => out.push(format!("It is {}", s.name())),
        Perceived::Hedged(s) => {
            let h = hedge(rng);
            out.push(format!("It looks {h} {}", s.name()));
        }
        Perceived::Omitted => {}
    }
    if let Perceived::Hedged(s) = p.size {
        let h = hedge(rng);
        out.push(format!("It is {h} {}", s.name()));
    }
    match p.texture {
        Perceived::Stated(t) => out.push(format!("It has a {} surface", t.name())),
        Perceived::Hedged(t) => {
            let h = hedge(rng);
            out.push(format!("Its surface is {h} {}", t.name()))
        }
        Perceived::Omitted => {}
    }
    out.extend(sentences);
    if let Perceived::Stated(pl) = &p.placement {
        out.push(format!("It stands {pl}"));
    }
    match p.room {
        Perceived::Stated(r) => out.push(format!("It is in the {}", r.name())),
        Perceived::Hedged(r) => {
            let h = hedge(rng);
            out.push(format!("It is {h} in the {}", r.name()));
        }
        Perceived::Omitted => {}
    }
    if !p.nearby.is_empty() {
        let names: Vec<String> = p
            .nearby
            .iter()
            .map(|c| format!("the {}", c.name()))
            .collect();
        out.push(format!("It is next to {}", names.join(" and ")));
    }
    let mut text = out.join(". ");
    text.push('.');
    text
}

/// The text when the marked region shows no object.
pub const NOTHING_MARKED: &str =
    "The marked region shows part of a wall or the floor; no object is clearly visible.";

/// The direct judgment: a committed description scored against the facts with the built-in
/// similarity, then yes / uncertain / no by the configured thresholds.
pub fn judge(
    config: &DescriptionConfig,
    language: &BuiltinLanguage,
    description: &str,
    facts: &TargetFacts,
) -> (JudgeVerdict, String) {
    let score = language
        .similarity(&SimilarityRequest {
            evidence: description.to_string(),
            facts: facts.clone(),
        })
        .map_or(0.5, |s| s.score);
    let verdict = if score >= config.judge_yes_min {
        JudgeVerdict::Yes
    } else if score < config.judge_no_below {
        JudgeVerdict::No
    } else {
        JudgeVerdict::Uncertain
    };
    (
        verdict,
        format!("I see: {description} Match with the target: {score:.2}."),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame_truth::analyse;
    use crate::frame_truth::tests::{scene, small_camera, truth_at};
    use crate::seeding::{stream, Stream};
    use sain_models::{AnswerToFactsRequest, Attribute};
    use sain_sim::ObjectId;

    fn description(
        evidence_override: Option<f64>,
        seed: u64,
        config: &SimPerceptionConfig,
    ) -> (String, Colour) {
        let house = scene();
        let f = analyse(
            truth_at(&house, 0.5, 0.0, 1),
            &house,
            &small_camera(),
            &config.visibility,
        );
        let mut view = f.view(ObjectId(1)).unwrap().clone();
        if let Some(e) = evidence_override {
            view.evidence = e;
        }
        let object = house.object(ObjectId(1)).unwrap();
        let mut rng = stream(seed, 1, Stream::Describe, 1, 0);
        let p = perceive(
            config,
            &house,
            object,
            &view,
            Some(Category::Chair),
            true,
            &mut rng,
        );
        (describe_text(&p, &mut rng), object.annotation.colour)
    }

    #[test]
    fn clean_description_parses_back_to_the_annotation() {
        let (text, _) = description(None, 0, &SimPerceptionConfig::oracle_like());
        let lang = BuiltinLanguage::new();
        let facts = lang
            .answer_to_facts(&AnswerToFactsRequest {
                answer: text.clone(),
                question: None,
                category: Some("chair".into()),
            })
            .unwrap();
        assert_eq!(
            facts.values(Attribute::Colour).collect::<Vec<_>>(),
            vec!["red"],
            "{text}"
        );
        assert_eq!(
            facts.values(Attribute::Material).collect::<Vec<_>>(),
            vec!["wood"],
            "{text}"
        );
        assert_eq!(
            facts.values(Attribute::Room).collect::<Vec<_>>(),
            vec!["living room"],
            "{text}"
        );
        assert_eq!(
            facts.values(Attribute::Shape).collect::<Vec<_>>(),
            vec!["rectangular"],
            "{text}"
        );
    }

    #[test]
    fn low_evidence_makes_more_colour_mistakes() {
        let cfg = SimPerceptionConfig::default();
        let lang = BuiltinLanguage::new();
        let wrong_rate = |e: f64| {
            let mut wrong = 0;
            for seed in 0..200 {
                let (text, truth) = description(Some(e), seed, &cfg);
                let f = lang
                    .answer_to_facts(&AnswerToFactsRequest {
                        answer: text,
                        question: None,
                        category: Some("chair".into()),
                    })
                    .unwrap();
                if f.values(Attribute::Colour).all(|c| c != truth.name()) {
                    wrong += 1;
                }
            }
            wrong
        };
        let near = wrong_rate(1.0);
        let far = wrong_rate(0.1);
        assert!(near < 25, "near {near}/200");
        assert!(far > near + 20, "far {far} near {near}");
    }
}
