//! Every noise parameter of the built-in perception, with its meaning and unit.

use sain_sim::Category;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Errors from checking a [`SimPerceptionConfig`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ConfigError {
    /// A value is outside its documented range.
    #[error("perception config: {field} = {value} is outside {range}")]
    OutOfRange {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
        /// The allowed range, as text.
        range: &'static str,
    },
}

/// A pair of categories a detector and a VLM confuse, with how strongly.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LookAlike {
    /// One category.
    pub a: Category,
    /// The other.
    pub b: Category,
    /// Confusion strength in `[0, 1]`: the chance that a query for one yields a box on a
    /// well-visible instance of the other, and the VQA's belief that it is the queried one.
    pub rate: f64,
}

/// How visible an object is: the evidence strength in `[0, 1]` that drives every noise term.
///
/// `evidence = pixels * range * (1 - occlusion_weight * occluded_fraction)` where
/// `pixels` rises smoothly from 0 at `min_visible_px` to 1 at `full_visible_px`, `range` is 1
/// up to `near_range_m` and decays as `exp(-(d - near_range_m) / range_falloff_m)` beyond it,
/// and `occluded_fraction` is 1 minus visible over expected (unoccluded) pixels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VisibilityConfig {
    /// Fewer visible pixels than this give no evidence, pixels.
    pub min_visible_px: f64,
    /// From this many visible pixels on the pixel term is 1, pixels (at 640x480).
    pub full_visible_px: f64,
    /// Up to this z-distance the range term is 1, metres.
    pub near_range_m: f64,
    /// Decay length of the range term beyond `near_range_m`, metres.
    pub range_falloff_m: f64,
    /// How much occlusion (and truncation at the image border) reduces evidence, in `[0, 1]`.
    pub occlusion_weight: f64,
}

impl Default for VisibilityConfig {
    fn default() -> Self {
        Self {
            min_visible_px: 60.0,
            full_visible_px: 2500.0,
            near_range_m: 2.5,
            range_falloff_m: 3.0,
            occlusion_weight: 0.5,
        }
    }
}

/// Noise of the open-vocabulary detector (GroundingDINO stand-in).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DetectionConfig {
    /// Chance of detecting a fully visible instance of the queried category; scaled by evidence.
    pub recall_max: f64,
    /// Look-alike pairs (chair/stool, cabinet/dresser, table/desk, ...).
    pub look_alikes: Vec<LookAlike>,
    /// Chance per visible unrelated object of a false box, scaled by evidence.
    pub unrelated_false_positive_rate: f64,
    /// Chance per call and queried phrase of a hallucinated box on a random image region.
    pub hallucination_rate: f64,
    /// Score of a true detection: `score_base + score_gain * evidence + noise`.
    pub score_base: f64,
    /// See `score_base`.
    pub score_gain: f64,
    /// Score gain of a look-alike or unrelated false positive (instead of `score_gain`).
    pub false_positive_score_gain: f64,
    /// Standard deviation of the score noise.
    pub score_noise_sd: f64,
    /// Boxes below this score are dropped when the request gives no threshold, in `[0, 1]`.
    pub default_min_score: f64,
    /// Standard deviation of each box edge's jitter, as a fraction of the box size.
    pub box_jitter_frac: f64,
}

impl Default for DetectionConfig {
    fn default() -> Self {
        let pair = |a, b, rate| LookAlike { a, b, rate };
        Self {
            recall_max: 0.95,
            look_alikes: vec![
                pair(Category::Chair, Category::Stool, 0.3),
                pair(Category::Chair, Category::Armchair, 0.35),
                pair(Category::Armchair, Category::Sofa, 0.2),
                pair(Category::Cabinet, Category::Dresser, 0.3),
                pair(Category::Cabinet, Category::Nightstand, 0.25),
                pair(Category::Dresser, Category::Nightstand, 0.3),
                pair(Category::Cabinet, Category::Wardrobe, 0.2),
                pair(Category::Table, Category::Desk, 0.3),
                pair(Category::Table, Category::CoffeeTable, 0.35),
                pair(Category::Desk, Category::CoffeeTable, 0.15),
                pair(Category::Bookshelf, Category::Cabinet, 0.15),
                pair(Category::Picture, Category::Mirror, 0.1),
                pair(Category::Tv, Category::Picture, 0.1),
            ],
            unrelated_false_positive_rate: 0.01,
            hallucination_rate: 0.03,
            score_base: 0.3,
            score_gain: 0.5,
            false_positive_score_gain: 0.3,
            score_noise_sd: 0.06,
            default_min_score: 0.35,
            box_jitter_frac: 0.03,
        }
    }
}

