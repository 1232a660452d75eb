"""Step timelines as rerun recordings.

A step timeline is the folder ``sain run --timeline DIR`` (or
:func:`sain_nav.run_native` with ``timeline=DIR``) writes: every layer of every agent step
(the RGB and depth frames, the detector's boxes with gate entropy, the obstacle, value, room,
graph and object maps, the frontiers with ``s = s_val x m_route x m_hist x m_room``, the
corridors with ``M_route`` and ``H_t``, the trajectory, and each question with its answer and
what it changed). This module reads it and writes a rerun recording::

    python -m sain_nav.timeline DIR -o episode.rrd
    rerun episode.rrd

Reading needs only numpy (:func:`read_timeline`); writing the recording needs
``pip install rerun-sdk==0.36.3`` (the version this module is tested with).

The folder's format: ``DIR/timeline.jsonl`` is a header line (``format``, ``version``,
``title``) and one JSON line per item (``step`` or null for static items, ``entity``,
``kind``, its small parts, and ``arrays``: name to ``offset``, ``bytes``, ``dtype``,
``shape`` of a zlib stream in ``DIR/timeline.bin``). Map items are in *map pixels* of the
agent's obstacle grid (``x`` the cell column, ``y`` down from the grid's top row); grids
carry their ``window`` of that grid.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator

import numpy as np

#: The ``format`` of the header line.
FORMAT_NAME = "sain-timeline"
#: The format version read.
FORMAT_VERSION = 1
#: The rerun-sdk version the recordings are tested with.
RERUN_VERSION = "0.36.3"

INDEX_FILE = "timeline.jsonl"
ARRAYS_FILE = "timeline.bin"

_DTYPES = {"u8": np.uint8, "u16": "<u2", "f32": "<f4"}

# Point labels are drawn when a layer has at most this many points (else shown on hover).
_MAX_SHOWN_LABELS = 12
# The colour of cells a field has no value at (the obstacle map's "unknown").
_NO_VALUE_RGB = (60, 60, 60)
# A five-stop viridis, for the map fields.
_VIRIDIS = np.array(
    [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]],
    dtype=np.float32,
)


class TimelineError(Exception):
    """A step timeline folder that cannot be read; the message names the file and line."""


@dataclass
class Item:
    """One item of a timeline: its line and a reader of its arrays."""

    line: dict[str, Any]
    _arrays: "_Arrays" = field(repr=False)
    lineno: int = 0

    @property
    def entity(self) -> str:
        return self.line["entity"]

    @property
    def kind(self) -> str:
        return self.line["kind"]

    @property
    def step(self) -> dict[str, int] | None:
        return self.line.get("step")

    def array(self, name: str) -> np.ndarray:
        """The array ``name`` of this item, decoded."""
        spec = self.line.get("arrays", {}).get(name)
        if spec is None:
            raise TimelineError(f"{INDEX_FILE} line {self.lineno}: no array {name!r}")
        return self._arrays.read(spec, f"{INDEX_FILE} line {self.lineno}")


class _Arrays:
    def __init__(self, path: Path):
        self.path = path
        try:
            self.data = path.read_bytes()
        except OSError as e:
            raise TimelineError(f"{path}: {e}") from e

    def read(self, spec: dict[str, Any], where: str) -> np.ndarray:
        try:
            offset, size = int(spec["offset"]), int(spec["bytes"])
            dtype = _DTYPES[spec["dtype"]]
            shape = tuple(int(n) for n in spec["shape"])
        except (KeyError, TypeError, ValueError) as e:
            raise TimelineError(f"{where}: bad array description {spec!r}") from e
        if offset < 0 or offset + size > len(self.data):
            raise TimelineError(
                f"{where}: array at bytes {offset}..{offset + size} lies outside "
                f"{self.path.name} ({len(self.data)} bytes): the file is truncated"
            )
        try:
            raw = zlib.decompress(self.data[offset : offset + size])
        except zlib.error as e:
            raise TimelineError(f"{where}: damaged array in {self.path.name}: {e}") from e
        values = np.frombuffer(raw, dtype=dtype)
        if values.size != math.prod(shape):
            raise TimelineError(f"{where}: {values.size} values for shape {list(shape)}")
        return values.reshape(shape)


@dataclass
class Timeline:
    """A step timeline folder: its header and items, in order."""

    folder: Path
    header: dict[str, Any]
    items: list[Item]

    @property
    def title(self) -> str:
        return str(self.header.get("title", ""))

    def entities(self) -> set[str]:
        """The entity paths of all items."""
        return {i.entity for i in self.items}

    def steps(self) -> int:
        """The number of agent steps."""
        return 1 + max((i.step["agent_step"] for i in self.items if i.step), default=-1)


def read_timeline(folder: str | Path) -> Timeline:
    """Reads a step timeline folder (arrays are decoded when asked for)."""
    folder = Path(folder)
    index = folder / INDEX_FILE
    try:
        text = index.read_text(encoding="utf-8")
    except OSError as e:
        raise TimelineError(f"{index}: {e} (not a step timeline folder?)") from e
    lines = text.splitlines()
    if not lines:
        raise TimelineError(f"{index}: empty")
    try:
        header = json.loads(lines[0])
    except json.JSONDecodeError as e:
        raise TimelineError(f"{index} line 1: not JSON: {e}") from e
    if header.get("format") != FORMAT_NAME:
        raise TimelineError(f"{index} line 1: not a {FORMAT_NAME} header: {lines[0][:80]}")
    if header.get("version") != FORMAT_VERSION:
        raise TimelineError(
            f"{index}: format version {header.get('version')}, this reader reads "
            f"{FORMAT_VERSION}"
        )
    arrays = _Arrays(folder / ARRAYS_FILE)
    items = []
    for n, raw in enumerate(lines[1:], start=2):
        if not raw.strip():
            continue
        try:
            line = json.loads(raw)
        except json.JSONDecodeError as e:
            # A run that died mid-line leaves a partial last line: keep what is whole.
            if n == len(lines):
                break
            raise TimelineError(f"{index} line {n}: not JSON: {e}") from e
        if not isinstance(line, dict) or "entity" not in line or "kind" not in line:
            raise TimelineError(f"{index} line {n}: an item needs 'entity' and 'kind'")
        items.append(Item(line, arrays, n))
    return Timeline(folder, header, items)


def _union_window(items: list[Item]) -> tuple[int, int, int, int] | None:
    """The bounding box, in map pixels, of every grid window: (left, top, right, bottom)."""
    box = None
    for item in items:
        w = item.line.get("window")
        if w is None:
            continue
        left, top = w["x0"], w["grid_height"] - w["y1"]
        right, bottom = w["x1"], w["grid_height"] - w["y0"]
        if box is None:
            box = (left, top, right, bottom)
        else:
            box = (min(box[0], left), min(box[1], top), max(box[2], right), max(box[3], bottom))
    return box


def _colour_field(values: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """An RGB image of a field: viridis over [lo, hi], grey where NaN."""
    span = hi - lo if hi > lo else 1.0
    t = np.clip((values - lo) / span, 0.0, 1.0)
    t = np.nan_to_num(t, nan=0.0) * (len(_VIRIDIS) - 1)
    k = np.minimum(t.astype(np.int64), len(_VIRIDIS) - 2)
    frac = (t - k)[..., None]
    rgb = (_VIRIDIS[k] * (1.0 - frac) + _VIRIDIS[k + 1] * frac).astype(np.uint8)
    rgb[np.isnan(values)] = _NO_VALUE_RGB
    return rgb


def _import_rerun():
    try:
        import rerun as rr  # noqa: PLC0415 (optional dependency)
    except ImportError as e:
        raise TimelineError(
            f"writing a rerun recording needs rerun-sdk: pip install rerun-sdk=={RERUN_VERSION}"
        ) from e
    return rr


# The vector layers drawn over each map view.
_OVERLAYS = [
    "+ map/trajectory",
    "+ map/agent",
    "+ map/frontiers",
    "+ map/goal",
    "+ map/questions",
]


def _blueprint():
    """The layout: the maps as tabs (each grid with the paths and frontiers over it) beside
    the camera, the depth, the step's status, the dialogue and the counts."""
    import rerun.blueprint as rrb  # noqa: PLC0415

    def map_view(name: str, layers: list[str]):
        return rrb.Spatial2DView(name=name, origin="map", contents=layers + _OVERLAYS)

    maps = rrb.Tabs(
        map_view(
            "obstacles, graph, objects, corridors",
            [
                "+ map/obstacles",
                "+ map/graph/**",
                "+ map/objects/**",
                "+ map/corridors/**",
                "+ map/rooms/labels",
            ],
        ),
        map_view("value map V", ["+ map/value"]),
        map_view("rooms R", ["+ map/rooms", "+ map/rooms/labels", "+ map/graph/**"]),
        map_view("route bonus M_route", ["+ map/route_mask", "+ map/corridors/route"]),
        map_view("history field H_t", ["+ map/history", "+ map/corridors/history"]),
    )
    side = rrb.Vertical(
        rrb.Spatial2DView(
            name="camera", origin="camera", contents=["+ camera/rgb", "+ camera/detections"]
        ),
        rrb.Spatial2DView(name="depth", origin="camera", contents=["+ camera/depth"]),
        rrb.TextDocumentView(name="status", origin="agent/status"),
        rrb.TextLogView(name="dialogue", origin="dialogue"),
        rrb.TimeSeriesView(name="counts", origin="agent"),
        row_shares=[3, 2, 2, 2, 2],
    )
    return rrb.Blueprint(
        rrb.Horizontal(maps, side, column_shares=[3, 2]),
        rrb.TimePanel(timeline="agent_step", play_state="following"),
        collapse_panels=True,
    )


