//! The on-disk frame export read by `sain maps` and written by `sain frames`.
//!
//! One folder, per frame `NNNNNN` (six digits, the frame's index in the folder):
//! - `NNNNNN_depth.npy`: z-depth in metres, float32 little-endian, shape `(H, W)`, C order
//!   (`numpy.load` reads it directly);
//! - `NNNNNN_rgb.png`: 8-bit RGB;
//! - `NNNNNN.json`: [`FrameMeta`]: the camera pose `odom_from_camera` (4x4, row-major,
//!   OpenCV camera axes), the base pose `(x_m, y_m, yaw_rad)` in the odometry frame, the
//!   intrinsics, the depth range, and optional detections (mask PNGs with a category).

use std::fs;
use std::path::{Path, PathBuf};

use glam::{DAffine3, DMat4};
use sain_types::{CameraIntrinsics, DepthImage, Observation, RgbImage};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::store::bounded_file::{read_bounded_text, BoundedReadError};
use crate::tools::npy::{self, f32_bytes, NpyError};

/// The largest frame metadata file (pose and intrinsics JSON) read, bytes.
pub const MAX_FRAME_META_BYTES: u64 = 1 << 20;

/// Errors of frames folders; each names the file or folder at fault.
#[derive(Debug, Error)]
pub enum FramesFolderError {
    /// A file or folder could not be created, listed or written (`context` says which).
    #[error("{context}: {source}")]
    Io {
        /// What was being done, e.g. `writing out/000001.json`.
        context: String,
        /// The cause.
        source: std::io::Error,
    },
    /// A PNG could not be read or written.
    #[error("{context}: {source}")]
    Png {
        /// What was being done, e.g. `reading out/000001_rgb.png`.
        context: String,
        /// The cause.
        source: image::ImageError,
    },
    /// A frame's JSON record is not valid.
    #[error("{context}: {source}")]
    Json {
        /// What was being done, e.g. `parsing out/000001.json`.
        context: String,
        /// The cause.
        source: serde_json::Error,
    },
    /// A frame's JSON record could not be serialised.
    #[error(transparent)]
    Serialize(serde_json::Error),
    /// An image's pixels do not fit its size.
    #[error("{context}: {source}")]
    Pixels {
        /// The file.
        context: String,
        /// The cause.
        source: sain_types::ImageError,
    },
    /// A frame's files disagree, or hold what a frame cannot.
    #[error("{0}")]
    Invalid(String),
    /// An error in a named file.
    #[error("{context}: {source}")]
    InFile {
        /// `in <file>`.
        context: String,
        /// The cause.
        source: Box<FramesFolderError>,
    },
    /// A depth `.npy` could not be read or written.
    #[error(transparent)]
    Npy(#[from] NpyError),
    /// A JSON record could not be read.
    #[error(transparent)]
    Read(#[from] BoundedReadError),
}

/// The robot base pose in the odometry frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BasePose {
    /// Position x, metres.
    pub x_m: f64,
    /// Position y, metres.
    pub y_m: f64,
    /// Heading, radians, counter-clockwise from +x.
    pub yaw_rad: f64,
}

/// One detection stored beside a frame: a mask PNG (non-zero = object) and its category.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DetectionMeta {
    /// Detector category, e.g. "chair".
    pub category: String,
    /// File name of the mask PNG inside the folder.
    pub mask_png: String,
}

/// The JSON record of one frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameMeta {
    /// Index of the frame in the folder (the `NNNNNN` of its files).
    pub frame_index: u32,
    /// The observation's frame id.
    pub frame_id: u64,
    /// Counted steps taken before this frame.
    pub step_index: u32,
    /// Camera pose in the odometry frame, 4x4 row-major (last row `0 0 0 1`).
    pub odom_from_camera: [[f64; 4]; 4],
    /// Base pose in the odometry frame.
    pub base_pose: BasePose,
    /// Pinhole intrinsics of both images.
    pub intrinsics: CameraIntrinsics,
    /// Depth readings at or below this are invalid, metres.
    pub depth_min_m: f64,
    /// Depth readings at this value mean "nothing seen up to there", metres.
    pub depth_max_m: f64,
    /// Detections of this frame, if any were exported.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub detections: Vec<DetectionMeta>,
}

