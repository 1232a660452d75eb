//! `sain_nav.Agent`: the SAIN agent (or a baseline) as a step API over numpy arrays.

use std::sync::{Arc, Mutex};

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use sain_core::agent::{variant_config, AgentConfig, SainAgent, VARIANTS};
use sain_models::CostMeter;
use sain_perception_sim::SimPerception;
use sain_types::{Action, CameraConfig, Observation};

use crate::arrays;
use crate::config::{layered, settings_json, take_table};
use crate::error::SainError;
use crate::models::{build_models, PythonModels};
use crate::python_models::FrameSlot;

/// The agent and what it counts between steps.
struct AgentState {
    agent: SainAgent,
    reset: bool,
    last_frame_id: Option<u64>,
    counted_steps: u32,
}

/// The SAIN agent (or a baseline) over numpy observations.
#[pyclass(name = "Agent", module = "sain_nav._native")]
pub struct PyAgent {
    state: Mutex<AgentState>,
    frames: Arc<FrameSlot>,
    meter: Arc<CostMeter>,
    variant: String,
    camera: CameraConfig,
}

/// Everything needed to build an agent.
pub struct AgentSpec<'py> {
    /// Variant name.
    pub variant: String,
    /// Overrides (agent keys plus an optional `models` table).
    pub config: Option<Bound<'py, PyAny>>,
    /// Python objects serving the model traits.
    pub python: PythonModels,
    /// The built-in world's perception, when the agent runs in an [`crate::world::PyEnv`].
    pub sim: Option<Arc<SimPerception>>,
    /// The camera of the observations (defaults of intrinsics and sensor height).
    pub camera: CameraConfig,
    /// A cap on all questions imposed by the world (the public evaluator's 5).
    pub question_cap: Option<u32>,
}

impl PyAgent {
    /// Builds an agent from `spec`.
    pub fn build(spec: AgentSpec<'_>) -> PyResult<Self> {
        let defaults =
            variant_config(&spec.variant).map_err(|e| PyValueError::new_err(e.to_string()))?;
        let mut overrides = settings_json("config", spec.config.as_ref())?;
        let models_section = take_table(&mut overrides, "models");
        let mut config: AgentConfig = layered("config", &defaults, overrides)?;
        if let Some(cap) = spec.question_cap {
            let total = &mut config.dialogue.budget.total;
            *total = Some(total.map_or(cap, |t| t.min(cap)));
        }
        config
            .validate()
            .map_err(|e| PyValueError::new_err(format!("config: {e}")))?;
        let frames = Arc::new(FrameSlot::default());
        let meter = Arc::new(CostMeter::new());
        let models = build_models(models_section, spec.python, spec.sim, &frames, &meter)?;
        let agent =
            SainAgent::new(config, models).map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(Self {
            state: Mutex::new(AgentState {
                agent,
                reset: false,
                last_frame_id: None,
                counted_steps: 0,
            }),
            frames,
            meter,
            variant: spec.variant,
            camera: spec.camera,
        })
    }

