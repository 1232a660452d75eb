//! Clients for separately served detectors that speak the wire format of VLFM's model
//! servers, implementing [`Perception`].
//!
//! The wire format, as read from VLFM's sources (repository `bdaiinstitute/vlfm`, files
//! `vlfm/vlm/server_wrapper.py`, `grounding_dino.py`, `sam.py`, `blip2itm.py`,
//! `detections.py`):
//!
//! - Every server is a Flask app with one route, `POST /<name>`, taking a JSON object and
//!   answering a JSON object (`host_model`). Images travel as the `"image"` field: a JPEG
//!   (OpenCV `imencode`, quality 90 by default) in standard base64 (`image_to_str`).
//! - **GroundingDINO** (`/gdino`, port 12181): request `{"image", "caption"}` where the
//!   caption lists the classes as `"chair . person . dog ."`. GroundingDINO lower-cases the
//!   caption before it tokenises it (`preprocess_caption`), so its phrases are lower-case;
//!   VLFM's server then keeps only boxes whose phrase equals one of the caption's classes
//!   exactly, as sent. A class with a capital letter ("Chair") would therefore never match,
//!   and this client lower-cases the caption ([`grounding_dino_caption`]). Answer
//!   `{"boxes": [[x1, y1, x2, y2], ...], "logits": [...], "phrases": [...]}` with boxes
//!   normalised to `[0, 1]` in xyxy order (`ObjectDetections.to_json`) and one logit
//!   (confidence in `[0, 1]`) and phrase per box.
//! - **MobileSAM** (`/mobile_sam`, port 12183): request `{"image", "bbox": [x1, y1, x2, y2]}`
//!   in integer pixels (this client rounds each edge to the nearest pixel, [`sam_box_px`]).
//!   Answer `{"cropped_mask": ...}`: the base64 of the raw bytes of a boolean array of the
//!   *image's* shape (height x width, row-major, one byte per pixel, 0 or 1;
//!   `bool_arr_to_str`), despite the name.
//! - **BLIP-2 ITM** (`/blip2itm`, port 12182): request `{"image", "txt"}`; answer
//!   `{"response": <float>}`, the ITC cosine similarity of image and text.
//!
//! Concurrency: Flask answers each request in a thread of its own, but each server holds one
//! model; MobileSAM's keeps one predictor, sets the request's image on it and then queries
//! it, two steps another request's image can come between. VLFM's own client sends one
//! request per server at a time (a lock file per URL). So these clients default to one
//! request in flight per server ([`DETECTOR_REQUESTS_IN_FLIGHT`]); raise the detectors'
//! `transport.max_concurrent_requests` (`[models.http.detectors.transport]` in a `sain`
//! configuration) only for servers that answer each request from state of its own. Requests
//! to different servers do run at the same time: the agent asks BLIP-2 ITM for a frame's
//! score while it detects and segments in it ([`Perception::scores_beside_detection`]).
//!
//! Each frame is encoded once for all three servers (see [`EncodedImages`]): a step's
//! detection, segmentations and image-text score send the same JPEG.
//!
//! Colour order: VLFM's clients pass RGB arrays to OpenCV's `imencode`, which treats them as
//! BGR, and its servers decode with `imdecode` and use the result as RGB. So on the wire a
//! VLFM JPEG has red and blue exchanged. With [`DetectorServersConfig::opencv_channel_order`]
//! (the default) this client sends the same, so VLFM's servers see true colours; turn it off
//! for servers that decode JPEG as standard RGB.

use base64::engine::general_purpose::STANDARD as BASE64;
use base64::Engine as _;
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};

use sain_types::RgbImage;

use crate::error::ModelError;
use crate::ops::*;
use crate::types::{BinaryMask, FrameRef, PixelBox};

use super::error::HttpError;
use super::image_encoding::{EncodedImages, ImageEncoding};
use super::transport::{validate_url, JsonClient, TransportConfig};

