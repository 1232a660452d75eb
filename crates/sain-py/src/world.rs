//! The built-in world from Python: episodes, the environment with its oracle, and metrics.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use sain_eval::report::metrics::SuccessConfig;
use sain_eval::report::timeline::EpisodeTimeline;
use sain_eval::run::agent_run::{builtin_models, run_variant, run_variant_watched, RunOptions};
use sain_eval::run::eval_set::EvalSet;
use sain_eval::run::outcome::score_log;
use sain_perception_sim::{FrameTruth, SimPerception, SimPerceptionConfig};
use sain_sim::episode::{
    generate_episodes, read_episodes, write_episodes, Episode, EpisodeGeneratorConfig,
};
use sain_sim::world::{EpisodeWorld, WorldConfig};
use sain_types::{Action, Observation};

use crate::agent::{action_parts, AgentSpec, PyAgent};
use crate::arrays;
use crate::config::{layered, settings_json};
use crate::error::SainError;
use crate::models::PythonModels;

/// One episode of the built-in benchmark.
#[pyclass(name = "Episode", module = "sain_nav._native", frozen)]
#[derive(Clone)]
pub struct PyEpisode {
    /// The episode.
    pub episode: Episode,
}

#[pymethods]
impl PyEpisode {
    /// The episode's id (`h003-e07`).
    #[getter]
    fn episode_id(&self) -> &str {
        &self.episode.episode_id
    }

    /// The instruction ("Search for the chair.").
    #[getter]
    fn instruction(&self) -> &str {
        &self.episode.instruction
    }

    /// Seed of the episode's house.
    #[getter]
    fn house_seed(&self) -> u64 {
        self.episode.house_seed
    }

    /// Target category name.
    #[getter]
    fn target_category(&self) -> &'static str {
        self.episode.target_category.name()
    }

    /// Geodesic start distance to the nearest view point, metres.
    #[getter]
    fn start_distance_m(&self) -> f64 {
        self.episode.start_distance_m
    }

    /// The episode as a dict (its JSON Lines form).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(pythonize::pythonize(py, &self.episode)?)
    }

    /// An episode from its dict form.
    #[staticmethod]
    fn from_dict(value: &Bound<'_, PyAny>) -> PyResult<Self> {
        let episode = pythonize::depythonize(value)
            .map_err(|e| PyValueError::new_err(format!("episode: {e}")))?;
        Ok(Self { episode })
    }

    fn __repr__(&self) -> String {
        format!(
            "Episode({:?}, {:?}, {:.1} m)",
            self.episode.episode_id, self.episode.instruction, self.episode.start_distance_m
        )
    }
}

fn episodes_list(episodes: Vec<Episode>) -> Vec<PyEpisode> {
    episodes
        .into_iter()
        .map(|episode| PyEpisode { episode })
        .collect()
}

/// `count` seeded episodes (`config`: the keys of `[episodes]`, e.g. `episodes_per_house`,
/// `min_start_distance_m`).
#[pyfunction]
#[pyo3(signature = (count, seed = 0, config = None))]
pub fn generate(
    py: Python<'_>,
    count: usize,
    seed: u64,
    config: Option<Bound<'_, PyAny>>,
) -> PyResult<Vec<PyEpisode>> {
    let config: EpisodeGeneratorConfig = layered(
        "config",
        &EpisodeGeneratorConfig::default(),
        settings_json("config", config.as_ref())?,
    )?;
    let episodes = py
        .detach(|| generate_episodes(count, seed, &config))
        .map_err(|e| SainError::new_err(e.to_string()))?;
    Ok(episodes_list(episodes))
}

/// A built-in episode set: `"ci"` (20 episodes) or `"main"` (500).
#[pyfunction]
pub fn eval_set(py: Python<'_>, name: &str) -> PyResult<Vec<PyEpisode>> {
    let set: EvalSet = name
        .parse()
        .map_err(|e: sain_eval::run::eval_set::UnknownEvalSet| {
            PyValueError::new_err(e.to_string())
        })?;
    let episodes = py
        .detach(|| set.episodes())
        .map_err(|e| SainError::new_err(e.to_string()))?;
    Ok(episodes_list(episodes))
}

/// Episodes from a JSON Lines file (`.gz` is decompressed).
#[pyfunction]
pub fn load(path: PathBuf) -> PyResult<Vec<PyEpisode>> {
    Ok(episodes_list(
        read_episodes(&path).map_err(|e| SainError::new_err(e.to_string()))?,
    ))
}

