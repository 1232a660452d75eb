//! The failure taxonomy of the paper's Table IV: WD, Ambig, Expl and ST.
//!
//! Every *failed* episode (not a success) gets exactly one kind, from the ordered decision list
//! [`FAILURE_RULES`]; the first rule that matches wins and the last one matches everything.
//! With `ne` the final distance to the goal, `stopped` whether the episode ended by STOP, and
//! `reached_os` whether some recorded distance (start and final one included) was below the
//! oracle-success radius (3 m):
//!
//! 1. **ST** (stop fail): `stopped` and `success_distance_m <= ne < stop_fail_max_ne_m`
//!    (0.25 <= NE < 1.0 m);
//! 2. **WD** (wrong detection): `reached_os` (whether it stopped elsewhere or never stopped);
//! 3. **Ambig** (ambiguity): `stopped` (and, by rule 2, never within the oracle-success radius);
//! 4. **Expl** (exploration fail): everything else: never within the radius, never stopped.
//!
//! # Against the paper's four sentences
//! - "ST stops near the target with 0.25 < NE < 1.0": rule 1. The paper's lower bound is
//!   strict, but a STOP at exactly 0.25 m is not a success either (SR needs NE < 0.25), so the
//!   band is closed below to leave no gap. NE = 1.0 exactly falls to rule 2 (it is within 3 m).
//! - "WD reaches the correct region at least once but does not successfully terminate": rule 2.
//!   Every ST episode also reached the region (NE < 1 m < 3 m); the more specific ST wins.
//! - "Ambig. denotes stop-terminated failures outside oracle success": rule 3. "Outside oracle
//!   success" is read as *the episode is not an oracle success* (OS flag false), not as "the
//!   final position is farther than 3 m". So a STOP 5 m away after passing within 3 m of the
//!   target is WD (it saw the right region and committed to a wrong detection), and a STOP 2 m
//!   away, which the final-position reading leaves in no class at all, is WD as well.
//! - "Expl. never reaches oracle success without a final STOP": rule 4.
//!
//! Episodes that end at the step limit (no STOP) are WD if they ever came within 3 m, even if
//! they end within 0.25 m, and Expl otherwise.
//!
//! # Why this reading
//! It is the one the paper's own numbers satisfy. The 500 evaluation episodes turn the OS and SR
//! percentages of Table II into counts, and in every row of Table IV WD + ST equals the number of
//! failed episodes that were an oracle success (OS count - SR count), so Ambig + Expl are exactly
//! the failures that never came within 3 m: No Dialogue 212 + 10 = 280 - 58, Info Only
//! 98 + 20 = 221 - 103, Info+Route 123 + 17 = 253 - 113, Info+Disamb 82 + 17 = 186 - 87,
//! Balanced 97 + 9 = 216 - 110, SAIN-D 93 + 10 = 230 - 127. Had every stop outside the ST band
//! been Ambig, WD + ST would fall short of OS - SR by the number of agents' stops at a distractor
//! after passing within 3 m of the target; that this count is zero in all six rows is unlikely.

use serde::{Deserialize, Serialize};

use super::SuccessConfig;

/// Why a failed episode failed (paper Table IV). Serialised as `"WD"`, `"Ambig"`, `"Expl"`,
/// `"ST"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum FailureKind {
    /// Wrong detection: came within the oracle-success radius but did not end with a successful
    /// STOP (and is not ST).
    #[serde(rename = "WD")]
    WrongDetection,
    /// Ambiguity: ended by STOP without ever coming within the oracle-success radius.
    #[serde(rename = "Ambig")]
    Ambiguity,
    /// Exploration fail: never within the oracle-success radius and never stopped.
    #[serde(rename = "Expl")]
    Exploration,
    /// Stop fail: stopped near the target, `success_distance_m <= NE < stop_fail_max_ne_m`.
    #[serde(rename = "ST")]
    StopFail,
}

impl FailureKind {
    /// All kinds, in the column order of the paper's Table IV.
    pub const ALL: [FailureKind; 4] = [
        FailureKind::WrongDetection,
        FailureKind::Ambiguity,
        FailureKind::Exploration,
        FailureKind::StopFail,
    ];

    /// Short name used in records and reports (the serde name).
    pub fn name(self) -> &'static str {
        match self {
            FailureKind::WrongDetection => "WD",
            FailureKind::Ambiguity => "Ambig",
            FailureKind::Exploration => "Expl",
            FailureKind::StopFail => "ST",
        }
    }
}

/// The facts of a finished episode that the taxonomy looks at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FailureFacts {
    /// Whether the episode ended by STOP.
    pub called_stop: bool,
    /// NE: final distance to the goal, metres (non-finite = unreachable).
    pub final_distance_m: f64,
    /// Whether some recorded distance was below the oracle-success radius (the OS flag).
    pub reached_oracle_range: bool,
}

/// One entry of the decision list: a kind and the condition that assigns it.
#[derive(Debug, Clone, Copy)]
pub struct FailureRule {
    /// The kind assigned when `applies` holds.
    pub kind: FailureKind,
    /// The condition, evaluated on a failed episode.
    pub applies: fn(&FailureFacts, &SuccessConfig) -> bool,
}

