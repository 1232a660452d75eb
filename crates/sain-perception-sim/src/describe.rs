//! Candidate descriptions from what the frame shows: visual attributes of the marked object
//! with near-value mistakes, hedges and omissions that grow as the evidence falls; the room
//! guessed from the objects in view; placement and neighbours read from the image. Also the
//! ablation's direct judgment, an independent model with its own errors.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use sain_models::MarkedRegion;
use sain_models::{Attribute, JudgeVerdict, TargetFacts};
use sain_sim::{Category, Material, Object, RoomType, Shape, SizeClass, Texture};
use sain_types::{LabColour, RgbImage};

use crate::colour::read_region_colour;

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
    /// Colour, in this backend's colour names ([`crate::colour`]).
    pub colour: Perceived<&'static str>,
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

/// A model's lasting belief about one attribute of one object: the truth, or with
/// `p_wrong` a look-alike value (from `confusions`, or any other) that it keeps seeing every
/// time. Drawn from the object's own stream, so every frame of the object shares it.
fn belief<T: Copy + PartialEq>(
    object_rng: &mut ChaCha8Rng,
    truth: T,
    all: &[T],
    confusions: &[T],
    p_wrong: f64,
) -> T {
    if !chance(object_rng, p_wrong) {
        return truth;
    }
    let pool: Vec<T> = if confusions.is_empty() {
        all.iter().copied().filter(|x| *x != truth).collect()
    } else {
        confusions.to_vec()
    };
    pool.get(object_rng.random_range(0..pool.len().max(1)))
        .copied()
        .unwrap_or(truth)
}

/// One view of an attribute: left out with `p_omit`; else a guess among all values with
/// `p_guess` (the view shows too little), or the object's lasting `belief`; hedged with
/// `p_hedge`.
fn view_of<T: Copy>(
    rng: &mut ChaCha8Rng,
    belief: T,
    all: &[T],
    p_guess: f64,
    p_hedge: f64,
    p_omit: f64,
) -> Perceived<T> {
    if chance(rng, p_omit) {
        return Perceived::Omitted;
    }
    let value = if chance(rng, p_guess) {
        all.get(rng.random_range(0..all.len().max(1)))
            .copied()
            .unwrap_or(belief)
    } else {
        belief
    };
    if chance(rng, p_hedge) {
        Perceived::Hedged(value)
    } else {
        Perceived::Stated(value)
    }
}

/// The material this backend expects of a category when the frame does not show it (its own
/// commonsense, not the object's annotation).
pub fn usual_material(category: Category) -> Material {
    use Category::*;
    match category {
        Armchair | Sofa | Bed => Material::Fabric,
        Toilet | Sink | Bathtub | Plant => Material::Ceramic,
        Refrigerator | Oven | WashingMachine | Lamp => Material::Metal,
        Tv => Material::Plastic,
        Mirror => Material::Glass,
        _ => Material::Wood,
    }
}

/// The pixels a description looks at: the image passed in and the marked region.
#[derive(Debug, Clone, Copy)]
pub struct RegionPixels<'a> {
    /// The colour image of the frame.
    pub rgb: &'a RgbImage,
    /// The marked region (box and mask).
    pub region: &'a MarkedRegion,
}

