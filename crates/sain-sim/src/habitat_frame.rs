//! Habitat's GPS and compass: the odometry habitat-lab's sensors report when the episode's
//! start sits at a given pose in habitat's world frame.
//!
//! Habitat's world frame has `y` up, and an agent at heading 0 faces `-z`. habitat-sim holds
//! the agent's position and rotation in float32. habitat-lab's GPS sensor subtracts the
//! float32 start position from the float32 agent position (a float32 difference) and rotates
//! it by the inverse of the episode's start rotation (float64 quaternions); its compass sensor
//! takes the heading of the agent's rotation relative to the start rotation. Both report
//! float32. The quaternion products here are written term by term as numpy-quaternion
//! computes them, so that a native run reads the same bits as a run through habitat.

use glam::DVec2;
use sain_types::Pose2;
use serde::{Deserialize, Serialize};

/// The episode's start pose in habitat's world frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HabitatStart {
    /// Start position `[x, y, z]` in habitat's world frame, metres (`y` up).
    pub position_m: [f64; 3],
    /// Start heading about habitat's `y` axis, radians (0 faces `-z`; positive turns left).
    pub yaw_rad: f64,
}

/// A quaternion `w + xi + yj + zk` in float64.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Quaternion {
    w: f64,
    x: f64,
    y: f64,
    z: f64,
}

impl Quaternion {
    /// The rotation by `yaw_rad` about `+y`.
    fn about_y(yaw_rad: f64) -> Self {
        let half_rad = yaw_rad / 2.0;
        Self {
            w: half_rad.cos(),
            x: 0.0,
            y: half_rad.sin(),
            z: 0.0,
        }
    }

    /// Each component rounded to float32, as habitat-sim stores a rotation.
    fn to_f32_components(self) -> Self {
        let round = |v: f64| f64::from(v as f32);
        Self {
            w: round(self.w),
            x: round(self.x),
            y: round(self.y),
            z: round(self.z),
        }
    }

    /// Hamilton product `self * other`.
    fn mul(self, o: Self) -> Self {
        let q = self;
        Self {
            w: q.w * o.w - q.x * o.x - q.y * o.y - q.z * o.z,
            x: q.w * o.x + q.x * o.w + q.y * o.z - q.z * o.y,
            y: q.w * o.y - q.x * o.z + q.y * o.w + q.z * o.x,
            z: q.w * o.z + q.x * o.y - q.y * o.x + q.z * o.w,
        }
    }

    /// The conjugate over the squared norm.
    fn inverse(self) -> Self {
        let norm = self.w * self.w + self.x * self.x + self.y * self.y + self.z * self.z;
        Self {
            w: self.w / norm,
            x: -self.x / norm,
            y: -self.y / norm,
            z: -self.z / norm,
        }
    }

    /// `v` rotated: the vector part of `self * (0, v) * self^-1`.
    fn rotate(self, v: [f64; 3]) -> [f64; 3] {
        let pure = Self {
            w: 0.0,
            x: v[0],
            y: v[1],
            z: v[2],
        };
        let r = self.mul(pure).mul(self.inverse());
        [r.x, r.y, r.z]
    }
}

impl HabitatStart {
    /// The start at habitat's origin, facing `-z`.
    pub const ORIGIN: Self = Self {
        position_m: [0.0, 0.0, 0.0],
        yaw_rad: 0.0,
    };

    /// Checks that every value is finite; the error names the field.
    pub fn validate(&self) -> Result<(), String> {
        if !self.position_m.iter().all(|v| v.is_finite()) {
            return Err(format!(
                "habitat_start.position_m must be finite, got {:?}",
                self.position_m
            ));
        }
        if !self.yaw_rad.is_finite() {
            return Err(format!(
                "habitat_start.yaw_rad must be finite, got {}",
                self.yaw_rad
            ));
        }
        Ok(())
    }

    /// The float32 position and rotation habitat-sim holds for an agent at `relative`, its
    /// pose in the start frame (x forward, y left, yaw counter-clockwise).
    fn agent_state(&self, relative: Pose2) -> ([f32; 3], Quaternion) {
        let [x0_m, y0_m, z0_m] = self.position_m;
        let (cos, sin) = (self.yaw_rad.cos(), self.yaw_rad.sin());
        // The start frame in habitat's axes: right is +x, forward is -z.
        let right_m = -relative.position_m.y;
        let back_m = -relative.position_m.x;
        let x_m = x0_m + (cos * right_m + sin * back_m);
        let z_m = z0_m + (-sin * right_m + cos * back_m);
        let rotation = Quaternion::about_y(self.yaw_rad + relative.yaw_rad).to_f32_components();
        ([x_m as f32, y0_m as f32, z_m as f32], rotation)
    }

