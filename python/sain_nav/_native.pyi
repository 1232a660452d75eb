"""Type stubs of the native module ``sain_nav._native``."""

import os
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

Settings = Union[None, Mapping[str, Any], str, os.PathLike]
Observation = Dict[str, Any]
ActionLike = Union[str, int, Mapping[str, Any]]

class SainError(RuntimeError):
    """A failure of the built-in world, the agent or an evaluation run (bad input is ValueError)."""

class Agent:
    """The SAIN agent (or a baseline) of the preset ``variant`` with ``config`` laid over it.

    ``config``: a dict or TOML path with agent settings (the keys of ``AgentConfig``) and an
    optional ``models`` table (``perception``/``vlm``/``language`` = ``"builtin"`` or
    ``"http"``, ``http`` = the HTTP backends). ``perception``, ``vlm``, ``language``: Python
    objects with methods named after the operations (see ``sain_nav.models``). ``camera``:
    the camera settings (``width_px``, ``height_px``, ``hfov_deg``, ``sensor_height_m``, ...)
    used when ``intrinsics`` or ``odom_from_camera`` are not given. ``max_questions`` caps
    all questions together (the public evaluator's 5).
    """

    def __init__(
        self,
        variant: str = "sain-d",
        config: Settings = None,
        *,
        perception: Any = None,
        vlm: Any = None,
        language: Any = None,
        camera: Optional[Mapping[str, Any]] = None,
        max_questions: Optional[int] = None,
    ) -> None: ...
    def reset(self, instruction: str) -> None:
        """Starts an episode with ``instruction`` ("Search for the chair.")."""
    def step(
        self,
        rgb: npt.NDArray[np.uint8],
        depth_m: npt.NDArray[np.float32],
        odom_from_camera: Optional[npt.NDArray[np.float64]] = None,
        intrinsics: Union[None, Mapping[str, Any], npt.NDArray[np.float64]] = None,
        answer: Optional[str] = None,
        *,
        odom_pose: Optional[Tuple[float, float, float]] = None,
        frame_id: Optional[int] = None,
        step_index: Optional[int] = None,
    ) -> Dict[str, Any]:
        """One step. ``rgb``: uint8 (H, W, 3); ``depth_m``: float32 (H, W) or (H, W, 1),
        metres; ``odom_from_camera``: (4, 4) camera pose in the odometry frame (OpenCV camera
        axes) and/or ``odom_pose`` ``(x_m, y_m, yaw_rad)`` of the base; ``intrinsics``: a dict
        (``width_px``, ``height_px``, ``fx_px``, ``fy_px``, ``cx_px``, ``cy_px``) or a 3x3
        matrix; ``answer``: the oracle's answer to the last question (the same frame again).
        Without ``frame_id`` a step with an answer is the same frame, any other a new one.

        Returns ``{"action": "forward" | "turn_left" | "turn_right" | "stop" | "ask",
        "question": str | None, "trace": dict, "agent_step_ms": float}``. A wrong dtype or
        shape is a ``ValueError``."""
    def act(self, observation: Mapping[str, Any]) -> Dict[str, Any]:
        """``step`` on an observation dict of :class:`Env`."""
    @property
    def variant(self) -> str: ...
    @property
    def model_calls(self) -> int:
        """Model calls made so far."""
    @property
    def config(self) -> Dict[str, Any]:
        """The effective settings."""
    @property
    def questions(self) -> List[Dict[str, Any]]:
        """The questions of the episode so far."""
    @property
    def facts(self) -> Optional[Dict[str, Any]]:
        """The target facts gathered so far."""

class Episode:
    """One episode of the built-in benchmark."""

    @property
    def episode_id(self) -> str: ...
    @property
    def instruction(self) -> str: ...
    @property
    def house_seed(self) -> int: ...
    @property
    def target_category(self) -> str: ...
    @property
    def start_distance_m(self) -> float: ...
    def to_dict(self) -> Dict[str, Any]: ...
    @staticmethod
    def from_dict(value: Mapping[str, Any]) -> "Episode": ...

class Env:
    """The built-in world running ``episode``; ``config``: the keys of ``[world]``."""

    def __init__(self, episode: Episode, config: Settings = None) -> None: ...
    def reset(self) -> Observation:
        """The current observation: ``rgb``, ``depth_m``, ``odom_from_camera``, ``odom_pose``,
        ``intrinsics``, ``answer``, ``step_index``, ``frame_id``, ``done``."""
    def step(self, action: ActionLike) -> Observation:
        """Applies ``"forward"``, ``"turn_left"``, ``"turn_right"``, ``"stop"``, an IIGN id
        (0-3) or ``{"action": "ask", "question": ...}``; returns the next observation."""
    def ask(self, question: str) -> str:
        """Asks the oracle; returns the answer (not a counted step)."""
    def agent(
        self,
        variant: str = "sain-d",
        config: Settings = None,
        *,
        perception: Any = None,
        vlm: Any = None,
        language: Any = None,
    ) -> Agent:
        """An agent using this world's built-in perception for the traits not given."""
    @property
    def done(self) -> bool: ...
    @property
    def episode(self) -> Episode: ...
    @property
    def instruction(self) -> str: ...
    @property
    def steps(self) -> int: ...
    @property
    def config(self) -> Dict[str, Any]: ...
    def distance_to_goal_m(self) -> float:
        """Ground truth, for analysis only."""
    def expert_action(self, goal_radius_m: float = 0.2) -> Optional[str]:
        """Ground truth, for analysis only: the next shortest-path action."""
    def log(self) -> Dict[str, Any]: ...
    def metrics(self) -> Dict[str, Any]: ...

class RunWriter:
    """A run folder of ``sain eval``'s layout for agents named ``names``."""

    def __init__(
        self,
        out: Union[str, os.PathLike],
        episodes: Sequence[Episode],
        names: Sequence[str],
        config: Settings = None,
        source: str = "python",
        resume: bool = False,
    ) -> None: ...
    def has_record(self, name: str, episode_id: str) -> bool: ...
    def record(self, name: str, env: Env, model_calls: int = 0, wall_ms: int = 0) -> Dict[str, Any]: ...
    def write_reports(self) -> Dict[str, Any]: ...
    @property
    def out(self) -> str: ...
    @property
    def episodes(self) -> List[Episode]: ...

def variants() -> List[str]:
    """The preset names, in the order of the paper's tables."""

def generate(count: int, seed: int = 0, config: Settings = None) -> List[Episode]:
    """``count`` seeded episodes; ``config``: the keys of ``[episodes]``."""

def eval_set(name: str) -> List[Episode]:
    """A built-in set: ``"ci"`` or ``"main"``."""

def load(path: Union[str, os.PathLike]) -> List[Episode]: ...
def save(path: Union[str, os.PathLike], episodes: Sequence[Episode]) -> None: ...
def run_native(
    episode: Episode,
    variant: str = "sain-d",
    config: Settings = None,
    *,
    timeline: Optional[Union[str, os.PathLike]] = None,
) -> Dict[str, Any]:
    """The episode run without Python in the loop: ``log``, ``metrics``, ``model_calls``, ``actions``.

    With ``timeline``, also writes the step timeline to that folder (:mod:`sain_nav.timeline`
    turns it into a rerun recording)."""
