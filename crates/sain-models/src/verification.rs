//! Similarity-based instance verification, and the ablation's direct judgment.
//!
//! For an accepted candidate: the VLM describes it (`d_i`), the LLM turns description and
//! target facts into triples `(q, a, u)`, the certain answers refine the description
//! (`d~_i`), the LLM scores the refined evidence against the facts (`s_i` in `[0, 1]`), and two
//! thresholds map the score to a [`CandidateLabel`].

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::error::ModelError;
use crate::ops::{
    CandidateJudgment, DescribeRequest, JudgeRequest, JudgeVerdict, Language, MarkedRegion,
    RefineRequest, SimilarityRequest, TriplesRequest, VerificationTriples, Vlm,
};
use crate::types::{FrameRef, TargetFacts};

/// The state of an object candidate in the object map.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CandidateLabel {
    /// Accepted by the gate, not verified yet.
    Unverified,
    /// Middle similarity: re-observe or ask a disambiguation question.
    Pending,
    /// High similarity (or a "yes" from the oracle): approach and stop.
    Confirmed,
    /// Low similarity (or a "no" from the oracle): not the target.
    Rejected,
}

impl CandidateLabel {
    /// Lower-case name used in records.
    pub fn name(self) -> &'static str {
        match self {
            CandidateLabel::Unverified => "unverified",
            CandidateLabel::Pending => "pending",
            CandidateLabel::Confirmed => "confirmed",
            CandidateLabel::Rejected => "rejected",
        }
    }
}

/// Errors from checking a [`VerificationConfig`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum VerificationConfigError {
    /// The thresholds break `0 <= tau_low < tau_high <= 1`.
    #[error("need 0 <= tau_low < tau_high <= 1, got tau_low = {tau_low}, tau_high = {tau_high}")]
    BadThresholds {
        /// The lower threshold.
        tau_low: f32,
        /// The upper threshold.
        tau_high: f32,
    },
}

/// Thresholds of the similarity-to-label mapping.
///
/// The paper gives no values. The defaults split `[0, 1]` so that "most known attributes
/// disagree" (below 0.35) rejects, "most agree" (0.75 and above) confirms, and the wide middle
/// leaves the decision to re-observation or a disambiguation question; with the built-in
/// similarity (weighted attribute agreement) one contradicted colour out of colour, shape and
/// room lands in the middle band.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VerificationConfig {
    /// `tau_low`: scores below it are rejected. Unitless, in `[0, 1]`.
    pub tau_low: f32,
    /// `tau_high`: scores at or above it are confirmed. Unitless, in `[0, 1]`.
    pub tau_high: f32,
}

impl Default for VerificationConfig {
    fn default() -> Self {
        Self {
            tau_low: 0.35,
            tau_high: 0.75,
        }
    }
}

impl VerificationConfig {
    /// Checks `0 <= tau_low < tau_high <= 1`.
    pub fn validate(&self) -> Result<(), VerificationConfigError> {
        let ok = self.tau_low >= 0.0 && self.tau_low < self.tau_high && self.tau_high <= 1.0;
        if ok {
            Ok(())
        } else {
            Err(VerificationConfigError::BadThresholds {
                tau_low: self.tau_low,
                tau_high: self.tau_high,
            })
        }
    }

    /// The label of a similarity score: rejected below `tau_low`, confirmed at or above
    /// `tau_high`, pending in between. A NaN score is pending.
    pub fn label(&self, score: f32) -> CandidateLabel {
        if score < self.tau_low {
            CandidateLabel::Rejected
        } else if score >= self.tau_high {
            CandidateLabel::Confirmed
        } else {
            CandidateLabel::Pending
        }
    }
}

/// Everything the verification produced, for the agent's trace.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VerificationOutcome {
    /// The candidate description `d_i`.
    pub description: String,
    /// The triples `Q_i`.
    pub triples: VerificationTriples,
    /// The certain answers `F^_i`.
    pub certain_answers: Vec<String>,
    /// The refined evidence `d~_i`.
    pub refined_evidence: String,
    /// The similarity `s_i`, clamped to `[0, 1]`.
    pub similarity: f32,
    /// The similarity backend's reason.
    pub reason: String,
    /// The resulting label `z_i`.
    pub label: CandidateLabel,
}

