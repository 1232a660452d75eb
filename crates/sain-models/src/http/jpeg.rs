//! A baseline JPEG encoder for RGB frames that writes byte for byte what the `image` crate's
//! `JpegEncoder` (0.25) writes, several times faster.
//!
//! The bytes matter: a tape ([`super::tape`]) keys each request by its body, images
//! included, so a recorded run replays only if every frame encodes as it did when it was
//! recorded. The format is the `image` encoder's: a JFIF header with a 1:1 pixel aspect
//! ratio, the standard quantisation tables of ITU T.81 Annex K scaled by the quality as
//! libjpeg scales them, the standard Huffman tables, and one interleaved scan of 4:4:4 YCbCr
//! (no chroma subsampling) with edge pixels repeated into partial blocks. The forward DCT is
//! the `image` crate's translation of libjpeg's `jfdctint.c` (the Independent JPEG Group's
//! software, 1991-2014, Thomas G. Lane, Guido Vollbeding); coefficients are quantised as it
//! quantises them (an `f32` division rounded half away from zero).
//!
//! What makes it faster: pixels are read straight from the row-major buffer (red and blue
//! optionally exchanged on the way, so a BGR frame needs no copy), the rounding needs no
//! `roundf` call, and bits go to a `Vec<u8>` with no `Write` calls.

use super::error::HttpError;

#[rustfmt::skip]
const STD_LUMA_QTABLE: [u8; 64] = [
    16, 11, 10, 16,  24,  40,  51,  61,
    12, 12, 14, 19,  26,  58,  60,  55,
    14, 13, 16, 24,  40,  57,  69,  56,
    14, 17, 22, 29,  51,  87,  80,  62,
    18, 22, 37, 56,  68, 109, 103,  77,
    24, 35, 55, 64,  81, 104, 113,  92,
    49, 64, 78, 87, 103, 121, 120, 101,
    72, 92, 95, 98, 112, 100, 103,  99,
];

#[rustfmt::skip]
const STD_CHROMA_QTABLE: [u8; 64] = [
    17, 18, 24, 47, 99, 99, 99, 99,
    18, 21, 26, 66, 99, 99, 99, 99,
    24, 26, 56, 99, 99, 99, 99, 99,
    47, 66, 99, 99, 99, 99, 99, 99,
    99, 99, 99, 99, 99, 99, 99, 99,
    99, 99, 99, 99, 99, 99, 99, 99,
    99, 99, 99, 99, 99, 99, 99, 99,
    99, 99, 99, 99, 99, 99, 99, 99,
];

const LUMA_DC_CODE_LENGTHS: [u8; 16] = [0, 1, 5, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0];
const LUMA_DC_VALUES: [u8; 12] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11];
const CHROMA_DC_CODE_LENGTHS: [u8; 16] = [0, 3, 1, 1, 1, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0];
const CHROMA_DC_VALUES: [u8; 12] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11];

const LUMA_AC_CODE_LENGTHS: [u8; 16] = [
    0x00, 0x02, 0x01, 0x03, 0x03, 0x02, 0x04, 0x03, 0x05, 0x05, 0x04, 0x04, 0x00, 0x00, 0x01, 0x7D,
];
const LUMA_AC_VALUES: [u8; 162] = [
    0x01, 0x02, 0x03, 0x00, 0x04, 0x11, 0x05, 0x12, 0x21, 0x31, 0x41, 0x06, 0x13, 0x51, 0x61, 0x07,
    0x22, 0x71, 0x14, 0x32, 0x81, 0x91, 0xA1, 0x08, 0x23, 0x42, 0xB1, 0xC1, 0x15, 0x52, 0xD1, 0xF0,
    0x24, 0x33, 0x62, 0x72, 0x82, 0x09, 0x0A, 0x16, 0x17, 0x18, 0x19, 0x1A, 0x25, 0x26, 0x27, 0x28,
    0x29, 0x2A, 0x34, 0x35, 0x36, 0x37, 0x38, 0x39, 0x3A, 0x43, 0x44, 0x45, 0x46, 0x47, 0x48, 0x49,
    0x4A, 0x53, 0x54, 0x55, 0x56, 0x57, 0x58, 0x59, 0x5A, 0x63, 0x64, 0x65, 0x66, 0x67, 0x68, 0x69,
    0x6A, 0x73, 0x74, 0x75, 0x76, 0x77, 0x78, 0x79, 0x7A, 0x83, 0x84, 0x85, 0x86, 0x87, 0x88, 0x89,
    0x8A, 0x92, 0x93, 0x94, 0x95, 0x96, 0x97, 0x98, 0x99, 0x9A, 0xA2, 0xA3, 0xA4, 0xA5, 0xA6, 0xA7,
    0xA8, 0xA9, 0xAA, 0xB2, 0xB3, 0xB4, 0xB5, 0xB6, 0xB7, 0xB8, 0xB9, 0xBA, 0xC2, 0xC3, 0xC4, 0xC5,
    0xC6, 0xC7, 0xC8, 0xC9, 0xCA, 0xD2, 0xD3, 0xD4, 0xD5, 0xD6, 0xD7, 0xD8, 0xD9, 0xDA, 0xE1, 0xE2,
    0xE3, 0xE4, 0xE5, 0xE6, 0xE7, 0xE8, 0xE9, 0xEA, 0xF1, 0xF2, 0xF3, 0xF4, 0xF5, 0xF6, 0xF7, 0xF8,
    0xF9, 0xFA,
];

