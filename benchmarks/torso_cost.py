"""What one gradient step costs per observation and torso, on this machine's CPU (or GPU).

Times a Laplacian encoder step (batch of 4 x laplacian.batch_size states, as ALLO takes) and a
Q-network step (agent.batch_size decisions, online + target forward, Adam) for each
observation of an env, with the torso `auto` picks (MLP for compact, the cnn torso for the
rest) or those `--torso` names. `--conv` tries other convolution stacks for the cnn torso
without editing the code; `--devices cpu cuda` times the same steps on each device (as
`device=` places a run).

    python benchmarks/torso_cost.py --env fourrooms --obs compact grid pixels
    python benchmarks/torso_cost.py --env minigrid --id MiniGrid-DoorKey-16x16-v0 --obs compact grid
    python benchmarks/torso_cost.py --obs grid --conv 16:1,32:2 --conv 8:2
    python benchmarks/torso_cost.py --obs compact grid pixels --devices cpu cuda
    python benchmarks/torso_cost.py --id MiniGrid-KeyCorridorS3R3-v0 --obs grid --torso cnn embed
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from lash_cli.config import defaults  # noqa: E402
from lash_cli.config.agent import DQNConfig  # noqa: E402
from lash_cli.config.env import EnvConfig  # noqa: E402
from lash_cli.config.laplacian import LaplacianConfig  # noqa: E402
from lash_cli.core import device, networks  # noqa: E402
from lash_cli.envs import build_world  # noqa: E402


def parse_conv(text: str) -> tuple[tuple[int, int], ...]:
    return tuple((int(c), int(s)) for c, s in (part.split(":") for part in text.split(",")))


def time_steps(step: object, repeat: int) -> float:
    """Median seconds of `repeat` calls after two warm-up calls (a GPU's queue is waited for)."""
    sync = torch.cuda.synchronize if device.current().type == "cuda" else lambda: None
    for _ in range(2):
        step()  # type: ignore[operator]
    times = []
    for _ in range(repeat):
        sync()
        t = time.perf_counter()
        step()  # type: ignore[operator]
        sync()
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def measure(env_cfg: EnvConfig, repeat: int, torso: str = "auto") -> dict[str, object]:
    env = build_world(env_cfg, reward_free=True, seed=0)
    spec = env.obs_spec
    lap = LaplacianConfig.of("allo")
    agent = DQNConfig.of("dqn")
    rng = np.random.default_rng(0)
    env.reset()
    states = []
    for _ in range(2000):
        *_, info = env.step(int(rng.integers(len(env.action_names))))
        states.append(info["state"])
    obs = np.stack([env.obs_of(s) for s in states])
    torch.manual_seed(0)
    encoder = networks.Encoder(spec, lap.d, lap.hidden, torso)
    enc_opt = torch.optim.Adam(encoder.parameters(), lr=lap.lr)
    x_enc = device.tensor(obs[rng.integers(len(obs), size=4 * lap.batch_size)])

    def encoder_step() -> None:
        loss = encoder(x_enc).pow(2).mean()
        enc_opt.zero_grad()
        loss.backward()
        enc_opt.step()

    q = networks.QNetwork(spec, len(env.action_names), 4, agent.hidden, torso)
    target = networks.QNetwork(spec, len(env.action_names), 4, agent.hidden, torso)
    q_opt = torch.optim.Adam(q.parameters(), lr=agent.lr, fused=True)
    x_q = device.tensor(obs[rng.integers(len(obs), size=agent.batch_size)])
    x_next = device.tensor(obs[rng.integers(len(obs), size=agent.batch_size)])

    def q_step() -> None:
        with torch.no_grad():
            y = target(x_next).amax(-1)
            q(x_next)
        loss = (q(x_q).amax(-1) - y).pow(2).mean()
        q_opt.zero_grad()
        loss.backward()
        q_opt.step()

    return {
        "device": str(device.current()),
        "obs": env_cfg.obs,
        "shape": list(spec.shape),
        "torso": encoder.torso,
        "conv": [list(c) for c in networks.CONV] if encoder.torso != "mlp" else None,
        "encoder_params": sum(p.numel() for p in encoder.parameters()),
        "encoder_step_ms": 1000 * time_steps(encoder_step, repeat),
        "q_step_ms": 1000 * time_steps(q_step, repeat),
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", default="minigrid", choices=("fourrooms", "doorkey", "minigrid"))
    p.add_argument("--id", default="MiniGrid-DoorKey-16x16-v0", help="env.id for env=minigrid")
    p.add_argument("--obs", nargs="+", default=["compact", "grid", "egocentric", "pixels"])
    p.add_argument("--conv", action="append", type=parse_conv, help="channels:stride,...")
    p.add_argument("--torso", nargs="+", default=["auto"], help="auto, mlp, cnn, embed")
    p.add_argument("--devices", nargs="+", default=["cpu"], help="cpu, cuda, cuda:N")
    p.add_argument("--repeat", type=int, default=20)
    p.add_argument("--out", type=Path, default=None)
    args = p.parse_args(argv)
    torch.set_num_threads(1)
    results = []
    for name, conv in ((n, c) for n in args.devices for c in args.conv or [networks.CONV]):
        device.use(name)
        networks.CONV = conv
        for obs, torso in ((o, t) for o in args.obs for t in args.torso):
            if torso == "embed" and obs not in ("grid", "egocentric"):
                continue
            overrides: dict[str, object] = {"obs": obs}
            if args.env == "minigrid":
                overrides["id"] = args.id
            if obs == "egocentric" and args.env == "fourrooms":
                continue
            cfg = EnvConfig.parse({**defaults(f"env/{args.env}"), **overrides})
            row = measure(cfg, args.repeat, torso)
            results.append(row)
            print(
                f"{name:6s} {obs:10s} {str(row['shape']):14s} {row['torso']:5s} conv={row['conv']} "
                f"encoder {row['encoder_step_ms']:7.1f} ms  Q {row['q_step_ms']:6.1f} ms  "
                f"({row['encoder_params']:,} encoder parameters)",
                flush=True,
            )
    if args.out:
        args.out.write_text(json.dumps({"env": args.env, "id": args.id, "runs": results}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
