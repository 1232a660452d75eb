//! Shading: light per face normal, distance falloff, procedural textures, edge lines and the
//! floor pattern. Small pure functions on `f32`, so that the renderer's inner loops stay cheap.

use crate::catalogue::Texture;

/// Direction towards the (fixed, distant) light in the world frame, unit length.
pub(crate) const LIGHT_DIR: [f32; 3] = [0.448_97, 0.249_43, 0.858_03];

/// Brightness of a surface facing away from the light.
const AMBIENT: f32 = 0.5;

/// Multiplier on colours inside the edge band of a face.
pub(crate) const EDGE_FACTOR: f32 = 0.6;

/// Width of the edge lines, pixels.
pub(crate) const EDGE_PX: f64 = 1.3;

/// Base colour of the ceiling.
pub(crate) const CEILING_RGB: [f32; 3] = [238.0, 236.0, 228.0];

/// Colour of pixels that see nothing at all.
pub(crate) const NOTHING_RGB: [u8; 3] = [0, 0, 0];

/// Floor colour outside every room.
pub(crate) const OUTSIDE_FLOOR_RGB: [u16; 3] = [110, 110, 110];

/// Brightness of a face with unit normal `n`: ambient plus a half-Lambert term, so that all
/// four side orientations of a box differ and tops are brightest.
pub(crate) fn face_light(n: [f32; 3]) -> f32 {
    let d = n[0] * LIGHT_DIR[0] + n[1] * LIGHT_DIR[1] + n[2] * LIGHT_DIR[2];
    AMBIENT + (1.0 - AMBIENT) * (0.5 + 0.5 * d)
}

/// Mild darkening with forward distance `t_m`.
pub(crate) fn distance_falloff(t_m: f64) -> f32 {
    1.0 / (1.0 + 0.04 * t_m as f32)
}

/// The pattern colour of a base colour: darker for light colours, lighter for dark ones.
pub(crate) fn pattern_colour(base: [u8; 3]) -> [u16; 3] {
    let [r, g, b] = base.map(f32::from);
    let luma = 0.299 * r + 0.587 * g + 0.114 * b;
    let offset = if luma > 90.0 { 0.0 } else { 80.0 };
    base.map(|c| (f32::from(c) * 0.6 + offset) as u16)
}

/// `floor` without a library call (exact for |x| < 2^31; larger values saturate).
#[inline]
pub(crate) fn fast_floor(x: f32) -> f32 {
    let i = x as i32 as f32;
    if i > x {
        i - 1.0
    } else {
        i
    }
}

/// Fractional part in `[0, 1)` (for |x| < 2^31).
#[inline]
fn fract(x: f32) -> f32 {
    x - fast_floor(x)
}

/// Weight of the pattern colour (0 = base colour, 1 = pattern colour) at surface coordinates
/// `(s_m, w_m)`: along a side face and up it, or `x` and `y` on a horizontal face.
pub(crate) fn pattern_weight(texture: Texture, s_m: f32, w_m: f32) -> f32 {
    match texture {
        Texture::Smooth => 0.0,
        Texture::Striped => {
            if fract(w_m * 8.0) < 0.5 {
                1.0
            } else {
                0.0
            }
        }
        Texture::Checkered => {
            let a = fast_floor(s_m * 7.0) as i64 + fast_floor(w_m * 7.0) as i64;
            if a.rem_euclid(2) == 0 {
                1.0
            } else {
                0.0
            }
        }
        Texture::WoodGrain => {
            // Wavy grain lines along s: a triangle wave bent by another one.
            let bend = (fract(s_m * 1.3) * 2.0 - 1.0).abs();
            let g = fract(w_m * 18.0 + bend * 1.7 + (s_m * 0.35));
            let tri = (g * 2.0 - 1.0).abs();
            0.55 * tri * tri
        }
        Texture::Dotted => {
            let du = fract(s_m * 9.0) - 0.5;
            let dv = fract(w_m * 9.0) - 0.5;
            if du * du + dv * dv < 0.09 {
                1.0
            } else {
                0.0
            }
        }
    }
}

/// Offset that makes tile coordinates positive, so that truncation is `floor` (valid for
/// houses within 2 km of the origin).
const TILE_OFFSET: f32 = 4096.0;

/// Whether [`pattern_weight`] of `texture` only takes the values 0 and 1.
pub(crate) fn is_two_tone(texture: Texture) -> bool {
    matches!(
        texture,
        Texture::Striped | Texture::Checkered | Texture::Dotted
    )
}

/// Floor tiles of 0.5 m: which of four looks the floor has at `(x_m, y_m)`: bit 0 is the
/// tile parity (alternate tiles slightly brighter), bit 1 a grout line `grout` wide (in tile
/// units; 0 draws none). See [`floor_tile_factor`].
#[inline]
pub(crate) fn floor_tile_state(x_m: f32, y_m: f32, grout: f32) -> usize {
    let tx = x_m * 2.0 + TILE_OFFSET;
    let ty = y_m * 2.0 + TILE_OFFSET;
    let ix = tx as i32;
    let iy = ty as i32;
    let parity = ((ix ^ iy) & 1) as usize;
    let fx = tx - ix as f32;
    let fy = ty - iy as f32;
    let g = fx.min(1.0 - fx).min(fy).min(1.0 - fy);
    parity | (usize::from(g < grout) << 1)
}

/// Brightness multiplier of a floor tile state ([`floor_tile_state`]).
pub(crate) fn floor_tile_factor(state: usize, grout_gain: f32) -> f32 {
    let f = if state & 1 == 1 { 1.01 } else { 0.96 };
    if state & 2 == 2 {
        f * grout_gain
    } else {
        f
    }
}

