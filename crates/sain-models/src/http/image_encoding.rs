//! Images on the wire: PNG/JPEG bytes, base64, data URLs, the region marking drawn for the
//! VLM, and [`EncodedImages`], which encodes a frame sent several times only once.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, OnceLock};

use base64::engine::general_purpose::STANDARD as BASE64;
use base64::Engine as _;
use image::codecs::png::PngEncoder;
use image::{ExtendedColorType, ImageEncoder};
use sain_types::RgbImage;
use serde::{Deserialize, Serialize};

use crate::ops::MarkedRegion;

use super::error::HttpError;
use super::jpeg::encode_rgb_jpeg;

/// How an image is compressed for a request.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ImageEncoding {
    /// Lossless PNG (larger; exact colours).
    Png,
    /// JPEG at a quality in 1..=100.
    Jpeg {
        /// JPEG quality, 1..=100.
        quality: u8,
    },
}

impl Default for ImageEncoding {
    fn default() -> Self {
        Self::Jpeg { quality: 90 }
    }
}

impl ImageEncoding {
    /// The MIME type of the encoded bytes.
    pub fn mime(self) -> &'static str {
        match self {
            Self::Png => "image/png",
            Self::Jpeg { .. } => "image/jpeg",
        }
    }
}

/// Compresses an RGB image.
pub fn encode_rgb(image: &RgbImage, encoding: ImageEncoding) -> Result<Vec<u8>, HttpError> {
    encode_in_order(image, encoding, false)
}

/// Compresses an RGB image, with red and blue exchanged when `swap_red_blue` is set (the
/// bytes of [`encode_rgb`] of [`swap_red_blue`]`(image)`, without the copy for JPEG).
pub fn encode_in_order(
    image: &RgbImage,
    encoding: ImageEncoding,
    swap_red_blue: bool,
) -> Result<Vec<u8>, HttpError> {
    if image.width_px() == 0 || image.height_px() == 0 {
        return Err(HttpError::Encode("image has no pixels".into()));
    }
    match encoding {
        ImageEncoding::Jpeg { quality } => encode_rgb_jpeg(
            image.as_raw(),
            image.width_px(),
            image.height_px(),
            quality,
            swap_red_blue,
        ),
        ImageEncoding::Png => {
            let swapped;
            let image = if swap_red_blue {
                swapped = self::swap_red_blue(image);
                &swapped
            } else {
                image
            };
            let mut bytes = Vec::new();
            PngEncoder::new(&mut bytes)
                .write_image(
                    image.as_raw(),
                    image.width_px(),
                    image.height_px(),
                    ExtendedColorType::Rgb8,
                )
                .map_err(|e| HttpError::Encode(e.to_string()))?;
            Ok(bytes)
        }
    }
}

/// Base64 (standard alphabet, padded) of the compressed image.
pub fn encode_base64(image: &RgbImage, encoding: ImageEncoding) -> Result<String, HttpError> {
    Ok(BASE64.encode(encode_rgb(image, encoding)?))
}

/// A `data:` URL of the compressed image, for OpenAI-style `image_url` parts.
pub fn data_url(image: &RgbImage, encoding: ImageEncoding) -> Result<String, HttpError> {
    Ok(format!(
        "data:{};base64,{}",
        encoding.mime(),
        encode_base64(image, encoding)?
    ))
}

/// Images encoded to base64 for the wire, kept so that a frame sent to several servers in
/// one step (detection, segmentation, image-text score), or twice to one (a marked region
/// verified, then described), is encoded once. Clones share the entries.
///
/// An entry is found by the pixels themselves, compared byte for byte, not by a frame id
/// (ids restart with each episode, and the episodes of a parallel run share these entries),
/// so a hit is always the same image. The least recently used entry is dropped when full.
/// Two threads asking for the same new image wait for one encoding.
#[derive(Clone)]
pub struct EncodedImages {
    capacity: usize,
    entries: Arc<Mutex<VecDeque<Arc<EncodedImage>>>>,
    encodings: Arc<AtomicU64>,
}

/// Counts only: the pixels and their encodings are too long to print.
impl std::fmt::Debug for EncodedImages {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let kept = self.entries.lock().map_or(0, |entries| entries.len());
        f.debug_struct("EncodedImages")
            .field("capacity", &self.capacity)
            .field("kept", &kept)
            .field("encodings", &self.encodings())
            .finish()
    }
}