/// Addresses and settings of the served detectors. A server without a URL makes its
/// operation [`ModelError::Unsupported`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DetectorServersConfig {
    /// Full URL of the GroundingDINO route (VLFM: `http://localhost:12181/gdino`).
    pub grounding_dino_url: Option<String>,
    /// Full URL of the MobileSAM route (VLFM: `http://localhost:12183/mobile_sam`).
    pub mobile_sam_url: Option<String>,
    /// Full URL of the BLIP-2 ITM route (VLFM: `http://localhost:12182/blip2itm`).
    pub blip2itm_url: Option<String>,
    /// Timeouts, retries, concurrency and cache, shared by the three clients' settings (each
    /// server gets its own limit of requests in flight). Keys left out keep the detectors'
    /// defaults: a 20 s timeout and [`DETECTOR_REQUESTS_IN_FLIGHT`] (one) request in flight
    /// per server, as VLFM's own client sends them, because VLFM's MobileSAM server answers
    /// concurrent requests from one shared predictor and can segment one request's box on
    /// another request's image. Raise `max_concurrent_requests` only for servers that keep no
    /// state between the steps of a request.
    #[serde(deserialize_with = "transport_over_detector_defaults")]
    pub transport: TransportConfig,
    /// JPEG quality of the images sent, 1..=100 (VLFM: 90).
    pub jpeg_quality: u8,
    /// Send red and blue swapped, as VLFM's OpenCV clients do (see the module docs).
    pub opencv_channel_order: bool,
    /// Boxes scoring below this are dropped when a request gives no threshold, in `[0, 1]`
    /// (VLFM's server already drops boxes under its own `box_threshold`, 0.35).
    pub default_min_score: f32,
}

impl Default for DetectorServersConfig {
    fn default() -> Self {
        Self {
            grounding_dino_url: Some("http://localhost:12181/gdino".into()),
            mobile_sam_url: Some("http://localhost:12183/mobile_sam".into()),
            blip2itm_url: Some("http://localhost:12182/blip2itm".into()),
            transport: detector_transport(),
            jpeg_quality: 90,
            opencv_channel_order: true,
            default_min_score: 0.0,
        }
    }
}

/// Requests in flight per detector server by default: one, as VLFM's own client sends them
/// (see the module docs).
pub const DETECTOR_REQUESTS_IN_FLIGHT: usize = 1;

/// The detectors' default transport: [`TransportConfig::default`] with a 20 s timeout and
/// [`DETECTOR_REQUESTS_IN_FLIGHT`] requests in flight per server.
pub fn detector_transport() -> TransportConfig {
    TransportConfig {
        total_timeout_ms: 20_000,
        max_concurrent_requests: DETECTOR_REQUESTS_IN_FLIGHT,
        ..TransportConfig::default()
    }
}

/// Reads a `transport` table over [`detector_transport`], so that a table naming some keys
/// keeps the detectors' defaults for the others (not those of [`TransportConfig::default`]).
fn transport_over_detector_defaults<'de, D>(deserializer: D) -> Result<TransportConfig, D::Error>
where
    D: serde::Deserializer<'de>,
{
    use serde::de::Error as _;
    let given = serde_json::Map::<String, Value>::deserialize(deserializer)?;
    let mut merged = match serde_json::to_value(detector_transport()) {
        Ok(Value::Object(defaults)) => defaults,
        Ok(other) => return Err(D::Error::custom(format!("transport defaults are {other}"))),
        Err(e) => return Err(D::Error::custom(e)),
    };
    merged.extend(given);
    serde_json::from_value(Value::Object(merged)).map_err(D::Error::custom)
}

impl DetectorServersConfig {
    /// Checks the URLs, the JPEG quality, the threshold and the transport.
    pub fn validate(&self) -> Result<(), HttpError> {
        for url in [
            &self.grounding_dino_url,
            &self.mobile_sam_url,
            &self.blip2itm_url,
        ]
        .into_iter()
        .flatten()
        {
            validate_url(url)?;
        }
        if !(1..=100).contains(&self.jpeg_quality) {
            return Err(HttpError::InvalidConfig(format!(
                "jpeg_quality {} is not in 1..=100",
                self.jpeg_quality
            )));
        }
        if !(0.0..=1.0).contains(&self.default_min_score) {
            return Err(HttpError::InvalidConfig(format!(
                "default_min_score {} is not in [0, 1]",
                self.default_min_score
            )));
        }
        self.transport.validate()
    }
}

