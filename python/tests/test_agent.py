"""The Agent class: construction, the step API, input checks."""

import numpy as np
import pytest

import sain_nav


def test_variants_are_the_papers_presets():
    names = sain_nav.variants()
    assert names[:5] == ["fbe", "vlfm", "sain-d0", "sain-d1", "sain-d"]
    assert "no-vqa-filter" in names


def test_unknown_variant_and_unknown_setting_are_value_errors():
    with pytest.raises(ValueError, match="unknown variant"):
        sain_nav.Agent("sain-x", perception=object(), vlm=object())
    with pytest.raises(ValueError, match="no_such_key"):
        sain_nav.Agent("sain-d", {"dialogue": {"no_such_key": 1}}, perception=object(), vlm=object())


def test_standalone_agent_needs_a_perception_backend():
    with pytest.raises(ValueError, match="no perception backend"):
        sain_nav.Agent("sain-d")


def test_config_dict_and_toml_file_are_laid_over_the_preset(tmp_path):
    agent = sain_nav.Agent("sain-d", {"dialogue": {"budget": {"total": 2}}}, perception=object(), vlm=object())
    assert agent.config["dialogue"]["budget"]["total"] == 2
    assert agent.config["dialogue"]["budget"]["information"] == 1
    path = tmp_path / "agent.toml"
    path.write_text("[dialogue.budget]\nroute = 3\n")
    agent = sain_nav.Agent("sain-d", str(path), perception=object(), vlm=object())
    assert agent.config["dialogue"]["budget"]["route"] == 3


def test_env_agent_steps_on_env_observations(episodes):
    env = sain_nav.Env(episodes[0])
    agent = env.agent("sain-d")
    agent.reset(env.instruction)
    obs = env.reset()
    out = agent.step(obs["rgb"], obs["depth_m"], obs["odom_from_camera"], obs["intrinsics"])
    assert out["action"] in ("forward", "turn_left", "turn_right", "stop", "ask")
    assert out["trace"]["step_index"] == 0
    if out["action"] == "ask":
        assert isinstance(out["question"], str) and out["question"]
    else:
        assert out["question"] is None


def test_wrong_dtype_or_shape_is_a_value_error(episodes):
    env = sain_nav.Env(episodes[0])
    agent = env.agent("sain-d")
    agent.reset(env.instruction)
    obs = env.reset()
    pose = obs["odom_pose"]
    with pytest.raises(ValueError, match="rgb: expected a numpy array of dtype uint8"):
        agent.step(obs["rgb"].astype(np.float32), obs["depth_m"], odom_pose=pose)
    with pytest.raises(ValueError, match="rgb"):
        agent.step(obs["rgb"][:, :, :2], obs["depth_m"], odom_pose=pose)
    with pytest.raises(ValueError, match="depth_m: expected a numpy array of dtype float32"):
        agent.step(obs["rgb"], obs["depth_m"].astype(np.float64), odom_pose=pose)
    with pytest.raises(ValueError, match="depth_m is"):
        agent.step(obs["rgb"], obs["depth_m"][:100], odom_pose=pose)
    with pytest.raises(ValueError, match="odom_from_camera"):
        agent.step(obs["rgb"], obs["depth_m"], np.eye(3))
    with pytest.raises(ValueError, match="give odom_from_camera"):
        agent.step(obs["rgb"], obs["depth_m"])
    with pytest.raises(ValueError, match="rgb"):
        agent.step([[1, 2, 3]], obs["depth_m"], odom_pose=pose)
    # The agent still works after the refused calls.
    assert agent.act(obs)["action"] in ("forward", "turn_left", "turn_right", "stop", "ask")


def test_step_before_reset_is_an_error(episodes):
    env = sain_nav.Env(episodes[0])
    agent = env.agent("fbe")
    obs = env.reset()
    with pytest.raises(sain_nav.SainError, match="before reset"):
        agent.act(obs)


def test_non_contiguous_arrays_are_accepted(episodes):
    env = sain_nav.Env(episodes[0])
    agent = env.agent("fbe")
    agent.reset(env.instruction)
    obs = env.reset()
    rgb = np.asfortranarray(obs["rgb"])
    assert not rgb.flags["C_CONTIGUOUS"]
    out = agent.step(rgb, obs["depth_m"], obs["odom_from_camera"], obs["intrinsics"])
    assert out["action"] in ("forward", "turn_left", "turn_right", "stop")


def test_max_questions_caps_the_budget(tmp_path):
    path = tmp_path / "agent.toml"
    path.write_text("[dialogue.budget]\ntotal = 9\n")
    agent = sain_nav.Agent("sain-d", str(path), perception=object(), vlm=object(), max_questions=5)
    assert agent.config["dialogue"]["budget"]["total"] == 5
    agent = sain_nav.Agent("sain-d", {"dialogue": {"budget": {"total": 2}}}, perception=object(), vlm=object(), max_questions=5)
    assert agent.config["dialogue"]["budget"]["total"] == 2
