//! Colours in CIELAB (D65 white), the perceptual space in which the workspace compares and
//! names colours, with the CIEDE2000 difference. Conversions are `palette`'s.

use palette::color_difference::Ciede2000;
use palette::{FromColor, Lab, Srgb};
use serde::{Deserialize, Serialize};

/// A colour in CIELAB: lightness `l` in `[0, 100]`, green-red `a` and blue-yellow `b`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LabColour {
    /// Lightness L*, 0 (black) to 100 (white).
    pub l: f32,
    /// a*: negative green, positive red.
    pub a: f32,
    /// b*: negative blue, positive yellow.
    pub b: f32,
}

impl LabColour {
    /// The CIELAB value of an 8-bit sRGB colour.
    pub fn from_srgb8(rgb: [u8; 3]) -> Self {
        let [r, g, b] = rgb;
        let lab = Lab::from_color(Srgb::new(r, g, b).into_format::<f32>().into_linear());
        Self {
            l: lab.l,
            a: lab.a,
            b: lab.b,
        }
    }

    /// The nearest 8-bit sRGB colour (out-of-gamut values are clipped).
    pub fn to_srgb8(self) -> [u8; 3] {
        let srgb = Srgb::from_linear(palette::LinSrgb::from_color(self.lab()));
        let c = |x: f32| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
        [c(srgb.red), c(srgb.green), c(srgb.blue)]
    }

    /// CIEDE2000 colour difference (about 1 is just noticeable; over 30 is another colour).
    pub fn delta_e_2000(self, other: LabColour) -> f32 {
        let d = self.lab().difference(other.lab());
        if d.is_finite() {
            d
        } else {
            f32::MAX
        }
    }

    /// Chroma C* (distance from the grey axis).
    pub fn chroma(self) -> f32 {
        self.a.hypot(self.b)
    }

    /// This colour with lightness moved by `dl` and chroma scaled by `chroma_scale`, hue kept
    /// (lightness stays in `[0, 100]`).
    pub fn shifted(self, dl: f32, chroma_scale: f32) -> LabColour {
        LabColour {
            l: (self.l + dl).clamp(0.0, 100.0),
            a: self.a * chroma_scale,
            b: self.b * chroma_scale,
        }
    }

    /// The point a fraction `t` of the way from `self` to `other`.
    pub fn mix(self, other: LabColour, t: f32) -> LabColour {
        LabColour {
            l: self.l + (other.l - self.l) * t,
            a: self.a + (other.a - self.a) * t,
            b: self.b + (other.b - self.b) * t,
        }
    }

    fn lab(self) -> Lab {
        Lab::new(self.l, self.a, self.b)
    }
}

/// Parses `#rrggbb` (or `rrggbb`) into 8-bit sRGB.
pub fn parse_hex_rgb(text: &str) -> Option<[u8; 3]> {
    let hex = text.trim().trim_start_matches('#');
    if hex.len() != 6 || !hex.is_ascii() {
        return None;
    }
    let byte = |i: usize| u8::from_str_radix(hex.get(i..i + 2)?, 16).ok();
    Some([byte(0)?, byte(2)?, byte(4)?])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn white_and_black_are_the_ends_of_lightness() {
        let w = LabColour::from_srgb8([255, 255, 255]);
        let k = LabColour::from_srgb8([0, 0, 0]);
        assert!((w.l - 100.0).abs() < 0.1 && w.chroma() < 0.5, "{w:?}");
        assert!(k.l.abs() < 0.1, "{k:?}");
        assert!(w.delta_e_2000(k) > 90.0);
    }

    #[test]
    fn round_trip_and_difference() {
        for rgb in [
            [190, 40, 40],
            [30, 40, 100],
            [128, 128, 128],
            [215, 196, 158],
        ] {
            assert_eq!(LabColour::from_srgb8(rgb).to_srgb8(), rgb);
        }
        let red = LabColour::from_srgb8([190, 40, 40]);
        let darker_red = LabColour::from_srgb8([170, 35, 35]);
        let blue = LabColour::from_srgb8([50, 90, 200]);
        assert!(red.delta_e_2000(darker_red) < 8.0);
        assert!(red.delta_e_2000(blue) > 40.0);
        assert_eq!(red.delta_e_2000(red), 0.0);
    }

    #[test]
    fn hex_parsing() {
        assert_eq!(parse_hex_rgb("#800000"), Some([128, 0, 0]));
        assert_eq!(parse_hex_rgb("ff8000"), Some([255, 128, 0]));
        assert_eq!(parse_hex_rgb("#80000"), None);
        assert_eq!(parse_hex_rgb("#gg0000"), None);
        assert_eq!(parse_hex_rgb("#ü00000"), None);
    }
}
