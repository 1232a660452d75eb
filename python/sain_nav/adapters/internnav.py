"""SAIN in InternNav's agent registry, for its IIGN dialogue evaluator (``habitat_dialog``).

Importing this module does not import InternNav; :func:`register` does. An InternNav eval
config (a Python file that ``scripts/eval/eval.py`` executes) registers SAIN and shares the
question cap with two calls::

    from sain_nav.adapters import internnav as sain_internnav

    sain_internnav.register()  # model_name "sain"
    eval_cfg = EvalCfg(agent=AgentCfg(model_name="sain", model_settings={...}), ...)
    sain_internnav.link_question_cap(eval_cfg)

See ``docs/internnav.md`` and ``docs/internnav/sain_eval_cfg.py``.
"""

from __future__ import annotations

import numbers
from typing import Any, MutableMapping

from .iign import DEFAULT_MAX_QUESTIONS, SainDialogAgent

#: The ``model_name`` SAIN is registered under by default.
AGENT_NAME = "sain"


def register(name: str = AGENT_NAME) -> type:
    """Registers SAIN in InternNav's agent registry (``internnav.agent.Agent.register``)
    under ``name`` and returns the class, a :class:`SainDialogAgent` that is also an
    InternNav ``Agent``; ``Agent.init(cfg)`` then builds it from an ``AgentCfg`` whose
    ``model_name`` is ``name``. Registering again under the same name returns the class
    already registered."""
    if not isinstance(name, str) or not name:
        raise ValueError(f"name: expected a non-empty string, got {name!r}")
    try:
        from internnav.agent import Agent as InternNavAgent
    except ImportError as error:
        raise ImportError(
            f"registering SAIN in InternNav needs InternNav importable (import internnav.agent failed: {error}); "
            "run this in InternNav's Python environment"
        ) from error
    registry = getattr(InternNavAgent, "agents", None)
    if not isinstance(registry, MutableMapping) or not callable(getattr(InternNavAgent, "register", None)):
        raise ImportError("internnav.agent.Agent has no agent registry (Agent.agents and Agent.register)")
    registered = registry.get(name)
    if registered is not None:
        if getattr(registered, "sain_agent", False):
            return registered
        raise ValueError(
            f"InternNav already has an agent named {name!r} ({registered.__module__}.{registered.__qualname__}); "
            "register SAIN under another name, e.g. register('sain-d')"
        )
    agent_class = _agent_class(InternNavAgent)
    InternNavAgent.register(name)(agent_class)
    return agent_class


def _agent_class(base: type) -> type:
    class SainInternNavAgent(SainDialogAgent, base):  # type: ignore[misc, valid-type]
        """SAIN as an InternNav ``Agent``: built by ``Agent.init(cfg)`` from the evaluator's
        ``AgentCfg`` (see :class:`SainDialogAgent` for its ``model_settings``)."""

        #: Marks the classes :func:`register` made.
        sain_agent = True

        def __init__(self, agent_config: Any) -> None:
            SainDialogAgent.__init__(self, agent_config)

    return SainInternNavAgent


def link_question_cap(eval_cfg: Any) -> Any:
    """One question cap for the evaluator and the agent: ``eval_cfg.eval_settings["turn"]``
    when set, else the agent's ``model_settings["max_questions"]`` (5 when absent), written to
    both ``eval_settings["turn"]`` and ``model_settings["turn"]``; returns ``eval_cfg``.
    InternNav gives the agent only ``cfg.agent``, so the cap is copied there."""
    eval_settings = getattr(eval_cfg, "eval_settings", None)
    agent_cfg = getattr(eval_cfg, "agent", None)
    model_settings = getattr(agent_cfg, "model_settings", None)
    if not isinstance(eval_settings, MutableMapping):
        raise ValueError("eval_cfg.eval_settings: expected a dict (an InternNav EvalCfg)")
    if not isinstance(model_settings, MutableMapping):
        raise ValueError("eval_cfg.agent.model_settings: expected a dict (an InternNav AgentCfg)")
    turn = eval_settings.get("turn")
    own = model_settings.get("max_questions")
    for key, value in (("eval_settings['turn']", turn), ("model_settings['max_questions']", own)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 0):
            raise ValueError(f"{key} must be a whole number >= 0, got {value!r}")
    if turn is None:
        turn = own if own is not None else DEFAULT_MAX_QUESTIONS
        eval_settings["turn"] = turn
    elif own is not None and own != turn:
        raise ValueError(
            f"eval_settings['turn'] = {turn} but model_settings['max_questions'] = {own}: "
            "give the question cap once, as eval_settings['turn']"
        )
    model_settings["turn"] = int(turn)
    return eval_cfg
