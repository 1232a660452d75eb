"""The Gymnasium wrapper."""

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from sain_nav.gym import SainNavEnv  # noqa: E402


def test_spaces_and_an_expert_episode(episodes):
    env = SainNavEnv(episodes)
    obs, info = env.reset(options={"index": 1})
    assert env.observation_space.contains(obs)
    assert info["instruction"].startswith("Search for the ")
    assert isinstance(env.ask("What does it look like?"), str)
    total = 0.0
    for _ in range(500):
        expert = env.env.expert_action()
        action = {"stop": 0, "forward": 1, "turn_left": 2, "turn_right": 3}[expert or "stop"]
        obs, reward, terminated, truncated, info = env.step(action)
        total += reward
        assert env.observation_space.contains(obs)
        if terminated or truncated:
            break
    assert terminated and not truncated
    assert total == 1.0 and info["metrics"]["success"]


def test_passes_gymnasiums_checker(episodes):
    import warnings

    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(SainNavEnv(episodes[:2]), skip_render_check=True)
    # The checker's warnings point at real defects of a space or of reset/step.
    assert [str(w.message) for w in caught] == []


def test_step_limit_truncates(episodes):
    env = SainNavEnv(episodes[:1], config={"max_steps": 3})
    env.reset()
    results = [env.step(2) for _ in range(3)]
    assert results[-1][3] is True and results[-1][2] is False
    assert results[-1][1] == 0.0
    with pytest.raises(ValueError):
        env.step(7)