/// The GroundingDINO caption for a list of phrases: `"chair . person ."`, lower-cased as
/// GroundingDINO lower-cases it (so that VLFM's server, which compares the model's phrases
/// with the caption's classes exactly, keeps the boxes; see the module docs). Dots inside a
/// phrase (which would split it) become spaces; empty phrases are dropped.
///
/// ```
/// use sain_models::http::detectors::grounding_dino_caption;
/// let phrases = ["Chair".to_owned(), "Coffee Table".to_owned()];
/// assert_eq!(grounding_dino_caption(&phrases), "chair . coffee table .");
/// ```
pub fn grounding_dino_caption(phrases: &[String]) -> String {
    let cleaned: Vec<String> = phrases
        .iter()
        .map(|p| {
            p.to_lowercase()
                .replace('.', " ")
                .split_whitespace()
                .collect::<Vec<_>>()
                .join(" ")
        })
        .filter(|p| !p.is_empty())
        .collect();
    if cleaned.is_empty() {
        String::new()
    } else {
        format!("{} .", cleaned.join(" . "))
    }
}

fn malformed(client: &JsonClient, reason: impl Into<String>) -> HttpError {
    HttpError::MalformedResponse {
        url: client.base_url().to_owned(),
        reason: reason.into(),
    }
}

/// How far a normalised box coordinate may lie outside `[0, 1]` (rounding by the server).
const BOX_SLACK: f32 = 0.01;

/// Parses a GroundingDINO answer into boxes in pixels, checking its shape and ranges.
pub fn parse_grounding_dino(
    body: &Value,
    width_px: u32,
    height_px: u32,
) -> Result<Vec<Detection>, String> {
    let field = |name: &str| {
        body.get(name)
            .and_then(Value::as_array)
            .ok_or_else(|| format!("no `{name}` array"))
    };
    let (boxes, logits, phrases) = (field("boxes")?, field("logits")?, field("phrases")?);
    if boxes.len() != logits.len() || boxes.len() != phrases.len() {
        return Err(format!(
            "{} boxes, {} logits and {} phrases",
            boxes.len(),
            logits.len(),
            phrases.len()
        ));
    }
    let mut detections = Vec::with_capacity(boxes.len());
    for ((b, logit), phrase) in boxes.iter().zip(logits).zip(phrases) {
        let coords: Vec<f32> = b
            .as_array()
            .map(|c| {
                c.iter()
                    .filter_map(Value::as_f64)
                    .map(|x| x as f32)
                    .collect()
            })
            .unwrap_or_default();
        let xyxy: [f32; 4] = coords
            .as_slice()
            .try_into()
            .map_err(|_| format!("box {b} is not four numbers"))?;
        if xyxy.iter().any(|x| !x.is_finite()) {
            return Err(format!("box {b} is not finite"));
        }
        let score = logit
            .as_f64()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("logit {logit} is not a number"))? as f32;
        let phrase = phrase
            .as_str()
            .ok_or_else(|| format!("phrase {phrase} is not a string"))?;
        // Out-of-range boxes and confidences are unusable answers, never clamped into range.
        if xyxy
            .iter()
            .any(|x| !(-BOX_SLACK..=1.0 + BOX_SLACK).contains(x))
        {
            return Err(format!("box {b} lies outside the image"));
        }
        if !(0.0..=1.0).contains(&score) {
            return Err(format!("logit {score} is outside [0, 1]"));
        }
        let unit = xyxy.map(|x| x.clamp(0.0, 1.0));
        detections.push(Detection {
            box_px: PixelBox::from_normalised_xyxy(unit, width_px, height_px),
            score,
            phrase: phrase.to_owned(),
        });
    }
    Ok(detections)
}

/// The box MobileSAM gets for `box_px` in a `width_px` x `height_px` image: `[x1, y1, x2,
/// y2]` in integer pixels, clipped to the image, each edge rounded to the nearest pixel (not
/// outwards, which would make the box up to a pixel wider on each side than the detection).
///
/// ```
/// use sain_models::http::detectors::sam_box_px;
/// use sain_models::PixelBox;
/// let detection = PixelBox::new(10.4, 20.6, 50.5, 80.49);
/// assert_eq!(sam_box_px(&detection, 640, 480), [10, 21, 51, 80]);
/// assert_eq!(sam_box_px(&PixelBox::new(-3.0, 5.0, 700.0, 500.0), 640, 480), [0, 5, 640, 480]);
/// ```
pub fn sam_box_px(box_px: &PixelBox, width_px: u32, height_px: u32) -> [i64; 4] {
    let b = box_px.clipped(width_px, height_px);
    [b.u_min_px, b.v_min_px, b.u_max_px, b.v_max_px].map(|edge| edge.round() as i64)
}

