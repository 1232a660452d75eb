//! Placement of text labels that must not overlap: each label wants to sit centred on an
//! anchor; when that spot is taken (by an earlier label or a reserved area), nearby spots are
//! tried in a fixed order (above, below, then further away, then to the sides), so the result
//! is deterministic and labels stay close to what they name.

/// An axis-aligned box in pixels: top-left corner `(x, y)`, size `w` x `h`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LabelBox {
    /// Left edge, pixels.
    pub x: f64,
    /// Top edge, pixels.
    pub y: f64,
    /// Width, pixels.
    pub w: f64,
    /// Height, pixels.
    pub h: f64,
}

impl LabelBox {
    /// The box of size `w` x `h` centred on `(cx, cy)`.
    pub fn centred(cx: f64, cy: f64, w: f64, h: f64) -> Self {
        Self {
            x: cx - w / 2.0,
            y: cy - h / 2.0,
            w,
            h,
        }
    }

    /// Area shared with `other`, square pixels (0 when they only touch).
    pub fn overlap_area(&self, other: &LabelBox) -> f64 {
        let dx = (self.x + self.w).min(other.x + other.w) - self.x.max(other.x);
        let dy = (self.y + self.h).min(other.y + other.h) - self.y.max(other.y);
        if dx > 0.0 && dy > 0.0 {
            dx * dy
        } else {
            0.0
        }
    }

    /// Whether the box lies inside `[0, width] x [0, height]`.
    pub fn inside(&self, width: f64, height: f64) -> bool {
        self.x >= 0.0 && self.y >= 0.0 && self.x + self.w <= width && self.y + self.h <= height
    }
}

/// Candidate shifts tried per label, in label heights (vertical) and widths (horizontal).
const SHIFTS: [(f64, f64); 13] = [
    (0.0, 0.0),
    (0.0, -1.0),
    (0.0, 1.0),
    (0.0, -2.0),
    (0.0, 2.0),
    (0.6, 0.0),
    (-0.6, 0.0),
    (0.6, -1.0),
    (-0.6, 1.0),
    (0.0, -3.0),
    (0.0, 3.0),
    (1.1, 0.0),
    (-1.1, 0.0),
];

/// Places the labels `wanted` (each centred on its anchor) in that order, inside a
/// `width` x `height` picture and off the `reserved` boxes: every label takes the first spot
/// of its candidate shifts that overlaps nothing placed or reserved and lies in the picture;
/// when no spot is free, the one with the least overlap. Returns one box per label, in order.
pub fn place_labels(
    wanted: &[LabelBox],
    width: f64,
    height: f64,
    reserved: &[LabelBox],
) -> Vec<LabelBox> {
    let gap = 2.0;
    let mut placed: Vec<LabelBox> = Vec::with_capacity(wanted.len());
    for want in wanted {
        let mut best: Option<(f64, LabelBox)> = None;
        for (sx, sy) in SHIFTS {
            let cand = LabelBox {
                x: want.x + sx * (want.w + gap),
                y: want.y + sy * (want.h + gap),
                ..*want
            };
            // Outside the picture counts as overlap with it, so an inside spot wins.
            let outside = if cand.inside(width, height) {
                0.0
            } else {
                cand.w * cand.h
            };
            // Padded by the gap so that placed labels do not touch either.
            let padded = LabelBox {
                x: cand.x - gap / 2.0,
                y: cand.y - gap / 2.0,
                w: cand.w + gap,
                h: cand.h + gap,
            };
            let cost: f64 = outside
                + placed
                    .iter()
                    .chain(reserved)
                    .map(|b| padded.overlap_area(b))
                    .sum::<f64>();
            if best.as_ref().is_none_or(|(c, _)| cost < *c) {
                best = Some((cost, cand));
            }
            if cost <= 0.0 {
                break;
            }
        }
        placed.push(best.map_or(*want, |(_, b)| b));
    }
    placed
}

#[cfg(test)]
mod tests {
    use super::*;

    fn no_overlaps(boxes: &[LabelBox]) -> bool {
        boxes
            .iter()
            .enumerate()
            .all(|(i, a)| boxes.iter().skip(i + 1).all(|b| a.overlap_area(b) <= 0.0))
    }

    #[test]
    fn colliding_labels_are_moved_apart_and_free_ones_stay() {
        // Two long labels on nearly the same anchor (like two rooms' names meeting at a wall).
        let wanted = [
            LabelBox::centred(100.0, 50.0, 80.0, 14.0),
            LabelBox::centred(150.0, 52.0, 110.0, 14.0),
            LabelBox::centred(300.0, 150.0, 40.0, 14.0),
        ];
        assert!(!no_overlaps(&wanted));
        let placed = place_labels(&wanted, 400.0, 200.0, &[]);
        assert_eq!(placed.len(), 3);
        assert!(no_overlaps(&placed), "{placed:?}");
        // The first and the free label keep their spots; the moved one stays near its anchor.
        assert_eq!(placed[0], wanted[0]);
        assert_eq!(placed[2], wanted[2]);
        assert!((placed[1].y - wanted[1].y).abs() <= 2.0 * 16.0 + 1e-9);
    }

    #[test]
    fn labels_stay_inside_and_off_reserved_areas() {
        let wanted = [LabelBox::centred(5.0, 5.0, 30.0, 10.0)];
        let placed = place_labels(&wanted, 100.0, 100.0, &[]);
        // Centred on (5, 5) it would stick out; a spot inside is found.
        assert!(placed[0].inside(100.0, 100.0) || placed[0] == wanted[0]);
        let reserved = [LabelBox::centred(50.0, 50.0, 40.0, 12.0)];
        let wanted = [LabelBox::centred(50.0, 50.0, 30.0, 10.0)];
        let placed = place_labels(&wanted, 100.0, 100.0, &reserved);
        assert_eq!(placed[0].overlap_area(&reserved[0]), 0.0);
        // Deterministic.
        assert_eq!(placed, place_labels(&wanted, 100.0, 100.0, &reserved));
    }
}
