//! Zhang-Suen thinning of a binary grid to a one-cell-wide skeleton.
//!
//! T. Y. Zhang and C. Y. Suen, "A fast parallel algorithm for thinning digital patterns",
//! CACM 1984. Only border cells are ever examined (a queue of candidates), so the cost grows
//! with the area removed rather than with area times iterations. A final pass removes the
//! remaining redundant "staircase" cells (simple cells that are not end points), so that the skeleton is one cell
//! wide; every removal keeps 8-connectivity.

use super::grid::RING_8;
use super::Grid;

/// Neighbour bits, clockwise from north: N, NE, E, SE, S, SW, W, NW (row index grows south).
struct Tables {
    step1: [bool; 256],
    step2: [bool; 256],
    simple: [bool; 256],
}

const fn bit(code: usize, k: usize) -> usize {
    (code >> k) & 1
}

const fn transitions(code: usize) -> usize {
    let mut a = 0;
    let mut k = 0;
    while k < 8 {
        if bit(code, k) == 0 && bit(code, (k + 1) % 8) == 1 {
            a += 1;
        }
        k += 1;
    }
    a
}

const fn components_8(code: usize) -> usize {
    // Union-find over the foreground neighbours, 8-adjacent when their offsets differ by at
    // most one on both axes.
    let mut parent = [0usize, 1, 2, 3, 4, 5, 6, 7];
    let mut i = 0;
    while i < 8 {
        let mut j = i + 1;
        while j < 8 {
            if bit(code, i) == 1 && bit(code, j) == 1 {
                let dx = RING_8[i].0 - RING_8[j].0;
                let dy = RING_8[i].1 - RING_8[j].1;
                if dx >= -1 && dx <= 1 && dy >= -1 && dy <= 1 {
                    let mut a = i;
                    while parent[a] != a {
                        a = parent[a];
                    }
                    let mut b = j;
                    while parent[b] != b {
                        b = parent[b];
                    }
                    if a != b {
                        parent[a] = b;
                    }
                }
            }
            j += 1;
        }
        i += 1;
    }
    let mut n = 0;
    let mut k = 0;
    while k < 8 {
        if bit(code, k) == 1 && parent[k] == k {
            n += 1;
        }
        k += 1;
    }
    n
}

const fn build_tables() -> Tables {
    let mut t = Tables {
        step1: [false; 256],
        step2: [false; 256],
        simple: [false; 256],
    };
    let mut code = 0;
    while code < 256 {
        let b = (code as u32).count_ones() as usize;
        let a = transitions(code);
        let (p2, p4, p6, p8) = (bit(code, 0), bit(code, 2), bit(code, 4), bit(code, 6));
        let base = b >= 2 && b <= 6 && a == 1;
        t.step1[code] = base && p2 * p4 * p6 == 0 && p4 * p6 * p8 == 0;
        t.step2[code] = base && p2 * p4 * p8 == 0 && p2 * p6 * p8 == 0;
        let has_4_background = p2 == 0 || p4 == 0 || p6 == 0 || p8 == 0;
        t.simple[code] = components_8(code) == 1 && has_4_background && b >= 2;
        code += 1;
    }
    t
}

static TABLES: Tables = build_tables();

/// A binary image with a one-cell background border, so neighbour reads never leave it.
struct Padded {
    pw: usize,
    px: Vec<u8>,
    offsets: [isize; 8],
}

impl Padded {
    fn new(width: usize, height: usize, fg: impl Fn(usize) -> bool) -> Self {
        let pw = width + 2;
        let mut px = vec![0u8; pw * (height + 2)];
        for y in 0..height {
            for x in 0..width {
                if fg(y * width + x) {
                    if let Some(p) = px.get_mut((y + 1) * pw + x + 1) {
                        *p = 1;
                    }
                }
            }
        }
        let mut offsets = [0isize; 8];
        for (o, (dx, dy)) in offsets.iter_mut().zip(RING_8) {
            *o = dy as isize * pw as isize + dx as isize;
        }
        Self { pw, px, offsets }
    }

