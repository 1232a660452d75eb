//! `sain eval`: the benchmark. Runs variants on an episode set in parallel, records every
//! (variant, episode) as it finishes, resumes after a kill, splits into shards, merges shards,
//! and writes the paper's tables (Markdown, CSV, JSON) and the budget plot.

use std::collections::HashMap;
use std::io::IsTerminal;
use std::num::NonZeroUsize;
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use sain_eval::config::preset::TablePreset;
use sain_eval::report::metrics::SuccessConfig;
use sain_eval::report::tables::{build_report, Report, ReportOptions};
use sain_eval::run::agent_run::AgentRunner;
use sain_eval::run::batch::{run_batch, BatchSpec};
use sain_eval::run::eval_set::EvalSet;
use sain_eval::run::model_set::ModelSource;
use sain_eval::run::oracle::{OracleKind, OracleSource};
use sain_eval::run::reference::{ExpertRunner, EXPERT_VARIANT};
use sain_eval::run::run_plan::{
    check_episodes_fit, check_variants, resolve_variants, worker_threads, VariantRunner,
};
use sain_eval::run::shard::{work_items, Shard};
use sain_eval::run::shard_env::{shard_from_env, ShardSpec, SCHEDULER_ENV_VARS};
use sain_eval::store::manifest::RunManifest;
use sain_eval::store::merge::merge_runs;
use sain_eval::store::records::{record_keys, write_records, RecordWriter};
use sain_eval::store::run_folder::{pending_items, RunFolder, RunFolderError};
use sain_sim::episode::{read_episodes, Episode};

use crate::config::SainConfig;

/// Arguments of `sain eval`.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct EvalArgs {
    /// `merge`: combine the records of several run folders.
    #[command(subcommand)]
    pub command: Option<EvalCommand>,
    /// Options of a run.
    #[command(flatten)]
    pub run: RunArgs,
}

/// Subcommands of `sain eval`.
#[derive(Debug, Subcommand)]
pub enum EvalCommand {
    /// Merge the records of run folders (e.g. the shards of one run) and write the report.
    Merge(MergeArgs),
    /// Rewrite the reports (report.md, .csv, .json, budget_plot.png, report.html) of an
    /// existing run folder from its records.
    Report(ReportArgs),
}

/// Arguments of `sain eval report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// The run folder.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// Options of `sain eval` (a run).
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Table preset: main, budget, ablation or failures (default main, or the run's own when
    /// resuming).
    #[arg(long)]
    pub preset: Option<TablePreset>,
    /// Comma-separated variants instead of the preset's (the preset still sets the layout).
    /// Agent variants: fbe, vlfm, sain-d0, sain-d1, sain-d, info-only, info-route,
    /// info-disamb, balanced, no-similarity-verifier, no-room, no-route, no-history,
    /// no-vqa-filter, sain-d-paper (SAIN-D with the matcher's route choice alone); and
    /// `expert`, a ground-truth shortest-path reference (an upper bound, not an agent).
    #[arg(long, value_delimiter = ',')]
    pub variants: Vec<String>,
    /// Episode file (.jsonl or .jsonl.gz) instead of a built-in set.
    #[arg(long, value_name = "FILE", conflicts_with = "set")]
    pub episodes: Option<PathBuf>,
    /// Built-in episode set: main (500 episodes, 50 houses) or ci (20 episodes, 4 houses).
    /// Default main.
    #[arg(long)]
    pub set: Option<EvalSet>,
    /// Use only the first N episodes.
    #[arg(long, value_name = "N")]
    pub limit: Option<usize>,
    /// Run folder (manifest, episodes, records, reports).
    #[arg(long, value_name = "DIR", required = true)]
    pub out: Option<PathBuf>,
    /// Worker threads (default: the available cores; at most MAX_JOBS_PER_CORE = 4 per core
    /// unless --force-jobs).
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Allow --jobs above 4 per core.
    #[arg(long)]
    pub force_jobs: bool,
    /// Continue the run in --out: skip recorded pairs, redo a damaged last record. Options
    /// left out are taken from the folder's manifest.
    #[arg(long)]
    pub resume: bool,
    /// Run only shard k of n (1-based, e.g. 2/4) of the (variant, episode) work. `auto`: the
    /// shard of this job-array task, from Slurm (SLURM_ARRAY_TASK_ID, _MIN, _STEP, _MAX,
    /// _COUNT) or a Kubernetes Indexed Job (JOB_COMPLETION_INDEX, with --shard-count); see
    /// docs/scale-out.md.
    #[arg(long, value_name = "K/N|auto")]
    pub shard: Option<ShardSpec>,
    /// With --shard auto: the number of shards. Needed in a Kubernetes Indexed Job (its
    /// .spec.completions); in a Slurm array it must equal SLURM_ARRAY_TASK_COUNT.
    #[arg(long, value_name = "N", requires = "shard")]
    pub shard_count: Option<NonZeroUsize>,
    /// Record or replay the model requests.
    #[command(flatten)]
    pub tape: super::model_tape::ModelTapeArgs,
}

