//! Evidence strength: how well a real model could see an object, from its visibility.

use crate::config::VisibilityConfig;

/// Smooth step from 0 at `edge0` to 1 at `edge1` (cubic Hermite).
pub fn smoothstep(edge0: f64, edge1: f64, x: f64) -> f64 {
    if edge1 <= edge0 {
        return if x >= edge1 { 1.0 } else { 0.0 };
    }
    let t = ((x - edge0) / (edge1 - edge0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Evidence in `[0, 1]` (see [`VisibilityConfig`]): visible pixels, z-distance in metres and
/// occluded fraction in `[0, 1]`.
pub fn evidence(
    config: &VisibilityConfig,
    visible_px: f64,
    distance_m: f64,
    occluded_fraction: f64,
) -> f64 {
    let pixels = smoothstep(config.min_visible_px, config.full_visible_px, visible_px);
    let range = if distance_m <= config.near_range_m {
        1.0
    } else {
        (-(distance_m - config.near_range_m) / config.range_falloff_m.max(1e-9)).exp()
    };
    let occlusion = 1.0 - config.occlusion_weight * occluded_fraction.clamp(0.0, 1.0);
    (pixels * range * occlusion).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn evidence_falls_with_distance_pixels_and_occlusion() {
        let c = VisibilityConfig::default();
        let near = evidence(&c, 5000.0, 1.5, 0.0);
        assert_eq!(near, 1.0);
        assert!(evidence(&c, 5000.0, 6.0, 0.0) < near);
        assert!(evidence(&c, 5000.0, 9.0, 0.0) < evidence(&c, 5000.0, 6.0, 0.0));
        assert!(evidence(&c, 300.0, 1.5, 0.0) < near);
        assert_eq!(evidence(&c, 10.0, 1.5, 0.0), 0.0);
        assert!((evidence(&c, 5000.0, 1.5, 1.0) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn smoothstep_edges() {
        assert_eq!(smoothstep(0.0, 1.0, -1.0), 0.0);
        assert_eq!(smoothstep(0.0, 1.0, 0.5), 0.5);
        assert_eq!(smoothstep(0.0, 1.0, 2.0), 1.0);
        assert_eq!(smoothstep(1.0, 1.0, 1.0), 1.0);
    }
}