impl FrameMeta {
    /// The camera pose as an affine transform; fails unless the last row is `0 0 0 1`.
    pub fn odom_from_camera(&self) -> Result<DAffine3, FramesFolderError> {
        let m = self.odom_from_camera;
        let last = m[3];
        if last
            .iter()
            .zip([0.0, 0.0, 0.0, 1.0])
            .any(|(a, b)| (a - b).abs() > 1e-9)
        {
            return Err(FramesFolderError::Invalid(format!(
                "odom_from_camera's last row is {last:?}, not [0, 0, 0, 1]"
            )));
        }
        if m.iter().flatten().any(|v| !v.is_finite()) {
            return Err(FramesFolderError::Invalid(
                "odom_from_camera holds a non-finite value".into(),
            ));
        }
        let cols = DMat4::from_cols_array_2d(&m).transpose();
        Ok(DAffine3::from_mat4(cols))
    }
}

/// A 4x4 row-major matrix of an affine transform.
pub fn row_major(t: &DAffine3) -> [[f64; 4]; 4] {
    DMat4::from(*t).transpose().to_cols_array_2d()
}

/// File names of frame `index`: `(depth .npy, rgb .png, .json)`.
pub fn frame_paths(dir: &Path, index: u32) -> (PathBuf, PathBuf, PathBuf) {
    (
        dir.join(format!("{index:06}_depth.npy")),
        dir.join(format!("{index:06}_rgb.png")),
        dir.join(format!("{index:06}.json")),
    )
}

fn io_error(context: String) -> impl FnOnce(std::io::Error) -> FramesFolderError {
    move |source| FramesFolderError::Io { context, source }
}

fn png_error(context: String) -> impl FnOnce(image::ImageError) -> FramesFolderError {
    move |source| FramesFolderError::Png { context, source }
}

fn pixels_error(path: &Path) -> impl FnOnce(sain_types::ImageError) -> FramesFolderError {
    let context = format!("in {}", path.display());
    move |source| FramesFolderError::Pixels { context, source }
}

/// Writes frames into a folder.
#[derive(Debug, Clone)]
pub struct FramesWriter {
    dir: PathBuf,
    next_index: u32,
    depth_min_m: f64,
    depth_max_m: f64,
}

impl FramesWriter {
    /// Creates the folder (and parents) if needed. `depth_min_m`/`depth_max_m` are the
    /// sensor's range, recorded with every frame.
    pub fn create(
        dir: &Path,
        depth_min_m: f64,
        depth_max_m: f64,
    ) -> Result<Self, FramesFolderError> {
        fs::create_dir_all(dir).map_err(io_error(format!("creating {}", dir.display())))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            next_index: 0,
            depth_min_m,
            depth_max_m,
        })
    }

    /// The folder written into.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Writes one observation as the next frame; `detections` are `(category, mask)` with
    /// one mask value per pixel. Returns the frame's index.
    pub fn write(
        &mut self,
        obs: &Observation,
        detections: &[(String, Vec<bool>)],
    ) -> Result<u32, FramesFolderError> {
        let index = self.next_index;
        let (npy, png, json) = frame_paths(&self.dir, index);
        let d = &obs.depth_m;
        npy::write(
            &npy,
            &[d.height_px() as usize, d.width_px() as usize],
            npy::Dtype::F32,
            &f32_bytes(d.as_raw_m()),
        )?;
        save_rgb(&png, &obs.rgb)?;
        let mut metas = Vec::new();
        for (k, (category, mask)) in detections.iter().enumerate() {
            let name = format!("{index:06}_mask{k}.png");
            let (w, h) = (obs.rgb.width_px(), obs.rgb.height_px());
            if mask.len() != w as usize * h as usize {
                return Err(FramesFolderError::Invalid(format!(
                    "detection {k} of frame {index} has {} mask values, the image {}x{}",
                    mask.len(),
                    w,
                    h
                )));
            }
            let bytes: Vec<u8> = mask.iter().map(|&m| if m { 255 } else { 0 }).collect();
            let img = image::GrayImage::from_raw(w, h, bytes)
                .ok_or_else(|| FramesFolderError::Invalid(format!("building mask {name}")))?;
            let path = self.dir.join(&name);
            img.save(&path)
                .map_err(png_error(format!("writing {}", path.display())))?;
            metas.push(DetectionMeta {
                category: category.clone(),
                mask_png: name,
            });
        }
        let meta = FrameMeta {
            frame_index: index,
            frame_id: obs.frame_id,
            step_index: obs.step_index,
            odom_from_camera: row_major(&obs.odom_from_camera),
            base_pose: BasePose {
                x_m: obs.odom_pose.position_m.x,
                y_m: obs.odom_pose.position_m.y,
                yaw_rad: obs.odom_pose.yaw_rad,
            },
            intrinsics: obs.intrinsics,
            depth_min_m: self.depth_min_m,
            depth_max_m: self.depth_max_m,
            detections: metas,
        };
        let text = serde_json::to_string_pretty(&meta).map_err(FramesFolderError::Serialize)?;
        fs::write(&json, text).map_err(io_error(format!("writing {}", json.display())))?;
        self.next_index += 1;
        Ok(index)
    }
}

