//! Averages over episodes, as the paper's tables print them.

use serde::{Deserialize, Serialize};

use super::{msp, EpisodeMetrics, QuestionAverages};

/// One row of a results table: means over a set of episodes.
///
/// Rates are percentages like the paper's tables (`sr_pct = 25.4` means 25.4 % of episodes;
/// SPL is also printed as a percentage, so `spl_pct = 14.17` means a mean SPL of 0.1417).
/// Every mean is `None` when there are no episodes to average (`episodes == 0`); `ne_m` is also
/// `None` when no episode ended at a reachable position.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AggregateMetrics {
    /// Episodes averaged.
    pub episodes: usize,
    /// Successful episodes.
    pub successes: usize,
    /// Episodes that were an oracle success.
    pub oracle_successes: usize,
    /// SR, percent.
    pub sr_pct: Option<f64>,
    /// Mean SPL, percent.
    pub spl_pct: Option<f64>,
    /// OS, percent.
    pub os_pct: Option<f64>,
    /// Mean NE in metres over the episodes whose final position could reach the goal.
    pub ne_m: Option<f64>,
    /// Episodes with a non-finite NE (final position unreachable), left out of `ne_m`.
    pub unreachable_episodes: usize,
    /// Mean counted steps per episode.
    pub steps: Option<f64>,
    /// Avg Q: mean questions per episode, all kinds.
    pub avg_questions: Option<f64>,
    /// Mean questions per episode, by kind.
    pub questions_by_kind: Option<QuestionAverages>,
}

impl AggregateMetrics {
    /// MSP of this row against the no-dialogue row of the same method family:
    /// `(SR - SR_baseline) / Avg Q`. `None` if either row is empty or this row asked nothing.
    pub fn msp_against(&self, baseline: &AggregateMetrics) -> Option<f64> {
        msp(self.sr_pct?, baseline.sr_pct?, self.avg_questions?)
    }
}

/// Averages episode metrics into one table row. Sums run in slice order, so the same records in
/// the same order give bit-identical results. An empty slice gives `episodes == 0` and `None`
/// for every mean.
pub fn aggregate(metrics: &[EpisodeMetrics]) -> AggregateMetrics {
    let episodes = metrics.len();
    let successes = metrics.iter().filter(|m| m.success).count();
    let oracle_successes = metrics.iter().filter(|m| m.oracle_success).count();
    let reachable_ne: Vec<f64> = metrics
        .iter()
        .map(|m| m.ne_m)
        .filter(|d| d.is_finite())
        .collect();
    let mean_of =
        |value: fn(&EpisodeMetrics) -> f64| mean(&metrics.iter().map(value).collect::<Vec<_>>());
    let questions_by_kind = (episodes > 0).then(|| QuestionAverages {
        information: mean_of(|m| f64::from(m.questions.information)).unwrap_or(0.0),
        route: mean_of(|m| f64::from(m.questions.route)).unwrap_or(0.0),
        disambiguation: mean_of(|m| f64::from(m.questions.disambiguation)).unwrap_or(0.0),
    });
    AggregateMetrics {
        episodes,
        successes,
        oracle_successes,
        sr_pct: percent(successes, episodes),
        spl_pct: mean_of(|m| m.spl).map(|s| 100.0 * s),
        os_pct: percent(oracle_successes, episodes),
        ne_m: mean(&reachable_ne),
        unreachable_episodes: episodes - reachable_ne.len(),
        steps: mean_of(|m| f64::from(m.steps)),
        avg_questions: mean_of(|m| f64::from(m.questions.total())),
        questions_by_kind,
    }
}

/// Per-episode success in percent (100 or 0), in slice order: the sample whose mean is `sr_pct`,
/// ready for `bootstrap_ci`.
pub fn sr_pct_values(metrics: &[EpisodeMetrics]) -> Vec<f64> {
    metrics
        .iter()
        .map(|m| if m.success { 100.0 } else { 0.0 })
        .collect()
}

/// Per-episode SPL in percent, in slice order: the sample whose mean is `spl_pct`, ready for
/// `bootstrap_ci`.
pub fn spl_pct_values(metrics: &[EpisodeMetrics]) -> Vec<f64> {
    metrics.iter().map(|m| 100.0 * m.spl).collect()
}

/// Arithmetic mean, summed in order; `None` for an empty slice.
pub fn mean(values: &[f64]) -> Option<f64> {
    if values.is_empty() {
        None
    } else {
        Some(values.iter().sum::<f64>() / values.len() as f64)
    }
}

