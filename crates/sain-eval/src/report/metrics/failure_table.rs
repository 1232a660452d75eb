//! The failure-taxonomy table: count (%) of failed episodes per kind (paper Table IV).

use serde::{Deserialize, Serialize};

use super::{EpisodeMetrics, FailureKind};

/// One value per failure kind, serialised under the paper's column names.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct ByFailureKind<T> {
    /// Wrong detection.
    #[serde(rename = "WD")]
    pub wrong_detection: T,
    /// Ambiguity.
    #[serde(rename = "Ambig")]
    pub ambiguity: T,
    /// Exploration fail.
    #[serde(rename = "Expl")]
    pub exploration: T,
    /// Stop fail.
    #[serde(rename = "ST")]
    pub stop_fail: T,
}

impl<T: Copy> ByFailureKind<T> {
    /// The value of one kind.
    pub fn get(&self, kind: FailureKind) -> T {
        match kind {
            FailureKind::WrongDetection => self.wrong_detection,
            FailureKind::Ambiguity => self.ambiguity,
            FailureKind::Exploration => self.exploration,
            FailureKind::StopFail => self.stop_fail,
        }
    }

    /// Mutable access to the value of one kind.
    pub fn get_mut(&mut self, kind: FailureKind) -> &mut T {
        match kind {
            FailureKind::WrongDetection => &mut self.wrong_detection,
            FailureKind::Ambiguity => &mut self.ambiguity,
            FailureKind::Exploration => &mut self.exploration,
            FailureKind::StopFail => &mut self.stop_fail,
        }
    }

    /// Applies `f` to every kind's value.
    pub fn map<U>(&self, f: impl Fn(T) -> U) -> ByFailureKind<U> {
        ByFailureKind {
            wrong_detection: f(self.wrong_detection),
            ambiguity: f(self.ambiguity),
            exploration: f(self.exploration),
            stop_fail: f(self.stop_fail),
        }
    }
}

/// Failure taxonomy of a set of episodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FailureTable {
    /// All episodes looked at.
    pub episodes: usize,
    /// Episodes that are not a success.
    pub failed_episodes: usize,
    /// Failed episodes per kind.
    pub counts: ByFailureKind<usize>,
    /// Percent of `failed_episodes` per kind (`None` when nothing failed). They sum to 100
    /// when `inconsistent_episodes` is 0.
    pub pct_of_failed: Option<ByFailureKind<f64>>,
    /// Records whose `failure` disagrees with `success` (a failed episode without a kind or a
    /// success with one); 0 for metrics made by `episode_metrics`. Failed ones among them are
    /// in `failed_episodes` but in no count.
    pub inconsistent_episodes: usize,
}

impl FailureTable {
    /// Count of one kind.
    pub fn count(&self, kind: FailureKind) -> usize {
        self.counts.get(kind)
    }

    /// Percent of failed episodes of one kind, `None` when nothing failed.
    pub fn pct(&self, kind: FailureKind) -> Option<f64> {
        self.pct_of_failed.map(|pct| pct.get(kind))
    }
}

