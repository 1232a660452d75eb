//! Candidate descriptions from what the frame shows: visual attributes of the marked object
//! with near-value mistakes, hedges and omissions that grow as the evidence falls; the room
//! guessed from the objects in view; placement and neighbours read from the image. Also the
//! ablation's direct judgment, an independent model with its own errors.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use sain_models::{Attribute, JudgeVerdict, TargetFacts};
use sain_sim::{Category, Colour, Material, Object, RoomType, Shape, SizeClass, Texture};

use crate::config::{DescriptionConfig, JudgeConfig, SimPerceptionConfig};
use crate::frame_truth::{AnalysedFrame, ObjectView};
use crate::room_cues::{centre_depth_m, cues_around, draw_room, room_posterior};
use crate::seeding::{chance, stream, Stream};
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

/// A colour a model plausibly reports instead of `c` (lighting, white balance, shade names).
pub fn colour_confusion(c: Colour) -> &'static [Colour] {
    use Colour::*;
    #[allow(unreachable_patterns)]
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
        _ => &[],
    }
}

/// A material a model plausibly reports instead of `m` (look-alike surfaces).
pub fn material_confusion(m: Material) -> &'static [Material] {
    use Material::*;
    #[allow(unreachable_patterns)]
    match m {
        Wood => &[Plastic, Wicker],
        Metal => &[Plastic, Glass],
        Plastic => &[Metal, Ceramic, Wood],
        Fabric => &[Leather, Wicker],
        Leather => &[Fabric, Plastic],
        Glass => &[Plastic, Metal],
        Ceramic => &[Plastic, Marble],
        Marble => &[Ceramic, Glass],
        Wicker => &[Wood, Fabric],
        _ => &[],
    }
}

/// A shape a model plausibly reports instead of `s` (depends on the viewpoint).
pub fn shape_confusion(s: Shape) -> &'static [Shape] {
    use Shape::*;
    #[allow(unreachable_patterns)]
    match s {
        Rectangular => &[Square, Low, Tall],
        Square => &[Rectangular, Round],
        Round => &[Square],
        Tall => &[Rectangular],
        Low => &[Rectangular],
        _ => &[],
    }
}

/// A size class a model plausibly reports instead of `s` (the neighbouring classes).
pub fn size_confusion(s: SizeClass) -> &'static [SizeClass] {
    use SizeClass::*;
    #[allow(unreachable_patterns)]
    match s {
        Small => &[Medium],
        Medium => &[Small, Large],
        Large => &[Medium],
        _ => &[],
    }
}

/// A texture a model plausibly reports instead of `t`.
pub fn texture_confusion(t: Texture) -> &'static [Texture] {
    use Texture::*;
    #[allow(unreachable_patterns)]
    match t {
        Smooth => &[WoodGrain, Dotted],
        Striped => &[Checkered, Smooth],
        Checkered => &[Striped, Dotted],
        WoodGrain => &[Smooth, Striped],
        Dotted => &[Checkered, Smooth],
        _ => &[],
    }
}

/// Draws one attribute: left out with `p_omit`, wrong with `p_error` (from `confusions`, or
/// any other value), else right; a stated value is hedged with `p_hedge`.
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
        pool.get(rng.random_range(0..pool.len().max(1)))
            .copied()
            .unwrap_or(truth)
    } else {
        truth
    };
    if chance(rng, p_hedge) {
        Perceived::Hedged(value)
    } else {
        Perceived::Stated(value)
    }
}

/// Image-space gap between two boxes, pixels (0 when they overlap).
fn box_gap_px(a: &sain_models::PixelBox, b: &sain_models::PixelBox) -> f32 {
    let du = (a.u_min_px - b.u_max_px)
        .max(b.u_min_px - a.u_max_px)
        .max(0.0);
    let dv = (a.v_min_px - b.v_max_px)
        .max(b.v_min_px - a.v_max_px)
        .max(0.0);
    du.hypot(dv)
}

/// The visible objects near a candidate in the frame: boxes within `nearby_gap_frac` of the
/// image width and depths within `nearby_depth_m`, nearest first.
pub fn visible_neighbours<'a>(
    frame: &'a AnalysedFrame,
    view: &ObjectView,
    config: &DescriptionConfig,
) -> Vec<&'a ObjectView> {
    let max_gap = config.nearby_gap_frac as f32 * frame.truth.instance_ids.width_px() as f32;
    let mut near: Vec<(f32, &ObjectView)> = frame
        .views
        .iter()
        .filter(|v| v.id != view.id && v.category != view.category)
        .filter(|v| (v.distance_m - view.distance_m).abs() <= config.nearby_depth_m)
        .map(|v| (box_gap_px(&v.box_px, &view.box_px), v))
        .filter(|(gap, _)| *gap <= max_gap)
        .collect();
    near.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.id.cmp(&b.1.id)));
    near.into_iter().map(|(_, v)| v).collect()
}

