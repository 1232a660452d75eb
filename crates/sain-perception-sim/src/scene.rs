//! Room labelling of a view and the image-text score, from the objects the frame shows and
//! the backend's own commonsense ([`crate::room_cues`]); the house's room layout is never read.

use sain_models::builtin::lexicon::{tokenize, Lexicon, TermKind};
use sain_models::{RoomLabelling, RoomProbability};
use sain_sim::{Category, RoomType};

use crate::config::SimPerceptionConfig;
use crate::frame_truth::AnalysedFrame;
use crate::room_cues::{centre_depth_m, expected_typicality, frame_cues, room_posterior};
use crate::seeding::{gaussian, stream, text_key, Stream};

/// The room posterior of a whole view (over [`RoomType::ALL`]), seeded by frame and `key`.
pub fn view_posterior(frame: &AnalysedFrame, config: &SimPerceptionConfig, key: u64) -> Vec<f64> {
    let mut rng = stream(config.seed, frame.truth.frame_id, Stream::Room, key, 0);
    room_posterior(
        &frame_cues(frame),
        centre_depth_m(frame),
        &config.scene,
        &mut rng,
    )
}

/// Probabilities over the requested room names (see [`crate::config::SceneConfig`]); names
/// the lexicon does not map to a room type share a small constant mass.
pub fn label_room(
    frame: &AnalysedFrame,
    config: &SimPerceptionConfig,
    lexicon: &Lexicon,
    room_names: &[String],
) -> RoomLabelling {
    let key = room_names
        .iter()
        .fold(0u64, |h, n| h.rotate_left(5) ^ text_key(n));
    let posterior = view_posterior(frame, config, key);
    let mass: Vec<f64> = room_names
        .iter()
        .map(|n| {
            RoomType::from_name(&lexicon.room_or_self(n))
                .and_then(|t| RoomType::ALL.iter().position(|r| *r == t))
                .and_then(|i| posterior.get(i).copied())
                .unwrap_or(0.01)
                .max(1e-6)
        })
        .collect();
    let sum: f64 = mass.iter().sum::<f64>().max(f64::MIN_POSITIVE);
    RoomLabelling {
        probabilities: room_names
            .iter()
            .zip(mass)
            .map(|(room, m)| RoomProbability {
                room: room.clone(),
                probability: (m / sum) as f32,
            })
            .collect(),
    }
}

/// The image-text score of a view for a text naming a category (see
/// [`crate::config::SceneConfig`]). Texts naming no known category get the base score.
pub fn image_text_score(
    frame: &AnalysedFrame,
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
    let Some(category) = query.and_then(Category::from_name) else {
        return (s.itm_base + noise).clamp(0.0, 1.0) as f32;
    };
    let px: f64 = frame
        .views
        .iter()
        .map(|v| {
            let weight = if v.category == category {
                1.0
            } else {
                config.look_alike_rate(v.category, category)
            };
            weight * v.visible_px as f64 * v.evidence.max(0.2)
        })
        .sum();
    let scale = crate::frame_truth::REFERENCE_PIXELS
        / (f64::from(frame.truth.instance_ids.width_px())
            * f64::from(frame.truth.instance_ids.height_px()))
        .max(1.0);
    let object_cue = (px * scale / s.itm_full_object_px).min(1.0).sqrt();
    let room_cue = expected_typicality(&view_posterior(frame, config, 0), category);
    (s.itm_base + s.itm_object_gain * object_cue + s.itm_room_gain * room_cue + noise)
        .clamp(0.0, 1.0) as f32
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame_truth::analyse;
    use crate::frame_truth::tests::{scene, small_camera, truth_at};

    #[test]
    fn room_labelling_sums_to_one_and_follows_the_objects() {
        let house = scene();
        let cfg = SimPerceptionConfig::default();
        // From (0.5, 2) facing +x: the chair (and the far stool) are in view.
        let f = analyse(
            truth_at(&house, 0.5, 0.0, 3),
            &house,
            &small_camera(),
            &cfg.visibility,
        );
        let names: Vec<String> = ["kitchen", "living room", "dining room", "bathroom"]
            .map(String::from)
            .to_vec();
        let r = label_room(&f, &cfg, &Lexicon::new(), &names);
        let total: f32 = r.probabilities.iter().map(|p| p.probability).sum();
        assert!((total - 1.0).abs() < 1e-5);
        // A chair argues for a dining room more than for a bathroom.
        assert!(r.probability_of("dining room") > r.probability_of("bathroom"));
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
        let a = image_text_score(&facing, &cfg, &lex, text);
        let b = image_text_score(&away, &cfg, &lex, text);
        assert!(a > b + 0.2, "facing {a} away {b}");
        assert!(image_text_score(&facing, &cfg, &lex, "hello") < a);
    }
}