/// The text half of the verification: triples, certain answers, refinement, similarity, label.
///
/// Errors if a step fails or the similarity is not a number.
pub fn verify_description(
    language: &dyn Language,
    description: &str,
    facts: &TargetFacts,
    config: &VerificationConfig,
) -> Result<VerificationOutcome, ModelError> {
    let triples = language.verification_triples(&TriplesRequest {
        description: description.to_string(),
        facts: facts.clone(),
    })?;
    let certain_answers = triples.certain_answers();
    let refined = language.refine_evidence(&RefineRequest {
        description: description.to_string(),
        certain_answers: certain_answers.clone(),
    })?;
    let similarity = language.similarity(&SimilarityRequest {
        evidence: refined.text.clone(),
        facts: facts.clone(),
    })?;
    if !similarity.score.is_finite() {
        return Err(ModelError::MalformedResponse {
            detail: format!("similarity is not a number: {}", similarity.score),
        });
    }
    let score = similarity.score.clamp(0.0, 1.0);
    Ok(VerificationOutcome {
        description: description.to_string(),
        triples,
        certain_answers,
        refined_evidence: refined.text,
        similarity: score,
        reason: similarity.reason,
        label: config.label(score),
    })
}

/// The full verification of a marked candidate: describe with the VLM, then
/// [`verify_description`].
pub fn verify_candidate(
    vlm: &dyn Vlm,
    language: &dyn Language,
    frame: FrameRef<'_>,
    region: &MarkedRegion,
    category: &str,
    facts: &TargetFacts,
    config: &VerificationConfig,
) -> Result<VerificationOutcome, ModelError> {
    let description = vlm.describe_candidate(
        frame,
        &DescribeRequest {
            region: region.clone(),
            category: category.to_string(),
        },
    )?;
    verify_description(language, &description.text, facts, config)
}

/// The label of a direct verdict: yes confirms, uncertain is pending, no rejects.
pub fn label_for_verdict(verdict: JudgeVerdict) -> CandidateLabel {
    match verdict {
        JudgeVerdict::Yes => CandidateLabel::Confirmed,
        JudgeVerdict::Uncertain => CandidateLabel::Pending,
        JudgeVerdict::No => CandidateLabel::Rejected,
    }
}

/// The similarity-verifier ablation: one direct VLM prompt with the image and the target
/// information, answering yes / uncertain / no, mapped by [`label_for_verdict`].
pub fn judge_directly(
    vlm: &dyn Vlm,
    frame: FrameRef<'_>,
    region: &MarkedRegion,
    facts: &TargetFacts,
) -> Result<(CandidateLabel, CandidateJudgment), ModelError> {
    let judgment = vlm.judge_candidate(
        frame,
        &JudgeRequest {
            region: region.clone(),
            facts: facts.clone(),
        },
    )?;
    Ok((label_for_verdict(judgment.verdict), judgment))
}

#[cfg(test)]
mod tests {
    use std::sync::{Arc, Mutex};

    use sain_types::RgbImage;

    use super::*;
    use crate::ops::*;
    use crate::testing::FakeModels;
    use crate::types::{Attribute, BinaryMask, Fact, PixelBox};

    fn triple(answer: &str, certain: bool) -> VerificationTriple {
        VerificationTriple {
            question: "q".into(),
            answer: answer.into(),
            certain,
            attribute: Some(Attribute::Colour),
        }
    }

    /// A scripted language backend: triples from a fixed list, refinement keeps only the
    /// certain answers, similarity is `score`. Also what refinement was given.
    fn scripted(score: f32) -> (FakeModels, Arc<Mutex<Vec<String>>>) {
        let triples = vec![
            triple("it is red", true),
            triple("maybe wood", false),
            triple("in the kitchen", true),
        ];
        let refined_with = Arc::new(Mutex::new(Vec::new()));
        let noted = Arc::clone(&refined_with);
        let language = FakeModels::new()
            .with_verification_triples(move |_| {
                Ok(VerificationTriples {
                    triples: triples.clone(),
                })
            })
            .with_refine_evidence(move |r| {
                *noted.lock().unwrap() = r.certain_answers.clone();
                Ok(RefinedEvidence {
                    text: r.certain_answers.join(" "),
                })
            })
            .with_similarity(move |_| {
                Ok(SimilarityScore {
                    score,
                    reason: "scripted".into(),
                })
            });
        (language, refined_with)
    }

