//! The shard of one task of a job array, read from its scheduler's environment
//! (`--shard auto`), so that the same command runs in every task.
//!
//! Two schedulers are read, as their documentation describes them:
//!
//! - **Slurm job arrays** (`sbatch --array=...`). In every task of an array Slurm sets
//!   `SLURM_ARRAY_TASK_ID` to that task's index, `SLURM_ARRAY_TASK_COUNT` to the number of
//!   tasks in the array, `SLURM_ARRAY_TASK_MIN` and `SLURM_ARRAY_TASK_MAX` to the lowest and
//!   highest index, and `SLURM_ARRAY_TASK_STEP` to the step of the index range (Slurm's "Job
//!   Array Support" page and the output environment variables of `sbatch(1)`). Indices are the
//!   ones given to `--array`: they need not start at 0 (`--array=1-8` starts at 1, and the
//!   page's own example, `--array=1-3`, has `SLURM_ARRAY_TASK_MIN=1`), and a range may go in
//!   steps (`--array=0-14:2`). The shard is therefore the task's position in the array,
//!   `(id - min) / step`, not its id. Slurm's controller (`_create_job_array` in
//!   `slurmctld/job_mgr.c`) takes the step from the `:step` of the specification (1 without
//!   one) and the count, minimum and maximum from the indices actually listed, so a list
//!   that is not one evenly spaced range (`--array=1,2,5`) mostly shows as
//!   `MAX != MIN + (COUNT - 1) * STEP`, refused in every task; one that passes that check
//!   has an index off the steps, refused in that index's task.
//! - **Kubernetes Indexed Jobs** (`completionMode: Indexed`). The Job controller gives every
//!   Pod a completion index from 0 to `.spec.completions - 1`, in the annotation
//!   `batch.kubernetes.io/job-completion-index` and, in each container, in the environment
//!   variable `JOB_COMPLETION_INDEX` (the `completionMode` field of the Job API, the task
//!   "Indexed Job for Parallel Processing with Static Work Assignment", and the Job
//!   controller, which adds the variable to every container of the Pod template). The count,
//!   `.spec.completions`, is not in the Pod's environment, so it is given on the command line
//!   (`--shard-count N`).
//!
//! Neither set, both set, a value that is not a whole number, and an index outside the array
//! are errors that name the variable and its value: `--shard auto` never guesses. For Slurm
//! this means that either the tasks of an array together run every shard once, or at least one
//! task fails. For Kubernetes, a `--shard-count` larger than `.spec.completions` leaves shards
//! unrun without any task noticing; `sain eval merge` then reports the missing pairs.

use std::collections::HashMap;
use std::fmt;
use std::num::NonZeroUsize;
use std::str::FromStr;

use thiserror::Error;

use crate::run::shard::{Shard, ShardError};

const SLURM_ARRAY_TASK_ID: &str = "SLURM_ARRAY_TASK_ID";
const SLURM_ARRAY_TASK_COUNT: &str = "SLURM_ARRAY_TASK_COUNT";
const SLURM_ARRAY_TASK_MIN: &str = "SLURM_ARRAY_TASK_MIN";
const SLURM_ARRAY_TASK_MAX: &str = "SLURM_ARRAY_TASK_MAX";
const SLURM_ARRAY_TASK_STEP: &str = "SLURM_ARRAY_TASK_STEP";
const SLURM_JOB_ID: &str = "SLURM_JOB_ID";
const JOB_COMPLETION_INDEX: &str = "JOB_COMPLETION_INDEX";
const SHARD_COUNT_FLAG: &str = "--shard-count";

/// Every environment variable [`shard_from_env`] reads (`SLURM_JOB_ID` only to explain that a
/// Slurm job is not an array).
pub const SCHEDULER_ENV_VARS: [&str; 7] = [
    SLURM_ARRAY_TASK_ID,
    SLURM_ARRAY_TASK_COUNT,
    SLURM_ARRAY_TASK_MIN,
    SLURM_ARRAY_TASK_MAX,
    SLURM_ARRAY_TASK_STEP,
    SLURM_JOB_ID,
    JOB_COMPLETION_INDEX,
];

