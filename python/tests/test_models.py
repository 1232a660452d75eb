"""Model traits served by Python objects: calls, arguments, results and errors."""

from typing import Any, Dict, List

import numpy as np
import pytest

import sain_nav


class RecordingDetector:
    """A detector that finds nothing and records what it was called with."""

    def __init__(self) -> None:
        self.calls: List[Dict[str, Any]] = []

    def detect(self, rgb: np.ndarray, request: Dict[str, Any]) -> List[Dict[str, Any]]:
        self.calls.append({"rgb": rgb, "request": request})
        return []


def run_steps(agent: sain_nav.Agent, env: sain_nav.Env, steps: int) -> List[Dict[str, Any]]:
    agent.reset(env.instruction)
    obs = env.reset()
    out = []
    for _ in range(steps):
        if obs["done"]:
            break
        result = agent.act(obs)
        out.append(result)
        obs = env.step(result)
    return out


def test_python_detector_is_called_with_the_observation_array(episodes):
    env = sain_nav.Env(episodes[0])
    detector = RecordingDetector()
    agent = env.agent("sain-d0", perception=detector)
    agent.reset(env.instruction)
    obs = env.reset()
    agent.act(obs)
    assert detector.calls, "the detector was called on the first frame"
    call = detector.calls[0]
    # The very array the agent was given, no copy.
    assert call["rgb"] is obs["rgb"]
    assert call["rgb"].shape == (480, 640, 3) and call["rgb"].dtype == np.uint8
    assert call["request"]["phrases"] == [episodes[0].target_category]


def test_a_detector_that_never_detects_keeps_the_agent_from_confirming(episodes):
    env = sain_nav.Env(episodes[0])
    agent = env.agent("fbe", perception=RecordingDetector())
    results = run_steps(agent, env, 40)
    # FBE stops at its first detection; with none it keeps exploring.
    assert all(r["action"] != "stop" for r in results)
    assert all(r["trace"]["proposals"] == [] for r in results)


def test_boxes_from_python_reach_the_agent(episodes):
    class OneBox:
        def detect(self, rgb, request):
            return [{"box": [300, 200, 340, 260], "score": 0.9, "phrase": request["phrases"][0]}]

        def segment(self, rgb, request):
            mask = np.zeros(rgb.shape[:2], dtype=bool)
            b = request["box_px"]
            mask[int(b["v_min_px"]) : int(b["v_max_px"]), int(b["u_min_px"]) : int(b["u_max_px"])] = True
            return mask

    env = sain_nav.Env(episodes[0])
    agent = env.agent("fbe", perception=OneBox())
    agent.reset(env.instruction)
    result = agent.act(env.reset())
    proposals = result["trace"]["proposals"]
    assert len(proposals) == 1
    assert proposals[0]["score"] == pytest.approx(0.9)


@pytest.mark.parametrize(
    "error, expected",
    [
        (RuntimeError("boom"), "malformed model response: Python detect raised RuntimeError('boom')"),
        (TimeoutError(), "timed out"),
        (ConnectionError("down"), "unreachable"),
        (ValueError("bad"), "invalid input"),
        (NotImplementedError(), "not supported"),
    ],
)
def test_python_exceptions_become_typed_model_errors(episodes, error, expected):
    class Failing:
        def detect(self, rgb, request):
            raise error

    env = sain_nav.Env(episodes[0])
    agent = env.agent("fbe", perception=Failing())
    agent.reset(env.instruction)
    result = agent.act(env.reset())
    errors = result["trace"]["model_errors"]
    assert any(expected in e for e in errors), errors


def test_a_malformed_result_is_a_model_error_not_a_crash(episodes):
    class Garbage:
        def detect(self, rgb, request):
            return [{"box": "nope", "score": 0.9}]

    env = sain_nav.Env(episodes[0])
    agent = env.agent("fbe", perception=Garbage())
    agent.reset(env.instruction)
    result = agent.act(env.reset())
    assert any("malformed" in e for e in result["trace"]["model_errors"])


def test_python_language_replaces_only_what_it_implements(episodes):
    class Phrasing:
        def __init__(self) -> None:
            self.requests: List[Dict[str, Any]] = []

        def phrase_question(self, request):
            self.requests.append(request)
            return {"text": "Could you describe it, please?"}

    phrasing = Phrasing()
    env = sain_nav.Env(episodes[0])
    agent = env.agent("sain-d", language=phrasing)
    agent.reset(env.instruction)
    result = agent.act(env.reset())
    assert result["action"] == "ask"
    assert result["question"] == "Could you describe it, please?"
    assert phrasing.requests and phrasing.requests[0]["kind"] == "information"
    # The answer goes through the built-in answer-to-facts (not implemented in Python).
    answer = env.step(result)
    agent.act(answer)
    assert agent.facts is not None


def test_standalone_agent_runs_on_python_models_only(episodes):
    class Models:
        def __init__(self) -> None:
            self.scores = 0

        def image_text_score(self, rgb, request):
            self.scores += 1
            assert "ahead" in request["text"]
            return 0.25

        def detect(self, rgb, request):
            return []

        def segment(self, rgb, request):
            raise NotImplementedError

        def label_room(self, rgb, request):
            raise NotImplementedError

        def verify_region(self, rgb, request):
            raise NotImplementedError

        def describe_candidate(self, rgb, request):
            raise NotImplementedError

        def judge_candidate(self, rgb, request):
            raise NotImplementedError

    models = Models()
    agent = sain_nav.Agent("sain-d0", perception=models, vlm=models)
    env = sain_nav.Env(episodes[0])
    results = run_steps(agent, env, 15)
    assert len(results) == 15
    assert models.scores == 15, "one image-text score per new frame"
    assert agent.model_calls >= 30