    fn locked(&self) -> PyResult<std::sync::MutexGuard<'_, AgentState>> {
        self.state.try_lock().map_err(|_| {
            PyRuntimeError::new_err(
                "the agent is busy in another thread (one agent serves one episode at a time)",
            )
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn step_impl<'py>(
        &self,
        py: Python<'py>,
        rgb: &Bound<'py, PyAny>,
        depth_m: &Bound<'py, PyAny>,
        odom_from_camera: Option<&Bound<'py, PyAny>>,
        intrinsics: Option<&Bound<'py, PyAny>>,
        answer: Option<String>,
        odom_pose: Option<&Bound<'py, PyAny>>,
        frame_id: Option<u64>,
        step_index: Option<u32>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let rgb_image = arrays::rgb_image("rgb", rgb)?;
        let depth = arrays::depth_image("depth_m", depth_m)?;
        let (w, h) = (rgb_image.width_px(), rgb_image.height_px());
        if (depth.width_px(), depth.height_px()) != (w, h) {
            return Err(PyValueError::new_err(format!(
                "depth_m is {}x{} pixels but rgb is {w}x{h}",
                depth.width_px(),
                depth.height_px()
            )));
        }
        let intrinsics = match intrinsics.filter(|k| !k.is_none()) {
            Some(k) => arrays::intrinsics(k, w, h)?,
            None => {
                let k = self.camera.intrinsics();
                if (k.width_px, k.height_px) != (w, h) {
                    return Err(PyValueError::new_err(format!(
                        "no intrinsics given and the images ({w}x{h}) are not the default camera's {}x{}",
                        k.width_px, k.height_px
                    )));
                }
                k
            }
        };
        let given_camera = odom_from_camera
            .filter(|t| !t.is_none())
            .map(|t| arrays::affine("odom_from_camera", t))
            .transpose()?;
        let given_pose = odom_pose
            .filter(|p| !p.is_none())
            .map(|p| arrays::pose("odom_pose", p))
            .transpose()?;
        let (odom_pose, odom_from_camera) =
            match (given_pose, given_camera) {
                (Some(p), Some(t)) => (p, t),
                (Some(p), None) => (p, p.world_from_camera(self.camera.sensor_height_m)),
                (None, Some(t)) => (arrays::pose_from_camera(&t), t),
                (None, None) => return Err(PyValueError::new_err(
                    "give odom_from_camera (a 4x4 camera pose) or odom_pose (x_m, y_m, yaw_rad)",
                )),
            };
        let mut state = self.locked()?;
        if !state.reset {
            return Err(SainError::new_err("step called before reset(instruction)"));
        }
        let frame_id = match frame_id {
            Some(id) => id,
            None => match (state.last_frame_id, &answer) {
                (Some(last), Some(_)) => last,
                (Some(last), None) => last + 1,
                (None, _) => 0,
            },
        };
        state.last_frame_id = Some(frame_id);
        self.frames.store(frame_id, rgb.clone().unbind());
        let observation = Observation {
            rgb: rgb_image,
            depth_m: depth,
            intrinsics,
            odom_pose,
            odom_from_camera,
            answer,
            step_index: step_index.unwrap_or(state.counted_steps),
            frame_id,
        };
        let agent = &mut state.agent;
        let (step, agent_step_ms) = py.detach(|| {
            let started = std::time::Instant::now();
            let step = agent.step(&observation);
            (step, started.elapsed().as_secs_f64() * 1e3)
        });
        let step = step.map_err(|e| SainError::new_err(format!("agent: {e}")))?;
        if step.action.is_counted_step() {
            state.counted_steps += 1;
        }
        drop(state);
        let out = PyDict::new(py);
        let (name, question) = action_parts(&step.action);
        out.set_item("action", name)?;
        out.set_item("question", question)?;
        out.set_item("trace", pythonize::pythonize(py, &step.trace)?)?;
        out.set_item("agent_step_ms", agent_step_ms)?;
        Ok(out)
    }
}

/// The action's name and, for a question, its text.
pub fn action_parts(action: &Action) -> (&'static str, Option<&str>) {
    match action {
        Action::Stop => ("stop", None),
        Action::Forward => ("forward", None),
        Action::TurnLeft => ("turn_left", None),
        Action::TurnRight => ("turn_right", None),
        Action::Ask { question } => ("ask", Some(question.as_str())),
    }
}

#[pymethods]
impl PyAgent {
    /// A SAIN agent of the preset `variant`, with `config` laid over it; `max_questions` caps
    /// all questions together (the public evaluator's 5).
    #[new]
    #[pyo3(signature = (variant = "sain-d", config = None, *, perception = None, vlm = None, language = None, camera = None, max_questions = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        variant: &str,
        config: Option<Bound<'_, PyAny>>,
        perception: Option<Py<PyAny>>,
        vlm: Option<Py<PyAny>>,
        language: Option<Py<PyAny>>,
        camera: Option<Bound<'_, PyAny>>,
        max_questions: Option<u32>,
    ) -> PyResult<Self> {
        let camera = match camera {
            Some(c) => layered(
                "camera",
                &CameraConfig::default(),
                settings_json("camera", Some(&c))?,
            )?,
            None => CameraConfig::default(),
        };
        Self::build(AgentSpec {
            variant: variant.to_string(),
            config,
            python: PythonModels {
                perception,
                vlm,
                language,
            },
            sim: None,
            camera,
            question_cap: max_questions,
        })
    }

