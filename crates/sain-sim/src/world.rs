//! One episode of the built-in world: the loop that turns actions into observations, asks the
//! oracle, and logs what the evaluation needs.
//!
//! The agent receives [`Observation`]s in the odometry frame (start pose = origin facing `+x`),
//! like the benchmark's GPS+compass; the world keeps everything in the world frame.

use std::sync::Arc;

use glam::DVec2;
use sain_types::pose::wrap_angle_rad;
use sain_types::{Action, CameraConfig, Observation, Pose2, QuestionKind};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::episode::{check_episode, Episode, EpisodeInconsistency};
use crate::generator::{generate_house, GeneratorConfig, GeneratorError};
use crate::geodesic::GeodesicField;
use crate::habitat_frame::HabitatStart;
use crate::house::House;
use crate::navigation::{NavError, NavigationConfig, Navigator};
use crate::oracle::{
    Answerer, Oracle, OracleAnswer, OracleBriefing, OracleConfig, OracleContext, OracleError, Reply,
};
use crate::render::{Frame, RenderError, Renderer};

/// Settings of the world. Defaults follow the IIGN benchmark.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WorldConfig {
    /// The RGB-D sensor.
    pub camera: CameraConfig,
    /// Agent geometry and motion.
    pub navigation: NavigationConfig,
    /// The oracle's rules.
    pub oracle: OracleConfig,
    /// The house generator (episodes name houses by seed with this configuration).
    pub generator: GeneratorConfig,
    /// Counted steps after which the episode ends (500 in the benchmark).
    pub max_steps: u32,
    /// Cap on question/answer pairs per episode (`None`: unlimited; the public evaluator
    /// uses 5). Questions past the cap are answered with a refusal and not counted.
    pub max_questions: Option<u32>,
    /// Precision of the odometry pose in observations.
    pub odometry_precision: OdometryPrecision,
    /// When set, the odometry is what habitat-lab's GPS and compass sensors report for an
    /// episode that starts at this pose in habitat's world frame (float32 world positions and
    /// rotations; see [`HabitatStart`]). Needs `odometry_precision = "float32"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub habitat_start: Option<HabitatStart>,
}

/// Precision of the odometry pose (x, y, yaw) the world reports.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OdometryPrecision {
    /// Full double precision.
    #[default]
    Float64,
    /// Each of x, y and yaw rounded to the nearest `f32`, as habitat's GPS and compass
    /// sensors report them (so that a native run matches one through the habitat adapters).
    Float32,
}

impl OdometryPrecision {
    /// `pose` at this precision.
    pub fn apply(self, pose: Pose2) -> Pose2 {
        match self {
            Self::Float64 => pose,
            Self::Float32 => {
                let round = |v: f64| f64::from(v as f32);
                Pose2::new(
                    DVec2::new(round(pose.position_m.x), round(pose.position_m.y)),
                    round(pose.yaw_rad),
                )
            }
        }
    }
}

/// The longest question the oracle answers, characters (MAX_QUESTION_CHARS); a longer one is
/// refused with an answer that says so, and not counted.
pub const MAX_QUESTION_CHARS: usize = 1000;

impl Default for WorldConfig {
    fn default() -> Self {
        Self {
            camera: CameraConfig::default(),
            navigation: NavigationConfig::default(),
            oracle: OracleConfig::default(),
            generator: GeneratorConfig::default(),
            max_steps: 500,
            max_questions: None,
            odometry_precision: OdometryPrecision::Float64,
            habitat_start: None,
        }
    }
}

