//! Saving sensor images and pictures as PNG files.

use std::path::Path;

use anyhow::{Context, Result};
use sain_types::{DepthImage, RgbImage};

/// Saves an RGB image as PNG.
pub fn save_rgb(path: &Path, image: &RgbImage) -> Result<()> {
    let buf =
        image::RgbImage::from_raw(image.width_px(), image.height_px(), image.as_raw().to_vec())
            .context("RGB buffer has the wrong size")?;
    buf.save(path)
        .with_context(|| format!("cannot write {}", path.display()))
}

/// Saves a depth image as a 16-bit PNG in millimetres (the usual RGB-D convention, read by
/// OpenCV with `IMREAD_UNCHANGED`), and a colour preview beside it.
pub fn save_depth(
    path_mm: &Path,
    preview: &Path,
    depth: &DepthImage,
    max_depth_m: f64,
) -> Result<()> {
    let mm: Vec<u16> = depth
        .as_raw_m()
        .iter()
        .map(|d| (f64::from(*d) * 1000.0).round().clamp(0.0, 65535.0) as u16)
        .collect();
    let buf = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_raw(
        depth.width_px(),
        depth.height_px(),
        mm,
    )
    .context("depth buffer has the wrong size")?;
    buf.save(path_mm)
        .with_context(|| format!("cannot write {}", path_mm.display()))?;
    let mut rgb = Vec::with_capacity(depth.as_raw_m().len() * 3);
    for d in depth.as_raw_m() {
        let t = (f64::from(*d) / max_depth_m).clamp(0.0, 1.0);
        rgb.extend_from_slice(&sain_draw::colour::depth_ramp(t));
    }
    save_rgb(
        preview,
        &RgbImage::from_raw(depth.width_px(), depth.height_px(), rgb)?,
    )
}

/// Saves an instance-id image with one distinct colour per id (0 = black).
pub fn save_instances(path: &Path, width_px: u32, height_px: u32, ids: &[u32]) -> Result<()> {
    let mut rgb = Vec::with_capacity(ids.len() * 3);
    for id in ids {
        rgb.extend_from_slice(&id_colour(*id));
    }
    save_rgb(path, &RgbImage::from_raw(width_px, height_px, rgb)?)
}

/// A stable, well-spread colour for an instance id (0, no instance, is black).
pub fn id_colour(id: u32) -> [u8; 3] {
    if id == 0 {
        [0, 0, 0]
    } else {
        sain_draw::colour::id_colour(id)
    }
}
