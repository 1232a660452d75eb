//! A slow, obviously correct per-pixel ray caster for testing the renderer: one 3D ray per
//! pixel against every solid (slab test in x, y, z; a circle's quadratic plus a z slab), the
//! floor and the ceiling.

use glam::{DVec2, DVec3};
use sain_types::{CameraConfig, Pose2};

use crate::geometry::Footprint;
use crate::house::{House, SolidOwner};

/// The first hit of the ray through pixel `(u, v)`: z-depth (unclipped, infinite for
/// nothing) and instance id.
pub(crate) fn cast_pixel(
    house: &House,
    camera: &CameraConfig,
    pose: Pose2,
    u: u32,
    v: u32,
) -> (f64, u32) {
    let k = camera.intrinsics();
    let world_from_camera = pose.world_from_camera(camera.sensor_height_m);
    let [x, y, z] = k.ray_direction(u, v);
    let dir = world_from_camera.transform_vector3(DVec3::new(x, y, z));
    let origin = world_from_camera.translation;
    // Since the camera-frame direction has z = 1, the ray parameter is the z-depth.
    let mut best = (f64::INFINITY, 0u32);
    for plane_z in [0.0, house.ceiling_height_m] {
        if dir.z != 0.0 {
            let t = (plane_z - origin.z) / dir.z;
            if t > 0.0 && t < best.0 {
                best = (t, 0);
            }
        }
    }
    for solid in house.solids() {
        let p = solid.prism;
        let (mut t0, mut t1) = match slab_1d(origin.z, dir.z, p.z_min_m, p.z_max_m) {
            Some(r) => r,
            None => continue,
        };
        match p.footprint {
            Footprint::Rect(r) => {
                let Some((a0, a1)) = slab_1d(origin.x, dir.x, r.min.x, r.max.x) else {
                    continue;
                };
                let Some((b0, b1)) = slab_1d(origin.y, dir.y, r.min.y, r.max.y) else {
                    continue;
                };
                t0 = t0.max(a0).max(b0);
                t1 = t1.min(a1).min(b1);
            }
            Footprint::Circle { centre, radius_m } => {
                let o = DVec2::new(origin.x, origin.y) - centre;
                let d = DVec2::new(dir.x, dir.y);
                let a = d.dot(d);
                let b = 2.0 * o.dot(d);
                let c = o.dot(o) - radius_m * radius_m;
                let disc = b * b - 4.0 * a * c;
                if a == 0.0 || disc < 0.0 {
                    continue;
                }
                let s = disc.sqrt();
                t0 = t0.max((-b - s) / (2.0 * a));
                t1 = t1.min((-b + s) / (2.0 * a));
            }
        }
        if t0 <= t1 && t1 > 0.0 {
            let t = t0.max(0.0);
            if t < best.0 {
                let id = match solid.owner {
                    SolidOwner::Wall => 0,
                    SolidOwner::Object(id) => id.0,
                };
                best = (t, id);
            }
        }
    }
    best
}

/// Parameter range of `o + t d` inside `[lo, hi]`.
fn slab_1d(o: f64, d: f64, lo: f64, hi: f64) -> Option<(f64, f64)> {
    if d == 0.0 {
        return (o >= lo && o <= hi).then_some((f64::NEG_INFINITY, f64::INFINITY));
    }
    let a = (lo - o) / d;
    let b = (hi - o) / d;
    Some((a.min(b), a.max(b)))
}
