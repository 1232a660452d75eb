//! The run folder of a Python evaluation: the same `manifest.json`, `episodes.jsonl`,
//! `records.jsonl` and reports as `sain eval`, through `sain-eval`'s record and report APIs.

use std::collections::HashSet;
use std::path::PathBuf;
use std::sync::Mutex;

use pyo3::prelude::*;
use pyo3::types::PyDict;
use sain_eval::report::metrics::SuccessConfig;
use sain_eval::report::tables::{build_report, ReportOptions};
use sain_eval::run::batch::EpisodeRun;
use sain_eval::store::manifest::RunManifest;
use sain_eval::store::records::{record_keys, EpisodeRecord, RecordKey, RecordWriter};
use sain_eval::store::run_folder::RunFolder;
use sain_sim::episode::Episode;

use crate::error::SainError;
use crate::world::{world_config, PyEnv, PyEpisode};

/// A run folder being filled with records, one per (agent name, episode).
#[pyclass(name = "RunWriter", module = "sain_nav._native")]
pub struct PyRunWriter {
    folder: RunFolder,
    writer: RecordWriter,
    manifest: RunManifest,
    episode_ids: Vec<String>,
    episodes: Vec<Episode>,
    recorded: Mutex<HashSet<RecordKey>>,
}

fn failed(e: impl std::fmt::Display) -> PyErr {
    SainError::new_err(e.to_string())
}

#[pymethods]
impl PyRunWriter {
    /// Prepares `out` for a run of the agents `names` on `episodes` in the world of `config`
    /// (the rules of `sain eval`: an existing run is only continued with `resume=True` and the
    /// same settings).
    #[new]
    #[pyo3(signature = (out, episodes, names, config = None, source = "python", resume = false))]
    fn new(
        out: PathBuf,
        episodes: Vec<PyRef<'_, PyEpisode>>,
        names: Vec<String>,
        config: Option<Bound<'_, PyAny>>,
        source: &str,
        resume: bool,
    ) -> PyResult<Self> {
        let world = world_config(config.as_ref())?;
        let episodes: Vec<Episode> = episodes.iter().map(|e| e.episode.clone()).collect();
        let settings = serde_json::json!({
            "runner": "python",
            "world": world,
            "success": SuccessConfig::default(),
        });
        let manifest =
            RunManifest::new(None, source, &episodes, &names, None, settings).map_err(failed)?;
        let folder = RunFolder::new(&out);
        let prepared = folder
            .prepare(&manifest, &episodes, resume)
            .map_err(failed)?;
        let writer = RecordWriter::append_to(&folder.records_path()).map_err(failed)?;
        Ok(Self {
            folder,
            writer,
            manifest,
            episode_ids: episodes.iter().map(|e| e.episode_id.clone()).collect(),
            episodes,
            recorded: Mutex::new(record_keys(&prepared.records)),
        })
    }

    /// Whether the folder already holds a record of `name` on `episode_id`.
    fn has_record(&self, name: String, episode_id: String) -> PyResult<bool> {
        let recorded = self
            .recorded
            .lock()
            .map_err(|_| failed("record set poisoned"))?;
        Ok(recorded.contains(&RecordKey {
            variant: name,
            episode_id,
        }))
    }

    /// Scores the finished (or step-limited) episode of `env` as agent `name` and appends its
    /// record; returns the record as a dict.
    #[pyo3(signature = (name, env, model_calls = 0, wall_ms = 0))]
    fn record<'py>(
        &self,
        py: Python<'py>,
        name: &str,
        env: PyRef<'_, PyEnv>,
        model_calls: u64,
        wall_ms: u64,
    ) -> PyResult<Bound<'py, PyAny>> {
        if !self.manifest.variants.iter().any(|v| v == name) {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "agent name {name:?} is not one of this run's names {:?}",
                self.manifest.variants
            )));
        }
        let episode = env.episode_ref();
        if !self.episode_ids.contains(&episode.episode_id) {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "episode {:?} is not in this run's episode set",
                episode.episode_id
            )));
        }
        let run = EpisodeRun {
            log: env.episode_log()?,
            model_calls,
            model_cost: Default::default(),
            // A Python agent reports no heading fallbacks.
            heading_fallbacks: 0,
        };
        let record =
            EpisodeRecord::from_run(name, episode, &run, wall_ms, &SuccessConfig::default())
                .map_err(failed)?;
        py.detach(|| self.writer.append(&record)).map_err(failed)?;
        if let Ok(mut recorded) = self.recorded.lock() {
            recorded.insert(record.key());
        }
        Ok(pythonize::pythonize(py, &record)?)
    }

    /// Rewrites `report.md`, `report.csv`, `report.json` and `budget_plot.png` from every
    /// record in the folder; returns `{"paths": [...], "markdown": ...}`.
    fn write_reports<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let records = self.folder.read_records().map_err(failed)?;
        let report = build_report(
            &records,
            &self.manifest.variants,
            &self.episode_ids,
            None,
            &ReportOptions::default(),
        );
        let paths = self.folder.write_reports(&report).map_err(failed)?;
        let out = PyDict::new(py);
        out.set_item("paths", paths)?;
        out.set_item("markdown", report.markdown())?;
        Ok(out)
    }

    /// The run folder.
    #[getter]
    fn out(&self) -> PathBuf {
        self.folder.dir().to_path_buf()
    }

    /// The run's episodes, in order.
    #[getter]
    fn episodes(&self) -> Vec<PyEpisode> {
        self.episodes
            .iter()
            .cloned()
            .map(|episode| PyEpisode { episode })
            .collect()
    }
}