/// Noise of the yes / no / I-don't-know region verification.
///
/// The model's certainty is `c = min_certainty + (max_certainty - min_certainty) *
/// sqrt(evidence)`; it believes "yes" with `b` = 1 for the queried category, the look-alike
/// rate x `look_alike_belief_scale` for a look-alike, `unrelated_belief` otherwise; then
/// `p = (c b, c (1 - b), 1 - c)`, Gaussian noise of `logit_noise_sd` is added to the
/// log-probabilities, and the answer is the most probable one (greedy decoding).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VqaConfig {
    /// Certainty at zero evidence, in `[0, 1]`.
    pub min_certainty: f64,
    /// Certainty at full evidence, in `[0, 1]`.
    pub max_certainty: f64,
    /// Multiplier of the look-alike rate for the belief in "yes" (capped at 0.9).
    pub look_alike_belief_scale: f64,
    /// Belief in "yes" for an unrelated object.
    pub unrelated_belief: f64,
    /// Evidence assumed when the region shows no object (wall, floor).
    pub background_evidence: f64,
    /// Standard deviation of the noise added to each log-probability, nats.
    pub logit_noise_sd: f64,
    /// Fraction of the mask an object must cover to be "the" object of the region.
    pub min_mask_share: f64,
}

impl Default for VqaConfig {
    fn default() -> Self {
        Self {
            min_certainty: 0.25,
            max_certainty: 0.98,
            look_alike_belief_scale: 2.0,
            unrelated_belief: 0.03,
            background_evidence: 0.7,
            logit_noise_sd: 0.3,
            min_mask_share: 0.3,
        }
    }
}

/// Noise of candidate descriptions and of the ablation's direct judgment.
///
/// Each attribute is wrong with probability `error_near + (error_far - error_near) * (1 -
/// evidence)`, else hedged ("possibly red") with probability `hedge_max * (1 - evidence)`, else
/// stated correctly. Minor attributes (texture, size, placement, neighbours) are left out with
/// probability `omit_max * (1 - evidence)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DescriptionConfig {
    /// Attribute error probability at full evidence.
    pub error_near: f64,
    /// Attribute error probability at zero evidence.
    pub error_far: f64,
    /// Hedging probability at zero evidence.
    pub hedge_max: f64,
    /// Omission probability of minor attributes at zero evidence.
    pub omit_max: f64,
    /// Chance of naming the queried look-alike category instead of the true one, times the
    /// look-alike rate and `(1 - evidence)`.
    pub category_confusion_scale: f64,
    /// Chance of naming the wrong room, times `(1 - evidence)`.
    pub room_error_max: f64,
    /// Neighbours mentioned at most.
    pub max_nearby: usize,
    /// Similarity at or above which the direct judgment says "yes".
    pub judge_yes_min: f32,
    /// Similarity below which the direct judgment says "no".
    pub judge_no_below: f32,
}

impl Default for DescriptionConfig {
    fn default() -> Self {
        Self {
            error_near: 0.04,
            error_far: 0.35,
            hedge_max: 0.35,
            omit_max: 0.5,
            category_confusion_scale: 1.0,
            room_error_max: 0.3,
            max_nearby: 2,
            judge_yes_min: 0.75,
            judge_no_below: 0.35,
        }
    }
}

