//! Yes / no / I-don't-know verification of a marked region, with log-probabilities derived
//! from the evidence: entropy rises as the evidence falls, and the model leans to "yes" on
//! look-alikes and on absent objects that fit the scene (POPE's adversarial split, see
//! [`crate::config`]).

use sain_models::{AnswerLogprobs, BinaryMask, RegionVerification};
use sain_sim::Category;

use crate::config::SimPerceptionConfig;
use crate::frame_truth::{AnalysedFrame, ObjectView};
use crate::room_cues::expected_typicality;
use crate::scene::view_posterior;
use crate::seeding::{gaussian, stream, Stream};

/// The object a mask marks: the one covering the largest share of the mask, if that share is
/// at least `min_share`.
pub fn marked_object<'a>(
    frame: &'a AnalysedFrame,
    mask: &BinaryMask,
    min_share: f64,
) -> Option<&'a ObjectView> {
    let bounds = mask.bounding_box()?;
    let counts = frame.ids_where_within(&bounds, |u, v| mask.get(u, v));
    let area: usize = counts.iter().map(|c| c.1).sum();
    counts
        .iter()
        .find(|(id, _)| *id != 0)
        .filter(|(_, n)| area > 0 && *n as f64 >= min_share * area as f64)
        .and_then(|(id, _)| frame.views.iter().find(|v| v.id.0 == *id))
}

/// Probabilities `(yes, no, unknown)` for certainty `c` and belief in "yes" `b`.
pub fn answer_probabilities(certainty: f64, belief_yes: f64) -> [f64; 3] {
    let c = certainty.clamp(0.0, 1.0);
    let b = belief_yes.clamp(0.0, 1.0);
    [c * b, c * (1.0 - b), 1.0 - c]
}

/// Verifies whether the marked region shows `target` (`None`: a phrase the model does not know).
pub fn verify(
    frame: &AnalysedFrame,
    config: &SimPerceptionConfig,
    mask: &BinaryMask,
    target: Option<Category>,
    key: u64,
) -> RegionVerification {
    let q = &config.vqa;
    let object = marked_object(frame, mask, q.min_mask_share);
    let (evidence, belief) = match (object, target) {
        (None, Some(t)) => {
            // Nothing there: the yes-bias grows with how well the target fits the scene.
            let context = expected_typicality(&view_posterior(frame, config, key), t);
            (
                q.background_evidence,
                q.unrelated_belief + q.absent_yes_bias * context,
            )
        }
        (None, None) => (q.background_evidence, q.unrelated_belief),
        (Some(v), Some(t)) if v.category == t => (
            v.evidence,
            q.true_belief_min + (q.true_belief_max - q.true_belief_min) * v.evidence,
        ),
        (Some(v), Some(t)) => {
            let r = config.look_alike_rate(v.category, t);
            let b = if r > 0.0 {
                (r * q.look_alike_belief_scale).min(0.9) + q.look_alike_yes_bias
            } else {
                q.unrelated_belief
            };
            (v.evidence, b)
        }
        (Some(v), None) => (v.evidence * 0.5, q.unrelated_belief),
    };
    let certainty =
        q.min_certainty + (q.max_certainty - q.min_certainty) * evidence.max(0.0).sqrt();
    let p = answer_probabilities(certainty, belief);
    let id = object.map_or(0, |v| u64::from(v.id.0));
    let mut rng = stream(config.seed, frame.truth.frame_id, Stream::Verify, id, key);
    let logits = p.map(|x| x.max(1e-9).ln() + q.logit_noise_sd * gaussian(&mut rng));
    // Log-softmax over the three answers.
    let log_sum = sain_models::gate::log_sum_exp(&logits);
    let l = logits.map(|z| z - log_sum);
    let logprobs = AnswerLogprobs::new(l[0], l[1], l[2]);
    RegionVerification {
        answer: logprobs.argmax(),
        logprobs,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame_truth::analyse;
    use crate::frame_truth::tests::{scene, small_camera, truth_at};
    use crate::segment::exact_mask;
    use sain_models::{gate, GateConfig, RegionVerification, VerifyAnswer};
    use sain_sim::ObjectId;

    fn verification(
        x_m: f64,
        yaw: f64,
        id: u32,
        target: Category,
        frame_id: u64,
    ) -> RegionVerification {
        let house = scene();
        let cfg = SimPerceptionConfig::default();
        let f = analyse(
            truth_at(&house, x_m, yaw, frame_id),
            &house,
            &small_camera(),
            &cfg.visibility,
        );
        let view = f.view(ObjectId(id)).unwrap();
        let mask = exact_mask(&f, &view.box_px, 0.1);
        verify(&f, &cfg, &mask, Some(target), 0)
    }

    #[test]
    fn near_true_object_passes_the_gate_far_or_look_alike_does_not() {
        let g = GateConfig::default();
        let near = verification(6.5, 0.0, 2, Category::Stool, 1);
        assert_eq!(near.answer, VerifyAnswer::Yes);
        let near_gate = gate(&near, &g).unwrap();
        assert!(near_gate.accepted, "H = {}", near_gate.entropy_nats);
        let far = gate(
            &verification(9.5, std::f64::consts::PI, 1, Category::Chair, 1),
            &g,
        )
        .unwrap();
        assert!(far.entropy_nats > near_gate.entropy_nats);
        assert!(!far.accepted, "far H = {}", far.entropy_nats);
        let look_alike = gate(&verification(6.5, 0.0, 2, Category::Chair, 1), &g).unwrap();
        assert!(look_alike.entropy_nats > near_gate.entropy_nats);
        assert!(!look_alike.accepted);
        let unrelated = verification(6.5, 0.0, 2, Category::Bed, 1);
        assert_eq!(unrelated.answer, VerifyAnswer::No);
    }

    #[test]
    fn probabilities_sum_to_one() {
        for (c, b) in [(0.2, 0.5), (0.9, 1.0), (1.0, 0.0)] {
            let p = answer_probabilities(c, b);
            assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
    }
}