/// The `--shard` argument: a shard `k/n`, or `auto` for the one of this job-array task.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShardSpec {
    /// `k/n`.
    Given(Shard),
    /// `auto`: read from the scheduler's environment ([`shard_from_env`]).
    Auto,
}

impl FromStr for ShardSpec {
    type Err = ShardError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s.trim().eq_ignore_ascii_case("auto") {
            Ok(Self::Auto)
        } else {
            s.parse().map(Self::Given)
        }
    }
}

/// The scheduler a shard was read from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scheduler {
    /// A task of a Slurm job array.
    SlurmArray,
    /// A Pod of a Kubernetes Indexed Job.
    KubernetesIndexedJob,
}

impl fmt::Display for Scheduler {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::SlurmArray => "a Slurm job array",
            Self::KubernetesIndexedJob => "a Kubernetes Indexed Job",
        })
    }
}

/// A shard read from a scheduler's environment, with what it was read from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SchedulerShard {
    /// The shard.
    pub shard: Shard,
    /// The scheduler.
    pub scheduler: Scheduler,
    /// The settings read (variables that were set, and `--shard-count` when it gave the
    /// count), with their values.
    pub read: Vec<(&'static str, usize)>,
}

impl fmt::Display for SchedulerShard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "shard {} from {} (", self.shard, self.scheduler)?;
        for (i, (name, value)) in self.read.iter().enumerate() {
            let separator = if i == 0 { "" } else { ", " };
            if name.starts_with("--") {
                write!(f, "{separator}{name} {value}")?;
            } else {
                write!(f, "{separator}{name}={value}")?;
            }
        }
        f.write_str(")")
    }
}

/// Why no shard could be read from the environment.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ShardEnvError {
    /// Neither scheduler's variable is set.
    #[error("--shard auto found no job array: neither {SLURM_ARRAY_TASK_ID} (a Slurm job array) nor {JOB_COMPLETION_INDEX} (a Kubernetes Indexed Job) is set{}; pass --shard k/n outside a job array", slurm_job_hint(*.in_slurm_job))]
    NoJobArray {
        /// `SLURM_JOB_ID` is set: a Slurm job, but not an array.
        in_slurm_job: bool,
    },
    /// Both schedulers' variables are set.
    #[error("--shard auto found both {SLURM_ARRAY_TASK_ID}={slurm_id:?} and {JOB_COMPLETION_INDEX}={kubernetes_index:?} and will not guess which scheduler to follow; unset one, or pass --shard k/n")]
    BothSchedulers {
        /// The value of `SLURM_ARRAY_TASK_ID`.
        slurm_id: String,
        /// The value of `JOB_COMPLETION_INDEX`.
        kubernetes_index: String,
    },
    /// A variable's value is not a number of the kind expected.
    #[error("--shard auto: {variable}={value:?} is not {expected}")]
    Malformed {
        /// The variable.
        variable: &'static str,
        /// Its value.
        value: String,
        /// What it should be, e.g. `a whole number`.
        expected: &'static str,
    },
    /// A Slurm array task without its array's count.
    #[error("--shard auto: {SLURM_ARRAY_TASK_ID}={id} is set but {SLURM_ARRAY_TASK_COUNT} is not; pass --shard-count N with N the number of tasks in the array")]
    SlurmCountMissing {
        /// The value of `SLURM_ARRAY_TASK_ID`.
        id: usize,
    },
    /// A Kubernetes Pod's index without the Job's count.
    #[error("--shard auto: {JOB_COMPLETION_INDEX}={index} is set (a Kubernetes Indexed Job) but not the number of shards, which is not in a Pod's environment; pass --shard-count N with N the Job's .spec.completions")]
    KubernetesCountMissing {
        /// The value of `JOB_COMPLETION_INDEX`.
        index: usize,
    },
    /// `--shard-count` and `SLURM_ARRAY_TASK_COUNT` differ.
    #[error("--shard auto: {SLURM_ARRAY_TASK_COUNT}={count} but --shard-count {shard_count}; leave out --shard-count in a Slurm array, or make the two agree")]
    CountsDisagree {
        /// The value of `SLURM_ARRAY_TASK_COUNT`.
        count: usize,
        /// `--shard-count`.
        shard_count: usize,
    },
    /// The Slurm array's indices are not one evenly spaced range.
    #[error("--shard auto: the Slurm array's indices are not one evenly spaced range ({SLURM_ARRAY_TASK_MIN}={min}, {SLURM_ARRAY_TASK_MAX}={max}, {SLURM_ARRAY_TASK_STEP}={step}, {SLURM_ARRAY_TASK_COUNT}={count}: {count} indices from {min} in steps of {step} do not end at {max}); submit a range such as --array=1-{count}, or pass --shard k/n")]
    UnevenSlurmArray {
        /// `SLURM_ARRAY_TASK_MIN` (0 when not set).
        min: usize,
        /// `SLURM_ARRAY_TASK_MAX`.
        max: usize,
        /// `SLURM_ARRAY_TASK_STEP` (1 when not set).
        step: usize,
        /// The count.
        count: usize,
    },
    /// The task's index is not one of the array's.
    #[error("--shard auto: {variable}={value} is out of range: {why}")]
    OutOfRange {
        /// The variable.
        variable: &'static str,
        /// Its value.
        value: usize,
        /// Which range it is not in.
        why: String,
    },
    /// The shard itself is invalid (not reached: the checks above come first).
    #[error(transparent)]
    Shard(#[from] ShardError),
}

