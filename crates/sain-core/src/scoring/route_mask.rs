//! The route mask `M_route(x) = 1 + beta_r exp(-dist(x, C*)^2 / (2 sigma_r^2))`: a strong
//! short-term bias around the current route corridor `C*`. Without a corridor it is 1
//! everywhere. The Gaussian is computed within `cutoff_sigmas * sigma_r` of the corridor
//! and is exactly 0 beyond.

use glam::DVec2;

use super::neighbourhood::disc_mean;
use super::{CorridorDistance, ScoringConfig};
use crate::maps::{CellIndex, CellRect, GridGeometry};

/// `exp(-d^2 / (2 sigma^2))` for a squared distance, with `sigma` in the same unit.
///
/// ```
/// use sain_core::scoring::route_mask::gaussian_of_distance_sq;
/// assert_eq!(gaussian_of_distance_sq(0.0, 0.75), 1.0);
/// assert!((gaussian_of_distance_sq(0.75 * 0.75, 0.75) - (-0.5f64).exp()).abs() < 1e-12);
/// ```
pub fn gaussian_of_distance_sq(distance_sq: f64, sigma: f64) -> f64 {
    (-distance_sq / (2.0 * sigma * sigma)).exp()
}

/// The route mask of the current short-term corridor, on the maps' grid.
#[derive(Debug, Clone)]
pub struct RouteMask {
    distance: CorridorDistance,
    /// `beta_r exp(..)` over the distance window, row-major.
    bonus: Vec<f32>,
    has_corridor: bool,
}

impl RouteMask {
    /// A mask without corridor (1 everywhere) on the maps' grid.
    pub fn new(geometry: GridGeometry) -> Self {
        Self {
            distance: CorridorDistance::new(geometry),
            bonus: Vec::new(),
            has_corridor: false,
        }
    }

    /// Projects a corridor (odometry frame, metres) into the mask, replacing the previous
    /// one; a corridor without a finite point clears the mask.
    ///
    /// ```
    /// use glam::DVec2;
    /// use sain_core::GridGeometry;
    /// use sain_core::scoring::{RouteMask, ScoringConfig};
    /// let g = GridGeometry::centred(0.05, 20.0).unwrap();
    /// let mut mask = RouteMask::new(g);
    /// mask.set_corridor(&[DVec2::new(0.025, 0.025), DVec2::new(5.025, 0.025)], &ScoringConfig::default());
    /// assert!((mask.value_at_odom(DVec2::new(2.0, 0.0)) - 4.0).abs() < 1e-6); // 1 + beta_r
    /// assert_eq!(mask.value_at_odom(DVec2::new(2.0, 5.0)), 1.0);
    /// ```
    pub fn set_corridor(&mut self, corridor: &[DVec2], config: &ScoringConfig) {
        self.has_corridor = corridor.iter().any(|p| p.is_finite());
        self.distance.recompute(
            if self.has_corridor { corridor } else { &[] },
            config.route_cutoff_m(),
        );
        let (beta, sigma) = (config.beta_r, config.sigma_r_m);
        self.bonus.clear();
        self.bonus
            .extend(self.distance.distances_sq_m2().iter().map(|&d2| {
                if d2.is_finite() {
                    (beta * gaussian_of_distance_sq(d2 as f64, sigma)) as f32
                } else {
                    0.0
                }
            }));
    }

    /// Removes the corridor (the route session ended): 1 everywhere.
    pub fn clear(&mut self) {
        self.has_corridor = false;
        self.distance.recompute(&[], 0.0);
        self.bonus.clear();
    }

    /// Whether a corridor is set.
    pub fn has_corridor(&self) -> bool {
        self.has_corridor
    }

    /// The grid the mask lies on.
    pub fn geometry(&self) -> &GridGeometry {
        self.distance.geometry()
    }

    /// The cells where the mask may differ from 1.
    pub fn window(&self) -> CellRect {
        self.distance.rect()
    }

    /// `M_route` at a cell (1 off the window or the map).
    pub fn value_at_cell(&self, cell: CellIndex) -> f64 {
        let r = self.distance.rect();
        if !r.contains(cell) {
            return 1.0;
        }
        let i = (cell.y - r.y0) as usize * r.width_cells() as usize + (cell.x - r.x0) as usize;
        1.0 + self.bonus.get(i).copied().unwrap_or(0.0) as f64
    }

