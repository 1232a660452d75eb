//! Colour as the built-in perception sees it: read from the pixels of the marked region (the
//! image the agent passed in, lighting, shading and occlusion included), corrected for the
//! scene's lighting as a model with learned colour constancy does, and named by this
//! backend's own colour names. The object's annotation is never read.

use sain_models::{BinaryMask, PixelBox};
use sain_types::{LabColour, RgbImage};

/// The backend's own colour names and the sRGB each stands for (its estimates).
const NAMES: &[(&str, [u8; 3])] = &[
    ("white", [240, 240, 236]),
    ("light grey", [196, 196, 194]),
    ("grey", [140, 140, 140]),
    ("dark grey", [82, 82, 84]),
    ("black", [30, 30, 32]),
    ("cream", [236, 226, 196]),
    ("beige", [212, 194, 160]),
    ("tan", [188, 150, 104]),
    ("light brown", [160, 112, 72]),
    ("brown", [118, 78, 48]),
    ("dark brown", [72, 46, 30]),
    ("red", [196, 40, 36]),
    ("dark red", [124, 28, 34]),
    ("orange", [232, 124, 36]),
    ("yellow", [232, 208, 60]),
    ("mustard", [196, 160, 48]),
    ("olive", [116, 112, 52]),
    ("light green", [146, 200, 120]),
    ("green", [58, 138, 64]),
    ("dark green", [30, 80, 44]),
    ("teal", [34, 120, 120]),
    ("light blue", [140, 180, 226]),
    ("blue", [52, 92, 196]),
    ("dark blue", [34, 52, 130]),
    ("navy", [28, 36, 84]),
    ("purple", [116, 58, 148]),
    ("lavender", [184, 164, 220]),
    ("pink", [232, 146, 176]),
    ("magenta", [196, 46, 126]),
];

/// Bits per channel of the histogram that finds the dominant colour.
const BIN_BITS: u32 = 4;
/// Pixels of a region visited at most (a regular subsample of larger regions).
pub const MAX_SAMPLES: usize = 1600;
/// Fewer sampled pixels than this: no colour is read.
pub const MIN_SAMPLES: usize = 6;

/// The colour read from a region.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColourReading {
    /// The dominant colour after the lighting correction.
    pub lab: LabColour,
    /// Pixels sampled.
    pub samples: usize,
    /// Share of the samples in the dominant colour's bin.
    pub dominant_share: f32,
}

/// The dominant colour of the `mask` pixels inside `bounds`: the sRGB histogram's largest bin
/// (ties: the lower bin index), the mean of its pixels, times `constancy_gain` (the model's
/// correction for indoor light, clipped to the sRGB range). `None` with fewer than
/// [`MIN_SAMPLES`] pixels.
pub fn read_region_colour(
    rgb: &RgbImage,
    mask: &BinaryMask,
    bounds: &PixelBox,
    constancy_gain: f64,
) -> Option<ColourReading> {
    let b = bounds.clipped(rgb.width_px(), rgb.height_px());
    let (u0, v0) = (b.u_min_px.floor() as u32, b.v_min_px.floor() as u32);
    let (u1, v1) = (b.u_max_px.ceil() as u32, b.v_max_px.ceil() as u32);
    let area = u64::from(u1.saturating_sub(u0)) * u64::from(v1.saturating_sub(v0));
    let stride = ((area as f64 / MAX_SAMPLES as f64).sqrt().ceil() as u32).max(1);
    let mut counts = vec![0u32; 1 << (3 * BIN_BITS)];
    let mut sampled: Vec<([u8; 3], usize)> = Vec::with_capacity(MAX_SAMPLES.min(area as usize));
    let shift = 8 - BIN_BITS;
    for v in (v0..v1).step_by(stride as usize) {
        for u in (u0..u1).step_by(stride as usize) {
            if !mask.get(u, v) {
                continue;
            }
            let Some(px) = rgb.get(u, v) else { continue };
            let [r, g, bl] = px.map(|c| usize::from(c >> shift));
            let bin = (r << (2 * BIN_BITS)) | (g << BIN_BITS) | bl;
            if let Some(c) = counts.get_mut(bin) {
                *c += 1;
            }
            sampled.push((px, bin));
        }
    }
    if sampled.len() < MIN_SAMPLES {
        return None;
    }
    let (best_bin, best_count) =
        counts.iter().enumerate().fold(
            (0usize, 0u32),
            |best, (i, &c)| if c > best.1 { (i, c) } else { best },
        );
    let mut sum = [0f64; 3];
    for (px, _) in sampled.iter().filter(|(_, bin)| *bin == best_bin) {
        for (s, c) in sum.iter_mut().zip(px) {
            *s += f64::from(*c);
        }
    }
    let n = f64::from(best_count.max(1));
    let corrected = sum.map(|s| (s / n * constancy_gain).round().clamp(0.0, 255.0) as u8);
    Some(ColourReading {
        lab: LabColour::from_srgb8(corrected),
        samples: sampled.len(),
        dominant_share: best_count as f32 / sampled.len() as f32,
    })
}

