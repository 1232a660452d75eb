//! The built-in language backend: text-only rules over an own lexicon, never the world.

pub mod colour_terms;
pub mod language;
pub mod lexicon;
pub mod mentions;
pub mod priors;
pub mod questions;
pub mod route;
pub mod similarity;

pub use language::BuiltinLanguage;
