//! [`SimPerception`]: the [`Perception`] and [`Vlm`] operations for the built-in world.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex, MutexGuard};

use sain_models::builtin::lexicon::Lexicon;
use sain_models::*;
use sain_sim::House;
use sain_types::{CameraConfig, RgbImage};

use crate::config::{ConfigError, SimPerceptionConfig};
use crate::describe::{
    describe_text, judge, perceive, PerceivedObject, RegionPixels, NOTHING_MARKED,
};
use crate::detect::{detect, phrase_category};
use crate::frame_truth::{analyse, AnalysedFrame, FrameTruth};
use crate::scene::{image_text_score, label_room};
use crate::seeding::{stream, text_key, Stream};
use crate::segment::segment;
use crate::verify::{marked_object, verify};

/// The built-in perception backend of one episode's house.
///
/// The evaluation publishes the ground truth of every rendered frame with
/// [`SimPerception::publish`]; the agent's calls name the frame by its id (the `frame_id` of
/// [`FrameRef`]) and get answers computed from that frame's instance ids and the house's
/// annotations, with the noise of [`SimPerceptionConfig`]. The RGB image passed in is only
/// checked for its size.
#[derive(Debug)]
pub struct SimPerception {
    house: Arc<House>,
    camera: CameraConfig,
    config: SimPerceptionConfig,
    lexicon: Lexicon,
    frames: Mutex<VecDeque<Arc<AnalysedFrame>>>,
}

impl SimPerception {
    /// A backend for `house` seen through `camera`; errors if the config is out of range.
    pub fn new(
        house: Arc<House>,
        camera: CameraConfig,
        config: SimPerceptionConfig,
    ) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(Self {
            house,
            camera,
            config,
            lexicon: Lexicon::new(),
            frames: Mutex::new(VecDeque::new()),
        })
    }

    /// The house.
    pub fn house(&self) -> &Arc<House> {
        &self.house
    }

    /// The configuration.
    pub fn config(&self) -> &SimPerceptionConfig {
        &self.config
    }

    fn lock(&self) -> MutexGuard<'_, VecDeque<Arc<AnalysedFrame>>> {
        self.frames
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// Makes a frame's ground truth available under its id (replacing an older one with the
    /// same id); keeps the last `frames_kept` frames.
    pub fn publish(&self, truth: FrameTruth) {
        let analysed = Arc::new(analyse(
            truth,
            &self.house,
            &self.camera,
            &self.config.visibility,
        ));
        let mut frames = self.lock();
        frames.retain(|f| f.truth.frame_id != analysed.truth.frame_id);
        frames.push_back(analysed);
        while frames.len() > self.config.frames_kept.max(1) {
            frames.pop_front();
        }
    }

    /// Forgets every published frame (e.g. at the start of an episode).
    pub fn clear(&self) {
        self.lock().clear();
    }

    /// The analysed frame with this id.
    pub fn frame(&self, frame_id: u64) -> Result<Arc<AnalysedFrame>, ModelError> {
        self.lock()
            .iter()
            .rev()
            .find(|f| f.truth.frame_id == frame_id)
            .cloned()
            .ok_or_else(|| {
                ModelError::invalid_input(format!(
                    "frame {frame_id} was not published to the built-in perception"
                ))
            })
    }

    fn checked(&self, frame: FrameRef<'_>) -> Result<Arc<AnalysedFrame>, ModelError> {
        let f = self.frame(frame.frame_id)?;
        let ids = &f.truth.instance_ids;
        if frame.width_px() != ids.width_px() || frame.height_px() != ids.height_px() {
            return Err(ModelError::invalid_input(format!(
                "image is {}x{}, frame {} was rendered at {}x{}",
                frame.width_px(),
                frame.height_px(),
                frame.frame_id,
                ids.width_px(),
                ids.height_px()
            )));
        }
        Ok(f)
    }

    fn check_mask(f: &AnalysedFrame, mask: &BinaryMask) -> Result<(), ModelError> {
        let ids = &f.truth.instance_ids;
        if mask.width_px() != ids.width_px() || mask.height_px() != ids.height_px() {
            return Err(ModelError::invalid_input(
                "mask size differs from the image size",
            ));
        }
        Ok(())
    }

    /// The object a region marks, with its view, if any.
    fn marked<'a>(
        &'a self,
        f: &'a AnalysedFrame,
        region: &MarkedRegion,
    ) -> Option<(&'a sain_sim::Object, &'a crate::frame_truth::ObjectView)> {
        let view = marked_object(f, &region.mask, self.config.vqa.min_mask_share)?;
        let object = self.house.object(view.id)?;
        Some((object, view))
    }

    /// What the model perceives about the object a region marks (`None` for background),
    /// exactly as [`Vlm::describe_candidate`] states it for the same frame, region and queried
    /// category; for measuring the description's content without parsing its text.
    pub fn perceive_region(
        &self,
        frame: FrameRef<'_>,
        region: &MarkedRegion,
        queried: &str,
    ) -> Result<Option<PerceivedObject>, ModelError> {
        let f = self.checked(frame)?;
        Self::check_mask(&f, &region.mask)?;
        Ok(self
            .perceive_in(&f, frame.rgb, region, queried)
            .map(|(p, _)| p))
    }

    fn perceive_in(
        &self,
        f: &AnalysedFrame,
        rgb: &RgbImage,
        region: &MarkedRegion,
        queried: &str,
    ) -> Option<(PerceivedObject, rand_chacha::ChaCha8Rng)> {
        let (object, view) = self.marked(f, region)?;
        let mut rng = stream(
            self.config.seed,
            f.truth.frame_id,
            Stream::Describe,
            u64::from(view.id.0),
            text_key(queried),
        );
        let perceived = perceive(
            &self.config,
            f,
            RegionPixels { rgb, region },
            object,
            view,
            phrase_category(&self.lexicon, queried),
            true,
            &mut rng,
        );
        Some((perceived, rng))
    }

    /// The description of a marked region (the background text when it marks no object).
    fn describe_region(
        &self,
        f: &AnalysedFrame,
        rgb: &RgbImage,
        region: &MarkedRegion,
        queried: &str,
    ) -> String {
        match self.perceive_in(f, rgb, region, queried) {
            Some((perceived, mut rng)) => describe_text(&perceived, &mut rng),
            None => NOTHING_MARKED.to_string(),
        }
    }
}