fn slurm_job_hint(in_slurm_job: bool) -> &'static str {
    if in_slurm_job {
        " (SLURM_JOB_ID is set: this Slurm job is not an array; submit it with sbatch --array=1-N)"
    } else {
        ""
    }
}

const WHOLE: &str = "a whole number";
const POSITIVE: &str = "a positive whole number";

/// The shard of this job-array task from the environment `env` (variable name to value; only
/// [`SCHEDULER_ENV_VARS`] are read), and `shard_count` (`--shard-count`), which a Kubernetes
/// Indexed Job needs and a Slurm array may confirm. See the [module docs](self) for what each
/// scheduler sets and what is refused.
///
/// ```
/// use std::collections::HashMap;
/// use std::num::NonZeroUsize;
/// use sain_eval::run::shard_env::shard_from_env;
///
/// // Task 3 of `sbatch --array=1-3`.
/// let slurm: HashMap<String, String> = [
///     ("SLURM_ARRAY_TASK_ID", "3"),
///     ("SLURM_ARRAY_TASK_MIN", "1"),
///     ("SLURM_ARRAY_TASK_COUNT", "3"),
/// ]
/// .into_iter()
/// .map(|(k, v)| (k.to_string(), v.to_string()))
/// .collect();
/// assert_eq!(shard_from_env(&slurm, None).unwrap().shard.to_string(), "3/3");
///
/// // Pod 0 of an Indexed Job with `completions: 4`.
/// let pod: HashMap<String, String> = [("JOB_COMPLETION_INDEX".to_string(), "0".to_string())].into();
/// let four = NonZeroUsize::new(4);
/// assert_eq!(shard_from_env(&pod, four).unwrap().shard.to_string(), "1/4");
/// assert!(shard_from_env(&pod, None).is_err());
/// ```
pub fn shard_from_env(
    env: &HashMap<String, String>,
    shard_count: Option<NonZeroUsize>,
) -> Result<SchedulerShard, ShardEnvError> {
    let get = |name: &str| env.get(name);
    match (get(SLURM_ARRAY_TASK_ID), get(JOB_COMPLETION_INDEX)) {
        (Some(slurm_id), Some(kubernetes_index)) => Err(ShardEnvError::BothSchedulers {
            slurm_id: slurm_id.clone(),
            kubernetes_index: kubernetes_index.clone(),
        }),
        (Some(_), None) => slurm_shard(env, shard_count),
        (None, Some(_)) => kubernetes_shard(env, shard_count),
        (None, None) => Err(ShardEnvError::NoJobArray {
            in_slurm_job: get(SLURM_JOB_ID).is_some(),
        }),
    }
}

