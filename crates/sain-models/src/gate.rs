//! The entropy gate of the paper's entropy-aware detection.
//!
//! For a detector proposal the VLM answers yes / no / I don't know about the marked region.
//! The three next-token log-probabilities `z` are normalised over the answer set,
//! `p_r = exp(z_r) / sum exp(z_r')`, the entropy `H = -sum p_r ln p_r` (nats) measures the
//! uncertainty, and the proposal is accepted iff the discrete answer is *yes* and `H < tau_H`.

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
    /// The model's discrete answer `y_j`.
    pub answer: VerifyAnswer,
    /// The normalised answer probabilities `p_j`.
    pub probabilities: AnswerProbabilities,
    /// The entropy `H_j`, nats.
    pub entropy_nats: f64,
}

/// Applies the gate: accept iff the answer is *yes* and `H < tau_H`.
///
/// ```
/// use sain_models::gate::{gate, GateConfig};
/// use sain_models::{AnswerLogprobs, RegionVerification, VerifyAnswer};
/// let confident = RegionVerification {
///     answer: VerifyAnswer::Yes,
///     logprobs: AnswerLogprobs::new(-0.01, -5.0, -6.0),
/// };
/// assert!(gate(&confident, &GateConfig::default()).accepted);
/// assert!(!gate(&RegionVerification::unknown(), &GateConfig::default()).accepted);
/// ```
pub fn gate(verification: &RegionVerification, config: &GateConfig) -> GateDecision {
    let probabilities = AnswerProbabilities::from_logprobs(&verification.logprobs);
    let entropy_nats = probabilities.entropy_nats();
    GateDecision {
        accepted: verification.answer == VerifyAnswer::Yes && entropy_nats < config.tau_h_nats,
        answer: verification.answer,
        probabilities,
        entropy_nats,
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
        let d = gate(&v, &GateConfig::default());
        assert!((d.entropy_nats - 3.0f64.ln()).abs() < 1e-12);
        assert!(!d.accepted);
    }

    #[test]
    fn confident_yes_accepted_confident_no_rejected() {
        let cfg = GateConfig::default();
        assert!(gate(&verification(VerifyAnswer::Yes, [0.97, 0.02, 0.01]), &cfg).accepted);
        let no = gate(&verification(VerifyAnswer::No, [0.01, 0.98, 0.01]), &cfg);
        assert!(no.entropy_nats < cfg.tau_h_nats);
        assert!(!no.accepted);
        // Low entropy alone is not enough: the discrete answer must be "yes".
        assert!(
            !gate(
                &verification(VerifyAnswer::Unknown, [0.97, 0.02, 0.01]),
                &cfg
            )
            .accepted
        );
    }

    #[test]
    fn threshold_boundary_is_strict() {
        let v = verification(VerifyAnswer::Yes, [0.8, 0.2, 1e-300]);
        let h = gate(&v, &GateConfig::default()).entropy_nats;
        assert!((h - 0.5004).abs() < 1e-3, "H = {h}");
        assert!(
            !gate(&v, &GateConfig { tau_h_nats: h }).accepted,
            "H == tau must reject"
        );
        assert!(
            gate(
                &v,
                &GateConfig {
                    tau_h_nats: h + 1e-9
                }
            )
            .accepted
        );
        assert!(
            !gate(
                &v,
                &GateConfig {
                    tau_h_nats: h - 1e-9
                }
            )
            .accepted
        );
        assert!(gate(&v, &GateConfig::accept_every_yes()).accepted);
        // Default threshold sits between these two confidence levels.
        assert!(
            gate(
                &verification(VerifyAnswer::Yes, [0.88, 0.06, 0.06]),
                &GateConfig::default()
            )
            .accepted
        );
        assert!(
            !gate(
                &verification(VerifyAnswer::Yes, [0.8, 0.1, 0.1]),
                &GateConfig::default()
            )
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