impl Perception for SimPerception {
    fn image_text_score(
        &self,
        frame: FrameRef<'_>,
        request: &ImageTextScoreRequest,
    ) -> Result<ImageTextScore, ModelError> {
        let f = self.checked(frame)?;
        Ok(ImageTextScore {
            score: image_text_score(&f, &self.config, &self.lexicon, &request.text),
        })
    }

    fn detect(
        &self,
        frame: FrameRef<'_>,
        request: &DetectionRequest,
    ) -> Result<Detections, ModelError> {
        let f = self.checked(frame)?;
        Ok(detect(&f, &self.config, &self.lexicon, request))
    }

    fn segment(
        &self,
        frame: FrameRef<'_>,
        request: &SegmentationRequest,
    ) -> Result<Segmentation, ModelError> {
        let f = self.checked(frame)?;
        Ok(Segmentation {
            mask: segment(&f, &self.config, &request.box_px),
        })
    }
}

impl Vlm for SimPerception {
    fn label_room(
        &self,
        frame: FrameRef<'_>,
        request: &RoomLabelRequest,
    ) -> Result<RoomLabelling, ModelError> {
        if request.room_names.is_empty() {
            return Err(ModelError::invalid_input(
                "room labelling needs at least one room name",
            ));
        }
        let f = self.checked(frame)?;
        Ok(label_room(
            &f,
            &self.config,
            &self.lexicon,
            &request.room_names,
        ))
    }

    fn verify_region(
        &self,
        frame: FrameRef<'_>,
        request: &RegionVerificationRequest,
    ) -> Result<RegionVerification, ModelError> {
        let f = self.checked(frame)?;
        Self::check_mask(&f, &request.region.mask)?;
        let target = phrase_category(&self.lexicon, &request.target);
        Ok(verify(
            &f,
            &self.config,
            &request.region.mask,
            target,
            text_key(&request.target),
        ))
    }

    fn describe_candidate(
        &self,
        frame: FrameRef<'_>,
        request: &DescribeRequest,
    ) -> Result<CandidateDescription, ModelError> {
        let f = self.checked(frame)?;
        Self::check_mask(&f, &request.region.mask)?;
        Ok(CandidateDescription {
            text: self.describe_region(&f, frame.rgb, &request.region, &request.category),
        })
    }

