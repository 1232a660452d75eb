"""SAIN behind InternNav's IIGN dialogue evaluator (VL-LN, ``HabitatDialogEvaluator``).

The evaluator builds the agent with ``Agent.init(cfg.agent)`` (see
:mod:`sain_nav.adapters.internnav` for the registration), calls ``agent.reset(env)`` per
episode and then ``agent.step(obs, env, info=info)``, which returns an action id: 0 stop, 1
forward, 2 turn left, 3 turn right, 5 look down, 6 ask, 7 no-op. For 6 it reads
``agent.question``, answers it (with a canned refusal once ``agent.dialogs`` holds
``eval_settings["turn"]`` question/answer pairs) and calls ``step`` again with the same
observation plus ``obs["npc_answer"]``, without an environment step. It clears
``agent.messages`` after each environment step and moves its metric tensors to
``agent.device``.
"""

from __future__ import annotations

import numbers
import sys
import warnings
from typing import Any, Callable, Dict, List, Mapping, Optional, Tuple

from .._native import Agent
from .convert import HabitatCamera, from_habitat_observation
from .model_set import check_model_set, model_objects

#: The evaluator's action ids.
IIGN_ACTIONS: Dict[str, int] = {
    "stop": 0,
    "forward": 1,
    "turn_left": 2,
    "turn_right": 3,
    "look_down": 5,
    "ask": 6,
    "noop": 7,
}

#: The evaluator's answer to a question past its cap (``eval_settings["turn"]``).
INTERNNAV_QUESTION_LIMIT_ANSWER = "Sorry, you have reached the question limit. No further answers are available."

#: The evaluator's answer when its NPC gives none.
INTERNNAV_NO_ANSWER = "Sorry, I can not answer your question now."

#: The question cap when neither the evaluator's ``turn`` nor ``max_questions`` is given.
DEFAULT_MAX_QUESTIONS = 5


def _settings(agent_config: Any) -> Mapping[str, Any]:
    """The ``model_settings`` of an InternNav ``AgentCfg`` (or of a dict holding them; a dict
    without them is taken as the settings themselves)."""
    if agent_config is None:
        return {}
    settings = getattr(agent_config, "model_settings", None)
    if settings is None and isinstance(agent_config, Mapping):
        settings = agent_config.get("model_settings", agent_config)
    if settings is None:
        return {}
    if not isinstance(settings, Mapping):
        raise ValueError(f"agent_config.model_settings: expected a dict, got {type(settings).__name__}")
    return settings