/// One frame read back.
#[derive(Debug, Clone)]
pub struct Frame {
    /// Its JSON record.
    pub meta: FrameMeta,
    /// Colour image.
    pub rgb: RgbImage,
    /// Z-depth, metres.
    pub depth_m: DepthImage,
    /// Detections: category and mask (one value per pixel).
    pub detections: Vec<(String, Vec<bool>)>,
}

/// A folder of frames, listed in index order.
#[derive(Debug, Clone)]
pub struct FramesFolder {
    dir: PathBuf,
    indices: Vec<u32>,
}

impl FramesFolder {
    /// Lists the frames (`NNNNNN.json`) of a folder; fails if there is none.
    pub fn open(dir: &Path) -> Result<Self, FramesFolderError> {
        let listing = || format!("reading folder {}", dir.display());
        let entries = fs::read_dir(dir).map_err(io_error(listing()))?;
        let mut indices = Vec::new();
        for e in entries {
            let e = e.map_err(io_error(listing()))?;
            let name = e.file_name();
            let name = name.to_string_lossy();
            if let Some(stem) = name.strip_suffix(".json") {
                if stem.len() == 6 && stem.bytes().all(|b| b.is_ascii_digit()) {
                    let index = stem
                        .parse::<u32>()
                        .map_err(|e| FramesFolderError::Invalid(e.to_string()))?;
                    indices.push(index);
                }
            }
        }
        indices.sort_unstable();
        if indices.is_empty() {
            return Err(FramesFolderError::Invalid(format!(
                "{} holds no frames (no NNNNNN.json files)",
                dir.display()
            )));
        }
        Ok(Self {
            dir: dir.to_path_buf(),
            indices,
        })
    }

    /// Frame indices, ascending.
    pub fn indices(&self) -> &[u32] {
        &self.indices
    }

    /// Reads frame `index`; errors name the file at fault.
    pub fn read(&self, index: u32) -> Result<Frame, FramesFolderError> {
        let (npy_path, png_path, json_path) = frame_paths(&self.dir, index);
        let text = read_bounded_text(&json_path, MAX_FRAME_META_BYTES, "MAX_FRAME_META_BYTES")?;
        let meta: FrameMeta =
            serde_json::from_str(&text).map_err(|source| FramesFolderError::Json {
                context: format!("parsing {}", json_path.display()),
                source,
            })?;
        meta.odom_from_camera()
            .map_err(|e| FramesFolderError::InFile {
                context: format!("in {}", json_path.display()),
                source: Box::new(e),
            })?;
        let k = meta.intrinsics;
        let (shape, depth) = npy::read_f32(&npy_path)?;
        if shape != [k.height_px as usize, k.width_px as usize] {
            return Err(FramesFolderError::Invalid(format!(
                "{} has shape {shape:?}, the intrinsics in {} say ({}, {})",
                npy_path.display(),
                json_path.display(),
                k.height_px,
                k.width_px
            )));
        }
        let depth_m = DepthImage::from_raw(k.width_px, k.height_px, depth)
            .map_err(pixels_error(&npy_path))?;
        let img = image::open(&png_path)
            .map_err(png_error(format!("reading {}", png_path.display())))?
            .to_rgb8();
        check_size(&png_path, img.width(), img.height(), &k)?;
        let rgb = RgbImage::from_raw(img.width(), img.height(), img.into_raw())
            .map_err(pixels_error(&png_path))?;
        let mut detections = Vec::new();
        for d in &meta.detections {
            let path = self.dir.join(&d.mask_png);
            let m = image::open(&path)
                .map_err(png_error(format!("reading {}", path.display())))?
                .to_luma8();
            check_size(&path, m.width(), m.height(), &k)?;
            detections.push((
                d.category.clone(),
                m.into_raw().into_iter().map(|v| v > 127).collect(),
            ));
        }
        Ok(Frame {
            meta,
            rgb,
            depth_m,
            detections,
        })
    }
}

