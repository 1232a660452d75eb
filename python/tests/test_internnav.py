"""SAIN in InternNav: the registration, the example eval config, the one question cap, device
and local rank, the instruction, the evaluator's answers, construction errors, and the
habitat GPS double against numpy-quaternion."""

import importlib.util
import math
import shutil
import sys
import types
import warnings
from pathlib import Path

import numpy as np
import pytest

import sain_nav
from sain_nav.adapters import INTERNNAV_NO_ANSWER, INTERNNAV_QUESTION_LIMIT_ANSWER, SainDialogAgent
from sain_nav.adapters import internnav as sain_internnav

from conftest import (
    HABITAT_STARTS,
    HabitatStart,
    iign_eval_cfg,
    init_iign_agent,
    q_inverse,
    q_multiply,
    q_rotate,
    run_iign_episode,
    run_iign_evaluator,
    sim_sensors_of,
)

DOCS = Path(__file__).resolve().parents[2] / "docs" / "internnav"
IIGN_WORLD = {"max_questions": 5}


class NoDetections:
    def detect(self, rgb, request):
        return []


class SilentVlm:
    """A VLM that answers nothing: each call fails and takes its fallback."""


MODELS = {"perception": NoDetections(), "vlm": SilentVlm()}


def _blank_observation():
    """A grey 160x120 habitat observation at the start pose."""
    return {
        "rgb": np.full((120, 160, 3), 90, np.uint8),
        "depth": np.full((120, 160, 1), 0.4, np.float32),
        "gps": np.zeros(2, np.float32),
        "compass": np.zeros(1, np.float32),
    }