/// Arguments of `sain eval merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Run folders to merge.
    #[arg(required = true, num_args = 1..)]
    pub folders: Vec<PathBuf>,
    /// Output folder (must not hold records yet; locked while the merge writes it).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// Runs `sain eval`.
pub fn run(args: &EvalArgs, config: &SainConfig) -> Result<()> {
    match &args.command {
        Some(EvalCommand::Merge(merge)) => run_merge(merge),
        Some(EvalCommand::Report(report)) => run_report(report),
        None => run_eval(&args.run, config),
    }
}

fn run_eval(args: &RunArgs, config: &SainConfig) -> Result<()> {
    let Some(out) = &args.out else {
        bail!("--out DIR is required");
    };
    if args.limit == Some(0) {
        bail!("--limit must be at least 1");
    }
    let requested_shard = requested_shard(args)?;
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get);
    let jobs = worker_threads(args.jobs, args.force_jobs, cores)?;
    let folder = RunFolder::new(out);
    // When resuming, options left out come from the folder's manifest; a folder without one
    // holds nothing to resume.
    let previous = if args.resume {
        if !folder.manifest_path().exists() && folder.read_records()?.is_empty() {
            return Err(RunFolderError::NothingToResume {
                dir: out.to_path_buf(),
            }
            .into());
        }
        folder
            .manifest_path()
            .exists()
            .then(|| folder.read_manifest())
            .transpose()?
    } else {
        None
    };
    let (preset, variants) = resolve_variants(&args.variants, args.preset, previous.as_ref());
    check_variants(&variants)?;
    let shard = requested_shard.or(previous.as_ref().and_then(|m| m.shard));

    let (source, mut episodes, from_file) = match (&args.episodes, args.set, &previous) {
        (Some(path), _, _) => (
            format!("file:{}", path.display()),
            read_episodes(path).context("cannot read the episode file")?,
            true,
        ),
        (None, Some(set), _) => (format!("set:{set}"), generate_set(set)?, false),
        (None, None, Some(m)) => (m.episodes.source.clone(), folder.read_episodes()?, true),
        (None, None, None) => (
            format!("set:{}", EvalSet::Main),
            generate_set(EvalSet::Main)?,
            false,
        ),
    };
    if let Some(limit) = args.limit {
        episodes.truncate(limit);
    }
    if from_file {
        // Built-in sets are consistent by construction; a file is checked whole before the
        // first episode runs, so that a bad episode cannot stop the run half-way.
        check_episodes_fit(&episodes, &config.world, &source)?;
    }
    // Every configured model server is reached once before any record is claimed.
    let models = ModelSource::new(&config.models).context("cannot build the model backends")?;
    let oracle = OracleSource::new(&config.oracle, None).context("cannot set up the oracle")?;
    let (models, oracle, tape) = args.tape.apply(models, oracle)?;
    let agent_variants = variants.iter().any(|v| v != EXPERT_VARIANT);
    if agent_variants {
        for server in models.reach()? {
            eprintln!(
                "reached {} at {} (serves {})",
                server.server,
                server.url,
                server.trait_names()
            );
        }
        oracle.reach()?;
        if oracle.kind() != OracleKind::Rules {
            eprintln!("reached the {} oracle", oracle.describe());
        }
    } else if !models.used().servers.is_empty() {
        bail!("[models.http] is configured, but the variants ({}) call no model; remove it or add an agent variant", variants.join(", "));
    } else if oracle.kind() != OracleKind::Rules {
        bail!("[oracle] kind = \"{}\", but the variants ({}) ask no questions; remove it or add an agent variant", oracle.kind().name(), variants.join(", "));
    }
    let settings = serde_json::json!({
        "config": config,
        "models_used": agent_variants.then(|| models.used()),
        "success": SuccessConfig::default(),
    });
    let manifest = RunManifest::new(preset, &source, &episodes, &variants, shard, settings)?;
    // `prepared` holds the folder's lock until this function returns.
    let prepared = folder.prepare(&manifest, &episodes, args.resume)?;
    if let Some(pid) = prepared.lock.stale_pid() {
        eprintln!(
            "{}: took over the lock of process {pid}, which ended without releasing it",
            prepared.lock.path().display()
        );
    }
    if let Some(tail) = &prepared.repaired_tail {
        eprintln!(
            "{}:{}: damaged last record ({}) removed; its episode runs again",
            folder.records_path().display(),
            tail.line,
            tail.reason
        );
    }

    let all = work_items(variants.len(), episodes.len());
    let mine = match shard {
        Some(s) => s.select(&all),
        None => all,
    };
    let pending = pending_items(&mine, &variants, &episodes, &record_keys(&prepared.records));
    eprintln!(
        "sain eval: {} variant(s) x {} episode(s) from {source}{}; {} to run, {} already recorded; {jobs} job(s); folder {}",
        variants.len(),
        episodes.len(),
        shard.map(|s| format!(", shard {s}")).unwrap_or_default(),
        pending.len(),
        mine.len() - pending.len(),
        out.display()
    );

    let started = Instant::now();
    let agent_runner =
        AgentRunner::new(config.world.clone(), config.agent.clone(), models).with_oracle(oracle);
    let result = run_pending(
        &folder,
        &episodes,
        &variants,
        &pending,
        jobs,
        config,
        agent_runner,
    );
    let elapsed_s = started.elapsed().as_secs_f64();
    if let Err(error) = result {
        // The run's own error comes first; a report of the finished episodes is still
        // attempted, and its failure (a full disk, most likely) is only a note.
        if let Err(report_error) = write_report(&folder, &manifest, &episodes) {
            eprintln!(
                "note: the report of the finished episodes could not be written either: {}",
                crate::output::error_chain_text(&report_error)
            );
        }
        return Err(error.context(format!(
            "the run stopped; finished episodes are kept in {} (continue with --resume)",
            folder.records_path().display()
        )));
    }
    let report = write_report(&folder, &manifest, &episodes)?;
    print_report(&report)?;
    let ran = pending.len();
    eprintln!(
        "ran {ran} episode(s) in {elapsed_s:.1} s ({:.2} s per episode with {jobs} job(s)); reports in {}",
        if ran > 0 { elapsed_s / ran as f64 } else { 0.0 },
        out.display()
    );
    super::model_tape::finish(tape.as_ref())
}