/// Decodes a MobileSAM `cropped_mask` (base64 of height x width bytes) into a mask.
pub fn decode_sam_mask(encoded: &str, width_px: u32, height_px: u32) -> Result<BinaryMask, String> {
    let bytes = BASE64
        .decode(encoded.trim())
        .map_err(|e| format!("mask is not base64: {e}"))?;
    let expected = width_px as usize * height_px as usize;
    if bytes.len() != expected {
        return Err(format!(
            "mask has {} bytes, a {width_px}x{height_px} image needs {expected}",
            bytes.len()
        ));
    }
    BinaryMask::from_bits(width_px, height_px, bytes.iter().map(|b| *b != 0).collect())
        .ok_or_else(|| "mask size mismatch".to_owned())
}

/// Clients for the three served models; each is optional. The three share the encoding of
/// each frame (one JPEG for a step's detection, segmentations and image-text score), and
/// clones share clients and encodings.
#[derive(Debug, Clone)]
pub struct ServedDetectors {
    config: DetectorServersConfig,
    grounding_dino: Option<JsonClient>,
    mobile_sam: Option<JsonClient>,
    blip2itm: Option<JsonClient>,
    images: EncodedImages,
}

impl ServedDetectors {
    /// Clients for the configured URLs, after validating `config`.
    pub fn new(config: DetectorServersConfig) -> Result<Self, ModelError> {
        config.validate()?;
        let client = |url: &Option<String>| -> Result<Option<JsonClient>, HttpError> {
            url.as_deref()
                .map(|u| JsonClient::new(u, &config.transport))
                .transpose()
        };
        Ok(Self {
            grounding_dino: client(&config.grounding_dino_url)?,
            mobile_sam: client(&config.mobile_sam_url)?,
            blip2itm: client(&config.blip2itm_url)?,
            config,
            images: EncodedImages::default(),
        })
    }

    /// These clients recording to, or replaying from, `tape`.
    pub fn with_tape(mut self, tape: &super::tape::ModelTape) -> Self {
        for client in [
            &mut self.grounding_dino,
            &mut self.mobile_sam,
            &mut self.blip2itm,
        ] {
            *client = client.take().map(|c| c.with_tape(tape.clone()));
        }
        self
    }

    /// The configured servers with their names ("GroundingDINO", "MobileSAM", "BLIP-2 ITM").
    pub fn servers(&self) -> Vec<(&'static str, &JsonClient)> {
        [
            ("GroundingDINO", &self.grounding_dino),
            ("MobileSAM", &self.mobile_sam),
            ("BLIP-2 ITM", &self.blip2itm),
        ]
        .into_iter()
        .filter_map(|(name, client)| client.as_ref().map(|c| (name, c)))
        .collect()
    }

    /// The settings in force.
    pub fn config(&self) -> &DetectorServersConfig {
        &self.config
    }

    /// The frames encoded so far and kept for reuse.
    pub fn encoded_images(&self) -> &EncodedImages {
        &self.images
    }

    /// The image as sent: base64 of the JPEG, in OpenCV's channel order when configured.
    fn wire_image(&self, image: &RgbImage) -> Result<std::sync::Arc<str>, HttpError> {
        let encoding = ImageEncoding::Jpeg {
            quality: self.config.jpeg_quality,
        };
        self.images
            .base64(image, encoding, self.config.opencv_channel_order)
    }

    fn client(
        client: &Option<JsonClient>,
        operation: Operation,
    ) -> Result<&JsonClient, ModelError> {
        client.as_ref().ok_or(ModelError::Unsupported { operation })
    }
}

impl Perception for ServedDetectors {
    fn image_text_score(
        &self,
        frame: FrameRef<'_>,
        request: &ImageTextScoreRequest,
    ) -> Result<ImageTextScore, ModelError> {
        let client = Self::client(&self.blip2itm, Operation::ImageTextScore)?;
        let body = json!({"image": &*self.wire_image(frame.rgb)?, "txt": request.text});
        let reply = client.post_json("", &body)?;
        let score = reply
            .body
            .get("response")
            .and_then(Value::as_f64)
            .filter(|x| x.is_finite())
            .ok_or_else(|| malformed(client, format!("no float `response` in {}", reply.body)))?;
        Ok(ImageTextScore {
            score: score as f32,
        })
    }

