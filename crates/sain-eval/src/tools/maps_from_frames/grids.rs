//! The `.npy` grids of maps rebuilt from frames, cropped to a window, with where each lies
//! in the odometry frame.

use std::path::Path;

use glam::DVec2;
use sain_core::{CellIndex, Grid, GridGeometry};
use serde::Serialize;

use super::{MapLayers, MapsFromFramesError};
use crate::tools::npy::{self, f32_bytes};

/// Where an exported grid lies in the odometry frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GridPlacement {
    /// File name in the output folder.
    pub file: &'static str,
    /// Odometry position of the grid's corner with the smallest x and y, metres.
    pub origin_in_odom_m: [f64; 2],
    /// Side of one cell, metres.
    pub cell_size_m: f64,
    /// Array shape `[rows, columns]`; row 0 is the largest y (the PNGs' top), column 0 the
    /// smallest x.
    pub shape: [u32; 2],
}

/// Row-major values of a grid with rows flipped, so that `+y` is up like the PNGs.
fn flipped<T: Copy>(grid: &Grid<T>) -> Vec<T> {
    let w = grid.width_cells() as usize;
    grid.as_slice()
        .chunks(w.max(1))
        .rev()
        .flatten()
        .copied()
        .collect()
}

/// A grid over `wg` sampled from a function of odometry position.
fn window_of<T>(wg: &GridGeometry, f: impl Fn(DVec2) -> T) -> Result<Grid<T>, MapsFromFramesError> {
    let mut data = Vec::with_capacity(wg.cell_count());
    for y in 0..wg.height_cells {
        for x in 0..wg.width_cells {
            data.push(f(wg.odom_from_cell(CellIndex::new(x, y))));
        }
    }
    Ok(Grid::from_raw(*wg, data)?)
}

/// Writes the `.npy` grids of the window `wg` into `out` and says where each lies.
pub(super) fn write_grids(
    out: &Path,
    maps: &MapLayers<'_>,
    wg: &GridGeometry,
) -> Result<Vec<GridPlacement>, MapsFromFramesError> {
    let (obstacles, value) = (maps.obstacles, maps.value);
    let placed = |file| GridPlacement {
        file,
        origin_in_odom_m: wg.origin_in_odom_m.to_array(),
        cell_size_m: wg.resolution_m,
        shape: [wg.height_cells, wg.width_cells],
    };
    let mut grids = vec![
        placed("obstacle_flags.npy"),
        placed("value.npy"),
        placed("value_confidence.npy"),
        placed("rooms.npy"),
    ];
    let shape = [wg.height_cells as usize, wg.width_cells as usize];
    let flags = window_of(wg, |p| {
        obstacles
            .geometry()
            .cell_from_odom(p)
            .and_then(|c| obstacles.flags_at(c))
            .unwrap_or(0)
    })?;
    npy::write(
        &out.join("obstacle_flags.npy"),
        &shape,
        npy::Dtype::U8,
        &flipped(&flags),
    )?;
    let cell = |p: DVec2| value.geometry().cell_from_odom(p);
    let v = window_of(wg, |p| cell(p).and_then(|c| value.value(c)).unwrap_or(0.0))?;
    npy::write(
        &out.join("value.npy"),
        &shape,
        npy::Dtype::F32,
        &f32_bytes(&flipped(&v)),
    )?;
    let conf = window_of(wg, |p| {
        cell(p).and_then(|c| value.confidence(c)).unwrap_or(0.0)
    })?;
    let conf_bytes = f32_bytes(&flipped(&conf));
    npy::write(
        &out.join("value_confidence.npy"),
        &shape,
        npy::Dtype::F32,
        &conf_bytes,
    )?;
    let r = window_of(wg, |p| maps.rooms.room_at(p).map_or(0u32, |id| id.0))?;
    let bytes: Vec<u8> = flipped(&r).iter().flat_map(|v| v.to_le_bytes()).collect();
    npy::write(&out.join("rooms.npy"), &shape, npy::Dtype::U32, &bytes)?;
    if let Some(g) = maps.graph {
        let sk = window_of(wg, |p| u8::from(g.skeleton().at_odom(p) == Some(&true)))?;
        npy::write(
            &out.join("skeleton.npy"),
            &shape,
            npy::Dtype::U8,
            &flipped(&sk),
        )?;
        grids.push(placed("skeleton.npy"));
    }
    Ok(grids)
}
