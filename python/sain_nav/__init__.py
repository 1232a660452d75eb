"""SAIN (structure-aware interactive navigation) from Python.

- :class:`Agent`: the SAIN agent and its baselines as a step API over numpy arrays; model
  traits can be served by Python objects (see :mod:`sain_nav.models`).
- The built-in IIGN world: :func:`generate`, :func:`load`, :func:`save`, :func:`eval_set`,
  :class:`Env` (``reset``/``step``/``ask``, ``metrics``), :func:`run_native`.
- :func:`evaluate`: runs a Python agent over an episode set and writes the records and reports
  of ``sain eval``.
- :mod:`sain_nav.adapters`: agent classes for InternNav's IIGN dialogue evaluator and for
  habitat-lab's ObjectNav benchmark (neither is imported).
- :mod:`sain_nav.gym`: a Gymnasium environment (needs ``gymnasium``).
"""

from ._native import (
    Agent,
    Env,
    Episode,
    RunWriter,
    SainError,
    __version__,
    eval_set,
    generate,
    load,
    run_native,
    save,
    variants,
)
from .evaluation import evaluate

__all__ = [
    "Agent",
    "Env",
    "Episode",
    "RunWriter",
    "SainError",
    "__version__",
    "eval_set",
    "evaluate",
    "generate",
    "load",
    "run_native",
    "save",
    "variants",
]
