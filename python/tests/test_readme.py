"""The documentation: python/README.md's agent loop runs as printed, and every relative link
of the Markdown documents points at a file (and heading) that exists."""

import contextlib
import io
import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
PYTHON_README = ROOT / "python" / "README.md"
FROM_SOURCE = pytest.mark.skipif(
    not (ROOT / "README.md").exists(), reason="run from a source checkout"
)


def python_blocks():
    text = PYTHON_README.read_text()
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


@FROM_SOURCE
def test_the_agent_loop_runs_and_prints_the_metrics():
    loop = python_blocks()[0]
    assert len(loop.strip().splitlines()) <= 15
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(loop, str(PYTHON_README), "exec"), {})
    printed = out.getvalue()
    assert "Q: " in printed and "A: " in printed
    assert "'success'" in printed and "'spl'" in printed


def documents():
    """README.md, python/README.md, the top-level notes and every page of docs/."""
    names = ["README.md", "ARCHITECTURE.md", "CHANGELOG.md", "python/README.md"]
    found = [ROOT / name for name in names if (ROOT / name).exists()]
    return found + sorted((ROOT / "docs").glob("*.md"))


def without_code(text):
    """The text without fenced code blocks and inline code spans."""
    text = re.sub(r"^```.*?^```", "", text, flags=re.S | re.M)
    return re.sub(r"`[^`\n]*`", "", text)


def anchors(markdown):
    """The anchors GitHub gives the headings of a Markdown text."""
    seen = {}
    found = set()
    text = re.sub(r"^```.*?^```", "", markdown, flags=re.S | re.M)
    for heading in re.findall(r"^#{1,6} +(.+?) *#*$", text, flags=re.M):
        slug = re.sub(r"[^\w\- ]", "", heading.lower()).replace(" ", "-")
        count = seen.get(slug, 0)
        seen[slug] = count + 1
        found.add(slug if count == 0 else f"{slug}-{count}")
    return found


@FROM_SOURCE
def test_every_relative_link_of_the_documentation_resolves():
    broken = []
    for doc in documents():
        text = without_code(doc.read_text())
        for target in re.findall(r"\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)", text):
            if re.match(r"[a-z][a-z0-9+.-]*:", target):
                continue  # https:, mailto: and the like
            path, _, anchor = target.partition("#")
            resolved = (doc.parent / path).resolve() if path else doc
            where = f"{doc.relative_to(ROOT)}: {target}"
            if not resolved.exists():
                broken.append(f"{where} (no such file)")
            elif anchor and resolved.suffix == ".md" and anchor not in anchors(resolved.read_text()):
                broken.append(f"{where} (no such heading)")
    assert not broken, "\n".join(broken)


def test_anchors_follow_github():
    sample = (
        "# Results on the built-in world\n## Table I: the main table\n"
        "### `[world.generator]` and `[episodes.generator]`\n## Speed\n## Speed\n"
        "```sh\n# a comment, not a heading\n```\n"
    )
    assert anchors(sample) == {
        "results-on-the-built-in-world",
        "table-i-the-main-table",
        "worldgenerator-and-episodesgenerator",
        "speed",
        "speed-1",
    }
