"""A Gymnasium environment over the built-in IIGN world (needs ``gymnasium``).

Observations follow habitat's sensors, so that agents written for the public benchmark see
the same thing: ``rgb`` uint8 HxWx3, ``depth`` float32 HxWx1 in metres, ``gps`` float32
``[forward_m, right_m]`` of the start frame, ``compass`` float32 ``[heading_rad]``. Actions are
the IIGN ids 0 stop, 1 forward, 2 turn left, 3 turn right; questions go through
:meth:`SainNavEnv.ask` (not a step). The reward is 1 for a successful STOP and 0 otherwise;
``info`` carries the instruction, the last answer and, at the end, the episode's metrics.
"""

from __future__ import annotations

from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as error:  # pragma: no cover - exercised only without gymnasium
    raise ImportError("sain_nav.gym needs gymnasium: pip install 'sain-nav[gym]'") from error

from ._native import Env, Episode, eval_set


class SainNavEnv(gymnasium.Env):
    """The built-in world as a Gymnasium environment.

    ``episodes`` is a list of :class:`sain_nav.Episode` or a built-in set name; ``reset``
    takes the next episode in order (or ``options={"index": i}``; ``seed`` picks a seeded
    random one). ``config`` holds the world settings (the keys of ``[world]``).
    """

    metadata = {"render_modes": ["rgb_array"]}

    def __init__(
        self,
        episodes: Union[str, Sequence[Episode]] = "ci",
        config: Any = None,
        render_mode: Optional[str] = None,
    ) -> None:
        self.episodes: List[Episode] = eval_set(episodes) if isinstance(episodes, str) else list(episodes)
        if not self.episodes:
            raise ValueError("no episodes")
        self.config = config
        self.render_mode = render_mode
        probe = Env(self.episodes[0], config)
        camera = probe.config["camera"]
        height, width = int(camera["height_px"]), int(camera["width_px"])
        self.max_depth_m = float(camera["max_depth_m"])
        self.observation_space = spaces.Dict(
            {
                "rgb": spaces.Box(0, 255, (height, width, 3), np.uint8),
                "depth": spaces.Box(0.0, self.max_depth_m, (height, width, 1), np.float32),
                # Finite bounds, as habitat-lab's GPS sensor has (gymnasium warns on infinite).
                "gps": spaces.Box(
                    np.finfo(np.float32).min, np.finfo(np.float32).max, (2,), np.float32
                ),
                "compass": spaces.Box(-np.pi, np.pi, (1,), np.float32),
            }
        )
        self.action_space = spaces.Discrete(4)
        self.env: Optional[Env] = None
        self._next = 0
        self._last: Optional[Dict[str, Any]] = None

    def _observation(self, observation: Dict[str, Any]) -> Dict[str, np.ndarray]:
        x_m, y_m, yaw_rad = observation["odom_pose"]
        yaw = (yaw_rad + np.pi) % (2 * np.pi) - np.pi
        return {
            "rgb": observation["rgb"],
            "depth": observation["depth_m"][:, :, None],
            "gps": np.array([x_m, -y_m], dtype=np.float32),
            "compass": np.array([yaw], dtype=np.float32),
        }

    def _info(self) -> Dict[str, Any]:
        assert self.env is not None
        return {"instruction": self.env.instruction, "episode_id": self.env.episode.episode_id}

    def reset(self, *, seed: Optional[int] = None, options: Optional[Dict[str, Any]] = None) -> Tuple[Dict[str, np.ndarray], Dict[str, Any]]:
        super().reset(seed=seed)
        if options and "index" in options:
            index = int(options["index"])
        elif seed is not None:
            index = int(self.np_random.integers(len(self.episodes)))
        else:
            index = self._next
        self._next = (index + 1) % len(self.episodes)
        self.env = Env(self.episodes[index % len(self.episodes)], self.config)
        self._last = self.env.reset()
        return self._observation(self._last), self._info()

    def step(self, action: Any) -> Tuple[Dict[str, np.ndarray], float, bool, bool, Dict[str, Any]]:
        if self.env is None:
            raise RuntimeError("call reset() first")
        action = int(action)
        if not self.action_space.contains(action):
            raise ValueError(f"action {action} is not one of 0 stop, 1 forward, 2 left, 3 right")
        self._last = self.env.step(action)
        info = self._info()
        terminated = truncated = False
        reward = 0.0
        if self._last["done"]:
            metrics = self.env.metrics()
            info["metrics"] = metrics
            terminated = action == 0
            truncated = not terminated
            reward = 1.0 if metrics["success"] else 0.0
        return self._observation(self._last), reward, terminated, truncated, info

    def ask(self, question: str) -> str:
        """Asks the oracle; returns its answer (not a counted step)."""
        if self.env is None:
            raise RuntimeError("call reset() first")
        return self.env.ask(question)

    def render(self) -> Optional[np.ndarray]:
        if self.render_mode == "rgb_array" and self._last is not None:
            return self._last["rgb"]
        return None
