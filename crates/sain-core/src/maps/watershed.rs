//! Priority-flood watershed with integer priorities, and regional-maxima markers.
//!
//! The flood (Beucher and Meyer's algorithm, as in scikit-image's `watershed`) grows every
//! marker into its basin: cells leave a bucket queue in order of increasing priority (FIFO
//! within a level), and each unlabelled neighbour inside the mask takes the label of the cell
//! that reached it first. With priorities of "maximum distance minus distance to obstacles",
//! basins grow outwards from room centres and meet at the narrowest passages.

use std::collections::VecDeque;

use super::grid::RING_8;
use super::{Grid, MapError};

fn check_same_size<A, B>(a: &Grid<A>, b: &Grid<B>) -> Result<(), MapError> {
    if a.width_cells() != b.width_cells() || a.height_cells() != b.height_cells() {
        return Err(MapError::GridSizeMismatch {
            width_cells: a.width_cells(),
            height_cells: a.height_cells(),
            expected: a.as_slice().len(),
            actual: b.as_slice().len(),
        });
    }
    Ok(())
}

/// Labels (1, 2, ...) the regional maxima of `values` inside `mask`: 8-connected plateaus of
/// equal value with no higher neighbour inside the mask. Returns the labels (0 elsewhere) and
/// their number.
pub fn regional_maxima(
    values: &Grid<u16>,
    mask: &Grid<bool>,
) -> Result<(Grid<u32>, u32), MapError> {
    check_same_size(values, mask)?;
    let (w, h) = (values.width_cells() as i64, values.height_cells() as i64);
    let v = values.as_slice();
    let m = mask.as_slice();
    let n = v.len();
    let mut labels = vec![0u32; n];
    let mut visited = vec![false; n];
    let mut count = 0u32;
    let mut plateau: Vec<usize> = Vec::new();
    let mut stack: Vec<usize> = Vec::new();
    // Cells with a strictly higher neighbour cannot start a maximum plateau.
    let mut lower = vec![false; n];
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            if m.get(i) != Some(&true) {
                continue;
            }
            let vi = v.get(i).copied().unwrap_or(0);
            let higher = RING_8.iter().any(|&(dx, dy)| {
                let (nx, ny) = (x + dx, y + dy);
                if nx < 0 || ny < 0 || nx >= w || ny >= h {
                    return false;
                }
                let j = (ny * w + nx) as usize;
                m.get(j) == Some(&true) && v.get(j).copied().unwrap_or(0) > vi
            });
            if let Some(l) = lower.get_mut(i) {
                *l = higher;
            }
        }
    }
    for start in 0..n {
        if visited.get(start) != Some(&false)
            || m.get(start) != Some(&true)
            || lower.get(start) == Some(&true)
        {
            continue;
        }
        let level = v.get(start).copied().unwrap_or(0);
        plateau.clear();
        stack.clear();
        stack.push(start);
        if let Some(f) = visited.get_mut(start) {
            *f = true;
        }
        let mut is_max = true;
        while let Some(i) = stack.pop() {
            plateau.push(i);
            let (x, y) = (i as i64 % w, i as i64 / w);
            for (dx, dy) in RING_8 {
                let (nx, ny) = (x + dx, y + dy);
                if nx < 0 || ny < 0 || nx >= w || ny >= h {
                    continue;
                }
                let j = (ny * w + nx) as usize;
                if m.get(j) != Some(&true) {
                    continue;
                }
                let vj = v.get(j).copied().unwrap_or(0);
                if vj > level {
                    is_max = false;
                } else if vj == level && visited.get(j) == Some(&false) {
                    if let Some(f) = visited.get_mut(j) {
                        *f = true;
                    }
                    stack.push(j);
                }
            }
        }
        if is_max {
            count += 1;
            for &i in &plateau {
                if let Some(l) = labels.get_mut(i) {
                    *l = count;
                }
            }
        }
    }
    Ok((Grid::from_raw(*values.geometry(), labels)?, count))
}

