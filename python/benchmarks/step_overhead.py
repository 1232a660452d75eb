"""What calling the agent from Python adds per step, with 640x480 RGB-D arrays.

Three measurements, all with the built-in SAIN-D agent and the default 640x480 camera:

1. ``fixed cost``: ``timeit`` medians of ``Agent.step`` on an agent that has stopped, whose
   native step returns at once: the call is then almost only the Python side (checking and
   copying the two arrays, the pose and intrinsics, building the result dict).
2. ``in episode``: every step of whole episodes driven from Python; for each step the time of
   the ``Agent.step`` call minus the native step's own time inside it (``agent_step_ms``), so
   real traces are converted; medians and 90th percentiles over all steps.
3. ``native step``: the median of ``agent_step_ms`` over the same steps, for comparison.

Run after installing the package (``maturin develop --release`` or the built wheel):

    python python/benchmarks/step_overhead.py [--episodes 3] [--repeat 300]
"""

from __future__ import annotations

import argparse
import statistics
import time
import timeit

import numpy as np

import sain_nav


def percentile(values, q):
    return float(np.percentile(np.asarray(values), q))


def fixed_cost(episode, repeat: int):
    env = sain_nav.Env(episode)
    agent = env.agent("sain-d")
    agent.reset(env.instruction)
    obs = env.reset()
    # Stop the agent: every later step returns STOP without touching the maps.
    while not obs["done"]:
        result = agent.act(obs)
        obs = env.step(result)
    rgb, depth, pose, k = obs["rgb"], obs["depth_m"], obs["odom_from_camera"], obs["intrinsics"]
    assert rgb.shape == (480, 640, 3) and depth.shape == (480, 640)
    native_ms = []

    def call():
        native_ms.append(agent.step(rgb, depth, pose, k)["agent_step_ms"])

    times = timeit.repeat(call, number=1, repeat=repeat)
    return statistics.median(times) * 1e3, statistics.median(native_ms)


def in_episode(episodes):
    added, native = [], []
    for episode in episodes:
        env = sain_nav.Env(episode)
        agent = env.agent("sain-d")
        agent.reset(env.instruction)
        obs = env.reset()
        while not obs["done"]:
            started = time.perf_counter()
            result = agent.step(obs["rgb"], obs["depth_m"], obs["odom_from_camera"], obs["intrinsics"], obs["answer"])
            call_ms = (time.perf_counter() - started) * 1e3
            added.append(call_ms - result["agent_step_ms"])
            native.append(result["agent_step_ms"])
            obs = env.step(result)
    return added, native


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=3, help="episodes of the ci set to replay")
    parser.add_argument("--repeat", type=int, default=300, help="timeit repeats of the fixed cost")
    args = parser.parse_args()
    episodes = sain_nav.eval_set("ci")[: args.episodes]
    call_ms, native_stopped_ms = fixed_cost(episodes[0], args.repeat)
    added, native = in_episode(episodes)
    print(f"fixed cost: Agent.step on a stopped agent: median {call_ms:.3f} ms per call "
          f"(native part {native_stopped_ms:.4f} ms) -> {call_ms - native_stopped_ms:.3f} ms added")
    print(f"in episode ({len(added)} steps of {len(episodes)} episodes): added median {statistics.median(added):.3f} ms, "
          f"p90 {percentile(added, 90):.3f} ms")
    print(f"native step: median {statistics.median(native):.3f} ms, p90 {percentile(native, 90):.3f} ms")


if __name__ == "__main__":
    main()
