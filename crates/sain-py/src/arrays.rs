//! Numpy arrays in and out: every input is checked for dtype and shape, and a mismatch is a
//! `ValueError` naming the argument, what was expected and what was given.

use glam::{DAffine3, DMat3, DVec2, DVec3};
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sain_types::{CameraIntrinsics, DepthImage, Pose2, RgbImage};

/// What an array argument was: its dtype and shape, or its Python type when not an array.
fn describe(value: &Bound<'_, PyAny>) -> String {
    match (value.getattr("dtype"), value.getattr("shape")) {
        (Ok(dtype), Ok(shape)) => format!("dtype {dtype}, shape {shape}"),
        _ => format!(
            "a {}",
            value
                .get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_else(|_| "object".to_string())
        ),
    }
}

fn mismatch(name: &str, expected: &str, value: &Bound<'_, PyAny>) -> PyErr {
    PyValueError::new_err(format!(
        "{name}: expected a numpy array of {expected}, got {}",
        describe(value)
    ))
}

/// An RGB image from a `uint8` array of shape `(H, W, 3)`.
pub fn rgb_image(name: &str, value: &Bound<'_, PyAny>) -> PyResult<RgbImage> {
    let array = value
        .cast::<PyArray3<u8>>()
        .map_err(|_| mismatch(name, "dtype uint8 and shape (H, W, 3)", value))?;
    let shape = array.shape();
    if shape[2] != 3 || shape[0] == 0 || shape[1] == 0 {
        return Err(mismatch(name, "dtype uint8 and shape (H, W, 3)", value));
    }
    let (height, width) = (dim(name, shape[0])?, dim(name, shape[1])?);
    let read = array
        .try_readonly()
        .map_err(|e| PyValueError::new_err(format!("{name}: cannot read the array: {e}")))?;
    let data = match read.as_slice() {
        Ok(slice) => slice.to_vec(),
        Err(_) => read.as_array().iter().copied().collect(),
    };
    RgbImage::from_raw(width, height, data)
        .map_err(|e| PyValueError::new_err(format!("{name}: {e}")))
}

/// A depth image in metres from a `float32` array of shape `(H, W)` or `(H, W, 1)`.
pub fn depth_image(name: &str, value: &Bound<'_, PyAny>) -> PyResult<DepthImage> {
    const EXPECTED: &str = "dtype float32 and shape (H, W) or (H, W, 1)";
    let (height, width, data) = if let Ok(array) = value.cast::<PyArray2<f32>>() {
        let shape = array.shape();
        let read = array
            .try_readonly()
            .map_err(|e| PyValueError::new_err(format!("{name}: cannot read the array: {e}")))?;
        let data = match read.as_slice() {
            Ok(slice) => slice.to_vec(),
            Err(_) => read.as_array().iter().copied().collect(),
        };
        (shape[0], shape[1], data)
    } else if let Ok(array) = value.cast::<PyArray3<f32>>() {
        let shape = array.shape();
        if shape[2] != 1 {
            return Err(mismatch(name, EXPECTED, value));
        }
        let read = array
            .try_readonly()
            .map_err(|e| PyValueError::new_err(format!("{name}: cannot read the array: {e}")))?;
        let data = match read.as_slice() {
            Ok(slice) => slice.to_vec(),
            Err(_) => read.as_array().iter().copied().collect(),
        };
        (shape[0], shape[1], data)
    } else {
        return Err(mismatch(name, EXPECTED, value));
    };
    if height == 0 || width == 0 {
        return Err(mismatch(name, EXPECTED, value));
    }
    DepthImage::from_raw(dim(name, width)?, dim(name, height)?, data)
        .map_err(|e| PyValueError::new_err(format!("{name}: {e}")))
}

fn dim(name: &str, n: usize) -> PyResult<u32> {
    u32::try_from(n).map_err(|_| PyValueError::new_err(format!("{name}: image too large")))
}

/// A rigid transform from a `float64` (or `float32`) array of shape `(4, 4)` whose last row is
/// `0 0 0 1`.
pub fn affine(name: &str, value: &Bound<'_, PyAny>) -> PyResult<DAffine3> {
    let m: Vec<f64> = if let Ok(array) = value.cast::<PyArray2<f64>>() {
        check_shape(name, array.shape(), value)?;
        array
            .try_readonly()
            .map(|r| r.as_array().iter().copied().collect())
    } else if let Ok(array) = value.cast::<PyArray2<f32>>() {
        check_shape(name, array.shape(), value)?;
        array
            .try_readonly()
            .map(|r| r.as_array().iter().map(|&x| f64::from(x)).collect())
    } else {
        return Err(mismatch(name, "dtype float64 and shape (4, 4)", value));
    }
    .map_err(|e| PyValueError::new_err(format!("{name}: cannot read the array: {e}")))?;
    if m.iter().any(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{name}: the transform has a non-finite entry"
        )));
    }
    let last_row = [m[12], m[13], m[14], m[15]];
    if last_row != [0.0, 0.0, 0.0, 1.0] {
        return Err(PyValueError::new_err(format!(
            "{name}: the last row of a rigid transform must be [0, 0, 0, 1], got {last_row:?}"
        )));
    }
    let col = |j: usize| DVec3::new(m[j], m[4 + j], m[8 + j]);
    Ok(DAffine3::from_mat3_translation(
        DMat3::from_cols(col(0), col(1), col(2)),
        col(3),
    ))
}