/// Grows the non-zero `labels` (markers) over the cells of `mask`, in order of increasing
/// `priority`, 4-connected. Cells of the mask that no marker reaches stay 0; cells outside
/// the mask are left as they are.
pub fn priority_flood(
    priority: &Grid<u16>,
    mask: &Grid<bool>,
    labels: &mut Grid<u32>,
) -> Result<(), MapError> {
    check_same_size(priority, mask)?;
    check_same_size(priority, labels)?;
    let (w, h) = (
        priority.width_cells() as i64,
        priority.height_cells() as i64,
    );
    let p = priority.as_slice();
    let m = mask.as_slice();
    let max_level = p.iter().copied().max().unwrap_or(0) as usize;
    let mut buckets: Vec<VecDeque<u32>> = vec![VecDeque::new(); max_level + 1];
    let lab = labels.as_mut_slice();
    for (i, &l) in lab.iter().enumerate() {
        if l != 0 {
            let level = p.get(i).copied().unwrap_or(0) as usize;
            if let Some(b) = buckets.get_mut(level) {
                b.push_back(i as u32);
            }
        }
    }
    let mut level = 0usize;
    while level <= max_level {
        let Some(i) = buckets.get_mut(level).and_then(|b| b.pop_front()) else {
            level += 1;
            continue;
        };
        let i = i as usize;
        let l = lab.get(i).copied().unwrap_or(0);
        let (x, y) = (i as i64 % w, i as i64 / w);
        for (dx, dy) in RING_8 {
            let (nx, ny) = (x + dx, y + dy);
            if nx < 0 || ny < 0 || nx >= w || ny >= h {
                continue;
            }
            let j = (ny * w + nx) as usize;
            if m.get(j) != Some(&true) || lab.get(j) != Some(&0) {
                continue;
            }
            if let Some(t) = lab.get_mut(j) {
                *t = l;
            }
            let pj = (p.get(j).copied().unwrap_or(0) as usize).max(level);
            if let Some(b) = buckets.get_mut(pj) {
                b.push_back(j as u32);
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::maps::distance::chamfer_distance;
    use crate::maps::{CellIndex, GridGeometry};
    use glam::DVec2;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        #[test]
        fn flooding_from_the_maxima_labels_all_free_space(
            rects in proptest::collection::vec((0u32..30, 0u32..30, 2u32..12, 2u32..12), 1..5)
        ) {
            let g = GridGeometry::new(0.05, DVec2::ZERO, 40, 40).unwrap();
            let mut free = Grid::filled(g, false);
            for &(x, y, w, h) in &rects {
                for yy in y..(y + h).min(40) {
                    for xx in x..(x + w).min(40) {
                        *free.get_mut(CellIndex::new(xx, yy)).unwrap() = true;
                    }
                }
            }
            let d = chamfer_distance(&free);
            let (mut labels, n) = regional_maxima(&d, &free).unwrap();
            prop_assert!(n >= 1);
            let max_d = *d.as_slice().iter().max().unwrap();
            let prio = Grid::from_raw(g, d.as_slice().iter().map(|v| max_d - v).collect()).unwrap();
            priority_flood(&prio, &free, &mut labels).unwrap();
            for (l, f) in labels.as_slice().iter().zip(free.as_slice()) {
                // Every free cell is reached (each component holds a maximum); no other is.
                prop_assert_eq!(*l != 0, *f);
                prop_assert!(*l <= n);
            }
        }
    }

    #[test]
    fn two_basins_meet_at_the_ridge() {
        // A 1D profile with two valleys (priority minima) at x = 2 and x = 8, ridge at x = 6.
        let g = GridGeometry::new(1.0, DVec2::ZERO, 11, 1).unwrap();
        let prio = Grid::from_raw(g, vec![3, 2, 0, 2, 4, 6, 7, 3, 0, 2, 5]).unwrap();
        let mask = Grid::filled(g, true);
        let mut labels = Grid::filled(g, 0u32);
        *labels.get_mut(CellIndex::new(2, 0)).unwrap() = 1;
        *labels.get_mut(CellIndex::new(8, 0)).unwrap() = 2;
        priority_flood(&prio, &mask, &mut labels).unwrap();
        assert_eq!(labels.as_slice(), &[1, 1, 1, 1, 1, 1, 2, 2, 2, 2, 2]);
    }

    #[test]
    fn maxima_are_plateaus_without_higher_neighbours() {
        let g = GridGeometry::new(1.0, DVec2::ZERO, 7, 1).unwrap();
        let v = Grid::from_raw(g, vec![1, 3, 3, 2, 5, 1, 5]).unwrap();
        let mut mask = Grid::filled(g, true);
        *mask.get_mut(CellIndex::new(5, 0)).unwrap() = false;
        let (labels, n) = regional_maxima(&v, &mask).unwrap();
        assert_eq!(n, 3);
        assert_eq!(labels.as_slice(), &[0, 1, 1, 0, 2, 0, 3]);
    }
}
