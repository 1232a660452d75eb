//! Configuration: the one configuration tree (`sain_config`) and the table presets.

pub mod preset;
pub mod sain_config;
