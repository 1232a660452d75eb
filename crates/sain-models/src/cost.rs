//! Cost accounting: calls, tokens and latency per operation, for the benchmark's cost columns.
//!
//! [`CostMeter`] is the pure bookkeeping (it is handed durations; it never reads a clock).
//! [`Counted`] wraps any backend and records every call with its wall-clock latency; backends
//! that learn token counts from their server (the OpenAI-compatible one) report them to the
//! same meter with [`CostMeter::record_tokens`].

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use sain_types::QuestionKind;
use serde::{Deserialize, Serialize};

use crate::error::ModelError;
use crate::ops::*;
use crate::types::{FrameRef, TargetFacts};

/// Tokens one request used, as the server reported them.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TokenUsage {
    /// Prompt (input) tokens, images included where the server counts them.
    pub prompt_tokens: u64,
    /// Completion (output) tokens.
    pub completion_tokens: u64,
}

/// Accumulated cost of one operation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct OperationCost {
    /// Calls made (successful or not).
    pub calls: u64,
    /// Calls that gave no usable model result: returned an error, or were answered by the
    /// output guard's fallback.
    pub failures: u64,
    /// Retries of unusable answers by the output guard ([`crate::guard::Guarded`]).
    #[serde(default)]
    pub retries: u64,
    /// Calls that ended in the operation's fallback ([`Operation::fallback`]): every call
    /// that returned an error (the agent then applies the fallback) and every call the
    /// output guard answered with it (the phrasing template). Each is also a failure.
    #[serde(default)]
    pub fallbacks: u64,
    /// Calls for which the server reported token counts.
    pub calls_with_tokens: u64,
    /// Prompt tokens, summed over the calls that reported them.
    pub prompt_tokens: u64,
    /// Completion tokens, summed over the calls that reported them.
    pub completion_tokens: u64,
    /// Sum of call latencies, milliseconds.
    pub total_latency_ms: f64,
    /// Longest call latency, milliseconds.
    pub max_latency_ms: f64,
}

impl OperationCost {
    /// Mean latency per call, milliseconds (0 without calls).
    pub fn mean_latency_ms(&self) -> f64 {
        if self.calls == 0 {
            0.0
        } else {
            self.total_latency_ms / self.calls as f64
        }
    }

    /// Adds another record into this one.
    pub fn add(&mut self, other: &OperationCost) {
        self.calls += other.calls;
        self.failures += other.failures;
        self.retries += other.retries;
        self.fallbacks += other.fallbacks;
        self.calls_with_tokens += other.calls_with_tokens;
        self.prompt_tokens += other.prompt_tokens;
        self.completion_tokens += other.completion_tokens;
        self.total_latency_ms += other.total_latency_ms;
        self.max_latency_ms = self.max_latency_ms.max(other.max_latency_ms);
    }
}

/// A snapshot of the meter: cost per operation (operations never called are absent).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct CostSnapshot {
    /// Per operation.
    pub per_operation: BTreeMap<Operation, OperationCost>,
    /// The calls spent on questions, per question kind: phrasing each kind, and reading its
    /// answers (`answer_to_facts` for information answers, `match_route` for route answers);
    /// the same calls are in `per_operation` too.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub per_question_kind: BTreeMap<QuestionKind, OperationCost>,
}

impl CostSnapshot {
    /// Whether no operation was called.
    pub fn is_empty(&self) -> bool {
        self.per_operation.is_empty()
    }

    /// The sum over all operations.
    pub fn total(&self) -> OperationCost {
        let mut total = OperationCost::default();
        for cost in self.per_operation.values() {
            total.add(cost);
        }
        total
    }

    /// The cost of one operation (zero if never called).
    pub fn of(&self, operation: Operation) -> OperationCost {
        self.per_operation
            .get(&operation)
            .copied()
            .unwrap_or_default()
    }

    /// Adds another snapshot (e.g. of another episode) into this one.
    pub fn merge(&mut self, other: &CostSnapshot) {
        for (op, cost) in &other.per_operation {
            self.per_operation.entry(*op).or_default().add(cost);
        }
        for (kind, cost) in &other.per_question_kind {
            self.per_question_kind.entry(*kind).or_default().add(cost);
        }
    }
}

/// Thread-safe per-operation counters. Share it with `Arc`.
#[derive(Debug, Default)]
pub struct CostMeter {
    per_operation: Mutex<BTreeMap<Operation, OperationCost>>,
    per_question_kind: Mutex<BTreeMap<QuestionKind, OperationCost>>,
    fallback_reasons: Mutex<BTreeMap<Operation, String>>,
}

impl CostMeter {
    /// An empty meter.
    pub fn new() -> Self {
        Self::default()
    }