/// Which attribute an object-level belief is about (keys the object's stream).
#[derive(Debug, Clone, Copy)]
enum BeliefKey {
    Colour = 1,
    Material,
    Shape,
    Size,
    Texture,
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

/// The colour of the marked region as this backend names it: the region's dominant pixel
/// colour, moved by the object's lasting misjudgement (from `object_rng`) and a per-view
/// jitter, named by the nearest of the backend's names; a guess among all names with
/// `p_guess`; left out when the region shows too few pixels.
fn perceive_colour(
    config: &SimPerceptionConfig,
    pixels: RegionPixels<'_>,
    mut object_rng: ChaCha8Rng,
    p_guess: f64,
    p_hedge: f64,
    rng: &mut ChaCha8Rng,
) -> Perceived<&'static str> {
    let d = &config.description;
    let region = pixels.region;
    let Some(reading) = read_region_colour(
        pixels.rgb,
        &region.mask,
        &region.box_px,
        d.colour_constancy_gain,
    ) else {
        return Perceived::Omitted;
    };
    let offset = |rng: &mut ChaCha8Rng, size: f64| {
        if size > 0.0 {
            rng.random_range(-size..=size) as f32
        } else {
            0.0
        }
    };
    let bias = [0; 3].map(|_: i32| offset(&mut object_rng, d.colour_bias_lab));
    let jitter = [0; 3].map(|_: i32| offset(rng, d.colour_view_jitter_lab));
    let seen = LabColour {
        l: (reading.lab.l + bias[0] + jitter[0]).clamp(0.0, 100.0),
        a: reading.lab.a + bias[1] + jitter[1],
        b: reading.lab.b + bias[2] + jitter[2],
    };
    let name = if chance(rng, p_guess) {
        crate::colour::name_at(rng.random_range(0..crate::colour::name_count()))
    } else {
        crate::colour::name_of(seen)
    };
    if chance(rng, p_hedge) {
        Perceived::Hedged(name)
    } else {
        Perceived::Stated(name)
    }
}