def _archetypes(rr, item: Item, shift: tuple[int, int], canvas: tuple[int, int], jpeg: int):
    """The rerun archetypes of one item (None: nothing to log)."""
    line, kind = item.line, item.kind
    dx, dy = shift

    def moved(points) -> np.ndarray:
        p = np.asarray(points, dtype=np.float32).reshape(-1, 2)
        return p - np.array([dx, dy], dtype=np.float32)

    def padded(values: np.ndarray, fill) -> np.ndarray:
        w = line["window"]
        out = np.full((canvas[1], canvas[0]) + values.shape[2:], fill, dtype=values.dtype)
        left, top = w["x0"] - dx, w["grid_height"] - w["y1"] - dy
        out[top : top + values.shape[0], left : left + values.shape[1]] = values
        return out

    if kind == "image":
        image = rr.Image(item.array("rgb"))
        return image.compress(jpeg_quality=jpeg) if jpeg else image
    if kind == "depth":
        return rr.DepthImage(item.array("depth_mm"), meter=1000.0)
    if kind == "boxes":
        boxes = np.asarray(line["boxes_px"], dtype=np.float32).reshape(-1, 4)
        return rr.Boxes2D(
            array=boxes,
            array_format=rr.Box2DFormat.XYXY,
            labels=line["labels"] or None,
            colors=np.asarray(line["colours"], dtype=np.uint8).reshape(-1, 3),
        )
    if kind == "class_grid":
        classes = padded(item.array("classes"), 0)
        return rr.SegmentationImage(classes)
    if kind == "field_grid":
        lo, hi = line["range"]
        values = padded(item.array("values").astype(np.float32), np.nan)
        return rr.Image(_colour_field(values, lo, hi))
    if kind == "points":
        return rr.Points2D(
            moved(item.array("positions_px")),
            colors=item.array("colours"),
            labels=line["labels"] or None,
            radii=line["radius_px"],
            show_labels=bool(line["labels"]) and len(line["labels"]) <= _MAX_SHOWN_LABELS,
        )
    if kind == "strips":
        return rr.LineStrips2D(
            [moved(s) for s in line["strips"]],
            colors=np.asarray(line["colours"], dtype=np.uint8).reshape(-1, 3),
            labels=line["labels"] or None,
            radii=line["radius_px"],
        )
    if kind == "scalar":
        return rr.Scalars(line["value"])
    if kind == "text":
        return rr.TextLog(line["text"])
    if kind == "document":
        return rr.TextDocument(line["text"], media_type=rr.MediaType.MARKDOWN)
    if kind == "classes":
        return rr.AnnotationContext(
            [(c["id"], c["name"], tuple(c["colour"])) for c in line["classes"]]
        )
    if kind == "clear":
        return rr.Clear(recursive=False)
    raise TimelineError(f"{INDEX_FILE} line {item.lineno}: unknown kind {kind!r}")