    /// GPS `[forward, right]` (metres) and compass (radians, counter-clockwise) as
    /// habitat-lab's sensors report them for an agent at `relative` (see
    /// [`HabitatStart::agent_state`]).
    pub fn gps_compass(&self, relative: Pose2) -> ([f32; 2], f32) {
        let (position_m, rotation_world_agent) = self.agent_state(relative);
        let origin_m = self.position_m.map(|v| v as f32);
        let delta_m = [
            f64::from(position_m[0] - origin_m[0]),
            f64::from(position_m[1] - origin_m[1]),
            f64::from(position_m[2] - origin_m[2]),
        ];
        let rotation_world_start = Quaternion::about_y(self.yaw_rad);
        let local_m = rotation_world_start.inverse().rotate(delta_m);
        let gps = [(-local_m[2]) as f32, local_m[0] as f32];
        let heading = rotation_world_agent
            .inverse()
            .mul(rotation_world_start)
            .rotate([0.0, 0.0, -1.0]);
        let compass_rad = heading[0].atan2(-heading[2]) as f32;
        (gps, compass_rad)
    }

    /// The odometry pose (x forward, y left, yaw) of those readings, as the habitat adapters
    /// read them: `(gps[0], -gps[1], compass)`.
    pub fn odometry(&self, relative: Pose2) -> Pose2 {
        let (gps, compass_rad) = self.gps_compass(relative);
        Pose2::new(
            DVec2::new(f64::from(gps[0]), -f64::from(gps[1])),
            f64::from(compass_rad),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(x_m: f64, y_m: f64, yaw_rad: f64) -> Pose2 {
        Pose2::new(DVec2::new(x_m, y_m), yaw_rad)
    }

    #[test]
    fn the_start_reads_as_the_origin() {
        let start = HabitatStart {
            position_m: [3.7, 0.17, -8.3],
            yaw_rad: 2.1,
        };
        let odometry = start.odometry(Pose2::default());
        assert_eq!(odometry.position_m, DVec2::ZERO);
        assert!(odometry.yaw_rad.abs() < 1e-6, "{}", odometry.yaw_rad);
    }

    #[test]
    fn readings_follow_the_start_frame_within_float32() {
        for start in [
            HabitatStart::ORIGIN,
            HabitatStart {
                position_m: [3.7, 0.17, -8.3],
                yaw_rad: 2.1,
            },
            HabitatStart {
                position_m: [-41.25, 1.5, 17.9],
                yaw_rad: -2.9,
            },
        ] {
            for relative in [
                pose(1.0, 0.0, 0.0),
                pose(0.0, 1.0, 0.5),
                pose(-2.75, 3.5, -3.0),
            ] {
                let odometry = start.odometry(relative);
                let error_m = (odometry.position_m - relative.position_m).length();
                // A float32 position near 40 m is good to a few micrometres.
                assert!(error_m < 2e-5, "{start:?} {relative:?}: {error_m}");
                let error_rad =
                    sain_types::pose::wrap_angle_rad(odometry.yaw_rad - relative.yaw_rad);
                assert!(
                    error_rad.abs() < 1e-6,
                    "{start:?} {relative:?}: {error_rad}"
                );
            }
        }
    }

    #[test]
    fn far_from_the_origin_the_readings_differ_from_a_rounded_pose() {
        let start = HabitatStart {
            position_m: [3.7, 0.17, -8.3],
            yaw_rad: 2.1,
        };
        let round = |v: f64| f64::from(v as f32);
        let differing = (1..200)
            .map(|i| {
                pose(
                    0.25 * f64::from(i % 20),
                    0.1 * f64::from(i / 20),
                    0.3 * f64::from(i),
                )
            })
            .filter(|p| {
                let odometry = start.odometry(*p);
                odometry.position_m.x != round(p.position_m.x)
                    || odometry.position_m.y != round(p.position_m.y)
            })
            .count();
        assert!(differing > 50, "{differing}");
    }

    #[test]
    fn non_finite_values_are_named() {
        let start = HabitatStart {
            position_m: [0.0, f64::NAN, 0.0],
            yaw_rad: 0.0,
        };
        assert!(start.validate().unwrap_err().contains("position_m"));
        let start = HabitatStart {
            yaw_rad: f64::INFINITY,
            ..HabitatStart::ORIGIN
        };
        assert!(start.validate().unwrap_err().contains("yaw_rad"));
    }
}
