//! Binary image masks, serialised as run lengths.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::types::PixelBox;

/// A binary mask over an image, row-major, one `bool` per pixel.
///
/// Serialised as `{"width_px", "height_px", "runs"}` where `runs` are alternating run lengths
/// of `false` and `true` pixels in row-major order, starting with `false` (the first run may be
/// 0). A 640x480 mask of one blob is a few dozen numbers rather than 307 200 booleans.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BinaryMask {
    width_px: u32,
    height_px: u32,
    bits: Vec<bool>,
}

impl BinaryMask {
    /// An empty (all `false`) mask.
    pub fn new(width_px: u32, height_px: u32) -> Self {
        Self {
            width_px,
            height_px,
            bits: vec![false; width_px as usize * height_px as usize],
        }
    }

    /// A mask whose pixel `(u, v)` is `inside(u, v)`.
    pub fn from_fn(
        width_px: u32,
        height_px: u32,
        mut inside: impl FnMut(u32, u32) -> bool,
    ) -> Self {
        let mut bits = Vec::with_capacity(width_px as usize * height_px as usize);
        for v in 0..height_px {
            for u in 0..width_px {
                bits.push(inside(u, v));
            }
        }
        Self {
            width_px,
            height_px,
            bits,
        }
    }

    /// Wraps `width * height` booleans, or `None` if the length does not match.
    pub fn from_bits(width_px: u32, height_px: u32, bits: Vec<bool>) -> Option<Self> {
        (bits.len() == width_px as usize * height_px as usize).then_some(Self {
            width_px,
            height_px,
            bits,
        })
    }

    /// The mask filling a box (clipped to the image).
    pub fn from_box(width_px: u32, height_px: u32, box_px: &PixelBox) -> Self {
        let b = box_px.clipped(width_px, height_px);
        Self::from_fn(width_px, height_px, |u, v| {
            let (cu, cv) = (u as f32 + 0.5, v as f32 + 0.5);
            cu >= b.u_min_px && cu < b.u_max_px && cv >= b.v_min_px && cv < b.v_max_px
        })
    }

    /// Width, pixels.
    pub fn width_px(&self) -> u32 {
        self.width_px
    }

    /// Height, pixels.
    pub fn height_px(&self) -> u32 {
        self.height_px
    }

    /// Whether pixel `(u, v)` is set; `false` outside the image.
    pub fn get(&self, u: u32, v: u32) -> bool {
        if u >= self.width_px || v >= self.height_px {
            return false;
        }
        self.bits
            .get(v as usize * self.width_px as usize + u as usize)
            .copied()
            .unwrap_or(false)
    }

    /// Sets pixel `(u, v)`; ignored outside the image.
    pub fn set(&mut self, u: u32, v: u32, value: bool) {
        if u >= self.width_px || v >= self.height_px {
            return;
        }
        let i = v as usize * self.width_px as usize + u as usize;
        if let Some(bit) = self.bits.get_mut(i) {
            *bit = value;
        }
    }

    /// The pixels, row-major.
    pub fn bits(&self) -> &[bool] {
        &self.bits
    }

    /// Number of set pixels.
    pub fn area_px(&self) -> usize {
        self.bits.iter().filter(|b| **b).count()
    }

    /// Whether no pixel is set.
    pub fn is_empty(&self) -> bool {
        !self.bits.iter().any(|b| *b)
    }

    /// The tightest box around the set pixels, or `None` for an empty mask.
    pub fn bounding_box(&self) -> Option<PixelBox> {
        let w = self.width_px.max(1) as usize;
        let mut bounds: Option<(usize, usize, usize, usize)> = None;
        for (i, _) in self.bits.iter().enumerate().filter(|(_, b)| **b) {
            let (u, v) = (i % w, i / w);
            bounds = Some(match bounds {
                None => (u, v, u, v),
                Some((u0, v0, u1, v1)) => (u0.min(u), v0.min(v), u1.max(u), v1.max(v)),
            });
        }
        bounds.map(|(u0, v0, u1, v1)| {
            PixelBox::new(u0 as f32, v0 as f32, (u1 + 1) as f32, (v1 + 1) as f32)
        })
    }