def to_rerun(
    folder: str | Path,
    out: str | Path,
    *,
    jpeg_quality: int = 85,
    application_id: str = "sain",
) -> int:
    """Writes the step timeline in ``folder`` as the rerun recording ``out`` (``.rrd``).

    ``jpeg_quality`` (1-100) compresses the camera images; 0 keeps them lossless. Returns the
    number of items logged.
    """
    if not 0 <= jpeg_quality <= 100:
        raise ValueError(f"jpeg_quality must be in 0..100, got {jpeg_quality}")
    rr = _import_rerun()
    timeline = read_timeline(folder)
    box = _union_window(timeline.items)
    shift = (box[0], box[1]) if box else (0, 0)
    canvas = (box[2] - box[0], box[3] - box[1]) if box else (0, 0)
    # A fresh recording id per conversion (two runs of one episode open side by side, not
    # merged); the title names it in the viewer.
    rec = rr.RecordingStream(application_id)
    rec.save(str(out))
    if timeline.title:
        rec.send_recording_name(timeline.title)
    rec.send_blueprint(_blueprint())
    rec.log("episode", rr.TextDocument(f"# {timeline.title}"), static=True)
    logged = 0
    for item in timeline.items:
        archetype = _archetypes(rr, item, shift, canvas, jpeg_quality)
        step = item.step
        if step is None:
            rec.log(item.entity, archetype, static=True)
        else:
            rec.set_time("agent_step", sequence=step["agent_step"])
            rec.set_time("counted_step", sequence=step["counted_step"])
            rec.log(item.entity, archetype)
        logged += 1
    rec.flush()
    rec.disconnect()
    return logged


