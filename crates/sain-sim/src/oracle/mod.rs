//! The oracle of the built-in IIGN world: answers the agent's free-form questions with
//! privileged knowledge of the house and the target (PROTOCOL.md, "The oracle").
//!
//! The public oracle uses an LLM; this one is rule-based:
//! - [`classify_question`] sorts a question into information, route or disambiguation;
//! - information answers come from the target's [`Annotation`](crate::house::Annotation)
//!   (`information.rs`);
//! - route answers describe the first `route_horizon_m` of the shortest path
//!   (`route_plan.rs` finds the turns, landmarks and room changes, `route.rs` words them);
//! - disambiguation answers are "yes" if and only if the target is visible and the path to it
//!   is short (`disambiguation.rs`).
//!
//! An [`Answerer`] (an LLM, a person) can take the rules' place in the world; the rules stay
//! its fallback.
//!
//! Every wording choice comes from one [`ChaCha8Rng`] seeded at construction, so the same
//! seed and the same question sequence give the same answers.
//!
//! ```
//! use std::sync::Arc;
//! use glam::DVec2;
//! use sain_sim::builder::fixtures;
//! use sain_sim::house::ObjectId;
//! use sain_sim::oracle::{colour_names, Oracle, OracleConfig, OracleContext};
//! use sain_types::{Pose2, QuestionKind};
//!
//! let house = Arc::new(fixtures::room_with_cube(4.0, 4.0)); // a red cabinet at (2, 2)
//! let mut oracle = Oracle::new(house.clone(), ObjectId(1), OracleConfig::default(), 7).unwrap();
//! let path = [DVec2::new(0.5, 2.0), DVec2::new(1.3, 2.0)];
//! let context = OracleContext {
//!     agent_pose: Pose2::new(DVec2::new(0.5, 2.0), 0.0),
//!     path_to_target_m: &path,
//!     distance_to_target_m: 0.8,
//!     target_visible_pixels: 20_000,
//! };
//! let answer = oracle.answer("What colour is it?", &context);
//! assert_eq!(answer.kind, QuestionKind::Information);
//! // Named from the paint with the colour survey's names ("red", "scarlet", "brick", ...).
//! let paint = house.objects[0].annotation.paint_rgb();
//! let names = colour_names::fitting_names(paint, colour_names::NamingHabit::PLAIN);
//! assert!(names.iter().any(|(c, _)| answer.text.contains(c.name)), "{}", answer.text);
//! let answer = oracle.answer("Is this the cabinet you want?", &context);
//! assert_eq!(answer.kind, QuestionKind::Disambiguation);
//! assert!(answer.text.starts_with("Yes"));
//! ```

mod answerer;
mod classify;
pub mod colour_names;
mod config;
mod disambiguation;
mod information;
mod phrasing;
mod polyline;
mod route;
mod route_plan;
#[cfg(test)]
mod test_scenes;
mod text;
mod word_share;
mod words;

use std::sync::Arc;

use glam::DVec2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sain_types::{Pose2, QuestionKind};
use serde::{Deserialize, Serialize};

use crate::house::{House, Object, ObjectId};

pub use answerer::{Answerer, AnswererError, OracleBriefing, Reply};
pub use classify::classify_question;
pub use config::OracleConfig;
pub use word_share::{
    count_attribute_words, sample_information_answers, AttributeWordCount, SAMPLE_QUESTIONS,
};
pub use words::{Phrasing, ValueKind};

/// Errors of the oracle.
#[derive(Debug, thiserror::Error)]
pub enum OracleError {
    /// The target id names no object of the house.
    #[error("the target object {0:?} is not in the house")]
    UnknownTarget(ObjectId),
    /// A configuration value is out of range.
    #[error("invalid oracle config field `{field}`: {reason}")]
    InvalidConfig {
        /// The field name.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
}

/// What the world knows when a question is asked.
#[derive(Debug, Clone, Copy)]
pub struct OracleContext<'a> {
    /// The agent's pose, world frame.
    pub agent_pose: Pose2,
    /// Shortest navigable path, world frame, from the agent to the target view point nearest
    /// the object centre (first point = agent position). Empty when there is no path.
    pub path_to_target_m: &'a [DVec2],
    /// Geodesic distance to the nearest target view point, metres.
    pub distance_to_target_m: f64,
    /// Target pixels in the current frame's instance-id image.
    pub target_visible_pixels: usize,
}

