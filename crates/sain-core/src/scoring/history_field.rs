//! The route history field `H_t(x) = gamma H_{t-1}(x) + beta_h exp(-dist(x, C-bar)^2 / (2
//! sigma_h^2))` and its mask `M_hist = 1 + H_t`.
//!
//! Reading of the paper: the history corridor "persists over the episode and decays when new
//! history corridors are added", so `t` counts added history corridors, not agent steps:
//! each [`HistoryField::add_corridor`] first multiplies the whole field by `gamma`, then adds
//! the new corridor's Gaussian. Between additions the field is constant. Where corridors
//! overlap, their bumps add up.
//!
//! Storage: a dense `f32` window over the maps' grid that covers only the cells ever touched
//! by a history corridor (grown on demand), so a 110 m map costs nothing until routes arrive
//! and then only the routes' neighbourhood.

use glam::DVec2;

use super::neighbourhood::disc_mean;
use super::route_mask::gaussian_of_distance_sq;
use super::{CorridorDistance, ScoringConfig};
use crate::maps::{CellIndex, CellRect, GridGeometry};

/// The decaying route history field on the maps' grid.
#[derive(Debug, Clone)]
pub struct HistoryField {
    rect: CellRect,
    values: Vec<f32>,
    corridors_added: u32,
    scratch: CorridorDistance,
}

const EMPTY_RECT: CellRect = CellRect {
    x0: 0,
    y0: 0,
    x1: 0,
    y1: 0,
};

impl HistoryField {
    /// An empty field (`H = 0`, `M_hist = 1` everywhere) on the maps' grid.
    pub fn new(geometry: GridGeometry) -> Self {
        Self {
            rect: EMPTY_RECT,
            values: Vec::new(),
            corridors_added: 0,
            scratch: CorridorDistance::new(geometry),
        }
    }

    /// The grid the field lies on.
    pub fn geometry(&self) -> &GridGeometry {
        self.scratch.geometry()
    }

    /// Adds a history corridor (odometry frame, metres): decays the field by `gamma`, then
    /// adds `beta_h` times the corridor's Gaussian. Returns false, changing nothing, when the
    /// corridor has no finite point. A corridor entirely off the map still decays the field.
    ///
    /// ```
    /// use glam::DVec2;
    /// use sain_core::GridGeometry;
    /// use sain_core::scoring::{HistoryField, ScoringConfig};
    /// let cfg = ScoringConfig::default();
    /// let mut h = HistoryField::new(GridGeometry::centred(0.05, 20.0).unwrap());
    /// let c = [DVec2::new(0.025, 0.025), DVec2::new(3.025, 0.025)];
    /// assert!(h.add_corridor(&c, &cfg));
    /// assert!((h.mask_at_odom(DVec2::new(1.0, 0.0)) - 1.5).abs() < 1e-6); // 1 + beta_h
    /// assert!(h.add_corridor(&c, &cfg));
    /// assert!((h.mask_at_odom(DVec2::new(1.0, 0.0)) - 1.9).abs() < 1e-6); // 1 + 0.8 * 0.5 + 0.5
    /// ```
    pub fn add_corridor(&mut self, corridor: &[DVec2], config: &ScoringConfig) -> bool {
        if !corridor.iter().any(|p| p.is_finite()) {
            return false;
        }
        self.corridors_added = self.corridors_added.saturating_add(1);
        let gamma = config.gamma.clamp(0.0, 1.0) as f32;
        self.values.iter_mut().for_each(|v| *v *= gamma);
        self.scratch.recompute(corridor, config.history_cutoff_m());
        let new_rect = self.scratch.rect();
        if new_rect.is_empty() {
            return true;
        }
        self.grow_to(self.rect.union(&new_rect));
        let (beta, sigma) = (config.beta_h, config.sigma_h_m);
        let (w, nw) = (
            self.rect.width_cells() as usize,
            new_rect.width_cells() as usize,
        );
        let (dx, dy) = (
            new_rect.x0.saturating_sub(self.rect.x0) as usize,
            new_rect.y0.saturating_sub(self.rect.y0) as usize,
        );
        let d2s = self.scratch.distances_sq_m2();
        for (row_k, row) in d2s.chunks(nw.max(1)).enumerate() {
            let start = (row_k + dy) * w + dx;
            let Some(dst) = self.values.get_mut(start..start + row.len()) else {
                continue;
            };
            for (v, &d2) in dst.iter_mut().zip(row) {
                if d2.is_finite() {
                    *v += (beta * gaussian_of_distance_sq(d2 as f64, sigma)) as f32;
                }
            }
        }
        true
    }

