//! The entropy gate of the paper's entropy-aware detection.
//!
//! For a detector proposal the VLM answers yes / no / I don't know about the marked region.
//! The three next-token log-probabilities `z` are normalised over the answer set,
//! `p_r = exp(z_r) / sum exp(z_r')`, the entropy `H = -sum p_r ln p_r` (nats) measures the
//! uncertainty, and the proposal is accepted iff *yes* is the most probable answer and
//! `H < tau_H`.
//!
//! The decision reads the distribution, not the token the server happened to sample: a sampled
//! "yes" whose own probability is 0.10 is not accepted, however low its entropy would be.
//! Log-probabilities that cannot be log-probabilities of three distinct tokens (NaN, positive,
//! or summing to more than probability 1) are a [`GateError`], never an answer.

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::ops::{AnswerLogprobs, RegionVerification, VerifyAnswer};

/// Errors from checking a [`GateConfig`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GateConfigError {
    /// `tau_h_nats` is negative or not a number.
    #[error("tau_h_nats must be a non-negative number, got {0}")]
    BadThreshold(f64),
}

/// Log-probabilities that are not log-probabilities of three distinct next tokens.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum GateError {
    /// One value is NaN or above 0 (a probability above 1).
    #[error("log-probability of {answer:?} is {value}, not a log-probability (must be <= 0)")]
    NotALogProbability {
        /// Which answer's value.
        answer: VerifyAnswer,
        /// The value.
        value: f64,
    },
    /// The three probabilities add up to more than 1 (they are distinct tokens).
    #[error("the three answer probabilities add up to {total}, more than 1")]
    MoreThanCertain {
        /// `exp(yes) + exp(no) + exp(unknown)`.
        total: f64,
    },
}

/// `ln(sum(exp(v)))`, computed stably (the largest value factored out); the largest value
/// itself when it is not finite (`-inf` for no values).
///
/// ```
/// use sain_models::gate::log_sum_exp;
/// assert!((log_sum_exp(&[0.0, 0.0]) - 2f64.ln()).abs() < 1e-12);
/// assert_eq!(log_sum_exp(&[]), f64::NEG_INFINITY);
/// ```
pub fn log_sum_exp(values: &[f64]) -> f64 {
    let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !max.is_finite() {
        return max;
    }
    max + values.iter().map(|v| (v - max).exp()).sum::<f64>().ln()
}

/// Rounding slack allowed above probability 1 (servers print log-probabilities rounded).
const PROBABILITY_SLACK: f64 = 1e-3;

/// Checks that `logprobs` can be next-token log-probabilities of three distinct tokens.
pub fn check_logprobs(logprobs: &AnswerLogprobs) -> Result<(), GateError> {
    let values = [logprobs.yes, logprobs.no, logprobs.unknown];
    for (answer, value) in VerifyAnswer::ALL.into_iter().zip(values) {
        if value.is_nan() || value > PROBABILITY_SLACK.ln_1p() {
            return Err(GateError::NotALogProbability { answer, value });
        }
    }
    let total: f64 = values.iter().map(|v| v.exp()).sum();
    if total > 1.0 + PROBABILITY_SLACK {
        return Err(GateError::MoreThanCertain { total });
    }
    Ok(())
}

/// Settings of the entropy gate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GateConfig {
    /// Entropy threshold `tau_H`, nats. A *yes* is accepted only if `H < tau_h_nats`.
    ///
    /// The paper gives no value. The default 0.5 nats is 46 % of the maximum `ln 3 = 1.0986`;
    /// it accepts a *yes* whose probability is about 0.8 or more when the rest goes to one
    /// other answer (`H(0.8, 0.2, 0) = 0.500`) and about 0.86 or more when the rest is split
    /// evenly (`H(0.86, 0.07, 0.07) = 0.50`), i.e. a clearly confident but not certain model.
    /// A value at or above `ln 3` turns the gate off (every *yes* passes).
    pub tau_h_nats: f64,
}

impl Default for GateConfig {
    fn default() -> Self {
        Self { tau_h_nats: 0.5 }
    }
}