const CHROMA_AC_CODE_LENGTHS: [u8; 16] = [
    0x00, 0x02, 0x01, 0x02, 0x04, 0x04, 0x03, 0x04, 0x07, 0x05, 0x04, 0x04, 0x00, 0x01, 0x02, 0x77,
];
const CHROMA_AC_VALUES: [u8; 162] = [
    0x00, 0x01, 0x02, 0x03, 0x11, 0x04, 0x05, 0x21, 0x31, 0x06, 0x12, 0x41, 0x51, 0x07, 0x61, 0x71,
    0x13, 0x22, 0x32, 0x81, 0x08, 0x14, 0x42, 0x91, 0xA1, 0xB1, 0xC1, 0x09, 0x23, 0x33, 0x52, 0xF0,
    0x15, 0x62, 0x72, 0xD1, 0x0A, 0x16, 0x24, 0x34, 0xE1, 0x25, 0xF1, 0x17, 0x18, 0x19, 0x1A, 0x26,
    0x27, 0x28, 0x29, 0x2A, 0x35, 0x36, 0x37, 0x38, 0x39, 0x3A, 0x43, 0x44, 0x45, 0x46, 0x47, 0x48,
    0x49, 0x4A, 0x53, 0x54, 0x55, 0x56, 0x57, 0x58, 0x59, 0x5A, 0x63, 0x64, 0x65, 0x66, 0x67, 0x68,
    0x69, 0x6A, 0x73, 0x74, 0x75, 0x76, 0x77, 0x78, 0x79, 0x7A, 0x82, 0x83, 0x84, 0x85, 0x86, 0x87,
    0x88, 0x89, 0x8A, 0x92, 0x93, 0x94, 0x95, 0x96, 0x97, 0x98, 0x99, 0x9A, 0xA2, 0xA3, 0xA4, 0xA5,
    0xA6, 0xA7, 0xA8, 0xA9, 0xAA, 0xB2, 0xB3, 0xB4, 0xB5, 0xB6, 0xB7, 0xB8, 0xB9, 0xBA, 0xC2, 0xC3,
    0xC4, 0xC5, 0xC6, 0xC7, 0xC8, 0xC9, 0xCA, 0xD2, 0xD3, 0xD4, 0xD5, 0xD6, 0xD7, 0xD8, 0xD9, 0xDA,
    0xE2, 0xE3, 0xE4, 0xE5, 0xE6, 0xE7, 0xE8, 0xE9, 0xEA, 0xF2, 0xF3, 0xF4, 0xF5, 0xF6, 0xF7, 0xF8,
    0xF9, 0xFA,
];

/// The position in the block of each coefficient, in zig-zag order.
#[rustfmt::skip]
const UNZIGZAG: [u8; 64] = [
     0,  1,  8, 16,  9,  2,  3, 10,
    17, 24, 32, 25, 18, 11,  4,  5,
    12, 19, 26, 33, 40, 48, 41, 34,
    27, 20, 13,  6,  7, 14, 21, 28,
    35, 42, 49, 56, 57, 50, 43, 36,
    29, 22, 15, 23, 30, 37, 44, 51,
    58, 59, 52, 45, 38, 31, 39, 46,
    53, 60, 61, 54, 47, 55, 62, 63,
];

/// Size and code of each symbol; size 17 marks a symbol the table has no code for.
type HuffmanLut = [(u8, u16); 256];

/// The code of each symbol from a table's code lengths and values (ITU T.81 Annex C).
const fn huffman_lut(lengths: &[u8; 16], values: &[u8]) -> HuffmanLut {
    let mut sizes = [0u8; 257];
    let mut k = 0;
    let mut i = 0;
    while i < 16 {
        let mut j = 0;
        while j < lengths[i] {
            sizes[k] = i as u8 + 1;
            k += 1;
            j += 1;
        }
        i += 1;
    }
    let mut lut = [(17u8, 0u16); 256];
    let mut code = 0u16;
    let mut k = 0;
    while k < values.len() {
        if k > 0 {
            code = (code + 1) << (sizes[k] - sizes[k - 1]);
        }
        lut[values[k] as usize] = (sizes[k], code);
        k += 1;
    }
    lut
}

