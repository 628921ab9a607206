"""Env steps per second per observation, on one core, beside MiniGrid's own step.

Uniform random actions through lash's env (MiniGridWorld, or lash's own DoorKey wrapper) for
each observation, resetting at episode ends, and the same number of steps through MiniGrid's
`step` with its egocentric image (what a MiniGrid user gets) and with `get_frame` added (what a
pixel agent on MiniGrid pays).

    python benchmarks/env_speed.py --out benchmarks/results/env_speed.json
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from lash_cli.config import defaults  # noqa: E402
from lash_cli.config.env import EnvConfig  # noqa: E402
from lash_cli.envs import build_world  # noqa: E402

IDS = ("MiniGrid-KeyCorridorS3R3-v0", "MiniGrid-DoorKey-16x16-v0")
OBS = ("compact", "grid", "egocentric", "pixels")


def lash_speed(cfg: EnvConfig, steps: int, seed: int) -> float:
    env = build_world(cfg, reward_free=False, seed=seed)
    rng = np.random.default_rng(seed)
    actions = rng.integers(len(env.action_names), size=steps)
    env.reset()
    t = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - t)


def minigrid_speed(env_id: str, steps: int, seed: int, frame: bool) -> float:
    mg: Any = gym.make(env_id, disable_env_checker=True).unwrapped
    mg.reset(seed=0)
    rng = np.random.default_rng(seed)
    actions = rng.integers(mg.action_space.n, size=steps)
    t = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = mg.step(a)
        if frame:
            mg.get_frame(highlight=False, tile_size=4)
        if terminated or truncated:
            mg.reset(seed=0)
    return steps / (time.perf_counter() - t)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ids", nargs="+", default=list(IDS))
    p.add_argument("--obs", nargs="+", default=list(OBS))
    p.add_argument("--steps", type=int, default=50_000)
    p.add_argument("--repeat", type=int, default=3, help="runs per row; the median is kept")
    p.add_argument("--out", type=Path, default=None)
    args = p.parse_args(argv)
    rows = []

    def record(env_id: str, what: str, runs: list[float]) -> None:
        rows.append({"id": env_id, "what": what, "sps": float(np.median(runs)), "runs": runs})
        print(f"{env_id:32s} {what:30s} {np.median(runs):>10,.0f} steps/s", flush=True)

    for env_id in args.ids:
        for obs in args.obs:
            cfg = EnvConfig.parse({**defaults("env/minigrid"), "id": env_id, "obs": obs})
            runs = [lash_speed(cfg, args.steps, s) for s in range(args.repeat)]
            record(env_id, f"lash obs={obs}", runs)
        for frame in (False, True):
            n = args.steps // 10  # MiniGrid's own step is far slower: fewer steps time it
            runs = [minigrid_speed(env_id, n, s, frame) for s in range(args.repeat)]
            record(env_id, "MiniGrid step + get_frame" if frame else "MiniGrid step", runs)
    doorkey = {**defaults("env/doorkey"), "size": 16, "max_steps": 100}
    for obs in ("compact", "grid"):
        cfg = EnvConfig.parse({**doorkey, "obs": obs})
        runs = [lash_speed(cfg, args.steps, s) for s in range(args.repeat)]
        record("env=doorkey env.size=16", f"lash obs={obs}", runs)
    if args.out:
        args.out.write_text(json.dumps({"steps": args.steps, "rows": rows}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