/// Every colour name of this backend.
pub fn colour_names() -> impl Iterator<Item = &'static str> {
    NAMES.iter().map(|(n, _)| *n)
}

/// The colour a name of this backend stands for.
pub fn colour_of_name(name: &str) -> Option<LabColour> {
    NAMES
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, rgb)| LabColour::from_srgb8(*rgb))
}

/// This backend's name for a colour: the nearest of its names (CIEDE2000).
pub fn name_of(lab: LabColour) -> &'static str {
    NAMES
        .iter()
        .map(|(n, rgb)| (*n, LabColour::from_srgb8(*rgb).delta_e_2000(lab)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map_or("grey", |(n, _)| n)
}

/// The `index`-th name (modulo their number), for guesses.
pub fn name_at(index: usize) -> &'static str {
    NAMES.get(index % NAMES.len()).map_or("grey", |(n, _)| *n)
}

/// How many names this backend has.
pub fn name_count() -> usize {
    NAMES.len()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image_with(w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 3]) -> RgbImage {
        let mut img = RgbImage::new(w, h);
        for v in 0..h {
            for u in 0..w {
                let i = ((v * w + u) * 3) as usize;
                img.as_raw_mut()[i..i + 3].copy_from_slice(&f(u, v));
            }
        }
        img
    }

    #[test]
    fn the_dominant_colour_of_the_masked_pixels_is_read() {
        // Left 60 % of the box red, the rest white; outside the mask blue.
        let img = image_with(40, 30, |u, _| {
            if u < 12 {
                [200, 30, 30]
            } else if u < 20 {
                [240, 240, 240]
            } else {
                [30, 30, 200]
            }
        });
        let mut mask = BinaryMask::new(40, 30);
        for v in 0..30 {
            for u in 0..20 {
                mask.set(u, v, true);
            }
        }
        let r = read_region_colour(&img, &mask, &PixelBox::new(0.0, 0.0, 40.0, 30.0), 1.0).unwrap();
        assert_eq!(name_of(r.lab), "red");
        assert!((r.dominant_share - 0.6).abs() < 0.05, "{r:?}");
        // The constancy gain lifts a shaded white back to white.
        let grey = image_with(10, 10, |_, _| [175, 175, 172]);
        let mut all = BinaryMask::new(10, 10);
        for v in 0..10 {
            for u in 0..10 {
                all.set(u, v, true);
            }
        }
        let b = PixelBox::new(0.0, 0.0, 10.0, 10.0);
        assert_eq!(
            name_of(read_region_colour(&grey, &all, &b, 1.0).unwrap().lab),
            "light grey"
        );
        assert_eq!(
            name_of(read_region_colour(&grey, &all, &b, 1.35).unwrap().lab),
            "white"
        );
        // Too few pixels: nothing.
        let mut one = BinaryMask::new(10, 10);
        one.set(3, 3, true);
        assert!(read_region_colour(&grey, &one, &b, 1.0).is_none());
    }

    #[test]
    fn names_are_unique_and_name_themselves() {
        let mut seen = std::collections::BTreeSet::new();
        for (n, rgb) in NAMES {
            assert!(seen.insert(*n), "{n}");
            assert_eq!(name_of(LabColour::from_srgb8(*rgb)), *n);
            assert!(colour_of_name(n).is_some());
        }
    }
}
