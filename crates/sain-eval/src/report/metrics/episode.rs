//! The metrics of one episode, computed from its trace.

use serde::{Deserialize, Serialize};

use super::{
    classify_failure, is_success, oracle_success, spl, EpisodeTrace, FailureFacts, FailureKind,
    MetricsError, QuestionCounts, SuccessConfig,
};

/// Everything the IIGN tables need from one episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeMetrics {
    /// SR: called STOP with NE below the success radius.
    pub success: bool,
    /// SPL of this episode, in `[0, 1]`.
    pub spl: f64,
    /// OS: some recorded distance was below the oracle-success radius.
    pub oracle_success: bool,
    /// NE: final distance to the nearest goal view point, metres; `+inf` if unreachable
    /// (serialised as `null`).
    #[serde(with = "super::distance_serde")]
    pub ne_m: f64,
    /// Counted steps.
    pub steps: u32,
    /// Questions asked, by kind.
    pub questions: QuestionCounts,
    /// Failure kind for a failed episode, `None` for a success.
    pub failure: Option<FailureKind>,
}

/// Scores one episode. Validates the configuration and the trace first (errors name the field).
///
/// ```
/// use sain_eval::report::metrics::{episode_metrics, EpisodeTrace, QuestionCounts, SuccessConfig};
/// let trace = EpisodeTrace {
///     start_distance_m: 1.0,
///     distance_to_goal_m: vec![1.0, 0.75, 0.5, 0.25, 0.0, 0.0],
///     path_length_m: 1.0,
///     steps: 5,
///     called_stop: true,
///     questions: QuestionCounts::default(),
/// };
/// let m = episode_metrics(&trace, &SuccessConfig::default()).unwrap();
/// assert!(m.success && m.oracle_success && m.failure.is_none());
/// assert_eq!(m.spl, 1.0);
/// ```
pub fn episode_metrics(
    trace: &EpisodeTrace,
    config: &SuccessConfig,
) -> Result<EpisodeMetrics, MetricsError> {
    config.validate()?;
    trace.validate()?;
    let ne_m = trace.final_distance_m();
    let success = is_success(trace.called_stop, ne_m, config.success_distance_m);
    let reached = oracle_success(&trace.distance_to_goal_m, config.oracle_success_distance_m);
    let failure = classify_failure(
        &FailureFacts {
            called_stop: trace.called_stop,
            final_distance_m: ne_m,
            reached_oracle_range: reached,
        },
        config,
    );
    Ok(EpisodeMetrics {
        success,
        spl: spl(success, trace.start_distance_m, trace.path_length_m),
        oracle_success: reached,
        ne_m,
        steps: trace.steps,
        questions: trace.questions,
        failure,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A trace through the given distances, `d0` = the first one, walking 0.25 m per step
    /// (tests that care about SPL set `path_length_m` themselves).
    fn trace(distances: &[f64], called_stop: bool) -> EpisodeTrace {
        let steps = u32::try_from(distances.len() - 1).unwrap();
        EpisodeTrace {
            start_distance_m: distances[0],
            distance_to_goal_m: distances.to_vec(),
            path_length_m: f64::from(steps) * 0.25,
            steps,
            called_stop,
            questions: QuestionCounts::default(),
        }
    }

    fn score(trace: &EpisodeTrace) -> EpisodeMetrics {
        episode_metrics(trace, &SuccessConfig::default()).unwrap()
    }

    /// Distances of a straight approach from `from_m` to `to_m` in 0.25 m steps.
    fn approach(from_m: f64, to_m: f64) -> Vec<f64> {
        let n = ((from_m - to_m) / 0.25).round() as usize;
        (0..=n).map(|i| from_m - 0.25 * i as f64).collect()
    }

    #[test]
    fn straight_success_has_spl_one() {
        let mut distances = approach(4.0, 0.0);
        distances.push(0.0); // the STOP step does not move
        let mut t = trace(&distances, true);
        t.path_length_m = 4.0;
        let m = score(&t);
        assert!(m.success);
        assert!(m.oracle_success);
        assert_eq!(m.ne_m, 0.0);
        assert_eq!(m.failure, None);
        assert_eq!(m.steps, 17);
        assert_eq!(m.spl, 1.0);
    }

    #[test]
    fn success_with_a_detour_has_lower_spl() {
        // 4 m away, walks 2 m away from the goal and back, then straight in: L = 8 m.
        let distances = approach(4.0, 0.0);
        let away: Vec<f64> = (1..=8).map(|i| 4.0 + 0.25 * f64::from(i)).collect();
        let back: Vec<f64> = away.iter().rev().skip(1).copied().collect();
        let mut path = vec![4.0];
        path.extend(&away);
        path.extend(&back);
        path.extend(&distances);
        path.push(0.0);
        let mut t = trace(&path, true);
        t.path_length_m = 8.0;
        let m = score(&t);
        assert!(m.success);
        assert_eq!(m.spl, 0.5);
    }

    #[test]
    fn stop_half_a_metre_away_is_stop_fail() {
        let mut distances = approach(4.0, 0.5);
        distances.push(0.5);
        let m = score(&trace(&distances, true));
        assert!(!m.success);
        assert_eq!(m.spl, 0.0);
        assert!(m.oracle_success);
        assert_eq!(m.ne_m, 0.5);
        assert_eq!(m.failure, Some(FailureKind::StopFail));
    }

    #[test]
    fn stop_five_metres_away_never_near_is_ambiguity() {
        let distances = [7.0, 6.5, 6.0, 5.5, 5.0, 5.0];
        let m = score(&trace(&distances, true));
        assert!(!m.oracle_success);
        assert_eq!(m.failure, Some(FailureKind::Ambiguity));
    }

    #[test]
    fn stop_five_metres_away_after_passing_near_is_wrong_detection() {
        let distances = [5.0, 4.0, 3.0, 2.5, 3.0, 4.0, 5.0, 5.0];
        let m = score(&trace(&distances, true));
        assert!(m.oracle_success);
        assert_eq!(m.failure, Some(FailureKind::WrongDetection));
    }

    #[test]
    fn stop_two_metres_away_is_wrong_detection() {
        // After passing by at 1.5 m, and without ever being nearer: both WD (inside OS range).
        let passed = [5.0, 3.5, 1.5, 2.0, 2.0];
        let m = score(&trace(&passed, true));
        assert_eq!(m.failure, Some(FailureKind::WrongDetection));
        let direct = [5.0, 4.0, 3.0, 2.0, 2.0];
        let m = score(&trace(&direct, true));
        assert!(m.oracle_success, "the final position counts for OS");
        assert_eq!(m.failure, Some(FailureKind::WrongDetection));
    }

    #[test]
    fn never_stopped_but_passed_within_two_metres_is_wrong_detection() {
        let distances = [6.0, 4.0, 2.0, 4.0, 6.0, 8.0];
        let m = score(&trace(&distances, false));
        assert!(m.oracle_success);
        assert_eq!(m.ne_m, 8.0);
        assert_eq!(m.failure, Some(FailureKind::WrongDetection));
    }

    #[test]
    fn never_near_never_stopped_is_exploration_fail() {
        let distances = [6.0, 5.0, 4.0, 3.25, 4.0, 6.0];
        let m = score(&trace(&distances, false));
        assert!(!m.oracle_success);
        assert_eq!(m.failure, Some(FailureKind::Exploration));
    }

    #[test]
    fn step_limit_exhaustion_is_classified_by_whether_it_came_near() {
        // 500 counted steps turning in place 8 m away: no STOP, never near.
        let far = vec![8.0; 501];
        let m = score(&trace(&far, false));
        assert_eq!(m.steps, 500);
        assert_eq!(m.failure, Some(FailureKind::Exploration));
        // 500 steps ending on the goal without STOP: not a success, and WD (not ST).
        let mut near = vec![8.0; 400];
        near.extend(approach(8.0, 0.0).into_iter().skip(1));
        near.resize(501, 0.0);
        let m = score(&trace(&near, false));
        assert!(!m.success);
        assert_eq!(m.ne_m, 0.0);
        assert_eq!(m.failure, Some(FailureKind::WrongDetection));
    }

    #[test]
    fn oracle_success_at_an_intermediate_step_only() {
        let distances = [4.0, 3.5, 2.75, 3.5, 4.5];
        let m = score(&trace(&distances, false));
        assert!(m.oracle_success);
        assert_eq!(m.ne_m, 4.5);
        let never = [4.0, 3.5, 3.0, 3.5, 4.5];
        assert!(!score(&trace(&never, false)).oracle_success);
    }

    #[test]
    fn unreachable_final_position_is_a_failure_with_infinite_ne() {
        let distances = [4.0, 2.0, f64::NAN];
        let m = score(&trace(&distances, true));
        assert!(!m.success);
        assert_eq!(m.ne_m, f64::INFINITY);
        assert_eq!(m.failure, Some(FailureKind::WrongDetection));
        let json = serde_json::to_string(&m).unwrap();
        assert!(json.contains(r#""ne_m":null"#));
        let back: EpisodeMetrics = serde_json::from_str(&json).unwrap();
        assert_eq!(back, m);
    }

    #[test]
    fn questions_and_steps_are_carried_over() {
        let mut t = trace(&[4.0, 3.75, 3.75], false);
        t.questions = QuestionCounts {
            information: 1,
            route: 2,
            disambiguation: 0,
        };
        let m = score(&t);
        assert_eq!(m.questions, t.questions);
        assert_eq!(m.steps, 2);
    }

    #[test]
    fn invalid_inputs_are_errors_not_scores() {
        let mut t = trace(&[4.0, 3.75], true);
        t.steps = 5;
        assert!(matches!(
            episode_metrics(&t, &SuccessConfig::default()),
            Err(MetricsError::TraceLength { .. })
        ));
        let t = trace(&[4.0, 3.75], true);
        let bad = SuccessConfig {
            success_distance_m: -1.0,
            ..SuccessConfig::default()
        };
        assert!(matches!(
            episode_metrics(&t, &bad),
            Err(MetricsError::InvalidConfig { .. })
        ));
    }

    #[test]
    fn can_be_flattened_into_a_larger_record() {
        #[derive(Debug, PartialEq, Serialize, Deserialize)]
        struct Record {
            variant: String,
            #[serde(flatten)]
            metrics: EpisodeMetrics,
            wall_ms: u64,
        }
        let record = Record {
            variant: "sain-d".into(),
            metrics: score(&trace(&[4.0, 2.0, f64::INFINITY], false)),
            wall_ms: 12,
        };
        let json = serde_json::to_string(&record).unwrap();
        assert!(json.contains(r#""ne_m":null"#) && json.contains(r#""failure":"WD""#));
        assert_eq!(serde_json::from_str::<Record>(&json).unwrap(), record);
    }

    #[test]
    fn serde_round_trips_with_the_record_field_names() {
        let m = score(&trace(&[4.0, 3.0, 0.5, 0.5], true));
        let json = serde_json::to_value(&m).unwrap();
        for field in [
            "success",
            "spl",
            "oracle_success",
            "ne_m",
            "steps",
            "questions",
            "failure",
        ] {
            assert!(json.get(field).is_some(), "missing {field}");
        }
        assert_eq!(json["failure"], "ST");
        let back: EpisodeMetrics = serde_json::from_value(json).unwrap();
        assert_eq!(back, m);
    }
}
