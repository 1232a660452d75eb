//! Unexplored pockets: 4-connected regions of open cells (unexplored and not inflated) and
//! whether each is large enough to be worth a frontier.
//!
//! Explored and inflated cells only ever grow, so an open region only ever shrinks: a pocket
//! found small stays small. The size test floods a pocket only until it reaches the wanted
//! size, so the cost per call is bounded by that size, not by the unexplored space.

/// Pocket state of a cell within one epoch (low two bits of a stamp).
const SMALL: u32 = 0;
const LARGE: u32 = 1;
const FLOODING: u32 = 2;
const STATE_BITS: u32 = 2;

/// Reusable buffers for sizing unexplored pockets (no allocation per call once warm).
#[derive(Debug, Clone, Default)]
pub struct PocketSizer {
    /// Per cell: `epoch << STATE_BITS | state`, or anything of another epoch (unvisited).
    stamps: Vec<u32>,
    epoch: u32,
    stack: Vec<usize>,
    touched: Vec<usize>,
}

impl PocketSizer {
    /// Starts a new round over a grid of `cell_count` cells: forgets every pocket sized before.
    /// Within one round the open cells must not change.
    pub fn begin(&mut self, cell_count: usize) {
        if self.stamps.len() != cell_count {
            self.stamps = vec![0; cell_count];
            self.epoch = 0;
        }
        self.epoch += 1;
        if self.epoch >= (u32::MAX >> STATE_BITS) {
            self.stamps.iter_mut().for_each(|s| *s = 0);
            self.epoch = 1;
        }
    }

    /// Whether the 4-connected pocket of open cells holding `start` (a row-major index of a
    /// grid `width_cells` wide with the round's cell count) has at least `min_cells` cells.
    /// `false` when `start` is not open or off the grid. `is_open` takes row-major indices.
    pub fn is_large(
        &mut self,
        width_cells: usize,
        start: usize,
        min_cells: usize,
        is_open: impl Fn(usize) -> bool,
    ) -> bool {
        let n = self.stamps.len();
        if start >= n || width_cells == 0 || !is_open(start) {
            return false;
        }
        let base = self.epoch << STATE_BITS;
        let state_of = |s: u32| (s & !((1 << STATE_BITS) - 1) == base).then_some(s & 3);
        if let Some(state) = self.stamps.get(start).copied().and_then(state_of) {
            return state == LARGE;
        }
        self.stack.clear();
        self.touched.clear();
        self.stack.push(start);
        self.touched.push(start);
        if let Some(s) = self.stamps.get_mut(start) {
            *s = base | FLOODING;
        }
        let mut large = self.touched.len() >= min_cells;
        'flood: while let Some(i) = self.stack.pop() {
            if large {
                break;
            }
            let x = i % width_cells;
            let neighbours = [
                (x > 0).then(|| i - 1),
                (x + 1 < width_cells).then(|| i + 1),
                i.checked_sub(width_cells),
                Some(i + width_cells).filter(|&j| j < n),
            ];
            for j in neighbours.into_iter().flatten() {
                let Some(&s) = self.stamps.get(j) else {
                    continue;
                };
                match state_of(s) {
                    Some(FLOODING) | Some(SMALL) => continue,
                    Some(_) => {
                        // Joined a pocket already found large.
                        large = true;
                        break 'flood;
                    }
                    None => {}
                }
                if !is_open(j) {
                    continue;
                }
                if let Some(s) = self.stamps.get_mut(j) {
                    *s = base | FLOODING;
                }
                self.stack.push(j);
                self.touched.push(j);
                if self.touched.len() >= min_cells {
                    large = true;
                    break 'flood;
                }
            }
        }
        let state = if large { LARGE } else { SMALL };
        for &i in &self.touched {
            if let Some(s) = self.stamps.get_mut(i) {
                *s = base | state;
            }
        }
        large
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 10 x 6 grid from rows of `.` (open) and `#` (closed).
    fn grid(rows: &[&str]) -> (usize, Vec<bool>) {
        let w = rows.first().map_or(0, |r| r.len());
        let cells = rows
            .iter()
            .flat_map(|r| r.chars().map(|c| c == '.'))
            .collect();
        (w, cells)
    }

    #[test]
    fn pockets_are_sized_by_their_open_cells() {
        let (w, open) = grid(&[
            "..#.......",
            "..#.......",
            "###.......",
            "#####.####",
            "#..#......",
            "#..#......",
        ]);
        let is_open = |i: usize| open.get(i).copied().unwrap_or(false);
        let mut sizer = PocketSizer::default();
        sizer.begin(open.len());
        // The top-left pocket has 4 cells.
        assert!(sizer.is_large(w, 0, 4, is_open));
        sizer.begin(open.len());
        assert!(!sizer.is_large(w, 0, 5, is_open));
        // Asked again in the same round: the answer is remembered, from any of its cells.
        assert!(!sizer.is_large(w, 11, 5, is_open));
        // The big region (top right, through the gap, bottom right) is large.
        assert!(sizer.is_large(w, 9, 20, is_open));
        assert!(sizer.is_large(w, 59, 20, is_open));
        // The bottom-left pocket: 4 cells.
        assert!(!sizer.is_large(w, 41, 5, is_open));
        // A closed cell is no pocket.
        assert!(!sizer.is_large(w, 2, 1, is_open));
        // Off the grid.
        assert!(!sizer.is_large(w, 600, 1, is_open));
    }
}
