//! `sain_nav._native`: SAIN from Python.
//!
//! - [`agent::PyAgent`] (`Agent`): the SAIN agent and its baselines as a step API over numpy
//!   arrays, with model traits served by Python objects ([`python_models`]), the HTTP
//!   clients or the built-in backends ([`models`]).
//! - [`world`]: episodes (generate, load, save, the built-in sets), the environment with its
//!   oracle (`Env`), metrics, and a native run for comparison.
//! - [`evaluation::PyRunWriter`] (`RunWriter`): the records and reports of `sain eval` for
//!   agents driven from Python (`sain_nav.evaluate` is built on it).
//!
//! Bad input (a wrong dtype or shape, an unknown setting) is a `ValueError`; failures of the
//! world, the agent or a run folder are `sain_nav.SainError`.

pub mod agent;
pub mod arrays;
pub mod config;
pub mod error;
pub mod evaluation;
pub mod models;
pub mod python_models;
pub mod world;

use pyo3::prelude::*;

/// The native part of the `sain_nav` package.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("SainError", m.py().get_type::<error::SainError>())?;
    m.add_class::<agent::PyAgent>()?;
    m.add_class::<world::PyEpisode>()?;
    m.add_class::<world::PyEnv>()?;
    m.add_class::<evaluation::PyRunWriter>()?;
    m.add_function(wrap_pyfunction!(agent::variants, m)?)?;
    m.add_function(wrap_pyfunction!(world::generate, m)?)?;
    m.add_function(wrap_pyfunction!(world::eval_set, m)?)?;
    m.add_function(wrap_pyfunction!(world::load, m)?)?;
    m.add_function(wrap_pyfunction!(world::save, m)?)?;
    m.add_function(wrap_pyfunction!(world::run_native, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
