//! Images on the wire: PNG/JPEG bytes, base64, data URLs, and the region marking
//! drawn for the VLM.

use base64::engine::general_purpose::STANDARD as BASE64;
use base64::Engine as _;
use image::codecs::jpeg::JpegEncoder;
use image::codecs::png::PngEncoder;
use image::{ExtendedColorType, ImageEncoder};
use sain_types::RgbImage;
use serde::{Deserialize, Serialize};

use crate::ops::MarkedRegion;

use super::error::HttpError;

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
    if image.width_px() == 0 || image.height_px() == 0 {
        return Err(HttpError::Encode("image has no pixels".into()));
    }
    let mut bytes = Vec::new();
    let result = match encoding {
        ImageEncoding::Png => PngEncoder::new(&mut bytes).write_image(
            image.as_raw(),
            image.width_px(),
            image.height_px(),
            ExtendedColorType::Rgb8,
        ),
        ImageEncoding::Jpeg { quality } => {
            JpegEncoder::new_with_quality(&mut bytes, quality.clamp(1, 100)).write_image(
                image.as_raw(),
                image.width_px(),
                image.height_px(),
                ExtendedColorType::Rgb8,
            )
        }
    };
    result.map_err(|e| HttpError::Encode(e.to_string()))?;
    Ok(bytes)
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
        for v in 0..h {
            for u in 0..w {
                if !mask.get(u, v) {
                    continue;
                }
                let on_edge = u == 0
                    || v == 0
                    || u + 1 == w
                    || v + 1 == h
                    || !mask.get(u - 1, v)
                    || !mask.get(u + 1, v)
                    || !mask.get(u, v - 1)
                    || !mask.get(u, v + 1);
                if on_edge {
                    for dv in -reach..=reach {
                        for du in -reach..=reach {
                            paint(&mut out, i64::from(u) + du, i64::from(v) + dv, colour);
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
