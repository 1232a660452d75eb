//! Test doubles of the model traits, for the tests of this crate and of the crates that use
//! it (feature `testing`; not part of the library's API otherwise).
//!
//! - [`Unsupported`]: every operation of [`Perception`], [`Vlm`] and [`Language`] fails with
//!   [`ModelError::Unsupported`].
//! - [`FakeModels`]: all three traits, each operation a closure the test sets; an operation not
//!   set is unsupported (language operations go to a base backend when one is given).
//!
//! ```
//! use sain_models::ops::{AnswerToFactsRequest, SimilarityRequest, SimilarityScore};
//! use sain_models::testing::FakeModels;
//! use sain_models::{Language, ModelError, TargetFacts};
//!
//! let fake = FakeModels::new().with_similarity(|_| {
//!     Ok(SimilarityScore {
//!         score: 0.5,
//!         reason: String::new(),
//!     })
//! });
//! let request = SimilarityRequest {
//!     evidence: "a red chair".into(),
//!     facts: TargetFacts::default(),
//! };
//! assert_eq!(fake.similarity(&request).unwrap().score, 0.5);
//! assert!(matches!(
//!     fake.answer_to_facts(&AnswerToFactsRequest {
//!         answer: "It is red.".into(),
//!         question: None,
//!         category: None,
//!     }),
//!     Err(ModelError::Unsupported { .. })
//! ));
//! ```

use std::sync::Arc;

use crate::error::ModelError;
use crate::ops::{
    AnswerToFactsRequest, CandidateDescription, CandidateJudgment, DescribeRequest,
    DetectionRequest, Detections, ImageTextScore, ImageTextScoreRequest, JudgeRequest, Language,
    ModelSet, Operation, Perception, PhrasedQuestion, QuestionRequest, RefineRequest,
    RefinedEvidence, RegionVerification, RegionVerificationRequest, RoomLabelRequest,
    RoomLabelling, RoomRelevance, RoomRelevanceRequest, RouteIntent, RouteIntentRequest,
    RouteMatch, RouteMatchRequest, Segmentation, SegmentationRequest, SimilarityRequest,
    SimilarityScore, TriplesRequest, VerificationTriples, Vlm,
};
use crate::types::{FrameRef, TargetFacts};

/// A backend of all three traits that supports nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct Unsupported;

fn unsupported<T>(operation: Operation) -> Result<T, ModelError> {
    Err(ModelError::Unsupported { operation })
}

impl Perception for Unsupported {
    fn image_text_score(
        &self,
        _: FrameRef<'_>,
        _: &ImageTextScoreRequest,
    ) -> Result<ImageTextScore, ModelError> {
        unsupported(Operation::ImageTextScore)
    }
    fn detect(&self, _: FrameRef<'_>, _: &DetectionRequest) -> Result<Detections, ModelError> {
        unsupported(Operation::Detect)
    }
    fn segment(
        &self,
        _: FrameRef<'_>,
        _: &SegmentationRequest,
    ) -> Result<Segmentation, ModelError> {
        unsupported(Operation::Segment)
    }
}

impl Vlm for Unsupported {
    fn label_room(
        &self,
        _: FrameRef<'_>,
        _: &RoomLabelRequest,
    ) -> Result<RoomLabelling, ModelError> {
        unsupported(Operation::LabelRoom)
    }
    fn verify_region(
        &self,
        _: FrameRef<'_>,
        _: &RegionVerificationRequest,
    ) -> Result<RegionVerification, ModelError> {
        unsupported(Operation::VerifyRegion)
    }
    fn describe_candidate(
        &self,
        _: FrameRef<'_>,
        _: &DescribeRequest,
    ) -> Result<CandidateDescription, ModelError> {
        unsupported(Operation::DescribeCandidate)
    }
    fn judge_candidate(
        &self,
        _: FrameRef<'_>,
        _: &JudgeRequest,
    ) -> Result<CandidateJudgment, ModelError> {
        unsupported(Operation::JudgeCandidate)
    }
}

impl Language for Unsupported {
    fn answer_to_facts(&self, _: &AnswerToFactsRequest) -> Result<TargetFacts, ModelError> {
        unsupported(Operation::AnswerToFacts)
    }
    fn verification_triples(&self, _: &TriplesRequest) -> Result<VerificationTriples, ModelError> {
        unsupported(Operation::VerificationTriples)
    }
    fn refine_evidence(&self, _: &RefineRequest) -> Result<RefinedEvidence, ModelError> {
        unsupported(Operation::RefineEvidence)
    }
    fn similarity(&self, _: &SimilarityRequest) -> Result<SimilarityScore, ModelError> {
        unsupported(Operation::Similarity)
    }
    fn match_route(&self, _: &RouteMatchRequest) -> Result<RouteMatch, ModelError> {
        unsupported(Operation::MatchRoute)
    }
    fn parse_route_intent(&self, _: &RouteIntentRequest) -> Result<RouteIntent, ModelError> {
        unsupported(Operation::ParseRouteIntent)
    }
    fn phrase_question(&self, _: &QuestionRequest) -> Result<PhrasedQuestion, ModelError> {
        unsupported(Operation::PhraseQuestion)
    }
    fn room_relevance(&self, _: &RoomRelevanceRequest) -> Result<RoomRelevance, ModelError> {
        unsupported(Operation::RoomRelevance)
    }
}

