//! Which frame saw how much of each coarse block of the map.

use super::GridGeometry;

/// What one frame saw, counted per coarse block.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameCoverage {
    /// Id of the frame.
    pub frame_id: u64,
    /// `(block index, visible cells in that block)`, block index row-major over blocks.
    pub blocks: Vec<(u32, u32)>,
}

/// Per-frame visibility counts over square blocks of `block_cells` cells: enough to find, for
/// any region of the map, the frame that saw most of it, without storing per-cell histories.
#[derive(Debug, Clone)]
pub struct CoverageHistory {
    block_cells: u32,
    blocks_w: u32,
    blocks_h: u32,
    frames: Vec<FrameCoverage>,
    counts: Vec<u32>,
    touched: Vec<u32>,
    /// Width of the grid, cells.
    grid_width_cells: u32,
    /// The block column of every grid column.
    block_column_of_x: Vec<u32>,
}

impl CoverageHistory {
    /// An empty history over a grid, with blocks of `block_cells` by `block_cells` cells.
    pub fn new(geometry: &GridGeometry, block_cells: u32) -> Self {
        let b = block_cells.max(1);
        let blocks_w = geometry.width_cells.div_ceil(b);
        let blocks_h = geometry.height_cells.div_ceil(b);
        Self {
            block_cells: b,
            blocks_w,
            blocks_h,
            frames: Vec::new(),
            counts: vec![0; blocks_w as usize * blocks_h as usize],
            touched: Vec::new(),
            grid_width_cells: geometry.width_cells,
            block_column_of_x: (0..geometry.width_cells).map(|x| x / b).collect(),
        }
    }

    /// Side of a block, cells.
    pub fn block_cells(&self) -> u32 {
        self.block_cells
    }

    /// Number of block columns.
    pub fn blocks_w(&self) -> u32 {
        self.blocks_w
    }

    /// Number of block rows.
    pub fn blocks_h(&self) -> u32 {
        self.blocks_h
    }

    /// The block holding grid cell `(x, y)`.
    pub fn block_of(&self, x: u32, y: u32) -> u32 {
        (y / self.block_cells) * self.blocks_w + x / self.block_cells
    }

    /// Counts one visible cell `(x, y)` of the frame being recorded (the obstacle map calls
    /// this for every cell a frame sees).
    #[inline]
    pub fn add(&mut self, x: u32, y: u32) {
        let b = self.block_of(x, y);
        if let Some(c) = self.counts.get_mut(b as usize) {
            if *c == 0 {
                self.touched.push(b);
            }
            *c += 1;
        }
    }

    /// Counts visible cells of grid row `y` of the frame being recorded, given as row-major
    /// indices of the grid (cells of other rows are ignored).
    pub fn add_row(&mut self, y: u32, cells: &[u32]) {
        let row_start = y.saturating_mul(self.grid_width_cells);
        let block_row = (y / self.block_cells) * self.blocks_w;
        for &i in cells {
            let Some(&bx) = i
                .checked_sub(row_start)
                .and_then(|x| self.block_column_of_x.get(x as usize))
            else {
                continue;
            };
            let b = block_row + bx;
            if let Some(c) = self.counts.get_mut(b as usize) {
                if *c == 0 {
                    self.touched.push(b);
                }
                *c += 1;
            }
        }
    }

    /// Closes the frame being recorded.
    pub fn finish_frame(&mut self, frame_id: u64) {
        let mut blocks = Vec::with_capacity(self.touched.len());
        for &b in &self.touched {
            if let Some(c) = self.counts.get_mut(b as usize) {
                blocks.push((b, *c));
                *c = 0;
            }
        }
        self.touched.clear();
        self.frames.push(FrameCoverage { frame_id, blocks });
    }

    /// All recorded frames, oldest first.
    pub fn frames(&self) -> &[FrameCoverage] {
        &self.frames
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_are_per_frame_and_per_block() {
        let g = GridGeometry::centred(0.05, 2.0).unwrap();
        let mut h = CoverageHistory::new(&g, 8);
        for x in 0..16 {
            h.add(x, 0);
        }
        h.finish_frame(7);
        h.add(0, 9);
        h.finish_frame(8);
        assert_eq!(h.frames()[0].blocks, vec![(0, 8), (1, 8)]);
        assert_eq!(h.frames()[1].blocks, vec![(h.blocks_w(), 1)]);
        assert_eq!(h.frames()[1].frame_id, 8);
        // Row-wise counting gives the same counts as cell by cell.
        let w = g.width_cells;
        let row: Vec<u32> = (0..16).map(|x| 9 * w + x).collect();
        h.add_row(9, &row);
        h.finish_frame(9);
        for x in 0..16 {
            h.add(x, 9);
        }
        h.finish_frame(10);
        assert_eq!(h.frames()[2].blocks, h.frames()[3].blocks);
        assert_eq!(h.frames()[2].blocks.len(), 2);
    }
}
