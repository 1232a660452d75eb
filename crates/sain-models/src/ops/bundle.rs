//! The three backends an agent needs, shared behind `Arc<dyn ...>`.

use std::sync::Arc;

use crate::ops::{Language, Perception, Vlm};

/// One backend per trait, shared (backends are `Send + Sync` and take `&self`).
///
/// The built-in world pairs `sain-perception-sim` (perception and VLM) with
/// [`crate::BuiltinLanguage`]; a real deployment uses the HTTP clients. Mixing is allowed, e.g.
/// built-in perception with an HTTP language model.
#[derive(Clone)]
pub struct ModelSet {
    /// Detection, segmentation, image-text score.
    pub perception: Arc<dyn Perception>,
    /// Visual questions.
    pub vlm: Arc<dyn Vlm>,
    /// Text-only reasoning.
    pub language: Arc<dyn Language>,
}

impl ModelSet {
    /// Bundles three backends.
    pub fn new(
        perception: Arc<dyn Perception>,
        vlm: Arc<dyn Vlm>,
        language: Arc<dyn Language>,
    ) -> Self {
        Self {
            perception,
            vlm,
            language,
        }
    }
}

impl std::fmt::Debug for ModelSet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("ModelSet { .. }")
    }
}
