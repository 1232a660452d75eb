//! Errors of the map library.

use thiserror::Error;

/// Everything that can go wrong while building or querying the maps.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MapError {
    /// A pose (camera or base) lies outside the preallocated map.
    #[error(
        "pose ({x_m:.2}, {y_m:.2}) m lies outside the map, which covers x in [{min_x_m:.2}, {max_x_m:.2}) m and y in [{min_y_m:.2}, {max_y_m:.2}) m of the odometry frame"
    )]
    PoseOffMap {
        /// Odometry-frame x of the pose, metres.
        x_m: f64,
        /// Odometry-frame y of the pose, metres.
        y_m: f64,
        /// Smallest x covered by the map, metres.
        min_x_m: f64,
        /// Largest x covered by the map (exclusive), metres.
        max_x_m: f64,
        /// Smallest y covered by the map, metres.
        min_y_m: f64,
        /// Largest y covered by the map (exclusive), metres.
        max_y_m: f64,
    },
    /// The depth image does not have the size the intrinsics describe.
    #[error("depth image is {depth_width_px}x{depth_height_px} px but the intrinsics describe {width_px}x{height_px} px")]
    ImageSizeMismatch {
        /// Depth image width, pixels.
        depth_width_px: u32,
        /// Depth image height, pixels.
        depth_height_px: u32,
        /// Intrinsics width, pixels.
        width_px: u32,
        /// Intrinsics height, pixels.
        height_px: u32,
    },
    /// A detection mask does not have one value per depth pixel.
    #[error("mask holds {actual} pixels, the depth image has {expected}")]
    MaskSizeMismatch {
        /// Pixels of the depth image.
        expected: usize,
        /// Values in the mask.
        actual: usize,
    },
    /// A raw buffer does not match the grid it is meant to fill.
    #[error("buffer holds {actual} cells, a {width_cells}x{height_cells} grid needs {expected}")]
    GridSizeMismatch {
        /// Grid width, cells.
        width_cells: u32,
        /// Grid height, cells.
        height_cells: u32,
        /// Cells needed.
        expected: usize,
        /// Cells given.
        actual: usize,
    },
    /// Two maps that must share a grid do not.
    #[error("grid geometries differ: {what}")]
    GeometryMismatch {
        /// Which maps were combined.
        what: &'static str,
    },
    /// A configuration value is unusable.
    #[error("invalid map configuration: {field} {reason}")]
    InvalidConfig {
        /// Name of the field.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// A room id that the room map does not hold.
    #[error("no room with id {0}")]
    UnknownRoom(u32),
    /// An object id that the object map does not hold.
    #[error("no object candidate with id {0}")]
    UnknownObject(u32),
}