const LUMA_DC_LUT: HuffmanLut = huffman_lut(&LUMA_DC_CODE_LENGTHS, &LUMA_DC_VALUES);
const LUMA_AC_LUT: HuffmanLut = huffman_lut(&LUMA_AC_CODE_LENGTHS, &LUMA_AC_VALUES);
const CHROMA_DC_LUT: HuffmanLut = huffman_lut(&CHROMA_DC_CODE_LENGTHS, &CHROMA_DC_VALUES);
const CHROMA_AC_LUT: HuffmanLut = huffman_lut(&CHROMA_AC_CODE_LENGTHS, &CHROMA_AC_VALUES);

/// A standard table scaled for `quality` (1..=100) as libjpeg scales it.
fn scaled_table(table: &[u8; 64], quality: u8) -> [u8; 64] {
    let quality = u32::from(quality.clamp(1, 100));
    let scale = if quality < 50 {
        5000 / quality
    } else {
        200 - quality * 2
    };
    table.map(|v| ((u32::from(v) * scale + 50) / 100).clamp(1, 255) as u8)
}

/// Encodes a row-major RGB buffer (3 bytes per pixel) as JPEG at `quality` (1..=100,
/// clamped). With `swap_red_blue` the first and third byte of each pixel are exchanged
/// before encoding (an RGB buffer is encoded as BGR).
pub fn encode_rgb_jpeg(
    rgb: &[u8],
    width_px: u32,
    height_px: u32,
    quality: u8,
    swap_red_blue: bool,
) -> Result<Vec<u8>, HttpError> {
    let (Ok(w @ 1..), Ok(h @ 1..)) = (u16::try_from(width_px), u16::try_from(height_px)) else {
        return Err(HttpError::Encode(format!(
            "a JPEG of {width_px}x{height_px} pixels cannot be written (1..=65535 each way)"
        )));
    };
    if rgb.len() != usize::from(w) * usize::from(h) * 3 {
        return Err(HttpError::Encode(format!(
            "{} bytes are not a {width_px}x{height_px} RGB image",
            rgb.len()
        )));
    }
    let luma_table = scaled_table(&STD_LUMA_QTABLE, quality);
    let chroma_table = scaled_table(&STD_CHROMA_QTABLE, quality);
    let mut out = Vec::with_capacity(rgb.len() / 16 + 1024);
    write_headers(&mut out, w, h, &luma_table, &chroma_table);
    let mut bits = BitWriter::new(out);
    let (luma_q, chroma_q) = (Quantiser::new(&luma_table), Quantiser::new(&chroma_table));
    let (w, h) = (usize::from(w), usize::from(h));
    let mut pixels = [0u8; 192];
    let mut planes = [[0u8; 64]; 3];
    let mut coefficients = [0i32; 64];
    let tables = [
        (&luma_q, &LUMA_DC_LUT, &LUMA_AC_LUT),
        (&chroma_q, &CHROMA_DC_LUT, &CHROMA_AC_LUT),
        (&chroma_q, &CHROMA_DC_LUT, &CHROMA_AC_LUT),
    ];
    let mut dc = [0i32; 3];
    for y0 in (0..h).step_by(8) {
        for x0 in (0..w).step_by(8) {
            gather_block(rgb, w, h, x0, y0, &mut pixels);
            let flat = is_flat(&pixels);
            let (red, blue) = if swap_red_blue { (2, 0) } else { (0, 2) };
            if flat {
                // Flat areas (common in rendered frames) need no transform.
                let (y, cb, cr) = ycbcr(
                    i32::from(pixels[red]),
                    i32::from(pixels[1]),
                    i32::from(pixels[blue]),
                );
                for (plane, (quantiser, dc_lut, ac_lut)) in tables.iter().enumerate() {
                    let sample = [y, cb, cr][plane];
                    let flat_dc = quantiser.dc(flat_dc_of(sample));
                    dc[plane] = bits.write_dc_only(flat_dc, dc[plane], dc_lut, ac_lut)?;
                }
                continue;
            }
            for (k, p) in pixels.chunks_exact(3).enumerate() {
                let (y, cb, cr) = ycbcr(i32::from(p[red]), i32::from(p[1]), i32::from(p[blue]));
                planes[0][k] = y;
                planes[1][k] = cb;
                planes[2][k] = cr;
            }
            for (plane, (quantiser, dc_lut, ac_lut)) in tables.iter().enumerate() {
                let samples = &planes[plane];
                dc[plane] = if samples.iter().all(|&s| s == samples[0]) {
                    let flat_dc = quantiser.dc(flat_dc_of(samples[0]));
                    bits.write_dc_only(flat_dc, dc[plane], dc_lut, ac_lut)?
                } else {
                    fdct(samples, &mut coefficients);
                    quantiser.quantise(&mut coefficients);
                    bits.write_block(&coefficients, dc[plane], dc_lut, ac_lut)?
                };
            }
        }
    }
    // The `image` encoder's padding: seven one bits, of which only those completing the
    // last byte are written.
    bits.write_bits(0x7F, 7);
    let mut out = bits.out;
    out.extend_from_slice(&[0xFF, 0xD9]);
    Ok(out)
}

