//! The output guard of the failure policy: every model answer is checked against its
//! operation's range, an unusable answer is asked for again (bounded retries with backoff),
//! and what still fails goes to the operation's documented fallback.
//!
//! Layers of the policy, from the wire up:
//!
//! 1. The HTTP transport retries what the server did not answer (time-outs, refused
//!    connections, HTTP 408/429/5xx) with its own backoff (`[models.http.*.transport.backoff]`).
//! 2. [`Guarded`] checks what the server did answer: malformed or unparseable output, missing
//!    log-probabilities, and values out of range (scores outside `[0, 1]`, boxes outside the
//!    image, masks of another size, positive log-probabilities, path ids never offered) are
//!    [`ModelError`]s, retried up to [`GuardConfig::max_retries`] times, bypassing the
//!    request cache so that the server is asked again.
//! 3. What still fails is the operation's fallback: [`Operation::fallback`] documents each one.
//!    The guard applies the one it can apply itself (a failed phrasing uses the built-in
//!    template); the others are the agent's (a failed call is "unknown").
//!
//! Every retry and fallback is counted in the [`CostMeter`] per operation: retries and the
//! guard's own fallback (with its reason, [`CostMeter::last_fallback_reason`]) by the guard,
//! the agent's fallbacks (a call that returns an error) by [`crate::Counted`].

use std::sync::Arc;
use std::time::Duration;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::builtin::BuiltinLanguage;
use crate::cost::CostMeter;
use crate::error::ModelError;
use crate::ops::*;
use crate::types::{FrameRef, PixelBox, TargetFacts};

/// Retries of unusable model answers (`[models.failure]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GuardConfig {
    /// Retries of an unusable answer (malformed, out of range, no log-probabilities).
    pub max_retries: u32,
    /// Wait before the first retry, milliseconds; doubled for each further retry.
    pub initial_delay_ms: u64,
    /// Longest wait between two tries, milliseconds.
    pub max_delay_ms: u64,
}

impl Default for GuardConfig {
    fn default() -> Self {
        Self {
            max_retries: 2,
            initial_delay_ms: 100,
            max_delay_ms: 2_000,
        }
    }
}

/// A [`GuardConfig`] out of range.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GuardConfigError {
    /// More retries than [`MAX_GUARD_RETRIES`].
    #[error("max_retries = {0} is more than {MAX_GUARD_RETRIES} (MAX_GUARD_RETRIES)")]
    TooManyRetries(u32),
    /// `initial_delay_ms` above `max_delay_ms`.
    #[error("initial_delay_ms = {initial} is above max_delay_ms = {max}")]
    DelayOrder {
        /// `initial_delay_ms`.
        initial: u64,
        /// `max_delay_ms`.
        max: u64,
    },
}

/// Most retries of one answer the guard accepts in its settings.
pub const MAX_GUARD_RETRIES: u32 = 10;

impl GuardConfig {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), GuardConfigError> {
        if self.max_retries > MAX_GUARD_RETRIES {
            return Err(GuardConfigError::TooManyRetries(self.max_retries));
        }
        if self.initial_delay_ms > self.max_delay_ms {
            return Err(GuardConfigError::DelayOrder {
                initial: self.initial_delay_ms,
                max: self.max_delay_ms,
            });
        }
        Ok(())
    }

    /// The wait before retry `retry` (0-based): `initial * 2^retry`, at most `max`.
    pub fn delay(&self, retry: u32) -> Duration {
        let factor = 1u64.checked_shl(retry.min(32)).unwrap_or(u64::MAX);
        Duration::from_millis(
            self.initial_delay_ms
                .saturating_mul(factor)
                .min(self.max_delay_ms),
        )
    }
}

impl Operation {
    /// What the agent does when this operation gives no usable result after the retries.
    pub fn fallback(self) -> &'static str {
        match self {
            Operation::ImageTextScore => "the frame adds nothing to the value map",
            Operation::Detect => "the frame proposes no candidates",
            Operation::Segment => "the proposal is dropped",
            Operation::LabelRoom => "the view adds nothing to the room map",
            Operation::VerifyRegion => {
                "\"I don't know\" with uniform log-probabilities: the gate rejects the proposal"
            }
            Operation::DescribeCandidate
            | Operation::VerificationTriples
            | Operation::RefineEvidence
            | Operation::Similarity
            | Operation::JudgeCandidate => "the candidate stays unverified (pending)",
            Operation::MatchRoute => "the route answer opens no route session",
            Operation::ParseRouteIntent => {
                "the answer gives no route intent (no heading, rooms or landmarks)"
            }
            Operation::AnswerToFacts => "the answer adds no facts",
            Operation::PhraseQuestion => "the built-in template phrases the question",
            Operation::RoomRelevance => "rooms get no commonsense prior",
        }
    }
}