def _load_eval_cfg(path):
    """The config module's ``eval_cfg``, loaded as InternNav's scripts/eval/eval.py
    (``load_eval_cfg``) does: the file executed as a module."""
    spec = importlib.util.spec_from_file_location("eval_config_module", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.eval_cfg


# --- registration ------------------------------------------------------------------------------


def test_importing_sain_nav_does_not_import_internnav():
    import subprocess

    code = "import sys, sain_nav, sain_nav.adapters, sain_nav.adapters.internnav; print('internnav' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_register_without_internnav_names_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "internnav", None)
    monkeypatch.setitem(sys.modules, "internnav.agent", None)
    with pytest.raises(ImportError, match="needs InternNav importable"):
        sain_internnav.register()


def test_register_adds_sain_to_the_registry_once(internnav):
    cls = sain_internnav.register()
    assert internnav.Agent.agents["sain"] is cls
    assert issubclass(cls, internnav.Agent) and issubclass(cls, SainDialogAgent)
    assert sain_internnav.register() is cls
    other = sain_internnav.register("sain-d")
    assert internnav.Agent.agents["sain-d"] is other

    @internnav.Agent.register("dialog")
    class DialogAgent(internnav.Agent):
        pass

    with pytest.raises(ValueError, match="already has an agent named 'dialog'"):
        sain_internnav.register("dialog")
    with pytest.raises(ValueError, match="non-empty string"):
        sain_internnav.register("")


def test_agent_init_builds_sain_with_what_the_evaluator_adds(internnav):
    sain_internnav.register()
    camera = {"width_px": 640, "height_px": 480, "hfov_deg": 79.0, "sensor_height_m": 0.88, "min_depth_m": 0.5, "max_depth_m": 5.0}
    agent = init_iign_agent(iign_eval_cfg({"models": MODELS}), sim_sensors_of(camera), local_rank=3)
    assert isinstance(agent, internnav.Agent)
    assert agent.task == agent.task_name == "instance_dialog"
    assert agent.local_rank == 3 and agent.device == "cpu"
    assert (agent.camera.min_depth_m, agent.camera.max_depth_m, agent.camera.camera_height_m) == (0.5, 5.0, 0.88)
    assert agent.max_questions == 5


# --- the example eval config -------------------------------------------------------------------


def test_the_example_eval_config_registers_and_builds_sain(internnav, tmp_path, monkeypatch):
    """docs/internnav/sain_eval_cfg.py, loaded as eval.py loads a config, from an InternNav
    root holding docs/internnav/sain-models.toml: it registers SAIN, shares the cap, holds
    every key the dialogue evaluator reads, and ``Agent.init`` builds the agent from it."""
    shutil.copy(DOCS / "sain-models.toml", tmp_path / "sain-models.toml")
    monkeypatch.chdir(tmp_path)
    eval_cfg = _load_eval_cfg(DOCS / "sain_eval_cfg.py")
    assert "sain" in internnav.Agent.agents and eval_cfg.agent.model_name == "sain"
    assert eval_cfg.eval_type == "habitat_dialog" and eval_cfg.env.env_type == "habitat_vlln"
    # HabitatDialogEvaluator.__init__ and eval_action read these.
    for key in ("epoch", "max_steps_per_episode", "scene_summary", "output_path", "turn", "save_video",
                "model_name", "openai_api_key", "base_url", "eval_split"):
        assert key in eval_cfg.eval_settings, key
    assert eval_cfg.agent.model_settings["dialog_enabled"] is True
    assert "habitat_config_path" in eval_cfg.env.env_settings and eval_cfg.task.task_name
    assert eval_cfg.agent.model_settings["turn"] == eval_cfg.eval_settings["turn"] == 5
    camera = sain_nav.Env(sain_nav.generate(1, seed=3)[0]).config["camera"]
    agent = init_iign_agent(eval_cfg, sim_sensors_of(camera))
    assert type(agent) is internnav.Agent.agents["sain"]
    assert agent.max_questions == 5 and agent.config == "sain-models.toml"


# --- the question cap --------------------------------------------------------------------------


def test_link_question_cap_makes_the_evaluators_turn_the_agents(internnav):
    eval_cfg = sain_internnav.link_question_cap(iign_eval_cfg({}, turn=2))
    assert eval_cfg.agent.model_settings["turn"] == 2
    eval_cfg = iign_eval_cfg({"max_questions": 3})
    del eval_cfg.eval_settings["turn"]
    sain_internnav.link_question_cap(eval_cfg)
    assert eval_cfg.eval_settings["turn"] == eval_cfg.agent.model_settings["turn"] == 3
    eval_cfg = iign_eval_cfg({})
    del eval_cfg.eval_settings["turn"]
    assert sain_internnav.link_question_cap(eval_cfg).eval_settings["turn"] == 5
    with pytest.raises(ValueError, match=r"eval_settings\['turn'\] = 2 but model_settings\['max_questions'\] = 4"):
        sain_internnav.link_question_cap(iign_eval_cfg({"max_questions": 4}, turn=2))
    with pytest.raises(ValueError, match="whole number"):
        sain_internnav.link_question_cap(iign_eval_cfg({}, turn="2"))
    with pytest.raises(ValueError, match="eval_settings: expected a dict"):
        sain_internnav.link_question_cap(object())


def test_a_cap_of_two_is_planned_for_and_never_refused(internnav, episodes):
    """``turn = 2``: the agent plans with 2 questions, asks at most 2, the evaluator refuses
    none, and the run equals the native one with a world cap of 2."""
    sain_internnav.register()
    capped = {"max_questions": 2}
    start = HABITAT_STARTS[0]
    asked = 0
    for episode in episodes[:2]:
        world = sain_nav.Env(episode, capped)
        eval_cfg = sain_internnav.link_question_cap(iign_eval_cfg({"agent_factory": lambda: world.agent("sain-d")}, turn=2))
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            result = run_iign_evaluator(eval_cfg, world, start=start)
        agent = result["agent"]
        assert agent.max_questions == 2 and agent.questions_asked <= 2
        assert INTERNNAV_QUESTION_LIMIT_ANSWER not in [d["message"] for d in agent.dialogs]
        native = sain_nav.run_native(episode, "sain-d", {**capped, **start.world_config()})
        assert result["log"] == native["log"], episode.episode_id
        asked += agent.questions_asked
    assert asked > 0


def test_the_adapters_own_agent_gets_the_cap(internnav):
    sain_internnav.register()
    eval_cfg = sain_internnav.link_question_cap(iign_eval_cfg({"models": MODELS}, turn=2))
    agent = init_iign_agent(eval_cfg, None)
    agent.reset(None)
    action = agent.step(_blank_observation(), None, info={"step": 0, "episode_instruction": "Search for the bed"})
    assert action in (0, 1, 2, 3, 6)
    assert agent.agent.config["dialogue"]["budget"]["total"] == 2


def test_an_agent_factory_above_the_cap_is_refused_at_the_first_step(internnav, episodes):
    sain_internnav.register()
    world = sain_nav.Env(episodes[0], IIGN_WORLD)  # its agents may ask 5
    eval_cfg = sain_internnav.link_question_cap(iign_eval_cfg({"agent_factory": lambda: world.agent("sain-d")}, turn=2))
    with pytest.raises(ValueError, match=r"may ask up to 5 questions, but the cap is 2 \(model_settings\['turn'\]\)"):
        run_iign_evaluator(eval_cfg, world)
    unbounded = sain_nav.Env(episodes[0])
    eval_cfg = iign_eval_cfg({"agent_factory": lambda: unbounded.agent("sain-d")})
    with pytest.raises(ValueError, match="may ask any number of questions"):
        run_iign_evaluator(eval_cfg, unbounded)


def test_an_unshared_lower_turn_is_refused_by_the_evaluator_and_warned(internnav, episodes):
    """The evaluator's ``turn = 2`` not shared with the agent (its cap stays 5): the third
    question gets the evaluator's refusal, and the adapter warns once."""
    sain_internnav.register()
    world = sain_nav.Env(episodes[0], IIGN_WORLD)  # natively 3 questions
    eval_cfg = iign_eval_cfg({"agent_factory": lambda: world.agent("sain-d")}, turn=2)
    with pytest.warns(RuntimeWarning, match=r"refused question 3 .* cap is 5 \(the default\)") as caught:
        result = run_iign_evaluator(eval_cfg, world)
    assert len([w for w in caught if issubclass(w.category, RuntimeWarning)]) == 1
    answers = [d["message"] for d in result["agent"].dialogs[1::2]]
    assert len(answers) > 2 and set(answers[2:]) == {INTERNNAV_QUESTION_LIMIT_ANSWER}


def test_conflicting_caps_are_refused():
    with pytest.raises(ValueError, match=r"more than once.*turn'\] = 2.*max_questions'\] = 5"):
        SainDialogAgent({"model_settings": {"turn": 2, "max_questions": 5, "models": MODELS}})
    with pytest.raises(ValueError, match=r"max_questions= = 3"):
        SainDialogAgent({"model_settings": {"turn": 2, "models": MODELS}}, max_questions=3)
    with pytest.raises(ValueError, match="turn'] must be a whole number"):
        SainDialogAgent({"model_settings": {"turn": -1, "models": MODELS}})
    assert SainDialogAgent({"model_settings": {"turn": 2, "max_questions": 2, "models": MODELS}}).max_questions == 2


# --- device and local rank ---------------------------------------------------------------------


def test_device_follows_local_rank_when_torch_sees_a_gpu(monkeypatch):
    settings = {"models": MODELS, "local_rank": 1}
    assert SainDialogAgent({"model_settings": settings}).device == "cpu"
    torch = types.ModuleType("torch")
    torch.cuda = types.SimpleNamespace(is_available=lambda: True)
    monkeypatch.setitem(sys.modules, "torch", torch)
    agent = SainDialogAgent({"model_settings": settings})
    assert agent.local_rank == 1 and agent.device == "cuda:1"
    assert SainDialogAgent({"model_settings": {**settings, "device": "cpu"}}).device == "cpu"
    torch.cuda = types.SimpleNamespace(is_available=lambda: False)
    assert SainDialogAgent({"model_settings": settings}).device == "cpu"
    with pytest.raises(ValueError, match="local_rank must be a whole number"):
        SainDialogAgent({"model_settings": {**settings, "local_rank": "0"}})


# --- the instruction and the evaluator's answers -----------------------------------------------


def test_without_the_episode_the_agent_gets_the_truncated_instruction(internnav, episodes):
    """When the environment does not show the episode, the agent gets the evaluator's
    instruction as given (without its last character) and the run still equals the native
    one."""
    sain_internnav.register()
    episode = episodes[0]
    world = sain_nav.Env(episode, IIGN_WORLD)
    eval_cfg = iign_eval_cfg({"agent_factory": lambda: world.agent("sain-d")})
    result = run_iign_evaluator(eval_cfg, world, expose_episode=False)
    assert result["agent"].instruction == episode.instruction[:-1]
    assert result["log"] == sain_nav.run_native(episode, "sain-d", IIGN_WORLD)["log"]


def test_a_missing_npc_answer_reaches_the_agent_as_the_evaluators_text(internnav, episodes):
    sain_internnav.register()
    world = sain_nav.Env(episodes[0], IIGN_WORLD)
    eval_cfg = iign_eval_cfg({"agent_factory": lambda: world.agent("sain-d")})
    result = run_iign_evaluator(eval_cfg, world, npc=lambda question: None)
    answers = [d["message"] for d in result["agent"].dialogs[1::2]]
    assert answers and set(answers) == {INTERNNAV_NO_ANSWER}
    assert world.done


def test_one_agent_serves_episodes_in_turn(internnav, episodes):
    """The evaluator builds the agent once and resets it per episode."""
    sain_internnav.register()
    current = {}
    eval_cfg = iign_eval_cfg({"agent_factory": lambda: current["world"].agent("sain-d")})
    camera = sain_nav.Env(episodes[0]).config["camera"]
    agent = init_iign_agent(eval_cfg, sim_sensors_of(camera))
    for episode in episodes[:2]:
        current["world"] = sain_nav.Env(episode, IIGN_WORLD)
        result = run_iign_episode(agent, current["world"], turn=5, start=HABITAT_STARTS[1])
        native = sain_nav.run_native(episode, "sain-d", {**IIGN_WORLD, **HABITAT_STARTS[1].world_config()})
        assert result["log"] == native["log"]
        assert agent.instruction == episode.instruction


# --- construction errors -----------------------------------------------------------------------


def test_construction_names_the_missing_model_set(tmp_path):
    with pytest.raises(ValueError, match="SainDialogAgent has no perception backend"):
        SainDialogAgent()
    with pytest.raises(ValueError, match=r"no vlm backend: pass models=\{'vlm'.*model_settings\['models'\]"):
        SainDialogAgent({"model_settings": {"models": {"perception": NoDetections()}}})
    with pytest.raises(ValueError, match="cannot build its agent.*cannot read"):
        SainDialogAgent({"model_settings": {"config": str(tmp_path / "missing.toml")}})
    builtin = tmp_path / "builtin.toml"
    builtin.write_text('[models]\nperception = "builtin"\nvlm = "builtin"\n')
    with pytest.raises(ValueError, match=r"cannot build its agent.*perception = \"builtin\""):
        SainDialogAgent({"model_settings": {"config": str(builtin)}})
    with pytest.raises(ValueError, match="unknown variant"):
        SainDialogAgent(variant="sain-x", models=MODELS)
    with pytest.raises(ValueError, match="models: unknown keys"):
        SainDialogAgent(models={"detector": NoDetections()})
    with pytest.raises(ValueError, match="agent_factory must be callable"):
        SainDialogAgent({"model_settings": {"agent_factory": "sain-d"}})
    with pytest.raises(ValueError, match="model_settings: expected a dict"):
        SainDialogAgent(types.SimpleNamespace(model_settings=["variant"]))
    assert SainDialogAgent({"model_settings": {"config": str(DOCS / "sain-models.toml")}}).variant == "sain-d"


def test_bad_observations_are_named():
    agent = SainDialogAgent(models=MODELS)
    agent.reset(None)
    with pytest.raises(ValueError, match="obs: expected a dict"):
        agent.step([1, 2, 3])
    with pytest.raises(ValueError, match=r"info\['step'\] must be a whole number"):
        agent.step(_blank_observation(), None, info={"step": -1})
    with pytest.raises(ValueError, match="no instruction"):
        agent.step(_blank_observation(), None, info={"step": 0})


# --- the habitat GPS double against numpy-quaternion ------------------------------------------


def test_the_gps_double_is_habitats_arithmetic_in_numpy_quaternion():
    """The double's quaternion products equal numpy-quaternion's to the bit, and its GPS and
    compass equal habitat-lab's sensor code written with numpy-quaternion, from the same
    float32 agent state."""
    quaternion = pytest.importorskip("quaternion")
    rng = np.random.default_rng(5)
    for _ in range(200):
        a, b = rng.normal(size=4), rng.normal(size=4)
        qa, qb = quaternion.quaternion(*a), quaternion.quaternion(*b)
        assert q_multiply(tuple(a), tuple(b)) == tuple(quaternion.as_float_array(qa * qb))
        assert q_inverse(tuple(a)) == tuple(quaternion.as_float_array(qa.inverse()))
        v = rng.normal(size=3).astype(np.float32)
        vq = quaternion.quaternion(0, 0, 0, 0)
        vq.imag = v
        assert q_rotate(tuple(a), v) == tuple((qa * vq * qa.inverse()).imag)
    starts = HABITAT_STARTS + [HabitatStart((rng.uniform(-50, 50), 0.3, rng.uniform(-50, 50)), rng.uniform(-3, 3)) for _ in range(5)]
    for start in starts:
        for _ in range(100):
            relative = (rng.uniform(-15, 15), rng.uniform(-15, 15), rng.uniform(-math.pi, math.pi))
            position, rotation = start.agent_state(relative)
            rotation_world_agent = quaternion.quaternion(*rotation)
            rotation_world_start = quaternion.quaternion(0, 0, 0, 0)
            rotation_world_start.real = math.cos(start.yaw_rad / 2)
            rotation_world_start.imag = [0.0, math.sin(start.yaw_rad / 2), 0.0]
            origin = np.array(start.position_m, dtype=np.float32)
            delta = quaternion.quaternion(0, 0, 0, 0)
            delta.imag = position - origin
            quat = rotation_world_start.inverse()
            local = (quat * delta * quat.inverse()).imag
            gps = np.array([-local[2], local[0]], dtype=np.float32)
            relative_rotation = rotation_world_agent.inverse() * rotation_world_start
            forward = quaternion.quaternion(0, 0, 0, -1)
            heading = (relative_rotation * forward * relative_rotation.inverse()).imag
            compass = np.array([np.arctan2(heading[0], -heading[2])], dtype=np.float32)
            double_gps, double_compass = start.gps_compass(relative)
            assert double_gps.tobytes() == gps.tobytes() and double_compass.tobytes() == compass.tobytes()


def test_the_native_world_reports_the_doubles_gps(episodes):
    """``[world] habitat_start``: the native world's odometry is exactly the GPS and compass
    the double computes from the same pose, step by step, at every start."""
    for start in HABITAT_STARTS:
        exact = sain_nav.Env(episodes[1], IIGN_WORLD)
        native = sain_nav.Env(episodes[1], {**IIGN_WORLD, **start.world_config()})
        observations = [(exact.reset(), native.reset())]
        for step in range(30):
            action = exact.expert_action() or "turn_left"
            observations.append((exact.step(action), native.step(action)))
            if exact.done:
                break
        for by_pose, by_world in observations:
            gps, compass = start.gps_compass(by_pose["odom_pose"])
            assert tuple(by_world["odom_pose"]) == (float(gps[0]), -float(gps[1]), float(compass[0])), start


def test_habitat_start_keys_are_checked(episodes):
    with pytest.raises(ValueError, match="habitat_start needs odometry_precision"):
        sain_nav.Env(episodes[0], {"habitat_start": {"position_m": [1.0, 0.0, 2.0], "yaw_rad": 0.5}})
    with pytest.raises(ValueError, match="habitat_start.yaw_rad"):
        sain_nav.Env(episodes[0], {"habitat_start": {"position_m": [1.0, 0.0, 2.0], "yaw_rad": float("nan")},
                                   "odometry_precision": "float32"})
    with pytest.raises(ValueError, match="habitat_start.position_m"):
        sain_nav.Env(episodes[0], {"habitat_start": {"position_m": [1.0, 2.0], "yaw_rad": 0.0}, "odometry_precision": "float32"})