/// Writes episodes as JSON Lines (`.gz` compresses).
#[pyfunction]
pub fn save(path: PathBuf, episodes: Vec<PyRef<'_, PyEpisode>>) -> PyResult<()> {
    let episodes: Vec<Episode> = episodes.iter().map(|e| e.episode.clone()).collect();
    write_episodes(&path, &episodes).map_err(|e| SainError::new_err(e.to_string()))
}

/// The world settings from `config` (the keys of `[world]`; a TOML file may hold them under
/// `[world]` as `sain`'s configuration file does).
pub fn world_config(config: Option<&Bound<'_, PyAny>>) -> PyResult<WorldConfig> {
    let mut value = settings_json("config", config)?;
    if let Some(world) = value.get("world").cloned() {
        value = world;
    }
    let config: WorldConfig = layered("config", &WorldConfig::default(), value)?;
    config
        .validate()
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(config)
}

/// A running episode and the built-in perceptions of the agents attached to it.
struct EnvState {
    world: EpisodeWorld,
    perceptions: Vec<Arc<SimPerception>>,
}

impl EnvState {
    fn publish(&self) {
        for p in &self.perceptions {
            p.publish(FrameTruth::new(
                self.world.frame_id(),
                self.world.frame(),
                self.world.pose_in_world(),
            ));
        }
    }
}

/// The built-in world running one episode: observations, actions, questions to the oracle.
#[pyclass(name = "Env", module = "sain_nav._native")]
pub struct PyEnv {
    state: Mutex<EnvState>,
    episode: Episode,
    config: WorldConfig,
}

impl PyEnv {
    fn locked(&self) -> PyResult<std::sync::MutexGuard<'_, EnvState>> {
        self.state
            .try_lock()
            .map_err(|_| SainError::new_err("the environment is busy in another thread"))
    }

    /// The episode's log, for records.
    pub fn episode_log(&self) -> PyResult<sain_sim::world::EpisodeLog> {
        Ok(self.locked()?.world.log().clone())
    }

    /// The episode.
    pub fn episode_ref(&self) -> &Episode {
        &self.episode
    }

    /// The world settings.
    pub fn world_config(&self) -> &WorldConfig {
        &self.config
    }
}

/// An observation as a dict of numpy arrays.
pub fn observation_dict<'py>(
    py: Python<'py>,
    obs: &Observation,
    done: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("rgb", arrays::rgb_array(py, &obs.rgb)?)?;
    out.set_item("depth_m", arrays::depth_array(py, &obs.depth_m)?)?;
    out.set_item(
        "odom_from_camera",
        arrays::affine_array(py, &obs.odom_from_camera)?,
    )?;
    out.set_item(
        "odom_pose",
        (
            obs.odom_pose.position_m.x,
            obs.odom_pose.position_m.y,
            obs.odom_pose.yaw_rad,
        ),
    )?;
    out.set_item("intrinsics", pythonize::pythonize(py, &obs.intrinsics)?)?;
    out.set_item("answer", obs.answer.as_deref())?;
    out.set_item("step_index", obs.step_index)?;
    out.set_item("frame_id", obs.frame_id)?;
    out.set_item("done", done)?;
    Ok(out)
}

/// An action from Python: a name (`"forward"`, `"turn_left"`/`"left"`, `"turn_right"`/`"right"`,
/// `"stop"`), an IIGN action id (0 stop, 1 forward, 2 left, 3 right), or a dict with `action`
/// (and `question` for `"ask"`), such as the result of `Agent.step`.
pub fn parse_action(value: &Bound<'_, PyAny>) -> PyResult<Action> {
    if let Ok(dict) = value.cast::<PyDict>() {
        let name: String = dict
            .get_item("action")?
            .ok_or_else(|| PyValueError::new_err("action: a dict needs an `action` key"))?
            .extract()?;
        if name == "ask" {
            let question: String = dict
                .get_item("question")?
                .filter(|q| !q.is_none())
                .ok_or_else(|| PyValueError::new_err("action: \"ask\" needs a `question`"))?
                .extract()?;
            return Ok(Action::Ask { question });
        }
        return named_action(&name);
    }
    if let Ok(id) = value.extract::<i64>() {
        return match id {
            0 => Ok(Action::Stop),
            1 => Ok(Action::Forward),
            2 => Ok(Action::TurnLeft),
            3 => Ok(Action::TurnRight),
            other => Err(PyValueError::new_err(format!(
                "action: unknown action id {other}; 0 stop, 1 forward, 2 left, 3 right (ask with Env.ask)"
            ))),
        };
    }
    let name: String = value
        .extract()
        .map_err(|_| PyValueError::new_err("action: expected a name, an action id or a dict"))?;
    named_action(&name)
}

