//! The paper's variants as named presets: baselines, dialogue budgets and module ablations.

use super::budget::QuestionBudget;
use super::config::{AgentConfig, Policy, VerifierKind};
use crate::route::HeadingFallback;

/// A named variant, what it is, and the settings that define it.
#[derive(Debug, Clone, Copy)]
pub struct Variant {
    /// The name used on the command line and in records (`sain-d`).
    pub name: &'static str,
    /// The row label the paper uses (`SAIN-D`).
    pub label: &'static str,
    /// One line on what it changes.
    pub summary: &'static str,
    /// The variant over `base` (the configured `[agent]`): only the settings that define it
    /// (policy, budget, a switched-off module) change.
    pub overrides: fn(&AgentConfig) -> AgentConfig,
}

impl PartialEq for Variant {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name
    }
}

impl Eq for Variant {}

/// Every preset, in the order of the paper's tables: the one list of variants and of what
/// each changes.
pub const VARIANTS: [Variant; 15] = [
    Variant {
        name: "fbe",
        label: "FBE",
        summary: "nearest frontier, stop at the first detection of the category",
        overrides: |base| baseline(base, Policy::Fbe),
    },
    Variant {
        name: "vlfm",
        label: "VLFM",
        summary: "value-map frontier ranking, stop at the first detection",
        overrides: |base| baseline(base, Policy::Vlfm),
    },
    Variant {
        name: "sain-d0",
        label: "SAIN-D0",
        summary: "SAIN without dialogue, budget (0,0,0)",
        overrides: |base| with_budget(base, QuestionBudget::none()),
    },
    Variant {
        name: "sain-d1",
        label: "SAIN-D1",
        summary: "SAIN with one information question, budget (1,0,0)",
        overrides: |base| with_budget(base, QuestionBudget::new(Some(1), Some(0), Some(0))),
    },
    Variant {
        name: "sain-d",
        label: "SAIN-D",
        summary: "SAIN with budget (1,inf,inf)",
        overrides: sain_d,
    },
    Variant {
        name: "info-only",
        label: "Info Only",
        summary: "budget (1,0,0)",
        overrides: |base| with_budget(base, QuestionBudget::new(Some(1), Some(0), Some(0))),
    },
    Variant {
        name: "info-route",
        label: "Info+Route",
        summary: "budget (1,3,0)",
        overrides: |base| with_budget(base, QuestionBudget::new(Some(1), Some(3), Some(0))),
    },
    Variant {
        name: "info-disamb",
        label: "Info+Disamb",
        summary: "budget (1,0,3)",
        overrides: |base| with_budget(base, QuestionBudget::new(Some(1), Some(0), Some(3))),
    },
    Variant {
        name: "balanced",
        label: "Balanced",
        summary: "budget (1,1,1)",
        overrides: |base| with_budget(base, QuestionBudget::new(Some(1), Some(1), Some(1))),
    },
    Variant {
        name: "no-similarity-verifier",
        label: "w/o Similarity Verifier",
        summary: "SAIN-D with a direct yes/uncertain/no VLM prompt instead of the similarity verifier",
        overrides: |base| {
            let mut c = sain_d(base);
            c.perception.verifier = VerifierKind::Direct;
            c
        },
    },
    Variant {
        name: "no-room",
        label: "w/o Room Bonus",
        summary: "SAIN-D without the room prior M_room",
        overrides: |base| {
            let mut c = sain_d(base);
            c.scoring.room_bonus = false;
            c
        },
    },
    Variant {
        name: "no-route",
        label: "w/o Route Bonus",
        summary: "SAIN-D without the route mask M_route",
        overrides: |base| {
            let mut c = sain_d(base);
            c.scoring.route_bonus = false;
            c
        },
    },
    Variant {
        name: "no-history",
        label: "w/o History Bonus",
        summary: "SAIN-D without the history mask M_hist",
        overrides: |base| {
            let mut c = sain_d(base);
            c.scoring.history_bonus = false;
            c
        },
    },
    Variant {
        name: "no-vqa-filter",
        label: "w/o VQA Filter",
        summary: "SAIN-D without the entropy-aware VQA gate",
        overrides: |base| {
            let mut c = sain_d(base);
            c.perception.gate = None;
            c
        },
    },
    Variant {
        name: "sain-d-paper",
        label: "SAIN-D (paper grounding)",
        summary: "SAIN-D with the paper's route grounding: the matcher's choice alone, no heading fallback",
        overrides: |base| {
            let mut c = sain_d(base);
            c.route.heading_fallback = HeadingFallback::Off;
            c
        },
    },
];

/// `base` with the question budget `budget`.
fn with_budget(base: &AgentConfig, budget: QuestionBudget) -> AgentConfig {
    let mut c = base.clone();
    c.dialogue.budget = budget;
    c
}

