//! Every noise parameter of the built-in perception, with its meaning, unit and source.
//!
//! Sources: a rate is either taken from a published measurement (cited where it is used) or
//! marked "chosen", with the reason. The published measurements used:
//!
//! - **POPE** (Li et al., "Evaluating Object Hallucination in Large Vision-Language Models",
//!   EMNLP 2023, arXiv:2305.10355), MSCOCO yes/no object probing. For InstructBLIP, the
//!   best-calibrated model of that study, the paper reports on the *random* split accuracy
//!   88.6 %, precision 84.1 % and a yes-ratio of 56.6 %, and on the *adversarial* split (absent
//!   objects that co-occur with what is in the image) accuracy 72.1 %, precision 65.1 % and a
//!   yes-ratio of 73.0 % (the balanced splits have 50 % true "yes"). These digits are as
//!   recalled from the paper's Table 3: no copy of the table was reachable from this machine
//!   to check them against. They are at least consistent with each other as they must be
//!   (the splits share their positive questions): precision x yes-ratio gives a recall of
//!   0.95 on both splits, and with it the stated accuracies. LLaVA and mPLUG-Owl answered
//!   "yes" to about 99 % of the questions. The yes-bias values below are therefore *chosen*,
//!   sized to reproduce that ~16-point rise of the yes-ratio and the ~19-point precision drop
//!   from unrelated to co-occurring / look-alike negatives.
//! - **H-POPE** (Pham and Schott, arXiv:2411.04077, 2024): the same probing for attributes
//!   finds models "prone to hallucinations on object existence, and even more so on
//!   fine-grained attributes"; this is why attribute errors are far above detection errors
//!   even at full evidence.
//!
//! Everything not covered by those numbers is "chosen": set so that `sain perception stats`
//! shows the qualitative behaviour of open-vocabulary detectors and VLMs on indoor scenes
//! (recall falling with distance, look-alike confusions, colour/material mix-ups), and stated
//! as such on the field.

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
///
/// A visible instance of the queried category is detected with probability `recall_max *
/// evidence * (1 - off_axis_recall_loss * off_axis)`, where `off_axis` in `[0, 1]` is how far
/// the box centre lies from the image centre towards the border (oblique, truncated views).
/// A detected instance gets a second, partial box with probability `duplicate_rate` (score
/// lowered by `duplicate_score_drop`). Look-alikes and unrelated objects give false boxes at
/// their rates times evidence; `hallucination_rate` puts a box on background.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DetectionConfig {
    /// Chance of detecting a fully visible instance of the queried category; scaled by evidence.
    /// Chosen: open-vocabulary detectors reach about 0.9 recall on large, unoccluded indoor
    /// furniture; the evidence term takes it down for small, far and occluded instances.
    pub recall_max: f64,
    /// Relative recall lost at the image border (viewing angle, truncation), in `[0, 1]`.
    /// Chosen: oblique and cut-off views are the detector's usual misses.
    pub off_axis_recall_loss: f64,
    /// Chance that a detected instance also gets a second box on part of it. Chosen: without
    /// a well-tuned NMS, grounding detectors often box a part (a table top, a sofa cushion).
    pub duplicate_rate: f64,
    /// Score lost by such a duplicate box.
    pub duplicate_score_drop: f64,
    /// Look-alike pairs (chair/stool, cabinet/dresser, table/desk, ...). Chosen rates: the
    /// pairs share parts and proportions; the strongest pairs are those the paper's failure
    /// analysis names (wrong detections of similar furniture).
    pub look_alikes: Vec<LookAlike>,
    /// Chance per visible unrelated object of a false box, scaled by evidence. Chosen.
    pub unrelated_false_positive_rate: f64,
    /// Chance per call and queried phrase of a box on background (a wall, the floor, clutter).
    /// Chosen.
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
    /// Standard deviation of each box edge's jitter, as a fraction of the box size. Chosen.
    pub box_jitter_frac: f64,
}

