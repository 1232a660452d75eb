"""Shared fixtures: a short built-in episode set, and stand-ins for the two evaluators (InternNav's
IIGN dialogue evaluator, habitat-lab's ObjectNav benchmark) and for habitat's GPS and compass.

The stand-ins reproduce what SAIN meets of the real code; each behaviour names the file and
function it comes from (InternNav at commit 7a5c624, habitat-lab, habitat-sim and
numpy-quaternion as InternNav uses them).
"""

from __future__ import annotations

import math
import sys
import types
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np
import pytest

import sain_nav
from sain_nav.adapters import (
    INTERNNAV_NO_ANSWER,
    INTERNNAV_QUESTION_LIMIT_ANSWER,
    HabitatCamera,
    to_habitat_observation,
)


@pytest.fixture(scope="session")
def episodes() -> List[sain_nav.Episode]:
    """Four seeded episodes (two houses), short enough for whole runs in tests."""
    return sain_nav.generate(4, seed=7, config={"episodes_per_house": 2, "max_start_distance_m": 8.0})


# ---------------------------------------------------------------------------------------------
# Habitat's GPS and compass
# ---------------------------------------------------------------------------------------------

Quaternion = Tuple[float, float, float, float]  # (w, x, y, z)


def q_multiply(a: Quaternion, b: Quaternion) -> Quaternion:
    """The Hamilton product, term by term as numpy-quaternion's ``quaternion_multiply``
    (src/quaternion.h) computes it."""
    return (
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    )


def q_inverse(q: Quaternion) -> Quaternion:
    """The conjugate over the squared norm (numpy-quaternion's ``quaternion_inverse``)."""
    norm = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]
    return (q[0] / norm, -q[1] / norm, -q[2] / norm, -q[3] / norm)


def q_rotate(q: Quaternion, v: Sequence[float]) -> Tuple[float, float, float]:
    """habitat-lab's ``quaternion_rotate_vector`` (habitat/utils/geometry_utils.py): the vector
    part of ``q * (0, v) * q^-1``, ``v`` taken to float64."""
    r = q_multiply(q_multiply(q, (0.0, float(v[0]), float(v[1]), float(v[2]))), q_inverse(q))
    return (r[1], r[2], r[3])


def q_about_y(yaw_rad: float) -> Quaternion:
    half_rad = yaw_rad / 2.0
    return (math.cos(half_rad), 0.0, math.sin(half_rad), 0.0)