fn named_action(name: &str) -> PyResult<Action> {
    match name {
        "stop" => Ok(Action::Stop),
        "forward" => Ok(Action::Forward),
        "turn_left" | "left" => Ok(Action::TurnLeft),
        "turn_right" | "right" => Ok(Action::TurnRight),
        other => Err(PyValueError::new_err(format!(
            "action: unknown action {other:?}; expected stop, forward, turn_left, turn_right or ask"
        ))),
    }
}

#[pymethods]
impl PyEnv {
    /// The built-in world on `episode`, with `config` (the keys of `[world]`) over the defaults.
    #[new]
    #[pyo3(signature = (episode, config = None))]
    fn new(
        py: Python<'_>,
        episode: PyRef<'_, PyEpisode>,
        config: Option<Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let config = world_config(config.as_ref())?;
        let episode = episode.episode.clone();
        let world = py
            .detach(|| EpisodeWorld::new(&episode, &config))
            .map_err(|e| SainError::new_err(e.to_string()))?;
        Ok(Self {
            state: Mutex::new(EnvState {
                world,
                perceptions: Vec::new(),
            }),
            episode,
            config,
        })
    }

    /// The current observation (the start view before the first action).
    fn reset<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let mut state = self.locked()?;
        let done = state.world.is_done();
        let obs = state.world.reset();
        observation_dict(py, &obs, done)
    }

    /// Applies an action (see the module docs for the forms) and returns the next observation
    /// (with `done`); a question's answer is in its `answer`.
    fn step<'py>(
        &self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let action = parse_action(action)?;
        let mut state = self.locked()?;
        let state = &mut *state;
        let outcome = py.detach(|| {
            let before = state.world.frame_id();
            let outcome = state.world.step(&action);
            if outcome.is_ok() && state.world.frame_id() != before {
                state.publish();
            }
            outcome
        });
        let outcome = outcome.map_err(|e| SainError::new_err(e.to_string()))?;
        observation_dict(py, &outcome.observation, outcome.done)
    }

    /// Asks the oracle `question`; returns its answer (not a counted step).
    fn ask(&self, py: Python<'_>, question: String) -> PyResult<String> {
        let mut state = self.locked()?;
        let world = &mut state.world;
        let outcome = py
            .detach(|| world.step(&Action::Ask { question }))
            .map_err(|e| SainError::new_err(e.to_string()))?;
        Ok(outcome.observation.answer.unwrap_or_default())
    }

    /// An agent of the preset `variant` that uses the built-in perception of this world for
    /// every model trait not given as a Python object; a question cap of the world becomes the
    /// agent's cap. Exactly what `sain run` and `sain eval` run.
    #[pyo3(signature = (variant = "sain-d", config = None, *, perception = None, vlm = None, language = None))]
    fn agent(
        &self,
        py: Python<'_>,
        variant: &str,
        config: Option<Bound<'_, PyAny>>,
        perception: Option<Py<PyAny>>,
        vlm: Option<Py<PyAny>>,
        language: Option<Py<PyAny>>,
    ) -> PyResult<PyAgent> {
        let mut state = self.locked()?;
        let built = builtin_models(
            &state.world,
            self.config.camera,
            &self.episode,
            &SimPerceptionConfig::default(),
        )
        .map_err(|e| SainError::new_err(e.to_string()))?;
        let sim = built.perception;
        sim.publish(FrameTruth::new(
            state.world.frame_id(),
            state.world.frame(),
            state.world.pose_in_world(),
        ));
        state.perceptions.push(Arc::clone(&sim));
        drop(state);
        let _ = py;
        PyAgent::build(AgentSpec {
            variant: variant.to_string(),
            config,
            python: PythonModels {
                perception,
                vlm,
                language,
            },
            sim: Some(sim),
            camera: self.config.camera,
            question_cap: self.config.max_questions,
        })
    }

    /// Whether the episode has ended (STOP or the step limit).
    #[getter]
    fn done(&self) -> PyResult<bool> {
        Ok(self.locked()?.world.is_done())
    }

    /// The episode.
    #[getter(episode)]
    fn episode_py(&self) -> PyEpisode {
        PyEpisode {
            episode: self.episode.clone(),
        }
    }

    /// The instruction.
    #[getter]
    fn instruction(&self) -> &str {
        &self.episode.instruction
    }

    /// Counted steps so far.
    #[getter]
    fn steps(&self) -> PyResult<u32> {
        Ok(self.locked()?.world.log().steps)
    }

    /// The world settings as a dict.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(pythonize::pythonize(py, &self.config)?)
    }

    /// Ground truth, for analysis only: geodesic distance to the goal's nearest view point, m.
    fn distance_to_goal_m(&self) -> PyResult<f64> {
        Ok(self.locked()?.world.distance_to_goal_m())
    }

    /// Ground truth, for analysis only: the next action of the shortest path to the goal
    /// (`None` when there is none), as a name.
    #[pyo3(signature = (goal_radius_m = 0.2))]
    fn expert_action(&self, goal_radius_m: f64) -> PyResult<Option<&'static str>> {
        Ok(self
            .locked()?
            .world
            .shortest_path_action(goal_radius_m)
            .map(|a| action_parts(&a).0))
    }

    /// The episode's log: distances, path length, steps, STOP, dialogue, trajectory.
    #[pyo3(name = "log")]
    fn log_py<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(pythonize::pythonize(py, self.locked()?.world.log())?)
    }

    /// The episode's metrics so far: success, spl, oracle_success, ne_m, steps, questions by
    /// kind, failure, and start distance, path length and collisions.
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let state = self.locked()?;
        let scored = score_log(
            &self.episode.episode_id,
            state.world.log(),
            &SuccessConfig::default(),
        )
        .map_err(|e| SainError::new_err(e.to_string()))?;
        Ok(pythonize::pythonize(py, &scored)?)
    }

    fn __repr__(&self) -> String {
        format!("Env({:?})", self.episode.episode_id)
    }
}

