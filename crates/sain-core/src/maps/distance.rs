//! Chamfer (3-4) distance transform: distance from every free cell to the nearest non-free
//! cell, in thirds of a cell (3 per straight step, 4 per diagonal step).
//!
//! Cells outside the grid count as non-free. The 3-4 chamfer overestimates Euclidean
//! distance by at most about 8 %, which is plenty for room segmentation and clearance.

use super::Grid;

/// Distance units per cell of straight step.
pub const CHAMFER_UNITS_PER_CELL: u16 = 3;

/// Chamfer distance of every cell to the nearest cell where `free` is false (0 there).
///
/// ```
/// use glam::DVec2;
/// use sain_core::{Grid, GridGeometry};
/// use sain_core::maps::distance::chamfer_distance;
/// // A free 7 x 7 square: the middle row counts straight steps to the border.
/// let g = GridGeometry::new(0.05, DVec2::ZERO, 7, 7).unwrap();
/// let free = Grid::filled(g, true);
/// let d = chamfer_distance(&free);
/// assert_eq!(&d.as_slice()[21..28], &[3, 6, 9, 12, 9, 6, 3]);
/// ```
pub fn chamfer_distance(free: &Grid<bool>) -> Grid<u16> {
    let (w, h) = (free.width_cells() as usize, free.height_cells() as usize);
    // A padded buffer with a border of zeros: the border is "not free".
    let pw = w + 2;
    let mut d = vec![0u16; pw * (h + 2)];
    const INF: u16 = u16::MAX / 2;
    for (y, row) in free.as_slice().chunks(w.max(1)).enumerate() {
        if let Some(out) = d.get_mut((y + 1) * pw + 1..(y + 1) * pw + 1 + w) {
            for (o, &f) in out.iter_mut().zip(row) {
                *o = if f { INF } else { 0 };
            }
        }
    }
    // Forward pass: each row from the row above (NW, N, NE) and the left neighbour.
    for y in 1..=h {
        let (above, rest) = d.split_at_mut(y * pw);
        let (Some(up), Some(cur)) = (above.get((y - 1) * pw..y * pw), rest.get_mut(..pw)) else {
            continue;
        };
        for x in 1..=w {
            let (Some(&c), Some(&l), Some(&nw), Some(&n), Some(&ne)) = (
                cur.get(x),
                cur.get(x - 1),
                up.get(x - 1),
                up.get(x),
                up.get(x + 1),
            ) else {
                continue;
            };
            if c == 0 {
                continue;
            }
            let best = c
                .min(l.saturating_add(3))
                .min(n.saturating_add(3))
                .min(nw.saturating_add(4))
                .min(ne.saturating_add(4));
            if let Some(v) = cur.get_mut(x) {
                *v = best;
            }
        }
    }
    // Backward pass: each row from the row below (SW, S, SE) and the right neighbour.
    for y in (1..=h).rev() {
        let (head, below) = d.split_at_mut((y + 1) * pw);
        let (Some(cur), Some(down)) = (head.get_mut(y * pw..), below.get(..pw)) else {
            continue;
        };
        for x in (1..=w).rev() {
            let (Some(&c), Some(&r), Some(&sw), Some(&s), Some(&se)) = (
                cur.get(x),
                cur.get(x + 1),
                down.get(x - 1),
                down.get(x),
                down.get(x + 1),
            ) else {
                continue;
            };
            if c == 0 {
                continue;
            }
            let best = c
                .min(r.saturating_add(3))
                .min(s.saturating_add(3))
                .min(sw.saturating_add(4))
                .min(se.saturating_add(4));
            if let Some(v) = cur.get_mut(x) {
                *v = best;
            }
        }
    }
    let mut out = Vec::with_capacity(w * h);
    for y in 1..=h {
        out.extend_from_slice(d.get(y * pw + 1..y * pw + 1 + w).unwrap_or(&[]));
    }
    Grid::from_raw(*free.geometry(), out).unwrap_or_else(|_| Grid::filled(*free.geometry(), 0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::maps::{CellIndex, GridGeometry};
    use glam::DVec2;

    #[test]
    fn distance_in_a_square_peaks_in_the_middle() {
        let g = GridGeometry::new(0.05, DVec2::ZERO, 21, 21).unwrap();
        let mut free = Grid::filled(g, true);
        *free.get_mut(CellIndex::new(0, 0)).unwrap() = false;
        let d = chamfer_distance(&free);
        assert_eq!(d.get(CellIndex::new(0, 0)), Some(&0));
        assert_eq!(d.get(CellIndex::new(10, 10)), Some(&33));
        // Diagonal to the blocked corner, two straight steps from the border.
        assert_eq!(d.get(CellIndex::new(1, 1)), Some(&4));
        let max = *d.as_slice().iter().max().unwrap();
        assert_eq!(max, 33);
    }
}
