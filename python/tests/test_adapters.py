"""Both adapters driven through whole episodes in the evaluators' formats, compared with the
same episodes run natively.

The observation dicts are habitat's (uint8 RGB, float32 depth normalised over the sensor
range, GPS ``[forward, right]``, compass). The IIGN equality runs with habitat's GPS and
compass, computed as habitat does from float32 world positions at starts away from the origin
(see ``conftest.HabitatStart``), against a native run whose world reports the same
(``habitat_start`` with ``odometry_precision = "float32"``), and with float64 against the
default native run. The ObjectNav one runs with the pose rounded to float32 against
``odometry_precision = "float32"``, and with float64. The pose at float32 (about 1e-6 m)
flips a near-tie in the planner now and then, so each adapter run is compared with the native
run that reads the same odometry.
"""

import numpy as np
import pytest

import sain_nav
from sain_nav.adapters import (
    HabitatCamera,
    SainDialogAgent,
    SainObjectNavAgent,
    from_habitat_observation,
    to_habitat_observation,
)

from conftest import HABITAT_STARTS, HabitatStart, iign_eval_cfg, run_habitat_benchmark, run_iign_evaluator

IIGN_WORLD = {"max_questions": 5}
IIGN_CAMERA = HabitatCamera(min_depth_m=0.0, max_depth_m=10.0)
OBJECTNAV_WORLD = {"camera": {"min_depth_m": 0.5, "max_depth_m": 5.0}}
OBJECTNAV_CAMERA = HabitatCamera(min_depth_m=0.5, max_depth_m=5.0)


