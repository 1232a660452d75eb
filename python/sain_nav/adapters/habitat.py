"""SAIN behind habitat-lab's ObjectNav benchmark (``Benchmark.local_evaluate``).

habitat-lab calls only ``agent.reset()`` and ``agent.act(observations)``; ObjectNav's action
ids are 0 stop, 1 forward, 2 turn left, 3 turn right. The goal comes as
``observations["objectgoal"]``, an index into the dataset's category list. ObjectNav has no
oracle: without ``ask`` the agent runs without questions (budget 0); with ``ask(question) ->
answer`` (for example an LLM playing the oracle) questions are answered inside ``act``.
"""

from __future__ import annotations

from typing import Any, Callable, Dict, Optional, Sequence

import numpy as np

from .._native import Agent
from .convert import HM3D_OBJECTNAV_CAMERA, HabitatCamera, from_habitat_observation
from .model_set import check_model_set, model_objects

#: HM3D ObjectNav's goal categories, in the order of ``objectgoal``.
HM3D_OBJECTNAV_CATEGORIES = ("chair", "bed", "plant", "toilet", "tv_monitor", "sofa")

#: ObjectNav action ids.
OBJECTNAV_ACTIONS: Dict[str, int] = {"stop": 0, "forward": 1, "turn_left": 2, "turn_right": 3}

#: Questions answered in a row inside one ``act`` before the agent is stopped.
MAX_QUESTIONS_PER_ACT = 50


class SainObjectNavAgent:
    """SAIN as a habitat-lab ``Agent`` for ObjectNav.

    ``categories`` maps ``objectgoal`` to a category name (HM3D's six by default); the
    instruction is ``"Search for the {name}."`` (``tv_monitor`` reads ``tv monitor``).
    ``camera`` is habitat's depth range, field of view and camera height; it is read from
    ``habitat_config`` (habitat-lab's configuration, ``habitat.simulator.agents.main_agent.
    sim_sensors``) when given, else HM3D ObjectNav's (0.5-5 m, 79 deg, 0.88 m above the floor).
    ``agent_factory`` builds the :class:`sain_nav.Agent`
    per episode; by default ``Agent(variant, config, **models)``, with the question budget
    removed when there is no ``ask``. ``models`` holds Python model objects (``perception``,
    ``vlm``, ``language``; see :mod:`sain_nav.models`); without them ``config`` must serve
    perception and the VLM over HTTP (``models.perception = "http"``, ``models.vlm = "http"``),
    else construction fails at once naming what is missing (habitat's frames carry no built-in world for the built-in
    perception).
    """

    def __init__(
        self,
        *,
        variant: str = "sain-d",
        config: Any = None,
        agent_factory: Optional[Callable[[], Agent]] = None,
        ask: Optional[Callable[[str], str]] = None,
        categories: Sequence[str] = HM3D_OBJECTNAV_CATEGORIES,
        camera: Optional[HabitatCamera] = None,
        habitat_config: Any = None,
        models: Optional[Dict[str, Any]] = None,
    ) -> None:
        self.models = model_objects(models)
        check_model_set(
            "SainObjectNavAgent",
            variant=variant if ask is not None else "sain-d0",
            config=config,
            models=self.models,
            agent_factory=agent_factory,
        )
        self.variant = variant
        self.config = config
        self.agent_factory = agent_factory
        self.ask = ask
        self.categories = tuple(categories)
        if camera is None:
            camera = HabitatCamera.from_habitat_config(habitat_config) if habitat_config is not None else HM3D_OBJECTNAV_CAMERA
        self.camera = camera
        self.agent: Optional[Agent] = None
        self.dialogue: list = []
        self.last_trace: Optional[Dict[str, Any]] = None

    def _build_agent(self, width_px: int, height_px: int) -> Agent:
        if self.agent_factory is not None:
            return self.agent_factory()
        variant = self.variant if self.ask is not None else "sain-d0"
        return Agent(variant, self.config, camera=self.camera.sain_camera(width_px, height_px), **self.models)

    def instruction(self, observations: Dict[str, Any]) -> str:
        """The instruction for the episode's goal category."""
        goal = int(np.asarray(observations["objectgoal"]).reshape(-1)[0])
        if not 0 <= goal < len(self.categories):
            raise ValueError(f"objectgoal {goal} is outside the {len(self.categories)} categories")
        return f"Search for the {self.categories[goal].replace('_', ' ')}."

    def reset(self) -> None:
        """Starts an episode (the agent is built at the first ``act``)."""
        self.agent = None
        self.dialogue = []
        self.last_trace = None

    def act(self, observations: Dict[str, Any]) -> int:
        """One step; returns the ObjectNav action id."""
        inputs = from_habitat_observation(observations, self.camera)
        if self.agent is None:
            height_px, width_px = inputs["rgb"].shape[:2]
            self.agent = self._build_agent(width_px, height_px)
            self.agent.reset(self.instruction(observations))
        answer: Optional[str] = None
        for _ in range(MAX_QUESTIONS_PER_ACT + 1):
            result = self.agent.step(inputs["rgb"], inputs["depth_m"], None, None, answer, odom_pose=inputs["odom_pose"])
            self.last_trace = result["trace"]
            if result["action"] != "ask":
                return OBJECTNAV_ACTIONS[result["action"]]
            if self.ask is None:
                answer = "I cannot answer questions."
            else:
                answer = str(self.ask(result["question"]))
            self.dialogue.append((result["question"], answer))
        return OBJECTNAV_ACTIONS["stop"]