/// Wraps a backend with the output guard (see the module documentation).
///
/// Implements [`Perception`], [`Vlm`] and [`Language`] whenever the wrapped backend does.
/// Put it inside [`crate::Counted`], so that a call is counted once however many tries it took.
#[derive(Debug)]
pub struct Guarded<B> {
    inner: B,
    config: GuardConfig,
    meter: Option<Arc<CostMeter>>,
    template: BuiltinLanguage,
}

impl<B> Guarded<B> {
    /// Wraps `inner`; retries and fallbacks are counted in `meter` when given.
    pub fn new(inner: B, config: GuardConfig, meter: Option<Arc<CostMeter>>) -> Self {
        Self {
            inner,
            config,
            meter,
            template: BuiltinLanguage::new(),
        }
    }

    /// The wrapped backend.
    pub fn inner(&self) -> &B {
        &self.inner
    }

    fn guarded<T>(
        &self,
        operation: Operation,
        call: impl Fn(&B) -> Result<T, ModelError>,
        check: impl Fn(&T) -> Result<(), String>,
    ) -> Result<T, ModelError> {
        let mut retry = 0;
        loop {
            let result = if retry == 0 {
                call(&self.inner)
            } else {
                // A retry asks the server again rather than its cached reply.
                #[cfg(feature = "http")]
                let result = crate::http::transport::bypassing_cache(|| call(&self.inner));
                #[cfg(not(feature = "http"))]
                let result = call(&self.inner);
                result
            };
            let result = result.and_then(|value| match check(&value) {
                Ok(()) => Ok(value),
                Err(what) => Err(ModelError::OutOfRange { what }),
            });
            match result {
                Err(error) if error.is_bad_output() && retry < self.config.max_retries => {
                    if let Some(meter) = &self.meter {
                        meter.record_retry(operation);
                    }
                    std::thread::sleep(self.config.delay(retry));
                    retry += 1;
                }
                other => return other,
            }
        }
    }
}

/// Fails unless `value` is a finite number in `[0, 1]`.
fn unit(what: &str, value: f32) -> Result<(), String> {
    if value.is_finite() && (0.0..=1.0).contains(&value) {
        Ok(())
    } else {
        Err(format!("{what} {value} is outside [0, 1]"))
    }
}

/// Tolerance of box edges beyond the image border, pixels (rounding of normalised boxes).
const BOX_TOLERANCE_PX: f32 = 1.0;

/// Fails unless `b` is a non-empty box inside a `width x height` image.
fn inside(what: &str, b: &PixelBox, width_px: u32, height_px: u32) -> Result<(), String> {
    let (w, h) = (width_px as f32, height_px as f32);
    let finite = [b.u_min_px, b.v_min_px, b.u_max_px, b.v_max_px]
        .iter()
        .all(|x| x.is_finite());
    let t = BOX_TOLERANCE_PX;
    if finite
        && b.u_min_px < b.u_max_px
        && b.v_min_px < b.v_max_px
        && b.u_min_px >= -t
        && b.v_min_px >= -t
        && b.u_max_px <= w + t
        && b.v_max_px <= h + t
    {
        Ok(())
    } else {
        Err(format!(
            "{what} ({}, {})-({}, {}) px is empty or outside the {width_px}x{height_px} image",
            b.u_min_px, b.v_min_px, b.u_max_px, b.v_max_px
        ))
    }
}

/// Largest log-probability accepted (rounding above 0).
const MAX_LOGPROB: f64 = 1e-6;

fn check_logprobs(answer: &RegionVerification) -> Result<(), String> {
    let l = answer.logprobs;
    let values = [l.yes, l.no, l.unknown];
    if values.iter().any(|x| !x.is_finite() || *x > MAX_LOGPROB) {
        return Err(format!(
            "log-probabilities yes {}, no {}, unknown {} are not all at most 0",
            l.yes, l.no, l.unknown
        ));
    }
    if values.iter().all(|x| *x <= AnswerLogprobs::FLOOR) {
        return Err("no log-probability of yes, no or unknown was reported".into());
    }
    Ok(())
}

