//! Questions asked in an episode, counted by kind.

use sain_types::QuestionKind;
use serde::{Deserialize, Serialize};

/// How many questions of each kind an episode asked.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct QuestionCounts {
    /// Questions about the target's attributes.
    pub information: u32,
    /// Questions about where to go.
    pub route: u32,
    /// Questions about whether a seen candidate is the target.
    pub disambiguation: u32,
}

impl QuestionCounts {
    /// All questions, whatever their kind (saturating at `u32::MAX`).
    pub fn total(&self) -> u32 {
        self.information
            .saturating_add(self.route)
            .saturating_add(self.disambiguation)
    }

    /// The count of one kind.
    pub fn get(&self, kind: QuestionKind) -> u32 {
        match kind {
            QuestionKind::Information => self.information,
            QuestionKind::Route => self.route,
            QuestionKind::Disambiguation => self.disambiguation,
        }
    }

    /// Counts one more question of `kind` (saturating at `u32::MAX`).
    pub fn add(&mut self, kind: QuestionKind) {
        let slot = match kind {
            QuestionKind::Information => &mut self.information,
            QuestionKind::Route => &mut self.route,
            QuestionKind::Disambiguation => &mut self.disambiguation,
        };
        *slot = slot.saturating_add(1);
    }
}

/// Mean questions per episode, by kind (what the reports print as Avg Q).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct QuestionAverages {
    /// Mean information questions per episode.
    pub information: f64,
    /// Mean route questions per episode.
    pub route: f64,
    /// Mean disambiguation questions per episode.
    pub disambiguation: f64,
}

impl QuestionAverages {
    /// The mean of one kind.
    pub fn get(&self, kind: QuestionKind) -> f64 {
        match kind {
            QuestionKind::Information => self.information,
            QuestionKind::Route => self.route,
            QuestionKind::Disambiguation => self.disambiguation,
        }
    }

    /// Mean questions per episode over all kinds.
    pub fn total(&self) -> f64 {
        self.information + self.route + self.disambiguation
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn add_counts_each_kind_separately() {
        let mut counts = QuestionCounts::default();
        counts.add(QuestionKind::Route);
        counts.add(QuestionKind::Route);
        counts.add(QuestionKind::Disambiguation);
        assert_eq!(counts.get(QuestionKind::Information), 0);
        assert_eq!(counts.get(QuestionKind::Route), 2);
        assert_eq!(counts.get(QuestionKind::Disambiguation), 1);
        assert_eq!(counts.total(), 3);
    }

    #[test]
    fn counts_saturate_instead_of_overflowing() {
        let mut counts = QuestionCounts {
            information: u32::MAX,
            route: 1,
            disambiguation: 0,
        };
        counts.add(QuestionKind::Information);
        assert_eq!(counts.information, u32::MAX);
        assert_eq!(counts.total(), u32::MAX);
    }

    #[test]
    fn serde_uses_the_kind_names() {
        let counts = QuestionCounts {
            information: 1,
            route: 2,
            disambiguation: 3,
        };
        let json = serde_json::to_value(counts).unwrap();
        for kind in QuestionKind::ALL {
            assert_eq!(json[kind.name()], u64::from(counts.get(kind)));
        }
    }
}