/// Where the candidate is, as the image shows it: "on the wall" for a mounted object, "against
/// the wall" when the background just above it is a surface within `wall_behind_m` behind it,
/// "in the middle of the room" when the background behind it is far; `None` when the image does
/// not tell (nothing visible above it).
pub fn seen_placement(
    frame: &AnalysedFrame,
    object: &Object,
    view: &ObjectView,
    config: &DescriptionConfig,
) -> Option<&'static str> {
    if object.bbox_min_m.z > 0.3 {
        return Some("on the wall");
    }
    let ids = &frame.truth.instance_ids;
    let depth = &frame.truth.depth_m;
    let b = view.box_px.clipped(ids.width_px(), ids.height_px());
    let band = ((b.height_px() * 0.3).max(2.0)) as u32;
    let v1 = b.v_min_px.max(0.0) as u32;
    let v0 = v1.saturating_sub(band);
    let (u0, u1) = (b.u_min_px.max(0.0) as u32, b.u_max_px.max(0.0) as u32);
    let mut behind: Vec<f32> = Vec::new();
    for v in v0..v1 {
        for u in u0..u1 {
            if ids.get(u, v) == Some(0) {
                if let Some(d) = depth.get_m(u, v).filter(|d| d.is_finite()) {
                    behind.push(d);
                }
            }
        }
    }
    if behind.len() < 4 {
        return None;
    }
    let mid = behind.len() / 2;
    let (_, m, _) = behind.select_nth_unstable_by(mid, f32::total_cmp);
    let gap_m = f64::from(*m) - view.distance_m;
    if gap_m <= config.wall_behind_m {
        Some("against the wall")
    } else if gap_m >= 1.5 {
        Some("in the middle of the room")
    } else {
        None
    }
}