impl GateConfig {
    /// The gate switched off: every *yes* passes (the "w/o VQA filter" ablation still asks the
    /// question; skipping the call entirely is the agent's choice).
    pub fn accept_every_yes() -> Self {
        Self {
            tau_h_nats: f64::INFINITY,
        }
    }

    /// Checks the threshold.
    pub fn validate(&self) -> Result<(), GateConfigError> {
        if self.tau_h_nats.is_nan() || self.tau_h_nats < 0.0 {
            return Err(GateConfigError::BadThreshold(self.tau_h_nats));
        }
        Ok(())
    }
}

/// Probabilities of the three answers, summing to 1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AnswerProbabilities {
    /// Probability of "yes".
    pub yes: f64,
    /// Probability of "no".
    pub no: f64,
    /// Probability of "I don't know".
    pub unknown: f64,
}

impl AnswerProbabilities {
    /// Softmax of the three log-probabilities (numerically stable; renormalises log-probs that
    /// do not sum to 1, as the paper's normalisation over the answer set does).
    pub fn from_logprobs(logprobs: &AnswerLogprobs) -> Self {
        let z = [logprobs.yes, logprobs.no, logprobs.unknown];
        let max = z.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let e = z.map(|x| (x - max).exp());
        let sum: f64 = e.iter().sum();
        if !(sum.is_finite() && sum > 0.0) {
            return Self::uniform();
        }
        Self {
            yes: e[0] / sum,
            no: e[1] / sum,
            unknown: e[2] / sum,
        }
    }

    /// One third each.
    pub fn uniform() -> Self {
        Self {
            yes: 1.0 / 3.0,
            no: 1.0 / 3.0,
            unknown: 1.0 / 3.0,
        }
    }

    /// The probability of one answer.
    pub fn of(&self, answer: VerifyAnswer) -> f64 {
        match answer {
            VerifyAnswer::Yes => self.yes,
            VerifyAnswer::No => self.no,
            VerifyAnswer::Unknown => self.unknown,
        }
    }

    /// Entropy `-sum p ln p`, nats, in `[0, ln 3]` (terms with `p = 0` contribute 0).
    pub fn entropy_nats(&self) -> f64 {
        entropy_nats(&[self.yes, self.no, self.unknown])
    }
}

/// Entropy of a discrete distribution, nats; zero-probability terms contribute 0.
pub fn entropy_nats(probabilities: &[f64]) -> f64 {
    probabilities
        .iter()
        .filter(|p| **p > 0.0)
        .map(|p| -p * p.ln())
        .sum()
}

/// The gate's verdict on one proposal, with the numbers behind it (for traces).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GateDecision {
    /// Whether the proposal is inserted as a reliable candidate (`g_j = 1`).
    pub accepted: bool,
    /// The discrete answer `y_j`: the most probable of the three (ties go to "I don't know",
    /// then "no", so a tie never accepts).
    pub answer: VerifyAnswer,
    /// The token the model actually generated (kept for traces; not used to decide).
    pub sampled: VerifyAnswer,
    /// The normalised answer probabilities `p_j`.
    pub probabilities: AnswerProbabilities,
    /// The entropy `H_j`, nats.
    pub entropy_nats: f64,
}

/// Applies the gate: accept iff *yes* is the most probable answer and `H < tau_H`.
///
/// ```
/// use sain_models::gate::{gate, GateConfig};
/// use sain_models::{AnswerLogprobs, RegionVerification, VerifyAnswer};
/// let confident = RegionVerification {
///     answer: VerifyAnswer::Yes,
///     logprobs: AnswerLogprobs::new(-0.01, -5.0, -6.0),
/// };
/// assert!(gate(&confident, &GateConfig::default()).unwrap().accepted);
/// assert!(!gate(&RegionVerification::unknown(), &GateConfig::default()).unwrap().accepted);
/// // A sampled "yes" that the distribution does not back is rejected.
/// let unlikely_yes = RegionVerification {
///     answer: VerifyAnswer::Yes,
///     logprobs: AnswerLogprobs::new(0.10f64.ln(), 0.88f64.ln(), 0.02f64.ln()),
/// };
/// assert!(!gate(&unlikely_yes, &GateConfig::default()).unwrap().accepted);
/// ```
pub fn gate(
    verification: &RegionVerification,
    config: &GateConfig,
) -> Result<GateDecision, GateError> {
    check_logprobs(&verification.logprobs)?;
    let probabilities = AnswerProbabilities::from_logprobs(&verification.logprobs);
    let entropy_nats = probabilities.entropy_nats();
    let answer = most_probable(&probabilities);
    Ok(GateDecision {
        accepted: answer == VerifyAnswer::Yes && entropy_nats < config.tau_h_nats,
        answer,
        sampled: verification.answer,
        probabilities,
        entropy_nats,
    })
}