@dataclass(frozen=True)
class HabitatStart:
    """Where an episode's start sits in habitat's world frame (``y`` up, heading 0 facing
    ``-z``), and the GPS and compass habitat-lab reports there.

    The built-in world moves the agent; this class places its pose in habitat's frame as
    habitat-sim holds it (position and rotation in float32: ``AgentState.position``, and the
    magnum rotation read back by ``quat_from_magnum``, habitat_sim/utils/common.py) and then
    does what habitat-lab's sensors do (habitat/tasks/nav/nav.py): ``EpisodicGPSSensor``
    subtracts the float32 start position (``episode.start_position`` as float32) and rotates
    the difference by the inverse of ``quaternion_from_coeff(episode.start_rotation)``,
    reporting ``[-z, x]`` in float32; ``EpisodicCompassSensor`` rotates ``[0, 0, -1]`` by
    ``rotation_agent^-1 * rotation_start`` and reports ``arctan2(x, -z)`` in float32
    (``HeadingSensor._quat_to_xy_heading``, ``cartesian_to_polar`` in habitat/tasks/utils.py).
    """

    position_m: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    yaw_rad: float = 0.0

    def world_config(self) -> Dict[str, Any]:
        """The native world's keys that report the same odometry."""
        return {
            "habitat_start": {"position_m": list(self.position_m), "yaw_rad": self.yaw_rad},
            "odometry_precision": "float32",
        }

    def agent_state(self, relative: Sequence[float]) -> Tuple[np.ndarray, Quaternion]:
        """habitat-sim's float32 position and rotation of an agent whose pose in the start
        frame is ``relative`` = ``(x forward, y left, yaw)``."""
        x0_m, y0_m, z0_m = (float(v) for v in self.position_m)
        cos, sin = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        right_m, back_m = -float(relative[1]), -float(relative[0])
        x_m = x0_m + (cos * right_m + sin * back_m)
        z_m = z0_m + (-sin * right_m + cos * back_m)
        rotation = q_about_y(self.yaw_rad + float(relative[2]))
        rotation_f32 = tuple(float(np.float32(c)) for c in rotation)
        return np.array([x_m, y0_m, z_m], dtype=np.float32), rotation_f32  # type: ignore[return-value]

    def gps_compass(self, relative: Sequence[float]) -> Tuple[np.ndarray, np.ndarray]:
        """GPS ``[forward, right]`` and compass as habitat-lab reports them, float32."""
        position, rotation_world_agent = self.agent_state(relative)
        origin = np.array(self.position_m, dtype=np.float32)
        rotation_world_start = q_about_y(self.yaw_rad)  # from start_rotation [x, y, z, w], float64
        local = q_rotate(q_inverse(rotation_world_start), position - origin)  # float32 difference
        gps = np.array([-local[2], local[0]], dtype=np.float32)
        heading = q_rotate(q_multiply(q_inverse(rotation_world_agent), rotation_world_start), (0.0, 0.0, -1.0))
        compass = np.array([math.atan2(heading[0], -heading[2])], dtype=np.float32)
        return gps, compass


#: Starts away from habitat's origin, as habitat's scenes have them, and the origin itself.
HABITAT_STARTS = [
    HabitatStart((3.7, 0.17, -8.3), 2.1),
    HabitatStart((-12.85, 2.43, 5.06), -1.3),
    HabitatStart((27.3, -0.09, 31.6), 3.0),
    HabitatStart((0.0, 0.0, 0.0), 0.0),
]


def habitat_observation(observation: Dict[str, Any], camera: HabitatCamera, start: Optional[HabitatStart]) -> Dict[str, Any]:
    """A habitat observation of a built-in world observation. The RGB is a non-contiguous
    slice of an RGBA image, as habitat-lab's ``HabitatSimRGBSensor.get_observation``
    (habitat/sims/habitat_simulator/habitat_simulator.py) drops the alpha channel. With
    ``start``, GPS and compass are habitat's (see :class:`HabitatStart`; the world must report
    float64 odometry, the exact pose in the start frame); without, float64 (exact)."""
    obs = to_habitat_observation(observation, camera, np.float64)
    rgb = observation["rgb"]
    rgba = np.concatenate([rgb, np.full(rgb.shape[:2] + (1,), 255, dtype=np.uint8)], axis=2)
    obs["rgb"] = rgba[:, :, :3]
    if start is not None:
        obs["gps"], obs["compass"] = start.gps_compass(observation["odom_pose"])
    return obs


# ---------------------------------------------------------------------------------------------
# InternNav's agent registry and configs (internnav/agent/base.py, internnav/configs/)
# ---------------------------------------------------------------------------------------------