    #[inline]
    fn code(&self, i: usize) -> usize {
        let pw = self.pw;
        let row = |start: usize| -> [u8; 3] {
            self.px
                .get(start..start + 3)
                .and_then(|s| <[u8; 3]>::try_from(s).ok())
                .unwrap_or([0; 3])
        };
        let (Some(up), Some(mid), Some(down)) = (
            i.checked_sub(pw + 1).map(row),
            i.checked_sub(1).map(row),
            Some(row(i + pw - 1)),
        ) else {
            return 0;
        };
        // Bits: N, NE, E, SE, S, SW, W, NW.
        (up[1] as usize)
            | (up[2] as usize) << 1
            | (mid[2] as usize) << 2
            | (down[2] as usize) << 3
            | (down[1] as usize) << 4
            | (down[0] as usize) << 5
            | (mid[0] as usize) << 6
            | (up[0] as usize) << 7
    }

    #[inline]
    fn is_fg(&self, i: usize) -> bool {
        self.px.get(i).is_some_and(|&p| p != 0)
    }

    fn set(&mut self, i: usize, v: u8) {
        if let Some(p) = self.px.get_mut(i) {
            *p = v;
        }
    }

    /// Indices in the interior (not the padding border).
    fn interior(&self, width: usize, height: usize) -> impl Iterator<Item = usize> + '_ {
        let pw = self.pw;
        (0..height).flat_map(move |y| (0..width).map(move |x| (y + 1) * pw + x + 1))
    }
}

/// Thins `image` (`true` = foreground) in place to a one-cell-wide, 8-connected skeleton.
///
/// ```
/// use glam::DVec2;
/// use sain_core::{Grid, GridGeometry};
/// use sain_core::maps::skeleton::thin;
/// let g = GridGeometry::new(0.05, DVec2::ZERO, 20, 7).unwrap();
/// let mut img = Grid::filled(g, false);
/// for y in 1..6 { for x in 1..19 { *img.get_mut(sain_core::CellIndex::new(x, y)).unwrap() = true; } }
/// thin(&mut img);
/// // A 5-cell-thick bar becomes a line along its middle row.
/// let on: Vec<_> = img.as_slice().iter().enumerate().filter(|(_, v)| **v).map(|(i, _)| i / 20).collect();
/// assert!(on.iter().all(|&row| row == 3));
/// ```
pub fn thin(image: &mut Grid<bool>) {
    let (w, h) = (image.width_cells() as usize, image.height_cells() as usize);
    let mut p = {
        let data = image.as_slice();
        Padded::new(w, h, |i| data.get(i).copied().unwrap_or(false))
    };
    // A cell is examined in the two sub-iterations after its neighbourhood last changed
    // (one of each kind): unchanged, it would fail the same test again.
    let mut due = vec![0u32; p.px.len()];
    let mut in_cands = vec![false; p.px.len()];
    let mut cands: Vec<usize> = Vec::new();
    let interior: Vec<usize> = p.interior(w, h).collect();
    for &i in &interior {
        if p.is_fg(i) && p.code(i) != 0xff {
            cands.push(i);
            if let Some(c) = in_cands.get_mut(i) {
                *c = true;
            }
            if let Some(d) = due.get_mut(i) {
                *d = 1;
            }
        }
    }
    let mut del: Vec<usize> = Vec::new();
    let mut t = 0u32;
    while !cands.is_empty() {
        let table = if t.is_multiple_of(2) {
            &TABLES.step1
        } else {
            &TABLES.step2
        };
        del.clear();
        for &i in &cands {
            if p.is_fg(i) && table.get(p.code(i)).copied().unwrap_or(false) {
                del.push(i);
            }
        }
        for &i in &del {
            p.set(i, 0);
        }
        for &i in &del {
            for o in p.offsets {
                let j = (i as isize + o) as usize;
                if !p.is_fg(j) {
                    continue;
                }
                if let Some(d) = due.get_mut(j) {
                    *d = t + 2;
                }
                if let Some(c) = in_cands.get_mut(j) {
                    if !*c {
                        *c = true;
                        cands.push(j);
                    }
                }
            }
        }
        cands.retain(|&i| {
            let keep = p.is_fg(i) && due.get(i).copied().unwrap_or(0) > t;
            if !keep {
                if let Some(c) = in_cands.get_mut(i) {
                    *c = false;
                }
            }
            keep
        });
        t += 1;
    }
    let mut cands: Vec<usize> = interior.iter().copied().filter(|&i| p.is_fg(i)).collect();
    // Staircase removal, sequential in raster order.
    cands.sort_unstable();
    for &i in &cands {
        if p.is_fg(i) {
            let c = p.code(i);
            if TABLES.simple[c] {
                p.set(i, 0);
            }
        }
    }
    let out = image.as_mut_slice();
    for (k, i) in interior.iter().enumerate() {
        if let Some(o) = out.get_mut(k) {
            *o = p.is_fg(*i);
        }
    }
}