/// The shard `--shard` names; for `auto`, the one of this job-array task, read from the
/// scheduler's environment variables.
fn requested_shard(args: &RunArgs) -> Result<Option<Shard>> {
    match (args.shard, args.shard_count) {
        (None, _) => Ok(None),
        (Some(ShardSpec::Given(_)), Some(_)) => {
            bail!("--shard-count goes with --shard auto; --shard k/n gives its own count")
        }
        (Some(ShardSpec::Given(shard)), None) => Ok(Some(shard)),
        (Some(ShardSpec::Auto), shard_count) => {
            let env: HashMap<String, String> = SCHEDULER_ENV_VARS
                .iter()
                .filter_map(|&name| {
                    let value = std::env::var_os(name)?;
                    Some((name.to_string(), value.to_string_lossy().into_owned()))
                })
                .collect();
            let found = shard_from_env(&env, shard_count)?;
            eprintln!("sain eval: {found}");
            Ok(Some(found.shard))
        }
    }
}

fn generate_set(set: EvalSet) -> Result<Vec<Episode>> {
    set.episodes()
        .with_context(|| format!("cannot generate the built-in episode set {set}"))
}

fn run_pending(
    folder: &RunFolder,
    episodes: &[Episode],
    variants: &[String],
    pending: &[sain_eval::run::shard::WorkItem],
    jobs: usize,
    config: &SainConfig,
    agent: AgentRunner,
) -> Result<()> {
    if pending.is_empty() {
        return Ok(());
    }
    let runner = VariantRunner {
        expert: ExpertRunner::new(config.world.clone()),
        agent,
    };
    let writer = RecordWriter::append_to(&folder.records_path())?;
    let terminal = std::io::stderr().is_terminal();
    let bar = if terminal {
        let bar = ProgressBar::new(pending.len() as u64);
        let style = ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} episodes, ETA {eta} {msg}",
        )
        .context("progress bar template")?
        .progress_chars("=> ");
        bar.set_style(style);
        bar
    } else {
        ProgressBar::hidden()
    };
    let mut left: HashMap<&str, usize> = HashMap::new();
    for item in pending {
        if let Some(v) = variants.get(item.variant) {
            *left.entry(v.as_str()).or_default() += 1;
        }
    }
    let left = Mutex::new(left);
    let start = Instant::now();
    let now_ms = move || u64::try_from(start.elapsed().as_millis()).unwrap_or(u64::MAX);
    let on_record = |record: &sain_eval::store::records::EpisodeRecord| {
        bar.inc(1);
        bar.set_message(format!("{} {}", record.variant, record.episode_id));
        let finished = left.lock().ok().and_then(|mut left| {
            let n = left.get_mut(record.variant.as_str())?;
            *n = n.saturating_sub(1);
            (*n == 0).then(|| record.variant.clone())
        });
        if let Some(variant) = finished {
            let line = format!(
                "variant {variant} finished ({:.1} s since start)",
                start.elapsed().as_secs_f64()
            );
            if terminal {
                bar.println(line);
            } else {
                eprintln!("{line}");
            }
        }
    };
    let spec = BatchSpec {
        episodes,
        variants,
        items: pending,
        jobs,
        success: SuccessConfig::default(),
    };
    let result = run_batch(&runner, &spec, &writer, &now_ms, &on_record);
    bar.finish_and_clear();
    result?;
    Ok(())
}

