//! The built-in perception backend: [`sain_models::Perception`] and [`sain_models::Vlm`]
//! for the built-in world, behaving like an imperfect detector, segmenter and VLM. It uses the
//! world's per-pixel instance ids (as a simulator's semantic sensor) and, for objects visible in
//! a frame, their annotated visual attributes; every statement is limited to what the frame
//! shows.
//!
//! - [`config`]: every noise parameter, documented ([`SimPerceptionConfig`]).
//! - [`frame_truth`]: a frame's ground truth and per-object visibility ([`FrameTruth`]).
//! - [`evidence`]: visibility to evidence strength, the driver of every noise term.
//! - [`detect`], [`segment`], [`verify`], [`describe`], [`scene`]: the operations.
//! - [`colour`]: colour read from the pixels of a marked region and the backend's own colour
//!   names.
//! - [`room_cues`]: the backend's own commonsense of rooms, and room recognition from the
//!   objects in view (the house's room layout is never read).
//! - [`backend`]: [`SimPerception`], which implements the traits.
//! - [`stats`]: measured precision, recall and attribute accuracy by distance band.
//! - [`seeding`]: order-independent random streams.

pub mod backend;
pub mod colour;
pub mod config;
pub mod describe;
pub mod detect;
pub mod evidence;
pub mod frame_truth;
pub mod room_cues;
pub mod scene;
pub mod seeding;
pub mod segment;
pub mod stats;
pub mod verify;

pub use backend::SimPerception;
pub use config::SimPerceptionConfig;
pub use frame_truth::FrameTruth;
