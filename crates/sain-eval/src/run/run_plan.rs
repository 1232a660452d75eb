//! What a benchmark run (`sain eval`) runs: its variants (from the options, the preset or
//! the manifest of the run it resumes, checked), its worker threads, that a file's episodes
//! fit the world, and the runner that serves each variant.

use sain_sim::episode::{check_episode_set, Episode};
use sain_sim::world::WorldConfig;
use thiserror::Error;

use crate::config::preset::{TablePreset, AGENT_VARIANTS};
use crate::run::agent_run::AgentRunner;
use crate::run::batch::{EpisodeRun, EpisodeRunner, RunError};
use crate::run::reference::{ExpertRunner, EXPERT_VARIANT};
use crate::store::manifest::RunManifest;

/// Worker threads allowed per core without `--force-jobs` (MAX_JOBS_PER_CORE): more only
/// adds memory and start-up time, since episodes are CPU-bound.
pub const MAX_JOBS_PER_CORE: usize = 4;

/// Why a run cannot start as asked.
#[derive(Debug, Error)]
pub enum RunPlanError {
    /// No variant was given.
    #[error("no variant to run; give --preset or --variants")]
    NoVariant,
    /// A variant is not known.
    #[error("unknown variant {variant:?}; known variants: {known}")]
    UnknownVariant {
        /// The variant.
        variant: String,
        /// Every known variant, comma-separated.
        known: String,
    },
    /// A variant is listed twice.
    #[error("variant {variant:?} is listed twice")]
    DuplicateVariant {
        /// The variant.
        variant: String,
    },
    /// `--jobs 0`.
    #[error("--jobs must be at least 1")]
    NoJobs,
    /// More jobs than [`MAX_JOBS_PER_CORE`] allows.
    #[error("--jobs {jobs} is more than {MAX_JOBS_PER_CORE} per core ({max} on this machine's {cores} core(s), MAX_JOBS_PER_CORE); pass --force-jobs to run that many threads anyway")]
    TooManyJobs {
        /// Jobs asked for.
        jobs: usize,
        /// Jobs allowed.
        max: usize,
        /// Cores of the machine.
        cores: usize,
    },
    /// Episodes of a file do not fit the world.
    #[error("{} of {count} episodes from {source_name} do not fit the world; nothing was run:\n{}", problems.len(), problems.iter().map(|p| format!("  {p}")).collect::<Vec<_>>().join("\n"))]
    EpisodesDoNotFit {
        /// Each problem, one line.
        problems: Vec<String>,
        /// Episodes checked.
        count: usize,
        /// Where the episodes came from.
        source_name: String,
    },
}

/// Every variant name `sain eval` accepts.
pub fn known_variants() -> Vec<&'static str> {
    let mut all: Vec<&'static str> = AGENT_VARIANTS.to_vec();
    all.push(EXPERT_VARIANT);
    all
}

/// Fails unless `variants` is a non-empty list of known variants, each once.
pub fn check_variants(variants: &[String]) -> Result<(), RunPlanError> {
    if variants.is_empty() {
        return Err(RunPlanError::NoVariant);
    }
    let known = known_variants();
    for (i, v) in variants.iter().enumerate() {
        if !known.contains(&v.as_str()) {
            return Err(RunPlanError::UnknownVariant {
                variant: v.clone(),
                known: known.join(", "),
            });
        }
        if variants[..i].contains(v) {
            return Err(RunPlanError::DuplicateVariant { variant: v.clone() });
        }
    }
    Ok(())
}

/// The preset and variants of a run: the options' `variants` and `preset` first, then those
/// of the manifest of the run it resumes (`previous`), else the main preset.
pub fn resolve_variants(
    variants: &[String],
    preset: Option<TablePreset>,
    previous: Option<&RunManifest>,
) -> (Option<TablePreset>, Vec<String>) {
    let resolved_preset = preset
        .or(previous.and_then(|m| m.preset))
        .or_else(|| (variants.is_empty() && previous.is_none()).then_some(TablePreset::Main));
    let names = |p: TablePreset| p.variants().iter().map(|v| v.to_string()).collect();
    let resolved: Vec<String> = if !variants.is_empty() {
        variants.to_vec()
    } else if let Some(p) = preset {
        names(p)
    } else if let Some(m) = previous {
        m.variants.clone()
    } else {
        names(TablePreset::Main)
    };
    (resolved_preset, resolved)
}

/// The worker threads of a run: `jobs` (default: the cores), checked against
/// [`MAX_JOBS_PER_CORE`] unless `force`.
pub fn worker_threads(
    jobs: Option<usize>,
    force: bool,
    cores: usize,
) -> Result<usize, RunPlanError> {
    let cores = cores.max(1);
    let jobs = jobs.unwrap_or(cores);
    if jobs == 0 {
        return Err(RunPlanError::NoJobs);
    }
    let max = cores.saturating_mul(MAX_JOBS_PER_CORE);
    if jobs > max && !force {
        return Err(RunPlanError::TooManyJobs { jobs, max, cores });
    }
    Ok(jobs)
}

/// Checks every episode of a file against the world before the first runs, so that a bad
/// episode cannot stop the run half-way; `source_name` says where they came from.
pub fn check_episodes_fit(
    episodes: &[Episode],
    world: &WorldConfig,
    source_name: &str,
) -> Result<(), RunPlanError> {
    let problems = check_episode_set(episodes, &world.generator, &world.navigation);
    if problems.is_empty() {
        return Ok(());
    }
    Err(RunPlanError::EpisodesDoNotFit {
        problems: problems.iter().map(|p| p.to_string()).collect(),
        count: episodes.len(),
        source_name: source_name.to_string(),
    })
}

/// Routes [`EXPERT_VARIANT`] to the reference runner and every other variant to the agent.
pub struct VariantRunner {
    /// Runs the expert reference.
    pub expert: ExpertRunner,
    /// Runs the agent variants.
    pub agent: AgentRunner,
}

impl EpisodeRunner for VariantRunner {
    fn run(&self, episode: &Episode, variant: &str) -> Result<EpisodeRun, RunError> {
        if variant == EXPERT_VARIANT {
            self.expert.run(episode, variant)
        } else {
            self.agent.run(episode, variant)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn variants_are_checked_and_resolved() {
        assert!(matches!(check_variants(&[]), Err(RunPlanError::NoVariant)));
        let twice = vec![EXPERT_VARIANT.to_string(), EXPERT_VARIANT.to_string()];
        assert!(check_variants(&twice)
            .unwrap_err()
            .to_string()
            .contains("twice"));
        let (preset, variants) = resolve_variants(&[], None, None);
        assert_eq!(preset, Some(TablePreset::Main));
        check_variants(&variants).unwrap();
        let (preset, variants) = resolve_variants(&twice[..1], None, None);
        assert_eq!((preset, variants), (None, twice[..1].to_vec()));
    }

    #[test]
    fn jobs_are_bounded_per_core() {
        assert_eq!(worker_threads(None, false, 2).unwrap(), 2);
        assert!(worker_threads(Some(0), false, 2).is_err());
        let msg = worker_threads(Some(9), false, 2).unwrap_err().to_string();
        assert!(
            msg.contains("MAX_JOBS_PER_CORE") && msg.contains("--force-jobs"),
            "{msg}"
        );
        assert_eq!(worker_threads(Some(9), true, 2).unwrap(), 9);
    }
}