impl Default for DetectionConfig {
    fn default() -> Self {
        let pair = |a, b, rate| LookAlike { a, b, rate };
        Self {
            recall_max: 0.92,
            off_axis_recall_loss: 0.25,
            duplicate_rate: 0.06,
            duplicate_score_drop: 0.12,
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
            hallucination_rate: 0.04,
            score_base: 0.3,
            score_gain: 0.5,
            false_positive_score_gain: 0.3,
            score_noise_sd: 0.06,
            default_min_score: 0.35,
            box_jitter_frac: 0.04,
        }
    }
}

/// Noise of box-prompted segmentation (MobileSAM stand-in).
///
/// The mask starts from the pixels of the object covering most of the box; then its boundary
/// is eroded or dilated by a radius drawn from `N(0, boundary_sd_px)` (scaled by the box
/// size relative to `reference_box_px`, between 0.5 and 1.5 times), it bleeds into an adjacent object or the background
/// with probability `bleed_rate` (a band of `bleed_band_px` pixels whose depth is within
/// `bleed_depth_m` of the object's), and it gets up to `max_holes` elliptic holes, each with
/// probability `hole_rate`, of at most `hole_max_frac` of the box size. Occlusion is already in
/// the instance ids (only visible pixels are the object's).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SegmentationConfig {
    /// Standard deviation of the boundary erosion (< 0) or dilation (> 0), pixels at a box of
    /// `reference_box_px`. Chosen: SAM-style masks are typically 1-3 px off at 640x480.
    pub boundary_sd_px: f64,
    /// Box side (pixels, at the frame's size) at which `boundary_sd_px` applies; smaller
    /// boxes get proportionally smaller (at least half) boundary errors.
    pub reference_box_px: f64,
    /// Chance that the mask bleeds into a neighbour or the background. Chosen: MobileSAM's
    /// common failure on touching furniture of similar colour.
    pub bleed_rate: f64,
    /// Width of the bleeding band, pixels (at 640x480, scaled to the frame).
    pub bleed_band_px: f64,
    /// Depth difference within which bleeding crosses into other pixels, metres.
    pub bleed_depth_m: f64,
    /// Chance per hole candidate that it is cut.
    pub hole_rate: f64,
    /// Hole candidates per mask.
    pub max_holes: usize,
    /// Largest hole radius as a fraction of the smaller box side.
    pub hole_max_frac: f64,
    /// Share of the box the chosen object must cover; else the box itself is returned.
    pub min_object_share: f64,
}

impl Default for SegmentationConfig {
    fn default() -> Self {
        Self {
            boundary_sd_px: 2.0,
            reference_box_px: 120.0,
            bleed_rate: 0.2,
            bleed_band_px: 10.0,
            bleed_depth_m: 0.5,
            hole_rate: 0.25,
            max_holes: 2,
            hole_max_frac: 0.15,
            min_object_share: 0.1,
        }
    }
}

/// Noise of the yes / no / I-don't-know region verification.
///
/// The model's certainty is `c = min_certainty + (max_certainty - min_certainty) *
/// sqrt(evidence)`. Its belief `b` in "yes" is, for the queried category, `true_belief_min +
/// (true_belief_max - true_belief_min) * evidence` (a far, small or occluded true object is
/// often denied); for a look-alike `min(0.9, rate * look_alike_belief_scale) +
/// look_alike_yes_bias`; for an unrelated object `unrelated_belief`; for a region without an
/// object `unrelated_belief + absent_yes_bias * context`, where `context` in `[0, 1]` is how
/// typical the queried category is for the room the visible objects suggest (POPE's
/// co-occurrence effect). Then `p = (c b, c (1 - b), 1 - c)`, Gaussian noise of
/// `logit_noise_sd` is added to the log-probabilities, and the answer is the most probable
/// one (greedy decoding).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VqaConfig {
    /// Certainty at zero evidence, in `[0, 1]`.
    pub min_certainty: f64,
    /// Certainty at full evidence, in `[0, 1]`.
    pub max_certainty: f64,
    /// Belief in "yes" for the true category at zero evidence. Chosen so that recall falls
    /// for barely visible objects.
    pub true_belief_min: f64,
    /// Belief in "yes" for the true category at full evidence. POPE: InstructBLIP's recall on
    /// present objects is about 0.95 on MSCOCO.
    pub true_belief_max: f64,
    /// Multiplier of the look-alike rate for the belief in "yes" (capped at 0.9).
    pub look_alike_belief_scale: f64,
    /// Added belief in "yes" for a look-alike. POPE: precision drops by ~19 points from the
    /// random to the adversarial split, i.e. the false-yes share on hard negatives roughly
    /// doubles; 0.15 on top of the look-alike rate reproduces that for the default pairs.
    pub look_alike_yes_bias: f64,
    /// Belief in "yes" for an unrelated object. POPE random split: false-positive rate of
    /// InstructBLIP about 0.13-0.18 of negatives; chosen lower (0.06) because an unrelated
    /// furniture category is a clearer negative than an arbitrary COCO object.
    pub unrelated_belief: f64,
    /// Added belief in "yes" for a region showing no object when the queried category is
    /// typical of the room in view. POPE: the yes-ratio rises from 56.6 % (random) to 73.0 %
    /// (adversarial, co-occurring absent objects).
    pub absent_yes_bias: f64,
    /// Evidence assumed when the region shows no object (wall, floor).
    pub background_evidence: f64,
    /// Standard deviation of the noise added to each log-probability, nats. Chosen.
    pub logit_noise_sd: f64,
    /// Fraction of the mask an object must cover to be "the" object of the region.
    pub min_mask_share: f64,
}

