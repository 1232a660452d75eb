//! Order-independent random streams: one ChaCha8 stream per (seed, frame, operation, key).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The operations that draw noise, as stream tags.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    /// Detection of one object for one phrase.
    Detect,
    /// Hallucinated boxes of one call.
    Hallucinate,
    /// Region verification.
    Verify,
    /// Candidate description.
    Describe,
    /// Direct judgment.
    Judge,
    /// Room labelling.
    Room,
    /// Image-text score.
    ImageText,
    /// Segmentation of one box.
    Segment,
    /// Room guess of a description.
    DescribeRoom,
    /// An object's lasting appearance to the model (frame-independent).
    ObjectBelief,
}

fn splitmix64(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

/// A stable 64-bit hash of a text (FNV-1a), for keys such as phrases.
pub fn text_key(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The random stream of one noisy decision. The same arguments always give the same stream.
pub fn stream(seed: u64, frame_id: u64, op: Stream, key_a: u64, key_b: u64) -> ChaCha8Rng {
    let mut h = splitmix64(seed);
    for part in [frame_id, op as u64 + 1, key_a, key_b] {
        h = splitmix64(h ^ part);
    }
    ChaCha8Rng::seed_from_u64(h)
}

/// A standard normal sample (Box-Muller).
pub fn gaussian(rng: &mut impl Rng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(f64::MIN_POSITIVE);
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// Whether an event of probability `p` happens.
pub fn chance(rng: &mut impl Rng, p: f64) -> bool {
    rng.random::<f64>() < p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: u64 = stream(1, 2, Stream::Detect, 3, 4).random();
        let b: u64 = stream(1, 2, Stream::Detect, 3, 4).random();
        let c: u64 = stream(1, 2, Stream::Verify, 3, 4).random();
        let d: u64 = stream(1, 3, Stream::Detect, 3, 4).random();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_ne!(a, d);
        assert_ne!(text_key("chair"), text_key("chairs"));
    }

    #[test]
    fn gaussian_has_unit_moments() {
        let mut rng = stream(9, 0, Stream::Room, 0, 0);
        let n = 20_000;
        let xs: Vec<f64> = (0..n).map(|_| gaussian(&mut rng)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.03, "mean {mean}");
        assert!((var - 1.0).abs() < 0.05, "var {var}");
    }
}