fn write_report(
    folder: &RunFolder,
    manifest: &RunManifest,
    episodes: &[Episode],
) -> Result<Report> {
    let records = folder.read_records()?;
    let ids: Vec<String> = episodes.iter().map(|e| e.episode_id.clone()).collect();
    let report = build_report(
        &records,
        &manifest.variants,
        &ids,
        manifest.preset,
        &ReportOptions::default(),
    );
    folder.write_reports(&report)?;
    Ok(report)
}

fn print_report(report: &Report) -> Result<()> {
    outln!("## {}\n", report.title);
    if report.preset == Some(TablePreset::Failures) {
        outln!("{}", report.failure_table_markdown());
    }
    outln!("{}", report.results_table_markdown());
    Ok(())
}

fn run_report(args: &ReportArgs) -> Result<()> {
    let folder = RunFolder::new(&args.out);
    let manifest = folder.read_manifest()?;
    let episodes = folder.read_episodes()?;
    let report = write_report(&folder, &manifest, &episodes)?;
    print_report(&report)?;
    eprintln!("reports rewritten in {}", args.out.display());
    Ok(())
}

fn run_merge(args: &MergeArgs) -> Result<()> {
    let folders: Vec<RunFolder> = args.folders.iter().map(|d| RunFolder::new(d)).collect();
    let merged = merge_runs(&folders)?;
    let out = RunFolder::new(&args.out);
    // Held until the merge is written.
    let _prepared = out.prepare(&merged.manifest, &merged.episodes, false)?;
    write_records(&out.records_path(), &merged.records)?;
    let report = write_report(&out, &merged.manifest, &merged.episodes)?;
    print_report(&report)?;
    let expected = merged.manifest.variants.len() * merged.episodes.len();
    eprintln!(
        "merged {} record(s) from {} folder(s) ({} duplicate(s) that agreed) into {}",
        merged.records.len(),
        folders.len(),
        merged.duplicates,
        args.out.display()
    );
    if merged.records.len() < expected {
        eprintln!(
            "note: {} of {expected} (variant, episode) pairs are recorded; the report covers those",
            merged.records.len()
        );
    }
    Ok(())
}