fn segment(out: &mut Vec<u8>, marker: u8, data: &[u8]) {
    out.extend_from_slice(&[0xFF, marker]);
    out.extend_from_slice(&((data.len() + 2) as u16).to_be_bytes());
    out.extend_from_slice(data);
}

/// SOI, APP0 (JFIF 1.02, 1:1 aspect), SOF0, two DQT, four DHT and SOS.
fn write_headers(out: &mut Vec<u8>, w: u16, h: u16, luma: &[u8; 64], chroma: &[u8; 64]) {
    out.extend_from_slice(&[0xFF, 0xD8]);
    segment(
        out,
        0xE0,
        &[b'J', b'F', b'I', b'F', 0, 1, 2, 0, 0, 1, 0, 1, 0, 0],
    );
    let mut frame = vec![8];
    frame.extend_from_slice(&h.to_be_bytes());
    frame.extend_from_slice(&w.to_be_bytes());
    frame.extend_from_slice(&[3, 1, 0x11, 0, 2, 0x11, 1, 3, 0x11, 1]);
    segment(out, 0xC0, &frame);
    for (id, table) in [(0u8, luma), (1, chroma)] {
        let mut data = vec![id];
        data.extend(UNZIGZAG.iter().map(|&i| table[usize::from(i)]));
        segment(out, 0xDB, &data);
    }
    let huffman: [(u8, &[u8; 16], &[u8]); 4] = [
        (0x00, &LUMA_DC_CODE_LENGTHS, &LUMA_DC_VALUES),
        (0x10, &LUMA_AC_CODE_LENGTHS, &LUMA_AC_VALUES),
        (0x01, &CHROMA_DC_CODE_LENGTHS, &CHROMA_DC_VALUES),
        (0x11, &CHROMA_AC_CODE_LENGTHS, &CHROMA_AC_VALUES),
    ];
    for (class_and_id, lengths, values) in huffman {
        let mut data = vec![class_and_id];
        data.extend_from_slice(lengths);
        data.extend_from_slice(values);
        segment(out, 0xC4, &data);
    }
    segment(out, 0xDA, &[3, 1, 0x00, 2, 0x11, 3, 0x11, 0, 63, 0]);
}

/// The RGB pixels of the 8x8 block at (`x0`, `y0`), row by row; pixels past the right and
/// bottom edges repeat the nearest edge pixel.
#[inline]
fn gather_block(rgb: &[u8], w: usize, h: usize, x0: usize, y0: usize, out: &mut [u8; 192]) {
    for (dy, out_row) in out.chunks_exact_mut(24).enumerate() {
        let row = (y0 + dy).min(h - 1) * w;
        if x0 + 8 <= w {
            let start = (row + x0) * 3;
            if let Some(pixels) = rgb.get(start..start + 24) {
                out_row.copy_from_slice(pixels);
            }
        } else {
            for (dx, out_pixel) in out_row.chunks_exact_mut(3).enumerate() {
                let i = (row + (x0 + dx).min(w - 1)) * 3;
                if let Some(pixel) = rgb.get(i..i + 3) {
                    out_pixel.copy_from_slice(pixel);
                }
            }
        }
    }
}

/// Whether all 64 pixels of a block (as [`gather_block`] lays them out) are equal.
#[inline]
fn is_flat(pixels: &[u8; 192]) -> bool {
    let mut row = [0u8; 24];
    for pixel in row.chunks_exact_mut(3) {
        pixel.copy_from_slice(&pixels[..3]);
    }
    // Rows compared as fixed-size arrays: a few word compares each.
    let (rows, _) = pixels.as_chunks::<24>();
    rows.iter().all(|r| *r == row)
}