    /// `M_route` at the cell holding an odometry-frame point (1 off the map).
    pub fn value_at_odom(&self, point_in_odom_m: DVec2) -> f64 {
        self.geometry()
            .cell_from_odom(point_in_odom_m)
            .map_or(1.0, |c| self.value_at_cell(c))
    }

    /// Mean of `M_route` over the on-map cells within `radius_m` of a point (the frontier
    /// neighbourhood `N(xi)`), or `None` when no such cell is on the map.
    pub fn mean_around(&self, centre_in_odom_m: DVec2, radius_m: f64) -> Option<f64> {
        disc_mean(self.geometry(), centre_in_odom_m, radius_m, |c| {
            self.value_at_cell(c)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup() -> (GridGeometry, RouteMask, ScoringConfig) {
        let g = GridGeometry::centred(0.05, 20.0).unwrap();
        (g, RouteMask::new(g), ScoringConfig::default())
    }

    #[test]
    fn peak_on_the_corridor_and_one_far_away() {
        let (g, mut mask, cfg) = setup();
        // Along the row of cell centres y = 0.025 m.
        mask.set_corridor(&[DVec2::new(-4.0, 0.025), DVec2::new(4.0, 0.025)], &cfg);
        assert!(mask.has_corridor());
        for x in [-3.975, 0.025, 3.975] {
            let v = mask.value_at_odom(DVec2::new(x, 0.025));
            assert!((v - (1.0 + cfg.beta_r)).abs() < 1e-6, "{x}: {v}");
        }
        // Decays away from it: monotone, then 1 beyond the cutoff.
        let mut last = f64::INFINITY;
        for k in 0..60 {
            let v = mask.value_at_odom(DVec2::new(0.025, 0.025 + 0.05 * k as f64));
            assert!(v <= last + 1e-9);
            last = v;
        }
        assert!(last < 1.05, "{last}");
        assert_eq!(mask.value_at_odom(DVec2::new(0.0, 5.0)), 1.0);
        assert_eq!(mask.value_at_cell(CellIndex::new(0, 0)), 1.0);
        assert!(!mask.window().is_empty());
        assert!(mask.window().height_cells() < g.height_cells / 2);
    }

    #[test]
    fn exact_gaussian_at_a_known_distance() {
        let (g, mut mask, cfg) = setup();
        mask.set_corridor(&[DVec2::new(-4.0, 0.025), DVec2::new(4.0, 0.025)], &cfg);
        // Cell centre at y = 0.025 + 0.6 m: 0.6 m from the centreline.
        let cell = g.cell_from_odom(DVec2::new(1.0, 0.625)).unwrap();
        let want = 1.0 + 3.0 * (-(0.6f64 * 0.6) / (2.0 * 0.75 * 0.75)).exp();
        assert!((mask.value_at_cell(cell) - want).abs() < 1e-5);
    }

    #[test]
    fn absent_or_cleared_corridor_is_one_everywhere() {
        let (_, mut mask, cfg) = setup();
        assert!(!mask.has_corridor());
        assert_eq!(mask.value_at_odom(DVec2::ZERO), 1.0);
        assert_eq!(mask.mean_around(DVec2::ZERO, 0.5), Some(1.0));
        mask.set_corridor(&[DVec2::ZERO, DVec2::new(1.0, 0.0)], &cfg);
        assert!(mask.value_at_odom(DVec2::ZERO) > 3.0);
        mask.clear();
        assert_eq!(mask.value_at_odom(DVec2::ZERO), 1.0);
        mask.set_corridor(&[DVec2::new(f64::NAN, 0.0)], &cfg);
        assert!(!mask.has_corridor());
        assert_eq!(mask.value_at_odom(DVec2::ZERO), 1.0);
    }

    #[test]
    fn neighbourhood_mean_lies_between_peak_and_one() {
        let (_, mut mask, cfg) = setup();
        mask.set_corridor(&[DVec2::new(-4.0, 0.025), DVec2::new(4.0, 0.025)], &cfg);
        let on = mask.mean_around(DVec2::new(0.025, 0.025), 0.5).unwrap();
        let near = mask.mean_around(DVec2::new(0.025, 1.025), 0.5).unwrap();
        assert!(on < 4.0 && on > near && near > 1.0, "{on} {near}");
        assert_eq!(mask.mean_around(DVec2::new(50.0, 0.0), 0.5), None);
    }
}
