//! The reports of a run: the paper's tables from the records, as Markdown, CSV and JSON.
//!
//! Rows follow the given variant order; within a row, episodes are taken in the run's episode
//! order, so the same records give the same report (bit for bit) whatever order they were
//! written in. SR and SPL get percentile-bootstrap intervals (seeded). MSP is
//! `(SR - SR_baseline) / Avg Q` with SAIN-D0 (`sain-d0`) of the *same run* as the baseline of
//! every SAIN variant: the baseline row shows 0.00 like the paper, FBE, VLFM and the expert show
//! "-", and so does every row when the run has no `sain-d0` records (run it too to get MSP).

use std::collections::HashMap;
use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use crate::config::preset::{
    in_sain_family, variant_budget, variant_label, TablePreset, MSP_BASELINE_VARIANT,
};
use crate::report::metrics::{
    aggregate, bootstrap_ci, failure_table, mean, spl_pct_values, sr_pct_values, AggregateMetrics,
    EpisodeMetrics, FailureKind, FailureTable,
};
use crate::store::records::EpisodeRecord;

/// Settings of the bootstrap intervals.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ReportOptions {
    /// Bootstrap resamples.
    pub bootstrap_resamples: usize,
    /// Confidence level of the intervals, in `(0, 1)`.
    pub confidence: f64,
    /// Seed of the bootstrap.
    pub seed: u64,
}

impl Default for ReportOptions {
    fn default() -> Self {
        Self {
            bootstrap_resamples: 1000,
            confidence: 0.95,
            seed: 0,
        }
    }
}

/// One variant's row.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReportRow {
    /// Variant name.
    pub variant: String,
    /// The paper's label.
    pub label: String,
    /// Question budget, for budget variants.
    pub budget: Option<String>,
    /// SR, SPL, OS, NE, steps, questions (means over the recorded episodes).
    pub metrics: AggregateMetrics,
    /// Bootstrap interval of SR, percent.
    pub sr_ci_pct: Option<[f64; 2]>,
    /// Bootstrap interval of SPL, percent.
    pub spl_ci_pct: Option<[f64; 2]>,
    /// MSP against SAIN-D0 of the same run (see the module docs).
    pub msp: Option<f64>,
    /// The failure taxonomy of the row.
    pub failures: FailureTable,
    /// Mean model calls per episode.
    pub model_calls_mean: Option<f64>,
    /// Mean wall time per episode, milliseconds.
    pub wall_ms_mean: Option<f64>,
    /// Model cost summed over the row's episodes, per operation: calls, failures, retries,
    /// fallbacks, tokens in and out, latency (records without it count nothing).
    #[serde(default)]
    pub model_cost: sain_models::CostSnapshot,
    /// Episodes of the set without a record for this variant (0 for a complete run).
    pub missing_episodes: usize,
}

/// The report of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// Caption.
    pub title: String,
    /// The table layout.
    pub preset: Option<TablePreset>,
    /// Episodes in the run's set.
    pub episodes: usize,
    /// The MSP baseline variant, when the run has it.
    pub msp_baseline: Option<String>,
    /// Bootstrap settings.
    pub bootstrap: ReportOptions,
    /// One row per variant, in the given order.
    pub rows: Vec<ReportRow>,
}

/// Builds the report of `variants` (in this order) over the episodes `episode_ids` (in this
/// order). Records of other variants or episodes are ignored.
pub fn build_report(
    records: &[EpisodeRecord],
    variants: &[String],
    episode_ids: &[String],
    preset: Option<TablePreset>,
    options: &ReportOptions,
) -> Report {
    let position: HashMap<&str, usize> = episode_ids
        .iter()
        .enumerate()
        .map(|(i, id)| (id.as_str(), i))
        .collect();
    let mut rows: Vec<ReportRow> = variants
        .iter()
        .map(|variant| {
            let mut mine: Vec<(usize, &EpisodeRecord)> = records
                .iter()
                .filter(|r| &r.variant == variant)
                .filter_map(|r| position.get(r.episode_id.as_str()).map(|&i| (i, r)))
                .collect();
            mine.sort_by_key(|(i, _)| *i);
            mine.dedup_by_key(|(i, _)| *i);
            let recs: Vec<&EpisodeRecord> = mine.into_iter().map(|(_, r)| r).collect();
            row(variant, &recs, episode_ids.len(), preset, options)
        })
        .collect();
    let baseline = rows
        .iter()
        .find(|r| r.variant == MSP_BASELINE_VARIANT && r.metrics.episodes > 0)
        .map(|r| r.metrics.clone());
    for r in &mut rows {
        r.msp = match &baseline {
            Some(_) if !in_sain_family(&r.variant) => None,
            Some(_) if r.variant == MSP_BASELINE_VARIANT => Some(0.0),
            Some(base) => r.metrics.msp_against(base),
            None => None,
        };
    }
    Report {
        title: preset
            .map_or("Benchmark results", TablePreset::title)
            .to_string(),
        preset,
        episodes: episode_ids.len(),
        msp_baseline: baseline.map(|_| MSP_BASELINE_VARIANT.to_string()),
        bootstrap: *options,
        rows,
    }
}