    /// Intersection over union with another mask of the same size (0 if sizes differ or both
    /// are empty).
    pub fn iou(&self, other: &BinaryMask) -> f32 {
        if self.width_px != other.width_px || self.height_px != other.height_px {
            return 0.0;
        }
        let (mut inter, mut union) = (0usize, 0usize);
        for (a, b) in self.bits.iter().zip(&other.bits) {
            inter += usize::from(*a && *b);
            union += usize::from(*a || *b);
        }
        if union == 0 {
            0.0
        } else {
            inter as f32 / union as f32
        }
    }

    /// Alternating run lengths of `false` and `true`, starting with `false`.
    pub fn to_runs(&self) -> Vec<u32> {
        let mut runs = Vec::new();
        let mut current = false;
        let mut count = 0u32;
        for &bit in &self.bits {
            if bit == current {
                count += 1;
            } else {
                runs.push(count);
                current = bit;
                count = 1;
            }
        }
        runs.push(count);
        runs
    }

    /// Rebuilds a mask from run lengths; `None` if they do not add up to `width * height`.
    pub fn from_runs(width_px: u32, height_px: u32, runs: &[u32]) -> Option<Self> {
        let total = width_px as usize * height_px as usize;
        let mut bits = Vec::with_capacity(total);
        let mut value = false;
        for &run in runs {
            if bits.len() + run as usize > total {
                return None;
            }
            bits.extend(std::iter::repeat_n(value, run as usize));
            value = !value;
        }
        Self::from_bits(width_px, height_px, bits)
    }
}

#[derive(Serialize, Deserialize)]
struct MaskWire {
    width_px: u32,
    height_px: u32,
    runs: Vec<u32>,
}

impl Serialize for BinaryMask {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        MaskWire {
            width_px: self.width_px,
            height_px: self.height_px,
            runs: self.to_runs(),
        }
        .serialize(serializer)
    }
}

impl<'de> Deserialize<'de> for BinaryMask {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let wire = MaskWire::deserialize(deserializer)?;
        BinaryMask::from_runs(wire.width_px, wire.height_px, &wire.runs).ok_or_else(|| {
            serde::de::Error::custom(format!(
                "mask runs do not add up to {}x{} pixels",
                wire.width_px, wire.height_px
            ))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn blob() -> BinaryMask {
        BinaryMask::from_fn(8, 6, |u, v| (2..5).contains(&u) && (1..4).contains(&v))
    }

    #[test]
    fn runs_round_trip_and_json() {
        let m = blob();
        assert_eq!(m.area_px(), 9);
        let back = BinaryMask::from_runs(8, 6, &m.to_runs()).unwrap();
        assert_eq!(back, m);
        let json = serde_json::to_string(&m).unwrap();
        let parsed: BinaryMask = serde_json::from_str(&json).unwrap();
        assert_eq!(parsed, m);
        let first_set = BinaryMask::from_fn(2, 1, |u, _| u == 0);
        assert_eq!(first_set.to_runs(), vec![0, 1, 1]);
    }

    #[test]
    fn bad_runs_are_rejected() {
        assert!(BinaryMask::from_runs(2, 2, &[5]).is_none());
        assert!(BinaryMask::from_runs(2, 2, &[1, 1]).is_none());
        assert!(
            serde_json::from_str::<BinaryMask>(r#"{"width_px":2,"height_px":2,"runs":[9]}"#)
                .is_err()
        );
    }

    #[test]
    fn bounding_box_and_iou() {
        let m = blob();
        assert_eq!(m.bounding_box(), Some(PixelBox::new(2.0, 1.0, 5.0, 4.0)));
        assert_eq!(BinaryMask::new(3, 3).bounding_box(), None);
        assert_eq!(m.iou(&m), 1.0);
        let boxed = BinaryMask::from_box(8, 6, &PixelBox::new(2.0, 1.0, 5.0, 4.0));
        assert_eq!(boxed, m);
        assert_eq!(m.iou(&BinaryMask::new(8, 5)), 0.0);
    }

    #[test]
    fn out_of_range_access_is_safe() {
        let mut m = BinaryMask::new(2, 2);
        m.set(5, 5, true);
        assert!(!m.get(5, 5));
        assert!(m.is_empty());
    }
}