impl Default for VqaConfig {
    fn default() -> Self {
        Self {
            min_certainty: 0.25,
            max_certainty: 0.97,
            true_belief_min: 0.55,
            true_belief_max: 0.95,
            look_alike_belief_scale: 1.5,
            look_alike_yes_bias: 0.15,
            unrelated_belief: 0.06,
            absent_yes_bias: 0.3,
            background_evidence: 0.6,
            logit_noise_sd: 0.35,
            min_mask_share: 0.3,
        }
    }
}

/// Noise of candidate descriptions.
///
/// The colour is read from the pixels of the marked region ([`crate::colour`]): their dominant
/// colour times `colour_constancy_gain`, moved by a lasting per-object misjudgement (uniform
/// within `colour_bias_lab` on L*, a*, b*) and a per-view jitter (`colour_view_jitter_lab`),
/// named by the backend's nearest colour name. Shape, size and texture are lasting per-object
/// beliefs: wrong with `*_error_near` (a near confusion: square for rectangular), the same in
/// every view. Each view states a uniform guess instead with probability
/// `error_far * (1 - evidence)^2` (chance at no evidence), hedges ("possibly red") with
/// `hedge_max * (1 - evidence)`, and leaves attributes out with `omit_near[a] + omit_max *
/// (1 - evidence)`. The renderer shows a material only as wood grain: any other material is a
/// hedged guess from the category, left out with `material_unseen_omit`. The room is the
/// backend's own guess from the objects in view ([`crate::room_cues`]); placement and
/// neighbours are read from the frame: objects whose boxes lie within `nearby_gap_frac` of the
/// image width of the candidate and within `nearby_depth_m` in depth.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DescriptionConfig {
    /// Lasting per-object colour misjudgement, CIELAB units (uniform within plus or minus this
    /// on each of L*, a*, b*). Chosen: a model's white balance and shade naming err the same
    /// way each time it sees one object; about a just-distinguishable shade step.
    pub colour_bias_lab: f64,
    /// Per-view colour jitter, CIELAB units. Chosen: small next to the lasting bias.
    pub colour_view_jitter_lab: f64,
    /// Factor on the dominant pixel colour before naming (the model's learned correction for
    /// indoor light). Chosen: the renderer's lit side faces at a few metres are about 0.6-0.9
    /// of their paint; 1.35 brings a typical side face back near its paint.
    pub colour_constancy_gain: f64,
    /// Chance that a wrong material is the object's lasting belief where the frame shows it
    /// (wood grain). Chosen: material is the hardest visual attribute.
    pub material_error_near: f64,
    /// Chance of leaving out a material the frame does not show (anything but wood grain);
    /// else it is a hedged guess from the category. Chosen.
    pub material_unseen_omit: f64,
    /// Chance that the object's lasting shape belief is wrong. Chosen: rectangular vs square
    /// vs tall depends on view.
    pub shape_error_near: f64,
    /// Chance that the object's lasting size belief is wrong. Chosen: size classes need a
    /// reference a single view rarely gives.
    pub size_error_near: f64,
    /// Chance that the object's lasting texture belief is wrong. Chosen.
    pub texture_error_near: f64,
    /// Chance at zero evidence that a view states a uniform guess instead of the belief
    /// (times `(1 - evidence)^2` in between; 1 is chance at no evidence).
    pub error_far: f64,
    /// Hedging probability at zero evidence.
    pub hedge_max: f64,
    /// Omission probability of minor attributes (size, texture) at full evidence. Chosen:
    /// VLM descriptions rarely list every attribute.
    pub omit_minor_near: f64,
    /// Omission probability of major attributes (material, shape) at full evidence. Chosen.
    pub omit_major_near: f64,
    /// Extra omission probability at zero evidence.
    pub omit_max: f64,
    /// Chance of naming the queried look-alike category instead of the true one, times the
    /// look-alike rate and `(1 - evidence)`.
    pub category_confusion_scale: f64,
    /// Chance that a neighbour is named as one of its look-alikes. Chosen.
    pub nearby_confusion: f64,
    /// Neighbours mentioned at most.
    pub max_nearby: usize,
    /// Largest image-space gap between the candidate's box and a neighbour's, as a fraction
    /// of the image width.
    pub nearby_gap_frac: f64,
    /// Largest depth difference between the candidate and a neighbour, metres.
    pub nearby_depth_m: f64,
    /// A wall behind the candidate within this depth makes it "against the wall", metres.
    pub wall_behind_m: f64,
    /// Chance of stating no placement even when one is seen. Chosen.
    pub omit_placement: f64,
}

