//! The per-pixel instance-id image: which object each pixel shows.

use sain_types::ImageError;

use crate::house::ObjectId;

/// Per-pixel instance ids, row-major: `0` is no object (wall, floor, ceiling, nothing), any
/// other value is the [`ObjectId`] of the object seen there.
///
/// Ground truth: for the world and the built-in perception backend only, never for the agent.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InstanceImage {
    width_px: u32,
    height_px: u32,
    ids: Vec<u32>,
}

impl InstanceImage {
    /// An image with every pixel set to `0` (no object).
    pub fn new(width_px: u32, height_px: u32) -> Self {
        Self {
            width_px,
            height_px,
            ids: vec![0; width_px as usize * height_px as usize],
        }
    }

    /// Wraps a buffer of `width * height` ids.
    pub fn from_raw(width_px: u32, height_px: u32, ids: Vec<u32>) -> Result<Self, ImageError> {
        let expected = width_px as usize * height_px as usize;
        if ids.len() != expected {
            return Err(ImageError::WrongLength {
                width: width_px,
                height: height_px,
                channels: 1,
                expected,
                actual: ids.len(),
            });
        }
        Ok(Self {
            width_px,
            height_px,
            ids,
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

    /// The raw ids, row-major.
    pub fn as_raw(&self) -> &[u32] {
        &self.ids
    }

    /// The raw ids, mutable.
    pub fn as_raw_mut(&mut self) -> &mut [u32] {
        &mut self.ids
    }

    /// The raw id at `(u, v)` (`0` = no object), or `None` outside the image.
    pub fn get(&self, u: u32, v: u32) -> Option<u32> {
        if u >= self.width_px || v >= self.height_px {
            return None;
        }
        self.ids
            .get(v as usize * self.width_px as usize + u as usize)
            .copied()
    }

    /// The object seen at `(u, v)`, or `None` for no object or outside the image.
    pub fn object_at(&self, u: u32, v: u32) -> Option<ObjectId> {
        self.get(u, v).filter(|&id| id != 0).map(ObjectId)
    }

    /// Number of pixels showing `id`.
    pub fn count_of(&self, id: ObjectId) -> usize {
        self.ids.iter().filter(|&&x| x == id.0).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accessors_and_bounds() {
        let mut img = InstanceImage::new(3, 2);
        img.as_raw_mut()[4] = 7; // (1, 1)
        assert_eq!(img.get(1, 1), Some(7));
        assert_eq!(img.object_at(1, 1), Some(ObjectId(7)));
        assert_eq!(img.object_at(0, 0), None);
        assert_eq!(img.get(3, 0), None);
        assert_eq!(img.count_of(ObjectId(7)), 1);
        assert!(InstanceImage::from_raw(3, 2, vec![0; 5]).is_err());
        assert!(InstanceImage::from_raw(3, 2, vec![0; 6]).is_ok());
    }
}