/// BT.601 full-range RGB to YCbCr in 16-bit fixed point, rounded to nearest.
#[inline]
fn ycbcr(r: i32, g: i32, b: i32) -> (u8, u8, u8) {
    const ROUNDING: i32 = (1 << 15) - 1;
    const BIAS: i32 = (128 << 16) + ROUNDING;
    let y = (19_595 * r + 38_469 * g + 7_471 * b + ROUNDING) >> 16;
    let cb = (-11_059 * r - 21_709 * g + 32_768 * b + BIAS) >> 16;
    let cr = (32_768 * r - 27_439 * g - 5_329 * b + BIAS) >> 16;
    (y as u8, cb as u8, cr as u8)
}

/// Quantisation steps in natural order, with reciprocals for divisions without a divide
/// instruction.
struct Quantiser {
    steps: [u32; 64],
    /// `ceil(2^21 / (2 q))`: exact for the coefficients of 8-bit samples.
    reciprocals_21: [u32; 64],
    /// `ceil(2^32 / (2 q))`: exact for any coefficient.
    reciprocals_32: [u64; 64],
}

/// Largest `|c / 8|` for which [`Quantiser::reciprocals_21`] divides exactly; the DCT of
/// 8-bit samples stays below 1030.
const FAST_QUANTISATION_MAX: i32 = 1100;

impl Quantiser {
    fn new(table: &[u8; 64]) -> Self {
        let steps = table.map(|q| u32::from(q.max(1)));
        Self {
            steps,
            reciprocals_21: steps.map(|q| (1u32 << 21).div_ceil(2 * q)),
            reciprocals_32: steps.map(|q| (1u64 << 32).div_ceil(2 * u64::from(q))),
        }
    }

    /// The DCT outputs (scaled by 8) divided by their steps and rounded half away from zero,
    /// in natural order, as the `image` encoder computes them (`((c / 8) as f32 / q).round()`:
    /// the quotient of two small integers, which `f32` rounds to the right side of every
    /// half, so the exact integer rounding agrees; tested for every `|c / 8| <= 2^15`).
    #[inline]
    fn quantise(&self, coefficients: &mut [i32; 64]) {
        let mut widest = 0;
        for c in coefficients.iter_mut() {
            *c /= 8;
            widest = widest.max(c.abs());
        }
        if widest <= FAST_QUANTISATION_MAX {
            for ((c, &q), &m) in coefficients
                .iter_mut()
                .zip(&self.steps)
                .zip(&self.reciprocals_21)
            {
                let magnitude = ((2 * c.unsigned_abs() + q) * m) >> 21;
                let magnitude = magnitude as i32;
                *c = if *c < 0 { -magnitude } else { magnitude };
            }
        } else {
            for ((c, &q), &m) in coefficients
                .iter_mut()
                .zip(&self.steps)
                .zip(&self.reciprocals_32)
            {
                *c = divide_rounded(*c, q, m);
            }
        }
    }
}

impl Quantiser {
    /// The quantised DC coefficient of a block whose DCT output (scaled by 8) is `dc`.
    #[inline]
    fn dc(&self, dc: i32) -> i32 {
        divide_rounded(dc / 8, self.steps[0], self.reciprocals_32[0])
    }
}

/// `a / q` rounded half away from zero, with `reciprocal = ceil(2^32 / (2 q))`: exact while
/// `(2 |a| + q) * 2 q < 2^32`.
#[inline]
fn divide_rounded(a: i32, q: u32, reciprocal: u64) -> i32 {
    let n = 2 * u64::from(a.unsigned_abs()) + u64::from(q);
    let magnitude = ((n * reciprocal) >> 32) as i32;
    if a < 0 {
        -magnitude
    } else {
        magnitude
    }
}

const CONST_BITS: i32 = 13;
const PASS1_BITS: i32 = 2;
const FIX_0_298631336: i32 = 2446;
const FIX_0_390180644: i32 = 3196;
const FIX_0_541196100: i32 = 4433;
const FIX_0_765366865: i32 = 6270;
const FIX_0_899976223: i32 = 7373;
const FIX_1_175875602: i32 = 9633;
const FIX_1_501321110: i32 = 12_299;
const FIX_1_847759065: i32 = 15_137;
const FIX_1_961570560: i32 = 16_069;
const FIX_2_053119869: i32 = 16_819;
const FIX_2_562915447: i32 = 20_995;
const FIX_3_072711026: i32 = 25_172;