def _whole_number(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 0:
        raise ValueError(f"{name} must be a whole number >= 0, got {value!r}")
    return int(value)


def _question_cap(explicit: Optional[int], settings: Mapping[str, Any]) -> Tuple[int, str]:
    """The one question cap and where it came from: ``max_questions=``,
    ``model_settings["turn"]`` (the evaluator's ``eval_settings["turn"]``, copied by
    :func:`sain_nav.adapters.internnav.link_question_cap`) or
    ``model_settings["max_questions"]``; they must agree. 5 when none is given."""
    given = {}
    if explicit is not None:
        given["max_questions="] = explicit
    for key in ("turn", "max_questions"):
        if settings.get(key) is not None:
            given[f"model_settings[{key!r}]"] = settings[key]
    given = {name: _whole_number(name, value) for name, value in given.items()}
    if len(set(given.values())) > 1:
        listed = ", ".join(f"{name} = {value}" for name, value in given.items())
        raise ValueError(
            f"the question cap is given more than once with different values ({listed}); "
            "give it once, as the evaluator's eval_settings['turn'] shared through link_question_cap(eval_cfg)"
        )
    if not given:
        return DEFAULT_MAX_QUESTIONS, "the default"
    name, value = next(iter(given.items()))
    return value, name


def _default_device(local_rank: int) -> str:
    """``cuda:{local_rank}`` when torch is already loaded and sees a GPU (InternNav's
    multi-GPU runs gather metric tensors over NCCL, which needs them on the rank's GPU), else
    ``cpu``. torch is never imported here."""
    torch = sys.modules.get("torch")
    try:
        available = bool(torch.cuda.is_available()) if torch is not None else False
    except Exception:  # a torch without a working CUDA module
        available = False
    return f"cuda:{local_rank}" if available else "cpu"


def _sensor_camera(settings: Mapping[str, Any]) -> Optional[HabitatCamera]:
    """The camera of InternNav's ``model_settings["sim_sensors_config"]``, when present."""
    return HabitatCamera.from_sensors(settings.get("sim_sensors_config"), default_height_m=1.25)


def _current_episode(env: Any) -> Any:
    """The episode the evaluator runs: InternNav's environment wraps habitat's as ``_env``."""
    for holder in (getattr(env, "_env", None), env):
        episode = getattr(holder, "current_episode", None) if holder is not None else None
        if episode is not None:
            return episode
    return None


def _instruction(env: Any, info: Optional[Mapping[str, Any]]) -> Optional[str]:
    """The episode's instruction: ``info["episode_instruction"]``, but the episode's full
    ``instruction_text`` where the given one is that text without its last character (the
    dialogue evaluator drops it); the episode's text or ``object_category`` without ``info``."""
    episode = _current_episode(env)
    full = getattr(getattr(episode, "instruction", None), "instruction_text", None)
    full = full if isinstance(full, str) and full.strip() else None
    given = info.get("episode_instruction") if info is not None else None
    if isinstance(given, str) and given.strip():
        if full is not None and full[:-1] == given:
            return full
        return given
    if full is not None:
        return full
    category = getattr(episode, "object_category", None)
    if category:
        return f"Search for the {str(category).replace('_', ' ')}."
    return None


def _question_budget(agent: Any) -> Optional[float]:
    """The most questions ``agent`` (a :class:`sain_nav.Agent`) may ask, from its dialogue
    budget (``inf`` when unbounded); ``None`` when it does not say."""
    config = getattr(agent, "config", None)
    if not isinstance(config, Mapping):
        return None
    budget = config.get("dialogue", {}).get("budget", {})
    if budget.get("total") is not None:
        return float(budget["total"])
    kinds = [budget.get(kind) for kind in ("information", "route", "disambiguation")]
    return float(sum(kinds)) if all(isinstance(k, int) for k in kinds) else float("inf")


class SainDialogAgent:
    """SAIN as an agent of InternNav's IIGN dialogue evaluator.

    ``agent_config`` is InternNav's ``AgentCfg`` (or ``None``); its ``model_settings`` may set
    ``variant``, ``config`` (SAIN's settings: a dict or a TOML path), ``models`` (Python model
    objects, see :mod:`sain_nav.models`), ``agent_factory``, ``turn``/``max_questions`` (the
    question cap), ``device``, and the camera: ``sim_sensors_config`` (set by the evaluator),
    else ``min_depth``, ``max_depth``, ``hfov``, ``camera_height``. ``local_rank``, ``task``
    and ``task_name`` are read as the evaluator sets them. Keyword arguments override the
    settings.

    The agent of each episode is ``agent_factory()`` or ``Agent(variant, config,
    camera=..., max_questions=cap, **models)``. Without ``agent_factory``, perception and the
    VLM must come from ``models`` or from ``config`` over HTTP, else construction fails naming
    what is missing (habitat's frames carry no built-in world for the built-in perception).

    The question cap is the evaluator's ``turn`` when the eval config shares it (see
    :func:`sain_nav.adapters.internnav.link_question_cap`), else ``max_questions``, else 5;
    the agent plans with it. ``device`` is what the evaluator moves its metric tensors to:
    ``cuda:{local_rank}`` when torch is loaded with a GPU, else ``cpu`` (SAIN itself runs on
    the CPU). ``instruction_of(env, info)`` overrides where the instruction is read.
    """

    def __init__(
        self,
        agent_config: Any = None,
        *,
        variant: Optional[str] = None,
        config: Any = None,
        agent_factory: Optional[Callable[[], Agent]] = None,
        models: Optional[Mapping[str, Any]] = None,
        camera: Optional[HabitatCamera] = None,
        max_questions: Optional[int] = None,
        instruction_of: Optional[Callable[[Any, Optional[Mapping[str, Any]]], Optional[str]]] = None,
        device: Optional[str] = None,
        local_rank: Optional[int] = None,
    ) -> None:
        settings = _settings(agent_config)
        self.agent_config = agent_config
        self.variant = str(variant or settings.get("variant") or "sain-d")
        self.config = config if config is not None else settings.get("config")
        self.models = model_objects(models if models is not None else settings.get("models"))
        self.agent_factory = agent_factory if agent_factory is not None else settings.get("agent_factory")
        if self.agent_factory is not None and not callable(self.agent_factory):
            raise ValueError(f"agent_factory must be callable, got {type(self.agent_factory).__name__}")
        self.max_questions, self._cap_source = _question_cap(max_questions, settings)
        self.camera = camera or _sensor_camera(settings) or HabitatCamera(
            min_depth_m=float(settings.get("min_depth", 0.0)),
            max_depth_m=float(settings.get("max_depth", 10.0)),
            hfov_deg=float(settings.get("hfov", 79.0)),
            camera_height_m=float(settings.get("camera_height", 1.25)),
        )
        rank = local_rank if local_rank is not None else settings.get("local_rank", 0)
        self.local_rank = _whole_number("local_rank", rank)
        chosen = device if device is not None else settings.get("device")
        self.device = str(chosen) if chosen is not None else _default_device(self.local_rank)
        self.task = settings.get("task")
        self.task_name = settings.get("task_name")
        self.instruction_of = instruction_of or _instruction
        check_model_set(
            "SainDialogAgent",
            variant=self.variant,
            config=self.config,
            models=self.models,
            agent_factory=self.agent_factory,
            models_where=" (in InternNav: model_settings['models'])",
        )
        self.question: Optional[str] = None
        self.dialogs: List[Dict[str, Any]] = []
        self.messages: List[Dict[str, Any]] = []
        self.last_action: Optional[int] = None
        self.last_trace: Optional[Dict[str, Any]] = None
        self.agent: Optional[Agent] = None
        self.instruction: Optional[str] = None
        self._env: Any = None
        self._step_id = 0
        self._warned_refusal = False

    def _build_agent(self, width_px: int, height_px: int) -> Agent:
        if self.agent_factory is None:
            return Agent(
                self.variant,
                self.config,
                camera=self.camera.sain_camera(width_px, height_px),
                max_questions=self.max_questions,
                **self.models,
            )
        agent = self.agent_factory()
        budget = _question_budget(agent)
        if budget is not None and budget > self.max_questions:
            may_ask = "any number of" if budget == float("inf") else f"up to {int(budget)}"
            raise ValueError(
                f"agent_factory built an agent that may ask {may_ask} questions, but the cap is "
                f"{self.max_questions} ({self._cap_source}): build it with max_questions={self.max_questions} "
                f"(sain_nav.Agent) or in a world with max_questions = {self.max_questions} (Env.agent)"
            )
        return agent

    def reset(self, env: Any = None) -> None:
        """Starts an episode (the agent itself is built at the first step, when the image size
        and the instruction are known)."""
        self._env = env
        self.agent = None
        self.instruction = None
        self.question = None
        self.dialogs = []
        self.messages = []
        self.last_action = None
        self.last_trace = None
        self._step_id = 0

    def step(self, obs: Mapping[str, Any], env: Any = None, info: Optional[Mapping[str, Any]] = None) -> int:
        """One evaluator step; returns the action id."""
        if not isinstance(obs, Mapping):
            raise ValueError(f"obs: expected a dict of habitat observations, got {type(obs).__name__}")
        answering = self.last_action == IIGN_ACTIONS["ask"]
        if answering and "npc_answer" not in obs:
            raise ValueError("the last action was ask (6) but the observation has no npc_answer")
        inputs = from_habitat_observation(obs, self.camera)
        if info is not None and "step" in info:
            self._step_id = _whole_number("info['step']", info["step"])
        if self.agent is None:
            height_px, width_px = inputs["rgb"].shape[:2]
            instruction = self.instruction_of(env if env is not None else self._env, info)
            if instruction is None:
                raise ValueError("no instruction: pass info['episode_instruction'] or instruction_of=...")
            self.instruction = instruction
            self.agent = self._build_agent(width_px, height_px)
            self.agent.reset(instruction)
        answer: Optional[str] = None
        if answering:
            answer = str(obs["npc_answer"])
            if answer == INTERNNAV_QUESTION_LIMIT_ANSWER and self.questions_asked < self.max_questions:
                self._warn_refusal()
            self.dialogs.append({"role": "navigator", "message": self.question, "true_idx": self._step_id})
            self.dialogs.append({"role": "oracle", "message": answer, "true_idx": self._step_id})
            self.messages.append({"role": "user", "content": [{"type": "text", "text": answer}]})
        result = self.agent.step(inputs["rgb"], inputs["depth_m"], None, None, answer, odom_pose=inputs["odom_pose"])
        action = IIGN_ACTIONS[result["action"]]
        if action == IIGN_ACTIONS["ask"]:
            self.question = result["question"]
            self.messages.append({"role": "assistant", "content": [{"type": "text", "text": self.question}]})
        else:
            self.question = None
            self.messages = []
        self.last_action = action
        self.last_trace = result["trace"]
        return action

    def _warn_refusal(self) -> None:
        if self._warned_refusal:
            return
        self._warned_refusal = True
        warnings.warn(
            f"the evaluator refused question {self.questions_asked + 1} at its question limit while the "
            f"agent's cap is {self.max_questions} ({self._cap_source}): its eval_settings['turn'] is lower; "
            "share it with link_question_cap(eval_cfg) in the eval config",
            RuntimeWarning,
            stacklevel=3,
        )

    @property
    def questions_asked(self) -> int:
        """Question/answer pairs of the episode so far."""
        return len(self.dialogs) // 2
