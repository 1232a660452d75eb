//! The one font of every picture: DejaVu Sans, compiled into the binary (Bitstream Vera
//! licence, see `fonts/DejaVuSans-LICENSE.txt` in this crate), so that text renders the same
//! everywhere and needs no system font.

use std::sync::OnceLock;

use ab_glyph::{FontRef, PxScale};

/// The font file (TrueType).
pub const FONT_BYTES: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

/// The font family name under which the chart library finds [`FONT_BYTES`].
pub const CHART_FAMILY: &str = "sans-serif";

/// The parsed font; `None` only if the embedded file were damaged (a test checks it is not).
pub fn font() -> Option<&'static FontRef<'static>> {
    static FONT: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(FONT_BYTES).ok())
        .as_ref()
}

/// Width and height in pixels of `text` set at `size_px` pixels (the line height); zero when
/// the font is unavailable.
pub fn text_size(text: &str, size_px: f32) -> (u32, u32) {
    match font() {
        Some(f) if size_px.is_finite() && size_px > 0.0 => {
            imageproc::drawing::text_size(PxScale::from(size_px), f, text)
        }
        _ => (0, 0),
    }
}

/// Registers the font with the chart library (once; later calls do nothing).
pub(crate) fn register_for_charts() -> bool {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    *REGISTERED.get_or_init(|| {
        [
            plotters::style::FontStyle::Normal,
            plotters::style::FontStyle::Bold,
        ]
        .into_iter()
        .all(|style| plotters::style::register_font(CHART_FAMILY, style, FONT_BYTES).is_ok())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_font_parses_and_measures_text() {
        assert!(font().is_some());
        let (w1, h1) = text_size("KITCHEN", 20.0);
        let (w2, _) = text_size("KITCHEN KITCHEN", 20.0);
        assert!(w1 > 40 && h1 > 10, "{w1}x{h1}");
        assert!(w2 > 2 * w1);
        assert_eq!(text_size("x", f32::NAN), (0, 0));
        assert!(register_for_charts());
    }
}
