//! Which backend serves each model trait of an agent: a Python object, the built-in world's
//! perception, the HTTP clients, or the built-in language backend; every call is counted.

use std::sync::Arc;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use sain_models::http::{HttpBackends, HttpBackendsConfig};
use sain_models::{BuiltinLanguage, CostMeter, Counted, Language, ModelSet, Perception, Vlm};
use sain_perception_sim::SimPerception;
use serde::Deserialize;
use serde_json::Value;

use crate::python_models::{
    FrameSlot, PythonLanguage, PythonPerception, PythonVlm, SharedLanguage,
};

/// A backend named in the `models` table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
enum BackendKind {
    /// The built-in perception (reads the built-in world) or the built-in language backend.
    Builtin,
    /// The HTTP clients of `models.http`.
    Http,
}

/// The `models` table of an agent's settings (the same keys as the `[models]` section of
/// `sain`'s configuration file, without the built-in perception's tuning).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct ModelsSection {
    perception: Option<BackendKind>,
    vlm: Option<BackendKind>,
    language: Option<BackendKind>,
    http: HttpBackendsConfig,
}

/// The Python objects passed for the traits, if any.
pub struct PythonModels {
    /// Serves detection, segmentation and the image-text score.
    pub perception: Option<Py<PyAny>>,
    /// Serves the VLM operations.
    pub vlm: Option<Py<PyAny>>,
    /// Serves the text-only operations.
    pub language: Option<Py<PyAny>>,
}

/// The agent's model set: Python objects first, the configured backend for what they lack.
pub fn build_models(
    section: Value,
    python: PythonModels,
    sim: Option<Arc<SimPerception>>,
    frames: &Arc<FrameSlot>,
    meter: &Arc<CostMeter>,
) -> PyResult<ModelSet> {
    let section: ModelsSection = serde_json::from_value(section)
        .map_err(|e| PyValueError::new_err(format!("models: {e}")))?;
    let uses_http =
        [section.perception, section.vlm, section.language].contains(&Some(BackendKind::Http));
    let http = if uses_http {
        HttpBackends::build(&section.http, Some(Arc::clone(meter)))
            .map_err(|e| PyValueError::new_err(format!("models.http: {e}")))?
    } else {
        HttpBackends::default()
    };
    let needs_world = "reads the built-in world: create the agent with Env.agent(...)";
    let perception: Option<Arc<dyn Perception>> = match section.perception {
        Some(BackendKind::Builtin) => match &sim {
            Some(s) => Some(s.clone()),
            None => {
                return Err(PyValueError::new_err(format!(
                    "models.perception = \"builtin\" {needs_world}"
                )))
            }
        },
        Some(BackendKind::Http) => match &http.detectors {
            Some(d) => Some(Arc::new(d.clone())),
            None => {
                return Err(PyValueError::new_err(
                    "models.perception = \"http\" needs models.http.detectors",
                ))
            }
        },
        None => sim.clone().map(|s| s as Arc<dyn Perception>),
    };
    let vlm: Option<Arc<dyn Vlm>> = match section.vlm {
        Some(BackendKind::Builtin) => match &sim {
            Some(s) => Some(s.clone()),
            None => {
                return Err(PyValueError::new_err(format!(
                    "models.vlm = \"builtin\" {needs_world}"
                )))
            }
        },
        Some(BackendKind::Http) => match &http.openai {
            Some(o) => Some(Arc::new(o.clone())),
            None => {
                return Err(PyValueError::new_err(
                    "models.vlm = \"http\" needs models.http.openai",
                ))
            }
        },
        None => sim.clone().map(|s| s as Arc<dyn Vlm>),
    };
    let language: Arc<dyn Language> = match section.language {
        Some(BackendKind::Http) => match &http.openai {
            Some(o) => Arc::new(o.clone()),
            None => {
                return Err(PyValueError::new_err(
                    "models.language = \"http\" needs models.http.openai",
                ))
            }
        },
        Some(BackendKind::Builtin) | None => Arc::new(BuiltinLanguage::new()),
    };
    let perception: Arc<dyn Perception> = match (python.perception, perception) {
        (Some(object), fallback) => Arc::new(PythonPerception::new(object, Arc::clone(frames), fallback)),
        (None, Some(backend)) => backend,
        (None, None) => {
            return Err(PyValueError::new_err(
                "no perception backend: pass perception=<object>, set models.perception = \"http\", or create the agent with Env.agent(...)",
            ))
        }
    };
    let vlm: Arc<dyn Vlm> = match (python.vlm, vlm) {
        (Some(object), fallback) => Arc::new(PythonVlm::new(object, Arc::clone(frames), fallback)),
        (None, Some(backend)) => backend,
        (None, None) => {
            return Err(PyValueError::new_err(
                "no VLM backend: pass vlm=<object>, set models.vlm = \"http\", or create the agent with Env.agent(...)",
            ))
        }
    };
    let language: Arc<dyn Language> = match python.language {
        Some(object) => Arc::new(PythonLanguage::new(object, Some(language))),
        None => language,
    };
    Ok(ModelSet::new(
        Arc::new(Counted::new(perception, Arc::clone(meter))),
        Arc::new(Counted::new(vlm, Arc::clone(meter))),
        Arc::new(Counted::new(SharedLanguage(language), Arc::clone(meter))),
    ))
}