/// `100 * part / whole`; `None` when `whole` is 0.
pub fn percent(part: usize, whole: usize) -> Option<f64> {
    (whole > 0).then(|| 100.0 * part as f64 / whole as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::metrics::{FailureKind, QuestionCounts};

    fn episode(
        success: bool,
        spl: f64,
        os: bool,
        ne_m: f64,
        steps: u32,
        q: [u32; 3],
    ) -> EpisodeMetrics {
        EpisodeMetrics {
            success,
            spl,
            oracle_success: os,
            ne_m,
            steps,
            questions: QuestionCounts {
                information: q[0],
                route: q[1],
                disambiguation: q[2],
            },
            failure: (!success).then_some(FailureKind::Exploration),
        }
    }

    #[test]
    fn rates_are_percentages_of_all_episodes() {
        let metrics = [
            episode(true, 0.8, true, 0.1, 100, [1, 0, 0]),
            episode(true, 0.4, true, 0.2, 200, [1, 2, 1]),
            episode(false, 0.0, true, 2.0, 300, [1, 0, 0]),
            episode(false, 0.0, false, 9.7, 500, [0, 0, 0]),
        ];
        let row = aggregate(&metrics);
        assert_eq!(row.episodes, 4);
        assert_eq!(row.successes, 2);
        assert_eq!(row.oracle_successes, 3);
        assert_eq!(row.sr_pct, Some(50.0));
        assert!((row.spl_pct.unwrap() - 30.0).abs() < 1e-12);
        assert_eq!(row.os_pct, Some(75.0));
        assert!((row.ne_m.unwrap() - 3.0).abs() < 1e-12);
        assert_eq!(row.unreachable_episodes, 0);
        assert_eq!(row.steps, Some(275.0));
        assert_eq!(row.avg_questions, Some(1.5));
        let by_kind = row.questions_by_kind.unwrap();
        assert_eq!(by_kind.information, 0.75);
        assert_eq!(by_kind.route, 0.5);
        assert_eq!(by_kind.disambiguation, 0.25);
        assert_eq!(by_kind.total(), 1.5);
    }

    #[test]
    fn unreachable_ne_is_counted_apart_from_the_mean() {
        let metrics = [
            episode(false, 0.0, false, 4.0, 10, [0, 0, 0]),
            episode(false, 0.0, false, f64::INFINITY, 10, [0, 0, 0]),
        ];
        let row = aggregate(&metrics);
        assert_eq!(row.ne_m, Some(4.0));
        assert_eq!(row.unreachable_episodes, 1);
        let all_unreachable = aggregate(&metrics[1..]);
        assert_eq!(all_unreachable.ne_m, None);
        assert_eq!(all_unreachable.sr_pct, Some(0.0));
    }

    #[test]
    fn empty_input_is_well_defined() {
        let row = aggregate(&[]);
        assert_eq!(row.episodes, 0);
        assert_eq!(row.successes, 0);
        assert_eq!(row.sr_pct, None);
        assert_eq!(row.spl_pct, None);
        assert_eq!(row.os_pct, None);
        assert_eq!(row.ne_m, None);
        assert_eq!(row.steps, None);
        assert_eq!(row.avg_questions, None);
        assert_eq!(row.questions_by_kind, None);
        assert_eq!(row.msp_against(&row), None);
        let json = serde_json::to_string(&row).unwrap();
        assert_eq!(
            serde_json::from_str::<AggregateMetrics>(&json).unwrap(),
            row
        );
    }

    #[test]
    fn msp_against_uses_this_rows_questions() {
        let with_dialogue = aggregate(&[
            episode(true, 1.0, true, 0.0, 10, [1, 1, 0]),
            episode(false, 0.0, false, 5.0, 10, [1, 1, 0]),
        ]);
        let baseline = aggregate(&[
            episode(false, 0.0, false, 5.0, 10, [0, 0, 0]),
            episode(false, 0.0, false, 5.0, 10, [0, 0, 0]),
        ]);
        assert_eq!(with_dialogue.msp_against(&baseline), Some(25.0));
        assert_eq!(baseline.msp_against(&baseline), None);
    }

    #[test]
    fn per_episode_values_average_to_the_row() {
        let metrics: Vec<EpisodeMetrics> = (0..40)
            .map(|i| {
                episode(
                    i % 5 == 0,
                    if i % 5 == 0 { 0.5 } else { 0.0 },
                    true,
                    1.0,
                    10,
                    [0; 3],
                )
            })
            .collect();
        let row = aggregate(&metrics);
        let sr = sr_pct_values(&metrics);
        let spl = spl_pct_values(&metrics);
        assert_eq!(mean(&sr), row.sr_pct);
        assert!((mean(&spl).unwrap() - row.spl_pct.unwrap()).abs() < 1e-9);
        let (low, high) = crate::report::metrics::bootstrap_ci(&sr, 500, 0.95, 1).unwrap();
        assert!(low < 20.0 && 20.0 < high);
    }

    #[test]
    fn mean_and_percent_helpers() {
        assert_eq!(mean(&[1.0, 2.0, 6.0]), Some(3.0));
        assert_eq!(mean(&[]), None);
        assert_eq!(percent(127, 500), Some(25.4));
        assert_eq!(percent(1, 0), None);
    }
}
