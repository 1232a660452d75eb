"""The step timeline: written by the native run, read back, and turned into a rerun recording
that rerun itself reads. ``scripts/test`` installs rerun-sdk and sets SAIN_REQUIRE_RERUN=1,
so that the rerun tests run (not skip) in CI."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import sain_nav
from sain_nav import timeline as tl

ENTITIES = {
    "camera/rgb",
    "camera/depth",
    "map/obstacles",
    "map/value",
    "map/rooms",
    "map/frontiers",
    "map/trajectory",
    "map/agent",
    "dialogue",
    "agent/status",
}


def require_rerun():
    if os.environ.get("SAIN_REQUIRE_RERUN") == "1":
        import rerun  # noqa: F401 (must be installed)

        return
    pytest.importorskip("rerun")


def rerun_cli(*args: str) -> subprocess.CompletedProcess:
    """The rerun command of the installed rerun-sdk."""
    return subprocess.run(
        [sys.executable, "-m", "rerun", *args], capture_output=True, text=True, timeout=300
    )


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    folder = tmp_path_factory.mktemp("timeline") / "h0-e0"
    episode = sain_nav.eval_set("ci")[0]
    run = sain_nav.run_native(episode, "sain-d", {"max_steps": 40}, timeline=folder)
    return folder, run


def test_every_agent_step_is_in_the_timeline_with_its_layers(recorded):
    folder, run = recorded
    timeline = tl.read_timeline(folder)
    questions = len(run["log"]["dialogue"])
    assert questions > 0
    assert timeline.steps() == run["metrics"]["steps"] + questions
    assert ENTITIES <= timeline.entities(), timeline.entities()
    rgb = next(i for i in timeline.items if i.entity == "camera/rgb").array("rgb")
    assert rgb.shape == (480, 640, 3) and rgb.dtype == np.uint8
    assert rgb.std() > 5, "a rendered view, not a blank image"
    depth = next(i for i in timeline.items if i.kind == "depth").array("depth_mm")
    assert depth.shape == (480, 640) and depth.max() <= 10_000
    value = next(i for i in timeline.items if i.entity == "map/value")
    values = value.array("values")
    w = value.line["window"]
    assert values.shape == (w["y1"] - w["y0"], w["x1"] - w["x0"])
    lo, hi = value.line["range"]
    seen = values[np.isfinite(values)]
    assert seen.size > 0 and seen.min() >= lo and seen.max() <= hi
    dialogue = [i.line["text"] for i in timeline.items if i.entity == "dialogue"]
    assert sum(t.startswith("Q (") for t in dialogue) == questions
    assert any(t.startswith("A: ") for t in dialogue)


def test_the_timeline_becomes_a_recording_that_rerun_reads(recorded, tmp_path):
    require_rerun()
    folder, _ = recorded
    rrd = tmp_path / "episode.rrd"
    logged = tl.to_rerun(folder, rrd)
    assert logged == len(tl.read_timeline(folder).items)
    verify = rerun_cli("rrd", "verify", str(rrd))
    assert verify.returncode == 0, verify.stdout + verify.stderr
    printed = rerun_cli("rrd", "print", str(rrd))
    assert printed.returncode == 0, printed.stderr
    for entity in ENTITIES:
        assert f"/{entity} " in printed.stdout or f"/{entity}\n" in printed.stdout, entity
    detail = rerun_cli("rrd", "print", "-vv", str(rrd)).stdout
    assert "index_name: agent_step" in detail
    assert "RecordingInfo:name" in detail, "the recording is named after the episode"


def test_the_command_line_writes_and_lists(recorded, tmp_path, capsys):
    require_rerun()
    folder, _ = recorded
    out = tmp_path / "cli.rrd"
    assert tl.main([str(folder), "-o", str(out), "--jpeg-quality", "0"]) == 0
    assert out.stat().st_size > 0
    assert "rerun " + str(out) in capsys.readouterr().out
    assert tl.main([str(folder), "--list"]) == 0
    listing = capsys.readouterr().out
    assert "map/frontiers:" in listing and "steps" in listing


def test_damaged_or_missing_folders_are_named(recorded, tmp_path, capsys):
    folder, _ = recorded
    with pytest.raises(tl.TimelineError, match="not a step timeline folder"):
        tl.read_timeline(tmp_path / "nowhere")
    damaged = tmp_path / "damaged"
    shutil.copytree(folder, damaged)
    arrays = damaged / tl.ARRAYS_FILE
    arrays.write_bytes(arrays.read_bytes()[: arrays.stat().st_size // 2])
    timeline = tl.read_timeline(damaged)
    last = [i for i in timeline.items if "arrays" in i.line][-1]
    with pytest.raises(tl.TimelineError, match="truncated") as e:
        last.array(next(iter(last.line["arrays"])))
    assert f"line {last.lineno}" in str(e.value)
    # A run that died mid-line keeps its whole lines.
    index = damaged / tl.INDEX_FILE
    text = index.read_text()
    index.write_text(text + '{"step": {"agent_step": 99')
    assert len(tl.read_timeline(damaged).items) == len(timeline.items)
    (damaged / tl.INDEX_FILE).write_text('{"format": "other"}\n')
    assert tl.main([str(damaged), "--list"]) == 2
    assert "not a sain-timeline header" in capsys.readouterr().err
    with pytest.raises(ValueError, match="jpeg_quality"):
        tl.to_rerun(folder, tmp_path / "x.rrd", jpeg_quality=101)


def test_a_timeline_folder_that_cannot_be_made_is_an_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    episode = sain_nav.eval_set("ci")[0]
    with pytest.raises(sain_nav.SainError, match="file"):
        sain_nav.run_native(episode, "fbe", {"max_steps": 3}, timeline=blocker / "tl")


def test_rerun_missing_is_a_clear_error(monkeypatch, recorded, tmp_path):
    folder, _ = recorded
    monkeypatch.setitem(sys.modules, "rerun", None)
    with pytest.raises(tl.TimelineError, match="pip install rerun-sdk==0.36.3"):
        tl.to_rerun(folder, tmp_path / "x.rrd")
    assert Path(folder / tl.INDEX_FILE).exists()
