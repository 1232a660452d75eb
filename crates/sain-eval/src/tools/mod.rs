//! Support for the CLI's inspection commands (`sain render`, `sain stats`, `sain maps`, `sain models`, `sain play`): action scripts, episode pictures and statistics, frame folders and tours, `.npy` files, maps from recorded frames, model-call listings.

pub mod action_script;
pub mod episode_render;
pub mod episode_stats;
pub mod frames_folder;
pub mod frames_tour;
pub mod maps_from_frames;
pub mod model_calls;
pub mod npy;
pub mod perception_stats;
