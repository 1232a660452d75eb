//! Room labelling of a view and the image-text score, from the room seen and the objects in it.

use glam::DVec2;
use sain_models::builtin::lexicon::{tokenize, Lexicon, TermKind};
use sain_models::builtin::priors::room_prior;
use sain_models::{RoomLabelling, RoomProbability};
use sain_sim::{Category, House, RoomType};

use crate::config::SimPerceptionConfig;
use crate::frame_truth::AnalysedFrame;
use crate::seeding::{gaussian, stream, text_key, Stream};

/// Farthest point along the view's centre used to decide which room is seen, metres.
pub const MAX_LOOK_M: f64 = 3.0;

/// The room type the view mostly shows: the room at half the median depth of the centre
/// column (at most [`MAX_LOOK_M`] ahead), else the room the camera is in.
pub fn seen_room(frame: &AnalysedFrame, house: &House) -> Option<RoomType> {
    let depth = &frame.truth.depth_m;
    let u = depth.width_px() / 2;
    let mut column: Vec<f32> = (0..depth.height_px())
        .filter_map(|v| depth.get_m(u, v))
        .collect();
    let look_m = if column.is_empty() {
        0.0
    } else {
        let mid = column.len() / 2;
        let (_, m, _) = column.select_nth_unstable_by(mid, f32::total_cmp);
        (f64::from(*m) * 0.5).min(MAX_LOOK_M)
    };
    let pose = frame.truth.pose_in_world;
    let ahead: DVec2 = pose.position_m + pose.heading() * look_m;
    house
        .room_at(ahead)
        .or_else(|| house.room_at(pose.position_m))
        .map(|r| r.room_type)
}

/// The room most often confused with `room`.
pub fn confusable(room: RoomType) -> Option<RoomType> {
    use RoomType::*;
    Some(match room {
        LivingRoom => DiningRoom,
        DiningRoom => LivingRoom,
        Kitchen => DiningRoom,
        Laundry => Storage,
        Storage => Laundry,
        Bedroom => Office,
        Office => Bedroom,
        Bathroom => Laundry,
        Hallway => return None,
    })
}

/// Probabilities over the requested room names (see [`crate::config::SceneConfig`]).
pub fn label_room(
    frame: &AnalysedFrame,
    house: &House,
    config: &SimPerceptionConfig,
    lexicon: &Lexicon,
    room_names: &[String],
) -> RoomLabelling {
    let s = &config.scene;
    let seen = seen_room(frame, house);
    let informative = (frame.object_px_fraction / s.informative_fraction).min(1.0);
    let c = s.min_confidence + (s.max_confidence - s.min_confidence) * informative;
    let types: Vec<Option<RoomType>> = room_names
        .iter()
        .map(|n| RoomType::from_name(&lexicon.room_or_self(n)))
        .collect();
    let has_seen = seen.is_some_and(|r| types.contains(&Some(r)));
    let partner = seen
        .and_then(confusable)
        .filter(|p| types.contains(&Some(*p)));
    let is_seen = |t: &Option<RoomType>| has_seen && t.is_some() && *t == seen;
    let is_partner = |t: &Option<RoomType>| t.is_some() && *t == partner;
    let others = types
        .iter()
        .filter(|t| !is_seen(t) && !is_partner(t))
        .count()
        .max(1) as f64;
    let rest = if has_seen { 1.0 - c } else { 1.0 };
    let partner_mass = if partner.is_some() {
        rest * s.confusion_share
    } else {
        0.0
    };
    let other_mass = (rest - partner_mass) / others;
    let key = room_names
        .iter()
        .fold(0u64, |h, n| h.rotate_left(5) ^ text_key(n));
    let mut rng = stream(config.seed, frame.truth.frame_id, Stream::Room, key, 0);
    let logits: Vec<f64> = types
        .iter()
        .map(|t| {
            let p = if is_seen(t) {
                c
            } else if is_partner(t) {
                partner_mass
            } else {
                other_mass
            };
            p.max(1e-6).ln() + s.logit_noise_sd * gaussian(&mut rng)
        })
        .collect();
    let max = logits.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let exp: Vec<f64> = logits.iter().map(|z| (z - max).exp()).collect();
    let sum: f64 = exp.iter().sum::<f64>().max(f64::MIN_POSITIVE);
    RoomLabelling {
        probabilities: room_names
            .iter()
            .zip(exp)
            .map(|(room, e)| RoomProbability {
                room: room.clone(),
                probability: (e / sum) as f32,
            })
            .collect(),
    }
}

