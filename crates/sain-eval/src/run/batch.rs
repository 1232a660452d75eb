//! Running many (variant, episode) pairs in parallel and recording each as it finishes.
//!
//! The agent plugs in through [`EpisodeRunner`]; [`run_batch`] runs a list of work items on a
//! rayon pool of `jobs` threads, scores each run, appends its record to a [`RecordWriter`]
//! (flushed and synced per line, so a kill loses at most the episodes in flight) and calls a
//! progress callback. Records do not depend on the thread count: each run is deterministic
//! and the wall time is the only field measured from outside.

use rayon::prelude::*;
use sain_sim::episode::Episode;
use sain_sim::world::{EpisodeLog, WorldError};
use thiserror::Error;

use crate::report::metrics::{MetricsError, SuccessConfig};
use crate::run::shard::WorkItem;
use crate::store::records::{EpisodeRecord, RecordError, RecordWriter};

/// What one episode run produced (the world's log plus counters the world cannot know).
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeRun {
    /// The world's log of the episode.
    pub log: EpisodeLog,
    /// Model calls the agent made.
    pub model_calls: u64,
    /// Calls, failures, retries, tokens and latency per model operation (empty for runners
    /// without models).
    pub model_cost: sain_models::CostSnapshot,
    /// Times the agent's heading fallback fired (0 for runners without one).
    pub heading_fallbacks: u32,
}

/// Why one episode run failed.
#[derive(Debug, Error)]
pub enum RunError {
    /// The runner failed; `message` says why.
    #[error("variant {variant}, episode {episode_id}: {message}")]
    Failed {
        /// The variant.
        variant: String,
        /// The episode.
        episode_id: String,
        /// What went wrong.
        message: String,
    },
    /// The run's model failures passed `[models.failure].max_failure_share`; the episode was
    /// not started.
    #[error("variant {variant}, episode {episode_id} not started: {failures} of {calls} model calls failed ({:.1} %), more than models.failure.max_failure_share = {limit}; check the model servers (sain models check)", share * 100.0)]
    FailureLimit {
        /// The variant.
        variant: String,
        /// The episode not started.
        episode_id: String,
        /// Failed calls so far.
        failures: u64,
        /// Calls so far.
        calls: u64,
        /// `failures / calls`.
        share: f64,
        /// The configured limit.
        limit: f64,
    },
    /// The world refused the episode or an action.
    #[error("variant {variant}, episode {episode_id}: world: {source}")]
    World {
        /// The variant.
        variant: String,
        /// The episode.
        episode_id: String,
        /// The world's error.
        source: WorldError,
    },
}

impl RunError {
    /// A [`RunError::Failed`] for `variant` on `episode`.
    pub fn failed(variant: &str, episode: &Episode, message: impl Into<String>) -> Self {
        RunError::Failed {
            variant: variant.to_string(),
            episode_id: episode.episode_id.clone(),
            message: message.into(),
        }
    }

    /// A [`RunError::World`] for `variant` on `episode`.
    pub fn world(variant: &str, episode: &Episode, source: WorldError) -> Self {
        RunError::World {
            variant: variant.to_string(),
            episode_id: episode.episode_id.clone(),
            source,
        }
    }
}

/// Runs one episode of one variant. Implementations must be deterministic: same episode +
/// variant -> same [`EpisodeRun`].
pub trait EpisodeRunner: Sync {
    /// Runs `variant` on `episode` from start to end.
    fn run(&self, episode: &Episode, variant: &str) -> Result<EpisodeRun, RunError>;
}