/// libjpeg's integer forward DCT (`jfdctint.c`) with the level shift, rows first; outputs
/// in natural order, scaled by 8.
#[inline]
fn fdct(samples: &[u8; 64], out: &mut [i32; 64]) {
    for (row, samples) in out.chunks_exact_mut(8).zip(samples.chunks_exact(8)) {
        let s = |x: usize| i32::from(samples[x]);
        let (t0, t1, t2, t3) = (s(0) + s(7), s(1) + s(6), s(2) + s(5), s(3) + s(4));
        let (t10, t12, t11, t13) = (t0 + t3, t0 - t3, t1 + t2, t1 - t2);
        let (t0, t1, t2, t3) = (s(0) - s(7), s(1) - s(6), s(2) - s(5), s(3) - s(4));
        row[0] = (t10 + t11 - 8 * 128) << PASS1_BITS;
        row[4] = (t10 - t11) << PASS1_BITS;
        let z1 = (t12 + t13) * FIX_0_541196100 + (1 << (CONST_BITS - PASS1_BITS - 1));
        row[2] = (z1 + t12 * FIX_0_765366865) >> (CONST_BITS - PASS1_BITS);
        row[6] = (z1 - t13 * FIX_1_847759065) >> (CONST_BITS - PASS1_BITS);
        let (t0, t1, t2, t3) = odd_part(t0, t1, t2, t3);
        row[1] = t0 >> (CONST_BITS - PASS1_BITS);
        row[3] = t1 >> (CONST_BITS - PASS1_BITS);
        row[5] = t2 >> (CONST_BITS - PASS1_BITS);
        row[7] = t3 >> (CONST_BITS - PASS1_BITS);
    }
    for x in 0..8 {
        let c = |y: usize| out[y * 8 + x];
        let (t0, t1, t2, t3) = (c(0) + c(7), c(1) + c(6), c(2) + c(5), c(3) + c(4));
        let t10 = t0 + t3 + (1 << (PASS1_BITS - 1));
        let (t12, t11, t13) = (t0 - t3, t1 + t2, t1 - t2);
        let (t0, t1, t2, t3) = (c(0) - c(7), c(1) - c(6), c(2) - c(5), c(3) - c(4));
        out[x] = (t10 + t11) >> PASS1_BITS;
        out[x + 32] = (t10 - t11) >> PASS1_BITS;
        let z1 = (t12 + t13) * FIX_0_541196100 + (1 << (CONST_BITS + PASS1_BITS - 1));
        out[x + 16] = (z1 + t12 * FIX_0_765366865) >> (CONST_BITS + PASS1_BITS);
        out[x + 48] = (z1 - t13 * FIX_1_847759065) >> (CONST_BITS + PASS1_BITS);
        let (t0, t1, t2, t3) = odd_part(t0, t1, t2, t3);
        out[x + 8] = t0 >> (CONST_BITS + PASS1_BITS);
        out[x + 24] = t1 >> (CONST_BITS + PASS1_BITS);
        out[x + 40] = t2 >> (CONST_BITS + PASS1_BITS);
        out[x + 56] = t3 >> (CONST_BITS + PASS1_BITS);
    }
}

/// The odd part of one 8-point pass, before the final shift. Both passes round with the
/// row pass's term here, as the `image` crate's translation does.
#[inline]
fn odd_part(t0: i32, t1: i32, t2: i32, t3: i32) -> (i32, i32, i32, i32) {
    let (t12, t13) = (t0 + t2, t1 + t3);
    let z1 = (t12 + t13) * FIX_1_175875602 + (1 << (CONST_BITS - PASS1_BITS - 1));
    let t12 = t12 * -FIX_0_390180644 + z1;
    let t13 = t13 * -FIX_1_961570560 + z1;
    let z1 = (t0 + t3) * -FIX_0_899976223;
    let t0 = t0 * FIX_1_501321110 + z1 + t12;
    let t3 = t3 * FIX_0_298631336 + z1 + t13;
    let z1 = (t1 + t2) * -FIX_2_562915447;
    let t1 = t1 * FIX_3_072711026 + z1 + t13;
    let t2 = t2 * FIX_2_053119869 + z1 + t12;
    (t0, t1, t2, t3)
}

/// The DC coefficient of a block whose 64 samples all equal `sample` (scaled by 8 as
/// [`fdct`]'s outputs): the only non-zero coefficient of such a block.
#[inline]
fn flat_dc_of(sample: u8) -> i32 {
    64 * i32::from(sample) - 8 * 8 * 128
}

/// Entropy-coded bits, with a zero byte stuffed after each 0xFF.
struct BitWriter {
    out: Vec<u8>,
    /// The last bits written, the pending ones (fewer than 8) lowest.
    accumulator: u64,
    /// Bits written but not yet in `out`.
    bit_count: u32,
}

impl BitWriter {
    fn new(out: Vec<u8>) -> Self {
        Self {
            out,
            accumulator: 0,
            bit_count: 0,
        }
    }

