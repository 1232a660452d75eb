//! Sensor images as plain row-major buffers.

use thiserror::Error;

/// Errors from building images out of raw buffers.
#[derive(Debug, Error, PartialEq)]
pub enum ImageError {
    /// The buffer does not hold `width * height * channels` values.
    #[error("image buffer holds {actual} values, {width}x{height}x{channels} needs {expected}")]
    WrongLength {
        /// Width, pixels.
        width: u32,
        /// Height, pixels.
        height: u32,
        /// Values per pixel.
        channels: u32,
        /// Values needed.
        expected: usize,
        /// Values given.
        actual: usize,
    },
}

fn check_len(width: u32, height: u32, channels: u32, actual: usize) -> Result<(), ImageError> {
    let expected = width as usize * height as usize * channels as usize;
    if expected == actual {
        Ok(())
    } else {
        Err(ImageError::WrongLength {
            width,
            height,
            channels,
            expected,
            actual,
        })
    }
}

/// An 8-bit RGB image, row-major, 3 bytes per pixel.
#[derive(Debug, Clone, PartialEq)]
pub struct RgbImage {
    width_px: u32,
    height_px: u32,
    data: Vec<u8>,
}

impl RgbImage {
    /// A black image.
    pub fn new(width_px: u32, height_px: u32) -> Self {
        Self {
            width_px,
            height_px,
            data: vec![0; width_px as usize * height_px as usize * 3],
        }
    }

    /// Wraps a buffer of `width * height * 3` bytes.
    pub fn from_raw(width_px: u32, height_px: u32, data: Vec<u8>) -> Result<Self, ImageError> {
        check_len(width_px, height_px, 3, data.len())?;
        Ok(Self {
            width_px,
            height_px,
            data,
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

    /// The raw bytes, row-major RGB.
    pub fn as_raw(&self) -> &[u8] {
        &self.data
    }

    /// The raw bytes, mutable.
    pub fn as_raw_mut(&mut self) -> &mut [u8] {
        &mut self.data
    }

    /// Consumes the image, returning its bytes.
    pub fn into_raw(self) -> Vec<u8> {
        self.data
    }

    /// The colour at `(u, v)`, or `None` outside the image.
    pub fn get(&self, u: u32, v: u32) -> Option<[u8; 3]> {
        if u >= self.width_px || v >= self.height_px {
            return None;
        }
        let i = (v as usize * self.width_px as usize + u as usize) * 3;
        Some([self.data[i], self.data[i + 1], self.data[i + 2]])
    }
}

/// A z-depth image in metres (distance along the optical axis), row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthImage {
    width_px: u32,
    height_px: u32,
    data_m: Vec<f32>,
}

impl DepthImage {
    /// An image filled with `value_m`.
    pub fn filled(width_px: u32, height_px: u32, value_m: f32) -> Self {
        Self {
            width_px,
            height_px,
            data_m: vec![value_m; width_px as usize * height_px as usize],
        }
    }

    /// Wraps a buffer of `width * height` depths in metres.
    pub fn from_raw(width_px: u32, height_px: u32, data_m: Vec<f32>) -> Result<Self, ImageError> {
        check_len(width_px, height_px, 1, data_m.len())?;
        Ok(Self {
            width_px,
            height_px,
            data_m,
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

    /// Depths in metres, row-major.
    pub fn as_raw_m(&self) -> &[f32] {
        &self.data_m
    }

    /// Depths in metres, mutable.
    pub fn as_raw_m_mut(&mut self) -> &mut [f32] {
        &mut self.data_m
    }

    /// The depth at `(u, v)` in metres, or `None` outside the image.
    pub fn get_m(&self, u: u32, v: u32) -> Option<f32> {
        if u >= self.width_px || v >= self.height_px {
            return None;
        }
        Some(self.data_m[v as usize * self.width_px as usize + u as usize])
    }
}