def test_habitat_formats_round_trip(episodes):
    env = sain_nav.Env(episodes[0])
    env.step("turn_left")
    observation = env.step("forward")
    obs = to_habitat_observation(observation, IIGN_CAMERA)
    assert obs["depth"].shape == (480, 640, 1) and obs["depth"].dtype == np.float32
    assert 0.0 <= obs["depth"].min() and obs["depth"].max() <= 1.0
    assert obs["gps"].dtype == np.float32 and obs["gps"].shape == (2,)
    back = from_habitat_observation(obs, IIGN_CAMERA)
    np.testing.assert_allclose(back["depth_m"], observation["depth_m"], rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(back["odom_pose"], observation["odom_pose"], atol=1e-6)


POSE_PRECISIONS = [(np.float32, "float32"), (np.float64, "float64")]


def _register(internnav):
    from sain_nav.adapters import internnav as sain_internnav

    sain_internnav.register()
    assert "sain" in internnav.Agent.agents


# The far start with every episode; the others, and habitat's origin, with the two short ones;
# None: float64 GPS and compass against the default (float64) native run.
IIGN_RUNS = [(HABITAT_STARTS[0], range(4))] + [(start, range(2)) for start in HABITAT_STARTS[1:]] + [(None, range(4))]


@pytest.mark.parametrize("start,indices", IIGN_RUNS, ids=lambda v: repr(v) if isinstance(v, HabitatStart) else None)
def test_iign_adapter_equals_the_native_run(internnav, episodes, start, indices):
    """SAIN registered in InternNav's registry, built by ``Agent.init`` and driven by the
    evaluator's double (truncated instruction, sliced RGB, habitat's GPS and compass from
    float32 world positions at ``start``) gives the native run's log exactly; the native world
    reports the odometry as habitat computes it there (``[world] habitat_start``)."""
    _register(internnav)
    asked = 0
    for index in indices:
        episode = episodes[index]
        world = sain_nav.Env(episode, IIGN_WORLD)
        eval_cfg = iign_eval_cfg({"agent_factory": lambda: world.agent("sain-d")})
        result = run_iign_evaluator(eval_cfg, world, start=start)
        agent = result["agent"]
        native_world = {**IIGN_WORLD, **(start.world_config() if start is not None else {})}
        native = sain_nav.run_native(episode, "sain-d", native_world)
        assert result["log"] == native["log"], (start, episode.episode_id)
        assert result["metrics"] == native["metrics"]
        assert result["instruction_given"] == episode.instruction[:-1]
        assert agent.instruction == episode.instruction
        assert result["actions"].count(6) == len(native["log"]["dialogue"])
        assert [d["message"] for d in agent.dialogs[::2]] == [t["question"] for t in native["log"]["dialogue"]]
        assert agent.questions_asked <= 5
        asked += agent.questions_asked
    assert asked > 0, "the episodes exercised the ask/answer flow"


def test_the_far_start_changes_runs_that_rounding_alone_keeps(episodes):
    """Habitat's arithmetic at a start away from the origin is not the float32 rounding of the
    exact pose: with a start at (3.7, 0.17, -8.3), yaw 2.1, the odometry differs at most steps
    (so the equality above would fail against a native run without ``habitat_start``)."""
    start = HABITAT_STARTS[0]
    world = sain_nav.Env(episodes[1], IIGN_WORLD)
    rounded = sain_nav.Env(episodes[1], {**IIGN_WORLD, "odometry_precision": "float32"})
    differing = 0
    for step in range(40):
        action = world.expert_action() or "turn_left"
        observation = world.step(action)
        gps, compass = start.gps_compass(observation["odom_pose"])
        habitat = (float(gps[0]), -float(gps[1]), float(compass[0]))
        differing += tuple(rounded.step(action)["odom_pose"]) != habitat
        if world.done:
            break
    assert differing > 10, differing


def test_iign_adapter_reads_internnav_agent_config():
    class NoDetections:
        def detect(self, rgb, request):
            return []

    models = {"perception": NoDetections(), "vlm": object()}

    class AgentCfg:
        model_settings = {"variant": "fbe", "min_depth": 0.5, "max_depth": 5.0, "max_questions": 3, "models": models}

    agent = SainDialogAgent(AgentCfg())
    assert agent.variant == "fbe"
    assert agent.camera.max_depth_m == 5.0 and agent.max_questions == 3
    assert agent.device == "cpu" and agent.local_rank == 0 and agent.dialogs == [] and agent.messages == []

    class Sensor:
        def __init__(self, **kw):
            self.__dict__.update(kw)

    class WithSensors:
        model_settings = {
            "sim_sensors_config": Sensor(
                depth_sensor=Sensor(min_depth=0.0, max_depth=10.0, hfov=79), rgb_sensor=Sensor(position=[0.0, 1.25, 0.0])
            ),
            "models": models,
        }

    agent = SainDialogAgent(WithSensors())
    assert agent.camera == HabitatCamera(0.0, 10.0, 79.0, 1.25)
    assert agent.variant == "sain-d" and agent.max_questions == 5


def test_iign_adapter_refuses_a_missing_answer(episodes):
    env = sain_nav.Env(episodes[0], IIGN_WORLD)
    agent = SainDialogAgent(agent_factory=lambda: env.agent("sain-d"), camera=IIGN_CAMERA)
    agent.reset(env)
    obs = to_habitat_observation(env.reset(), IIGN_CAMERA)
    assert agent.step(obs, env, info={"step": 0, "episode_instruction": env.instruction}) == 6
    with pytest.raises(ValueError, match="npc_answer"):
        agent.step(obs, env, info={"step": 0})


@pytest.mark.parametrize("pose_dtype,precision", POSE_PRECISIONS)
def test_habitat_adapter_equals_the_native_run(episodes, pose_dtype, precision):
    asked = 0
    for episode in episodes[:2]:
        env = sain_nav.Env(episode, OBJECTNAV_WORLD)
        agent = SainObjectNavAgent(
            agent_factory=lambda: env.agent("sain-d"),
            ask=env.ask,
            categories=["bed", episode.target_category],
            camera=OBJECTNAV_CAMERA,
        )
        result = run_habitat_benchmark(agent, env, OBJECTNAV_CAMERA, goal_index=1, pose_dtype=pose_dtype)
        native = sain_nav.run_native(episode, "sain-d", {**OBJECTNAV_WORLD, "odometry_precision": precision})
        assert result["log"] == native["log"], episode.episode_id
        assert result["metrics"] == native["metrics"]
        assert [q for q, _ in agent.dialogue] == [t["question"] for t in native["log"]["dialogue"]]
        asked += len(agent.dialogue)
    assert asked > 0


def test_habitat_adapter_instruction_from_objectgoal():
    agent = SainObjectNavAgent(agent_factory=lambda: None)
    assert agent.instruction({"objectgoal": np.array([4])}) == "Search for the tv monitor."
    with pytest.raises(ValueError, match="objectgoal"):
        agent.instruction({"objectgoal": np.array([6])})


def test_float32_pose_runs_whole_episodes(internnav, episodes):
    episode = episodes[0]
    _register(internnav)
    env = sain_nav.Env(episode, IIGN_WORLD)
    result = run_iign_evaluator(iign_eval_cfg({"agent_factory": lambda: env.agent("sain-d")}), env, start=HABITAT_STARTS[0])
    assert env.done and result["metrics"]["steps"] > 0
    assert 0 < result["agent"].questions_asked <= 5
    env = sain_nav.Env(episode, OBJECTNAV_WORLD)
    agent = SainObjectNavAgent(
        agent_factory=lambda: env.agent("sain-d"), ask=env.ask, categories=[episode.target_category], camera=OBJECTNAV_CAMERA
    )
    result = run_habitat_benchmark(agent, env, OBJECTNAV_CAMERA, goal_index=0, pose_dtype=np.float32)
    assert env.done and agent.dialogue


def test_habitat_adapter_without_agent_factory_builds_its_agent_with_hm3d_sensors():
    """No ``agent_factory``: the adapter builds ``Agent(variant, config, camera=...)`` itself
    with HM3D ObjectNav's sensors (the camera 0.88 m up) and drives it from habitat-lab's
    observations; a habitat-lab config's sensors replace them."""
    from types import SimpleNamespace

    with pytest.raises(ValueError, match="no perception backend"):
        SainObjectNavAgent()

    class NoDetections:
        def __init__(self) -> None:
            self.frames = 0

        def detect(self, rgb, request):
            self.frames += 1
            return []

    class SilentVlm:
        """A VLM that answers nothing: each call fails and takes its fallback."""

    detector = NoDetections()
    with pytest.raises(ValueError, match="no vlm backend"):
        SainObjectNavAgent(models={"perception": detector})
    agent = SainObjectNavAgent(models={"perception": detector, "vlm": SilentVlm()})
    assert agent.camera == HabitatCamera(0.5, 5.0, 79.0, 0.88)
    height_px, width_px = 120, 160
    obs = {
        "rgb": np.full((height_px, width_px, 3), 90, dtype=np.uint8),
        "depth": np.full((height_px, width_px, 1), 0.4, dtype=np.float32),
        "gps": np.zeros(2, dtype=np.float32),
        "compass": np.zeros(1, dtype=np.float32),
        "objectgoal": np.array([1], dtype=np.int64),
    }
    agent.reset()
    actions = [agent.act(obs) for _ in range(3)]
    assert all(a in (0, 1, 2, 3) for a in actions), actions
    assert agent.agent is not None and agent.last_trace is not None
    assert detector.frames > 0, "the adapter's own agent called the given detector"
    # Without an oracle the adapter's own agent asks nothing (SAIN-D0).
    assert agent.dialogue == []

    sensors = SimpleNamespace(
        depth_sensor=SimpleNamespace(min_depth=0.1, max_depth=8.0, hfov=90, position=[0.0, 1.1, 0.0]),
        rgb_sensor={"position": [0.0, 1.3, 0.0]},
    )
    config = {"habitat": {"simulator": {"agents": {"main_agent": {"sim_sensors": sensors}}}}}
    with_detector = {"perception": detector, "vlm": SilentVlm()}
    assert SainObjectNavAgent(habitat_config=config, models=with_detector).camera == HabitatCamera(0.1, 8.0, 90.0, 1.3)
    assert SainObjectNavAgent(habitat_config={}, models=with_detector).camera == HabitatCamera(0.5, 5.0, 79.0, 0.88)