def _summary(timeline: Timeline) -> Iterator[str]:
    yield f"{timeline.title}: {timeline.steps()} steps, {len(timeline.items)} items"
    counts: dict[str, int] = {}
    for item in timeline.items:
        counts[item.entity] = counts.get(item.entity, 0) + 1
    for entity in sorted(counts):
        yield f"  {entity}: {counts[entity]}"


def main(argv: list[str] | None = None) -> int:
    """``python -m sain_nav.timeline DIR -o FILE.rrd``."""
    parser = argparse.ArgumentParser(
        prog="python -m sain_nav.timeline",
        description="Write a SAIN step timeline (sain run --timeline DIR) as a rerun recording.",
    )
    parser.add_argument("folder", help="the step timeline folder")
    parser.add_argument("-o", "--out", help="the .rrd file to write (default DIR/episode.rrd)")
    parser.add_argument(
        "--jpeg-quality", type=int, default=85, help="camera image JPEG quality, 0 = lossless"
    )
    parser.add_argument(
        "--list", action="store_true", help="only list the entities and their item counts"
    )
    args = parser.parse_args(argv)
    try:
        if args.list:
            for line in _summary(read_timeline(args.folder)):
                print(line)
            return 0
        out = Path(args.out) if args.out else Path(args.folder) / "episode.rrd"
        n = to_rerun(args.folder, out, jpeg_quality=args.jpeg_quality)
    except (TimelineError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"wrote {out} ({n} items); view it with: rerun {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