/// The image-text score of a view for a text naming a category (see
/// [`crate::config::SceneConfig`]). Texts naming no known category get the base score.
pub fn image_text_score(
    frame: &AnalysedFrame,
    house: &House,
    config: &SimPerceptionConfig,
    lexicon: &Lexicon,
    text: &str,
) -> f32 {
    let s = &config.scene;
    let tokens = tokenize(text);
    let query = lexicon
        .find_terms(&tokens)
        .into_iter()
        .find(|t| t.kind == TermKind::Category)
        .map(|t| t.canonical);
    let mut rng = stream(
        config.seed,
        frame.truth.frame_id,
        Stream::ImageText,
        text_key(text),
        0,
    );
    let noise = s.itm_noise_sd * gaussian(&mut rng);
    let Some(name) = query else {
        return (s.itm_base + noise).clamp(0.0, 1.0) as f32;
    };
    let category = Category::from_name(name);
    let px: f64 = frame
        .views
        .iter()
        .map(|v| {
            let weight = match category {
                Some(c) if c == v.category => 1.0,
                Some(c) => config.look_alike_rate(v.category, c),
                None => 0.0,
            };
            weight * v.visible_px as f64 * v.evidence.max(0.2)
        })
        .sum();
    let scale = crate::frame_truth::REFERENCE_PIXELS
        / (f64::from(frame.truth.instance_ids.width_px())
            * f64::from(frame.truth.instance_ids.height_px()))
        .max(1.0);
    let object_cue = (px * scale / s.itm_full_object_px).min(1.0).sqrt();
    let room_cue = seen_room(frame, house).map_or(0.0, |r| f64::from(room_prior(name, r.name())));
    (s.itm_base + s.itm_object_gain * object_cue + s.itm_room_gain * room_cue + noise)
        .clamp(0.0, 1.0) as f32
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame_truth::analyse;
    use crate::frame_truth::tests::{scene, small_camera, truth_at};

    #[test]
    fn room_labelling_prefers_the_seen_room() {
        let house = scene();
        let cfg = SimPerceptionConfig::default();
        let f = analyse(
            truth_at(&house, 0.5, 0.0, 3),
            &house,
            &small_camera(),
            &cfg.visibility,
        );
        assert_eq!(seen_room(&f, &house), Some(RoomType::LivingRoom));
        let names: Vec<String> = ["kitchen", "living room", "dining room", "bedroom"]
            .map(String::from)
            .to_vec();
        let r = label_room(&f, &house, &cfg, &Lexicon::new(), &names);
        let total: f32 = r.probabilities.iter().map(|p| p.probability).sum();
        assert!((total - 1.0).abs() < 1e-5);
        assert_eq!(r.best().map(|p| p.room.as_str()), Some("living room"));
        assert!(r.probability_of("dining room") > r.probability_of("bedroom"));
    }

    #[test]
    fn image_text_score_rises_with_the_object_in_view() {
        let house = scene();
        let cfg = SimPerceptionConfig::oracle_like();
        let lex = Lexicon::new();
        let facing = analyse(
            truth_at(&house, 0.5, 0.0, 1),
            &house,
            &small_camera(),
            &cfg.visibility,
        );
        let away = analyse(
            truth_at(&house, 0.5, std::f64::consts::PI, 2),
            &house,
            &small_camera(),
            &cfg.visibility,
        );
        let text = "Seems like there is a chair ahead.";
        let a = image_text_score(&facing, &house, &cfg, &lex, text);
        let b = image_text_score(&away, &house, &cfg, &lex, text);
        assert!(a > b + 0.2, "facing {a} away {b}");
        assert!(image_text_score(&facing, &house, &cfg, &lex, "hello") < a);
    }
}