/// SAIN-D: `base` with the budget (1, inf, inf).
fn sain_d(base: &AgentConfig) -> AgentConfig {
    with_budget(base, QuestionBudget::new(Some(1), None, None))
}

/// A baseline: `policy` with no dialogue, gate, verifier threshold or bonuses.
fn baseline(base: &AgentConfig, policy: Policy) -> AgentConfig {
    let mut c = with_budget(base, QuestionBudget::none());
    c.policy = policy;
    c.perception.gate = None;
    c.perception.min_detection_score = BASELINE_MIN_DETECTION_SCORE;
    c.scoring = c.scoring.with_bonuses(false, false, false);
    c
}

/// Detector score the baselines need before they stop at a detection: without a gate or a
/// verifier, a lower threshold lets single spurious boxes end most episodes within the spin.
pub const BASELINE_MIN_DETECTION_SCORE: f32 = 0.5;

/// An unknown preset name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown variant `{name}`; known variants: {known}")]
pub struct UnknownVariant {
    /// The name asked for.
    pub name: String,
    /// The known names, comma separated.
    pub known: String,
}

/// The preset called `name`, if any.
pub fn find_variant(name: &str) -> Option<&'static Variant> {
    VARIANTS.iter().find(|p| p.name == name)
}

/// The configuration of the preset called `name`, over the paper's defaults.
pub fn variant_config(name: &str) -> Result<AgentConfig, UnknownVariant> {
    apply_variant(name, &AgentConfig::default())
}

/// The preset called `name` as overrides on top of `base` (the configured `[agent]`): each
/// preset changes only the settings that define it (policy, budget, a switched-off module)
/// and keeps every other setting of `base`.
pub fn apply_variant(name: &str, base: &AgentConfig) -> Result<AgentConfig, UnknownVariant> {
    match find_variant(name) {
        Some(preset) => Ok((preset.overrides)(base)),
        None => Err(UnknownVariant {
            name: name.to_string(),
            known: VARIANTS
                .iter()
                .map(|p| p.name)
                .collect::<Vec<_>>()
                .join(", "),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sain_types::QuestionKind;

    #[test]
    fn presets_override_only_their_own_settings() {
        let mut base = AgentConfig::default();
        base.dialogue.branch_radius_m = 1.7;
        base.perception.min_detection_score = 0.4;
        let c = apply_variant("no-room", &base).unwrap();
        assert_eq!(c.dialogue.branch_radius_m, 1.7);
        assert_eq!(c.perception.min_detection_score, 0.4);
        assert!(!c.scoring.room_bonus);
        let fbe = apply_variant("fbe", &base).unwrap();
        assert_eq!(fbe.dialogue.branch_radius_m, 1.7);
        assert_eq!(
            fbe.perception.min_detection_score,
            BASELINE_MIN_DETECTION_SCORE
        );
        assert_eq!(
            variant_config("sain-d").unwrap(),
            apply_variant("sain-d", &AgentConfig::default()).unwrap()
        );
    }

    #[test]
    fn every_preset_builds_a_valid_config() {
        for p in VARIANTS {
            let c = variant_config(p.name).unwrap();
            c.validate().unwrap();
        }
        assert!(variant_config("sain-x")
            .unwrap_err()
            .known
            .contains("sain-d"));
    }

    #[test]
    fn presets_set_the_papers_budgets_and_switches() {
        assert_eq!(
            variant_config("sain-d").unwrap().dialogue.budget.label(),
            "(1,inf,inf)"
        );
        assert_eq!(
            variant_config("info-route")
                .unwrap()
                .dialogue
                .budget
                .label(),
            "(1,3,0)"
        );
        assert_eq!(
            variant_config("balanced").unwrap().dialogue.budget.label(),
            "(1,1,1)"
        );
        let d0 = variant_config("sain-d0").unwrap();
        assert!(!d0.dialogue.budget.allows(QuestionKind::Information));
        assert!(!variant_config("no-route").unwrap().scoring.route_bonus);
        assert!(variant_config("no-vqa-filter")
            .unwrap()
            .perception
            .gate
            .is_none());
        assert_eq!(variant_config("fbe").unwrap().policy, Policy::Fbe);
        assert_eq!(
            variant_config("sain-d").unwrap().route.heading_fallback,
            HeadingFallback::WhenMatcherDisagrees
        );
        assert_eq!(
            variant_config("sain-d-paper")
                .unwrap()
                .route
                .heading_fallback,
            HeadingFallback::Off
        );
        assert_eq!(
            variant_config("no-similarity-verifier")
                .unwrap()
                .perception
                .verifier,
            VerifierKind::Direct
        );
    }
}