def _internnav_modules() -> Dict[str, types.ModuleType]:
    """Modules standing in for the parts of InternNav SAIN uses: ``internnav.agent.Agent`` with
    its registry (``agents``, ``register(name)`` refusing a taken name, ``init(cfg)`` building
    ``agents[cfg.model_name](cfg)``: internnav/agent/base.py), and the config classes
    (``AgentCfg``: internnav/configs/agent/__init__.py; ``EvalCfg``, ``EnvCfg``, ``TaskCfg``:
    internnav/configs/evaluator/__init__.py; pydantic models there, plain classes here)."""

    class Agent:
        agents: Dict[str, type] = {}

        def __init__(self, config: Any) -> None:
            self.config = config

        def step(self, obs: Any) -> Any:
            raise NotImplementedError

        def reset(self) -> None:
            raise NotImplementedError

        @classmethod
        def register(cls, agent_type: str) -> Callable[[type], type]:
            def add(agent_class: type) -> type:
                if agent_type in cls.agents:
                    raise ValueError(f"Agent {agent_type} already registered.")
                cls.agents[agent_type] = agent_class
                return agent_class

            return add

        @classmethod
        def init(cls, config: Any) -> Any:
            return cls.agents[config.model_name](config)

    class Cfg:
        """Keyword fields with defaults, like the pydantic models."""

        defaults: Dict[str, Any] = {}

        def __init__(self, **fields: Any) -> None:
            unknown = set(fields) - set(self.defaults)
            if unknown:
                raise TypeError(f"{type(self).__name__}: unknown fields {sorted(unknown)}")
            for key, default in self.defaults.items():
                setattr(self, key, fields.get(key, default() if callable(default) else default))

    class AgentCfg(Cfg):
        defaults = {"server_host": "localhost", "server_port": 8087, "model_name": None, "ckpt_path": None, "model_settings": dict}

    class EnvCfg(Cfg):
        defaults = {"env_type": None, "env_settings": dict}

    class TaskCfg(Cfg):
        defaults = {"task_name": None, "task_settings": None}

    class EvalCfg(Cfg):
        defaults = {"eval_type": None, "eval_settings": dict, "agent": None, "env": None, "task": None, "dataset": None}

    package = types.ModuleType("internnav")
    package.__path__ = []  # type: ignore[attr-defined]
    agent = types.ModuleType("internnav.agent")
    agent.Agent = Agent  # type: ignore[attr-defined]
    configs = types.ModuleType("internnav.configs")
    configs.__path__ = []  # type: ignore[attr-defined]
    configs_agent = types.ModuleType("internnav.configs.agent")
    configs_agent.AgentCfg = AgentCfg  # type: ignore[attr-defined]
    configs_evaluator = types.ModuleType("internnav.configs.evaluator")
    for cls in (AgentCfg, EnvCfg, TaskCfg, EvalCfg):
        setattr(configs_evaluator, cls.__name__, cls)
    return {
        "internnav": package,
        "internnav.agent": agent,
        "internnav.configs": configs,
        "internnav.configs.agent": configs_agent,
        "internnav.configs.evaluator": configs_evaluator,
    }


@pytest.fixture
def internnav(monkeypatch) -> types.ModuleType:
    """An importable stand-in for InternNav with an empty agent registry; returns
    ``internnav.agent``."""
    modules = _internnav_modules()
    for name, module in modules.items():
        monkeypatch.setitem(sys.modules, name, module)
    return modules["internnav.agent"]


def iign_eval_cfg(model_settings: Dict[str, Any], turn: int = 5, model_name: str = "sain") -> Any:
    """An eval config for the dialogue evaluator in the stand-in's classes."""
    from internnav.configs.agent import AgentCfg
    from internnav.configs.evaluator import EnvCfg, EvalCfg, TaskCfg

    return EvalCfg(
        eval_type="habitat_dialog",
        eval_settings={"turn": turn, "max_steps_per_episode": 500},
        agent=AgentCfg(model_name=model_name, model_settings={"dialog_enabled": True, **model_settings}),
        env=EnvCfg(env_type="habitat_vlln", env_settings={}),
        task=TaskCfg(task_name="instance_dialog"),
    )


# ---------------------------------------------------------------------------------------------
# InternNav's IIGN dialogue evaluator
# (internnav/habitat_extensions/vlln/habitat_dialog_evaluator.py, HabitatDialogEvaluator)
# ---------------------------------------------------------------------------------------------