fn row(
    variant: &str,
    records: &[&EpisodeRecord],
    set_size: usize,
    preset: Option<TablePreset>,
    options: &ReportOptions,
) -> ReportRow {
    let metrics: Vec<EpisodeMetrics> = records.iter().map(|r| r.metrics()).collect();
    let ci = |values: Vec<f64>| {
        bootstrap_ci(
            &values,
            options.bootstrap_resamples,
            options.confidence,
            options.seed,
        )
        .map(|(low, high)| [low, high])
    };
    let calls: Vec<f64> = records.iter().map(|r| r.model_calls as f64).collect();
    let wall: Vec<f64> = records.iter().map(|r| r.wall_ms as f64).collect();
    ReportRow {
        variant: variant.to_string(),
        label: variant_label(variant, preset),
        budget: variant_budget(variant).map(str::to_string),
        metrics: aggregate(&metrics),
        sr_ci_pct: ci(sr_pct_values(&metrics)),
        spl_ci_pct: ci(spl_pct_values(&metrics)),
        msp: None,
        failures: failure_table(&metrics),
        model_calls_mean: mean(&calls),
        wall_ms_mean: mean(&wall),
        model_cost: records
            .iter()
            .fold(sain_models::CostSnapshot::default(), |mut sum, r| {
                sum.merge(&r.model_cost);
                sum
            }),
        missing_episodes: set_size.saturating_sub(records.len()),
    }
}

fn fixed(value: Option<f64>, decimals: usize) -> String {
    value.map_or_else(|| "-".to_string(), |v| format!("{v:.decimals$}"))
}

fn interval(ci: Option<[f64; 2]>, decimals: usize) -> String {
    ci.map_or_else(
        || "-".to_string(),
        |[low, high]| format!("[{low:.decimals$}, {high:.decimals$}]"),
    )
}

fn count_pct(table: &FailureTable, kind: FailureKind) -> String {
    match table.pct(kind) {
        Some(p) => format!("{} ({p:.1}%)", table.count(kind)),
        None => format!("{}", table.count(kind)),
    }
}

impl Report {
    fn budget_column(&self) -> bool {
        self.preset.is_some_and(TablePreset::shows_budget)
    }

    /// The paper-layout results table: Method | SR | SPL | OS | NE | Steps | Avg Q | MSP (with
    /// a Budget column for the budget presets).
    pub fn results_table_markdown(&self) -> String {
        let mut out = String::new();
        let budget = self.budget_column();
        let first = if budget { "Variant | Budget" } else { "Method" };
        let _ = writeln!(
            out,
            "| {first} | SR ↑ | SPL ↑ | OS ↑ | NE ↓ | Steps ↓ | Avg Q ↓ | MSP ↑ |"
        );
        let _ = writeln!(
            out,
            "|{}---:|---:|---:|---:|---:|---:|---:|",
            if budget { "---|---|" } else { "---|" }
        );
        for r in &self.rows {
            let m = &r.metrics;
            let name = if budget {
                format!("{} | {}", r.label, r.budget.as_deref().unwrap_or("-"))
            } else {
                r.label.clone()
            };
            let _ = writeln!(
                out,
                "| {name} | {} | {} | {} | {} | {} | {} | {} |",
                fixed(m.sr_pct, 1),
                fixed(m.spl_pct, 2),
                fixed(m.os_pct, 1),
                fixed(m.ne_m, 2),
                fixed(m.steps, 1),
                fixed(m.avg_questions, 2),
                fixed(r.msp, 2),
            );
        }
        out
    }