/// Noise of room labelling and of the image-text score.
///
/// Room labelling: the room seen (at the view's centre) gets probability `c = min_confidence +
/// (max_confidence - min_confidence) * min(1, object_pixel_fraction / informative_fraction)`,
/// its confusable partner (living/dining, kitchen/dining, laundry/storage, bedroom/office,
/// bathroom/laundry) `confusion_share` of the rest, the others share what remains; then
/// log-normal noise of `logit_noise_sd`. Image-text score: `itm_base + itm_object_gain *
/// object_cue + itm_room_gain * room_cue + noise`, `object_cue = sqrt(min(1, category pixels /
/// itm_full_object_px))`, `room_cue` the commonsense prior of the category in the seen room.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SceneConfig {
    /// Confidence in the seen room for a view without objects.
    pub min_confidence: f64,
    /// Confidence in the seen room for an informative view.
    pub max_confidence: f64,
    /// Fraction of object pixels at which a view counts as fully informative.
    pub informative_fraction: f64,
    /// Share of the remaining mass given to the confusable partner room.
    pub confusion_share: f64,
    /// Noise on room log-probabilities, nats.
    pub logit_noise_sd: f64,
    /// Image-text score with nothing relevant in view.
    pub itm_base: f64,
    /// Gain of the object cue.
    pub itm_object_gain: f64,
    /// Gain of the room cue.
    pub itm_room_gain: f64,
    /// Category pixels at which the object cue saturates.
    pub itm_full_object_px: f64,
    /// Standard deviation of the image-text score noise.
    pub itm_noise_sd: f64,
}

impl Default for SceneConfig {
    fn default() -> Self {
        Self {
            min_confidence: 0.35,
            max_confidence: 0.85,
            informative_fraction: 0.15,
            confusion_share: 0.6,
            logit_noise_sd: 0.3,
            itm_base: 0.1,
            itm_object_gain: 0.55,
            itm_room_gain: 0.25,
            itm_full_object_px: 4000.0,
            itm_noise_sd: 0.03,
        }
    }
}

/// The whole configuration of the built-in perception.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimPerceptionConfig {
    /// Seed of every random choice (mixed with frame id, operation and object).
    pub seed: u64,
    /// Frames kept for look-up by id (the agent may ask about a recent frame).
    pub frames_kept: usize,
    /// Evidence strength from visibility.
    pub visibility: VisibilityConfig,
    /// Detector noise.
    pub detection: DetectionConfig,
    /// Region-verification noise.
    pub vqa: VqaConfig,
    /// Description noise.
    pub description: DescriptionConfig,
    /// Room labelling and image-text score noise.
    pub scene: SceneConfig,
}

impl Default for SimPerceptionConfig {
    fn default() -> Self {
        Self {
            seed: 0,
            frames_kept: 8,
            visibility: VisibilityConfig::default(),
            detection: DetectionConfig::default(),
            vqa: VqaConfig::default(),
            description: DescriptionConfig::default(),
            scene: SceneConfig::default(),
        }
    }
}

impl SimPerceptionConfig {
    /// A noise-free configuration: perfect recall, no false positives, certain answers,
    /// no attribute mistakes (for tests and upper-bound runs).
    pub fn oracle_like() -> Self {
        let mut c = Self::default();
        c.visibility.min_visible_px = 1.0;
        c.visibility.full_visible_px = 2.0;
        c.visibility.near_range_m = 100.0;
        c.visibility.occlusion_weight = 0.0;
        c.detection.recall_max = 1.0;
        c.detection.look_alikes.clear();
        c.detection.unrelated_false_positive_rate = 0.0;
        c.detection.hallucination_rate = 0.0;
        c.detection.score_noise_sd = 0.0;
        c.detection.box_jitter_frac = 0.0;
        c.vqa.max_certainty = 0.999;
        c.vqa.logit_noise_sd = 0.0;
        c.vqa.unrelated_belief = 0.001;
        c.description.error_near = 0.0;
        c.description.error_far = 0.0;
        c.description.hedge_max = 0.0;
        c.description.omit_max = 0.0;
        c.description.room_error_max = 0.0;
        c.scene.logit_noise_sd = 0.0;
        c.scene.itm_noise_sd = 0.0;
        c
    }