fn check_shape(name: &str, shape: &[usize], value: &Bound<'_, PyAny>) -> PyResult<()> {
    if shape != [4, 4] {
        return Err(mismatch(name, "dtype float64 and shape (4, 4)", value));
    }
    Ok(())
}

/// The base pose in the odometry frame implied by a camera pose: the camera's position on the
/// floor plane and the heading of its optical axis (camera `+z`).
pub fn pose_from_camera(odom_from_camera: &DAffine3) -> Pose2 {
    let forward = odom_from_camera.matrix3.z_axis;
    let t = odom_from_camera.translation;
    Pose2::new(DVec2::new(t.x, t.y), forward.y.atan2(forward.x))
}

/// A pose from `(x_m, y_m, yaw_rad)`.
pub fn pose(name: &str, value: &Bound<'_, PyAny>) -> PyResult<Pose2> {
    let (x, y, yaw): (f64, f64, f64) = value.extract().map_err(|_| {
        PyValueError::new_err(format!(
            "{name}: expected (x_m, y_m, yaw_rad), got {}",
            describe(value)
        ))
    })?;
    if !(x.is_finite() && y.is_finite() && yaw.is_finite()) {
        return Err(PyValueError::new_err(format!("{name}: non-finite pose")));
    }
    Ok(Pose2::new(DVec2::new(x, y), yaw))
}

/// Intrinsics from a dict (`width_px`, `height_px`, `fx_px`, `fy_px`, `cx_px`, `cy_px`) or a
/// 3x3 matrix (then the image size comes from the RGB image).
pub fn intrinsics(
    value: &Bound<'_, PyAny>,
    width_px: u32,
    height_px: u32,
) -> PyResult<CameraIntrinsics> {
    let k = if let Ok(dict) = value.cast::<PyDict>() {
        pythonize::depythonize::<CameraIntrinsics>(dict.as_any()).map_err(|e| {
            PyValueError::new_err(format!(
                "intrinsics: expected a dict with width_px, height_px, fx_px, fy_px, cx_px, cy_px: {e}"
            ))
        })?
    } else if let Ok(array) = value.cast::<PyArray2<f64>>() {
        if array.shape() != [3, 3] {
            return Err(mismatch(
                "intrinsics",
                "dtype float64 and shape (3, 3)",
                value,
            ));
        }
        let m: Vec<f64> = array
            .try_readonly()
            .map(|r| r.as_array().iter().copied().collect())
            .map_err(|e| PyValueError::new_err(format!("intrinsics: {e}")))?;
        CameraIntrinsics {
            width_px,
            height_px,
            fx_px: m[0],
            fy_px: m[4],
            cx_px: m[2],
            cy_px: m[5],
        }
    } else {
        return Err(PyValueError::new_err(format!(
            "intrinsics: expected a dict or a (3, 3) float64 array, got {}",
            describe(value)
        )));
    };
    if k.width_px != width_px || k.height_px != height_px {
        return Err(PyValueError::new_err(format!(
            "intrinsics are for {}x{} pixels but the image is {width_px}x{height_px}",
            k.width_px, k.height_px
        )));
    }
    if ![k.fx_px, k.fy_px, k.cx_px, k.cy_px]
        .iter()
        .all(|x| x.is_finite())
        || k.fx_px <= 0.0
        || k.fy_px <= 0.0
    {
        return Err(PyValueError::new_err(
            "intrinsics: focal lengths must be positive and every entry finite",
        ));
    }
    Ok(k)
}

/// An `(H, W, 3)` `uint8` array of an image (one copy).
pub fn rgb_array<'py>(py: Python<'py>, image: &RgbImage) -> PyResult<Bound<'py, PyArray3<u8>>> {
    PyArray1::from_slice(py, image.as_raw()).reshape([
        image.height_px() as usize,
        image.width_px() as usize,
        3,
    ])
}

/// An `(H, W)` `float32` array of a depth image in metres (one copy).
pub fn depth_array<'py>(
    py: Python<'py>,
    image: &DepthImage,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    PyArray1::from_slice(py, image.as_raw_m())
        .reshape([image.height_px() as usize, image.width_px() as usize])
}

/// A `(4, 4)` `float64` array of a rigid transform.
pub fn affine_array<'py>(py: Python<'py>, t: &DAffine3) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let m = glam::DMat4::from(*t);
    // glam is column-major; numpy rows are the matrix rows.
    let rows: Vec<f64> = (0..4).flat_map(|i| m.row(i).to_array()).collect();
    PyArray1::from_vec(py, rows).reshape([4, 4])
}
