"""Evaluation of Python agents on the built-in benchmark, with the records of ``sain eval``."""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Protocol, Union

from ._native import Env, Episode, RunWriter

# The most questions in a row without a counted step before the run is called a failure
# (the native runner's limit).
MAX_QUESTIONS_IN_A_ROW = 50


class PythonAgent(Protocol):
    """What :func:`evaluate` drives: ``reset(instruction)`` then ``step(observation)``.

    ``observation`` is the dict of :meth:`Env.step` (``rgb``, ``depth_m``,
    ``odom_from_camera``, ``odom_pose``, ``intrinsics``, ``answer``, ``step_index``,
    ``frame_id``, ``done``). ``step`` returns an action: ``"forward"``, ``"turn_left"``,
    ``"turn_right"``, ``"stop"``, an IIGN id (0-3), or a dict ``{"action": "ask",
    "question": ...}`` (as :meth:`Agent.step` returns). An optional ``model_calls`` attribute
    is recorded.
    """

    def reset(self, instruction: str) -> None: ...

    def step(self, observation: Dict[str, Any]) -> Any: ...


AgentFactory = Callable[[Env], Any]


class _NativeAgentLoop:
    """Adapts :class:`sain_nav.Agent` (whose ``step`` takes arrays) to the observation dict."""

    def __init__(self, agent: Any) -> None:
        self.agent = agent

    def reset(self, instruction: str) -> None:
        self.agent.reset(instruction)

    def step(self, observation: Dict[str, Any]) -> Any:
        return self.agent.act(observation)

    @property
    def model_calls(self) -> int:
        return int(self.agent.model_calls)


def _wrap(agent: Any) -> Any:
    from ._native import Agent

    return _NativeAgentLoop(agent) if isinstance(agent, Agent) else agent


def _is_ask(action: Any) -> bool:
    return isinstance(action, Mapping) and action.get("action") == "ask"


def run_episode(agent_factory: AgentFactory, episode: Episode, config: Any = None) -> Dict[str, Any]:
    """Runs one episode: builds the world, asks the factory for an agent and loops until the
    episode ends. Returns ``{"env", "model_calls", "wall_ms"}``."""
    started = time.perf_counter()
    env = Env(episode, config)
    agent = _wrap(agent_factory(env))
    agent.reset(episode.instruction)
    observation = env.reset()
    questions_in_a_row = 0
    while not observation["done"]:
        action = agent.step(observation)
        if _is_ask(action):
            questions_in_a_row += 1
            if questions_in_a_row > MAX_QUESTIONS_IN_A_ROW:
                raise RuntimeError(
                    f"episode {episode.episode_id}: the agent asked {questions_in_a_row} questions in a row without acting"
                )
        else:
            questions_in_a_row = 0
        observation = env.step(action)
    wall_ms = int((time.perf_counter() - started) * 1000)
    return {"env": env, "model_calls": int(getattr(agent, "model_calls", 0)), "wall_ms": wall_ms}


def evaluate(
    agent_factory: AgentFactory,
    episodes: Union[str, Iterable[Episode]],
    out: str,
    *,
    name: str = "python",
    config: Any = None,
    jobs: int = 1,
    resume: bool = False,
    limit: Optional[int] = None,
    on_record: Optional[Callable[[Dict[str, Any]], None]] = None,
) -> Dict[str, Any]:
    """Runs a Python agent over an episode set and writes ``sain eval``'s run folder.

    ``agent_factory(env)`` returns a fresh agent for each episode (``env.agent("sain-d")``
    gives the built-in SAIN agent with the world's perception; any object with
    ``reset(instruction)`` and ``step(observation)`` works). ``episodes`` is a list of
    :class:`Episode`, a built-in set name (``"ci"``, ``"main"``) or a JSON Lines path.
    ``config`` holds the world settings (the keys of ``[world]``). With ``jobs > 1`` episodes
    run on threads; the native agent and world release the GIL, so they run in parallel, and
    each episode's record is the same for any ``jobs`` apart from ``wall_ms``. ``resume``
    continues a run folder with the same settings, skipping recorded episodes.

    Returns ``{"records": [...], "report": {"paths", "markdown"}}``: the records of this
    call, and the reports rewritten from every record of the folder.
    """
    from ._native import eval_set, load

    if isinstance(episodes, str):
        source = f"set:{episodes}" if episodes in ("ci", "main") else f"file:{episodes}"
        episode_list = eval_set(episodes) if episodes in ("ci", "main") else load(episodes)
    else:
        source = "python"
        episode_list = list(episodes)
    if limit is not None:
        episode_list = episode_list[:limit]
    if jobs < 1:
        raise ValueError("jobs must be at least 1")
    writer = RunWriter(out, episode_list, [name], config=config, source=source, resume=resume)
    pending = [e for e in episode_list if not writer.has_record(name, e.episode_id)]

    def run(episode: Episode) -> Dict[str, Any]:
        result = run_episode(agent_factory, episode, config)
        record = writer.record(name, result["env"], model_calls=result["model_calls"], wall_ms=result["wall_ms"])
        if on_record is not None:
            on_record(record)
        return record

    records: List[Dict[str, Any]]
    if jobs == 1:
        records = [run(e) for e in pending]
    else:
        with ThreadPoolExecutor(max_workers=jobs) as pool:
            records = list(pool.map(run, pending))
    return {"records": records, "report": writer.write_reports()}
