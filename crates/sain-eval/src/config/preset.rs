//! The benchmark's named variants and the four table presets of the paper (main results,
//! question budgets, module ablations, failure taxonomy), with the paper's row labels.
//!
//! Variants are plain names (the agent's presets are defined by the agent crate); this module
//! only knows how the tables lay them out and label them.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The agent variants the tables use, in no particular order.
pub const AGENT_VARIANTS: [&str; 15] = [
    "fbe",
    "vlfm",
    "sain-d0",
    "sain-d1",
    "sain-d",
    "info-only",
    "info-route",
    "info-disamb",
    "balanced",
    "no-similarity-verifier",
    "no-room",
    "no-route",
    "no-history",
    "no-vqa-filter",
    "sain-d-paper",
];

/// The no-dialogue SAIN variant: the MSP baseline of every SAIN variant.
pub const MSP_BASELINE_VARIANT: &str = "sain-d0";

/// Variants outside the SAIN family (no MSP: the paper prints "-" for them).
const NON_SAIN_VARIANTS: [&str; 3] = ["fbe", "vlfm", "expert"];

/// A table of the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TablePreset {
    /// Table I: main IIGN results.
    Main,
    /// Table II: dialogue-budget analysis.
    Budget,
    /// Table III: module ablations.
    Ablation,
    /// Table IV: failure taxonomy of the budget rows.
    Failures,
}

/// A preset name that is not one of the four.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("unknown preset {name:?}; expected one of: main, budget, ablation, failures")]
pub struct UnknownVariant {
    /// The name given.
    pub name: String,
}

impl TablePreset {
    /// All presets, in the paper's order.
    pub const ALL: [TablePreset; 4] = [
        TablePreset::Main,
        TablePreset::Budget,
        TablePreset::Ablation,
        TablePreset::Failures,
    ];

    /// The name used on the command line and in manifests.
    pub fn name(self) -> &'static str {
        match self {
            TablePreset::Main => "main",
            TablePreset::Budget => "budget",
            TablePreset::Ablation => "ablation",
            TablePreset::Failures => "failures",
        }
    }

    /// The variants of the table, in row order.
    pub fn variants(self) -> &'static [&'static str] {
        match self {
            TablePreset::Main => &["fbe", "vlfm", "sain-d0", "sain-d1", "sain-d"],
            TablePreset::Budget | TablePreset::Failures => &[
                "sain-d0",
                "info-only",
                "info-route",
                "info-disamb",
                "balanced",
                "sain-d",
            ],
            TablePreset::Ablation => &[
                "sain-d",
                "no-similarity-verifier",
                "no-room",
                "no-route",
                "no-history",
                "no-vqa-filter",
            ],
        }
    }

    /// The table's caption.
    pub fn title(self) -> &'static str {
        match self {
            TablePreset::Main => "Main IIGN benchmark results",
            TablePreset::Budget => "Dialogue-budget analysis",
            TablePreset::Ablation => "Module ablations of SAIN",
            TablePreset::Failures => "Failure taxonomy (count (%) of failed episodes)",
        }
    }

    /// Whether the table has a Budget column and budget-style labels ("No Dialogue").
    pub fn shows_budget(self) -> bool {
        matches!(self, TablePreset::Budget | TablePreset::Failures)
    }
}

impl fmt::Display for TablePreset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for TablePreset {
    type Err = UnknownVariant;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        TablePreset::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| UnknownVariant { name: s.into() })
    }
}

/// The paper's row label of a variant ("SAIN-D", "Info Only", "w/o Route Bonus", ...). In the
/// budget and failure tables SAIN-D0 is labelled "No Dialogue" as in the paper. Unknown names
/// are returned unchanged.
pub fn variant_label(variant: &str, preset: Option<TablePreset>) -> String {
    let label = match variant {
        "sain-d0" if preset.is_some_and(TablePreset::shows_budget) => "No Dialogue",
        "expert" => "Expert (shortest path, upper bound)",
        other => sain_core::agent::find_variant(other).map_or(other, |p| p.label),
    };
    label.to_string()
}

/// The question budget `(N_info, N_route, N_disamb)` of a variant as the paper prints it, or
/// `None` for variants without one (baselines, ablations, unknown names).
pub fn variant_budget(variant: &str) -> Option<&'static str> {
    match variant {
        "sain-d0" => Some("(0,0,0)"),
        "sain-d1" | "info-only" => Some("(1,0,0)"),
        "info-route" => Some("(1,3,0)"),
        "info-disamb" => Some("(1,0,3)"),
        "balanced" => Some("(1,1,1)"),
        "sain-d" => Some("(1,inf,inf)"),
        _ => None,
    }
}

/// Whether MSP applies to a variant: every variant but the non-SAIN baselines (FBE, VLFM) and
/// the expert reference is measured against [`MSP_BASELINE_VARIANT`].
pub fn in_sain_family(variant: &str) -> bool {
    !NON_SAIN_VARIANTS.contains(&variant)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn preset_names_round_trip_and_unknown_is_an_error() {
        for p in TablePreset::ALL {
            assert_eq!(p.name().parse::<TablePreset>(), Ok(p));
        }
        let err = "tables".parse::<TablePreset>().unwrap_err();
        assert!(err.to_string().contains("tables"));
    }

    #[test]
    fn every_agent_variant_is_an_agent_preset_and_every_preset_is_a_variant() {
        for v in AGENT_VARIANTS {
            assert!(sain_core::agent::variant_config(v).is_ok(), "{v}");
        }
        for p in sain_core::agent::VARIANTS {
            assert!(AGENT_VARIANTS.contains(&p.name), "{}", p.name);
        }
        assert_eq!(
            variant_label("sain-d-paper", None),
            "SAIN-D (paper grounding)"
        );
        assert_eq!(
            variant_label("sain-d0", Some(TablePreset::Budget)),
            "No Dialogue"
        );
        assert_eq!(variant_label("sain-d0", Some(TablePreset::Main)), "SAIN-D0");
    }

    #[test]
    fn every_preset_variant_is_a_known_agent_variant_with_a_label() {
        for p in TablePreset::ALL {
            for v in p.variants() {
                assert!(AGENT_VARIANTS.contains(v), "{v}");
                assert_ne!(variant_label(v, Some(p)), *v);
            }
        }
    }

    #[test]
    fn budget_tables_call_sain_d0_no_dialogue() {
        assert_eq!(variant_label("sain-d0", Some(TablePreset::Main)), "SAIN-D0");
        assert_eq!(
            variant_label("sain-d0", Some(TablePreset::Budget)),
            "No Dialogue"
        );
        assert_eq!(variant_label("sain-d0", None), "SAIN-D0");
        assert_eq!(variant_budget("balanced"), Some("(1,1,1)"));
        assert_eq!(variant_budget("fbe"), None);
        assert_eq!(variant_label("mystery", None), "mystery");
    }

    #[test]
    fn msp_family_excludes_the_baselines() {
        assert!(!in_sain_family("fbe"));
        assert!(!in_sain_family("vlfm"));
        assert!(!in_sain_family("expert"));
        assert!(in_sain_family("sain-d"));
        assert!(in_sain_family("no-room"));
    }
}