    /// Re-allocates the window to `rect` (a superset of the current one), keeping values.
    fn grow_to(&mut self, rect: CellRect) {
        if rect == self.rect {
            return;
        }
        let (w, h) = (rect.width_cells() as usize, rect.height_cells() as usize);
        let mut values = vec![0.0f32; w * h];
        let ow = self.rect.width_cells() as usize;
        if ow > 0 {
            let (dx, dy) = (
                self.rect.x0.saturating_sub(rect.x0) as usize,
                self.rect.y0.saturating_sub(rect.y0) as usize,
            );
            for (k, row) in self.values.chunks(ow).enumerate() {
                let start = (k + dy) * w + dx;
                if let Some(dst) = values.get_mut(start..start + row.len()) {
                    dst.copy_from_slice(row);
                }
            }
        }
        self.values = values;
        self.rect = rect;
    }

    /// Forgets every history corridor (a new episode).
    pub fn clear(&mut self) {
        self.rect = EMPTY_RECT;
        self.values.clear();
        self.corridors_added = 0;
    }

    /// Number of history corridors added so far.
    pub fn corridors_added(&self) -> u32 {
        self.corridors_added
    }

    /// Whether no history corridor was added yet (then `M_hist` is unavailable).
    pub fn is_empty(&self) -> bool {
        self.corridors_added == 0
    }

    /// The cells where the field may be non-zero.
    pub fn window(&self) -> CellRect {
        self.rect
    }

    /// `H_t` at a cell (0 off the window or the map).
    pub fn value_at_cell(&self, cell: CellIndex) -> f64 {
        if !self.rect.contains(cell) {
            return 0.0;
        }
        let i = (cell.y - self.rect.y0) as usize * self.rect.width_cells() as usize
            + (cell.x - self.rect.x0) as usize;
        self.values.get(i).copied().unwrap_or(0.0) as f64
    }

    /// `M_hist = 1 + H_t` at the cell holding an odometry-frame point (1 off the map).
    pub fn mask_at_odom(&self, point_in_odom_m: DVec2) -> f64 {
        1.0 + self
            .geometry()
            .cell_from_odom(point_in_odom_m)
            .map_or(0.0, |c| self.value_at_cell(c))
    }