    /// Starts an episode with `instruction` ("Search for the chair.").
    fn reset(&self, instruction: &Bound<'_, PyString>) -> PyResult<()> {
        let instruction = instruction.to_string();
        let mut state = self.locked()?;
        state
            .agent
            .reset(&instruction)
            .map_err(|e| SainError::new_err(format!("agent: {e}")))?;
        state.reset = true;
        state.last_frame_id = None;
        state.counted_steps = 0;
        self.frames.clear();
        Ok(())
    }

    /// One step: returns `{"action", "question", "trace", "agent_step_ms"}` (the last: wall
    /// time of the native step inside this call, milliseconds).
    #[pyo3(signature = (rgb, depth_m, odom_from_camera = None, intrinsics = None, answer = None, *, odom_pose = None, frame_id = None, step_index = None))]
    #[allow(clippy::too_many_arguments)]
    fn step<'py>(
        &self,
        py: Python<'py>,
        rgb: &Bound<'py, PyAny>,
        depth_m: &Bound<'py, PyAny>,
        odom_from_camera: Option<&Bound<'py, PyAny>>,
        intrinsics: Option<&Bound<'py, PyAny>>,
        answer: Option<String>,
        odom_pose: Option<&Bound<'py, PyAny>>,
        frame_id: Option<u64>,
        step_index: Option<u32>,
    ) -> PyResult<Bound<'py, PyDict>> {
        self.step_impl(
            py,
            rgb,
            depth_m,
            odom_from_camera,
            intrinsics,
            answer,
            odom_pose,
            frame_id,
            step_index,
        )
    }

    /// One step on an observation dict of `Env` (`rgb`, `depth_m`, `odom_from_camera`,
    /// `odom_pose`, `intrinsics`, `answer`, `frame_id`, `step_index`).
    fn act<'py>(
        &self,
        py: Python<'py>,
        observation: &Bound<'py, PyDict>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let get = |key: &str| -> PyResult<Option<Bound<'py, PyAny>>> {
            Ok(observation.get_item(key)?.filter(|v| !v.is_none()))
        };
        let required = |key: &str| -> PyResult<Bound<'py, PyAny>> {
            get(key)?.ok_or_else(|| PyValueError::new_err(format!("observation: missing `{key}`")))
        };
        let answer: Option<String> = get("answer")?.map(|a| a.extract()).transpose()?;
        let frame_id: Option<u64> = get("frame_id")?.map(|a| a.extract()).transpose()?;
        let step_index: Option<u32> = get("step_index")?.map(|a| a.extract()).transpose()?;
        self.step_impl(
            py,
            &required("rgb")?,
            &required("depth_m")?,
            get("odom_from_camera")?.as_ref(),
            get("intrinsics")?.as_ref(),
            answer,
            get("odom_pose")?.as_ref(),
            frame_id,
            step_index,
        )
    }

    /// The preset name.
    #[getter]
    fn variant(&self) -> &str {
        &self.variant
    }

    /// Model calls made so far (all episodes of this agent).
    #[getter]
    fn model_calls(&self) -> u64 {
        self.meter.snapshot().total().calls
    }

    /// The effective settings as a dict.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let state = self.locked()?;
        Ok(pythonize::pythonize(py, state.agent.config())?)
    }

    /// The questions of the episode so far: kind, step, position, question, answer.
    #[getter]
    fn questions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let state = self.locked()?;
        Ok(pythonize::pythonize(py, state.agent.questions())?)
    }

    /// The target facts gathered so far (`None` before reset).
    #[getter]
    fn facts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let state = self.locked()?;
        Ok(pythonize::pythonize(py, &state.agent.facts())?)
    }

    fn __repr__(&self) -> String {
        format!("Agent(variant={:?})", self.variant)
    }
}

/// The preset names, in the order of the paper's tables.
#[pyfunction]
pub fn variants() -> Vec<&'static str> {
    VARIANTS.iter().map(|p| p.name).collect()
}