    fn lock(&self) -> MutexGuard<'_, BTreeMap<Operation, OperationCost>> {
        // A poisoned lock only means another thread panicked mid-update of plain counters.
        self.per_operation
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// Records one call of `operation` that took `latency` and succeeded or not. A failed
    /// call ends in the operation's fallback (the agent applies it to the error): one failure
    /// and one fallback.
    pub fn record_call(&self, operation: Operation, latency: Duration, succeeded: bool) {
        let latency_ms = latency.as_secs_f64() * 1000.0;
        let mut map = self.lock();
        let cost = map.entry(operation).or_default();
        cost.calls += 1;
        cost.failures += u64::from(!succeeded);
        cost.fallbacks += u64::from(!succeeded);
        cost.total_latency_ms += latency_ms;
        cost.max_latency_ms = cost.max_latency_ms.max(latency_ms);
    }

    /// Adds the cost of one question-related call to its question kind's total.
    pub fn record_question_call(&self, kind: QuestionKind, latency: Duration, succeeded: bool) {
        let latency_ms = latency.as_secs_f64() * 1000.0;
        let mut map = self
            .per_question_kind
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let cost = map.entry(kind).or_default();
        cost.calls += 1;
        cost.failures += u64::from(!succeeded);
        cost.fallbacks += u64::from(!succeeded);
        cost.total_latency_ms += latency_ms;
        cost.max_latency_ms = cost.max_latency_ms.max(latency_ms);
    }

    /// Records one retry of an unusable answer of `operation`.
    pub fn record_retry(&self, operation: Operation) {
        self.lock().entry(operation).or_default().retries += 1;
    }

    /// Records that a call of `operation` that returns a value was answered by its fallback
    /// instead of the model, because of `reason`: one failure and one fallback.
    pub fn record_fallback(&self, operation: Operation, reason: &str) {
        {
            let mut map = self.lock();
            let cost = map.entry(operation).or_default();
            cost.fallbacks += 1;
            cost.failures += 1;
        }
        self.reasons().insert(operation, reason.to_owned());
    }

    /// Why the latest call of `operation` recorded with [`Self::record_fallback`] was
    /// answered by its fallback.
    pub fn last_fallback_reason(&self, operation: Operation) -> Option<String> {
        self.reasons().get(&operation).cloned()
    }

    fn reasons(&self) -> MutexGuard<'_, BTreeMap<Operation, String>> {
        self.fallback_reasons
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// Records the tokens a server reported for one request of `operation` (a call that made
    /// several requests reports each).
    pub fn record_tokens(&self, operation: Operation, usage: TokenUsage) {
        let mut map = self.lock();
        let cost = map.entry(operation).or_default();
        cost.calls_with_tokens += 1;
        cost.prompt_tokens += usage.prompt_tokens;
        cost.completion_tokens += usage.completion_tokens;
    }

    /// The counters now.
    pub fn snapshot(&self) -> CostSnapshot {
        CostSnapshot {
            per_operation: self.lock().clone(),
            per_question_kind: self
                .per_question_kind
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner)
                .clone(),
        }
    }

    /// Returns the counters and sets them to zero (e.g. between episodes), forgetting the
    /// fallback reasons.
    pub fn take(&self) -> CostSnapshot {
        self.reasons().clear();
        CostSnapshot {
            per_operation: std::mem::take(&mut *self.lock()),
            per_question_kind: std::mem::take(
                &mut *self
                    .per_question_kind
                    .lock()
                    .unwrap_or_else(std::sync::PoisonError::into_inner),
            ),
        }
    }
}

/// Wraps a backend and records every call in a [`CostMeter`].
///
/// Implements [`Perception`], [`Vlm`] and [`Language`] whenever the wrapped backend does.
/// Latency is wall-clock time measured around the call; it is a cost column, never an input
/// of the agent's decisions.
#[derive(Debug)]
pub struct Counted<B> {
    inner: B,
    meter: Arc<CostMeter>,
}

impl<B> Counted<B> {
    /// Wraps `inner`, recording into `meter`.
    pub fn new(inner: B, meter: Arc<CostMeter>) -> Self {
        Self { inner, meter }
    }

    /// The meter.
    pub fn meter(&self) -> &Arc<CostMeter> {
        &self.meter
    }

    /// The wrapped backend.
    pub fn inner(&self) -> &B {
        &self.inner
    }

    fn timed<T>(
        &self,
        operation: Operation,
        call: impl FnOnce(&B) -> Result<T, ModelError>,
    ) -> Result<T, ModelError> {
        self.timed_for(operation, None, call)
    }

    fn timed_for<T>(
        &self,
        operation: Operation,
        question: Option<QuestionKind>,
        call: impl FnOnce(&B) -> Result<T, ModelError>,
    ) -> Result<T, ModelError> {
        let start = Instant::now();
        let result = call(&self.inner);
        let latency = start.elapsed();
        self.meter.record_call(operation, latency, result.is_ok());
        if let Some(kind) = question {
            self.meter
                .record_question_call(kind, latency, result.is_ok());
        }
        result
    }
}