/// Counts failure kinds over the failed episodes.
pub fn failure_table(metrics: &[EpisodeMetrics]) -> FailureTable {
    let mut counts = ByFailureKind::<usize>::default();
    let mut failed_episodes = 0;
    let mut inconsistent_episodes = 0;
    for m in metrics {
        match (m.success, m.failure) {
            (true, None) => {}
            (true, Some(_)) => inconsistent_episodes += 1,
            (false, Some(kind)) => {
                failed_episodes += 1;
                *counts.get_mut(kind) += 1;
            }
            (false, None) => {
                failed_episodes += 1;
                inconsistent_episodes += 1;
            }
        }
    }
    let pct_of_failed = (failed_episodes > 0)
        .then(|| counts.map(|count| 100.0 * count as f64 / failed_episodes as f64));
    FailureTable {
        episodes: metrics.len(),
        failed_episodes,
        counts,
        pct_of_failed,
        inconsistent_episodes,
    }
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::report::metrics::{episode_metrics, EpisodeTrace, QuestionCounts, SuccessConfig};

    fn with(success: bool, failure: Option<FailureKind>) -> EpisodeMetrics {
        EpisodeMetrics {
            success,
            spl: 0.0,
            oracle_success: false,
            ne_m: 1.0,
            steps: 1,
            questions: QuestionCounts::default(),
            failure,
        }
    }

    #[test]
    fn counts_and_percentages_of_failed_episodes() {
        let mut metrics = vec![with(true, None); 2];
        metrics.extend(vec![with(false, Some(FailureKind::WrongDetection)); 3]);
        metrics.push(with(false, Some(FailureKind::Ambiguity)));
        metrics.push(with(false, Some(FailureKind::Ambiguity)));
        metrics.push(with(false, Some(FailureKind::Exploration)));
        metrics.push(with(false, Some(FailureKind::StopFail)));
        metrics.push(with(false, Some(FailureKind::StopFail)));
        let table = failure_table(&metrics);
        assert_eq!(table.episodes, 10);
        assert_eq!(table.failed_episodes, 8);
        assert_eq!(table.count(FailureKind::WrongDetection), 3);
        assert_eq!(table.count(FailureKind::Ambiguity), 2);
        assert_eq!(table.count(FailureKind::Exploration), 1);
        assert_eq!(table.count(FailureKind::StopFail), 2);
        assert_eq!(table.pct(FailureKind::WrongDetection), Some(37.5));
        assert_eq!(table.pct(FailureKind::Exploration), Some(12.5));
        let sum: f64 = FailureKind::ALL.iter().filter_map(|k| table.pct(*k)).sum();
        assert!((sum - 100.0).abs() < 1e-9);
        assert_eq!(table.inconsistent_episodes, 0);
    }

    #[test]
    fn no_failures_and_no_episodes_have_no_percentages() {
        let table = failure_table(&[with(true, None)]);
        assert_eq!(table.failed_episodes, 0);
        assert_eq!(table.pct_of_failed, None);
        let empty = failure_table(&[]);
        assert_eq!(empty.episodes, 0);
        assert_eq!(empty.pct(FailureKind::StopFail), None);
    }

    #[test]
    fn inconsistent_records_are_counted_not_classified() {
        let table = failure_table(&[
            with(false, None),
            with(true, Some(FailureKind::Ambiguity)),
            with(false, Some(FailureKind::Ambiguity)),
        ]);
        assert_eq!(table.failed_episodes, 2);
        assert_eq!(table.count(FailureKind::Ambiguity), 1);
        assert_eq!(table.inconsistent_episodes, 2);
    }

    #[test]
    fn serde_uses_the_papers_column_names() {
        let table = failure_table(&[with(false, Some(FailureKind::StopFail))]);
        let json = serde_json::to_value(&table).unwrap();
        assert_eq!(json["counts"]["ST"], 1);
        assert_eq!(json["counts"]["WD"], 0);
        assert_eq!(json["pct_of_failed"]["ST"], 100.0);
        let back: FailureTable = serde_json::from_value(json).unwrap();
        assert_eq!(back, table);
    }

    /// On random traces every failed episode gets exactly one kind, and the identity the
    /// paper's Table IV satisfies holds: WD + ST = OS - SR, Ambig + Expl = failed without OS.
    #[test]
    fn taxonomy_partitions_failures_like_the_paper() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let config = SuccessConfig::default();
        let metrics: Vec<EpisodeMetrics> = (0..2000)
            .map(|_| {
                let steps = rng.random_range(0..40u32);
                let distances: Vec<f64> = (0..=steps)
                    .map(|_| match rng.random_range(0..10) {
                        0 => rng.random_range(0.0..1.2),
                        1 => f64::NAN,
                        _ => rng.random_range(0.0..12.0),
                    })
                    .collect();
                let trace = EpisodeTrace {
                    start_distance_m: 6.0,
                    distance_to_goal_m: distances,
                    path_length_m: 0.25 * f64::from(steps),
                    steps,
                    called_stop: rng.random_bool(0.6),
                    questions: QuestionCounts::default(),
                };
                episode_metrics(&trace, &config).unwrap()
            })
            .collect();
        let table = failure_table(&metrics);
        let successes = metrics.iter().filter(|m| m.success).count();
        let os = metrics.iter().filter(|m| m.oracle_success).count();
        let failed_no_os = metrics
            .iter()
            .filter(|m| !m.success && !m.oracle_success)
            .count();
        assert_eq!(table.inconsistent_episodes, 0);
        assert_eq!(table.failed_episodes, metrics.len() - successes);
        let total: usize = FailureKind::ALL.iter().map(|k| table.count(*k)).sum();
        assert_eq!(total, table.failed_episodes);
        assert_eq!(
            table.count(FailureKind::WrongDetection) + table.count(FailureKind::StopFail),
            os - successes
        );
        assert_eq!(
            table.count(FailureKind::Ambiguity) + table.count(FailureKind::Exploration),
            failed_no_os
        );
        for kind in FailureKind::ALL {
            assert!(table.count(kind) > 0, "{kind:?} never produced");
        }
    }
}
