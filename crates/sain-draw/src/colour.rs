//! Colours and colour ramps.

/// An RGB colour.
pub type Rgb = [u8; 3];

/// `a` mixed with `b`, weight `t` in `[0, 1]` on `b` (non-finite `t` gives `a`).
pub fn mix(a: Rgb, b: Rgb, t: f64) -> Rgb {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let m = |x: u8, y: u8| (f64::from(x) + (f64::from(y) - f64::from(x)) * t).round() as u8;
    [m(a[0], b[0]), m(a[1], b[1]), m(a[2], b[2])]
}

/// `c` moved towards white by `amount` in `[0, 1]`.
pub fn lighten(c: Rgb, amount: f64) -> Rgb {
    mix(c, [255, 255, 255], amount)
}

/// `c` scaled by `factor` in `[0, 1]` (towards black).
pub fn darken(c: Rgb, factor: f64) -> Rgb {
    mix([0, 0, 0], c, factor)
}

/// A stable, well-spread colour for an id (every channel at least 64, so never black).
pub fn id_colour(id: u32) -> Rgb {
    let mut h = id.wrapping_add(1).wrapping_mul(2_654_435_761);
    h ^= h >> 15;
    [
        (h & 0xff) as u8 | 0x40,
        ((h >> 8) & 0xff) as u8 | 0x40,
        ((h >> 16) & 0xff) as u8 | 0x40,
    ]
}

/// Blue (0) to red (1) through green.
pub fn heat(t: f32) -> Rgb {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let r = (255.0 * (2.0 * t).min(1.0)) as u8;
    let g = (255.0 * (1.0 - (2.0 * t - 1.0).abs())) as u8;
    let b = (255.0 * (1.0 - 2.0 * t).max(0.0)) as u8;
    [r, g, b]
}

/// A perceptually ordered ramp (viridis stops) from yellow (0, near) to dark violet (1, far).
pub fn depth_ramp(t: f64) -> Rgb {
    const STOPS: [Rgb; 5] = [
        [253, 231, 37],
        [94, 201, 98],
        [33, 145, 140],
        [59, 82, 139],
        [68, 1, 84],
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let (Some(a), Some(b)) = (STOPS.get(i), STOPS.get(i + 1)) else {
        return STOPS[0];
    };
    mix(*a, *b, x - i as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mixing_and_ramps() {
        assert_eq!(mix([0, 0, 0], [200, 100, 50], 0.5), [100, 50, 25]);
        assert_eq!(mix([10, 10, 10], [200, 100, 50], f64::NAN), [10, 10, 10]);
        assert_eq!(lighten([0, 0, 0], 1.0), [255, 255, 255]);
        assert_eq!(darken([200, 100, 50], 0.5), [100, 50, 25]);
        assert_ne!(id_colour(1), id_colour(2));
        assert!(id_colour(7).iter().all(|c| *c >= 0x40));
        assert_eq!(heat(0.0), [0, 0, 255]);
        assert_eq!(heat(1.0), [255, 0, 0]);
        assert_eq!(depth_ramp(0.0), [253, 231, 37]);
        assert_eq!(depth_ramp(1.0), [68, 1, 84]);
        assert_eq!(depth_ramp(2.0), depth_ramp(1.0));
    }
}
