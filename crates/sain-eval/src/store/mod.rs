//! Storing runs: the per-episode records, the manifest, the run folder with its lock, merging run folders, size-bounded file reading.

pub mod bounded_file;
pub mod manifest;
pub mod merge;
pub mod records;
pub mod run_folder;
pub mod run_lock;
