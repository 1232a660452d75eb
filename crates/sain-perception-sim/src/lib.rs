//! The built-in perception backend: [`sain_models::Perception`] and [`sain_models::Vlm`]
//! for the built-in world, from the world's instance ids and annotations, behaving like an
//! imperfect detector, segmenter and VLM.
//!
//! - [`config`]: every noise parameter, documented ([`SimPerceptionConfig`]).
//! - [`frame_truth`]: a frame's ground truth and per-object visibility ([`FrameTruth`]).
//! - [`evidence`]: visibility to evidence strength, the driver of every noise term.
//! - [`detect`], [`verify`], [`describe`], [`scene`]: the operations.
//! - [`backend`]: [`SimPerception`], which implements the traits.
//! - [`stats`]: measured precision, recall and attribute accuracy by distance band.
//! - [`seeding`]: order-independent random streams.

pub mod backend;
pub mod config;
pub mod describe;
pub mod detect;
pub mod evidence;
pub mod frame_truth;
pub mod scene;
pub mod seeding;
pub mod stats;
pub mod verify;

pub use backend::SimPerception;
pub use config::SimPerceptionConfig;
pub use frame_truth::FrameTruth;