/// The oracle's reply to one question.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct OracleAnswer {
    /// How the question was understood.
    pub kind: QuestionKind,
    /// The answer in natural language.
    pub text: String,
}

/// The oracle of one episode: a house, its target and a seeded source of wording choices.
#[derive(Debug, Clone)]
pub struct Oracle {
    house: Arc<House>,
    target: Object,
    config: OracleConfig,
    rng: ChaCha8Rng,
}

impl Oracle {
    /// An oracle for `target` in `house`. Fails when the target is not in the house or the
    /// config is invalid.
    pub fn new(
        house: Arc<House>,
        target: ObjectId,
        config: OracleConfig,
        seed: u64,
    ) -> Result<Self, OracleError> {
        config.validate()?;
        let target = house
            .object(target)
            .cloned()
            .ok_or(OracleError::UnknownTarget(target))?;
        Ok(Self {
            house,
            target,
            config,
            rng: ChaCha8Rng::seed_from_u64(seed),
        })
    }

    /// The target's id.
    pub fn target(&self) -> ObjectId {
        self.target.id
    }

    /// The rules in use.
    pub fn config(&self) -> &OracleConfig {
        &self.config
    }

    /// Classifies `question` and answers it.
    pub fn answer(&mut self, question: &str, context: &OracleContext) -> OracleAnswer {
        self.answer_as(classify_question(question), question, context)
    }

    /// Answers `question` as a question of `kind` (classified elsewhere, e.g. by an LLM
    /// answerer that leaves the wording of route and disambiguation answers to the rules).
    pub fn answer_as(
        &mut self,
        kind: QuestionKind,
        question: &str,
        context: &OracleContext,
    ) -> OracleAnswer {
        let category = self.target.annotation.category.name();
        let text = match kind {
            QuestionKind::Information => information::answer_information(
                &self.house,
                &self.target,
                question,
                words::WordTables::of(self.config.phrasing),
                &mut self.rng,
            ),
            QuestionKind::Route => {
                let plan = route_plan::plan_route(
                    &self.house,
                    &self.target,
                    &self.config,
                    context.agent_pose,
                    context.path_to_target_m,
                    context.distance_to_target_m,
                );
                route::phrase_route(
                    &plan,
                    category,
                    words::WordTables::of(self.config.phrasing),
                    &mut self.rng,
                )
            }
            QuestionKind::Disambiguation => {
                let yes = disambiguation::target_confirmed(
                    &self.config,
                    context.target_visible_pixels,
                    context.distance_to_target_m,
                );
                disambiguation::phrase_disambiguation(yes, category, &mut self.rng)
            }
        };
        OracleAnswer { kind, text }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use test_scenes::two_chairs;

    fn context(path: &[DVec2], distance_m: f64, pixels: usize) -> OracleContext<'_> {
        OracleContext {
            agent_pose: Pose2::new(path.first().copied().unwrap_or(DVec2::ZERO), 0.0),
            path_to_target_m: path,
            distance_to_target_m: distance_m,
            target_visible_pixels: pixels,
        }
    }

    const QUESTIONS: &[&str] = &[
        "What does the chair look like?",
        "Where should I go next?",
        "What colour is it?",
        "Is this the chair you want?",
        "What is the right path next?",
        "What is near it?",
        "Is this the one?",
        "How do I get there?",
    ];

    fn transcript(seed: u64) -> Vec<OracleAnswer> {
        let (house, target, _) = two_chairs();
        let mut oracle =
            Oracle::new(Arc::new(house), target, OracleConfig::default(), seed).unwrap();
        let path = [
            DVec2::new(2.0, 2.0),
            DVec2::new(4.5, 2.0),
            DVec2::new(6.0, 1.0),
        ];
        QUESTIONS
            .iter()
            .map(|q| oracle.answer(q, &context(&path, 4.3, 0)))
            .collect()
    }