/// Reads `variable` when it is set: a whole number, positive when `expected` is [`POSITIVE`].
/// Records what it read in `read`.
fn number(
    env: &HashMap<String, String>,
    variable: &'static str,
    expected: &'static str,
    read: &mut Vec<(&'static str, usize)>,
) -> Result<Option<usize>, ShardEnvError> {
    let Some(value) = env.get(variable) else {
        return Ok(None);
    };
    let malformed = || ShardEnvError::Malformed {
        variable,
        value: value.clone(),
        expected,
    };
    let n: usize = value.trim().parse().map_err(|_| malformed())?;
    if n == 0 && expected == POSITIVE {
        return Err(malformed());
    }
    read.push((variable, n));
    Ok(Some(n))
}

fn slurm_shard(
    env: &HashMap<String, String>,
    shard_count: Option<NonZeroUsize>,
) -> Result<SchedulerShard, ShardEnvError> {
    let mut read = Vec::new();
    let id = number(env, SLURM_ARRAY_TASK_ID, WHOLE, &mut read)?.unwrap_or_default();
    let min = number(env, SLURM_ARRAY_TASK_MIN, WHOLE, &mut read)?.unwrap_or(0);
    let step = number(env, SLURM_ARRAY_TASK_STEP, POSITIVE, &mut read)?.unwrap_or(1);
    let max = number(env, SLURM_ARRAY_TASK_MAX, WHOLE, &mut read)?;
    let count = match (
        number(env, SLURM_ARRAY_TASK_COUNT, POSITIVE, &mut read)?,
        shard_count.map(NonZeroUsize::get),
    ) {
        (Some(count), Some(shard_count)) if count != shard_count => {
            return Err(ShardEnvError::CountsDisagree { count, shard_count })
        }
        (Some(count), _) => count,
        (None, Some(shard_count)) => {
            read.push((SHARD_COUNT_FLAG, shard_count));
            shard_count
        }
        (None, None) => return Err(ShardEnvError::SlurmCountMissing { id }),
    };
    if let Some(max) = max {
        let last = (count - 1)
            .checked_mul(step)
            .and_then(|span| span.checked_add(min));
        if last != Some(max) {
            return Err(ShardEnvError::UnevenSlurmArray {
                min,
                max,
                step,
                count,
            });
        }
    }
    let out_of_range = |why: String| ShardEnvError::OutOfRange {
        variable: SLURM_ARRAY_TASK_ID,
        value: id,
        why,
    };
    let Some(offset) = id.checked_sub(min) else {
        return Err(out_of_range(format!(
            "it is below {SLURM_ARRAY_TASK_MIN}={min}"
        )));
    };
    if offset % step != 0 {
        return Err(out_of_range(format!(
            "it is not on the array's steps ({SLURM_ARRAY_TASK_MIN}={min}, {SLURM_ARRAY_TASK_STEP}={step})"
        )));
    }
    let position = offset / step;
    if position >= count {
        return Err(out_of_range(format!(
            "counting from {SLURM_ARRAY_TASK_MIN}={min} in steps of {step} it is task {} of an array of {count}",
            position + 1
        )));
    }
    Ok(SchedulerShard {
        shard: Shard::new(position + 1, count)?,
        scheduler: Scheduler::SlurmArray,
        read,
    })
}

fn kubernetes_shard(
    env: &HashMap<String, String>,
    shard_count: Option<NonZeroUsize>,
) -> Result<SchedulerShard, ShardEnvError> {
    let mut read = Vec::new();
    let index = number(env, JOB_COMPLETION_INDEX, WHOLE, &mut read)?.unwrap_or_default();
    let Some(count) = shard_count.map(NonZeroUsize::get) else {
        return Err(ShardEnvError::KubernetesCountMissing { index });
    };
    read.push((SHARD_COUNT_FLAG, count));
    if index >= count {
        return Err(ShardEnvError::OutOfRange {
            variable: JOB_COMPLETION_INDEX,
            value: index,
            why: format!(
                "indices run from 0 to {} with --shard-count {count} (set --shard-count to the Job's .spec.completions)",
                count - 1
            ),
        });
    }
    Ok(SchedulerShard {
        shard: Shard::new(index + 1, count)?,
        scheduler: Scheduler::KubernetesIndexedJob,
        read,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(pairs: &[(&str, &str)]) -> HashMap<String, String> {
        pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect()
    }

    fn count(n: usize) -> Option<NonZeroUsize> {
        NonZeroUsize::new(n)
    }

    /// The variables Slurm sets in task `id` of `--array=min-max:step`, with `count` tasks.
    fn slurm(id: usize, min: usize, max: usize, step: usize, n: usize) -> HashMap<String, String> {
        let (id, min, max, step, n) = (
            id.to_string(),
            min.to_string(),
            max.to_string(),
            step.to_string(),
            n.to_string(),
        );
        env(&[
            ("SLURM_JOB_ID", "4242"),
            ("SLURM_ARRAY_TASK_ID", &id),
            ("SLURM_ARRAY_TASK_MIN", &min),
            ("SLURM_ARRAY_TASK_MAX", &max),
            ("SLURM_ARRAY_TASK_STEP", &step),
            ("SLURM_ARRAY_TASK_COUNT", &n),
        ])
    }

    fn shard(k: usize, n: usize) -> Shard {
        Shard::new(k, n).unwrap()
    }

    #[test]
    fn auto_or_k_of_n_parses() {
        assert_eq!("auto".parse::<ShardSpec>().unwrap(), ShardSpec::Auto);
        assert_eq!(" AUTO ".parse::<ShardSpec>().unwrap(), ShardSpec::Auto);
        assert_eq!(
            "2/4".parse::<ShardSpec>().unwrap(),
            ShardSpec::Given(shard(2, 4))
        );
        assert!(matches!(
            "atuo".parse::<ShardSpec>(),
            Err(ShardError::Syntax { .. })
        ));
        assert!(matches!(
            "0/4".parse::<ShardSpec>(),
            Err(ShardError::OutOfRange { .. })
        ));
    }

    #[test]
    fn slurm_array_from_zero() {
        // sbatch --array=0-3
        for id in 0..4 {
            let found = shard_from_env(&slurm(id, 0, 3, 1, 4), None).unwrap();
            assert_eq!(found.shard, shard(id + 1, 4));
            assert_eq!(found.scheduler, Scheduler::SlurmArray);
        }
        // Only the task id and the count (no MIN, MAX or STEP): ids from 0.
        let bare = env(&[
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ]);
        assert_eq!(shard_from_env(&bare, None).unwrap().shard, shard(3, 3));
    }

    #[test]
    fn slurm_array_from_one() {
        // sbatch --array=1-3: the example of Slurm's job array page.
        let shards: Vec<Shard> = (1..=3)
            .map(|id| shard_from_env(&slurm(id, 1, 3, 1, 3), None).unwrap().shard)
            .collect();
        assert_eq!(shards, [shard(1, 3), shard(2, 3), shard(3, 3)]);
        let found = shard_from_env(&slurm(2, 1, 3, 1, 3), None).unwrap();
        assert_eq!(
            found.to_string(),
            "shard 2/3 from a Slurm job array (SLURM_ARRAY_TASK_ID=2, SLURM_ARRAY_TASK_MIN=1, \
             SLURM_ARRAY_TASK_STEP=1, SLURM_ARRAY_TASK_MAX=3, SLURM_ARRAY_TASK_COUNT=3)"
        );
        // An agreeing --shard-count is accepted.
        assert_eq!(
            shard_from_env(&slurm(3, 1, 3, 1, 3), count(3))
                .unwrap()
                .shard,
            shard(3, 3)
        );
    }

    #[test]
    fn slurm_array_in_steps() {
        // sbatch --array=10-18:4 has the tasks 10, 14 and 18.
        let shards: Vec<Shard> = [10, 14, 18]
            .iter()
            .map(|&id| {
                shard_from_env(&slurm(id, 10, 18, 4, 3), None)
                    .unwrap()
                    .shard
            })
            .collect();
        assert_eq!(shards, [shard(1, 3), shard(2, 3), shard(3, 3)]);
        let off_step = shard_from_env(&slurm(12, 10, 18, 4, 3), None).unwrap_err();
        assert!(
            matches!(
                off_step,
                ShardEnvError::OutOfRange {
                    variable: "SLURM_ARRAY_TASK_ID",
                    value: 12,
                    ..
                }
            ),
            "{off_step}"
        );
    }

    #[test]
    fn kubernetes_indexed_job_with_the_count() {
        for index in 0..3 {
            let pod = env(&[("JOB_COMPLETION_INDEX", &index.to_string())]);
            let found = shard_from_env(&pod, count(3)).unwrap();
            assert_eq!(found.shard, shard(index + 1, 3));
            assert_eq!(found.scheduler, Scheduler::KubernetesIndexedJob);
        }
        let pod = env(&[("JOB_COMPLETION_INDEX", "1")]);
        assert_eq!(
            shard_from_env(&pod, count(3)).unwrap().to_string(),
            "shard 2/3 from a Kubernetes Indexed Job (JOB_COMPLETION_INDEX=1, --shard-count 3)"
        );
        let missing = shard_from_env(&pod, None).unwrap_err();
        assert_eq!(missing, ShardEnvError::KubernetesCountMissing { index: 1 });
        let msg = missing.to_string();
        assert!(
            msg.contains("JOB_COMPLETION_INDEX=1") && msg.contains("--shard-count N"),
            "{msg}"
        );
        assert!(msg.contains(".spec.completions"), "{msg}");
    }

    #[test]
    fn neither_scheduler_is_an_error() {
        let err = shard_from_env(&env(&[("HOME", "/root")]), count(3)).unwrap_err();
        assert_eq!(
            err,
            ShardEnvError::NoJobArray {
                in_slurm_job: false
            }
        );
        let msg = err.to_string();
        assert!(
            msg.contains("SLURM_ARRAY_TASK_ID") && msg.contains("JOB_COMPLETION_INDEX"),
            "{msg}"
        );
        // A Slurm job that is not an array is told so.
        let err = shard_from_env(&env(&[("SLURM_JOB_ID", "4242")]), None).unwrap_err();
        assert!(err.to_string().contains("not an array"), "{err}");
        // Both set: no guess.
        let both = env(&[
            ("SLURM_ARRAY_TASK_ID", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "2"),
            ("JOB_COMPLETION_INDEX", "0"),
        ]);
        let err = shard_from_env(&both, count(2)).unwrap_err();
        assert!(matches!(err, ShardEnvError::BothSchedulers { .. }), "{err}");
        assert!(
            err.to_string().contains("SLURM_ARRAY_TASK_ID=\"1\"")
                && err.to_string().contains("JOB_COMPLETION_INDEX=\"0\""),
            "{err}"
        );
    }

    #[test]
    fn malformed_values_name_the_variable_and_value() {
        let cases = [
            ("SLURM_ARRAY_TASK_ID", "two"),
            ("SLURM_ARRAY_TASK_ID", "-1"),
            ("SLURM_ARRAY_TASK_ID", ""),
            ("SLURM_ARRAY_TASK_COUNT", "3.0"),
            ("SLURM_ARRAY_TASK_COUNT", "0"),
            ("SLURM_ARRAY_TASK_MIN", "x"),
            ("SLURM_ARRAY_TASK_STEP", "0"),
            ("SLURM_ARRAY_TASK_MAX", "3 tasks"),
            ("JOB_COMPLETION_INDEX", "1e3"),
            ("JOB_COMPLETION_INDEX", "-0"),
        ];
        for (variable, value) in cases {
            // Task 1 of --array=1-3, or a Pod, with one value spoilt.
            let mut vars = if variable.starts_with("SLURM") {
                slurm(1, 1, 3, 1, 3)
            } else {
                HashMap::new()
            };
            vars.insert(variable.to_string(), value.to_string());
            let err = shard_from_env(&vars, count(3)).unwrap_err();
            assert!(
                matches!(&err, ShardEnvError::Malformed { variable: v, value: x, .. } if *v == variable && x == value),
                "{variable}={value}: {err:?}"
            );
            assert!(
                err.to_string().contains(&format!("{variable}={value:?}")),
                "{err}"
            );
        }
    }

    #[test]
    fn an_index_at_or_beyond_the_count_is_refused() {
        // Kubernetes: index 3 of a count of 3.
        let pod = env(&[("JOB_COMPLETION_INDEX", "3")]);
        let err = shard_from_env(&pod, count(3)).unwrap_err();
        assert!(
            matches!(
                err,
                ShardEnvError::OutOfRange {
                    variable: "JOB_COMPLETION_INDEX",
                    value: 3,
                    ..
                }
            ),
            "{err:?}"
        );
        assert!(
            err.to_string()
                .contains("JOB_COMPLETION_INDEX=3 is out of range"),
            "{err}"
        );
        // Slurm: ids from 1 read as if from 0 (no MIN) put the last task past the count.
        let no_min = env(&[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ]);
        let err = shard_from_env(&no_min, None).unwrap_err();
        assert!(
            matches!(
                err,
                ShardEnvError::OutOfRange {
                    variable: "SLURM_ARRAY_TASK_ID",
                    value: 3,
                    ..
                }
            ),
            "{err:?}"
        );
        assert!(err.to_string().contains("task 4 of an array of 3"), "{err}");
        // Slurm: an id below the array's minimum.
        let below = env(&[
            ("SLURM_ARRAY_TASK_ID", "0"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ]);
        let err = shard_from_env(&below, None).unwrap_err();
        assert!(
            err.to_string().contains("below SLURM_ARRAY_TASK_MIN=1"),
            "{err}"
        );
    }

    #[test]
    fn slurm_arrays_that_would_skip_shards_are_refused() {
        // sbatch --array=1,2,5: three tasks, MIN 1, MAX 5, STEP 1. Every task is refused, not
        // only task 5.
        for id in [1, 2, 5] {
            let err = shard_from_env(&slurm(id, 1, 5, 1, 3), None).unwrap_err();
            assert_eq!(
                err,
                ShardEnvError::UnevenSlurmArray {
                    min: 1,
                    max: 5,
                    step: 1,
                    count: 3
                }
            );
            assert!(err.to_string().contains("--array=1-3"), "{err}");
        }
        // A disagreeing --shard-count, and a missing count.
        let err = shard_from_env(&slurm(1, 1, 3, 1, 3), count(4)).unwrap_err();
        assert_eq!(
            err,
            ShardEnvError::CountsDisagree {
                count: 3,
                shard_count: 4
            }
        );
        let no_count = env(&[("SLURM_ARRAY_TASK_ID", "1"), ("SLURM_ARRAY_TASK_MIN", "1")]);
        assert_eq!(
            shard_from_env(&no_count, None).unwrap_err(),
            ShardEnvError::SlurmCountMissing { id: 1 }
        );
        assert_eq!(
            shard_from_env(&no_count, count(2)).unwrap().shard,
            shard(1, 2)
        );
    }

    #[test]
    fn every_task_of_an_array_gets_its_own_shard() {
        // The tasks of --array=min-max:step together take every shard of the count once.
        for (min, step, n) in [(0, 1, 5), (1, 1, 4), (3, 2, 6), (7, 5, 1)] {
            let max = min + (n - 1) * step;
            let mut shards: Vec<usize> = (0..n)
                .map(|i| {
                    let id = min + i * step;
                    let found = shard_from_env(&slurm(id, min, max, step, n), None).unwrap();
                    assert_eq!(found.shard.count(), n);
                    found.shard.index()
                })
                .collect();
            shards.sort_unstable();
            assert_eq!(shards, (1..=n).collect::<Vec<_>>(), "{min}-{max}:{step}");
        }
    }
}
