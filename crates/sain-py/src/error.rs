//! The package's exception: failures of the world, the agent or the run folder.

pyo3::create_exception!(
    _native,
    SainError,
    pyo3::exceptions::PyRuntimeError,
    "A failure of the built-in world, the agent or an evaluation run (bad input is ValueError)."
);
