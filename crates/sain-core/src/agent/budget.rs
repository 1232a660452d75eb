//! Question budgets `(N_info, N_route, N_disamb)` and the ledger that enforces them.

use sain_types::QuestionKind;
use serde::{Deserialize, Serialize};

/// The most questions of each kind one episode may ask; `None` is unlimited.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct QuestionBudget {
    /// Information questions, `N_info`.
    pub information: Option<u32>,
    /// Route questions, `N_route`.
    pub route: Option<u32>,
    /// Disambiguation questions, `N_disamb`.
    pub disambiguation: Option<u32>,
    /// Cap on all questions together (the public evaluator allows 5 question/answer pairs).
    pub total: Option<u32>,
}

impl Default for QuestionBudget {
    /// SAIN-D's budget `(1, inf, inf)` without a total cap.
    fn default() -> Self {
        Self::new(Some(1), None, None)
    }
}

impl QuestionBudget {
    /// The public IIGN evaluator's cap on question/answer pairs.
    pub const PUBLIC_CAP: u32 = 5;

    /// A budget tuple without a total cap.
    pub fn new(information: Option<u32>, route: Option<u32>, disambiguation: Option<u32>) -> Self {
        Self {
            information,
            route,
            disambiguation,
            total: None,
        }
    }

    /// No questions at all, `(0, 0, 0)`.
    pub fn none() -> Self {
        Self::new(Some(0), Some(0), Some(0))
    }

    /// The same budget with the public evaluator's cap of 5 questions in total.
    pub fn with_public_cap(mut self) -> Self {
        self.total = Some(Self::PUBLIC_CAP);
        self
    }

    /// The limit for one kind.
    pub fn limit(&self, kind: QuestionKind) -> Option<u32> {
        match kind {
            QuestionKind::Information => self.information,
            QuestionKind::Route => self.route,
            QuestionKind::Disambiguation => self.disambiguation,
        }
    }

    /// Whether this budget allows any question of `kind`.
    pub fn allows(&self, kind: QuestionKind) -> bool {
        self.limit(kind) != Some(0) && self.total != Some(0)
    }

    /// The tuple as the paper writes it, e.g. `(1,inf,inf)`.
    pub fn label(&self) -> String {
        let f = |n: Option<u32>| n.map_or("inf".to_string(), |n| n.to_string());
        format!(
            "({},{},{})",
            f(self.information),
            f(self.route),
            f(self.disambiguation)
        )
    }
}

/// Questions asked so far in an episode, by kind.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct QuestionLedger {
    /// Information questions asked.
    pub information: u32,
    /// Route questions asked.
    pub route: u32,
    /// Disambiguation questions asked.
    pub disambiguation: u32,
}

impl QuestionLedger {
    /// Questions of one kind.
    pub fn asked(&self, kind: QuestionKind) -> u32 {
        match kind {
            QuestionKind::Information => self.information,
            QuestionKind::Route => self.route,
            QuestionKind::Disambiguation => self.disambiguation,
        }
    }

    /// All questions.
    pub fn total(&self) -> u32 {
        self.information + self.route + self.disambiguation
    }

    /// Whether one more question of `kind` stays within `budget`.
    pub fn can_ask(&self, kind: QuestionKind, budget: &QuestionBudget) -> bool {
        let kind_ok = budget.limit(kind).is_none_or(|n| self.asked(kind) < n);
        let total_ok = budget.total.is_none_or(|n| self.total() < n);
        kind_ok && total_ok
    }

    /// Counts one question of `kind`.
    pub fn record(&mut self, kind: QuestionKind) {
        match kind {
            QuestionKind::Information => self.information += 1,
            QuestionKind::Route => self.route += 1,
            QuestionKind::Disambiguation => self.disambiguation += 1,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ledger_stops_at_each_kind_limit_and_at_the_total_cap() {
        let budget = QuestionBudget::new(Some(1), Some(3), None).with_public_cap();
        let mut ledger = QuestionLedger::default();
        assert!(ledger.can_ask(QuestionKind::Information, &budget));
        ledger.record(QuestionKind::Information);
        assert!(!ledger.can_ask(QuestionKind::Information, &budget));
        for _ in 0..3 {
            assert!(ledger.can_ask(QuestionKind::Route, &budget));
            ledger.record(QuestionKind::Route);
        }
        assert!(!ledger.can_ask(QuestionKind::Route, &budget));
        assert!(ledger.can_ask(QuestionKind::Disambiguation, &budget));
        ledger.record(QuestionKind::Disambiguation);
        // 5 asked: the public cap refuses even the unlimited kind.
        assert_eq!(ledger.total(), 5);
        assert!(!ledger.can_ask(QuestionKind::Disambiguation, &budget));
    }

    #[test]
    fn labels_read_like_the_paper() {
        assert_eq!(QuestionBudget::default().label(), "(1,inf,inf)");
        assert_eq!(QuestionBudget::none().label(), "(0,0,0)");
        assert!(!QuestionBudget::none().allows(QuestionKind::Route));
    }
}