impl<B: Perception> Perception for Counted<B> {
    fn image_text_score(
        &self,
        frame: FrameRef<'_>,
        request: &ImageTextScoreRequest,
    ) -> Result<ImageTextScore, ModelError> {
        self.timed(Operation::ImageTextScore, |b| {
            b.image_text_score(frame, request)
        })
    }

    fn detect(
        &self,
        frame: FrameRef<'_>,
        request: &DetectionRequest,
    ) -> Result<Detections, ModelError> {
        self.timed(Operation::Detect, |b| b.detect(frame, request))
    }

    fn segment(
        &self,
        frame: FrameRef<'_>,
        request: &SegmentationRequest,
    ) -> Result<Segmentation, ModelError> {
        self.timed(Operation::Segment, |b| b.segment(frame, request))
    }

    fn scores_beside_detection(&self) -> bool {
        self.inner.scores_beside_detection()
    }
}

impl<B: Vlm> Vlm for Counted<B> {
    fn label_room(
        &self,
        frame: FrameRef<'_>,
        request: &RoomLabelRequest,
    ) -> Result<RoomLabelling, ModelError> {
        self.timed(Operation::LabelRoom, |b| b.label_room(frame, request))
    }

    fn verify_region(
        &self,
        frame: FrameRef<'_>,
        request: &RegionVerificationRequest,
    ) -> Result<RegionVerification, ModelError> {
        self.timed(Operation::VerifyRegion, |b| b.verify_region(frame, request))
    }

    fn describe_candidate(
        &self,
        frame: FrameRef<'_>,
        request: &DescribeRequest,
    ) -> Result<CandidateDescription, ModelError> {
        self.timed(Operation::DescribeCandidate, |b| {
            b.describe_candidate(frame, request)
        })
    }

    fn judge_candidate(
        &self,
        frame: FrameRef<'_>,
        request: &JudgeRequest,
    ) -> Result<CandidateJudgment, ModelError> {
        self.timed(Operation::JudgeCandidate, |b| {
            b.judge_candidate(frame, request)
        })
    }
}

impl<B: Language> Language for Counted<B> {
    fn answer_to_facts(&self, request: &AnswerToFactsRequest) -> Result<TargetFacts, ModelError> {
        self.timed_for(
            Operation::AnswerToFacts,
            Some(QuestionKind::Information),
            |b| b.answer_to_facts(request),
        )
    }

    fn verification_triples(
        &self,
        request: &TriplesRequest,
    ) -> Result<VerificationTriples, ModelError> {
        self.timed(Operation::VerificationTriples, |b| {
            b.verification_triples(request)
        })
    }

    fn refine_evidence(&self, request: &RefineRequest) -> Result<RefinedEvidence, ModelError> {
        self.timed(Operation::RefineEvidence, |b| b.refine_evidence(request))
    }

    fn similarity(&self, request: &SimilarityRequest) -> Result<SimilarityScore, ModelError> {
        self.timed(Operation::Similarity, |b| b.similarity(request))
    }

    fn match_route(&self, request: &RouteMatchRequest) -> Result<RouteMatch, ModelError> {
        self.timed_for(Operation::MatchRoute, Some(QuestionKind::Route), |b| {
            b.match_route(request)
        })
    }

    fn parse_route_intent(&self, request: &RouteIntentRequest) -> Result<RouteIntent, ModelError> {
        self.timed(Operation::ParseRouteIntent, |b| {
            b.parse_route_intent(request)
        })
    }

    fn phrase_question(&self, request: &QuestionRequest) -> Result<PhrasedQuestion, ModelError> {
        self.timed_for(Operation::PhraseQuestion, Some(request.kind), |b| {
            b.phrase_question(request)
        })
    }

