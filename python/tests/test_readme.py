"""The README's agent loop runs as printed."""

import contextlib
import io
import pathlib
import re

import pytest

README = pathlib.Path(__file__).resolve().parents[2] / "README.md"


def python_blocks():
    text = README.read_text()
    section = text.split("\n## Python\n", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```python\n(.*?)```", section, flags=re.S)


@pytest.mark.skipif(not README.exists(), reason="run from a source checkout")
def test_the_agent_loop_runs_and_prints_the_metrics():
    loop = python_blocks()[0]
    assert len(loop.strip().splitlines()) <= 15
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(loop, "README.md", "exec"), {})
    printed = out.getvalue()
    assert "Q: " in printed and "A: " in printed
    assert "'success'" in printed and "'spl'" in printed
