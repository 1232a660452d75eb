//! Detection from instance ids, with misses (distance, size, occlusion, viewing angle),
//! duplicates, look-alike confusions, background false positives and jitter.

use rand::Rng;
use sain_models::builtin::lexicon::{Lexicon, TermKind};
use sain_models::{Detection, DetectionRequest, Detections, PixelBox};
use sain_sim::Category;

use crate::config::SimPerceptionConfig;
use crate::frame_truth::AnalysedFrame;
use crate::seeding::{chance, gaussian, stream, text_key, Stream};

/// The catalogue category a phrase names ("couch" -> sofa), if any.
pub fn phrase_category(lexicon: &Lexicon, phrase: &str) -> Option<Category> {
    lexicon
        .canonical(TermKind::Category, phrase)
        .and_then(Category::from_name)
}

/// Detects the requested phrases in an analysed frame.
pub fn detect(
    frame: &AnalysedFrame,
    config: &SimPerceptionConfig,
    lexicon: &Lexicon,
    request: &DetectionRequest,
) -> Detections {
    let d = &config.detection;
    let min_score = request.min_score.map_or(d.default_min_score, f64::from);
    let width = frame.truth.instance_ids.width_px();
    let height = frame.truth.instance_ids.height_px();
    let mut detections = Vec::new();
    for phrase in &request.phrases {
        let key = text_key(phrase);
        let Some(query) = phrase_category(lexicon, phrase) else {
            continue;
        };
        for view in &frame.views {
            let mut rng = stream(
                config.seed,
                frame.truth.frame_id,
                Stream::Detect,
                u64::from(view.id.0),
                key,
            );
            let e = view.evidence;
            let is_query = view.category == query;
            let (p, gain) = if is_query {
                let off_axis = off_axis(&view.box_px, width);
                (
                    d.recall_max * e * (1.0 - d.off_axis_recall_loss * off_axis * off_axis),
                    d.score_gain,
                )
            } else {
                let r = config.look_alike_rate(view.category, query);
                let rate = if r > 0.0 {
                    r
                } else {
                    d.unrelated_false_positive_rate
                };
                (rate * e, d.false_positive_score_gain)
            };
            if !chance(&mut rng, p) {
                continue;
            }
            let score =
                (d.score_base + gain * e + d.score_noise_sd * gaussian(&mut rng)).clamp(0.0, 1.0);
            let box_px = jitter(&view.box_px, d.box_jitter_frac, &mut rng).clipped(width, height);
            detections.push(Detection {
                box_px,
                score: score as f32,
                phrase: phrase.clone(),
            });
            if is_query && chance(&mut rng, d.duplicate_rate) {
                detections.push(Detection {
                    box_px: part_of(&box_px, &mut rng),
                    score: (score - d.duplicate_score_drop).clamp(0.0, 1.0) as f32,
                    phrase: phrase.clone(),
                });
            }
        }
        let mut rng = stream(
            config.seed,
            frame.truth.frame_id,
            Stream::Hallucinate,
            0,
            key,
        );
        if chance(&mut rng, d.hallucination_rate) {
            let w = f64::from(width);
            let h = f64::from(height);
            let bw = w * rng.random_range(0.08..0.3);
            let bh = h * rng.random_range(0.08..0.3);
            let u0 = rng.random_range(0.0..(w - bw).max(1.0));
            let v0 = rng.random_range(0.0..(h - bh).max(1.0));
            let score =
                (d.score_base + 0.1 * rng.random::<f64>() + d.score_noise_sd * gaussian(&mut rng))
                    .clamp(0.0, 1.0);
            detections.push(Detection {
                box_px: PixelBox::new(u0 as f32, v0 as f32, (u0 + bw) as f32, (v0 + bh) as f32),
                score: score as f32,
                phrase: phrase.clone(),
            });
        }
    }
    detections.retain(|det| f64::from(det.score) >= min_score);
    detections.sort_by(|a, b| {
        b.score
            .total_cmp(&a.score)
            .then(a.box_px.u_min_px.total_cmp(&b.box_px.u_min_px))
    });
    Detections { detections }
}

fn jitter(b: &PixelBox, frac: f64, rng: &mut impl Rng) -> PixelBox {
    if frac <= 0.0 {
        return *b;
    }
    let sw = f64::from(b.width_px()) * frac;
    let sh = f64::from(b.height_px()) * frac;
    let mut j = |x: f32, s: f64| (f64::from(x) + s * gaussian(rng)) as f32;
    PixelBox::new(
        j(b.u_min_px, sw),
        j(b.v_min_px, sh),
        j(b.u_max_px, sw),
        j(b.v_max_px, sh),
    )
}

