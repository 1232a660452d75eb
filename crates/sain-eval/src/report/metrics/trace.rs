//! What the world loop records about one episode: the input of every metric.

use serde::{Deserialize, Serialize};

use super::{MetricsError, QuestionCounts};

/// The facts of one finished episode that the IIGN metrics need.
///
/// Distances are geodesic (shortest navigable path) distances in metres to the *nearest view
/// point* of the goal instance. A NaN or `+inf` entry in `distance_to_goal_m` means the goal was
/// unreachable from that position.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeTrace {
    /// `d0`: geodesic distance from the start position to the nearest goal view point, metres.
    /// Must be finite and non-negative.
    pub start_distance_m: f64,
    /// Distance to the nearest goal view point after reset and after every counted step
    /// (`len == steps + 1`), metres; NaN or `+inf` = unreachable, negative values are rejected.
    pub distance_to_goal_m: Vec<f64>,
    /// `L`: distance actually walked, metres. Must be finite and non-negative.
    pub path_length_m: f64,
    /// Counted steps (every action but ASK).
    pub steps: u32,
    /// Whether the episode ended with the agent calling STOP (as opposed to the step limit or
    /// any other termination).
    pub called_stop: bool,
    /// Questions asked, by kind.
    pub questions: QuestionCounts,
}

impl EpisodeTrace {
    /// Checks the invariants above; the error names the offending field.
    pub fn validate(&self) -> Result<(), MetricsError> {
        check_finite_non_negative("start_distance_m", self.start_distance_m)?;
        check_finite_non_negative("path_length_m", self.path_length_m)?;
        let expected = usize::try_from(self.steps)
            .ok()
            .and_then(|steps| steps.checked_add(1));
        if expected != Some(self.distance_to_goal_m.len()) {
            return Err(MetricsError::TraceLength {
                len: self.distance_to_goal_m.len(),
                expected: expected.unwrap_or(usize::MAX),
            });
        }
        if let Some((index, &value)) = self
            .distance_to_goal_m
            .iter()
            .enumerate()
            .find(|(_, d)| **d < 0.0)
        {
            return Err(MetricsError::NegativeDistance { index, value });
        }
        Ok(())
    }

    /// NE: the distance to the goal at the end of the episode, metres; `+inf` when the final
    /// position could not reach the goal (NaN is normalised to `+inf`) or the trace is empty.
    pub fn final_distance_m(&self) -> f64 {
        match self.distance_to_goal_m.last() {
            Some(d) if !d.is_nan() => *d,
            _ => f64::INFINITY,
        }
    }
}

fn check_finite_non_negative(field: &'static str, value: f64) -> Result<(), MetricsError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(MetricsError::InvalidValue { field, value })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trace(distances: Vec<f64>) -> EpisodeTrace {
        EpisodeTrace {
            start_distance_m: 5.0,
            steps: u32::try_from(distances.len()).unwrap().saturating_sub(1),
            distance_to_goal_m: distances,
            path_length_m: 1.0,
            called_stop: false,
            questions: QuestionCounts::default(),
        }
    }

    #[test]
    fn a_consistent_trace_validates() {
        assert_eq!(
            trace(vec![5.0, 4.75, f64::NAN, f64::INFINITY]).validate(),
            Ok(())
        );
    }

    #[test]
    fn length_mismatch_is_reported_with_both_lengths() {
        let mut t = trace(vec![5.0, 4.75]);
        t.steps = 3;
        assert_eq!(
            t.validate(),
            Err(MetricsError::TraceLength {
                len: 2,
                expected: 4
            })
        );
        let mut empty = trace(vec![]);
        empty.steps = 0;
        assert_eq!(
            empty.validate(),
            Err(MetricsError::TraceLength {
                len: 0,
                expected: 1
            })
        );
    }

    #[test]
    fn negative_distance_is_reported_with_its_index() {
        let t = trace(vec![5.0, -0.5, 4.0]);
        assert_eq!(
            t.validate(),
            Err(MetricsError::NegativeDistance {
                index: 1,
                value: -0.5
            })
        );
        let t = trace(vec![5.0, f64::NEG_INFINITY]);
        assert!(matches!(
            t.validate(),
            Err(MetricsError::NegativeDistance { index: 1, .. })
        ));
    }

    #[test]
    fn bad_scalars_name_their_field() {
        let mut t = trace(vec![5.0]);
        t.start_distance_m = f64::NAN;
        assert!(matches!(
            t.validate(),
            Err(MetricsError::InvalidValue {
                field: "start_distance_m",
                ..
            })
        ));
        let mut t = trace(vec![5.0]);
        t.path_length_m = -1.0;
        assert!(matches!(
            t.validate(),
            Err(MetricsError::InvalidValue {
                field: "path_length_m",
                ..
            })
        ));
        let mut t = trace(vec![5.0]);
        t.path_length_m = f64::INFINITY;
        assert!(t.validate().is_err());
    }

    #[test]
    fn final_distance_is_the_last_entry_and_nan_becomes_infinity() {
        assert_eq!(trace(vec![5.0, 2.5]).final_distance_m(), 2.5);
        assert_eq!(trace(vec![5.0, f64::NAN]).final_distance_m(), f64::INFINITY);
        assert_eq!(trace(vec![]).final_distance_m(), f64::INFINITY);
    }
}
