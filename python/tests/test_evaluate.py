"""evaluate(): the records and reports of `sain eval` for agents driven from Python."""

import json

import pytest

import sain_nav


def read_records(path):
    with open(path / "records.jsonl") as f:
        return [json.loads(line) for line in f]


def without_wall(records):
    return sorted(({k: v for k, v in r.items() if k != "wall_ms"} for r in records), key=lambda r: r["episode_id"])


def test_evaluate_writes_the_run_folder(tmp_path, episodes):
    out = tmp_path / "run"
    result = sain_nav.evaluate(lambda env: env.agent("fbe"), episodes[:3], str(out), name="fbe")
    for name in ("manifest.json", "episodes.jsonl", "records.jsonl", "report.md", "report.csv", "report.json", "budget_plot.png"):
        assert (out / name).exists(), name
    records = read_records(out)
    assert [r["episode_id"] for r in records] == [e.episode_id for e in episodes[:3]]
    assert all(r["variant"] == "fbe" for r in records)
    # The same numbers as the native runner.
    for record, episode in zip(records, episodes):
        native = sain_nav.run_native(episode, "fbe")
        assert record["steps"] == native["metrics"]["steps"]
        assert record["success"] == native["metrics"]["success"]
        assert record["spl"] == native["metrics"]["spl"]
        assert record["model_calls"] == native["model_calls"]
    assert "| FBE | 3 |" in result["report"]["markdown"]
    assert len(result["records"]) == 3


def test_parallel_equals_serial_and_resume_skips(tmp_path, episodes):
    serial = tmp_path / "serial"
    parallel = tmp_path / "parallel"
    sain_nav.evaluate(lambda env: env.agent("sain-d"), episodes, str(serial), name="sain-d", jobs=1)
    sain_nav.evaluate(lambda env: env.agent("sain-d"), episodes, str(parallel), name="sain-d", jobs=2)
    assert without_wall(read_records(serial)) == without_wall(read_records(parallel))
    again = sain_nav.evaluate(lambda env: env.agent("sain-d"), episodes, str(serial), name="sain-d", resume=True)
    assert again["records"] == []
    with pytest.raises(sain_nav.SainError, match="records"):
        sain_nav.evaluate(lambda env: env.agent("sain-d"), episodes, str(serial), name="sain-d")


def test_a_pure_python_agent(tmp_path, episodes):
    class Spinner:
        """Asks once, turns a full circle and stops."""

        def reset(self, instruction):
            self.actions = [{"action": "ask", "question": "What does it look like?"}] + ["turn_left"] * 12 + ["stop"]
            self.answers = []

        def step(self, observation):
            if observation["answer"]:
                self.answers.append(observation["answer"])
            return self.actions.pop(0)

    result = sain_nav.evaluate(lambda env: Spinner(), episodes[:2], str(tmp_path / "spin"), name="spinner")
    for record in result["records"]:
        assert record["steps"] == 13
        assert record["questions"]["information"] == 1
        assert record["called_stop"] is True
        assert len(record["dialogue"]) == 1