    /// Appends the low `size` (0..=32) bits of `bits`, whose higher bits are zero.
    #[inline]
    fn write_bits(&mut self, bits: u32, size: u32) {
        self.accumulator = (self.accumulator << size) | u64::from(bits);
        self.bit_count += size;
        while self.bit_count >= 8 {
            self.bit_count -= 8;
            let byte = (self.accumulator >> self.bit_count) as u8;
            self.out.push(byte);
            if byte == 0xFF {
                self.out.push(0);
            }
        }
    }

    /// Appends the Huffman code of `symbol`, then the low `extra_size` bits of `extra`.
    #[inline]
    fn symbol(
        &mut self,
        symbol: u8,
        lut: &HuffmanLut,
        extra: u16,
        extra_size: u8,
    ) -> Result<(), HttpError> {
        let (size, code) = lut[usize::from(symbol)];
        if size > 16 {
            return Err(HttpError::Encode(format!(
                "JPEG symbol {symbol:#04x} has no Huffman code"
            )));
        }
        let extra_size = u32::from(extra_size);
        self.write_bits(
            (u32::from(code) << extra_size) | u32::from(extra),
            u32::from(size) + extra_size,
        );
        Ok(())
    }

    /// Writes a quantised block whose AC coefficients are all zero; returns its DC value.
    #[inline]
    fn write_dc_only(
        &mut self,
        dc: i32,
        previous_dc: i32,
        dc_lut: &HuffmanLut,
        ac_lut: &HuffmanLut,
    ) -> Result<i32, HttpError> {
        let (size, value) = coefficient_bits(dc - previous_dc);
        self.symbol(size, dc_lut, value, size)?;
        self.symbol(0x00, ac_lut, 0, 0)?;
        Ok(dc)
    }

    /// Writes one quantised block (natural order); returns its DC value (the next block's
    /// prediction).
    fn write_block(
        &mut self,
        block: &[i32; 64],
        previous_dc: i32,
        dc_lut: &HuffmanLut,
        ac_lut: &HuffmanLut,
    ) -> Result<i32, HttpError> {
        let (size, value) = coefficient_bits(block[0] - previous_dc);
        self.symbol(size, dc_lut, value, size)?;
        // Bit i is set when the i-th coefficient in zig-zag order is non-zero, so that runs
        // of zeros are skipped at once.
        let mut non_zero = UNZIGZAG
            .iter()
            .enumerate()
            .skip(1)
            .fold(0u64, |m, (i, &k)| {
                m | (u64::from(block[usize::from(k)] != 0) << i)
            });
        let mut next = 1u32;
        while non_zero != 0 {
            let i = non_zero.trailing_zeros();
            non_zero &= non_zero - 1;
            let mut zero_run = i - next;
            while zero_run > 15 {
                self.symbol(0xF0, ac_lut, 0, 0)?;
                zero_run -= 16;
            }
            let (size, value) = coefficient_bits(block[usize::from(UNZIGZAG[i as usize])]);
            self.symbol(((zero_run as u8) << 4) | size, ac_lut, value, size)?;
            next = i + 1;
        }
        if block[63] == 0 {
            self.symbol(0x00, ac_lut, 0, 0)?;
        }
        Ok(block[0])
    }
}