    fn detect(
        &self,
        frame: FrameRef<'_>,
        request: &DetectionRequest,
    ) -> Result<Detections, ModelError> {
        let client = Self::client(&self.grounding_dino, Operation::Detect)?;
        let caption = grounding_dino_caption(&request.phrases);
        if caption.is_empty() {
            return Err(ModelError::invalid_input(
                "detection needs at least one phrase",
            ));
        }
        let body = json!({"image": &*self.wire_image(frame.rgb)?, "caption": caption});
        let reply = client.post_json("", &body)?;
        let mut detections = parse_grounding_dino(&reply.body, frame.width_px(), frame.height_px())
            .map_err(|reason| malformed(client, reason))?;
        let min_score = request.min_score.unwrap_or(self.config.default_min_score);
        detections.retain(|d| d.score >= min_score);
        detections.sort_by(|a, b| b.score.total_cmp(&a.score));
        Ok(Detections { detections })
    }

    fn segment(
        &self,
        frame: FrameRef<'_>,
        request: &SegmentationRequest,
    ) -> Result<Segmentation, ModelError> {
        let client = Self::client(&self.mobile_sam, Operation::Segment)?;
        let (w, h) = (frame.width_px(), frame.height_px());
        let bbox = sam_box_px(&request.box_px, w, h);
        let body = json!({"image": &*self.wire_image(frame.rgb)?, "bbox": bbox});
        let reply = client.post_json("", &body)?;
        let encoded = reply
            .body
            .get("cropped_mask")
            .and_then(Value::as_str)
            .ok_or_else(|| malformed(client, "no string `cropped_mask`"))?;
        let mask = decode_sam_mask(encoded, w, h).map_err(|reason| malformed(client, reason))?;
        Ok(Segmentation { mask })
    }