    /// The failure taxonomy table: count (%) of failed episodes per kind.
    pub fn failure_table_markdown(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "| Variant | Failed | WD | Ambig. | Expl. | ST |");
        let _ = writeln!(out, "|---|---:|---:|---:|---:|---:|");
        for r in &self.rows {
            let f = &r.failures;
            let _ = writeln!(
                out,
                "| {} | {} | {} | {} | {} | {} |",
                r.label,
                f.failed_episodes,
                count_pct(f, FailureKind::WrongDetection),
                count_pct(f, FailureKind::Ambiguity),
                count_pct(f, FailureKind::Exploration),
                count_pct(f, FailureKind::StopFail),
            );
        }
        out
    }

    /// The intervals and counters table: episodes, SR and SPL with their bootstrap intervals,
    /// questions by kind, model calls and wall time per episode.
    pub fn details_table_markdown(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(
            out,
            "| Method | Episodes | SR | SR {pct}% CI | SPL | SPL {pct}% CI | Q info | Q route | Q disamb | Model calls / ep | Wall ms / ep |",
            pct = (self.bootstrap.confidence * 100.0).round()
        );
        let _ = writeln!(
            out,
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
        );
        for r in &self.rows {
            let m = &r.metrics;
            let q = m.questions_by_kind;
            let _ = writeln!(
                out,
                "| {} | {}{} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                r.label,
                m.episodes,
                if r.missing_episodes > 0 {
                    format!(" (of {})", self.episodes)
                } else {
                    String::new()
                },
                fixed(m.sr_pct, 1),
                interval(r.sr_ci_pct, 1),
                fixed(m.spl_pct, 2),
                interval(r.spl_ci_pct, 2),
                fixed(q.map(|q| q.information), 2),
                fixed(q.map(|q| q.route), 2),
                fixed(q.map(|q| q.disambiguation), 2),
                fixed(r.model_calls_mean, 1),
                fixed(r.wall_ms_mean, 0),
            );
        }
        out
    }

    /// The model-cost table: per episode, calls, failures, retries, fallbacks and tokens in
    /// and out, and the mean latency per call; `None` when no row recorded any call.
    pub fn cost_table_markdown(&self) -> Option<String> {
        if self.rows.iter().all(|r| r.model_cost.is_empty()) {
            return None;
        }
        let mut out = String::new();
        let _ = writeln!(
            out,
            "| Method | Calls / ep | Failures / ep | Retries / ep | Fallbacks / ep | Tokens in / ep | Tokens out / ep | Latency ms / call |"
        );
        let _ = writeln!(out, "|---|---:|---:|---:|---:|---:|---:|---:|");
        for r in &self.rows {
            let cost = r.model_cost.total();
            let episodes = r.metrics.episodes.max(1) as f64;
            let per_episode = |n: u64| format!("{:.1}", n as f64 / episodes);
            let _ = writeln!(
                out,
                "| {} | {} | {} | {} | {} | {} | {} | {:.2} |",
                r.label,
                per_episode(cost.calls),
                per_episode(cost.failures),
                per_episode(cost.retries),
                per_episode(cost.fallbacks),
                per_episode(cost.prompt_tokens),
                per_episode(cost.completion_tokens),
                cost.mean_latency_ms()
            );
        }
        Some(out)
    }

    /// The whole report as Markdown.
    pub fn markdown(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "# {}\n", self.title);
        let _ = writeln!(
            out,
            "{} episodes of the built-in IIGN world{}. SR, SPL and OS in percent, NE in metres, Steps and Avg Q per episode.\n",
            self.episodes,
            self.preset
                .map(|p| format!(", preset `{p}`"))
                .unwrap_or_default()
        );
        let failures_first = self.preset == Some(TablePreset::Failures);
        if failures_first {
            let _ = writeln!(out, "## Failure taxonomy (count (%) of failed episodes)\n");
            let _ = writeln!(out, "{}", self.failure_table_markdown());
        }
        let _ = writeln!(out, "## Results\n");
        let _ = writeln!(out, "{}", self.results_table_markdown());
        let _ = match &self.msp_baseline {
            Some(b) => writeln!(
                out,
                "MSP = (SR - SR of `{b}`) / Avg Q for SAIN variants; \"-\" where it does not apply (no SAIN variant, or no question asked).\n"
            ),
            None => writeln!(
                out,
                "MSP needs the no-dialogue baseline `{MSP_BASELINE_VARIANT}` in the same run; it is not in this one, so MSP shows \"-\".\n"
            ),
        };
        let _ = writeln!(
            out,
            "## {}% bootstrap intervals ({} resamples, seed {})\n",
            (self.bootstrap.confidence * 100.0).round(),
            self.bootstrap.bootstrap_resamples,
            self.bootstrap.seed
        );
        let _ = writeln!(out, "{}", self.details_table_markdown());
        if !failures_first {
            let _ = writeln!(out, "## Failures (count (%) of failed episodes)\n");
            let _ = writeln!(out, "{}", self.failure_table_markdown());
        }
        let _ = writeln!(
            out,
            "Failure kinds, first match wins: ST = STOP with 0.25 <= NE < 1.0 m; WD = came within 3 m at some step; Ambig = STOP, never within 3 m; Expl = never within 3 m, no STOP.\n"
        );
        if let Some(table) = self.cost_table_markdown() {
            let _ = writeln!(out, "## Model cost (per episode)\n");
            let _ = writeln!(out, "{table}");
            let _ = writeln!(
                out,
                "Failures are calls that gave no usable result (the operation's fallback was used); retries are answers asked for again after a malformed or out-of-range reply; tokens as the servers reported them (0 for the built-in models); latency per call includes the retries."
            );
        }
        out
    }

    /// One CSV line per variant (header first); empty fields where a value does not exist.
    pub fn csv(&self) -> String {
        let mut out = String::from(
            "variant,label,budget,episodes,missing_episodes,sr_pct,sr_ci_low_pct,sr_ci_high_pct,spl_pct,spl_ci_low_pct,spl_ci_high_pct,os_pct,ne_m,unreachable_episodes,steps,avg_q,q_information,q_route,q_disambiguation,msp,failed,wd,ambig,expl,st,model_calls_mean,wall_ms_mean,model_calls,model_failures,model_retries,prompt_tokens,completion_tokens,model_latency_ms\n",
        );
        let num = |v: Option<f64>| v.map(|v| v.to_string()).unwrap_or_default();
        for r in &self.rows {
            let m = &r.metrics;
            let q = m.questions_by_kind;
            let f = &r.failures;
            let cost = r.model_cost.total();
            let fields = [
                csv_field(&r.variant),
                csv_field(&r.label),
                csv_field(r.budget.as_deref().unwrap_or("")),
                m.episodes.to_string(),
                r.missing_episodes.to_string(),
                num(m.sr_pct),
                num(r.sr_ci_pct.map(|c| c[0])),
                num(r.sr_ci_pct.map(|c| c[1])),
                num(m.spl_pct),
                num(r.spl_ci_pct.map(|c| c[0])),
                num(r.spl_ci_pct.map(|c| c[1])),
                num(m.os_pct),
                num(m.ne_m),
                m.unreachable_episodes.to_string(),
                num(m.steps),
                num(m.avg_questions),
                num(q.map(|q| q.information)),
                num(q.map(|q| q.route)),
                num(q.map(|q| q.disambiguation)),
                num(r.msp),
                f.failed_episodes.to_string(),
                f.count(FailureKind::WrongDetection).to_string(),
                f.count(FailureKind::Ambiguity).to_string(),
                f.count(FailureKind::Exploration).to_string(),
                f.count(FailureKind::StopFail).to_string(),
                num(r.model_calls_mean),
                num(r.wall_ms_mean),
                cost.calls.to_string(),
                cost.failures.to_string(),
                cost.retries.to_string(),
                cost.prompt_tokens.to_string(),
                cost.completion_tokens.to_string(),
                cost.total_latency_ms.to_string(),
            ];
            out.push_str(&fields.join(","));
            out.push('\n');
        }
        out
    }

    /// The report as pretty JSON.
    pub fn json(&self) -> Result<String, serde_json::Error> {
        serde_json::to_string_pretty(self)
    }
}