    #[test]
    fn same_seed_same_answers_other_seeds_vary() {
        let a = transcript(11);
        assert_eq!(a, transcript(11));
        let differing = (0..8u64).filter(|s| transcript(*s) != a).count();
        assert!(differing >= 6, "only {differing} of 8 seeds differ");
    }

    #[test]
    fn answers_are_routed_by_kind() {
        let kinds: Vec<QuestionKind> = transcript(0).iter().map(|a| a.kind).collect();
        use QuestionKind::*;
        assert_eq!(
            kinds,
            [
                Information,
                Route,
                Information,
                Disambiguation,
                Route,
                Information,
                Disambiguation,
                Route
            ]
        );
    }

    #[test]
    fn disambiguation_follows_visibility_and_distance() {
        let (house, target, _) = two_chairs();
        let mut oracle = Oracle::new(Arc::new(house), target, OracleConfig::default(), 1).unwrap();
        let path = [DVec2::new(5.0, 1.0), DVec2::new(6.0, 1.0)];
        let q = "Is this the chair you want?";
        assert!(oracle
            .answer(q, &context(&path, 1.0, 400))
            .text
            .starts_with("Yes"));
        assert!(oracle
            .answer(q, &context(&path, 1.0, 100))
            .text
            .starts_with("No"));
        assert!(oracle
            .answer(q, &context(&path, 3.5, 400))
            .text
            .starts_with("No"));
    }

    #[test]
    fn unknown_target_and_bad_config_are_errors() {
        let (house, _, _) = two_chairs();
        let house = Arc::new(house);
        assert!(matches!(
            Oracle::new(house.clone(), ObjectId(99), OracleConfig::default(), 0),
            Err(OracleError::UnknownTarget(ObjectId(99)))
        ));
        assert!(matches!(
            Oracle::new(house.clone(), ObjectId(0), OracleConfig::default(), 0),
            Err(OracleError::UnknownTarget(_))
        ));
        let bad = OracleConfig {
            route_horizon_m: 0.0,
            ..OracleConfig::default()
        };
        assert!(matches!(
            Oracle::new(house, ObjectId(1), bad, 0),
            Err(OracleError::InvalidConfig {
                field: "route_horizon_m",
                ..
            })
        ));
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
        #[test]
        fn any_question_and_path_gets_an_answer(
            question in "\\PC{0,60}",
            points in proptest::collection::vec((-2.0f64..10.0, -2.0f64..6.0), 0..12),
            yaw in -10.0f64..10.0,
            distance_m in proptest::prelude::prop_oneof![
                proptest::prelude::Just(f64::NAN),
                proptest::prelude::Just(f64::INFINITY),
                0.0f64..20.0
            ],
            pixels in 0usize..1000,
        ) {
            let (house, target, _) = two_chairs();
            let mut oracle =
                Oracle::new(Arc::new(house), target, OracleConfig::default(), 3).unwrap();
            let path: Vec<DVec2> = points.iter().map(|(x, y)| DVec2::new(*x, *y)).collect();
            let ctx = OracleContext {
                agent_pose: Pose2::new(path.first().copied().unwrap_or(DVec2::ONE), yaw),
                path_to_target_m: &path,
                distance_to_target_m: distance_m,
                target_visible_pixels: pixels,
            };
            let answer = oracle.answer(&question, &ctx);
            proptest::prop_assert!(!answer.text.is_empty());
            if answer.kind == QuestionKind::Disambiguation {
                proptest::prop_assert!(
                    answer.text.starts_with("Yes,") || answer.text.starts_with("No,")
                );
            }
            for q in ["Where should I go?", "What does it look like?", "Is this it?"] {
                let a = oracle.answer(q, &ctx);
                proptest::prop_assert!(!a.text.is_empty());
            }
        }
    }

    #[test]
    fn print_a_transcript() {
        // Not an assertion on wording: shows the answers with `--nocapture` for review.
        for a in transcript(5) {
            assert!(!a.text.is_empty());
            println!("{:?}: {}", a.kind, a.text);
        }
    }
}