/// How far a box's centre lies from the image centre towards the left or right border, in
/// `[0, 1]` (0 centred, 1 at the border): a proxy for an oblique or truncated view.
fn off_axis(b: &PixelBox, width_px: u32) -> f64 {
    let half = f64::from(width_px).max(1.0) / 2.0;
    let centre = f64::from(b.u_min_px + b.u_max_px) / 2.0;
    ((centre - half).abs() / half).clamp(0.0, 1.0)
}

/// A box on 50-75 % of `b` along one side (a duplicate on part of the object).
fn part_of(b: &PixelBox, rng: &mut impl Rng) -> PixelBox {
    let share = rng.random_range(0.5..0.75_f32);
    let (w, h) = (b.width_px() * share, b.height_px() * share);
    match rng.random_range(0..4u32) {
        0 => PixelBox::new(b.u_min_px, b.v_min_px, b.u_min_px + w, b.v_max_px),
        1 => PixelBox::new(b.u_max_px - w, b.v_min_px, b.u_max_px, b.v_max_px),
        2 => PixelBox::new(b.u_min_px, b.v_min_px, b.u_max_px, b.v_min_px + h),
        _ => PixelBox::new(b.u_min_px, b.v_max_px - h, b.u_max_px, b.v_max_px),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame_truth::analyse;
    use crate::frame_truth::tests::{scene, small_camera, truth_at};
    use sain_sim::ObjectId;

    fn detect_at(
        x_m: f64,
        frame_id: u64,
        phrase: &str,
        config: &SimPerceptionConfig,
    ) -> Detections {
        let house = scene();
        let f = analyse(
            truth_at(&house, x_m, 0.0, frame_id),
            &house,
            &small_camera(),
            &config.visibility,
        );
        detect(
            &f,
            config,
            &Lexicon::new(),
            &DetectionRequest::phrase(phrase),
        )
    }

    #[test]
    fn clean_config_finds_exactly_the_visible_instance() {
        let cfg = SimPerceptionConfig::oracle_like();
        let d = detect_at(0.5, 1, "chair", &cfg);
        // The stool is visible too, but the clean config has no look-alikes.
        assert_eq!(d.detections.len(), 1);
        assert_eq!(d.detections[0].phrase, "chair");
        assert!(d.detections[0].score > 0.7);
        assert!(detect_at(0.5, 1, "bed", &cfg).detections.is_empty());
        assert!(detect_at(0.5, 1, "unknown thing", &cfg)
            .detections
            .is_empty());
    }

    #[test]
    fn recall_falls_with_distance_and_look_alikes_confuse() {
        let cfg = SimPerceptionConfig::default();
        let house = scene();
        let lex = Lexicon::new();
        let (mut near_hits, mut far_hits, mut stool_as_chair) = (0, 0, 0);
        let n = 60;
        for k in 0..n {
            // From (6.5, 2) facing +x the stool is about 1.3 m ahead; from (9.5, 2) facing -x
            // the chair is about 7.3 m ahead.
            let near = analyse(
                truth_at(&house, 6.5, 0.0, k),
                &house,
                &small_camera(),
                &cfg.visibility,
            );
            let far = analyse(
                truth_at(&house, 9.5, std::f64::consts::PI, k),
                &house,
                &small_camera(),
                &cfg.visibility,
            );
            assert!(far.view(ObjectId(1)).is_some());
            if !detect(&near, &cfg, &lex, &DetectionRequest::phrase("stool"))
                .detections
                .is_empty()
            {
                near_hits += 1;
            }
            let chairs = detect(&far, &cfg, &lex, &DetectionRequest::phrase("chair"));
            if chairs
                .detections
                .iter()
                .any(|d| d.box_px.iou(&far.view(ObjectId(1)).unwrap().box_px) > 0.3)
            {
                far_hits += 1;
            }
            if !detect(&near, &cfg, &lex, &DetectionRequest::phrase("chair"))
                .detections
                .is_empty()
            {
                stool_as_chair += 1;
            }
        }
        // The stool is seen obliquely (near the image border), so recall is below the maximum.
        assert!(near_hits > n * 6 / 10, "near recall {near_hits}/{n}");
        assert!(far_hits < near_hits / 2, "far recall {far_hits}/{n}");
        assert!(
            stool_as_chair > 0 && stool_as_chair < near_hits / 2,
            "stool seen as chair {stool_as_chair}"
        );
    }

    #[test]
    fn same_frame_same_answer() {
        let cfg = SimPerceptionConfig::default();
        assert_eq!(
            detect_at(3.0, 5, "chair", &cfg),
            detect_at(3.0, 5, "chair", &cfg)
        );
    }
}