/// An operation on an image, as a closure.
type ImageCall<Q, R> = Box<dyn Fn(FrameRef<'_>, &Q) -> Result<R, ModelError> + Send + Sync>;
/// A text-only operation, as a closure.
type TextCall<Q, R> = Box<dyn Fn(&Q) -> Result<R, ModelError> + Send + Sync>;

/// Perception, VLM and language model in one, each operation a closure set by the test.
///
/// An operation not set fails with [`ModelError::Unsupported`], or, for the language
/// operations, goes to the base backend of [`FakeModels::with_language_base`].
#[derive(Default)]
pub struct FakeModels {
    scores_beside_detection: bool,
    language_base: Option<Box<dyn Language>>,
    image_text_score: Option<ImageCall<ImageTextScoreRequest, ImageTextScore>>,
    detect: Option<ImageCall<DetectionRequest, Detections>>,
    segment: Option<ImageCall<SegmentationRequest, Segmentation>>,
    label_room: Option<ImageCall<RoomLabelRequest, RoomLabelling>>,
    verify_region: Option<ImageCall<RegionVerificationRequest, RegionVerification>>,
    describe_candidate: Option<ImageCall<DescribeRequest, CandidateDescription>>,
    judge_candidate: Option<ImageCall<JudgeRequest, CandidateJudgment>>,
    answer_to_facts: Option<TextCall<AnswerToFactsRequest, TargetFacts>>,
    verification_triples: Option<TextCall<TriplesRequest, VerificationTriples>>,
    refine_evidence: Option<TextCall<RefineRequest, RefinedEvidence>>,
    similarity: Option<TextCall<SimilarityRequest, SimilarityScore>>,
    match_route: Option<TextCall<RouteMatchRequest, RouteMatch>>,
    parse_route_intent: Option<TextCall<RouteIntentRequest, RouteIntent>>,
    phrase_question: Option<TextCall<QuestionRequest, PhrasedQuestion>>,
    room_relevance: Option<TextCall<RoomRelevanceRequest, RoomRelevance>>,
}

impl std::fmt::Debug for FakeModels {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("FakeModels { .. }")
    }
}