    fn judge_candidate(
        &self,
        frame: FrameRef<'_>,
        request: &JudgeRequest,
    ) -> Result<CandidateJudgment, ModelError> {
        let f = self.checked(frame)?;
        Self::check_mask(&f, &request.region.mask)?;
        let target = request
            .facts
            .category
            .as_deref()
            .and_then(|c| phrase_category(&self.lexicon, c));
        let Some((object, view)) = self.marked(&f, &request.region) else {
            return Ok(CandidateJudgment {
                verdict: JudgeVerdict::No,
                reason: NOTHING_MARKED.to_string(),
            });
        };
        let mut rng = stream(
            self.config.seed,
            f.truth.frame_id,
            Stream::Judge,
            u64::from(view.id.0),
            text_key(&request.facts.to_line()),
        );
        let (verdict, reason) = judge(
            &self.config,
            &f,
            RegionPixels {
                rgb: frame.rgb,
                region: &request.region,
            },
            object,
            view,
            target,
            &request.facts,
            &mut rng,
        );
        Ok(CandidateJudgment { verdict, reason })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame_truth::tests::{scene, shot_at, small_camera, truth_at};
    use sain_models::verification::{verify_candidate, CandidateLabel};
    use sain_types::RgbImage;

    fn backend(config: SimPerceptionConfig) -> SimPerception {
        SimPerception::new(Arc::new(scene()), small_camera(), config).unwrap()
    }

    #[test]
    fn unpublished_frames_and_wrong_sizes_are_errors() {
        let b = backend(SimPerceptionConfig::default());
        let img = RgbImage::new(160, 120);
        assert!(matches!(
            b.detect(FrameRef::new(&img, 4), &DetectionRequest::phrase("chair")),
            Err(ModelError::InvalidInput { .. })
        ));
        b.publish(truth_at(&scene(), 0.5, 0.0, 4));
        assert!(b
            .detect(FrameRef::new(&img, 4), &DetectionRequest::phrase("chair"))
            .is_ok());
        let small = RgbImage::new(10, 10);
        assert!(b
            .detect(FrameRef::new(&small, 4), &DetectionRequest::phrase("chair"))
            .is_err());
        for k in 0..20 {
            b.publish(truth_at(&scene(), 0.5, 0.0, 100 + k));
        }
        assert!(b.frame(4).is_err(), "old frames are dropped");
    }

    #[test]
    fn detect_segment_verify_describe_end_to_end() {
        let b = backend(SimPerceptionConfig::oracle_like());
        let (truth, img) = shot_at(&scene(), 0.5, 0.0, 1);
        b.publish(truth);
        let frame = FrameRef::new(&img, 1);
        let det = b.detect(frame, &DetectionRequest::phrase("chair")).unwrap();
        let first = det.detections.first().unwrap();
        let mask = b
            .segment(
                frame,
                &SegmentationRequest {
                    box_px: first.box_px,
                },
            )
            .unwrap()
            .mask;
        let region = MarkedRegion {
            box_px: first.box_px,
            mask,
        };
        let v = b
            .verify_region(
                frame,
                &RegionVerificationRequest {
                    region: region.clone(),
                    target: "chair".into(),
                },
            )
            .unwrap();
        assert!(gate(&v, &GateConfig::default()).unwrap().accepted);
        let lang = BuiltinLanguage::new();
        let red = TargetFacts::for_category("chair").with(Fact::new(Attribute::Colour, "red"));
        let blue = TargetFacts::for_category("chair").with(Fact::new(Attribute::Colour, "blue"));
        let cfg = VerificationConfig::default();
        let good = verify_candidate(&b, &lang, frame, &region, "chair", &red, &cfg).unwrap();
        let bad = verify_candidate(&b, &lang, frame, &region, "chair", &blue, &cfg).unwrap();
        assert_eq!(good.label, CandidateLabel::Confirmed, "{good:?}");
        assert_eq!(bad.label, CandidateLabel::Rejected, "{bad:?}");
        let j = b
            .judge_candidate(
                frame,
                &JudgeRequest {
                    region,
                    facts: blue,
                },
            )
            .unwrap();
        assert_eq!(j.verdict, JudgeVerdict::No);
        let rooms = b
            .label_room(
                frame,
                &RoomLabelRequest {
                    room_names: vec!["bathroom".into(), "dining room".into()],
                },
            )
            .unwrap();
        // A chair in view argues for a dining room, not a bathroom.
        assert_eq!(rooms.best().map(|p| p.room.as_str()), Some("dining room"));
    }

    #[test]
    fn object_safe_and_shareable() {
        let b: Arc<dyn Perception> = Arc::new(backend(SimPerceptionConfig::default()));
        let v: Arc<dyn Vlm> = Arc::new(backend(SimPerceptionConfig::default()));
        let _ = (b, v);
    }
}
