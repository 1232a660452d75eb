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

use anyhow::{bail, Context, Result};
use glam::{DAffine3, DMat4};
use sain_types::{CameraIntrinsics, DepthImage, Observation, RgbImage};
use serde::{Deserialize, Serialize};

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
    pub fn odom_from_camera(&self) -> Result<DAffine3> {
        let m = self.odom_from_camera;
        let last = m[3];
        if last
            .iter()
            .zip([0.0, 0.0, 0.0, 1.0])
            .any(|(a, b)| (a - b).abs() > 1e-9)
        {
            bail!("odom_from_camera's last row is {last:?}, not [0, 0, 0, 1]");
        }
        if m.iter().flatten().any(|v| !v.is_finite()) {
            bail!("odom_from_camera holds a non-finite value");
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
    pub fn create(dir: &Path, depth_min_m: f64, depth_max_m: f64) -> Result<Self> {
        fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            next_index: 0,
            depth_min_m,
            depth_max_m,
        })
    }

    /// Writes one observation as the next frame; `detections` are `(category, mask)` with
    /// one mask value per pixel. Returns the frame's index.
    pub fn write(&mut self, obs: &Observation, detections: &[(String, Vec<bool>)]) -> Result<u32> {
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
                bail!(
                    "detection {k} of frame {index} has {} mask values, the image {}x{}",
                    mask.len(),
                    w,
                    h
                );
            }
            let bytes: Vec<u8> = mask.iter().map(|&m| if m { 255 } else { 0 }).collect();
            let img = image::GrayImage::from_raw(w, h, bytes)
                .with_context(|| format!("building mask {name}"))?;
            let path = self.dir.join(&name);
            img.save(&path)
                .with_context(|| format!("writing {}", path.display()))?;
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
        let text = serde_json::to_string_pretty(&meta)?;
        fs::write(&json, text).with_context(|| format!("writing {}", json.display()))?;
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
    pub fn open(dir: &Path) -> Result<Self> {
        let entries =
            fs::read_dir(dir).with_context(|| format!("reading folder {}", dir.display()))?;
        let mut indices = Vec::new();
        for e in entries {
            let e = e.with_context(|| format!("reading folder {}", dir.display()))?;
            let name = e.file_name();
            let name = name.to_string_lossy();
            if let Some(stem) = name.strip_suffix(".json") {
                if stem.len() == 6 && stem.bytes().all(|b| b.is_ascii_digit()) {
                    indices.push(stem.parse::<u32>()?);
                }
            }
        }
        indices.sort_unstable();
        if indices.is_empty() {
            bail!("{} holds no frames (no NNNNNN.json files)", dir.display());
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
    pub fn read(&self, index: u32) -> Result<Frame> {
        let (npy_path, png_path, json_path) = frame_paths(&self.dir, index);
        let text = crate::config::read_bounded_text(
            &json_path,
            MAX_FRAME_META_BYTES,
            "MAX_FRAME_META_BYTES",
        )?;
        let meta: FrameMeta = serde_json::from_str(&text)
            .with_context(|| format!("parsing {}", json_path.display()))?;
        meta.odom_from_camera()
            .with_context(|| format!("in {}", json_path.display()))?;
        let k = meta.intrinsics;
        let (shape, depth) = npy::read_f32(&npy_path)?;
        if shape != [k.height_px as usize, k.width_px as usize] {
            bail!(
                "{} has shape {shape:?}, the intrinsics in {} say ({}, {})",
                npy_path.display(),
                json_path.display(),
                k.height_px,
                k.width_px
            );
        }
        let depth_m = DepthImage::from_raw(k.width_px, k.height_px, depth)
            .with_context(|| format!("in {}", npy_path.display()))?;
        let img = image::open(&png_path)
            .with_context(|| format!("reading {}", png_path.display()))?
            .to_rgb8();
        if img.width() != k.width_px || img.height() != k.height_px {
            bail!(
                "{} is {}x{}, the intrinsics say {}x{}",
                png_path.display(),
                img.width(),
                img.height(),
                k.width_px,
                k.height_px
            );
        }
        let rgb = RgbImage::from_raw(img.width(), img.height(), img.into_raw())
            .with_context(|| format!("in {}", png_path.display()))?;
        let mut detections = Vec::new();
        for d in &meta.detections {
            let path = self.dir.join(&d.mask_png);
            let m = image::open(&path)
                .with_context(|| format!("reading {}", path.display()))?
                .to_luma8();
            if m.width() != k.width_px || m.height() != k.height_px {
                bail!(
                    "{} is {}x{}, the intrinsics say {}x{}",
                    path.display(),
                    m.width(),
                    m.height(),
                    k.width_px,
                    k.height_px
                );
            }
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

fn save_rgb(path: &Path, rgb: &RgbImage) -> Result<()> {
    let img = image::RgbImage::from_raw(rgb.width_px(), rgb.height_px(), rgb.as_raw().to_vec())
        .with_context(|| format!("building {}", path.display()))?;
    img.save(path)
        .with_context(|| format!("writing {}", path.display()))
}

/// Little-endian bytes of f32 values.
pub fn f32_bytes(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// A minimal reader and writer of NumPy's `.npy` format (version 1.0 and 2.0 headers, C
/// order), enough for images and grids.
/// The largest frame metadata file (pose and intrinsics JSON) read, bytes.
pub const MAX_FRAME_META_BYTES: u64 = 1 << 20;

pub mod npy {
    /// The largest depth `.npy` read, bytes (a 4096 x 4096 float32 image is 64 MiB).
    pub const MAX_NPY_BYTES: u64 = 80 << 20;

    use std::fs;
    use std::path::Path;

    use anyhow::{bail, Context, Result};

    /// Element types this module writes.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum Dtype {
        /// 32-bit float, little-endian (`<f4`).
        F32,
        /// 8-bit unsigned (`|u1`).
        U8,
        /// 32-bit unsigned, little-endian (`<u4`).
        U32,
    }

    impl Dtype {
        fn descr(self) -> &'static str {
            match self {
                Dtype::F32 => "<f4",
                Dtype::U8 => "|u1",
                Dtype::U32 => "<u4",
            }
        }

        fn size(self) -> usize {
            match self {
                Dtype::F32 | Dtype::U32 => 4,
                Dtype::U8 => 1,
            }
        }
    }

    /// The full file content of an array (raw little-endian `data`).
    pub fn encode(shape: &[usize], dtype: Dtype, data: &[u8]) -> Result<Vec<u8>> {
        let count: usize = shape.iter().product();
        if count * dtype.size() != data.len() {
            bail!(
                "{} bytes do not make a {:?} array of shape {shape:?}",
                data.len(),
                dtype
            );
        }
        let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
        let shape_text = if dims.len() == 1 {
            format!("({},)", dims[0])
        } else {
            format!("({})", dims.join(", "))
        };
        let mut header = format!(
            "{{'descr': '{}', 'fortran_order': False, 'shape': {}, }}",
            dtype.descr(),
            shape_text
        );
        // Magic (6) + version (2) + length (2) + header + '\n' is a multiple of 64.
        let unpadded = 10 + header.len() + 1;
        header.push_str(&" ".repeat(unpadded.next_multiple_of(64) - unpadded));
        header.push('\n');
        let mut out = Vec::with_capacity(10 + header.len() + data.len());
        out.extend_from_slice(b"\x93NUMPY\x01\x00");
        out.extend_from_slice(&(header.len() as u16).to_le_bytes());
        out.extend_from_slice(header.as_bytes());
        out.extend_from_slice(data);
        Ok(out)
    }

    /// Writes an array to `path`.
    pub fn write(path: &Path, shape: &[usize], dtype: Dtype, data: &[u8]) -> Result<()> {
        let bytes =
            encode(shape, dtype, data).with_context(|| format!("encoding {}", path.display()))?;
        fs::write(path, bytes).with_context(|| format!("writing {}", path.display()))
    }

    /// Parses `(descr, fortran_order, shape, data offset)` from a file's bytes.
    fn parse_header(bytes: &[u8]) -> Result<(String, bool, Vec<usize>, usize)> {
        if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
            bail!("not a .npy file (bad magic)");
        }
        let (len, start) = match bytes[6] {
            1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
            2 | 3 if bytes.len() >= 12 => (
                u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
                12,
            ),
            v => bail!("unsupported .npy version {v}"),
        };
        let header = bytes
            .get(start..start + len)
            .context("truncated .npy header")?;
        let header = std::str::from_utf8(header).context(".npy header is not text")?;
        let field = |key: &str| -> Result<&str> {
            let at = header
                .find(&format!("'{key}'"))
                .with_context(|| format!(".npy header lacks '{key}'"))?;
            let rest = &header[at + key.len() + 2..];
            let colon = rest.find(':').context("malformed .npy header")?;
            Ok(rest[colon + 1..].trim_start())
        };
        let descr_text = field("descr")?;
        let descr = descr_text
            .trim_start_matches('\'')
            .split('\'')
            .next()
            .unwrap_or("")
            .to_string();
        let fortran = field("fortran_order")?.starts_with("True");
        let shape_text = field("shape")?;
        let close = shape_text.find(')').context("malformed .npy shape")?;
        let mut shape = Vec::new();
        let dims = shape_text.get(1..close).context("malformed .npy shape")?;
        for part in dims.split(',') {
            let p = part.trim();
            if !p.is_empty() {
                shape.push(
                    p.parse::<usize>()
                        .with_context(|| format!("bad .npy dimension {p:?}"))?,
                );
            }
        }
        Ok((descr, fortran, shape, start + len))
    }

    /// Reads a float32 array (`<f4`, C order); returns its shape and values.
    pub fn read_f32(path: &Path) -> Result<(Vec<usize>, Vec<f32>)> {
        let bytes = crate::config::read_bounded_bytes(path, MAX_NPY_BYTES, "MAX_NPY_BYTES")?;
        decode_f32(&bytes).with_context(|| format!("in {}", path.display()))
    }

    /// Decodes a float32 array from a file's bytes.
    pub fn decode_f32(bytes: &[u8]) -> Result<(Vec<usize>, Vec<f32>)> {
        let (descr, fortran, shape, offset) = parse_header(bytes)?;
        if descr != "<f4" {
            bail!("dtype is {descr:?}, expected '<f4' (float32, little-endian)");
        }
        if fortran {
            bail!("array is in Fortran order; save it with C order");
        }
        let count: usize = shape.iter().product();
        let data = bytes.get(offset..).unwrap_or(&[]);
        if data.len() != count * 4 {
            bail!(
                "holds {} data bytes, shape {shape:?} needs {}",
                data.len(),
                count * 4
            );
        }
        let values = data
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        Ok((shape, values))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;
    use sain_types::Pose2;

    #[test]
    fn npy_round_trips_and_is_aligned() {
        let values = [1.0f32, -2.5, 3.25, 0.0, 10.0, 7.5];
        let bytes = npy::encode(&[2, 3], npy::Dtype::F32, &f32_bytes(&values)).unwrap();
        assert_eq!(&bytes[..8], b"\x93NUMPY\x01\x00");
        let header_len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        assert_eq!((10 + header_len) % 64, 0);
        assert_eq!(bytes[10 + header_len - 1], b'\n');
        let (shape, back) = npy::decode_f32(&bytes).unwrap();
        assert_eq!(shape, vec![2, 3]);
        assert_eq!(back, values);
        // Wrong dtype and truncation are reported.
        let u8s = npy::encode(&[2], npy::Dtype::U8, &[1, 2]).unwrap();
        assert!(npy::decode_f32(&u8s)
            .unwrap_err()
            .to_string()
            .contains("<f4"));
        assert!(npy::decode_f32(&bytes[..bytes.len() - 1]).is_err());
        assert!(npy::encode(&[2, 2], npy::Dtype::F32, &[0; 4]).is_err());
    }

    #[cfg(unix)]
    #[test]
    fn a_depth_file_linked_to_dev_zero_fails_fast_naming_the_bound() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("depth.npy");
        std::os::unix::fs::symlink("/dev/zero", &path).unwrap();
        let error = npy::read_f32(&path).unwrap_err().to_string();
        assert!(error.contains("MAX_NPY_BYTES"), "{error}");
    }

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