/// Runs `episode` natively (no Python in the loop) with the preset `variant`, as `sain run`
/// does: returns `{"log", "metrics", "model_calls", "actions"}`. With `timeline`, also
/// writes the step timeline to that folder (see `sain_nav.timeline`).
#[pyfunction]
#[pyo3(signature = (episode, variant = "sain-d", config = None, *, timeline = None))]
pub fn run_native<'py>(
    py: Python<'py>,
    episode: PyRef<'_, PyEpisode>,
    variant: &str,
    config: Option<Bound<'py, PyAny>>,
    timeline: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let config = world_config(config.as_ref())?;
    let episode = episode.episode.clone();
    let options = RunOptions {
        keep_traces: true,
        ..RunOptions::default()
    };
    let run = py
        .detach(|| -> Result<_, String> {
            let Some(dir) = &timeline else {
                return run_variant(&episode, variant, &config, &options)
                    .map_err(|e| e.to_string());
            };
            let title = format!("{variant} {}", episode.episode_id);
            let mut writer = EpisodeTimeline::create(dir, &title).map_err(|e| e.to_string())?;
            let mut failed = None;
            let run = run_variant_watched(&episode, variant, &config, &options, &mut |step| {
                if failed.is_none() {
                    failed = writer.add_step(step).err();
                }
            })
            .map_err(|e| e.to_string())?;
            if let Some(e) = failed {
                return Err(format!("writing the timeline: {e}"));
            }
            writer
                .finish()
                .map_err(|e| format!("writing the timeline: {e}"))?;
            Ok(run)
        })
        .map_err(SainError::new_err)?;
    let scored = score_log(&episode.episode_id, &run.log, &SuccessConfig::default())
        .map_err(|e| SainError::new_err(e.to_string()))?;
    let out = PyDict::new(py);
    out.set_item("log", pythonize::pythonize(py, &run.log)?)?;
    out.set_item("metrics", pythonize::pythonize(py, &scored)?)?;
    out.set_item("model_calls", run.model_calls)?;
    let actions = PyList::empty(py);
    for trace in &run.traces {
        let (name, question) = action_parts(&trace.action);
        match question {
            Some(q) => actions.append((name, q))?,
            None => actions.append(name)?,
        }
    }
    out.set_item("actions", actions)?;
    Ok(out)
}