/// Fails unless a PNG of `width_px` x `height_px` fits the intrinsics `k`.
fn check_size(
    path: &Path,
    width_px: u32,
    height_px: u32,
    k: &CameraIntrinsics,
) -> Result<(), FramesFolderError> {
    if width_px != k.width_px || height_px != k.height_px {
        return Err(FramesFolderError::Invalid(format!(
            "{} is {}x{}, the intrinsics say {}x{}",
            path.display(),
            width_px,
            height_px,
            k.width_px,
            k.height_px
        )));
    }
    Ok(())
}

fn save_rgb(path: &Path, rgb: &RgbImage) -> Result<(), FramesFolderError> {
    let img = image::RgbImage::from_raw(rgb.width_px(), rgb.height_px(), rgb.as_raw().to_vec())
        .ok_or_else(|| FramesFolderError::Invalid(format!("building {}", path.display())))?;
    img.save(path)
        .map_err(png_error(format!("writing {}", path.display())))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;
    use sain_types::Pose2;

    #[test]
    fn frames_round_trip_through_a_folder() {
        let dir = tempfile::tempdir().unwrap();
        let k = CameraIntrinsics::from_hfov(8, 6, 1.2);
        let pose = Pose2::new(DVec2::new(1.5, -2.0), 0.7);
        let mut depth = DepthImage::filled(8, 6, 2.0);
        depth.as_raw_m_mut()[5] = 10.0;
        let mut rgb = RgbImage::new(8, 6);
        rgb.as_raw_mut()[0] = 200;
        let obs = Observation {
            rgb,
            depth_m: depth,
            intrinsics: k,
            odom_pose: pose,
            odom_from_camera: pose.world_from_camera(1.25),
            answer: None,
            step_index: 3,
            frame_id: 17,
        };
        let mut writer = FramesWriter::create(dir.path(), 0.0, 10.0).unwrap();
        let mask: Vec<bool> = (0..48).map(|i| i % 5 == 0).collect();
        assert_eq!(
            writer
                .write(&obs, &[("chair".into(), mask.clone())])
                .unwrap(),
            0
        );
        assert_eq!(writer.write(&obs, &[]).unwrap(), 1);
        let folder = FramesFolder::open(dir.path()).unwrap();
        assert_eq!(folder.indices(), &[0, 1]);
        let f = folder.read(0).unwrap();
        assert_eq!(f.depth_m, obs.depth_m);
        assert_eq!(f.rgb, obs.rgb);
        assert_eq!(f.meta.frame_id, 17);
        assert_eq!(f.meta.intrinsics, k);
        assert_eq!(f.detections, vec![("chair".to_string(), mask)]);
        let t = f.meta.odom_from_camera().unwrap();
        let p = glam::DVec3::new(0.3, -0.2, 2.0);
        assert!(
            (t.transform_point3(p) - obs.odom_from_camera.transform_point3(p)).length() < 1e-12
        );
        assert!((f.meta.base_pose.yaw_rad - 0.7).abs() < 1e-12);
        // A missing depth file is named in the error.
        std::fs::remove_file(dir.path().join("000001_depth.npy")).unwrap();
        let err = format!("{:#}", folder.read(1).unwrap_err());
        assert!(err.contains("000001_depth.npy"), "{err}");
        // An empty folder is an error.
        let empty = tempfile::tempdir().unwrap();
        assert!(FramesFolder::open(empty.path()).is_err());
    }
}