    /// True: BLIP-2 ITM and GroundingDINO (or MobileSAM) are separate servers, each with its
    /// own bound of requests in flight.
    fn scores_beside_detection(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn caption_follows_vlfm_format() {
        let phrases = vec![
            "chair".to_owned(),
            " coffee  table ".to_owned(),
            "".to_owned(),
            "a.b".to_owned(),
        ];
        assert_eq!(
            grounding_dino_caption(&phrases),
            "chair . coffee table . a b ."
        );
        assert_eq!(grounding_dino_caption(&[]), "");
    }

    #[test]
    fn caption_classes_are_lower_case_as_groundingdino_reads_them() {
        let phrases = vec!["Chair".to_owned(), "TV Stand".to_owned()];
        let caption = grounding_dino_caption(&phrases);
        assert_eq!(caption, "chair . tv stand .");
        // VLFM's server keeps a box when the model's (lower-case) phrase is one of the
        // caption's classes as sent: every class must be lower-case to match.
        let classes: Vec<&str> = caption.trim_end_matches(" .").split(" . ").collect();
        assert_eq!(classes, ["chair", "tv stand"]);
    }

    #[test]
    fn sam_boxes_round_to_the_nearest_pixel() {
        let detection = PixelBox::new(4.6, 2.2, 9.4, 7.5);
        assert_eq!(sam_box_px(&detection, 32, 24), [5, 2, 9, 8]);
        // An integer box is sent as it is.
        assert_eq!(
            sam_box_px(&PixelBox::new(4.0, 2.0, 10.0, 20.0), 32, 24),
            [4, 2, 10, 20]
        );
        // Clipped to the image first.
        assert_eq!(
            sam_box_px(&PixelBox::new(-2.7, -0.4, 40.0, 24.6), 32, 24),
            [0, 0, 32, 24]
        );
    }

    #[test]
    fn grounding_dino_boxes_are_scaled_to_pixels() {
        let body =
            json!({"boxes": [[0.1, 0.2, 0.5, 1.005]], "logits": [0.6], "phrases": ["chair"]});
        let d = parse_grounding_dino(&body, 640, 480).unwrap();
        assert_eq!(d.len(), 1);
        assert_eq!(d[0].box_px, PixelBox::new(64.0, 96.0, 320.0, 480.0));
        assert_eq!(d[0].phrase, "chair");
        assert!((d[0].score - 0.6).abs() < 1e-6);
    }

    #[test]
    fn grounding_dino_shape_errors() {
        for bad in [
            json!({"boxes": [[0.1, 0.2, 0.5]], "logits": [0.6], "phrases": ["chair"]}),
            json!({"boxes": [[0.1, 0.2, 0.5, 0.6]], "logits": [], "phrases": ["chair"]}),
            json!({"boxes": [[0.1, 0.2, 0.5, 0.6]], "logits": ["x"], "phrases": ["chair"]}),
            json!({"logits": [], "phrases": []}),
            json!({"boxes": [[0.1, 0.2, 0.5, 1.2]], "logits": [0.6], "phrases": ["chair"]}),
            json!({"boxes": [[0.1, 0.2, 0.5, 0.6]], "logits": [1.6], "phrases": ["chair"]}),
        ] {
            assert!(parse_grounding_dino(&bad, 10, 10).is_err(), "{bad}");
        }
    }

    #[test]
    fn sam_mask_decodes_row_major_bytes() {
        let bytes = [0u8, 1, 0, 0, 0, 1];
        let mask = decode_sam_mask(&BASE64.encode(bytes), 3, 2).unwrap();
        assert!(mask.get(1, 0));
        assert!(mask.get(2, 1));
        assert_eq!(mask.area_px(), 2);
        assert!(decode_sam_mask(&BASE64.encode(bytes), 2, 2).is_err());
        assert!(decode_sam_mask("not base64!!", 3, 2).is_err());
    }

    #[test]
    fn config_validates_and_rejects_unknown_fields() {
        assert!(DetectorServersConfig::default().validate().is_ok());
        let bad = DetectorServersConfig {
            jpeg_quality: 0,
            ..DetectorServersConfig::default()
        };
        assert!(bad.validate().is_err());
        let bad = DetectorServersConfig {
            mobile_sam_url: Some("localhost:12183".into()),
            ..DetectorServersConfig::default()
        };
        assert!(bad.validate().is_err());
        let parsed: Result<DetectorServersConfig, _> =
            serde_json::from_str(r#"{"gdino_url": "http://x"}"#);
        assert!(parsed.is_err());
    }

    #[test]
    fn one_request_in_flight_per_server_unless_raised() {
        assert_eq!(
            DetectorServersConfig::default()
                .transport
                .max_concurrent_requests,
            1
        );
        // A transport table naming other keys keeps the detectors' defaults, not those of
        // the OpenAI-compatible transport (4 in flight, 120 s).
        let partial: DetectorServersConfig =
            toml::from_str("[transport]\ncache_capacity = 0\n").unwrap();
        assert_eq!(partial.transport.cache_capacity, 0);
        assert_eq!(partial.transport.max_concurrent_requests, 1);
        assert_eq!(partial.transport.total_timeout_ms, 20_000);
        let raised: DetectorServersConfig =
            toml::from_str("[transport]\nmax_concurrent_requests = 3\n").unwrap();
        assert_eq!(raised.transport.max_concurrent_requests, 3);
        assert_eq!(raised.transport.total_timeout_ms, 20_000);
        let error = toml::from_str::<DetectorServersConfig>("[transport]\nmax_in_flight = 3\n")
            .unwrap_err()
            .to_string();
        assert!(error.contains("max_in_flight"), "{error}");
        let zero: DetectorServersConfig =
            toml::from_str("[transport]\nmax_concurrent_requests = 0\n").unwrap();
        assert!(zero.validate().is_err());
    }

    #[test]
    fn missing_url_is_unsupported() {
        let served = ServedDetectors::new(DetectorServersConfig {
            blip2itm_url: None,
            ..DetectorServersConfig::default()
        })
        .unwrap();
        let image = RgbImage::new(4, 4);
        let error = served
            .image_text_score(
                FrameRef::new(&image, 0),
                &ImageTextScoreRequest {
                    text: "a chair".into(),
                },
            )
            .unwrap_err();
        assert_eq!(
            error,
            ModelError::Unsupported {
                operation: Operation::ImageTextScore
            }
        );
    }
}