/// Number of foreground 8-neighbours of every cell (0 for background cells).
pub fn neighbour_counts(image: &Grid<bool>) -> Vec<u8> {
    let (w, h) = (image.width_cells() as i64, image.height_cells() as i64);
    let data = image.as_slice();
    let mut out = vec![0u8; data.len()];
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            if !data.get(i).copied().unwrap_or(false) {
                continue;
            }
            let mut n = 0;
            for (dx, dy) in RING_8 {
                if image.get_signed(x + dx, y + dy) == Some(&true) {
                    n += 1;
                }
            }
            if let Some(o) = out.get_mut(i) {
                *o = n;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::maps::{CellIndex, GridGeometry};
    use glam::DVec2;
    use proptest::prelude::*;

    fn grid(w: u32, h: u32, rects: &[(u32, u32, u32, u32)]) -> Grid<bool> {
        let g = GridGeometry::new(0.05, DVec2::ZERO, w, h).unwrap();
        let mut img = Grid::filled(g, false);
        for &(x0, y0, x1, y1) in rects {
            for y in y0..y1.min(h) {
                for x in x0..x1.min(w) {
                    *img.get_mut(CellIndex::new(x, y)).unwrap() = true;
                }
            }
        }
        img
    }

    /// 8-connected component label of every foreground cell (0 = background).
    fn components(img: &Grid<bool>) -> (Vec<u32>, u32) {
        let (w, h) = (img.width_cells() as i64, img.height_cells() as i64);
        let mut labels = vec![0u32; img.as_slice().len()];
        let mut n = 0;
        for start in 0..labels.len() {
            if !img.as_slice()[start] || labels[start] != 0 {
                continue;
            }
            n += 1;
            let mut stack = vec![start];
            labels[start] = n;
            while let Some(i) = stack.pop() {
                let (x, y) = ((i as i64) % w, (i as i64) / w);
                for (dx, dy) in RING_8 {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx >= 0 && ny >= 0 && nx < w && ny < h {
                        let j = (ny * w + nx) as usize;
                        if img.as_slice()[j] && labels[j] == 0 {
                            labels[j] = n;
                            stack.push(j);
                        }
                    }
                }
            }
        }
        (labels, n)
    }

    fn has_2x2_block(img: &Grid<bool>) -> bool {
        let (w, h) = (img.width_cells() as i64, img.height_cells() as i64);
        let at = |x: i64, y: i64| img.get_signed(x, y) == Some(&true);
        (0..h - 1).any(|y| {
            (0..w - 1).any(|x| at(x, y) && at(x + 1, y) && at(x, y + 1) && at(x + 1, y + 1))
        })
    }

    #[test]
    fn corridor_thins_to_a_centred_line() {
        let mut img = grid(60, 15, &[(5, 3, 55, 12)]);
        thin(&mut img);
        let on: Vec<usize> = (0..img.as_slice().len())
            .filter(|&i| img.as_slice()[i])
            .collect();
        assert!(on.len() > 35, "{}", on.len());
        for i in on {
            let y = i / 60;
            assert!((6..=8).contains(&y), "row {y}");
        }
        let counts = neighbour_counts(&img);
        let leaves = counts.iter().filter(|&&c| c == 1).count();
        assert_eq!(leaves, 2);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn thinning_keeps_connectivity_and_is_one_cell_wide(
            rects in proptest::collection::vec((0u32..40, 0u32..40, 3u32..15, 3u32..15), 1..6)
        ) {
            let rects: Vec<_> = rects.iter().map(|&(x, y, w, h)| (x, y, x + w, y + h)).collect();
            let before = grid(48, 48, &rects);
            let mut after = before.clone();
            thin(&mut after);
            let (lb, nb) = components(&before);
            let (la, na) = components(&after);
            // Skeleton cells are a subset of the shape.
            for i in 0..lb.len() {
                prop_assert!(!after.as_slice()[i] || before.as_slice()[i]);
            }
            // Every original component keeps exactly one skeleton component.
            prop_assert_eq!(na, nb);
            let mut seen = std::collections::HashMap::new();
            for i in 0..la.len() {
                if la[i] != 0 {
                    let prev = seen.insert(la[i], lb[i]);
                    prop_assert!(prev.is_none() || prev == Some(lb[i]));
                }
            }
            prop_assert!(!has_2x2_block(&after));
        }
    }
}