impl Default for DescriptionConfig {
    fn default() -> Self {
        Self {
            colour_bias_lab: 5.0,
            colour_view_jitter_lab: 2.0,
            colour_constancy_gain: 1.35,
            material_error_near: 0.18,
            material_unseen_omit: 0.5,
            shape_error_near: 0.12,
            size_error_near: 0.15,
            texture_error_near: 0.12,
            error_far: 1.0,
            hedge_max: 0.35,
            omit_minor_near: 0.15,
            omit_major_near: 0.05,
            omit_max: 0.4,
            category_confusion_scale: 1.0,
            nearby_confusion: 0.1,
            max_nearby: 2,
            nearby_gap_frac: 0.08,
            nearby_depth_m: 1.5,
            wall_behind_m: 0.6,
            omit_placement: 0.3,
        }
    }
}

/// The direct judgment of the `no-similarity-verifier` ablation: a second, independent VLM
/// call that looks once at the candidate and answers yes / uncertain / no.
///
/// It perceives the candidate from a coarser view (evidence times `view_evidence_scale`),
/// with its own random stream, ignores each stated target attribute with probability
/// `ignore_attribute`, counts a near colour as a match, and is overconfident and biased
/// towards yes: no mismatch gives "yes" even when nothing could be checked, one mismatch gives
/// "yes" with probability `one_mismatch_yes`, and "uncertain" is said only below
/// `uncertain_below_evidence`, with probability `uncertain_rate`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct JudgeConfig {
    /// Evidence multiplier of the judge's single, coarser view. Chosen: the judge sees one
    /// crop once, where the similarity pipeline re-describes a candidate from closer views;
    /// 0.6 puts a candidate seen at 2-4 m where descriptions start to guess.
    pub view_evidence_scale: f64,
    /// Chance that the judge ignores a given target attribute. Chosen: a single prompt with a
    /// list of facts is answered from the salient ones (category, colour).
    pub ignore_attribute: f64,
    /// Chance of "yes" despite one mismatch. Chosen: the yes-bias that POPE measures in
    /// LVLMs' yes/no answers; about one in three, so one contradicted detail often passes.
    pub one_mismatch_yes: f64,
    /// Chance of "yes" for a look-alike category. Chosen: POPE's adversarial split (absent
    /// objects that co-occur with what is shown) draws far more false "yes" than its random
    /// split; a look-alike is closer still, so a high share.
    pub look_alike_yes: f64,
    /// Below this evidence the judge may say "uncertain". Chosen: only a barely visible
    /// candidate (a few hundred pixels, far or mostly hidden) makes it hesitate.
    pub uncertain_below_evidence: f64,
    /// Chance of "uncertain" when the evidence is low. Chosen: overconfident models rarely
    /// abstain.
    pub uncertain_rate: f64,
}