/// The answer with the highest probability; a tie is never *yes*.
fn most_probable(p: &AnswerProbabilities) -> VerifyAnswer {
    if p.yes > p.no && p.yes > p.unknown {
        VerifyAnswer::Yes
    } else if p.no > p.unknown {
        VerifyAnswer::No
    } else {
        VerifyAnswer::Unknown
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn verification(answer: VerifyAnswer, p: [f64; 3]) -> RegionVerification {
        RegionVerification {
            answer,
            logprobs: AnswerLogprobs::new(p[0].ln(), p[1].ln(), p[2].ln()),
        }
    }

    #[test]
    fn softmax_normalises_over_the_three_answers() {
        // Log-probs of a longer vocabulary: the three only hold 0.5 of the mass.
        let l = AnswerLogprobs::new(0.3f64.ln(), 0.1f64.ln(), 0.1f64.ln());
        let p = AnswerProbabilities::from_logprobs(&l);
        assert!((p.yes - 0.6).abs() < 1e-12);
        assert!((p.no - 0.2).abs() < 1e-12);
        assert!((p.yes + p.no + p.unknown - 1.0).abs() < 1e-12);
        // Large logits do not overflow.
        let big = AnswerProbabilities::from_logprobs(&AnswerLogprobs::new(1000.0, 999.0, 0.0));
        assert!(big.yes.is_finite() && big.yes > 0.7);
    }

    #[test]
    fn uniform_logits_have_max_entropy_and_are_rejected() {
        let v = RegionVerification {
            answer: VerifyAnswer::Yes,
            logprobs: AnswerLogprobs::new(-2.0, -2.0, -2.0),
        };
        let d = gate(&v, &GateConfig::default()).unwrap();
        assert!((d.entropy_nats - 3.0f64.ln()).abs() < 1e-12);
        assert!(!d.accepted);
    }

    #[test]
    fn confident_yes_accepted_confident_no_rejected() {
        let cfg = GateConfig::default();
        assert!(
            gate(&verification(VerifyAnswer::Yes, [0.97, 0.02, 0.01]), &cfg)
                .unwrap()
                .accepted
        );
        let no = gate(&verification(VerifyAnswer::No, [0.01, 0.98, 0.01]), &cfg).unwrap();
        assert!(no.entropy_nats < cfg.tau_h_nats);
        assert!(!no.accepted);
        // The distribution decides, not the sampled token: a confident "yes" distribution is
        // accepted even if the server sampled "I don't know" ...
        let d = gate(
            &verification(VerifyAnswer::Unknown, [0.97, 0.02, 0.01]),
            &cfg,
        )
        .unwrap();
        assert!(d.accepted);
        assert_eq!(d.answer, VerifyAnswer::Yes);
        assert_eq!(d.sampled, VerifyAnswer::Unknown);
    }

    #[test]
    fn a_sampled_yes_that_the_distribution_does_not_back_is_rejected() {
        let cfg = GateConfig::default();
        // p(yes) = 0.10, p(no) = 0.90: H = 0.33 nats, below tau_H, but "no" is most probable.
        let d = gate(&verification(VerifyAnswer::Yes, [0.10, 0.90, 1e-9]), &cfg).unwrap();
        assert!(d.entropy_nats < cfg.tau_h_nats, "H = {}", d.entropy_nats);
        assert!(!d.accepted);
        assert_eq!(d.answer, VerifyAnswer::No);
        // Ties never accept.
        let tie = gate(
            &verification(VerifyAnswer::Yes, [0.5, 0.5, 1e-12]),
            &GateConfig::accept_every_yes(),
        )
        .unwrap();
        assert!(!tie.accepted);
    }

    #[test]
    fn values_that_are_not_log_probabilities_are_an_error() {
        let cfg = GateConfig::default();
        let positive = RegionVerification {
            answer: VerifyAnswer::Yes,
            logprobs: AnswerLogprobs::new(-40.0, 2.0, 3.0),
        };
        assert!(matches!(
            gate(&positive, &cfg),
            Err(GateError::NotALogProbability {
                answer: VerifyAnswer::No,
                ..
            })
        ));
        let nan = RegionVerification {
            answer: VerifyAnswer::Yes,
            logprobs: AnswerLogprobs {
                yes: f64::NAN,
                no: -1.0,
                unknown: -1.0,
            },
        };
        assert!(gate(&nan, &cfg).is_err());
        // Each below 0 but together more than certain: not three distinct tokens.
        let too_much = verification(VerifyAnswer::Yes, [0.7, 0.6, 0.01]);
        assert!(matches!(
            gate(&too_much, &cfg),
            Err(GateError::MoreThanCertain { .. })
        ));
        // Rounded log-probabilities a server prints for a near-certain token are fine.
        let rounded = RegionVerification {
            answer: VerifyAnswer::Yes,
            logprobs: AnswerLogprobs::new(0.0, -9.5, -11.0),
        };
        assert!(gate(&rounded, &cfg).unwrap().accepted);
    }

    #[test]
    fn threshold_boundary_is_strict() {
        let v = verification(VerifyAnswer::Yes, [0.8, 0.2, 1e-300]);
        let h = gate(&v, &GateConfig::default()).unwrap().entropy_nats;
        assert!((h - 0.5004).abs() < 1e-3, "H = {h}");
        assert!(
            !gate(&v, &GateConfig { tau_h_nats: h }).unwrap().accepted,
            "H == tau must reject"
        );
        assert!(
            gate(
                &v,
                &GateConfig {
                    tau_h_nats: h + 1e-9
                }
            )
            .unwrap()
            .accepted
        );
        assert!(
            !gate(
                &v,
                &GateConfig {
                    tau_h_nats: h - 1e-9
                }
            )
            .unwrap()
            .accepted
        );
        assert!(gate(&v, &GateConfig::accept_every_yes()).unwrap().accepted);
        // Default threshold sits between these two confidence levels.
        assert!(
            gate(
                &verification(VerifyAnswer::Yes, [0.88, 0.06, 0.06]),
                &GateConfig::default()
            )
            .unwrap()
            .accepted
        );
        assert!(
            !gate(
                &verification(VerifyAnswer::Yes, [0.8, 0.1, 0.1]),
                &GateConfig::default()
            )
            .unwrap()
            .accepted
        );
    }

    #[test]
    fn entropy_rises_with_uncertainty() {
        let mut last = -1.0;
        for p_yes in [0.99, 0.9, 0.7, 0.5, 1.0 / 3.0] {
            let rest = (1.0 - p_yes) / 2.0;
            let h = entropy_nats(&[p_yes, rest, rest]);
            assert!(h > last);
            last = h;
        }
        assert_eq!(entropy_nats(&[1.0, 0.0, 0.0]), 0.0);
    }

    #[test]
    fn config_validation() {
        assert!(GateConfig::default().validate().is_ok());
        assert!(GateConfig { tau_h_nats: -0.1 }.validate().is_err());
        assert!(GateConfig {
            tau_h_nats: f64::NAN
        }
        .validate()
        .is_err());
        let parsed: GateConfig = serde_json::from_str(r#"{"tau_h_nats": 0.3}"#).unwrap();
        assert_eq!(parsed.tau_h_nats, 0.3);
        assert_eq!(
            serde_json::from_str::<GateConfig>("{}").unwrap(),
            GateConfig::default()
        );
    }
}