/// Grout width (tile units) and brightness for floor seen at forward depth `t_m` where one
/// pixel covers `pixel_m` metres: wider far away, faded out beyond 7 m.
pub(crate) fn floor_grout(t_m: f64, pixel_m: f64) -> (f32, f32) {
    if t_m >= 7.0 {
        return (0.0, 1.0);
    }
    let width_m = 0.01_f64.max(0.8 * pixel_m);
    ((width_m * 2.0) as f32, 0.86 + 0.02 * t_m as f32)
}

/// Converts a shaded colour to bytes.
pub(crate) fn to_u8(c: [f32; 3]) -> [u8; 3] {
    c.map(|x| ((x + 0.5) as i32).clamp(0, 255) as u8)
}

/// A brightness factor as fixed point with 8 fractional bits (saturating, `f >= 0`).
#[inline]
pub(crate) fn gain_q8(f: f32) -> u32 {
    (f * 256.0 + 0.5).max(0.0) as i32 as u32
}

/// `c` scaled by a fixed-point gain ([`gain_q8`]), saturated to bytes.
#[inline]
pub(crate) fn scale_rgb(c: [u16; 3], gain_q8: u32) -> [u8; 3] {
    c.map(|x| ((u32::from(x) * gain_q8 + 128) >> 8).min(255) as u8)
}

/// `a` blended towards `b` by a fixed-point weight `w_q8` in `0..=256`.
#[inline]
pub(crate) fn mix_q8(a: [u16; 3], b: [u16; 3], w_q8: u32) -> [u16; 3] {
    let w = w_q8.min(256);
    let mut out = [0u16; 3];
    for ((o, &x), &y) in out.iter_mut().zip(a.iter()).zip(b.iter()) {
        *o = ((u32::from(x) * (256 - w) + u32::from(y) * w + 128) >> 8) as u16;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn light_dir_is_unit() {
        let l = LIGHT_DIR;
        let n = (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]).sqrt();
        assert!((n - 1.0).abs() < 1e-4, "{n}");
    }

    #[test]
    fn tops_are_brighter_than_sides_and_sides_differ() {
        let top = face_light([0.0, 0.0, 1.0]);
        let sides = [
            face_light([1.0, 0.0, 0.0]),
            face_light([-1.0, 0.0, 0.0]),
            face_light([0.0, 1.0, 0.0]),
            face_light([0.0, -1.0, 0.0]),
        ];
        for s in sides {
            assert!(top > s);
        }
        for i in 0..4 {
            for j in 0..i {
                assert!((sides[i] - sides[j]).abs() > 0.03);
            }
        }
        assert!(distance_falloff(8.0) < distance_falloff(1.0));
    }

    #[test]
    fn patterns_vary_over_the_surface_and_smooth_does_not() {
        for tex in [
            Texture::Striped,
            Texture::Checkered,
            Texture::WoodGrain,
            Texture::Dotted,
        ] {
            let mut lo = f32::MAX;
            let mut hi = f32::MIN;
            for i in 0..50 {
                for j in 0..50 {
                    let w = pattern_weight(tex, i as f32 * 0.013, j as f32 * 0.011);
                    lo = lo.min(w);
                    hi = hi.max(w);
                }
            }
            assert!(hi - lo > 0.3, "{tex:?} {lo} {hi}");
        }
        assert_eq!(pattern_weight(Texture::Smooth, 0.3, 0.7), 0.0);
        for tex in Texture::ALL.iter().copied().filter(|&t| is_two_tone(t)) {
            for i in 0..200 {
                let w = pattern_weight(tex, i as f32 * 0.017, i as f32 * 0.023);
                assert!(w == 0.0 || w == 1.0, "{tex:?} {w}");
            }
        }
        // Dark colours get a lighter pattern, light ones a darker one.
        assert!(pattern_colour([30, 30, 30])[0] > 30);
        assert!(pattern_colour([200, 200, 200])[0] < 200);
    }

    #[test]
    fn floor_has_tiles_and_grout() {
        let (g, gain) = floor_grout(1.0, 0.002);
        let tile = |x: f32, y: f32| floor_tile_factor(floor_tile_state(x, y, g), gain);
        let a = tile(0.25, 0.25);
        let b = tile(0.75, 0.25);
        let grout = tile(0.501, 0.25);
        // Negative coordinates tile the same way.
        assert_eq!(tile(-0.25, 0.25), b);
        assert!((a - b).abs() > 0.02);
        assert!(grout < a.min(b));
        // Far away no grout is drawn.
        let (g, _) = floor_grout(8.0, 0.02);
        assert_eq!(
            floor_tile_state(0.501, 0.25, g),
            floor_tile_state(0.6, 0.25, g)
        );
        for x in [-3.7f32, -1.0, -0.2, 0.0, 0.5, 2.0, 7.9] {
            assert_eq!(fast_floor(x), x.floor());
        }
    }
}

#[cfg(test)]
mod fixed_point_tests {
    use super::*;

    #[test]
    fn fixed_point_colour_math() {
        assert_eq!(scale_rgb([200, 100, 0], gain_q8(0.5)), [100, 50, 0]);
        assert_eq!(scale_rgb([200, 100, 0], gain_q8(2.0)), [255, 200, 0]);
        assert_eq!(
            mix_q8([0, 100, 200], [200, 100, 0], gain_q8(0.5)),
            [100, 100, 100]
        );
        assert_eq!(mix_q8([10, 20, 30], [200, 100, 0], 0), [10, 20, 30]);
        assert_eq!(to_u8([300.0, -4.0, 12.4]), [255, 0, 12]);
    }
}
