//! The operations SAIN calls, as three object-safe traits with typed inputs and outputs.
//!
//! - [`Perception`]: image-text score, open-vocabulary detection, box-prompted segmentation.
//! - [`Vlm`]: room labelling, yes/no/unknown region verification with log-probabilities,
//!   candidate description, the ablation's direct judgment.
//! - [`Language`]: answer to facts, verification triples, refinement, similarity, route
//!   intent parsing and matching, question phrasing, room relevance.
//!
//! Every request and response type is serde-serialisable (JSON for `sain models call`).

mod bundle;
mod language;
mod operation;
mod perception;
mod shared;
mod vlm;

pub use bundle::ModelSet;
pub use language::{
    AnswerToFactsRequest, Heading, Language, PathCues, PathDescription, PhrasedQuestion,
    QuestionRequest, RefineRequest, RefinedEvidence, RoomRelevance, RoomRelevanceRequest,
    RoomScore, RouteIntent, RouteIntentRequest, RouteMatch, RouteMatchRequest, SimilarityRequest,
    SimilarityScore, TriplesRequest, VerificationTriple, VerificationTriples, AROUND_LIMIT_RAD,
    STRAIGHT_LIMIT_RAD,
};
pub use operation::Operation;
pub use perception::{
    Detection, DetectionRequest, Detections, ImageTextScore, ImageTextScoreRequest, Perception,
    Segmentation, SegmentationRequest,
};
pub use vlm::{
    AnswerLogprobs, CandidateDescription, CandidateJudgment, DescribeRequest, JudgeRequest,
    JudgeVerdict, MarkedRegion, RegionVerification, RegionVerificationRequest, RoomLabelRequest,
    RoomLabelling, RoomProbability, VerifyAnswer, Vlm,
};