    /// Checks every documented range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let unit = |field: &'static str, value: f64| -> Result<(), ConfigError> {
            if (0.0..=1.0).contains(&value) {
                Ok(())
            } else {
                Err(ConfigError::OutOfRange {
                    field,
                    value,
                    range: "[0, 1]",
                })
            }
        };
        let positive = |field: &'static str, value: f64| -> Result<(), ConfigError> {
            if value > 0.0 && value.is_finite() {
                Ok(())
            } else {
                Err(ConfigError::OutOfRange {
                    field,
                    value,
                    range: "(0, inf)",
                })
            }
        };
        let non_negative = |field: &'static str, value: f64| -> Result<(), ConfigError> {
            if value >= 0.0 && value.is_finite() {
                Ok(())
            } else {
                Err(ConfigError::OutOfRange {
                    field,
                    value,
                    range: "[0, inf)",
                })
            }
        };
        let v = &self.visibility;
        non_negative("visibility.min_visible_px", v.min_visible_px)?;
        if v.full_visible_px <= v.min_visible_px {
            return Err(ConfigError::OutOfRange {
                field: "visibility.full_visible_px",
                value: v.full_visible_px,
                range: "(min_visible_px, inf)",
            });
        }
        non_negative("visibility.near_range_m", v.near_range_m)?;
        positive("visibility.range_falloff_m", v.range_falloff_m)?;
        unit("visibility.occlusion_weight", v.occlusion_weight)?;
        let d = &self.detection;
        unit("detection.recall_max", d.recall_max)?;
        for l in &d.look_alikes {
            unit("detection.look_alikes.rate", l.rate)?;
        }
        unit(
            "detection.unrelated_false_positive_rate",
            d.unrelated_false_positive_rate,
        )?;
        unit("detection.hallucination_rate", d.hallucination_rate)?;
        non_negative("detection.score_noise_sd", d.score_noise_sd)?;
        unit("detection.default_min_score", d.default_min_score)?;
        non_negative("detection.box_jitter_frac", d.box_jitter_frac)?;
        let q = &self.vqa;
        unit("vqa.min_certainty", q.min_certainty)?;
        unit("vqa.max_certainty", q.max_certainty)?;
        unit("vqa.unrelated_belief", q.unrelated_belief)?;
        unit("vqa.background_evidence", q.background_evidence)?;
        non_negative("vqa.logit_noise_sd", q.logit_noise_sd)?;
        unit("vqa.min_mask_share", q.min_mask_share)?;
        let s = &self.description;
        unit("description.error_near", s.error_near)?;
        unit("description.error_far", s.error_far)?;
        unit("description.hedge_max", s.hedge_max)?;
        unit("description.omit_max", s.omit_max)?;
        unit("description.room_error_max", s.room_error_max)?;
        let c = &self.scene;
        unit("scene.min_confidence", c.min_confidence)?;
        unit("scene.max_confidence", c.max_confidence)?;
        positive("scene.informative_fraction", c.informative_fraction)?;
        unit("scene.confusion_share", c.confusion_share)?;
        non_negative("scene.logit_noise_sd", c.logit_noise_sd)?;
        positive("scene.itm_full_object_px", c.itm_full_object_px)?;
        non_negative("scene.itm_noise_sd", c.itm_noise_sd)?;
        Ok(())
    }

    /// The look-alike rate of two categories (0 if not listed or equal).
    pub fn look_alike_rate(&self, a: Category, b: Category) -> f64 {
        self.detection
            .look_alikes
            .iter()
            .find(|l| (l.a == a && l.b == b) || (l.a == b && l.b == a))
            .map_or(0.0, |l| l.rate)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_round_trip_toml() {
        let c = SimPerceptionConfig::default();
        c.validate().unwrap();
        SimPerceptionConfig::oracle_like().validate().unwrap();
        let text = toml::to_string(&c).unwrap();
        let back: SimPerceptionConfig = toml::from_str(&text).unwrap();
        assert_eq!(back, c);
        let partial: SimPerceptionConfig =
            toml::from_str("seed = 7\n[vqa]\nlogit_noise_sd = 0.1\n").unwrap();
        assert_eq!(partial.seed, 7);
        assert_eq!(partial.vqa.logit_noise_sd, 0.1);
        assert_eq!(partial.detection, DetectionConfig::default());
    }

    #[test]
    fn validation_names_the_field() {
        let mut c = SimPerceptionConfig::default();
        c.vqa.max_certainty = 1.5;
        match c.validate() {
            Err(ConfigError::OutOfRange { field, .. }) => assert_eq!(field, "vqa.max_certainty"),
            other => panic!("{other:?}"),
        }
        assert_eq!(c.look_alike_rate(Category::Stool, Category::Chair), 0.3);
        assert_eq!(c.look_alike_rate(Category::Bed, Category::Chair), 0.0);
    }
}