/// The taxonomy as an ordered decision list over failed episodes: first match wins, the last
/// rule always matches. See the module docs for the reasoning.
pub const FAILURE_RULES: [FailureRule; 4] = [
    FailureRule {
        kind: FailureKind::StopFail,
        applies: |facts, config| {
            facts.called_stop
                && facts.final_distance_m >= config.success_distance_m
                && facts.final_distance_m < config.stop_fail_max_ne_m
        },
    },
    FailureRule {
        kind: FailureKind::WrongDetection,
        applies: |facts, _| facts.reached_oracle_range,
    },
    FailureRule {
        kind: FailureKind::Ambiguity,
        applies: |facts, _| facts.called_stop,
    },
    FailureRule {
        kind: FailureKind::Exploration,
        applies: |_, _| true,
    },
];

/// The failure kind of an episode, or `None` if it is a success (STOP with NE below
/// `success_distance_m`).
pub fn classify_failure(facts: &FailureFacts, config: &SuccessConfig) -> Option<FailureKind> {
    if super::is_success(
        facts.called_stop,
        facts.final_distance_m,
        config.success_distance_m,
    ) {
        return None;
    }
    let kind = FAILURE_RULES
        .iter()
        .find(|rule| (rule.applies)(facts, config))
        .map_or(FailureKind::Exploration, |rule| rule.kind);
    Some(kind)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn classify(called_stop: bool, final_distance_m: f64, reached: bool) -> Option<FailureKind> {
        classify_failure(
            &FailureFacts {
                called_stop,
                final_distance_m,
                reached_oracle_range: reached,
            },
            &SuccessConfig::default(),
        )
    }

    #[test]
    fn a_success_has_no_failure_kind() {
        assert_eq!(classify(true, 0.1, true), None);
        assert_eq!(classify(true, 0.0, true), None);
    }

    #[test]
    fn stop_fail_band_is_closed_below_and_open_above() {
        assert_eq!(classify(true, 0.25, true), Some(FailureKind::StopFail));
        assert_eq!(classify(true, 0.5, true), Some(FailureKind::StopFail));
        assert_eq!(classify(true, 0.999, true), Some(FailureKind::StopFail));
        assert_eq!(classify(true, 1.0, true), Some(FailureKind::WrongDetection));
    }

    #[test]
    fn stopping_after_visiting_the_region_is_wrong_detection() {
        assert_eq!(classify(true, 2.0, true), Some(FailureKind::WrongDetection));
        assert_eq!(classify(true, 5.0, true), Some(FailureKind::WrongDetection));
        assert_eq!(
            classify(true, f64::INFINITY, true),
            Some(FailureKind::WrongDetection)
        );
    }

    #[test]
    fn not_stopping_after_visiting_the_region_is_wrong_detection() {
        assert_eq!(
            classify(false, 2.0, true),
            Some(FailureKind::WrongDetection)
        );
        // Step limit reached while standing on the goal: no STOP, so no success and no ST.
        assert_eq!(
            classify(false, 0.1, true),
            Some(FailureKind::WrongDetection)
        );
        assert_eq!(
            classify(false, 0.5, true),
            Some(FailureKind::WrongDetection)
        );
    }

    #[test]
    fn stopping_without_ever_visiting_the_region_is_ambiguity() {
        assert_eq!(classify(true, 5.0, false), Some(FailureKind::Ambiguity));
        assert_eq!(classify(true, 3.0, false), Some(FailureKind::Ambiguity));
        assert_eq!(
            classify(true, f64::NAN, false),
            Some(FailureKind::Ambiguity)
        );
    }

    #[test]
    fn neither_stopping_nor_visiting_is_exploration_fail() {
        assert_eq!(classify(false, 8.0, false), Some(FailureKind::Exploration));
        assert_eq!(
            classify(false, f64::INFINITY, false),
            Some(FailureKind::Exploration)
        );
    }

    #[test]
    fn the_last_rule_is_a_catch_all() {
        let last = FAILURE_RULES[FAILURE_RULES.len() - 1];
        assert_eq!(last.kind, FailureKind::Exploration);
        let config = SuccessConfig::default();
        for called_stop in [false, true] {
            for reached in [false, true] {
                for d in [0.0, 0.3, 2.0, 7.0, f64::NAN] {
                    let facts = FailureFacts {
                        called_stop,
                        final_distance_m: d,
                        reached_oracle_range: reached,
                    };
                    assert!((last.applies)(&facts, &config));
                }
            }
        }
    }

    #[test]
    fn config_thresholds_move_the_stop_fail_band() {
        let config = SuccessConfig {
            success_distance_m: 0.5,
            oracle_success_distance_m: 3.0,
            stop_fail_max_ne_m: 2.0,
        };
        let facts = |d| FailureFacts {
            called_stop: true,
            final_distance_m: d,
            reached_oracle_range: true,
        };
        assert_eq!(classify_failure(&facts(0.4), &config), None);
        assert_eq!(
            classify_failure(&facts(1.5), &config),
            Some(FailureKind::StopFail)
        );
        assert_eq!(
            classify_failure(&facts(2.0), &config),
            Some(FailureKind::WrongDetection)
        );
    }

    #[test]
    fn serde_names_are_the_papers_column_names() {
        for kind in FailureKind::ALL {
            let json = serde_json::to_string(&kind).unwrap();
            assert_eq!(json, format!("\"{}\"", kind.name()));
            assert_eq!(serde_json::from_str::<FailureKind>(&json).unwrap(), kind);
        }
        assert_eq!(
            serde_json::to_string(&FailureKind::Ambiguity).unwrap(),
            "\"Ambig\""
        );
        assert!(serde_json::from_str::<FailureKind>("\"Ambiguity\"").is_err());
    }
}