impl WorldConfig {
    /// Checks every value; the error names the field.
    pub fn validate(&self) -> Result<(), WorldError> {
        self.camera.validate().map_err(WorldError::Config)?;
        self.navigation.validate()?;
        self.oracle
            .validate()
            .map_err(|e| WorldError::Config(e.to_string()))?;
        self.generator.validate()?;
        if let Some(start) = &self.habitat_start {
            start.validate().map_err(WorldError::Config)?;
            if self.odometry_precision != OdometryPrecision::Float32 {
                return Err(WorldError::Config(
                    "habitat_start needs odometry_precision = \"float32\" (habitat's GPS and compass report float32)".into(),
                ));
            }
        }
        if self.max_steps == 0 {
            return Err(WorldError::Config("max_steps must be at least 1".into()));
        }
        let diameter_m = 2.0 * self.navigation.agent_radius_m;
        let narrowest_door_m = self.generator.door_width_m[0].min(self.generator.door_width_m[1]);
        if diameter_m >= narrowest_door_m {
            return Err(WorldError::Config(format!(
                "navigation.agent_radius_m = {} m: an agent {diameter_m} m wide cannot pass the narrowest door (generator.door_width_m starts at {narrowest_door_m} m); use a radius below {} m",
                self.navigation.agent_radius_m,
                narrowest_door_m / 2.0
            )));
        }
        Ok(())
    }
}

