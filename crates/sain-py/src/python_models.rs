//! The model traits served by Python objects.
//!
//! A Python object serves an operation by having a method of the operation's name
//! ([`Operation::name`]: `detect`, `segment`, `image_text_score`, `label_room`, ...). Visual
//! operations are called as `method(rgb, request)` with the `(H, W, 3)` `uint8` image and the
//! request as a dict; text operations as `method(request)`. The result is the response as a
//! dict in the JSON form of `sain models call` (plus a few conveniences: `detect` may return a
//! list of `{"box": [u0, v0, u1, v1], "score": s, "phrase": p}`, `segment` a `(H, W)` mask
//! array, `image_text_score` a float). An operation the object does not have goes to the
//! fallback backend when there is one, else fails with [`ModelError::Unsupported`].
//!
//! The GIL is held only during the Python call. A Python exception becomes a typed
//! [`ModelError`]: `TimeoutError` -> `Timeout`, `ConnectionError` -> `Unreachable`,
//! `NotImplementedError` -> `Unsupported`, `ValueError`/`TypeError` -> `InvalidInput`, anything
//! else (and a result that does not parse) -> `MalformedResponse`.

use std::sync::{Arc, Mutex};

use numpy::{PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{
    PyConnectionError, PyNotImplementedError, PyTimeoutError, PyTypeError, PyValueError,
};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use sain_models::{
    AnswerToFactsRequest, BinaryMask, CandidateDescription, CandidateJudgment, DescribeRequest,
    Detection, DetectionRequest, Detections, FrameRef, ImageTextScore, ImageTextScoreRequest,
    JudgeRequest, Language, ModelError, Operation, Perception, PhrasedQuestion, PixelBox,
    QuestionRequest, RefineRequest, RefinedEvidence, RegionVerification, RegionVerificationRequest,
    RoomLabelRequest, RoomLabelling, RoomRelevance, RoomRelevanceRequest, RouteIntent,
    RouteIntentRequest, RouteMatch, RouteMatchRequest, Segmentation, SegmentationRequest,
    SimilarityRequest, SimilarityScore, TargetFacts, TriplesRequest, VerificationTriples, Vlm,
};
use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::arrays::rgb_array;

/// The image of the frame being processed, as the Python object the models get.
///
/// The agent stores the array it was given for a frame, so Python models see that very array
/// (no copy); for a frame it has not seen (or a different id) one copy is made and kept.
#[derive(Default)]
pub struct FrameSlot {
    latest: Mutex<Option<(u64, Py<PyAny>)>>,
}

impl FrameSlot {
    /// Remembers `image` as the array of frame `frame_id`.
    pub fn store(&self, frame_id: u64, image: Py<PyAny>) {
        if let Ok(mut latest) = self.latest.lock() {
            *latest = Some((frame_id, image));
        }
    }

    /// Forgets the stored frame.
    pub fn clear(&self) {
        if let Ok(mut latest) = self.latest.lock() {
            *latest = None;
        }
    }

    fn image<'py>(&self, py: Python<'py>, frame: FrameRef<'_>) -> PyResult<Bound<'py, PyAny>> {
        if let Ok(mut latest) = self.latest.lock() {
            if let Some((id, image)) = latest.as_ref() {
                if *id == frame.frame_id {
                    return Ok(image.bind(py).clone());
                }
            }
            let array = rgb_array(py, frame.rgb)?.into_any();
            *latest = Some((frame.frame_id, array.clone().unbind()));
            return Ok(array);
        }
        Ok(rgb_array(py, frame.rgb)?.into_any())
    }
}

/// A Python exception as a model error of `operation`.
fn model_error(py: Python<'_>, operation: Operation, err: PyErr) -> ModelError {
    let detail = format!(
        "Python {} raised {}",
        operation.name(),
        err.value(py)
            .repr()
            .map(|r| r.to_string())
            .unwrap_or_else(|_| err.to_string())
    );
    if err.is_instance_of::<PyTimeoutError>(py) {
        ModelError::Timeout { after_ms: 0 }
    } else if err.is_instance_of::<PyConnectionError>(py) {
        ModelError::Unreachable { detail }
    } else if err.is_instance_of::<PyNotImplementedError>(py) {
        ModelError::Unsupported { operation }
    } else if err.is_instance_of::<PyValueError>(py) || err.is_instance_of::<PyTypeError>(py) {
        ModelError::InvalidInput { detail }
    } else {
        ModelError::MalformedResponse { detail }
    }
}

fn malformed(operation: Operation, what: impl std::fmt::Display) -> ModelError {
    ModelError::MalformedResponse {
        detail: format!("the Python {} returned {what}", operation.name()),
    }
}

/// Calls `object.<operation>(*args)` when the object has that method; `None` when it has not.
fn call<T>(
    object: &Py<PyAny>,
    operation: Operation,
    args: impl FnOnce(Python<'_>) -> PyResult<Vec<Bound<'_, PyAny>>>,
    parse: impl FnOnce(&Bound<'_, PyAny>) -> Result<T, ModelError>,
) -> Option<Result<T, ModelError>> {
    Python::attach(|py| {
        let object = object.bind(py);
        let method = match object.getattr(operation.name()) {
            Ok(m) if m.is_callable() => m,
            _ => return None,
        };
        let args = match args(py) {
            Ok(a) => a,
            Err(e) => return Some(Err(model_error(py, operation, e))),
        };
        let args = match pyo3::types::PyTuple::new(py, args) {
            Ok(a) => a,
            Err(e) => return Some(Err(model_error(py, operation, e))),
        };
        Some(match method.call1(args) {
            Ok(result) => parse(&result),
            Err(e) => Err(model_error(py, operation, e)),
        })
    })
}

fn request<'py>(py: Python<'py>, request: &impl Serialize) -> PyResult<Bound<'py, PyAny>> {
    pythonize::pythonize(py, request).map_err(PyErr::from)
}

fn response<T: DeserializeOwned>(
    operation: Operation,
    value: &Bound<'_, PyAny>,
) -> Result<T, ModelError> {
    pythonize::depythonize(value)
        .map_err(|e| malformed(operation, format_args!("a value that does not parse: {e}")))
}

fn unsupported<T>(operation: Operation) -> Result<T, ModelError> {
    Err(ModelError::Unsupported { operation })
}

/// Perception served by a Python object, with an optional fallback for the operations it lacks.
pub struct PythonPerception {
    object: Py<PyAny>,
    frames: Arc<FrameSlot>,
    fallback: Option<Arc<dyn Perception>>,
}

impl PythonPerception {
    /// Wraps `object`; `frames` is shared with the agent that feeds it.
    pub fn new(
        object: Py<PyAny>,
        frames: Arc<FrameSlot>,
        fallback: Option<Arc<dyn Perception>>,
    ) -> Self {
        Self {
            object,
            frames,
            fallback,
        }
    }

    fn visual<T>(
        &self,
        operation: Operation,
        frame: FrameRef<'_>,
        req: &impl Serialize,
        parse: impl FnOnce(&Bound<'_, PyAny>) -> Result<T, ModelError>,
    ) -> Option<Result<T, ModelError>> {
        call(
            &self.object,
            operation,
            |py| Ok(vec![self.frames.image(py, frame)?, request(py, req)?]),
            parse,
        )
    }
}

fn parse_box(operation: Operation, value: &Bound<'_, PyAny>) -> Result<PixelBox, ModelError> {
    if value.cast::<PyDict>().is_ok() {
        return response(operation, value);
    }
    match value.extract::<Vec<f32>>() {
        Ok(edges) if edges.len() == 4 && edges.iter().all(|x| x.is_finite()) => {
            Ok(PixelBox::new(edges[0], edges[1], edges[2], edges[3]))
        }
        _ => Err(malformed(
            operation,
            "a box that is neither [u_min, v_min, u_max, v_max] (finite) nor a dict",
        )),
    }
}

fn parse_detections(
    operation: Operation,
    value: &Bound<'_, PyAny>,
    request: &DetectionRequest,
) -> Result<Detections, ModelError> {
    let items = if let Ok(dict) = value.cast::<PyDict>() {
        match dict.get_item("detections") {
            Ok(Some(items)) => items,
            _ => return Err(malformed(operation, "a dict without `detections`")),
        }
    } else {
        value.clone()
    };
    let list = items.cast::<PyList>().map_err(|_| {
        malformed(
            operation,
            "neither a list of detections nor {\"detections\": [...]}",
        )
    })?;
    let mut detections = Vec::with_capacity(list.len());
    for item in list.iter() {
        let get = |key: &str| item.get_item(key).ok();
        let box_value = get("box_px")
            .or_else(|| get("box"))
            .ok_or_else(|| malformed(operation, "a detection without `box` or `box_px`"))?;
        let box_px = parse_box(operation, &box_value)?;
        let score: f32 = get("score")
            .and_then(|s| s.extract().ok())
            .filter(|s: &f32| s.is_finite())
            .ok_or_else(|| malformed(operation, "a detection without a finite `score`"))?;
        let phrase = match get("phrase") {
            Some(p) => p
                .extract::<String>()
                .map_err(|_| malformed(operation, "a detection whose `phrase` is not a string"))?,
            None => request.phrases.first().cloned().unwrap_or_default(),
        };
        if request.min_score.is_some_and(|min| score < min) {
            continue;
        }
        detections.push(Detection {
            box_px,
            score,
            phrase,
        });
    }
    detections.sort_by(|a, b| b.score.total_cmp(&a.score));
    Ok(Detections { detections })
}

fn parse_mask(
    operation: Operation,
    value: &Bound<'_, PyAny>,
    width_px: u32,
    height_px: u32,
) -> Result<Segmentation, ModelError> {
    let value = match value.cast::<PyDict>() {
        Ok(dict) => match dict.get_item("mask") {
            Ok(Some(mask)) => mask,
            _ => return Err(malformed(operation, "a dict without `mask`")),
        },
        Err(_) => value.clone(),
    };
    let bits: Vec<bool> = if let Ok(array) = value.cast::<PyArray2<bool>>() {
        check_mask_shape(operation, array.shape(), width_px, height_px)?;
        array
            .try_readonly()
            .map(|r| r.as_array().iter().copied().collect())
            .map_err(|e| malformed(operation, e))?
    } else if let Ok(array) = value.cast::<PyArray2<u8>>() {
        check_mask_shape(operation, array.shape(), width_px, height_px)?;
        array
            .try_readonly()
            .map(|r| r.as_array().iter().map(|&b| b != 0).collect())
            .map_err(|e| malformed(operation, e))?
    } else {
        return Err(malformed(
            operation,
            "a mask that is not a (H, W) bool or uint8 array",
        ));
    };
    BinaryMask::from_bits(width_px, height_px, bits)
        .map(|mask| Segmentation { mask })
        .ok_or_else(|| malformed(operation, "a mask of the wrong size"))
}

fn check_mask_shape(
    operation: Operation,
    shape: &[usize],
    width_px: u32,
    height_px: u32,
) -> Result<(), ModelError> {
    if shape != [height_px as usize, width_px as usize] {
        return Err(malformed(
            operation,
            format_args!("a mask of shape {shape:?}, expected ({height_px}, {width_px})"),
        ));
    }
    Ok(())
}

impl Perception for PythonPerception {
    fn image_text_score(
        &self,
        frame: FrameRef<'_>,
        req: &ImageTextScoreRequest,
    ) -> Result<ImageTextScore, ModelError> {
        let op = Operation::ImageTextScore;
        self.visual(op, frame, req, |v| match v.extract::<f32>() {
            Ok(score) if score.is_finite() => Ok(ImageTextScore { score }),
            Ok(_) => Err(malformed(op, "a non-finite score")),
            Err(_) => response(op, v),
        })
        .unwrap_or_else(|| match &self.fallback {
            Some(f) => f.image_text_score(frame, req),
            None => unsupported(op),
        })
    }

    fn detect(
        &self,
        frame: FrameRef<'_>,
        req: &DetectionRequest,
    ) -> Result<Detections, ModelError> {
        let op = Operation::Detect;
        self.visual(op, frame, req, |v| parse_detections(op, v, req))
            .unwrap_or_else(|| match &self.fallback {
                Some(f) => f.detect(frame, req),
                None => unsupported(op),
            })
    }

    fn segment(
        &self,
        frame: FrameRef<'_>,
        req: &SegmentationRequest,
    ) -> Result<Segmentation, ModelError> {
        let op = Operation::Segment;
        let (w, h) = (frame.width_px(), frame.height_px());
        self.visual(op, frame, req, |v| parse_mask(op, v, w, h))
            .unwrap_or_else(|| match &self.fallback {
                Some(f) => f.segment(frame, req),
                None => unsupported(op),
            })
    }
}

/// VLM operations served by a Python object.
pub struct PythonVlm {
    object: Py<PyAny>,
    frames: Arc<FrameSlot>,
    fallback: Option<Arc<dyn Vlm>>,
}

impl PythonVlm {
    /// Wraps `object`; `frames` is shared with the agent that feeds it.
    pub fn new(object: Py<PyAny>, frames: Arc<FrameSlot>, fallback: Option<Arc<dyn Vlm>>) -> Self {
        Self {
            object,
            frames,
            fallback,
        }
    }

    fn visual<T: DeserializeOwned>(
        &self,
        operation: Operation,
        frame: FrameRef<'_>,
        req: &impl Serialize,
    ) -> Option<Result<T, ModelError>> {
        call(
            &self.object,
            operation,
            |py| Ok(vec![self.frames.image(py, frame)?, request(py, req)?]),
            |v| response(operation, v),
        )
    }
}

impl Vlm for PythonVlm {
    fn label_room(
        &self,
        frame: FrameRef<'_>,
        req: &RoomLabelRequest,
    ) -> Result<RoomLabelling, ModelError> {
        let op = Operation::LabelRoom;
        self.visual(op, frame, req)
            .unwrap_or_else(|| match &self.fallback {
                Some(f) => f.label_room(frame, req),
                None => unsupported(op),
            })
    }

    fn verify_region(
        &self,
        frame: FrameRef<'_>,
        req: &RegionVerificationRequest,
    ) -> Result<RegionVerification, ModelError> {
        let op = Operation::VerifyRegion;
        self.visual(op, frame, req)
            .unwrap_or_else(|| match &self.fallback {
                Some(f) => f.verify_region(frame, req),
                None => unsupported(op),
            })
    }

    fn describe_candidate(
        &self,
        frame: FrameRef<'_>,
        req: &DescribeRequest,
    ) -> Result<CandidateDescription, ModelError> {
        let op = Operation::DescribeCandidate;
        self.visual(op, frame, req)
            .unwrap_or_else(|| match &self.fallback {
                Some(f) => f.describe_candidate(frame, req),
                None => unsupported(op),
            })
    }

    fn judge_candidate(
        &self,
        frame: FrameRef<'_>,
        req: &JudgeRequest,
    ) -> Result<CandidateJudgment, ModelError> {
        let op = Operation::JudgeCandidate;
        self.visual(op, frame, req)
            .unwrap_or_else(|| match &self.fallback {
                Some(f) => f.judge_candidate(frame, req),
                None => unsupported(op),
            })
    }
}

/// Text-only operations served by a Python object.
pub struct PythonLanguage {
    object: Py<PyAny>,
    fallback: Option<Arc<dyn Language>>,
}

impl PythonLanguage {
    /// Wraps `object`.
    pub fn new(object: Py<PyAny>, fallback: Option<Arc<dyn Language>>) -> Self {
        Self { object, fallback }
    }

    fn text<T: DeserializeOwned>(
        &self,
        operation: Operation,
        req: &impl Serialize,
    ) -> Option<Result<T, ModelError>> {
        call(
            &self.object,
            operation,
            |py| Ok(vec![request(py, req)?]),
            |v| response(operation, v),
        )
    }
}

macro_rules! language_op {
    ($method:ident, $op:expr, $req:ty, $resp:ty) => {
        fn $method(&self, req: &$req) -> Result<$resp, ModelError> {
            self.text($op, req).unwrap_or_else(|| match &self.fallback {
                Some(f) => f.$method(req),
                None => unsupported($op),
            })
        }
    };
}

impl Language for PythonLanguage {
    language_op!(
        answer_to_facts,
        Operation::AnswerToFacts,
        AnswerToFactsRequest,
        TargetFacts
    );
    language_op!(
        verification_triples,
        Operation::VerificationTriples,
        TriplesRequest,
        VerificationTriples
    );
    language_op!(
        refine_evidence,
        Operation::RefineEvidence,
        RefineRequest,
        RefinedEvidence
    );
    language_op!(
        similarity,
        Operation::Similarity,
        SimilarityRequest,
        SimilarityScore
    );
    language_op!(
        match_route,
        Operation::MatchRoute,
        RouteMatchRequest,
        RouteMatch
    );
    language_op!(
        parse_route_intent,
        Operation::ParseRouteIntent,
        RouteIntentRequest,
        RouteIntent
    );
    language_op!(
        phrase_question,
        Operation::PhraseQuestion,
        QuestionRequest,
        PhrasedQuestion
    );
    language_op!(
        room_relevance,
        Operation::RoomRelevance,
        RoomRelevanceRequest,
        RoomRelevance
    );
}

/// A shared language backend as a [`Language`] (for wrapping in [`sain_models::Counted`]).
pub struct SharedLanguage(pub Arc<dyn Language>);

impl Language for SharedLanguage {
    fn answer_to_facts(&self, r: &AnswerToFactsRequest) -> Result<TargetFacts, ModelError> {
        self.0.answer_to_facts(r)
    }
    fn verification_triples(&self, r: &TriplesRequest) -> Result<VerificationTriples, ModelError> {
        self.0.verification_triples(r)
    }
    fn refine_evidence(&self, r: &RefineRequest) -> Result<RefinedEvidence, ModelError> {
        self.0.refine_evidence(r)
    }
    fn similarity(&self, r: &SimilarityRequest) -> Result<SimilarityScore, ModelError> {
        self.0.similarity(r)
    }
    fn match_route(&self, r: &RouteMatchRequest) -> Result<RouteMatch, ModelError> {
        self.0.match_route(r)
    }
    fn parse_route_intent(&self, r: &RouteIntentRequest) -> Result<RouteIntent, ModelError> {
        self.0.parse_route_intent(r)
    }
    fn phrase_question(&self, r: &QuestionRequest) -> Result<PhrasedQuestion, ModelError> {
        self.0.phrase_question(r)
    }
    fn room_relevance(&self, r: &RoomRelevanceRequest) -> Result<RoomRelevance, ModelError> {
        self.0.room_relevance(r)
    }
}
