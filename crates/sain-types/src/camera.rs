//! Pinhole camera model.

use serde::{Deserialize, Serialize};

/// Settings of the RGB-D sensor. Defaults follow the IIGN benchmark.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CameraConfig {
    /// Image width, pixels.
    pub width_px: u32,
    /// Image height, pixels.
    pub height_px: u32,
    /// Horizontal field of view, degrees.
    pub hfov_deg: f64,
    /// Height of the optical centre above the floor, metres.
    pub sensor_height_m: f64,
    /// Depth readings below this are reported as this value, metres.
    pub min_depth_m: f64,
    /// Depth readings beyond this (and rays that hit nothing) are reported as this value, metres.
    pub max_depth_m: f64,
}

impl Default for CameraConfig {
    fn default() -> Self {
        Self {
            width_px: 640,
            height_px: 480,
            hfov_deg: 79.0,
            sensor_height_m: 1.25,
            min_depth_m: 0.0,
            max_depth_m: 10.0,
        }
    }
}

impl CameraConfig {
    /// Checks that every value is usable; the error names the offending field.
    pub fn validate(&self) -> Result<(), String> {
        if self.width_px == 0
            || self.height_px == 0
            || self.width_px > 8192
            || self.height_px > 8192
        {
            return Err(format!(
                "camera.width_px/height_px must be in 1..=8192, got {}x{}",
                self.width_px, self.height_px
            ));
        }
        if !(self.hfov_deg > 1.0 && self.hfov_deg < 179.0) {
            return Err(format!(
                "camera.hfov_deg must be in (1, 179), got {}",
                self.hfov_deg
            ));
        }
        if !(self.sensor_height_m > 0.0 && self.sensor_height_m.is_finite()) {
            return Err(format!(
                "camera.sensor_height_m must be positive, got {}",
                self.sensor_height_m
            ));
        }
        let depth_ok = self.min_depth_m >= 0.0
            && self.max_depth_m > self.min_depth_m
            && self.max_depth_m.is_finite();
        if !depth_ok {
            return Err(format!(
                "camera depth range must satisfy 0 <= min_depth_m < max_depth_m, got {}..{}",
                self.min_depth_m, self.max_depth_m
            ));
        }
        Ok(())
    }

    /// Intrinsics of this camera.
    pub fn intrinsics(&self) -> CameraIntrinsics {
        CameraIntrinsics::from_hfov(self.width_px, self.height_px, self.hfov_deg.to_radians())
    }
}

/// Pinhole intrinsics. Pixel `(u, v)` covers `[u, u+1) x [v, v+1)`; its centre is at
/// `(u + 0.5, v + 0.5)`, and the ray through it has camera-frame direction
/// `((u + 0.5 - cx) / fx, (v + 0.5 - cy) / fy, 1)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraIntrinsics {
    /// Image width, pixels.
    pub width_px: u32,
    /// Image height, pixels.
    pub height_px: u32,
    /// Focal length along x, pixels.
    pub fx_px: f64,
    /// Focal length along y, pixels.
    pub fy_px: f64,
    /// Principal point x, pixels.
    pub cx_px: f64,
    /// Principal point y, pixels.
    pub cy_px: f64,
}

impl CameraIntrinsics {
    /// Square-pixel intrinsics from a horizontal field of view, principal point at the centre.
    ///
    /// ```
    /// let k = sain_types::CameraIntrinsics::from_hfov(640, 480, 90f64.to_radians());
    /// assert!((k.fx_px - 320.0).abs() < 1e-9);
    /// assert_eq!(k.cy_px, 240.0);
    /// ```
    pub fn from_hfov(width_px: u32, height_px: u32, hfov_rad: f64) -> Self {
        let fx = (width_px as f64 / 2.0) / (hfov_rad / 2.0).tan();
        Self {
            width_px,
            height_px,
            fx_px: fx,
            fy_px: fx,
            cx_px: width_px as f64 / 2.0,
            cy_px: height_px as f64 / 2.0,
        }
    }

    /// Horizontal field of view, radians.
    pub fn hfov_rad(&self) -> f64 {
        2.0 * (self.width_px as f64 / 2.0 / self.fx_px).atan()
    }

    /// Camera-frame ray direction (z = 1) through the centre of pixel `(u, v)`.
    pub fn ray_direction(&self, u: u32, v: u32) -> [f64; 3] {
        [
            (u as f64 + 0.5 - self.cx_px) / self.fx_px,
            (v as f64 + 0.5 - self.cy_px) / self.fy_px,
            1.0,
        ]
    }

    /// Back-projects pixel `(u, v)` with z-depth `depth_m` into the camera frame.
    pub fn back_project(&self, u: u32, v: u32, depth_m: f64) -> [f64; 3] {
        let [x, y, _] = self.ray_direction(u, v);
        [x * depth_m, y * depth_m, depth_m]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_the_benchmark_sensor() {
        let c = CameraConfig::default();
        assert!(c.validate().is_ok());
        let k = c.intrinsics();
        assert!((k.hfov_rad().to_degrees() - 79.0).abs() < 1e-9);
    }

    #[test]
    fn bad_values_are_named() {
        let c = CameraConfig {
            hfov_deg: 0.0,
            ..Default::default()
        };
        assert!(c.validate().unwrap_err().contains("hfov_deg"));
        let c = CameraConfig {
            max_depth_m: -1.0,
            ..Default::default()
        };
        assert!(c.validate().unwrap_err().contains("depth"));
    }
}