/// Errors of the episode loop.
#[derive(Debug, Error)]
pub enum WorldError {
    /// A configuration value is unusable.
    #[error("config: {0}")]
    Config(String),
    /// The episode does not fit its house.
    #[error("episode {episode_id}: {inconsistency}")]
    Episode {
        /// The episode.
        episode_id: String,
        /// What is wrong.
        inconsistency: EpisodeInconsistency,
    },
    /// The house could not be generated.
    #[error("house generation: {0}")]
    Generator(#[from] GeneratorError),
    /// Navigation set-up failed.
    #[error("navigation: {0}")]
    Navigation(#[from] NavError),
    /// The renderer could not be set up.
    #[error("render: {0}")]
    Render(#[from] RenderError),
    /// The oracle could not be set up.
    #[error("oracle: {0}")]
    Oracle(#[from] OracleError),
    /// An action arrived after the episode ended.
    #[error("the episode has ended (after STOP or the step limit); no further action is accepted")]
    Finished,
}

/// One question and its answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DialogueTurn {
    /// Counted steps taken before the question.
    pub step_index: u32,
    /// The question as asked.
    pub question: String,
    /// How the oracle classified it (`None` when refused over the cap).
    pub kind: Option<QuestionKind>,
    /// The answer.
    pub answer: String,
    /// Set when the configured answerer (an LLM, a person) gave no answer and the rules
    /// oracle answered instead: which answerer and why.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fallback: Option<String>,
}

/// Everything the evaluation needs about a finished (or running) episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeLog {
    /// Geodesic start distance to the nearest view point, metres.
    pub start_distance_m: f64,
    /// Distance to the nearest view point after reset and after each counted step, metres
    /// (`inf` where unreachable).
    pub distance_to_goal_m: Vec<f64>,
    /// Distance walked, metres.
    pub path_length_m: f64,
    /// Counted steps.
    pub steps: u32,
    /// Whether the agent called STOP.
    pub called_stop: bool,
    /// Question/answer pairs.
    pub dialogue: Vec<DialogueTurn>,
    /// Base poses in the world frame after reset and after each counted step.
    pub trajectory: Vec<Pose2>,
    /// Counted steps whose forward motion was (partly) blocked.
    pub collisions: u32,
}

impl EpisodeLog {
    /// Questions of one kind.
    pub fn questions_of(&self, kind: QuestionKind) -> u32 {
        self.dialogue
            .iter()
            .filter(|t| t.kind == Some(kind))
            .count() as u32
    }
}

/// What one action produced.
#[derive(Debug, Clone)]
pub struct StepOutcome {
    /// The new observation (with the answer when the action was a question).
    pub observation: Observation,
    /// Whether the episode has ended.
    pub done: bool,
}

/// A running episode.
pub struct EpisodeWorld {
    episode: Episode,
    config: WorldConfig,
    house: Arc<House>,
    renderer: Renderer,
    navigator: Navigator,
    oracle: Oracle,
    answerer: Option<Box<dyn Answerer>>,
    goal_field: GeodesicField,
    route_field: GeodesicField,
    pose: Pose2,
    frame: Frame,
    frame_id: u64,
    log: EpisodeLog,
    done: bool,
}

impl EpisodeWorld {
    /// Builds the house of `episode`, checks that the episode fits it, and places the agent at
    /// the start pose. Call [`EpisodeWorld::reset`] for the first observation.
    pub fn new(episode: &Episode, config: &WorldConfig) -> Result<Self, WorldError> {
        config.validate()?;
        let house = Arc::new(generate_house(episode.house_seed, &config.generator)?);
        Self::with_house(episode, config, house)
    }

    /// Like [`EpisodeWorld::new`] for an already generated house (saves the generation when
    /// many episodes share one house).
    pub fn with_house(
        episode: &Episode,
        config: &WorldConfig,
        house: Arc<House>,
    ) -> Result<Self, WorldError> {
        config.validate()?;
        let navigator = Navigator::new(&house, config.navigation.clone())?;
        check_episode(episode, &house, &navigator).map_err(|inconsistency| {
            WorldError::Episode {
                episode_id: episode.episode_id.clone(),
                inconsistency,
            }
        })?;
        let renderer = Renderer::new(&house, config.camera)?;
        let oracle = Oracle::new(
            house.clone(),
            episode.target(),
            config.oracle.clone(),
            episode_seed(episode),
        )?;
        let view_points = episode.view_points();
        let goal_field = GeodesicField::from_sources(navigator.grid(), &view_points)?;
        let pose = episode.start_pose();
        let route_field = route_field(&house, episode, &view_points, &navigator, pose)?;
        let frame = renderer.render(pose);
        let mut world = Self {
            episode: episode.clone(),
            config: config.clone(),
            house,
            renderer,
            navigator,
            oracle,
            answerer: None,
            goal_field,
            route_field,
            pose,
            frame,
            frame_id: 0,
            log: EpisodeLog {
                start_distance_m: 0.0,
                distance_to_goal_m: Vec::new(),
                path_length_m: 0.0,
                steps: 0,
                called_stop: false,
                dialogue: Vec::new(),
                trajectory: Vec::new(),
                collisions: 0,
            },
            done: false,
        };
        world.log.start_distance_m = world.distance_to_goal_m();
        world
            .log
            .distance_to_goal_m
            .push(world.log.start_distance_m);
        world.log.trajectory.push(pose);
        Ok(world)
    }

    /// The first observation (the start view). Calling it again restarts nothing: it returns
    /// the current view.
    pub fn reset(&mut self) -> Observation {
        self.observation(None)
    }

    /// Applies one action. `Ask` gets an answer and does not move the agent or count as a step.
    pub fn step(&mut self, action: &Action) -> Result<StepOutcome, WorldError> {
        if self.done {
            return Err(WorldError::Finished);
        }
        let answer = match action {
            Action::Ask { question } => Some(self.ask(question)),
            Action::Stop => {
                self.log.called_stop = true;
                self.count_step(self.pose, 0.0, false);
                None
            }
            Action::Forward | Action::TurnLeft | Action::TurnRight => {
                let result = self.navigator.step(self.pose, action);
                self.count_step(result.pose, result.distance_moved_m, result.collided);
                self.renderer.render_into(self.pose, &mut self.frame);
                self.frame_id += 1;
                None
            }
        };
        if self.log.called_stop || self.log.steps >= self.config.max_steps {
            self.done = true;
        }
        Ok(StepOutcome {
            observation: self.observation(answer),
            done: self.done,
        })
    }

    fn count_step(&mut self, pose: Pose2, moved_m: f64, collided: bool) {
        self.pose = pose;
        self.log.steps += 1;
        self.log.path_length_m += moved_m;
        if collided {
            self.log.collisions += 1;
        }
        let d = self.distance_to_goal_m();
        self.log.distance_to_goal_m.push(d);
        self.log.trajectory.push(pose);
    }

    fn ask(&mut self, question: &str) -> String {
        let question_chars = question.chars().count();
        if question_chars > MAX_QUESTION_CHARS {
            // Refused, not counted, and logged shortened, so that a runaway question cannot
            // make the oracle's work or the records grow without bound.
            let answer = format!(
                "The question is too long ({question_chars} characters; at most {MAX_QUESTION_CHARS}); ask a shorter one."
            );
            let shortened: String = question.chars().take(MAX_QUESTION_CHARS).collect();
            self.log.dialogue.push(DialogueTurn {
                step_index: self.log.steps,
                question: format!("{shortened}..."),
                kind: None,
                answer: answer.clone(),
                fallback: None,
            });
            return answer;
        }
        let asked = self
            .log
            .dialogue
            .iter()
            .filter(|t| t.kind.is_some())
            .count() as u32;
        if self.config.max_questions.is_some_and(|cap| asked >= cap) {
            let answer = "The question limit has been reached; no more questions.".to_string();
            self.log.dialogue.push(DialogueTurn {
                step_index: self.log.steps,
                question: question.to_string(),
                kind: None,
                answer: answer.clone(),
                fallback: None,
            });
            return answer;
        }
        let path = self
            .route_field
            .path_m(self.pose.position_m)
            .unwrap_or_default();
        let context = OracleContext {
            agent_pose: self.pose,
            path_to_target_m: &path,
            distance_to_target_m: self.distance_to_goal_m(),
            target_visible_pixels: self.target_visible_pixels(),
        };
        let (answer, fallback) = match self.answerer.as_mut() {
            None => (self.oracle.answer(question, &context), None),
            Some(answerer) => {
                let target = self.house.object(self.episode.target());
                let route_description = answerer.wants_route_description().then(|| {
                    self.oracle
                        .answer_as(QuestionKind::Route, question, &context)
                        .text
                });
                let reply = match target {
                    Some(target) => answerer.answer(&OracleBriefing {
                        question,
                        question_index: asked,
                        step_index: self.log.steps,
                        kind_by_rules: crate::oracle::classify_question(question),
                        instruction: &self.episode.instruction,
                        target: &target.annotation,
                        view: &self.frame.rgb,
                        target_visible_pixels: context.target_visible_pixels,
                        distance_to_target_m: context.distance_to_target_m,
                        route_description: route_description.as_deref(),
                        choice_seed: question_choice_seed(&self.episode, asked),
                    }),
                    None => Err(crate::oracle::AnswererError(
                        "the target is not in the house".into(),
                    )),
                };
                match reply {
                    Ok(Reply::Text { kind, text }) if !text.trim().is_empty() => {
                        (OracleAnswer { kind, text }, None)
                    }
                    Ok(Reply::Text { .. }) => (
                        self.oracle.answer(question, &context),
                        Some(format!("{}: an empty answer", answerer.name())),
                    ),
                    Ok(Reply::ByRules(kind)) => {
                        (self.oracle.answer_as(kind, question, &context), None)
                    }
                    Err(error) => (
                        self.oracle.answer(question, &context),
                        Some(format!("{}: {error}", answerer.name())),
                    ),
                }
            }
        };
        self.log.dialogue.push(DialogueTurn {
            step_index: self.log.steps,
            question: question.to_string(),
            kind: Some(answer.kind),
            answer: answer.text.clone(),
            fallback,
        });
        answer.text
    }

    /// Puts the agent at `pose_in_world` without counting a step, and renders the view there
    /// (a new frame id): for drivers that move the agent continuously, such as a simulated
    /// robot executing velocity commands. The pose must be navigable; the episode log is not
    /// touched.
    pub fn place(&mut self, pose_in_world: Pose2) -> Result<(), WorldError> {
        if !self.navigator.is_navigable(pose_in_world.position_m)
            || !pose_in_world.yaw_rad.is_finite()
        {
            return Err(WorldError::Config(format!(
                "cannot place the agent at ({:.3}, {:.3}): not navigable",
                pose_in_world.position_m.x, pose_in_world.position_m.y
            )));
        }
        self.pose = pose_in_world;
        self.renderer.render_into(self.pose, &mut self.frame);
        self.frame_id += 1;
        Ok(())
    }

    /// Asks the oracle `question` at the agent's pose, as an ASK action would (the question
    /// cap and the log included), and returns the answer.
    pub fn ask_here(&mut self, question: &str) -> String {
        self.ask(question)
    }

    /// Answers the questions of this episode with `answerer` instead of the rules oracle
    /// (the question cap, the length limit and the rules' fallback stay the world's).
    pub fn set_answerer(&mut self, answerer: Box<dyn Answerer>) {
        self.answerer = Some(answerer);
    }

    fn observation(&self, answer: Option<String>) -> Observation {
        let relative = self.episode.start_pose().relative(&self.pose);
        let odom_pose = match &self.config.habitat_start {
            Some(start) => start.odometry(relative),
            None => self.config.odometry_precision.apply(relative),
        };
        Observation {
            rgb: self.frame.rgb.clone(),
            depth_m: self.frame.depth_m.clone(),
            intrinsics: self.config.camera.intrinsics(),
            odom_pose,
            odom_from_camera: odom_pose.world_from_camera(self.config.camera.sensor_height_m),
            answer,
            step_index: self.log.steps,
            frame_id: self.frame_id,
        }
    }

    /// Geodesic distance from the agent to the goal's nearest view point, metres (`inf` when
    /// unreachable).
    pub fn distance_to_goal_m(&self) -> f64 {
        self.goal_field
            .distance_m(self.pose.position_m)
            .unwrap_or(f64::INFINITY)
    }

    /// Pixels of the goal object in the current frame.
    pub fn target_visible_pixels(&self) -> usize {
        let target = self.episode.target_object_id;
        self.frame
            .instance_ids
            .as_raw()
            .iter()
            .filter(|&&id| id == target)
            .count()
    }

    /// The shortest path from the agent to the view point nearest the goal's centre.
    pub fn path_to_goal_m(&self) -> Vec<DVec2> {
        self.route_field
            .path_m(self.pose.position_m)
            .unwrap_or_default()
    }

    /// The next action of a ground-truth shortest-path follower (like Habitat's
    /// `ShortestPathFollower`): turn towards the next vertex of [`Self::path_to_goal_m`] when
    /// the heading is off by more than half a turn, else move forward. `None` once within
    /// `goal_radius_m` of the goal's view points or when no path exists. For scripted tours,
    /// exports and tests; never for agents.
    pub fn shortest_path_action(&self, goal_radius_m: f64) -> Option<Action> {
        if self.distance_to_goal_m() <= goal_radius_m {
            return None;
        }
        let pose = self.pose;
        let path = self.path_to_goal_m();
        let next = path
            .iter()
            .skip(1)
            .find(|p| p.distance(pose.position_m) > 0.05)?;
        let error = wrap_angle_rad((*next - pose.position_m).to_angle() - pose.yaw_rad);
        let half_turn = self.config.navigation.turn_angle_deg.to_radians() / 2.0;
        Some(if error > half_turn {
            Action::TurnLeft
        } else if error < -half_turn {
            Action::TurnRight
        } else {
            Action::Forward
        })
    }

    /// Whether the episode has ended.
    pub fn is_done(&self) -> bool {
        self.done
    }

    /// The episode being run.
    pub fn episode(&self) -> &Episode {
        &self.episode
    }

    /// The house (ground truth: for the evaluation, the oracle and built-in perception only).
    pub fn house(&self) -> &Arc<House> {
        &self.house
    }

    /// The current frame with its instance ids (ground truth, as above).
    pub fn frame(&self) -> &Frame {
        &self.frame
    }

    /// Id of the current frame (the one in the last observation).
    pub fn frame_id(&self) -> u64 {
        self.frame_id
    }

    /// The agent's base pose in the world frame.
    pub fn pose_in_world(&self) -> Pose2 {
        self.pose
    }

    /// The navigator (for pictures and evaluation).
    pub fn navigator(&self) -> &Navigator {
        &self.navigator
    }

    /// What happened so far.
    pub fn log(&self) -> &EpisodeLog {
        &self.log
    }
}

/// The field route answers follow: to the view point nearest the object centre among those
/// reachable from the start (a view point in a pocket cut off by furniture would leave every
/// route answer without a path).
fn route_field(
    house: &House,
    episode: &Episode,
    view_points: &[DVec2],
    navigator: &Navigator,
    start: Pose2,
) -> Result<GeodesicField, WorldError> {
    let centre = house
        .object(episode.target())
        .map(|o| o.centre_m().truncate())
        .unwrap_or(DVec2::ZERO);
    let mut by_distance: Vec<DVec2> = view_points.to_vec();
    by_distance.sort_by(|a, b| a.distance(centre).total_cmp(&b.distance(centre)));
    let mut first = None;
    for vp in by_distance {
        let field = GeodesicField::from_sources(navigator.grid(), &[vp])?;
        if field.distance_m(start.position_m).is_some() {
            return Ok(field);
        }
        first.get_or_insert(field);
    }
    match first {
        Some(field) => Ok(field),
        None => Ok(GeodesicField::from_sources(navigator.grid(), &[centre])?),
    }
}

/// The oracle's seed for an episode: a hash of the house seed and the episode id, so answers
/// are reproducible per episode.
/// The seed of an answerer's random choices for question `question_index` of `episode`.
fn question_choice_seed(episode: &Episode, question_index: u32) -> u64 {
    (episode_seed(episode) ^ u64::from(question_index).wrapping_mul(0x9e37_79b9_7f4a_7c15))
        .wrapping_mul(0x0100_0000_01b3)
}

fn episode_seed(episode: &Episode) -> u64 {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325 ^ episode.house_seed;
    for b in episode.episode_id.bytes() {
        hash ^= u64::from(b);
        hash = hash.wrapping_mul(0x0100_0000_01b3);
    }
    hash
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::episode::{generate_episodes, EpisodeGeneratorConfig};

    fn first_episode() -> Episode {
        let config = EpisodeGeneratorConfig {
            episodes_per_house: 1,
            ..Default::default()
        };
        generate_episodes(1, 21, &config).unwrap().remove(0)
    }

    #[test]
    fn start_observation_is_the_odometry_origin() {
        let episode = first_episode();
        let mut world = EpisodeWorld::new(&episode, &WorldConfig::default()).unwrap();
        let obs = world.reset();
        assert!(obs.odom_pose.position_m.length() < 1e-12);
        assert!(obs.odom_pose.yaw_rad.abs() < 1e-12);
        assert_eq!(obs.rgb.width_px(), 640);
        assert_eq!(obs.depth_m.height_px(), 480);
        assert_eq!(obs.frame_id, 0);
        assert!((world.log().start_distance_m - episode.start_distance_m).abs() < 1e-9);
    }

    #[test]
    fn questions_do_not_move_or_count_and_turns_do() {
        let episode = first_episode();
        let mut world = EpisodeWorld::new(&episode, &WorldConfig::default()).unwrap();
        world.reset();
        let before = world.pose_in_world();
        let out = world
            .step(&Action::Ask {
                question: "What colour is it?".into(),
            })
            .unwrap();
        assert!(out.observation.answer.is_some());
        assert_eq!(world.log().steps, 0);
        assert_eq!(world.pose_in_world(), before);
        assert_eq!(world.log().questions_of(QuestionKind::Information), 1);
        let out = world.step(&Action::TurnLeft).unwrap();
        assert_eq!(world.log().steps, 1);
        assert!(out.observation.answer.is_none());
        assert_eq!(out.observation.frame_id, 1);
        assert!((out.observation.odom_pose.yaw_rad - 30f64.to_radians()).abs() < 1e-9);
        assert_eq!(world.log().distance_to_goal_m.len(), 2);
    }

    #[test]
    fn a_habitat_start_gives_habitat_gps_and_compass() {
        let episode = first_episode();
        let start = HabitatStart {
            position_m: [3.7, 0.17, -8.3],
            yaw_rad: 2.1,
        };
        let config = WorldConfig {
            odometry_precision: OdometryPrecision::Float32,
            habitat_start: Some(start),
            ..WorldConfig::default()
        };
        let mut world = EpisodeWorld::new(&episode, &config).unwrap();
        assert_eq!(world.reset().odom_pose.position_m, DVec2::ZERO);
        for action in [Action::TurnLeft, Action::Forward, Action::Forward] {
            let out = world.step(&action).unwrap();
            let relative = episode.start_pose().relative(&world.pose_in_world());
            assert_eq!(out.observation.odom_pose, start.odometry(relative));
        }

        let float64 = WorldConfig {
            habitat_start: Some(start),
            ..WorldConfig::default()
        };
        let msg = float64.validate().unwrap_err().to_string();
        assert!(
            msg.contains("habitat_start") && msg.contains("float32"),
            "{msg}"
        );
    }

    #[test]
    fn stop_ends_the_episode() {
        let episode = first_episode();
        let mut world = EpisodeWorld::new(&episode, &WorldConfig::default()).unwrap();
        world.reset();
        let out = world.step(&Action::Stop).unwrap();
        assert!(out.done && world.log().called_stop);
        assert!(matches!(
            world.step(&Action::Forward),
            Err(WorldError::Finished)
        ));
    }

    #[test]
    fn an_agent_wider_than_the_doors_is_named() {
        let mut config = WorldConfig::default();
        config.navigation.agent_radius_m = 2.0;
        let msg = config.validate().unwrap_err().to_string();
        assert!(
            msg.contains("agent_radius_m") && msg.contains("door"),
            "{msg}"
        );
        WorldConfig::default().validate().unwrap();
    }

    #[test]
    fn a_too_long_question_is_refused_and_not_counted() {
        let episode = first_episode();
        let mut world = EpisodeWorld::new(&episode, &WorldConfig::default()).unwrap();
        world.reset();
        let question = "Where is it? ".repeat(MAX_QUESTION_CHARS);
        let outcome = world.step(&Action::Ask { question }).unwrap();
        let answer = outcome.observation.answer.unwrap_or_default();
        assert!(answer.contains("too long"), "{answer}");
        let turn = world.log().dialogue.last().unwrap();
        assert_eq!(turn.kind, None);
        assert!(turn.question.chars().count() <= MAX_QUESTION_CHARS + 3);
    }

    /// What a scripted answerer was told: category, question index, rules' kind, view bytes.
    type Seen = std::sync::Arc<std::sync::Mutex<Vec<(String, u32, QuestionKind, usize)>>>;

    /// An answerer that replies from a script and notes what it was told.
    struct Scripted {
        replies: Vec<Result<Reply, crate::oracle::AnswererError>>,
        seen: Seen,
    }

    impl Answerer for Scripted {
        fn name(&self) -> &str {
            "scripted"
        }
        fn answer(
            &mut self,
            briefing: &OracleBriefing,
        ) -> Result<Reply, crate::oracle::AnswererError> {
            if let Ok(mut seen) = self.seen.lock() {
                seen.push((
                    briefing.target.category.name().to_string(),
                    briefing.question_index,
                    briefing.kind_by_rules,
                    briefing.view.as_raw().len(),
                ));
            }
            if self.replies.is_empty() {
                return Err(crate::oracle::AnswererError("out of replies".into()));
            }
            self.replies.remove(0)
        }
    }

    #[test]
    fn an_answerer_answers_and_the_rules_cover_for_it() {
        let episode = first_episode();
        let config = WorldConfig {
            max_questions: Some(4),
            ..Default::default()
        };
        let mut world = EpisodeWorld::new(&episode, &config).unwrap();
        let seen = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
        world.set_answerer(Box::new(Scripted {
            replies: vec![
                Ok(Reply::Text {
                    kind: QuestionKind::Information,
                    text: "Mostly a pale grey.".into(),
                }),
                Ok(Reply::ByRules(QuestionKind::Route)),
                Err(crate::oracle::AnswererError("server down".into())),
                Ok(Reply::Text {
                    kind: QuestionKind::Information,
                    text: "  ".into(),
                }),
            ],
            seen: seen.clone(),
        }));
        world.reset();
        let mut answers = Vec::new();
        for question in [
            "What colour is it?",
            "Tell me about it, please.",
            "Is this the one?",
            "What is near it?",
            "Where now?",
        ] {
            let outcome = world
                .step(&Action::Ask {
                    question: question.into(),
                })
                .unwrap();
            answers.push(outcome.observation.answer.unwrap_or_default());
        }
        let dialogue = &world.log().dialogue;
        assert_eq!(answers[0], "Mostly a pale grey.");
        assert_eq!(dialogue[0].fallback, None);
        // Classified as a route question by the answerer, worded by the rules.
        assert_eq!(dialogue[1].kind, Some(QuestionKind::Route));
        assert_eq!(dialogue[1].fallback, None);
        assert_ne!(answers[1], "");
        // A failure and an empty answer fall back to the rules, with the reason noted.
        assert_eq!(dialogue[2].kind, Some(QuestionKind::Disambiguation));
        assert_eq!(
            dialogue[2].fallback.as_deref(),
            Some("scripted: server down")
        );
        assert!(answers[2].starts_with("Yes") || answers[2].starts_with("No"));
        assert_eq!(
            dialogue[3].fallback.as_deref(),
            Some("scripted: an empty answer")
        );
        // The cap stays the world's: the fifth question is refused without a call.
        assert!(answers[4].contains("limit"), "{}", answers[4]);
        let seen = seen.lock().unwrap();
        assert_eq!(seen.len(), 4);
        let target = world.house().object(episode.target()).unwrap();
        assert!(seen
            .iter()
            .all(|s| s.0 == target.annotation.category.name() && s.3 == 640 * 480 * 3));
        assert_eq!(
            seen.iter().map(|s| s.1).collect::<Vec<_>>(),
            vec![0, 1, 2, 3]
        );
        assert_eq!(seen[2].2, QuestionKind::Disambiguation);
    }

    #[test]
    fn step_limit_and_question_cap() {
        let episode = first_episode();
        let config = WorldConfig {
            max_steps: 3,
            max_questions: Some(1),
            ..Default::default()
        };
        let mut world = EpisodeWorld::new(&episode, &config).unwrap();
        world.reset();
        world
            .step(&Action::Ask {
                question: "Where is it?".into(),
            })
            .unwrap();
        let refused = world
            .step(&Action::Ask {
                question: "Which way?".into(),
            })
            .unwrap();
        assert!(refused.observation.answer.unwrap().contains("limit"));
        assert_eq!(
            world
                .log()
                .dialogue
                .iter()
                .filter(|t| t.kind.is_some())
                .count(),
            1
        );
        world.step(&Action::Forward).unwrap();
        world.step(&Action::TurnRight).unwrap();
        let last = world.step(&Action::Forward).unwrap();
        assert!(last.done && !world.log().called_stop);
    }

    #[test]
    fn route_answers_have_a_path_from_every_start() {
        // Episode h0000-e02 of `sain run`'s default set has its view point nearest the
        // picture in a pocket no start reaches; the route field must skip it.
        let episodes = generate_episodes(20, 0, &EpisodeGeneratorConfig::default()).unwrap();
        for episode in &episodes {
            let world = EpisodeWorld::new(episode, &WorldConfig::default()).unwrap();
            assert!(
                !world.path_to_goal_m().is_empty(),
                "{}: no route path from the start",
                episode.episode_id
            );
        }
    }

    #[test]
    fn walking_the_shortest_path_reaches_the_goal() {
        // Follow the world's own shortest path with ideal turns: the distance must fall to
        // within the success radius, proving that the path, geodesics and motion agree.
        let episode = first_episode();
        let mut world = EpisodeWorld::new(&episode, &WorldConfig::default()).unwrap();
        world.reset();
        for _ in 0..400 {
            let Some(action) = world.shortest_path_action(0.2) else {
                break;
            };
            world.step(&action).unwrap();
        }
        assert!(
            world.distance_to_goal_m() < 0.6,
            "ended {} m away",
            world.distance_to_goal_m()
        );
    }

    #[test]
    fn an_inconsistent_episode_is_refused_with_the_field() {
        let mut episode = first_episode();
        episode.start_position_m = [-50.0, -50.0];
        let err = EpisodeWorld::new(&episode, &WorldConfig::default())
            .err()
            .unwrap();
        assert!(err.to_string().contains("start_position_m"), "{err}");
        let mut episode = first_episode();
        episode.target_object_id = 9999;
        let err = EpisodeWorld::new(&episode, &WorldConfig::default())
            .err()
            .unwrap();
        assert!(err.to_string().contains("target_object_id"), "{err}");
    }
}