impl<B: Perception> Perception for Guarded<B> {
    fn image_text_score(
        &self,
        frame: FrameRef<'_>,
        request: &ImageTextScoreRequest,
    ) -> Result<ImageTextScore, ModelError> {
        self.guarded(
            Operation::ImageTextScore,
            |b| b.image_text_score(frame, request),
            |s| unit("score", s.score),
        )
    }

    fn detect(
        &self,
        frame: FrameRef<'_>,
        request: &DetectionRequest,
    ) -> Result<Detections, ModelError> {
        let (w, h) = (frame.width_px(), frame.height_px());
        self.guarded(
            Operation::Detect,
            |b| b.detect(frame, request),
            |d| {
                for (i, det) in d.detections.iter().enumerate() {
                    unit(&format!("detection {i} score"), det.score)?;
                    inside(&format!("detection {i} box"), &det.box_px, w, h)?;
                }
                Ok(())
            },
        )
    }

    fn segment(
        &self,
        frame: FrameRef<'_>,
        request: &SegmentationRequest,
    ) -> Result<Segmentation, ModelError> {
        let (w, h) = (frame.width_px(), frame.height_px());
        self.guarded(
            Operation::Segment,
            |b| b.segment(frame, request),
            |s| {
                let (mw, mh) = (s.mask.width_px(), s.mask.height_px());
                if (mw, mh) == (w, h) {
                    Ok(())
                } else {
                    Err(format!("mask {mw}x{mh} px for a {w}x{h} image"))
                }
            },
        )
    }

    fn scores_beside_detection(&self) -> bool {
        self.inner.scores_beside_detection()
    }
}

impl<B: Vlm> Vlm for Guarded<B> {
    fn label_room(
        &self,
        frame: FrameRef<'_>,
        request: &RoomLabelRequest,
    ) -> Result<RoomLabelling, ModelError> {
        self.guarded(
            Operation::LabelRoom,
            |b| b.label_room(frame, request),
            |r| {
                r.probabilities
                    .iter()
                    .try_for_each(|p| unit(&format!("probability of {:?}", p.room), p.probability))
            },
        )
    }

    fn verify_region(
        &self,
        frame: FrameRef<'_>,
        request: &RegionVerificationRequest,
    ) -> Result<RegionVerification, ModelError> {
        self.guarded(
            Operation::VerifyRegion,
            |b| b.verify_region(frame, request),
            check_logprobs,
        )
    }

    fn describe_candidate(
        &self,
        frame: FrameRef<'_>,
        request: &DescribeRequest,
    ) -> Result<CandidateDescription, ModelError> {
        self.guarded(
            Operation::DescribeCandidate,
            |b| b.describe_candidate(frame, request),
            |_| Ok(()),
        )
    }

    fn judge_candidate(
        &self,
        frame: FrameRef<'_>,
        request: &JudgeRequest,
    ) -> Result<CandidateJudgment, ModelError> {
        self.guarded(
            Operation::JudgeCandidate,
            |b| b.judge_candidate(frame, request),
            |_| Ok(()),
        )
    }
}

impl<B: Language> Language for Guarded<B> {
    fn answer_to_facts(&self, request: &AnswerToFactsRequest) -> Result<TargetFacts, ModelError> {
        self.guarded(
            Operation::AnswerToFacts,
            |b| b.answer_to_facts(request),
            |_| Ok(()),
        )
    }

    fn verification_triples(
        &self,
        request: &TriplesRequest,
    ) -> Result<VerificationTriples, ModelError> {
        self.guarded(
            Operation::VerificationTriples,
            |b| b.verification_triples(request),
            |_| Ok(()),
        )
    }

    fn refine_evidence(&self, request: &RefineRequest) -> Result<RefinedEvidence, ModelError> {
        self.guarded(
            Operation::RefineEvidence,
            |b| b.refine_evidence(request),
            |_| Ok(()),
        )
    }

    fn similarity(&self, request: &SimilarityRequest) -> Result<SimilarityScore, ModelError> {
        self.guarded(
            Operation::Similarity,
            |b| b.similarity(request),
            |s| unit("similarity", s.score),
        )
    }

    fn match_route(&self, request: &RouteMatchRequest) -> Result<RouteMatch, ModelError> {
        self.guarded(
            Operation::MatchRoute,
            |b| b.match_route(request),
            |m| {
                if request.paths.iter().any(|p| p.id == m.path_id) {
                    Ok(())
                } else {
                    Err(format!("path id {} was not offered", m.path_id))
                }
            },
        )
    }

