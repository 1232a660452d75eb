"""The model set an adapter builds its agent with, checked when the adapter is constructed."""

from __future__ import annotations

from typing import Any, Callable, Dict, Mapping, Optional

from .._native import Agent

#: The model traits :class:`sain_nav.Agent` takes Python objects for.
MODEL_TRAITS = ("perception", "vlm", "language")


def serves_over_http(config: Any, trait: str) -> bool:
    """Whether ``config`` (a dict, or a TOML path read by the native agent) may serve
    ``trait`` over HTTP; a path is checked by :func:`check_model_set` building the agent."""
    if isinstance(config, (str, bytes)) or hasattr(config, "__fspath__"):
        return True
    models = config.get("models") if isinstance(config, Mapping) else None
    return isinstance(models, Mapping) and models.get(trait) == "http"


def model_objects(models: Optional[Mapping[str, Any]]) -> Dict[str, Any]:
    """``models`` as a dict of Python model objects; unknown keys are refused."""
    if models is None:
        return {}
    if not isinstance(models, Mapping):
        raise ValueError(f"models: expected a dict of perception, vlm, language objects, got {type(models).__name__}")
    unknown = set(models) - set(MODEL_TRAITS)
    if unknown:
        raise ValueError(f"models: unknown keys {sorted(unknown)}; expected perception, vlm, language")
    return dict(models)


def check_model_set(
    owner: str,
    *,
    variant: str,
    config: Any,
    models: Dict[str, Any],
    agent_factory: Optional[Callable[[], Any]],
    models_where: str = "",
) -> None:
    """Fails at once, naming what is missing, when ``owner`` could not build its agent: no
    ``agent_factory``, and perception or the VLM neither given as a Python object nor served
    over HTTP by ``config``. A usable-looking config is then checked by building the agent
    once (a TOML path is read, the ``models.http`` sections checked; nothing is contacted).
    ``models_where`` says where else the objects may be given."""
    if agent_factory is not None:
        return
    for trait in ("perception", "vlm"):
        if trait not in models and not serves_over_http(config, trait):
            raise ValueError(
                f"{owner} has no {trait} backend: pass models={{'{trait}': <object>, ...}}{models_where}, "
                f'a config whose models table sets {trait} = "http" (with its models.http section), '
                "or agent_factory"
            )
    try:
        Agent(variant, config, **models)
    except ValueError as error:
        raise ValueError(f"{owner} cannot build its agent (variant {variant!r}, config {config!r}): {error}") from None