/// Quotes a CSV field when it holds a comma, a quote or a line break.
fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::store::records::RecordQuestions;
    use crate::test_support::record;

    fn ids(n: usize) -> Vec<String> {
        (0..n).map(|i| format!("e{i}")).collect()
    }

    /// `successes` of `n` episodes succeed; every episode asks `q` questions.
    fn variant_records(variant: &str, n: usize, successes: usize, q: u32) -> Vec<EpisodeRecord> {
        (0..n)
            .map(|i| {
                let mut r = record(variant, &format!("e{i}"), i < successes);
                r.questions = RecordQuestions {
                    information: q,
                    route: 0,
                    disambiguation: 0,
                    total: q,
                };
                r
            })
            .collect()
    }

    fn variants(names: &[&str]) -> Vec<String> {
        names.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn rows_follow_the_variant_order_and_average_the_records() {
        let mut records = variant_records("sain-d", 10, 4, 2);
        records.extend(variant_records("sain-d0", 10, 1, 0));
        records.extend(variant_records("fbe", 10, 0, 0));
        let report = build_report(
            &records,
            &variants(&["fbe", "sain-d0", "sain-d"]),
            &ids(10),
            Some(TablePreset::Main),
            &ReportOptions::default(),
        );
        let names: Vec<&str> = report.rows.iter().map(|r| r.label.as_str()).collect();
        assert_eq!(names, ["FBE", "SAIN-D0", "SAIN-D"]);
        let d = &report.rows[2];
        assert_eq!(d.metrics.sr_pct, Some(40.0));
        assert!((d.metrics.spl_pct.unwrap() - 4.0 * 73.123_456_78 / 10.0).abs() < 1e-9);
        assert_eq!(d.metrics.avg_questions, Some(2.0));
        // MSP = (40 - 10) / 2.
        assert_eq!(d.msp, Some(15.0));
        assert_eq!(report.rows[1].msp, Some(0.0));
        assert_eq!(report.rows[0].msp, None);
        assert_eq!(report.msp_baseline.as_deref(), Some("sain-d0"));
        let [low, high] = d.sr_ci_pct.unwrap();
        assert!(low < 40.0 && 40.0 < high && low >= 0.0 && high <= 100.0);
        assert_eq!(d.failures.failed_episodes, 6);
        assert_eq!(d.failures.count(FailureKind::Exploration), 6);
        assert_eq!(d.missing_episodes, 0);
    }

    #[test]
    fn without_the_baseline_msp_is_missing_and_said_so() {
        let records = variant_records("sain-d", 4, 2, 1);
        let report = build_report(
            &records,
            &variants(&["sain-d"]),
            &ids(4),
            Some(TablePreset::Ablation),
            &ReportOptions::default(),
        );
        assert_eq!(report.rows[0].msp, None);
        assert!(report.markdown().contains("not in this one"));
        assert!(report.results_table_markdown().contains("| 1.00 | - |"));
    }

    #[test]
    fn record_order_does_not_change_the_report() {
        let mut records = variant_records("sain-d", 30, 9, 1);
        records.extend(variant_records("sain-d0", 30, 3, 0));
        let v = variants(&["sain-d0", "sain-d"]);
        let a = build_report(&records, &v, &ids(30), None, &ReportOptions::default());
        records.reverse();
        let b = build_report(&records, &v, &ids(30), None, &ReportOptions::default());
        assert_eq!(a, b);
        assert_eq!(a.markdown(), b.markdown());
    }

    #[test]
    fn missing_episodes_are_counted_and_foreign_records_ignored() {
        let mut records = variant_records("expert", 3, 3, 0);
        records.push(record("other", "e0", true));
        records.push(record("expert", "not-in-set", false));
        let report = build_report(
            &records,
            &variants(&["expert"]),
            &ids(5),
            None,
            &ReportOptions::default(),
        );
        assert_eq!(report.rows.len(), 1);
        assert_eq!(report.rows[0].metrics.episodes, 3);
        assert_eq!(report.rows[0].missing_episodes, 2);
        assert!(report.details_table_markdown().contains("| 3 (of 5) |"));
    }

    #[test]
    fn budget_preset_has_a_budget_column_and_paper_labels() {
        let mut records = variant_records("sain-d0", 2, 0, 0);
        records.extend(variant_records("balanced", 2, 1, 3));
        let report = build_report(
            &records,
            &variants(&["sain-d0", "balanced"]),
            &ids(2),
            Some(TablePreset::Budget),
            &ReportOptions::default(),
        );
        let table = report.results_table_markdown();
        assert!(table.starts_with("| Variant | Budget | SR"), "{table}");
        assert!(table.contains("| No Dialogue | (0,0,0) | 0.0 |"), "{table}");
        assert!(
            table.contains("| Balanced | (1,1,1) | 50.0 | 36.56 |"),
            "{table}"
        );
        // Each row has as many cells as the header.
        let cells = |line: &str| line.matches('|').count();
        let lines: Vec<&str> = table.lines().collect();
        assert!(lines.iter().all(|l| cells(l) == cells(lines[0])));
    }

    #[test]
    fn the_cost_table_shows_model_cost_per_episode_when_there_is_any() {
        let mut records = variant_records("sain-d", 2, 1, 1);
        records.extend(variant_records("fbe", 2, 0, 0));
        for (i, r) in records.iter_mut().take(2).enumerate() {
            r.model_cost.per_operation.insert(
                sain_models::Operation::VerifyRegion,
                sain_models::OperationCost {
                    calls: 10 + i as u64 * 10,
                    failures: 1,
                    retries: 3,
                    fallbacks: 1,
                    calls_with_tokens: 10,
                    prompt_tokens: 1000,
                    completion_tokens: 40,
                    total_latency_ms: 300.0,
                    max_latency_ms: 50.0,
                },
            );
        }
        let report = build_report(
            &records,
            &variants(&["sain-d", "fbe"]),
            &ids(2),
            Some(TablePreset::Main),
            &ReportOptions::default(),
        );
        let table = report.cost_table_markdown().unwrap();
        // 30 calls in 2 episodes, 600 ms over 30 calls.
        assert!(
            table.contains("| SAIN-D | 15.0 | 1.0 | 3.0 | 1.0 | 1000.0 | 40.0 | 20.00 |"),
            "{table}"
        );
        assert!(table.contains("| FBE | 0.0 |"), "{table}");
        assert!(report.markdown().contains("## Model cost (per episode)"));

        let without = build_report(
            &variant_records("fbe", 2, 0, 0),
            &variants(&["fbe"]),
            &ids(2),
            Some(TablePreset::Main),
            &ReportOptions::default(),
        );
        assert!(without.cost_table_markdown().is_none());
        assert!(!without.markdown().contains("Model cost"));
    }

    #[test]
    fn failure_table_shows_counts_and_percentages() {
        let kinds = [
            Some(FailureKind::WrongDetection),
            Some(FailureKind::WrongDetection),
            Some(FailureKind::Ambiguity),
            Some(FailureKind::StopFail),
            None,
        ];
        let records: Vec<EpisodeRecord> = kinds
            .iter()
            .enumerate()
            .map(|(i, k)| {
                let mut r = record("sain-d", &format!("e{i}"), k.is_none());
                r.failure = *k;
                r
            })
            .collect();
        let report = build_report(
            &records,
            &variants(&["sain-d"]),
            &ids(5),
            Some(TablePreset::Failures),
            &ReportOptions::default(),
        );
        let table = report.failure_table_markdown();
        assert!(
            table.contains("| SAIN-D | 4 | 2 (50.0%) | 1 (25.0%) | 0 (0.0%) | 1 (25.0%) |"),
            "{table}"
        );
        let md = report.markdown();
        assert!(md.find("Failure taxonomy").unwrap() < md.find("## Results").unwrap());
    }

    #[test]
    fn csv_has_one_line_per_row_with_the_header_width() {
        let mut records = variant_records("sain-d0", 3, 1, 0);
        records.extend(variant_records("no-similarity-verifier", 3, 2, 1));
        let report = build_report(
            &records,
            &variants(&["sain-d0", "no-similarity-verifier"]),
            &ids(3),
            Some(TablePreset::Ablation),
            &ReportOptions::default(),
        );
        let csv = report.csv();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 3);
        // Fields, counting commas outside quotes ("(0,0,0)" is one field).
        let fields = |line: &str| {
            let mut quoted = false;
            1 + line
                .chars()
                .filter(|c| {
                    if *c == '"' {
                        quoted = !quoted;
                    }
                    *c == ',' && !quoted
                })
                .count()
        };
        let width = fields(lines[0]);
        assert_eq!(width, 33);
        assert!(lines.iter().all(|l| fields(l) == width), "{csv}");
        assert!(
            lines[1].starts_with("sain-d0,SAIN-D0,\"(0,0,0)\",3,0,"),
            "{csv}"
        );
        assert!(lines[2].starts_with("no-similarity-verifier,w/o Similarity Verifier,,3,0,"));
        let json: Report = serde_json::from_str(&report.json().unwrap()).unwrap();
        assert_eq!(json, report);
        assert_eq!(csv_field("a,b"), "\"a,b\"");
    }
}