    fn parse_route_intent(&self, request: &RouteIntentRequest) -> Result<RouteIntent, ModelError> {
        self.guarded(
            Operation::ParseRouteIntent,
            |b| b.parse_route_intent(request),
            |_| Ok(()),
        )
    }

    fn phrase_question(&self, request: &QuestionRequest) -> Result<PhrasedQuestion, ModelError> {
        let phrased = self.guarded(
            Operation::PhraseQuestion,
            |b| b.phrase_question(request),
            |q| {
                if q.text.trim().is_empty() {
                    Err("the question is empty".into())
                } else {
                    Ok(())
                }
            },
        );
        match phrased {
            Ok(q) => Ok(q),
            Err(error) => {
                if let Some(meter) = &self.meter {
                    meter.record_fallback(Operation::PhraseQuestion, &error.to_string());
                }
                self.template.phrase_question(request)
            }
        }
    }

    fn room_relevance(&self, request: &RoomRelevanceRequest) -> Result<RoomRelevance, ModelError> {
        self.guarded(
            Operation::RoomRelevance,
            |b| b.room_relevance(request),
            |r| {
                r.scores
                    .iter()
                    .try_for_each(|s| unit(&format!("relevance of {:?}", s.room), s.score))
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use std::sync::atomic::{AtomicU32, Ordering};

    use sain_types::{QuestionKind, RgbImage};

    use super::*;
    use crate::testing::FakeModels;

    /// Models whose image-text score and detection give out-of-range answers for the first
    /// `bad` calls, then good ones; segmentation times out, similarity and route matching are
    /// out of range, phrasing is malformed. Also the count of perception calls.
    fn flaky(bad: u32) -> (FakeModels, Arc<AtomicU32>) {
        let calls = Arc::new(AtomicU32::new(0));
        let is_bad = {
            let calls = Arc::clone(&calls);
            move || calls.fetch_add(1, Ordering::SeqCst) < bad
        };
        let is_bad_box = is_bad.clone();
        let models = FakeModels::new()
            .with_image_text_score(move |_, _| {
                Ok(ImageTextScore {
                    score: if is_bad() { 1.5 } else { 0.5 },
                })
            })
            .with_detect(move |_, _| {
                let box_px = if is_bad_box() {
                    PixelBox::new(10.0, 10.0, 500.0, 20.0)
                } else {
                    PixelBox::new(10.0, 10.0, 20.0, 20.0)
                };
                Ok(Detections {
                    detections: vec![Detection {
                        box_px,
                        score: 0.9,
                        phrase: "chair".into(),
                    }],
                })
            })
            .with_segment(|_, _| Err(ModelError::Timeout { after_ms: 5 }))
            .with_similarity(|_| {
                Ok(SimilarityScore {
                    score: -0.2,
                    reason: String::new(),
                })
            })
            .with_match_route(|_| {
                Ok(RouteMatch {
                    path_id: 99,
                    reason: String::new(),
                })
            })
            .with_phrase_question(|_| {
                Err(ModelError::MalformedResponse {
                    detail: "not JSON".into(),
                })
            });
        (models, calls)
    }

    fn quick(max_retries: u32) -> GuardConfig {
        GuardConfig {
            max_retries,
            initial_delay_ms: 1,
            max_delay_ms: 2,
        }
    }

    #[test]
    fn out_of_range_answers_are_retried_then_accepted() {
        let meter = Arc::new(CostMeter::new());
        let guarded = Guarded::new(flaky(2).0, quick(2), Some(Arc::clone(&meter)));
        let image = RgbImage::new(64, 48);
        let frame = FrameRef::new(&image, 0);
        let request = ImageTextScoreRequest { text: "x".into() };
        assert_eq!(
            guarded.image_text_score(frame, &request).unwrap().score,
            0.5
        );
        assert_eq!(meter.snapshot().of(Operation::ImageTextScore).retries, 2);
        let (models, calls) = flaky(3);
        let guarded = Guarded::new(models, quick(2), None);
        let e = guarded.image_text_score(frame, &request).unwrap_err();
        assert!(e.to_string().contains("outside [0, 1]"), "{e}");
        assert_eq!(calls.load(Ordering::SeqCst), 3);
    }

    #[test]
    fn boxes_outside_the_image_and_foreign_path_ids_are_refused() {
        let guarded = Guarded::new(flaky(u32::MAX).0, quick(0), None);
        let image = RgbImage::new(64, 48);
        let frame = FrameRef::new(&image, 0);
        let e = guarded
            .detect(frame, &DetectionRequest::phrase("chair"))
            .unwrap_err();
        assert!(e.to_string().contains("outside the 64x48 image"), "{e}");
        let e = guarded
            .similarity(&SimilarityRequest {
                evidence: String::new(),
                facts: TargetFacts::default(),
            })
            .unwrap_err();
        assert!(matches!(e, ModelError::OutOfRange { .. }), "{e:?}");
        let e = guarded
            .match_route(&RouteMatchRequest {
                answer: "left".into(),
                paths: vec![PathDescription {
                    id: 1,
                    text: "left".into(),
                    cues: None,
                }],
                current_room: None,
                target: None,
            })
            .unwrap_err();
        assert!(e.to_string().contains("path id 99"), "{e}");
    }

    #[test]
    fn transport_failures_are_not_retried_by_the_guard() {
        let meter = Arc::new(CostMeter::new());
        let guarded = Guarded::new(flaky(0).0, quick(3), Some(Arc::clone(&meter)));
        let image = RgbImage::new(64, 48);
        let frame = FrameRef::new(&image, 0);
        let request = SegmentationRequest {
            box_px: PixelBox::new(1.0, 1.0, 5.0, 5.0),
        };
        assert!(matches!(
            guarded.segment(frame, &request),
            Err(ModelError::Timeout { .. })
        ));
        assert_eq!(meter.snapshot().of(Operation::Segment).retries, 0);
    }

    #[test]
    fn a_failed_phrasing_uses_the_template_and_is_counted() {
        let meter = Arc::new(CostMeter::new());
        let guarded = Guarded::new(flaky(0).0, quick(1), Some(Arc::clone(&meter)));
        let q = guarded
            .phrase_question(&QuestionRequest {
                kind: QuestionKind::Route,
                category: "sofa".into(),
                facts: TargetFacts::default(),
                focus: None,
                variant: 0,
            })
            .unwrap();
        assert!(!q.text.is_empty());
        let cost = meter.snapshot().of(Operation::PhraseQuestion);
        assert_eq!((cost.retries, cost.fallbacks), (1, 1));
        let reason = meter
            .last_fallback_reason(Operation::PhraseQuestion)
            .unwrap();
        assert!(reason.contains("not JSON"), "{reason}");
    }

    #[test]
    fn an_unusable_answer_counts_one_fallback_once_counted() {
        // Inside Counted, as the evaluation builds it: an answer still out of range after the
        // retries is an error, for which the agent applies the operation's fallback.
        let meter = Arc::new(CostMeter::new());
        let backend = crate::Counted::new(
            Guarded::new(flaky(u32::MAX).0, quick(1), Some(Arc::clone(&meter))),
            Arc::clone(&meter),
        );
        let request = SimilarityRequest {
            evidence: String::new(),
            facts: TargetFacts::default(),
        };
        assert!(backend.similarity(&request).is_err());
        let cost = meter.snapshot().of(Operation::Similarity);
        assert_eq!(
            (cost.calls, cost.retries, cost.failures, cost.fallbacks),
            (1, 1, 1, 1)
        );
    }

    #[test]
    fn unusable_logprobs_are_refused() {
        let ok = RegionVerification {
            answer: VerifyAnswer::Yes,
            logprobs: AnswerLogprobs::new(-0.1, -3.0, -4.0),
        };
        assert!(check_logprobs(&ok).is_ok());
        let positive = RegionVerification {
            logprobs: AnswerLogprobs::new(0.5, -3.0, -4.0),
            ..ok
        };
        assert!(check_logprobs(&positive).is_err());
        let missing = RegionVerification {
            logprobs: AnswerLogprobs::new(f64::NAN, f64::NEG_INFINITY, -40.0),
            ..ok
        };
        assert!(check_logprobs(&missing)
            .unwrap_err()
            .contains("no log-probability"));
    }

    #[test]
    fn delays_double_up_to_the_maximum_and_settings_are_checked() {
        let c = GuardConfig {
            max_retries: 3,
            initial_delay_ms: 100,
            max_delay_ms: 300,
        };
        assert_eq!(c.delay(0), Duration::from_millis(100));
        assert_eq!(c.delay(1), Duration::from_millis(200));
        assert_eq!(c.delay(5), Duration::from_millis(300));
        assert_eq!(c.delay(1000), Duration::from_millis(300));
        assert!(GuardConfig::default().validate().is_ok());
        assert!(GuardConfig {
            max_retries: 11,
            ..c
        }
        .validate()
        .is_err());
        for op in Operation::ALL {
            assert!(!op.fallback().is_empty());
        }
    }
}
