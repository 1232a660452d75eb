"""How a Python object serves SAIN's model traits.

Pass objects to :class:`sain_nav.Agent` or :meth:`sain_nav.Env.agent` as ``perception=``,
``vlm=`` or ``language=``. An object serves an operation by having a method of its name; the
operations it lacks go to the configured backend (the built-in world's perception in an
:class:`~sain_nav.Env`, the HTTP clients, the built-in language backend), or fail as
unsupported. Requests arrive as dicts in the JSON form of ``sain models call``; results are
dicts of that form, with the conveniences below. The GIL is held only during each call.

Perception (``perception=``), called as ``method(rgb, request)`` with ``rgb`` the uint8
(H, W, 3) array (the very array given to ``Agent.step``):

- ``detect(rgb, {"phrases": [...], "min_score": float | None})`` -> a list of
  ``{"box": [u_min, v_min, u_max, v_max], "score": float, "phrase": str}`` (``phrase``
  defaults to the first requested) or ``{"detections": [...]}``;
- ``segment(rgb, {"box_px": {...}})`` -> a (H, W) bool or uint8 mask;
- ``image_text_score(rgb, {"text": str})`` -> a float.

VLM (``vlm=``): ``label_room``, ``verify_region``, ``describe_candidate``,
``judge_candidate``, called as ``method(rgb, request)``.

Language (``language=``): ``answer_to_facts``, ``verification_triples``, ``refine_evidence``,
``similarity``, ``match_route``, ``parse_route_intent``, ``phrase_question``,
``room_relevance``, called as ``method(request)``.

Errors: ``TimeoutError`` becomes a timeout, ``ConnectionError`` an unreachable server,
``NotImplementedError`` an unsupported operation, ``ValueError``/``TypeError`` invalid input,
any other exception or an unreadable result a malformed response. The agent treats them as
it treats a failing model server (it goes on without that result and lists the error in the
step's ``trace["model_errors"]``).
"""

from typing import Any, Dict, List, Protocol

import numpy as np


class Detector(Protocol):
    """A detector for ``perception=`` (GroundingDINO, YOLO-World, OWL-ViT, ...)."""

    def detect(self, rgb: np.ndarray, request: Dict[str, Any]) -> List[Dict[str, Any]]: ...


class Segmenter(Protocol):
    """A box-prompted segmenter for ``perception=`` (SAM, MobileSAM, ...)."""

    def segment(self, rgb: np.ndarray, request: Dict[str, Any]) -> np.ndarray: ...


class ImageTextScorer(Protocol):
    """An image-text matcher for ``perception=`` (BLIP-2 ITM, CLIP, ...)."""

    def image_text_score(self, rgb: np.ndarray, request: Dict[str, Any]) -> float: ...