def sim_sensors_of(camera: Dict[str, Any]) -> SimpleNamespace:
    """habitat's ``sim_sensors`` section for a built-in world camera table (rgbd_agent: RGB and
    depth sensors of one size and field of view at the camera height)."""
    position = [0.0, float(camera["sensor_height_m"]), 0.0]
    common = {"width": camera["width_px"], "height": camera["height_px"], "hfov": camera["hfov_deg"], "position": position}
    return SimpleNamespace(
        rgb_sensor=SimpleNamespace(**common),
        depth_sensor=SimpleNamespace(min_depth=camera["min_depth_m"], max_depth=camera["max_depth_m"], **common),
    )


def init_iign_agent(eval_cfg: Any, sim_sensors: Any, local_rank: int = 0) -> Any:
    """Builds the agent as the evaluator does. ``HabitatDialogEvaluator.__init__`` reads
    ``model_settings["dialog_enabled"]`` and ``eval_settings["turn"]`` and adds ``task`` (the
    task name) and ``sim_sensors_config`` (habitat's ``main_agent.sim_sensors``) to
    ``model_settings``; ``DistributedEvaluator.__init__`` (internnav/evaluator/distributed_base.py)
    adds ``local_rank`` and ``task_name`` and calls ``Agent.init(cfg.agent)``."""
    from internnav.agent import Agent

    settings = eval_cfg.agent.model_settings
    settings["dialog_enabled"]  # noqa: B018 - the evaluator fails without it
    eval_cfg.eval_settings["turn"]  # noqa: B018
    settings["task"] = eval_cfg.task.task_name
    settings["sim_sensors_config"] = sim_sensors
    settings["local_rank"] = local_rank
    settings["task_name"] = eval_cfg.task.task_name
    return Agent.init(eval_cfg.agent)


class InternNavEnv:
    """What the evaluator passes as ``env``: InternNav's ``HabitatVllnEnv``
    (internnav/habitat_extensions/vlln/habitat_vlln_env.py), whose habitat ``Env`` is ``_env``
    with the ``current_episode`` (``instruction.instruction_text``, ``object_category``,
    ``episode_id``) and ``episode_over``. ``expose_episode=False`` hides the episode."""

    def __init__(self, world: sain_nav.Env, expose_episode: bool = True) -> None:
        self.world = world
        episode = SimpleNamespace(
            episode_id=world.episode.episode_id,
            object_category=world.episode.target_category,
            instruction=SimpleNamespace(instruction_text=world.instruction),
        )
        self._env = SimpleNamespace(current_episode=episode if expose_episode else None, episode_over=False)


#: More questions than this in a row without an environment step fail the run (the real
#: evaluator would loop for ever).
MAX_ASKS_PER_STEP = 100