/// Why a batch stopped.
#[derive(Debug, Error)]
pub enum BatchError {
    /// `jobs` was 0 or the thread pool could not be built.
    #[error("cannot start {jobs} worker threads: {message}")]
    Pool {
        /// Threads asked for.
        jobs: usize,
        /// The cause.
        message: String,
    },
    /// A work item names a variant or episode that is not in the lists.
    #[error("work item (variant {variant}, episode {episode}) is out of range")]
    BadItem {
        /// Variant index.
        variant: usize,
        /// Episode index.
        episode: usize,
    },
    /// An episode run failed.
    #[error(transparent)]
    Run(#[from] RunError),
    /// A run's log could not be scored.
    #[error("variant {variant}, episode {episode_id}: cannot score the log: {source}")]
    Metrics {
        /// The variant.
        variant: String,
        /// The episode.
        episode_id: String,
        /// The cause.
        source: MetricsError,
    },
    /// A record could not be written.
    #[error(transparent)]
    Record(#[from] RecordError),
}

/// The work of a batch.
#[derive(Debug, Clone, Copy)]
pub struct BatchSpec<'a> {
    /// The run's episodes.
    pub episodes: &'a [Episode],
    /// The run's variants.
    pub variants: &'a [String],
    /// What to run (indices into the two lists), in order of preference.
    pub items: &'a [WorkItem],
    /// Worker threads (at least 1).
    pub jobs: usize,
    /// Success thresholds for scoring.
    pub success: SuccessConfig,
}

/// Runs the items of `spec` in parallel, appending one record per finished item to `writer`
/// and calling `on_record` after each append (from the worker thread).
///
/// `now_ms` is a monotonic clock in milliseconds supplied by the caller (the library reads no
/// clock itself); it only fills `wall_ms`. The first failure stops the batch: items already
/// running finish and are recorded, the rest are not started, and the error is returned.
/// Returns the number of records written.
pub fn run_batch(
    runner: &dyn EpisodeRunner,
    spec: &BatchSpec<'_>,
    writer: &RecordWriter,
    now_ms: &(dyn Fn() -> u64 + Sync),
    on_record: &(dyn Fn(&EpisodeRecord) + Sync),
) -> Result<usize, BatchError> {
    for item in spec.items {
        if spec.variants.get(item.variant).is_none() || spec.episodes.get(item.episode).is_none() {
            return Err(BatchError::BadItem {
                variant: item.variant,
                episode: item.episode,
            });
        }
    }
    if spec.jobs == 0 {
        return Err(BatchError::Pool {
            jobs: 0,
            message: "at least one job is needed".into(),
        });
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(spec.jobs)
        .build()
        .map_err(|e| BatchError::Pool {
            jobs: spec.jobs,
            message: e.to_string(),
        })?;
    let run_one = |item: &WorkItem| -> Result<(), BatchError> {
        let (Some(variant), Some(episode)) = (
            spec.variants.get(item.variant),
            spec.episodes.get(item.episode),
        ) else {
            return Err(BatchError::BadItem {
                variant: item.variant,
                episode: item.episode,
            });
        };
        let started = now_ms();
        let run = runner.run(episode, variant)?;
        let wall_ms = now_ms().saturating_sub(started);
        let record = EpisodeRecord::from_run(variant, episode, &run, wall_ms, &spec.success)
            .map_err(|source| BatchError::Metrics {
                variant: variant.clone(),
                episode_id: episode.episode_id.clone(),
                source,
            })?;
        writer.append(&record)?;
        on_record(&record);
        Ok(())
    };
    pool.install(|| spec.items.par_iter().with_max_len(1).try_for_each(run_one))?;
    Ok(spec.items.len())
}

#[cfg(test)]
mod tests {
    use std::sync::atomic::{AtomicUsize, Ordering};

    use super::*;
    use crate::run::shard::work_items;
    use crate::store::records::read_records;
    use crate::test_support::fake_episode;

    /// A fake world: success iff the episode index is even; questions = variant length.
    struct FakeRunner {
        calls: AtomicUsize,
        fail_on: Option<&'static str>,
    }

    impl EpisodeRunner for FakeRunner {
        fn run(&self, episode: &Episode, variant: &str) -> Result<EpisodeRun, RunError> {
            self.calls.fetch_add(1, Ordering::SeqCst);
            if self.fail_on == Some(episode.episode_id.as_str()) {
                return Err(RunError::failed(variant, episode, "boom"));
            }
            let d0 = episode.start_distance_m;
            let end = if d0 < 3.0 { 0.0 } else { d0 };
            Ok(EpisodeRun {
                log: EpisodeLog {
                    start_distance_m: d0,
                    distance_to_goal_m: vec![d0, end],
                    path_length_m: d0 - end,
                    steps: 1,
                    called_stop: true,
                    dialogue: Vec::new(),
                    trajectory: Vec::new(),
                    collisions: 0,
                },
                model_calls: variant.len() as u64,
                model_cost: Default::default(),
                heading_fallbacks: 0,
            })
        }
    }

    fn episodes() -> Vec<Episode> {
        (0..12)
            .map(|i| fake_episode(&format!("e{i:02}"), f64::from(i % 5)))
            .collect()
    }

    fn run(
        jobs: usize,
        fail_on: Option<&'static str>,
    ) -> (Result<usize, BatchError>, Vec<EpisodeRecord>) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("records.jsonl");
        let writer = RecordWriter::append_to(&path).unwrap();
        let eps = episodes();
        let variants = vec!["a".to_string(), "bb".to_string()];
        let items = work_items(variants.len(), eps.len());
        let spec = BatchSpec {
            episodes: &eps,
            variants: &variants,
            items: &items,
            jobs,
            success: SuccessConfig::default(),
        };
        let runner = FakeRunner {
            calls: AtomicUsize::new(0),
            fail_on,
        };
        let seen = AtomicUsize::new(0);
        let clock = AtomicUsize::new(0);
        let now = || clock.fetch_add(7, Ordering::SeqCst) as u64;
        let result = run_batch(&runner, &spec, &writer, &now, &|_| {
            seen.fetch_add(1, Ordering::SeqCst);
        });
        let records = read_records(&path).unwrap().records;
        if result.is_ok() {
            assert_eq!(seen.load(Ordering::SeqCst), records.len());
            assert_eq!(runner.calls.load(Ordering::SeqCst), items.len());
        }
        (result, records)
    }

    fn sorted_without_wall(mut records: Vec<EpisodeRecord>) -> Vec<EpisodeRecord> {
        records = records.iter().map(EpisodeRecord::without_timings).collect();
        records.sort_by_key(EpisodeRecord::key);
        records
    }

    #[test]
    fn every_item_is_recorded_once_and_scored() {
        let (result, records) = run(2, None);
        assert_eq!(result.unwrap(), 24);
        assert_eq!(records.len(), 24);
        let r = records
            .iter()
            .find(|r| r.variant == "bb" && r.episode_id == "e01")
            .unwrap();
        assert!(r.success && r.spl == 1.0 && r.model_calls == 2);
        let far = records
            .iter()
            .find(|r| r.variant == "a" && r.episode_id == "e04")
            .unwrap();
        assert!(!far.success);
    }

    #[test]
    fn records_do_not_depend_on_the_thread_count() {
        let (_, one) = run(1, None);
        let (_, three) = run(3, None);
        assert_eq!(sorted_without_wall(one), sorted_without_wall(three));
    }

    #[test]
    fn a_failing_run_stops_the_batch_with_its_error() {
        let (result, records) = run(1, Some("e03"));
        let msg = result.unwrap_err().to_string();
        assert!(msg.contains("e03") && msg.contains("boom"), "{msg}");
        assert!(records.len() < 24);
        assert!(records.iter().all(|r| r.episode_id != "e03"));
    }

    #[test]
    fn bad_items_and_zero_jobs_are_errors() {
        let dir = tempfile::tempdir().unwrap();
        let writer = RecordWriter::append_to(&dir.path().join("r.jsonl")).unwrap();
        let eps = episodes();
        let variants = vec!["a".to_string()];
        let runner = FakeRunner {
            calls: AtomicUsize::new(0),
            fail_on: None,
        };
        let items = [WorkItem {
            variant: 1,
            episode: 0,
        }];
        let spec = BatchSpec {
            episodes: &eps,
            variants: &variants,
            items: &items,
            jobs: 1,
            success: SuccessConfig::default(),
        };
        assert!(matches!(
            run_batch(&runner, &spec, &writer, &|| 0, &|_| {}),
            Err(BatchError::BadItem { variant: 1, .. })
        ));
        let spec = BatchSpec {
            items: &[],
            jobs: 0,
            ..spec
        };
        assert!(matches!(
            run_batch(&runner, &spec, &writer, &|| 0, &|_| {}),
            Err(BatchError::Pool { jobs: 0, .. })
        ));
    }
}