    /// Mean of `M_hist` over the on-map cells within `radius_m` of a point (the frontier
    /// neighbourhood), or `None` when no such cell is on the map.
    pub fn mean_mask_around(&self, centre_in_odom_m: DVec2, radius_m: f64) -> Option<f64> {
        disc_mean(self.geometry(), centre_in_odom_m, radius_m, |c| {
            1.0 + self.value_at_cell(c)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup() -> (GridGeometry, HistoryField, ScoringConfig) {
        let g = GridGeometry::centred(0.05, 20.0).unwrap();
        (g, HistoryField::new(g), ScoringConfig::default())
    }

    const P: DVec2 = DVec2::new(-2.975, 0.025);

    #[test]
    fn decays_by_gamma_when_a_second_corridor_is_added() {
        let (_, mut h, cfg) = setup();
        let first = [DVec2::new(-4.0, 0.025), DVec2::new(-2.0, 0.025)];
        let far = [DVec2::new(3.0, 6.025), DVec2::new(6.0, 6.025)];
        assert!(h.is_empty());
        assert!(h.add_corridor(&first, &cfg));
        let h1 = h.mask_at_odom(P) - 1.0;
        assert!((h1 - cfg.beta_h).abs() < 1e-6, "{h1}");
        // A point 1 m off the first corridor holds the exact Gaussian.
        let off = h.mask_at_odom(P + DVec2::new(0.0, 1.0)) - 1.0;
        let want = cfg.beta_h * (-1.0 / (2.0 * cfg.sigma_h_m * cfg.sigma_h_m)).exp();
        assert!((off - want).abs() < 1e-6, "{off} {want}");
        assert!(h.add_corridor(&far, &cfg));
        assert_eq!(h.corridors_added(), 2);
        let h2 = h.mask_at_odom(P) - 1.0;
        assert!((h2 - cfg.gamma * h1).abs() < 1e-6, "{h2}");
        assert!((h.mask_at_odom(DVec2::new(4.0, 6.0)) - 1.5).abs() < 1e-6);
        // Steps without a new corridor do not decay it; neither does an empty corridor.
        assert!(!h.add_corridor(&[], &cfg));
        assert_eq!(h.mask_at_odom(P) - 1.0, h2);
    }

    #[test]
    fn overlapping_corridors_accumulate() {
        let (_, mut h, cfg) = setup();
        // Two crossing corridors; the probes away from the crossing lie beyond the other
        // corridor's cutoff (4.5 m).
        let a = [DVec2::new(-8.0, 0.025), DVec2::new(8.0, 0.025)];
        let b = [DVec2::new(0.025, -8.0), DVec2::new(0.025, 8.0)];
        h.add_corridor(&a, &cfg);
        h.add_corridor(&b, &cfg);
        let cross = h.mask_at_odom(DVec2::new(0.025, 0.025)) - 1.0;
        let only_a = h.mask_at_odom(DVec2::new(-7.975, 0.025)) - 1.0;
        let only_b = h.mask_at_odom(DVec2::new(0.025, 7.975)) - 1.0;
        assert!(
            (cross - (cfg.gamma * cfg.beta_h + cfg.beta_h)).abs() < 1e-6,
            "{cross}"
        );
        assert!((only_a - cfg.gamma * cfg.beta_h).abs() < 1e-6, "{only_a}");
        assert!((only_b - cfg.beta_h).abs() < 1e-6, "{only_b}");
        assert!(cross > only_a && cross > only_b);
    }

    #[test]
    fn the_window_grows_and_keeps_old_values() {
        let (g, mut h, cfg) = setup();
        h.add_corridor(&[DVec2::new(-8.0, -8.0), DVec2::new(-7.0, -8.0)], &cfg);
        let before = h.mask_at_odom(DVec2::new(-7.475, -7.975));
        let w1 = h.window();
        h.add_corridor(&[DVec2::new(8.0, 8.0), DVec2::new(7.0, 8.0)], &cfg);
        let w2 = h.window();
        assert!(w2.width_cells() > w1.width_cells() && w2.height_cells() > w1.height_cells());
        let after = h.mask_at_odom(DVec2::new(-7.475, -7.975));
        assert!(((after - 1.0) - cfg.gamma * (before - 1.0)).abs() < 1e-6);
        assert!(w2.x1 <= g.width_cells && w2.y1 <= g.height_cells);
        // Off-map corridor: decays, adds nothing.
        assert!(h.add_corridor(&[DVec2::new(50.0, 50.0)], &cfg));
        assert_eq!(h.window(), w2);
        h.clear();
        assert!(h.is_empty());
        assert_eq!(h.mask_at_odom(DVec2::new(-7.475, -7.975)), 1.0);
        assert_eq!(h.mean_mask_around(DVec2::ZERO, 0.5), Some(1.0));
    }
}