    #[test]
    fn thresholds_partition_the_unit_interval() {
        let c = VerificationConfig::default();
        assert_eq!(c.label(0.0), CandidateLabel::Rejected);
        assert_eq!(c.label(0.3499), CandidateLabel::Rejected);
        assert_eq!(c.label(0.35), CandidateLabel::Pending);
        assert_eq!(c.label(0.7499), CandidateLabel::Pending);
        assert_eq!(c.label(0.75), CandidateLabel::Confirmed);
        assert_eq!(c.label(1.0), CandidateLabel::Confirmed);
        let edge = VerificationConfig {
            tau_low: 0.0,
            tau_high: 1.0,
        };
        assert_eq!(edge.label(0.0), CandidateLabel::Pending);
        assert_eq!(edge.label(1.0), CandidateLabel::Confirmed);
    }

    #[test]
    fn config_validation() {
        assert!(VerificationConfig::default().validate().is_ok());
        assert!(VerificationConfig {
            tau_low: 0.6,
            tau_high: 0.6
        }
        .validate()
        .is_err());
        assert!(VerificationConfig {
            tau_low: -0.1,
            tau_high: 0.6
        }
        .validate()
        .is_err());
        assert!(VerificationConfig {
            tau_low: 0.1,
            tau_high: 1.1
        }
        .validate()
        .is_err());
    }

    #[test]
    fn only_certain_answers_reach_refinement() {
        let (lang, refined_with) = scripted(0.8);
        let facts = TargetFacts::for_category("chair").with(Fact::new(Attribute::Colour, "red"));
        let out = verify_description(&lang, "a red chair", &facts, &VerificationConfig::default())
            .unwrap();
        assert_eq!(
            *refined_with.lock().unwrap(),
            vec!["it is red", "in the kitchen"]
        );
        assert_eq!(out.certain_answers.len(), 2);
        assert_eq!(out.refined_evidence, "it is red in the kitchen");
        assert_eq!(out.label, CandidateLabel::Confirmed);
    }

    #[test]
    fn similarity_is_clamped_and_nan_is_an_error() {
        let facts = TargetFacts::default();
        let cfg = VerificationConfig::default();
        let high = verify_description(&scripted(1.7).0, "x", &facts, &cfg).unwrap();
        assert_eq!(
            (high.similarity, high.label),
            (1.0, CandidateLabel::Confirmed)
        );
        let low = verify_description(&scripted(-3.0).0, "x", &facts, &cfg).unwrap();
        assert_eq!((low.similarity, low.label), (0.0, CandidateLabel::Rejected));
        let mid = verify_description(&scripted(0.5).0, "x", &facts, &cfg).unwrap();
        assert_eq!(mid.label, CandidateLabel::Pending);
        assert!(matches!(
            verify_description(&scripted(f32::NAN).0, "x", &facts, &cfg),
            Err(ModelError::MalformedResponse { .. })
        ));
    }

    /// A VLM that describes every candidate the same way and judges with a fixed verdict; its
    /// region verification times out.
    fn fixed_vlm(verdict: JudgeVerdict) -> FakeModels {
        FakeModels::new()
            .with_verify_region(|_, _| Err(ModelError::Timeout { after_ms: 5 }))
            .with_describe_candidate(|_, r| {
                Ok(CandidateDescription {
                    text: format!("a red {}", r.category),
                })
            })
            .with_judge_candidate(move |_, _| {
                Ok(CandidateJudgment {
                    verdict,
                    reason: String::new(),
                })
            })
    }

    fn region() -> MarkedRegion {
        let b = PixelBox::new(1.0, 1.0, 3.0, 3.0);
        MarkedRegion {
            box_px: b,
            mask: BinaryMask::from_box(4, 4, &b),
        }
    }

    #[test]
    fn full_pipeline_and_direct_judgment() {
        let img = RgbImage::new(4, 4);
        let frame = FrameRef::new(&img, 7);
        let out = verify_candidate(
            &fixed_vlm(JudgeVerdict::Yes),
            &scripted(0.2).0,
            frame,
            &region(),
            "chair",
            &TargetFacts::default(),
            &VerificationConfig::default(),
        )
        .unwrap();
        assert_eq!(out.description, "a red chair");
        assert_eq!(out.label, CandidateLabel::Rejected);
        for (verdict, label) in [
            (JudgeVerdict::Yes, CandidateLabel::Confirmed),
            (JudgeVerdict::Uncertain, CandidateLabel::Pending),
            (JudgeVerdict::No, CandidateLabel::Rejected),
        ] {
            let (l, j) = judge_directly(
                &fixed_vlm(verdict),
                frame,
                &region(),
                &TargetFacts::default(),
            )
            .unwrap();
            assert_eq!((l, j.verdict), (label, verdict));
        }
    }
}