def run_iign_episode(
    agent: Any,
    world: sain_nav.Env,
    *,
    turn: int,
    start: Optional[HabitatStart] = None,
    npc: Optional[Callable[[str], Optional[str]]] = None,
    max_steps_per_episode: int = 500,
    expose_episode: bool = True,
) -> Dict[str, Any]:
    """One episode of ``HabitatDialogEvaluator.eval_action`` on a built-in world:

    - the instruction is the episode's ``instruction_text`` without its last character;
    - ``agent.reset(env)``, then ``agent.step(obs, env, info=info)`` with ``info`` holding
      ``step``, ``agent state``, ``episode_instruction``, ``output_path`` and ``info``, while
      the episode is not over and ``step <= max_steps_per_episode``;
    - actions 0-3 step the environment, then ``step`` counts and ``agent.messages`` is
      cleared; 7 does nothing and is not counted; 5 (look down, which the evaluator steps
      twice) fails the run, as SAIN never looks down;
    - for 6, the refusal "Sorry, you have reached the question limit. ..." once
      ``len(agent.dialogs) / 2 >= turn``, else the NPC's answer to ``agent.question`` (the
      world's oracle unless ``npc``), "Sorry, I can not answer your question now." for
      ``None``; written into the same observation dict as ``obs["npc_answer"]``, no step.

    Observations are habitat's (see :func:`habitat_observation`)."""
    camera = world.config["camera"]
    habitat_camera = HabitatCamera(camera["min_depth_m"], camera["max_depth_m"], camera["hfov_deg"], camera["sensor_height_m"])
    if start is not None:
        assert world.config["odometry_precision"] == "float64" and world.config.get("habitat_start") is None, (
            "habitat's GPS is computed from the exact pose: give the world float64 odometry"
        )
    env = InternNavEnv(world, expose_episode)
    answer_of = npc if npc is not None else world.ask
    observation = world.reset()
    obs = habitat_observation(observation, habitat_camera, start)
    instruction = world.instruction[:-1]
    agent.reset(env)
    step_id = 0
    asks_in_a_row = 0
    actions: List[int] = []
    while not world.done and step_id <= max_steps_per_episode:
        position = start.agent_state(observation["odom_pose"])[0] if start is not None else np.zeros(3, np.float32)
        info = {
            "step": step_id,
            "agent state": SimpleNamespace(position=position),
            "episode_instruction": instruction,
            "output_path": "",
            "info": {},
        }
        action = agent.step(obs, env, info=info)
        actions.append(action)
        if action in (0, 1, 2, 3):
            observation = world.step(action)
            obs = habitat_observation(observation, habitat_camera, start)
            env._env.episode_over = world.done
            asks_in_a_row = 0
        elif action == 5:
            raise AssertionError("SAIN never looks down")
        elif action == 6:
            asks_in_a_row += 1
            assert asks_in_a_row <= MAX_ASKS_PER_STEP, "the agent asks without end"
            question = agent.question
            assert isinstance(question, str) and question
            if len(agent.dialogs) / 2 >= turn:
                answer = INTERNNAV_QUESTION_LIMIT_ANSWER
            else:
                answer = answer_of(question)
            if answer is None:
                answer = INTERNNAV_NO_ANSWER
            obs["npc_answer"] = answer
            continue
        elif action == 7:
            continue
        else:
            raise ValueError(f"Invalid action {action}!")
        step_id += 1
        agent.messages = []
    return {"actions": actions, "log": world.log(), "metrics": world.metrics(), "instruction_given": instruction}


def run_iign_evaluator(
    eval_cfg: Any,
    world: sain_nav.Env,
    *,
    start: Optional[HabitatStart] = None,
    local_rank: int = 0,
    **episode: Any,
) -> Dict[str, Any]:
    """The evaluator on one episode: the agent built from ``eval_cfg`` through ``Agent.init``
    (:func:`init_iign_agent`), then :func:`run_iign_episode` with ``eval_settings["turn"]``;
    the result holds the ``agent`` too."""
    agent = init_iign_agent(eval_cfg, sim_sensors_of(world.config["camera"]), local_rank)
    result = run_iign_episode(agent, world, turn=eval_cfg.eval_settings["turn"], start=start, **episode)
    result["agent"] = agent
    return result


# ---------------------------------------------------------------------------------------------
# habitat-lab's ObjectNav benchmark (habitat/core/benchmark.py, Benchmark.local_evaluate)
# ---------------------------------------------------------------------------------------------


def run_habitat_benchmark(
    agent: Any, env: sain_nav.Env, camera: HabitatCamera, goal_index: int, pose_dtype: Any = np.float64
) -> Dict[str, Any]:
    """Drives ``agent`` as habitat-lab's ``Benchmark.local_evaluate`` does: ``reset()``, then
    ``act(observations)`` until the episode is over."""
    agent.reset()
    observation = env.reset()
    while not observation["done"]:
        obs = to_habitat_observation(observation, camera, pose_dtype)
        obs["objectgoal"] = np.array([goal_index], dtype=np.int64)
        action = agent.act(obs)
        assert action in (0, 1, 2, 3), action
        observation = env.step(action)
    return {"log": env.log(), "metrics": env.metrics()}