/// Entries kept by [`EncodedImages::default`]: a few frames for each of several parallel
/// episodes.
pub const ENCODED_IMAGES_KEPT: usize = 8;

struct EncodedImage {
    encoding: ImageEncoding,
    swap_red_blue: bool,
    width_px: u32,
    height_px: u32,
    pixels: Vec<u8>,
    base64: OnceLock<Result<Arc<str>, HttpError>>,
}

impl EncodedImage {
    fn holds(&self, image: &RgbImage, encoding: ImageEncoding, swap_red_blue: bool) -> bool {
        self.encoding == encoding
            && self.swap_red_blue == swap_red_blue
            && self.width_px == image.width_px()
            && self.height_px == image.height_px()
            && self.pixels == image.as_raw()
    }
}

impl Default for EncodedImages {
    fn default() -> Self {
        Self::new(ENCODED_IMAGES_KEPT)
    }
}

impl EncodedImages {
    /// A cache of at most `capacity` images (0 keeps none: every call encodes).
    pub fn new(capacity: usize) -> Self {
        Self {
            capacity,
            entries: Arc::new(Mutex::new(VecDeque::new())),
            encodings: Arc::new(AtomicU64::new(0)),
        }
    }

    /// The base64 of `image` encoded as [`encode_in_order`] encodes it, from the cache when
    /// the same pixels were encoded the same way before.
    pub fn base64(
        &self,
        image: &RgbImage,
        encoding: ImageEncoding,
        swap_red_blue: bool,
    ) -> Result<Arc<str>, HttpError> {
        let encode = || {
            self.encodings.fetch_add(1, Ordering::Relaxed);
            encode_in_order(image, encoding, swap_red_blue).map(|b| Arc::from(BASE64.encode(b)))
        };
        if self.capacity == 0 {
            return encode();
        }
        let entry = {
            let mut entries = self
                .entries
                .lock()
                .unwrap_or_else(|poisoned| poisoned.into_inner());
            match entries
                .iter()
                .position(|e| e.holds(image, encoding, swap_red_blue))
            {
                Some(i) => {
                    // Moved to the back: the most recently used.
                    let entry = entries.remove(i);
                    if let Some(entry) = &entry {
                        entries.push_back(Arc::clone(entry));
                    }
                    entry
                }
                None => {
                    let entry = Arc::new(EncodedImage {
                        encoding,
                        swap_red_blue,
                        width_px: image.width_px(),
                        height_px: image.height_px(),
                        pixels: image.as_raw().to_vec(),
                        base64: OnceLock::new(),
                    });
                    if entries.len() >= self.capacity {
                        entries.pop_front();
                    }
                    entries.push_back(Arc::clone(&entry));
                    Some(entry)
                }
            }
        };
        // Encoded outside the lock: other images go on meanwhile.
        match entry {
            Some(entry) => entry.base64.get_or_init(encode).clone(),
            None => encode(),
        }
    }

    /// `data:` URL of `image` (see [`data_url`]), its encoding shared through the cache.
    pub fn data_url(&self, image: &RgbImage, encoding: ImageEncoding) -> Result<String, HttpError> {
        Ok(format!(
            "data:{};base64,{}",
            encoding.mime(),
            self.base64(image, encoding, false)?
        ))
    }

    /// Images encoded so far (each cache miss is one).
    pub fn encodings(&self) -> u64 {
        self.encodings.load(Ordering::Relaxed)
    }
}

/// The image with red and blue swapped (RGB to BGR order).
///
/// VLFM's clients hand an RGB array to OpenCV's `imencode`, which takes it as BGR, and its
/// servers decode with `imdecode` and use the array as RGB again. A standard RGB JPEG
/// would therefore arrive with red and blue exchanged; sending the swapped image keeps
/// the colours right on such a server.
pub fn swap_red_blue(image: &RgbImage) -> RgbImage {
    let mut out = image.clone();
    for pixel in out.as_raw_mut().chunks_exact_mut(3) {
        pixel.swap(0, 2);
    }
    out
}

