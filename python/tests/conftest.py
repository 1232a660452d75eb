"""Shared fixtures: a short built-in episode set and stand-ins for the two evaluators."""

from __future__ import annotations

from typing import Any, Dict, List

import numpy as np
import pytest

import sain_nav
from sain_nav.adapters import HabitatCamera, to_habitat_observation

# The public evaluator's canned reply after the question cap.
REFUSAL = "Sorry, I cannot answer more questions."


@pytest.fixture(scope="session")
def episodes() -> List[sain_nav.Episode]:
    """Four seeded episodes (two houses), short enough for whole runs in tests."""
    return sain_nav.generate(4, seed=7, config={"episodes_per_house": 2, "max_start_distance_m": 8.0})


def run_iign_evaluator(
    agent: Any, env: sain_nav.Env, camera: HabitatCamera, max_turns: int = 5, pose_dtype: Any = np.float64
) -> Dict[str, Any]:
    """Drives ``agent`` as InternNav's IIGN dialogue evaluator does, on the built-in world:
    observation dicts in habitat's formats, ``reset(env)``, ``step(obs, env, info=info)``,
    action 6 answered through ``agent.question`` and ``obs["npc_answer"]`` without an
    environment step, a refusal after ``max_turns`` question/answer pairs. GPS and compass
    are float64 unless ``pose_dtype`` says otherwise (see ``test_adapters``)."""
    agent.reset(env)
    observation = env.reset()
    obs = to_habitat_observation(observation, camera, pose_dtype)
    step = 0
    actions: List[int] = []
    while not observation["done"]:
        info = {"step": step, "episode_instruction": env.instruction}
        action = agent.step(obs, env, info=info)
        actions.append(action)
        if action == 6:
            question = agent.question
            assert isinstance(question, str) and question
            answer = REFUSAL if len(agent.dialogs) // 2 >= max_turns else env.ask(question)
            obs = dict(obs)
            obs["npc_answer"] = answer
            continue
        if action in (5, 7):
            raise AssertionError(f"SAIN never looks down or idles, got action {action}")
        assert action in (0, 1, 2, 3), action
        observation = env.step(action)
        obs = to_habitat_observation(observation, camera, pose_dtype)
        assert agent.messages == [], "messages are reset after each environment step"
        step += 1
    return {"actions": actions, "log": env.log(), "metrics": env.metrics()}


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
