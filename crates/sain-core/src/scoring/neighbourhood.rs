//! The frontier neighbourhood `N(xi)`: the map cells whose centres lie within a radius of a
//! point, the same disc as the value map's `s_val` (`ValueMap::mean_value_around`).

use glam::DVec2;

use crate::maps::{CellIndex, GridGeometry};

/// Farthest a point may lie from the map origin to be looked up, metres; beyond it the disc
/// is treated as off the map (keeps every cell computation far from integer overflow).
pub const MAX_QUERY_DISTANCE_M: f64 = 1e9;

/// Calls `f` for every on-map cell whose centre lies within `radius_m` of `centre_in_odom_m`.
/// When the disc holds no cell centre but the point is on the map (a radius under half a
/// cell), the cell holding the point is the neighbourhood. Returns the number of cells.
pub fn for_each_cell_in_disc(
    geometry: &GridGeometry,
    centre_in_odom_m: DVec2,
    radius_m: f64,
    mut f: impl FnMut(CellIndex),
) -> usize {
    if !centre_in_odom_m.is_finite()
        || (centre_in_odom_m - geometry.origin_in_odom_m)
            .abs()
            .max_element()
            > MAX_QUERY_DISTANCE_M
    {
        return 0;
    }
    let radius_m = if radius_m.is_finite() {
        radius_m.max(0.0)
    } else {
        0.0
    };
    let res = geometry.resolution_m;
    let side = geometry.width_cells.max(geometry.height_cells) as f64;
    let r_cells = (radius_m / res).ceil().min(side) as i64;
    let c = (centre_in_odom_m - geometry.origin_in_odom_m) / res;
    let (cx, cy) = (c.x.floor() as i64, c.y.floor() as i64);
    let r2 = radius_m * radius_m + 1e-12;
    let y0 = cy.saturating_sub(r_cells).max(0);
    let y1 = cy
        .saturating_add(r_cells)
        .min(geometry.height_cells as i64 - 1);
    let x0 = cx.saturating_sub(r_cells).max(0);
    let x1 = cx
        .saturating_add(r_cells)
        .min(geometry.width_cells as i64 - 1);
    let mut n = 0usize;
    for y in y0..=y1 {
        for x in x0..=x1 {
            let cell = CellIndex::new(x as u32, y as u32);
            if geometry
                .odom_from_cell(cell)
                .distance_squared(centre_in_odom_m)
                <= r2
            {
                f(cell);
                n += 1;
            }
        }
    }
    if n == 0 {
        if let Some(cell) = geometry.cell_from_odom(centre_in_odom_m) {
            f(cell);
            n = 1;
        }
    }
    n
}

/// Mean of `value` over the disc's cells, or `None` when no cell of the disc is on the map.
///
/// ```
/// use glam::DVec2;
/// use sain_core::GridGeometry;
/// use sain_core::scoring::neighbourhood::disc_mean;
/// let g = GridGeometry::new(0.1, DVec2::ZERO, 10, 10).unwrap();
/// let m = disc_mean(&g, DVec2::new(0.5, 0.5), 0.2, |c| if c.x < 5 { 1.0 } else { 0.0 });
/// assert!((m.unwrap() - 0.5).abs() < 1e-12);
/// assert_eq!(disc_mean(&g, DVec2::new(50.0, 0.5), 0.2, |_| 1.0), None);
/// ```
pub fn disc_mean(
    geometry: &GridGeometry,
    centre_in_odom_m: DVec2,
    radius_m: f64,
    mut value: impl FnMut(CellIndex) -> f64,
) -> Option<f64> {
    let mut sum = 0.0;
    let n = for_each_cell_in_disc(geometry, centre_in_odom_m, radius_m, |c| sum += value(c));
    (n > 0).then(|| sum / n as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_disc_is_the_value_maps_neighbourhood() {
        let g = GridGeometry::new(0.1, DVec2::new(-1.0, -1.0), 20, 20).unwrap();
        let mut cells = Vec::new();
        for_each_cell_in_disc(&g, DVec2::new(0.05, 0.05), 0.25, |c| cells.push(c));
        // Cells whose centres are within 0.25 m of a cell centre: 1 + 4 + 4 + 4 + 8 = 21.
        assert_eq!(cells.len(), 21);
        // Mean of the column index: by symmetry 5 around the centre of column 5; at the left
        // edge only columns 0, 1, 2 are on the map, holding 5, 5 and 3 cells of the disc.
        let g = GridGeometry::new(0.1, DVec2::ZERO, 10, 10).unwrap();
        let centre = g.odom_from_cell(CellIndex::new(5, 5));
        let m = disc_mean(&g, centre, 0.3, |c| c.x as f64).unwrap();
        assert!((m - 5.0).abs() < 1e-12, "{m}");
        let edge = g.odom_from_cell(CellIndex::new(0, 5));
        let m = disc_mean(&g, edge, 0.25, |c| c.x as f64).unwrap();
        assert!((m - 11.0 / 13.0).abs() < 1e-12, "{m}");
    }

    #[test]
    fn small_radius_falls_back_to_the_holding_cell() {
        let g = GridGeometry::new(0.1, DVec2::ZERO, 10, 10).unwrap();
        let mut cells = Vec::new();
        for_each_cell_in_disc(&g, DVec2::new(0.31, 0.52), 0.0, |c| cells.push(c));
        assert_eq!(cells, vec![CellIndex::new(3, 5)]);
    }

    #[test]
    fn off_map_and_absurd_points_have_no_cells() {
        let g = GridGeometry::new(0.1, DVec2::ZERO, 10, 10).unwrap();
        for p in [
            DVec2::new(-5.0, 0.5),
            DVec2::new(1e300, 0.0),
            DVec2::new(f64::NAN, 0.0),
            DVec2::new(-1e18, 1e18),
        ] {
            assert_eq!(for_each_cell_in_disc(&g, p, 0.5, |_| {}), 0, "{p}");
        }
        // A huge radius is bounded by the map.
        assert_eq!(
            for_each_cell_in_disc(&g, DVec2::splat(0.5), 1e12, |_| {}),
            100
        );
    }
}