impl Default for JudgeConfig {
    fn default() -> Self {
        Self {
            view_evidence_scale: 0.6,
            ignore_attribute: 0.35,
            one_mismatch_yes: 0.35,
            look_alike_yes: 0.4,
            uncertain_below_evidence: 0.25,
            uncertain_rate: 0.3,
        }
    }
}

/// Room recognition from the objects in view, and the image-text score.
///
/// The room posterior is `P(room | view) ∝ base(room) * Π_i typicality(category_i, room) ^
/// (weight_i * context_gain)`, over the visible objects `i` with `weight_i = evidence_i`
/// (neighbours of a candidate also weighted by closeness), with the backend's own
/// typicality table ([`crate::room_cues`]); a view with no objects is close to the base
/// rates. The log-probabilities get Gaussian noise of `logit_noise_sd`; a described room is
/// drawn from the posterior sharpened by `describe_sharpness`. Image-text score: `itm_base +
/// itm_object_gain * object_cue + itm_room_gain * room_cue + noise`, `object_cue =
/// sqrt(min(1, category pixels / itm_full_object_px))`, `room_cue` the typicality of the
/// category in the rooms of the posterior.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SceneConfig {
    /// Exponent of each visible object's typicality. Chosen so that two or three clear,
    /// typical objects make a view recognisable and a single ambiguous one does not.
    pub context_gain: f64,
    /// A long free view (median centre depth at least `open_view_m`) with few objects counts
    /// as hallway evidence of this weight. Chosen.
    pub open_view_weight: f64,
    /// See `open_view_weight`, metres.
    pub open_view_m: f64,
    /// Noise on room log-probabilities, nats. Chosen.
    pub logit_noise_sd: f64,
    /// Exponent applied to the posterior before a description draws its room. Chosen: 1 is
    /// sampling, larger is closer to the arg-max.
    pub describe_sharpness: f64,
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
            context_gain: 1.0,
            open_view_weight: 0.8,
            open_view_m: 4.0,
            logit_noise_sd: 0.3,
            describe_sharpness: 2.0,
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
    /// Segmentation noise.
    pub segmentation: SegmentationConfig,
    /// Description noise.
    pub description: DescriptionConfig,
    /// The direct judge's model.
    pub judge: JudgeConfig,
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
            segmentation: SegmentationConfig::default(),
            description: DescriptionConfig::default(),
            judge: JudgeConfig::default(),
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
        c.detection.off_axis_recall_loss = 0.0;
        c.detection.duplicate_rate = 0.0;
        c.detection.look_alikes.clear();
        c.detection.unrelated_false_positive_rate = 0.0;
        c.detection.hallucination_rate = 0.0;
        c.detection.score_noise_sd = 0.0;
        c.detection.box_jitter_frac = 0.0;
        c.segmentation.boundary_sd_px = 0.0;
        c.segmentation.bleed_rate = 0.0;
        c.segmentation.hole_rate = 0.0;
        c.vqa.max_certainty = 0.999;
        c.vqa.true_belief_min = 0.999;
        c.vqa.true_belief_max = 0.999;
        c.vqa.logit_noise_sd = 0.0;
        c.vqa.unrelated_belief = 0.001;
        c.vqa.look_alike_yes_bias = 0.0;
        c.vqa.absent_yes_bias = 0.0;
        let d = &mut c.description;
        d.colour_bias_lab = 0.0;
        d.colour_view_jitter_lab = 0.0;
        d.material_error_near = 0.0;
        d.shape_error_near = 0.0;
        d.size_error_near = 0.0;
        d.texture_error_near = 0.0;
        d.error_far = 0.0;
        d.hedge_max = 0.0;
        d.omit_minor_near = 0.0;
        d.omit_major_near = 0.0;
        d.omit_max = 0.0;
        d.nearby_confusion = 0.0;
        d.omit_placement = 0.0;
        c.judge.view_evidence_scale = 1.0;
        c.judge.ignore_attribute = 0.0;
        c.judge.one_mismatch_yes = 0.0;
        c.judge.look_alike_yes = 0.0;
        c.judge.uncertain_rate = 0.0;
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
        unit("detection.off_axis_recall_loss", d.off_axis_recall_loss)?;
        unit("detection.duplicate_rate", d.duplicate_rate)?;
        unit("detection.duplicate_score_drop", d.duplicate_score_drop)?;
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
        let g = &self.segmentation;
        non_negative("segmentation.boundary_sd_px", g.boundary_sd_px)?;
        positive("segmentation.reference_box_px", g.reference_box_px)?;
        unit("segmentation.bleed_rate", g.bleed_rate)?;
        non_negative("segmentation.bleed_band_px", g.bleed_band_px)?;
        non_negative("segmentation.bleed_depth_m", g.bleed_depth_m)?;
        unit("segmentation.hole_rate", g.hole_rate)?;
        unit("segmentation.hole_max_frac", g.hole_max_frac)?;
        unit("segmentation.min_object_share", g.min_object_share)?;
        let q = &self.vqa;
        unit("vqa.min_certainty", q.min_certainty)?;
        unit("vqa.max_certainty", q.max_certainty)?;
        unit("vqa.true_belief_min", q.true_belief_min)?;
        unit("vqa.true_belief_max", q.true_belief_max)?;
        non_negative("vqa.look_alike_belief_scale", q.look_alike_belief_scale)?;
        unit("vqa.look_alike_yes_bias", q.look_alike_yes_bias)?;
        unit("vqa.unrelated_belief", q.unrelated_belief)?;
        unit("vqa.absent_yes_bias", q.absent_yes_bias)?;
        unit("vqa.background_evidence", q.background_evidence)?;
        non_negative("vqa.logit_noise_sd", q.logit_noise_sd)?;
        unit("vqa.min_mask_share", q.min_mask_share)?;
        let s = &self.description;
        non_negative("description.colour_bias_lab", s.colour_bias_lab)?;
        non_negative(
            "description.colour_view_jitter_lab",
            s.colour_view_jitter_lab,
        )?;
        non_negative("description.colour_constancy_gain", s.colour_constancy_gain)?;
        unit("description.material_error_near", s.material_error_near)?;
        unit("description.material_unseen_omit", s.material_unseen_omit)?;
        unit("description.shape_error_near", s.shape_error_near)?;
        unit("description.size_error_near", s.size_error_near)?;
        unit("description.texture_error_near", s.texture_error_near)?;
        unit("description.error_far", s.error_far)?;
        unit("description.hedge_max", s.hedge_max)?;
        unit("description.omit_minor_near", s.omit_minor_near)?;
        unit("description.omit_major_near", s.omit_major_near)?;
        unit("description.omit_max", s.omit_max)?;
        unit("description.nearby_confusion", s.nearby_confusion)?;
        unit("description.nearby_gap_frac", s.nearby_gap_frac)?;
        non_negative("description.nearby_depth_m", s.nearby_depth_m)?;
        non_negative("description.wall_behind_m", s.wall_behind_m)?;
        unit("description.omit_placement", s.omit_placement)?;
        let j = &self.judge;
        unit("judge.view_evidence_scale", j.view_evidence_scale)?;
        unit("judge.ignore_attribute", j.ignore_attribute)?;
        unit("judge.one_mismatch_yes", j.one_mismatch_yes)?;
        unit("judge.look_alike_yes", j.look_alike_yes)?;
        unit("judge.uncertain_below_evidence", j.uncertain_below_evidence)?;
        unit("judge.uncertain_rate", j.uncertain_rate)?;
        let c = &self.scene;
        non_negative("scene.context_gain", c.context_gain)?;
        non_negative("scene.open_view_weight", c.open_view_weight)?;
        non_negative("scene.open_view_m", c.open_view_m)?;
        non_negative("scene.logit_noise_sd", c.logit_noise_sd)?;
        positive("scene.describe_sharpness", c.describe_sharpness)?;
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
