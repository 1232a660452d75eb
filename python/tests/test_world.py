"""The built-in world from Python: episodes, the environment, metrics, the native run."""

import numpy as np
import pytest

import sain_nav


def test_generation_is_seeded(episodes):
    again = sain_nav.generate(4, seed=7, config={"episodes_per_house": 2, "max_start_distance_m": 8.0})
    assert [e.to_dict() for e in again] == [e.to_dict() for e in episodes]
    other = sain_nav.generate(4, seed=8, config={"episodes_per_house": 2, "max_start_distance_m": 8.0})
    assert [e.episode_id for e in other] == [e.episode_id for e in episodes]
    assert [e.house_seed for e in other] != [e.house_seed for e in episodes]


def test_save_and_load_round_trip(tmp_path, episodes):
    path = tmp_path / "episodes.jsonl.gz"
    sain_nav.save(str(path), episodes)
    loaded = sain_nav.load(str(path))
    assert [e.to_dict() for e in loaded] == [e.to_dict() for e in episodes]
    assert sain_nav.Episode.from_dict(episodes[0].to_dict()).episode_id == episodes[0].episode_id


def test_built_in_ci_set():
    ci = sain_nav.eval_set("ci")
    assert len(ci) == 20
    with pytest.raises(ValueError, match="unknown episode set"):
        sain_nav.eval_set("nope")


def test_observation_formats(episodes):
    env = sain_nav.Env(episodes[0])
    obs = env.reset()
    assert obs["rgb"].shape == (480, 640, 3) and obs["rgb"].dtype == np.uint8
    assert obs["depth_m"].shape == (480, 640) and obs["depth_m"].dtype == np.float32
    assert 0.0 <= float(obs["depth_m"].min()) and float(obs["depth_m"].max()) <= 10.0
    assert obs["odom_from_camera"].shape == (4, 4)
    assert obs["odom_pose"] == (0.0, 0.0, 0.0)
    assert obs["intrinsics"]["width_px"] == 640
    assert obs["answer"] is None and obs["frame_id"] == 0 and obs["done"] is False
    # The camera sits at the sensor height, looking along +x of the odometry frame.
    np.testing.assert_allclose(obs["odom_from_camera"][:3, 3], [0.0, 0.0, 1.25])
    np.testing.assert_allclose(obs["odom_from_camera"][:3, 2], [1.0, 0.0, 0.0], atol=1e-12)


def test_step_ask_and_metrics(episodes):
    env = sain_nav.Env(episodes[0], {"max_steps": 5})
    obs = env.step("turn_left")
    assert obs["frame_id"] == 1 and obs["step_index"] == 1
    assert obs["odom_pose"][2] == pytest.approx(np.deg2rad(30))
    answer = env.ask("What does it look like?")
    assert isinstance(answer, str) and answer
    obs = env.step({"action": "ask", "question": "Which way should I go?"})
    assert obs["answer"] and obs["frame_id"] == 1 and obs["step_index"] == 1
    for action in ("forward", 2, "right"):
        obs = env.step(action)
    assert not obs["done"]
    obs = env.step("stop")
    assert obs["done"] and env.done
    metrics = env.metrics()
    assert metrics["steps"] == 5
    assert metrics["questions"]["information"] + metrics["questions"]["route"] >= 1
    assert len(env.log()["dialogue"]) == 2
    with pytest.raises(sain_nav.SainError, match="ended"):
        env.step("forward")


def test_bad_actions_and_settings_are_value_errors(episodes):
    env = sain_nav.Env(episodes[0])
    for bad in ("jump", 9, {"action": "ask"}, 1.5):
        with pytest.raises(ValueError):
            env.step(bad)
    with pytest.raises(ValueError, match="no_such"):
        sain_nav.Env(episodes[0], {"no_such": 1})


def test_expert_reaches_the_goal(episodes):
    env = sain_nav.Env(episodes[1])
    obs = env.reset()
    while not obs["done"]:
        obs = env.step(env.expert_action() or "stop")
    assert env.metrics()["success"] is True


def test_python_loop_equals_the_native_run(episodes):
    for episode in episodes[:2]:
        env = sain_nav.Env(episode)
        agent = env.agent("sain-d")
        agent.reset(env.instruction)
        obs = env.reset()
        while not obs["done"]:
            obs = env.step(agent.act(obs))
        native = sain_nav.run_native(episode, "sain-d")
        assert env.log() == native["log"]
        assert env.metrics() == native["metrics"]
        assert agent.model_calls == native["model_calls"]