/// Perceives an object in a frame: category (a look-alike of `queried` may be named instead),
/// visual attributes from its annotation with evidence-dependent near-value mistakes, the room
/// guessed from the objects in view, placement and neighbours from the frame. With
/// `allow_hedge = false` hedges become plain statements (a model forced to commit).
pub fn perceive(
    config: &SimPerceptionConfig,
    frame: &AnalysedFrame,
    object: &Object,
    view: &ObjectView,
    queried: Option<Category>,
    allow_hedge: bool,
    rng: &mut ChaCha8Rng,
) -> PerceivedObject {
    let d: &DescriptionConfig = &config.description;
    let miss = (1.0 - view.evidence).clamp(0.0, 1.0);
    let p_error = |near: f64| near + (d.error_far - near).max(0.0) * miss;
    let p_hedge = if allow_hedge { d.hedge_max * miss } else { 0.0 };
    let omit_minor = (d.omit_minor_near + d.omit_max * miss).min(1.0);
    let omit_major = (d.omit_major_near + 0.5 * d.omit_max * miss).min(1.0);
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
    let colour = draw(
        rng,
        a.colour,
        Colour::ALL,
        colour_confusion(a.colour),
        p_error(d.colour_error_near),
        p_hedge,
        0.0,
    );
    let material = draw(
        rng,
        a.material,
        Material::ALL,
        material_confusion(a.material),
        p_error(d.material_error_near),
        p_hedge,
        omit_major,
    );
    let shape = draw(
        rng,
        a.shape,
        Shape::ALL,
        shape_confusion(a.shape),
        p_error(d.shape_error_near),
        p_hedge,
        omit_major,
    );
    let size = draw(
        rng,
        a.size,
        SizeClass::ALL,
        size_confusion(a.size),
        p_error(d.size_error_near),
        p_hedge,
        omit_minor,
    );
    let texture = draw(
        rng,
        a.texture,
        Texture::ALL,
        texture_confusion(a.texture),
        p_error(d.texture_error_near),
        p_hedge,
        omit_minor,
    );
    // The room: the model's own guess from this object and what is around it in the frame.
    let mut room_rng = stream(
        config.seed,
        frame.truth.frame_id,
        Stream::DescribeRoom,
        u64::from(view.id.0),
        u64::from(allow_hedge),
    );
    let posterior = room_posterior(
        &cues_around(frame, view, d.nearby_depth_m),
        centre_depth_m(frame),
        &config.scene,
        &mut room_rng,
    );
    let room_type = draw_room(&posterior, config.scene.describe_sharpness, &mut room_rng);
    let room = if chance(rng, p_hedge) {
        Perceived::Hedged(room_type)
    } else {
        Perceived::Stated(room_type)
    };
    let placement = match seen_placement(frame, object, view, d) {
        Some(p) if !chance(rng, (d.omit_placement + d.omit_max * miss).min(1.0)) => {
            Perceived::Stated(p.to_string())
        }
        _ => Perceived::Omitted,
    };
    let mut nearby = Vec::new();
    for n in visible_neighbours(frame, view, d) {
        if nearby.len() >= d.max_nearby {
            break;
        }
        if chance(rng, omit_minor) {
            continue;
        }
        let named = if chance(rng, d.nearby_confusion * (1.0 - n.evidence * 0.5)) {
            config
                .detection
                .look_alikes
                .iter()
                .find_map(|l| {
                    if l.a == n.category {
                        Some(l.b)
                    } else if l.b == n.category {
                        Some(l.a)
                    } else {
                        None
                    }
                })
                .unwrap_or(n.category)
        } else {
            n.category
        };
        if !nearby.contains(&named) {
            nearby.push(named);
        }
    }
    PerceivedObject {
        category,
        colour,
        material,
        shape,
        size,
        texture,
        room,
        placement,
        nearby,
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
        Perceived::Stated(m) => lead.push(m.adjective()),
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
        out.push(format!("It is {pl}"));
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

/// What the direct judge made of one target fact.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum FactCheck {
    /// Not looked at (ignored, not perceived, or a value the judge does not know).
    Skipped,
    /// Agrees with what it saw.
    Match,
    /// Contradicts what it saw.
    Mismatch,
}

fn check_value<T: Copy + PartialEq>(
    perceived: &Perceived<T>,
    parse: impl Fn(&str) -> Option<T>,
    lenient: impl Fn(T, T) -> bool,
    value: &str,
    negated: bool,
) -> FactCheck {
    let (Perceived::Stated(seen) | Perceived::Hedged(seen)) = perceived else {
        return FactCheck::Skipped;
    };
    let Some(wanted) = parse(value) else {
        return FactCheck::Skipped;
    };
    let same = *seen == wanted || lenient(*seen, wanted);
    match (same, negated) {
        (true, false) | (false, true) => FactCheck::Match,
        _ => FactCheck::Mismatch,
    }
}

/// The direct judgment of the `no-similarity-verifier` ablation: an independent model that
/// looks once, from a coarser view, at the marked object and answers whether it is the target
/// (see [`JudgeConfig`]). It does not use the similarity scorer: it checks the target facts it
/// attends to against what it saw, counts near colours as matches, and leans to "yes".
pub fn judge(
    config: &SimPerceptionConfig,
    frame: &AnalysedFrame,
    object: &Object,
    view: &ObjectView,
    target: Option<Category>,
    facts: &TargetFacts,
    rng: &mut ChaCha8Rng,
) -> (JudgeVerdict, String) {
    let j: &JudgeConfig = &config.judge;
    let mut coarse = view.clone();
    coarse.evidence = (view.evidence * j.view_evidence_scale).clamp(0.0, 1.0);
    let seen = perceive(config, frame, object, &coarse, target, false, rng);
    let description = describe_text(&seen, rng);
    if let Some(t) = target.filter(|t| *t != seen.category) {
        let look_alike = config.look_alike_rate(seen.category, t) > 0.0;
        if !(look_alike && chance(rng, j.look_alike_yes)) {
            return (
                JudgeVerdict::No,
                format!("I see: {description} It is not a {}.", t.name()),
            );
        }
    }
    let (mut matches, mut mismatches) = (0usize, 0usize);
    for fact in &facts.facts {
        if chance(rng, j.ignore_attribute) {
            continue;
        }
        let v = fact.value.as_str();
        let n = fact.negated;
        let check = match fact.attribute {
            Attribute::Colour => check_value(
                &seen.colour,
                Colour::from_name,
                |a, b| colour_confusion(b).contains(&a),
                v,
                n,
            ),
            Attribute::Material => {
                check_value(&seen.material, Material::from_name, |_, _| false, v, n)
            }
            Attribute::Shape => check_value(&seen.shape, Shape::from_name, |_, _| false, v, n),
            Attribute::Size => check_value(&seen.size, SizeClass::from_name, |_, _| false, v, n),
            Attribute::Texture => {
                check_value(&seen.texture, Texture::from_name, |_, _| false, v, n)
            }
            Attribute::Room => check_value(&seen.room, RoomType::from_name, |_, _| false, v, n),
            // Neighbours and placement: the judge glances at them only when it saw them.
            Attribute::Nearby => match Category::from_name(v) {
                Some(c) if seen.nearby.contains(&c) != n => FactCheck::Match,
                _ => FactCheck::Skipped,
            },
            _ => FactCheck::Skipped,
        };
        match check {
            FactCheck::Match => matches += 1,
            FactCheck::Mismatch => mismatches += 1,
            FactCheck::Skipped => {}
        }
    }
    let verdict = match mismatches {
        0 if coarse.evidence < j.uncertain_below_evidence && chance(rng, j.uncertain_rate) => {
            JudgeVerdict::Uncertain
        }
        0 => JudgeVerdict::Yes,
        1 if chance(rng, j.one_mismatch_yes) => JudgeVerdict::Yes,
        _ => JudgeVerdict::No,
    };
    (
        verdict,
        format!("I see: {description} Details matching the target: {matches}, not matching: {mismatches}."),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame_truth::analyse;
    use crate::frame_truth::tests::{scene, small_camera, truth_at};
    use crate::seeding::{stream, Stream};
    use sain_models::{AnswerToFactsRequest, BuiltinLanguage, Language};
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
            &f,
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