/// Builder methods that set the closures of operations on an image.
macro_rules! with_image_calls {
    ($($(#[$doc:meta])* $with:ident => $op:ident($request:ty) -> $output:ty;)*) => {
        $(
            $(#[$doc])*
            pub fn $with(
                mut self,
                call: impl Fn(FrameRef<'_>, &$request) -> Result<$output, ModelError>
                    + Send
                    + Sync
                    + 'static,
            ) -> Self {
                self.$op = Some(Box::new(call));
                self
            }
        )*
    };
}

/// Builder methods that set the closures of text-only operations.
macro_rules! with_text_calls {
    ($($(#[$doc:meta])* $with:ident => $op:ident($request:ty) -> $output:ty;)*) => {
        $(
            $(#[$doc])*
            pub fn $with(
                mut self,
                call: impl Fn(&$request) -> Result<$output, ModelError> + Send + Sync + 'static,
            ) -> Self {
                self.$op = Some(Box::new(call));
                self
            }
        )*
    };
}

impl FakeModels {
    /// Models that support nothing until operations are set.
    pub fn new() -> Self {
        Self::default()
    }

    /// The three backends of a [`ModelSet`], all this one.
    pub fn into_model_set(self) -> ModelSet {
        let models = Arc::new(self);
        ModelSet::new(models.clone(), models.clone(), models)
    }

    /// Language operations not set go to `base`.
    pub fn with_language_base(mut self, base: impl Language + 'static) -> Self {
        self.language_base = Some(Box::new(base));
        self
    }

    /// What [`Perception::scores_beside_detection`] answers (by default `false`).
    pub fn with_scores_beside_detection(mut self, beside: bool) -> Self {
        self.scores_beside_detection = beside;
        self
    }

    with_image_calls! {
        /// Sets [`Perception::image_text_score`].
        with_image_text_score => image_text_score(ImageTextScoreRequest) -> ImageTextScore;
        /// Sets [`Perception::detect`].
        with_detect => detect(DetectionRequest) -> Detections;
        /// Sets [`Perception::segment`].
        with_segment => segment(SegmentationRequest) -> Segmentation;
        /// Sets [`Vlm::label_room`].
        with_label_room => label_room(RoomLabelRequest) -> RoomLabelling;
        /// Sets [`Vlm::verify_region`].
        with_verify_region => verify_region(RegionVerificationRequest) -> RegionVerification;
        /// Sets [`Vlm::describe_candidate`].
        with_describe_candidate => describe_candidate(DescribeRequest) -> CandidateDescription;
        /// Sets [`Vlm::judge_candidate`].
        with_judge_candidate => judge_candidate(JudgeRequest) -> CandidateJudgment;
    }

    with_text_calls! {
        /// Sets [`Language::answer_to_facts`].
        with_answer_to_facts => answer_to_facts(AnswerToFactsRequest) -> TargetFacts;
        /// Sets [`Language::verification_triples`].
        with_verification_triples => verification_triples(TriplesRequest) -> VerificationTriples;
        /// Sets [`Language::refine_evidence`].
        with_refine_evidence => refine_evidence(RefineRequest) -> RefinedEvidence;
        /// Sets [`Language::similarity`].
        with_similarity => similarity(SimilarityRequest) -> SimilarityScore;
        /// Sets [`Language::match_route`].
        with_match_route => match_route(RouteMatchRequest) -> RouteMatch;
        /// Sets [`Language::parse_route_intent`].
        with_parse_route_intent => parse_route_intent(RouteIntentRequest) -> RouteIntent;
        /// Sets [`Language::phrase_question`].
        with_phrase_question => phrase_question(QuestionRequest) -> PhrasedQuestion;
        /// Sets [`Language::room_relevance`].
        with_room_relevance => room_relevance(RoomRelevanceRequest) -> RoomRelevance;
    }

    /// The backend of the language operations not set.
    fn language(&self) -> &dyn Language {
        self.language_base.as_deref().unwrap_or(&Unsupported)
    }
}

/// Trait methods that call each operation's closure, or [`Unsupported`] when none is set.
macro_rules! image_calls {
    ($($op:ident($request:ty) -> $output:ty;)*) => {
        $(
            fn $op(&self, frame: FrameRef<'_>, request: &$request) -> Result<$output, ModelError> {
                match &self.$op {
                    Some(call) => call(frame, request),
                    None => Unsupported.$op(frame, request),
                }
            }
        )*
    };
}

/// Trait methods that call each operation's closure, or the language base when none is set.
macro_rules! text_calls {
    ($($op:ident($request:ty) -> $output:ty;)*) => {
        $(
            fn $op(&self, request: &$request) -> Result<$output, ModelError> {
                match &self.$op {
                    Some(call) => call(request),
                    None => self.language().$op(request),
                }
            }
        )*
    };
}

impl Perception for FakeModels {
    image_calls! {
        image_text_score(ImageTextScoreRequest) -> ImageTextScore;
        detect(DetectionRequest) -> Detections;
        segment(SegmentationRequest) -> Segmentation;
    }
    fn scores_beside_detection(&self) -> bool {
        self.scores_beside_detection
    }
}

impl Vlm for FakeModels {
    image_calls! {
        label_room(RoomLabelRequest) -> RoomLabelling;
        verify_region(RegionVerificationRequest) -> RegionVerification;
        describe_candidate(DescribeRequest) -> CandidateDescription;
        judge_candidate(JudgeRequest) -> CandidateJudgment;
    }
}

impl Language for FakeModels {
    text_calls! {
        answer_to_facts(AnswerToFactsRequest) -> TargetFacts;
        verification_triples(TriplesRequest) -> VerificationTriples;
        refine_evidence(RefineRequest) -> RefinedEvidence;
        similarity(SimilarityRequest) -> SimilarityScore;
        match_route(RouteMatchRequest) -> RouteMatch;
        parse_route_intent(RouteIntentRequest) -> RouteIntent;
        phrase_question(QuestionRequest) -> PhrasedQuestion;
        room_relevance(RoomRelevanceRequest) -> RoomRelevance;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::BuiltinLanguage;

    #[test]
    fn operations_not_set_are_unsupported_or_go_to_the_language_base() {
        let request = QuestionRequest {
            kind: sain_types::QuestionKind::Information,
            category: "chair".into(),
            facts: TargetFacts::default(),
            focus: None,
            variant: 0,
        };
        let fake = FakeModels::new();
        assert!(matches!(
            fake.phrase_question(&request),
            Err(ModelError::Unsupported {
                operation: Operation::PhraseQuestion
            })
        ));
        assert!(!fake.scores_beside_detection());
        let over = FakeModels::new().with_language_base(BuiltinLanguage::new());
        assert_eq!(
            over.phrase_question(&request),
            BuiltinLanguage::new().phrase_question(&request)
        );
    }
}