    fn room_relevance(&self, request: &RoomRelevanceRequest) -> Result<RoomRelevance, ModelError> {
        self.timed(Operation::RoomRelevance, |b| b.room_relevance(request))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::FakeModels;
    use crate::types::Attribute;

    /// A language backend that fails on empty answers and echoes otherwise; refinement echoes
    /// the description and similarity is 0.5; the other operations are unsupported.
    fn echo() -> FakeModels {
        FakeModels::new()
            .with_answer_to_facts(|request| {
                if request.answer.is_empty() {
                    return Err(ModelError::invalid_input("empty answer"));
                }
                let mut f = TargetFacts::default();
                f.add_note(request.answer.clone());
                Ok(f)
            })
            .with_refine_evidence(|r| {
                Ok(RefinedEvidence {
                    text: r.description.clone(),
                })
            })
            .with_similarity(|_| {
                Ok(SimilarityScore {
                    score: 0.5,
                    reason: String::new(),
                })
            })
    }

    #[test]
    fn counted_records_calls_and_failures_per_operation() {
        let meter = Arc::new(CostMeter::new());
        let backend: Box<dyn Language> = Box::new(Counted::new(echo(), meter.clone()));
        let ok = AnswerToFactsRequest {
            answer: "red".into(),
            question: None,
            category: None,
        };
        let bad = AnswerToFactsRequest {
            answer: String::new(),
            question: None,
            category: None,
        };
        assert!(backend.answer_to_facts(&ok).is_ok());
        assert!(backend.answer_to_facts(&bad).is_err());
        assert!(backend
            .similarity(&SimilarityRequest {
                evidence: String::new(),
                facts: TargetFacts::default()
            })
            .is_ok());
        let snap = meter.snapshot();
        let facts = snap.of(Operation::AnswerToFacts);
        assert_eq!((facts.calls, facts.failures), (2, 1));
        assert_eq!(facts.fallbacks, 1, "the failed call took its fallback");
        assert_eq!(snap.of(Operation::Similarity).fallbacks, 0);
        assert_eq!(
            snap.per_question_kind[&QuestionKind::Information].fallbacks,
            1
        );
        assert_eq!(snap.of(Operation::Similarity).calls, 1);
        assert_eq!(snap.of(Operation::MatchRoute).calls, 0);
        assert_eq!(snap.total().calls, 3);
        assert_eq!(snap.per_question_kind[&QuestionKind::Information].calls, 2);
        assert!(!snap.per_question_kind.contains_key(&QuestionKind::Route));
        assert!(facts.max_latency_ms >= 0.0 && facts.total_latency_ms >= facts.max_latency_ms);
        let _ = Attribute::Colour;
    }

    #[test]
    fn every_failed_operation_counts_a_fallback_and_the_guards_keep_their_reason() {
        let meter = Arc::new(CostMeter::new());
        let backend = Counted::new(echo(), meter.clone());
        // The echo backend does not support these operations: each failed call is one failure
        // and one fallback.
        let triples = TriplesRequest {
            description: "a chair".into(),
            facts: TargetFacts::default(),
        };
        for _ in 0..3 {
            assert!(backend.verification_triples(&triples).is_err());
        }
        let room = RoomRelevanceRequest {
            category: "chair".into(),
            facts: TargetFacts::default(),
            room_names: vec!["kitchen".into()],
        };
        assert!(backend.room_relevance(&room).is_err());
        meter.record_fallback(Operation::PhraseQuestion, "the question is empty");
        let snap = meter.snapshot();
        let triples_cost = snap.of(Operation::VerificationTriples);
        assert_eq!(
            (
                triples_cost.calls,
                triples_cost.failures,
                triples_cost.fallbacks
            ),
            (3, 3, 3)
        );
        assert_eq!(snap.of(Operation::RoomRelevance).fallbacks, 1);
        let phrase = snap.of(Operation::PhraseQuestion);
        assert_eq!((phrase.failures, phrase.fallbacks), (1, 1));
        assert_eq!(snap.total().fallbacks, 5);
        assert_eq!(
            meter
                .last_fallback_reason(Operation::PhraseQuestion)
                .as_deref(),
            Some("the question is empty")
        );
        assert_eq!(meter.last_fallback_reason(Operation::RoomRelevance), None);
        meter.take();
        assert_eq!(meter.last_fallback_reason(Operation::PhraseQuestion), None);
    }

    #[test]
    fn meter_sums_tokens_latency_and_take_resets() {
        let meter = CostMeter::new();
        meter.record_call(Operation::VerifyRegion, Duration::from_millis(30), true);
        meter.record_call(Operation::VerifyRegion, Duration::from_millis(10), true);
        meter.record_tokens(
            Operation::VerifyRegion,
            TokenUsage {
                prompt_tokens: 100,
                completion_tokens: 1,
            },
        );
        meter.record_tokens(
            Operation::VerifyRegion,
            TokenUsage {
                prompt_tokens: 50,
                completion_tokens: 2,
            },
        );
        let snap = meter.take();
        let c = snap.of(Operation::VerifyRegion);
        assert_eq!(
            (c.prompt_tokens, c.completion_tokens, c.calls_with_tokens),
            (150, 3, 2)
        );
        assert!((c.total_latency_ms - 40.0).abs() < 1e-9);
        assert!((c.max_latency_ms - 30.0).abs() < 1e-9);
        assert!((c.mean_latency_ms() - 20.0).abs() < 1e-9);
        assert_eq!(meter.snapshot(), CostSnapshot::default());
        let mut merged = snap.clone();
        merged.merge(&snap);
        assert_eq!(merged.of(Operation::VerifyRegion).calls, 4);
        let json = serde_json::to_string(&merged).unwrap();
        assert_eq!(serde_json::from_str::<CostSnapshot>(&json).unwrap(), merged);
    }
}