fn paint(image: &mut RgbImage, u: i64, v: i64, colour: [u8; 3]) {
    let (w, h) = (i64::from(image.width_px()), i64::from(image.height_px()));
    if u < 0 || v < 0 || u >= w || v >= h {
        return;
    }
    let i = usize::try_from((v * w + u) * 3).unwrap_or(usize::MAX);
    if let Some(pixel) = image.as_raw_mut().get_mut(i..i.saturating_add(3)) {
        pixel.copy_from_slice(&colour);
    }
}

/// The image with the region marked as the paper does for the VLM: the mask's contour
/// drawn in `colour`, `thickness_px` wide. When the mask is empty or not the image's size,
/// the box outline is drawn instead.
pub fn mark_region(
    image: &RgbImage,
    region: &MarkedRegion,
    colour: [u8; 3],
    thickness_px: u32,
) -> RgbImage {
    let mut out = image.clone();
    let (w, h) = (image.width_px(), image.height_px());
    let reach = i64::from(thickness_px.max(1)) - 1;
    let mask = &region.mask;
    if mask.width_px() == w && mask.height_px() == h && !mask.is_empty() {
        let (wu, hu) = (w as usize, h as usize);
        let bits = mask.bits();
        let set = |u: usize, v: usize| bits.get(v * wu + u).copied().unwrap_or(false);
        for (v, row) in bits.chunks_exact(wu).enumerate() {
            for (u, _) in row.iter().enumerate().filter(|(_, on)| **on) {
                let on_edge = u == 0
                    || v == 0
                    || u + 1 == wu
                    || v + 1 == hu
                    || !set(u - 1, v)
                    || !set(u + 1, v)
                    || !set(u, v - 1)
                    || !set(u, v + 1);
                if on_edge {
                    for dv in -reach..=reach {
                        for du in -reach..=reach {
                            paint(&mut out, u as i64 + du, v as i64 + dv, colour);
                        }
                    }
                }
            }
        }
        return out;
    }
    let b = region.box_px.clipped(w, h);
    let (u0, v0) = (b.u_min_px.floor() as i64, b.v_min_px.floor() as i64);
    let (u1, v1) = (b.u_max_px.ceil() as i64 - 1, b.v_max_px.ceil() as i64 - 1);
    for t in 0..=reach {
        for u in u0..=u1 {
            paint(&mut out, u, v0 + t, colour);
            paint(&mut out, u, v1 - t, colour);
        }
        for v in v0..=v1 {
            paint(&mut out, u0 + t, v, colour);
            paint(&mut out, u1 - t, v, colour);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::types::{BinaryMask, PixelBox};

    fn gradient(w: u32, h: u32) -> RgbImage {
        let data = (0..w * h)
            .flat_map(|i| [(i % 251) as u8, (i % 13) as u8 * 10, 200])
            .collect();
        RgbImage::from_raw(w, h, data).unwrap()
    }

    #[test]
    fn png_round_trips_exactly_and_jpeg_decodes_to_the_same_size() {
        let img = gradient(17, 9);
        let png = encode_rgb(&img, ImageEncoding::Png).unwrap();
        let decoded = image::load_from_memory(&png).unwrap().to_rgb8();
        assert_eq!(decoded.as_raw(), img.as_raw());
        let jpeg = encode_rgb(&img, ImageEncoding::Jpeg { quality: 80 }).unwrap();
        assert_eq!(&jpeg[..2], &[0xFF, 0xD8]);
        let decoded = image::load_from_memory(&jpeg).unwrap();
        assert_eq!((decoded.width(), decoded.height()), (17, 9));
    }

    #[test]
    fn data_url_has_mime_and_base64() {
        let url = data_url(&gradient(4, 4), ImageEncoding::Png).unwrap();
        let payload = url.strip_prefix("data:image/png;base64,").unwrap();
        let bytes = BASE64.decode(payload).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
    }

    #[test]
    fn empty_image_is_an_encode_error() {
        assert!(matches!(
            encode_rgb(&RgbImage::new(0, 5), ImageEncoding::Png),
            Err(HttpError::Encode(_))
        ));
    }

    #[test]
    fn a_frame_is_encoded_once_and_found_by_its_pixels() {
        let images = EncodedImages::new(2);
        let jpeg = ImageEncoding::Jpeg { quality: 90 };
        let frame = gradient(16, 8);
        let first = images.base64(&frame, jpeg, true).unwrap();
        assert_eq!(images.base64(&frame.clone(), jpeg, true).unwrap(), first);
        assert_eq!(images.encodings(), 1);
        assert_eq!(
            *first,
            *encode_base64(&swap_red_blue(&frame), jpeg).unwrap(),
            "the bytes of encoding the swapped image"
        );
        // Another channel order, encoding or image is another entry.
        images.base64(&frame, jpeg, false).unwrap();
        assert_eq!(images.encodings(), 2);
        let mut changed = frame.clone();
        for v in &mut changed.as_raw_mut()[..48] {
            *v = 255 - *v;
        }
        assert_ne!(images.base64(&changed, jpeg, true).unwrap(), first);
        assert_eq!(images.encodings(), 3);
        // Two entries kept: the first frame (least recently used) was dropped.
        images.base64(&frame, jpeg, true).unwrap();
        assert_eq!(images.encodings(), 4);
        assert_eq!(
            images.data_url(&frame, ImageEncoding::Png).unwrap(),
            data_url(&frame, ImageEncoding::Png).unwrap()
        );
    }

    #[test]
    fn threads_asking_for_one_new_frame_share_one_encoding() {
        let images = EncodedImages::default();
        let frame = gradient(64, 48);
        let jpeg = ImageEncoding::Jpeg { quality: 90 };
        let results: Vec<Arc<str>> = std::thread::scope(|scope| {
            let handles: Vec<_> = (0..4)
                .map(|_| scope.spawn(|| images.base64(&frame, jpeg, false).unwrap()))
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        assert!(results.windows(2).all(|w| w[0] == w[1]));
        assert_eq!(images.encodings(), 1);
    }

    #[test]
    fn debug_output_shows_counts_not_pixels() {
        let images = EncodedImages::new(3);
        images
            .base64(&gradient(64, 48), ImageEncoding::Png, false)
            .unwrap();
        let shown = format!("{images:?}");
        assert_eq!(
            shown,
            "EncodedImages { capacity: 3, kept: 1, encodings: 1 }"
        );
    }

    #[test]
    fn no_capacity_encodes_every_time_and_errors_are_returned() {
        let images = EncodedImages::new(0);
        let frame = gradient(4, 4);
        images.base64(&frame, ImageEncoding::Png, false).unwrap();
        images.base64(&frame, ImageEncoding::Png, false).unwrap();
        assert_eq!(images.encodings(), 2);
        let empty = RgbImage::new(0, 3);
        assert!(matches!(
            EncodedImages::default().base64(&empty, ImageEncoding::Png, false),
            Err(HttpError::Encode(_))
        ));
    }

    #[test]
    fn swap_exchanges_red_and_blue_only() {
        let img = RgbImage::from_raw(1, 1, vec![1, 2, 3]).unwrap();
        assert_eq!(swap_red_blue(&img).as_raw(), &[3, 2, 1]);
    }

    #[test]
    fn mask_contour_is_drawn_and_interior_is_kept() {
        let img = RgbImage::new(10, 10);
        let box_px = PixelBox::new(2.0, 2.0, 8.0, 8.0);
        let region = MarkedRegion {
            box_px,
            mask: BinaryMask::from_box(10, 10, &box_px),
        };
        let marked = mark_region(&img, &region, [255, 0, 0], 1);
        assert_eq!(marked.get(2, 2), Some([255, 0, 0]));
        assert_eq!(marked.get(7, 5), Some([255, 0, 0]));
        assert_eq!(marked.get(5, 5), Some([0, 0, 0]));
        assert_eq!(marked.get(0, 0), Some([0, 0, 0]));
    }

    #[test]
    fn wrong_size_mask_falls_back_to_the_box_outline() {
        let img = RgbImage::new(10, 10);
        let region = MarkedRegion {
            box_px: PixelBox::new(1.0, 1.0, 5.0, 5.0),
            mask: BinaryMask::new(3, 3),
        };
        let marked = mark_region(&img, &region, [0, 255, 0], 1);
        assert_eq!(marked.get(1, 1), Some([0, 255, 0]));
        assert_eq!(marked.get(4, 3), Some([0, 255, 0]));
        assert_eq!(marked.get(2, 2), Some([0, 0, 0]));
    }
}
