//! The map picture of the commands that draw maps (`sain maps`): the library's
//! [`MapCanvas`](sain_eval::pictures::MapCanvas) with saving that reports through `anyhow`.

use std::ops::{Deref, DerefMut};
use std::path::Path;

use anyhow::{Context, Result};
use sain_core::GridGeometry;
use sain_eval::pictures::MapCanvas;

pub use sain_draw::colour::{heat, id_colour};

/// A map picture (see [`MapCanvas`]).
pub struct Canvas(MapCanvas);

impl Canvas {
    /// A black canvas, one pixel per cell.
    pub fn new(geometry: GridGeometry) -> Self {
        Self(MapCanvas::new(geometry))
    }

    /// Saves the picture as PNG.
    pub fn save(&self, path: &Path) -> Result<()> {
        self.0
            .save(path)
            .with_context(|| format!("writing {}", path.display()))
    }
}

impl Deref for Canvas {
    type Target = MapCanvas;

    fn deref(&self) -> &MapCanvas {
        &self.0
    }
}

impl DerefMut for Canvas {
    fn deref_mut(&mut self) -> &mut MapCanvas {
        &mut self.0
    }
}