/// A coefficient's size category and its extra bits (one's complement for negatives).
#[inline]
fn coefficient_bits(coefficient: i32) -> (u8, u16) {
    let magnitude = coefficient.unsigned_abs() as u16;
    let size = (16 - magnitude.leading_zeros()) as u8;
    let mask = ((1u32 << size) - 1) as u16;
    let value = if coefficient < 0 {
        (coefficient - 1) as u16 & mask
    } else {
        coefficient as u16 & mask
    };
    (size, value)
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::codecs::jpeg::JpegEncoder;
    use image::{ExtendedColorType, ImageEncoder};
    use proptest::prelude::*;

    fn by_image_crate(rgb: &[u8], w: u32, h: u32, quality: u8) -> Vec<u8> {
        let mut bytes = Vec::new();
        JpegEncoder::new_with_quality(&mut bytes, quality)
            .write_image(rgb, w, h, ExtendedColorType::Rgb8)
            .unwrap();
        bytes
    }

    /// A frame-like image: flat areas, gradients, edges and noise.
    fn scene(w: u32, h: u32, seed: u32) -> Vec<u8> {
        let mut state = seed.wrapping_mul(2_654_435_761).wrapping_add(1);
        let mut noise = move || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            state
        };
        let mut out = Vec::with_capacity((w * h * 3) as usize);
        for v in 0..h {
            for u in 0..w {
                let n = (noise() % 24) as u8;
                let px = if v < h / 3 {
                    [200, 190, 170]
                } else if u < w / 2 {
                    [(u * 255 / w) as u8, (v * 255 / h) as u8, 40]
                } else if (u / 7 + v / 5) % 2 == 0 {
                    [20 + n, 30, 250 - n]
                } else {
                    [255, 255 - n, 0]
                };
                out.extend_from_slice(&px);
            }
        }
        out
    }

    #[test]
    fn frames_encode_as_the_image_crate_encodes_them() {
        for (w, h) in [(640, 480), (160, 120), (1, 1), (9, 17), (33, 8)] {
            let rgb = scene(w, h, w + h);
            for quality in [1, 10, 49, 50, 75, 90, 95, 100] {
                let ours = encode_rgb_jpeg(&rgb, w, h, quality, false).unwrap();
                assert!(
                    ours == by_image_crate(&rgb, w, h, quality),
                    "{w}x{h} at quality {quality}"
                );
            }
        }
    }

    #[test]
    fn swapping_red_and_blue_matches_encoding_the_swapped_buffer() {
        let (w, h) = (37, 21);
        let rgb = scene(w, h, 3);
        let mut bgr = rgb.clone();
        for p in bgr.chunks_exact_mut(3) {
            p.swap(0, 2);
        }
        assert_eq!(
            encode_rgb_jpeg(&rgb, w, h, 90, true).unwrap(),
            by_image_crate(&bgr, w, h, 90)
        );
    }

    #[test]
    fn extreme_images_encode_as_the_image_crate_encodes_them() {
        let (w, h) = (24, 16);
        let checker: Vec<u8> = (0..w * h)
            .flat_map(|i| {
                let on = (i % w + i / w) % 2 == 0;
                [if on { 255 } else { 0 }; 3]
            })
            .collect();
        for rgb in [
            vec![0u8; (w * h * 3) as usize],
            vec![255; (w * h * 3) as usize],
            checker,
        ] {
            for quality in [1, 100] {
                assert_eq!(
                    encode_rgb_jpeg(&rgb, w, h, quality, false).unwrap(),
                    by_image_crate(&rgb, w, h, quality)
                );
            }
        }
    }

    #[test]
    fn integer_quantisation_rounds_as_the_f32_division_does() {
        for q in 1..=255u8 {
            let quantiser = Quantiser::new(&[q; 64]);
            let by_f32 = |a: i32| (a as f32 / f32::from(q)).round() as i32;
            for a in -(1 << 15)..=(1 << 15) {
                let (step, reciprocal) = (quantiser.steps[0], quantiser.reciprocals_32[0]);
                assert_eq!(divide_rounded(a, step, reciprocal), by_f32(a), "{a} / {q}");
            }
            for a in -FAST_QUANTISATION_MAX..=FAST_QUANTISATION_MAX {
                let mut block = [a * 8 + a.signum() * (a.abs() % 8); 64];
                quantiser.quantise(&mut block);
                assert_eq!(block[0], by_f32(a), "{a} / {q}");
            }
            let mut wide = [0; 64];
            wide[0] = 8 * (FAST_QUANTISATION_MAX + 1);
            wide[1] = -8 * (1 << 15);
            quantiser.quantise(&mut wide);
            assert_eq!(
                wide[..2],
                [by_f32(FAST_QUANTISATION_MAX + 1), by_f32(-(1 << 15))]
            );
        }
    }

    #[test]
    fn flat_blocks_take_the_dct_they_would_get() {
        for sample in 0..=255u8 {
            let block = [sample; 64];
            let mut dct = [0; 64];
            fdct(&block, &mut dct);
            let mut expected = [0; 64];
            expected[0] = flat_dc_of(sample);
            assert_eq!(dct, expected, "{sample}");
        }
    }

    #[test]
    fn bad_sizes_are_errors() {
        assert!(encode_rgb_jpeg(&[], 0, 4, 90, false).is_err());
        assert!(encode_rgb_jpeg(&[0; 11], 2, 2, 90, false).is_err());
        assert!(encode_rgb_jpeg(&[0; 3], 70_000, 1, 90, false).is_err());
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn random_images_encode_as_the_image_crate_encodes_them(
            (w, h, rgb) in (1u32..40, 1u32..40).prop_flat_map(|(w, h)| {
                (Just(w), Just(h), proptest::collection::vec(any::<u8>(), (w * h * 3) as usize))
            }),
            quality in 1u8..=100,
        ) {
            prop_assert_eq!(
                encode_rgb_jpeg(&rgb, w, h, quality, false).unwrap(),
                by_image_crate(&rgb, w, h, quality)
            );
        }
    }
}
