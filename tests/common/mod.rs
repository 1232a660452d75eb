//! Helpers shared by the end-to-end tests of the `sain` binary (each test file uses some).
#![allow(dead_code)]

pub mod model_servers;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use sain_eval::run::shard_env::SCHEDULER_ENV_VARS;
use sain_eval::store::records::{read_records, EpisodeRecord};
use sain_sim::episode::{generate_episodes, write_episodes, Episode, EpisodeGeneratorConfig};

/// Runs the `sain` binary with `args`.
pub fn sain(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sain"))
        .args(args)
        .output()
        .expect("run sain")
}

/// Runs the `sain` binary with `args` as one task of a job array: of the variables that
/// `--shard auto` reads, the child sees only `env` (as the scheduler would set them), whatever
/// the test itself runs under.
pub fn sain_in_job(args: &[&str], env: &[(&str, String)]) -> Output {
    let mut command = Command::new(env!("CARGO_BIN_EXE_sain"));
    for name in SCHEDULER_ENV_VARS {
        command.env_remove(name);
    }
    command
        .args(args)
        .envs(env.iter().map(|(name, value)| (name, value)))
        .output()
        .expect("run sain")
}

/// Standard output and standard error of a run, concatenated.
pub fn text(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// A local port where nothing listens (bound, then released).
pub fn closed_port() -> u16 {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").expect("bind a local port");
    listener.local_addr().expect("local address").port()
}

/// `count` seeded episodes in one house.
pub fn episodes(count: usize) -> Vec<Episode> {
    let config = EpisodeGeneratorConfig {
        episodes_per_house: count,
        ..EpisodeGeneratorConfig::default()
    };
    generate_episodes(count, 5, &config).unwrap()
}

/// Writes a small episode file (`count` episodes in one house) and returns its path.
pub fn episode_file(dir: &Path, count: usize) -> PathBuf {
    let path = dir.join("episodes.jsonl");
    write_episodes(&path, &episodes(count)).unwrap();
    path
}

/// The records of a run folder, sorted by key, without wall times and model latencies.
pub fn results(folder: &Path) -> Vec<EpisodeRecord> {
    let scan = read_records(&folder.join("records.jsonl")).unwrap();
    assert!(scan.damaged_tail.is_none());
    let mut records: Vec<EpisodeRecord> = scan
        .records
        .iter()
        .map(EpisodeRecord::without_timings)
        .collect();
    records.sort_by_key(EpisodeRecord::key);
    records
}
