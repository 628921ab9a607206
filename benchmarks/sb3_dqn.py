"""`lash baseline baseline=dqn` against Stable-Baselines3's DQN, same env, network and schedule.

Both learn the same wrapped environment (lash's `make_env` for the preset) with the settings of
conf/agent/dqn.yaml and conf/train/default.yaml read from one composed config: MLP widths, Adam
learning rate, batch, buffer, learning starts, one gradient step every `train_freq` env steps,
target copy every `target_update` updates, Huber loss, gradient clipping, γ, and the linear
ε schedule. SB3's DQN is vanilla (no double Q, uniform replay), so lash runs with
`agent.double=false agent.replay=uniform` here. Both use one torch thread. lash runs through its
CLI (its own process); SB3 runs in this process. Reports env steps/s of the learning loop
(lash: metrics.json `sps`; SB3: `learn()` wall time) and the env step of the first success.

    pip install -e '.[bench]'
    python benchmarks/sb3_dqn.py --preset env=fourrooms --budget 30000 --seeds 0 1 2
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from rich.console import Console
from rich.table import Table

from lash_cli.config import config_dir
from lash_cli.config.env import EnvConfig
from lash_cli.envs import make_env

LASH_MATCH = ["agent.double=false", "agent.replay=uniform"]


def composed(preset: list[str]) -> dict[str, Any]:
    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    with initialize_config_dir(str(config_dir()), version_base=None):
        cfg = compose("baseline", overrides=[*preset, "baseline=dqn", *LASH_MATCH])
    data = OmegaConf.to_container(cfg, resolve=True)
    assert isinstance(data, dict)
    return data


class FirstSuccess(gym.Wrapper):
    """Counts env steps and remembers the step of the first positive reward."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.steps, self.first = 0, None

    def step(self, action):  # type: ignore[no-untyped-def]
        out = super().step(action)
        self.steps += 1
        if out[1] > 0 and self.first is None:
            self.first = self.steps
        return out


def run_sb3(cfg: dict[str, Any], budget: int, seed: int) -> dict[str, Any]:
    from stable_baselines3 import DQN

    agent, train = cfg["agent"], cfg["train"]
    env = FirstSuccess(make_env(EnvConfig.parse(cfg["env"]), reward_free=False, seed=seed))
    model = DQN(
        "MlpPolicy",
        env,
        learning_rate=agent["lr"],
        buffer_size=agent["buffer_size"],
        learning_starts=agent["learning_starts"],
        batch_size=agent["batch_size"],
        gamma=agent["gamma"],
        train_freq=agent["train_freq"],
        gradient_steps=1,
        target_update_interval=agent["target_update"] * agent["train_freq"],
        exploration_fraction=train["exploration_fraction"],
        exploration_initial_eps=train["epsilon_start"],
        exploration_final_eps=train["epsilon_end"],
        max_grad_norm=agent["max_grad_norm"],
        policy_kwargs={"net_arch": list(agent["hidden"])},
        seed=seed,
        device="cpu",
    )
    t0 = time.perf_counter()
    model.learn(total_timesteps=budget)
    seconds = time.perf_counter() - t0
    return {"sps": budget / seconds, "first_success_step": env.first, "seconds": seconds}


def run_lash(preset: list[str], budget: int, seed: int) -> dict[str, Any]:
    lash = str(Path(sys.executable).with_name("lash"))
    with tempfile.TemporaryDirectory() as tmp:
        args = [lash, "baseline", *preset, "baseline=dqn", *LASH_MATCH, f"seed={seed}"]
        args += [f"budget={budget}", "progress=false", f"hydra.run.dir={tmp}/run"]
        proc = subprocess.run(args, capture_output=True, text=True)
        if proc.returncode != 0:
            sys.exit(proc.stderr)
        m = json.loads((Path(tmp) / "run" / "metrics.json").read_text())
    return {"sps": m["sps"], "first_success_step": m["first_success_step"], "seconds": None}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--preset", nargs="*", default=["env=fourrooms"], help="lash overrides")
    p.add_argument("--budget", type=int, default=30_000)
    p.add_argument("--seeds", type=int, nargs="*", default=[0, 1, 2])
    p.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "sb3_dqn.json")
    args = p.parse_args()
    torch.set_num_threads(1)
    cfg = composed(args.preset)
    rows = []
    for seed in args.seeds:  # alternate, so both see the same machine load
        lash = run_lash(args.preset, args.budget, seed)
        sb3 = run_sb3(cfg, args.budget, seed)
        rows.append({"seed": seed, "lash": lash, "sb3": sb3})
        print(f"seed {seed}: lash {lash['sps']:.0f} sps, SB3 {sb3['sps']:.0f} sps", flush=True)
    table = Table(title=f"DQN, {' '.join(args.preset)}, {args.budget:,} env steps per run")
    for col in ("seed", "lash sps", "SB3 sps", "ratio", "lash first success", "SB3 first success"):
        table.add_column(col, justify="right")
    for r in rows:
        lash, sb3 = r["lash"], r["sb3"]
        table.add_row(
            str(r["seed"]),
            f"{lash['sps']:.0f}",
            f"{sb3['sps']:.0f}",
            f"{lash['sps'] / sb3['sps']:.2f}x",
            str(lash["first_success_step"]),
            str(sb3["first_success_step"]),
        )
    ratios = [r["lash"]["sps"] / r["sb3"]["sps"] for r in rows]
    Console().print(table)
    print(f"median env steps/s ratio lash/SB3: {np.median(ratios):.2f}x")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    record = {
        "preset": args.preset,
        "budget": args.budget,
        "lash_overrides": LASH_MATCH,
        "settings": {"agent": cfg["agent"], "train": cfg["train"], "env": cfg["env"]},
        "runs": rows,
        "median_sps_ratio": float(np.median(ratios)),
    }
    args.out.write_text(json.dumps(record, indent=2))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