/// Perceives an object in a frame: category (a look-alike of `queried` may be named instead);
/// the colour read from the pixels of the marked region and named by this backend
/// ([`crate::colour`]), with a lasting per-object misjudgement and a per-view jitter; shape,
/// size and texture as lasting per-object beliefs (mostly right) seen through per-view
/// guesses that grow as the evidence falls, to chance at none; the material only as a hedged
/// guess from the category unless the frame shows wood grain; the room guessed from the
/// objects in view; placement and neighbours from the frame. With `allow_hedge = false`
/// hedges become plain statements (a model forced to commit).
#[allow(clippy::too_many_arguments)]
pub fn perceive(
    config: &SimPerceptionConfig,
    frame: &AnalysedFrame,
    pixels: RegionPixels<'_>,
    object: &Object,
    view: &ObjectView,
    queried: Option<Category>,
    allow_hedge: bool,
    rng: &mut ChaCha8Rng,
) -> PerceivedObject {
    let d: &DescriptionConfig = &config.description;
    let miss = (1.0 - view.evidence).clamp(0.0, 1.0);
    let p_guess = (d.error_far * miss * miss).clamp(0.0, 1.0);
    let p_hedge = if allow_hedge { d.hedge_max * miss } else { 0.0 };
    let omit_minor = (d.omit_minor_near + d.omit_max * miss).min(1.0);
    let omit_major = (d.omit_major_near + 0.5 * d.omit_max * miss).min(1.0);
    let a = &object.annotation;
    let object_stream = |key: BeliefKey| {
        stream(
            config.seed,
            0,
            Stream::ObjectBelief,
            u64::from(view.id.0),
            key as u64,
        )
    };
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
    let colour = perceive_colour(
        config,
        pixels,
        object_stream(BeliefKey::Colour),
        p_guess,
        p_hedge,
        rng,
    );
    // Material: wood grain shows wood; any other material the renderer does not show, so it
    // is a hedged guess from the category, or left out.
    let material = if a.texture == Texture::WoodGrain && !chance(rng, p_guess) {
        let held = belief(
            &mut object_stream(BeliefKey::Material),
            a.material,
            Material::ALL,
            material_confusion(a.material),
            d.material_error_near,
        );
        view_of(rng, held, Material::ALL, 0.0, p_hedge, omit_major)
    } else if chance(rng, d.material_unseen_omit) {
        Perceived::Omitted
    } else if allow_hedge {
        Perceived::Hedged(usual_material(category))
    } else {
        Perceived::Stated(usual_material(category))
    };
    let shape = view_of(
        rng,
        belief(
            &mut object_stream(BeliefKey::Shape),
            a.shape,
            Shape::ALL,
            shape_confusion(a.shape),
            d.shape_error_near,
        ),
        Shape::ALL,
        p_guess,
        p_hedge,
        omit_major,
    );
    let size = view_of(
        rng,
        belief(
            &mut object_stream(BeliefKey::Size),
            a.size,
            SizeClass::ALL,
            size_confusion(a.size),
            d.size_error_near,
        ),
        SizeClass::ALL,
        p_guess,
        p_hedge,
        omit_minor,
    );
    let texture = view_of(
        rng,
        belief(
            &mut object_stream(BeliefKey::Texture),
            a.texture,
            Texture::ALL,
            texture_confusion(a.texture),
            d.texture_error_near,
        ),
        Texture::ALL,
        p_guess,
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
        Perceived::Stated(c) => lead.push(c),
        Perceived::Hedged(c) => {
            let h = hedge(rng);
            sentences.push(format!("Its colour is {h} {c}"));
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

/// Largest CIEDE2000 difference at which the judge takes a seen colour for the stated one (it
/// counts near colours as matches).
pub const JUDGE_SAME_COLOUR_DELTA_E: f32 = 20.0;

/// The judge's check of a colour fact: the seen colour name against the stated colour phrase
/// (read as a colour by the language backend's colour words), by their CIEDE2000 difference.
fn check_colour(seen: &Perceived<&'static str>, value: &str, negated: bool) -> FactCheck {
    let (Perceived::Stated(name) | Perceived::Hedged(name)) = seen else {
        return FactCheck::Skipped;
    };
    let (Some(seen), Some(wanted)) = (
        crate::colour::colour_of_name(name),
        sain_models::builtin::colour_terms::lab_of(value),
    ) else {
        return FactCheck::Skipped;
    };
    let same = seen.delta_e_2000(wanted) <= JUDGE_SAME_COLOUR_DELTA_E;
    if same != negated {
        FactCheck::Match
    } else {
        FactCheck::Mismatch
    }
}

/// The direct judgment of the `no-similarity-verifier` ablation: an independent model that
/// looks once, from a coarser view, at the marked object and answers whether it is the target
/// (see [`JudgeConfig`]). It does not use the similarity scorer: it checks the target facts it
/// attends to against what it saw, counts near colours as matches, and leans to "yes".
#[allow(clippy::too_many_arguments)]
pub fn judge(
    config: &SimPerceptionConfig,
    frame: &AnalysedFrame,
    pixels: RegionPixels<'_>,
    object: &Object,
    view: &ObjectView,
    target: Option<Category>,
    facts: &TargetFacts,
    rng: &mut ChaCha8Rng,
) -> (JudgeVerdict, String) {
    let j: &JudgeConfig = &config.judge;
    let mut coarse = view.clone();
    coarse.evidence = (view.evidence * j.view_evidence_scale).clamp(0.0, 1.0);
    let seen = perceive(config, frame, pixels, object, &coarse, target, false, rng);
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
            Attribute::Colour => check_colour(&seen.colour, v, n),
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
    use crate::frame_truth::tests::{object_region, scene, shot_at, small_camera};
    use crate::seeding::{stream, Stream};
    use sain_models::{AnswerToFactsRequest, BuiltinLanguage, Language};
    use sain_sim::ObjectId;

    fn description(
        evidence_override: Option<f64>,
        seed: u64,
        config: &SimPerceptionConfig,
    ) -> String {
        let house = scene();
        let (truth, rgb) = shot_at(&house, 0.5, 0.0, 1);
        let f = analyse(truth, &house, &small_camera(), &config.visibility);
        let mut view = f.view(ObjectId(1)).unwrap().clone();
        if let Some(e) = evidence_override {
            view.evidence = e;
        }
        let region = object_region(&f, ObjectId(1));
        let object = house.object(ObjectId(1)).unwrap();
        let mut rng = stream(seed, 1, Stream::Describe, 1, 0);
        let p = perceive(
            config,
            &f,
            RegionPixels {
                rgb: &rgb,
                region: &region,
            },
            object,
            &view,
            Some(Category::Chair),
            true,
            &mut rng,
        );
        describe_text(&p, &mut rng)
    }

    fn facts_of(text: &str) -> sain_models::TargetFacts {
        BuiltinLanguage::new()
            .answer_to_facts(&AnswerToFactsRequest {
                answer: text.to_string(),
                question: None,
                category: Some("chair".into()),
            })
            .unwrap()
    }

    /// How close the stated colour is to red (the chair's paint), 0 when none is stated.
    fn redness(text: &str) -> f32 {
        facts_of(text)
            .values(Attribute::Colour)
            .map(|c| sain_models::builtin::similarity::value_closeness(Attribute::Colour, c, "red"))
            .fold(0.0, f32::max)
    }

    #[test]
    fn clean_description_reads_the_pixels_and_does_not_claim_an_unseen_material() {
        let text = description(None, 0, &SimPerceptionConfig::oracle_like());
        assert!(redness(&text) > 0.5, "{text}");
        let facts = facts_of(&text);
        assert_eq!(
            facts.values(Attribute::Shape).collect::<Vec<_>>(),
            vec!["rectangular"],
            "{text}"
        );
        // A smooth box shows no material: it is at most a hedged guess, never stated plainly.
        assert_eq!(facts.values(Attribute::Material).count(), 0, "{text}");
    }

    #[test]
    fn low_evidence_makes_more_colour_mistakes() {
        let cfg = SimPerceptionConfig::default();
        let wrong_rate = |e: f64| {
            (0..200)
                .filter(|&seed| redness(&description(Some(e), seed, &cfg)) < 0.5)
                .count()
        };
        let near = wrong_rate(1.0);
        let far = wrong_rate(0.1);
        assert!(near < 25, "near {near}/200");
        assert!(far > near + 20, "far {far} near {near}");
    }

    #[test]
    fn accuracy_falls_to_chance_with_the_evidence() {
        let cfg = SimPerceptionConfig::default();
        let right = |e: f64| {
            (0..300)
                .filter(|&seed| redness(&description(Some(e), seed, &cfg)) >= 0.5)
                .count() as f64
                / 300.0
        };
        let rates: Vec<f64> = [1.0, 0.6, 0.3, 0.0].into_iter().map(right).collect();
        assert!(rates.windows(2).all(|w| w[0] > w[1]), "{rates:?}");
        // At no evidence the colour is a guess among the backend's names: a few of them are
        // reds.
        let reds = crate::colour::colour_names()
            .filter(|n| {
                sain_models::builtin::similarity::value_closeness(Attribute::Colour, n, "red")
                    >= 0.5
            })
            .count() as f64;
        let chance = reds / crate::colour::name_count() as f64;
        assert!(rates[3] < chance + 0.1, "{rates:?}, chance {chance:.3}");
    }

    #[test]
    fn a_model_keeps_its_mistakes_about_one_object() {
        let mut cfg = SimPerceptionConfig::oracle_like();
        cfg.description.shape_error_near = 0.5;
        let shape = |model_seed: u64, frame_seed: u64| {
            let mut c = cfg.clone();
            c.seed = model_seed;
            let text = description(None, frame_seed, &c);
            facts_of(&text)
                .values(Attribute::Shape)
                .map(str::to_string)
                .collect::<Vec<_>>()
        };
        // One model: the same shape in every view. Other models: some see another shape.
        for model in 0..6u64 {
            let first = shape(model, 0);
            assert!((1..8).all(|f| shape(model, f) == first), "model {model}");
        }
        let shapes: std::collections::BTreeSet<Vec<String>> =
            (0..12).map(|m| shape(m, 0)).collect();
        assert!(shapes.len() > 1, "{shapes:?}");
    }
}
