"""How well does the Laplacian learner recover FourRooms' exact eigenvectors, and how fast?

Collects random-walk episodes with random starts (near-uniform data, so the learner itself is
measured, not the explorer), trains each objective x dimension from the same data and seed, and
scores the encoder against the exact eigenvectors of L = D - A of the enumerated state graph
every --eval-every steps. Writes the table's numbers and the quality curves to --out as JSON.

    python benchmarks/laplacian_quality.py --out benchmarks/results/laplacian_quality.json
"""

from __future__ import annotations

import os

# OpenBLAS threads spinning after a numpy call steal the cores torch trains on (docs/laplacian.md);
# this must be set before numpy is first imported.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402
import torch  # noqa: E402

from lash_cli.buffers import TrajectoryBuffer  # noqa: E402
from lash_cli.config.env import EnvConfig  # noqa: E402
from lash_cli.config.laplacian import LaplacianConfig  # noqa: E402
from lash_cli.core import networks  # noqa: E402
from lash_cli.core.networks import Encoder  # noqa: E402
from lash_cli.envs import enumerate_states, make_env  # noqa: E402
from lash_cli.laplacian.exact import eigenvalue_groups, exact_eigenvectors, quality  # noqa: E402
from lash_cli.laplacian.trainer import train_laplacian  # noqa: E402

OVERRIDABLE = (
    "steps",
    "lr",
    "lr_final",
    "batch_size",
    "offset_lambda",
    "beta",
    "barrier",
    "dual_lr",
)


def collect(env_cfg: EnvConfig, transitions: int, seed: int) -> TrajectoryBuffer:
    """Uniform-random-action episodes from uniformly random starts into a TrajectoryBuffer."""
    env = make_env(env_cfg, reward_free=True, seed=seed)
    rng = np.random.default_rng(seed)
    n_actions = int(env.action_space.n)
    buffer = TrajectoryBuffer(transitions + transitions // 10 + 1000, env.obs_spec)
    done = 0
    first = True
    while done < transitions:
        obs, _ = env.reset(seed=seed if first else None)
        first = False
        states = [obs]
        truncated = False
        while not truncated:
            obs, _, _, truncated, _ = env.step(int(rng.integers(n_actions)))
            states.append(obs)
        buffer.add_episode(np.stack(states))
        done += len(states) - 1
    return buffer


def first_reaching(
    curve: list[dict[str, float]], key: str, target: float
) -> dict[str, float | None]:
    """The first curve point at or above target (None when never reached: strict JSON)."""
    for point in curve:
        if point.get(key, -1.0) >= target:
            return {"step": point["step"], "seconds": point["seconds"]}
    return {"step": None, "seconds": None}


def run_one(
    cfg: LaplacianConfig,
    buffer: TrajectoryBuffer,
    obs: np.ndarray,
    laplacian: np.ndarray,
    seed: int,
    eval_every: int,
    torso: str = "auto",
) -> dict[str, Any]:
    curve: list[dict[str, float]] = []
    clock = {"start": time.perf_counter(), "paused": 0.0}

    def checkpoint(step: int, encoder: Encoder) -> None:
        t0 = time.perf_counter()
        q = quality(encoder, obs, laplacian, ks=(4, 8))
        point = {"step": float(step), "seconds": t0 - clock["start"] - clock["paused"]}
        point.update({k: v for k, v in q.items() if k.startswith("overlap")})
        curve.append(point)
        clock["paused"] += time.perf_counter() - t0

    cfg = cfg.replace(log_every=eval_every)
    encoder, stats = train_laplacian(cfg, buffer, seed=seed, torso=torso, checkpoint=checkpoint)
    final = quality(encoder, obs, laplacian, ks=(4, 8))
    return {
        "config": {k: (list(v) if isinstance(v, tuple) else v) for k, v in vars(cfg).items()},
        "quality": final,
        "stats": stats,
        "curve": curve,
        "first_overlap_4_ge_0.99": first_reaching(curve, "overlap_4", 0.99),
        "first_overlap_8_ge_0.95": first_reaching(curve, "overlap_8", 0.95),
    }


def fmt(x: float | None, spec: str = ".3f") -> str:
    return "-" if x is None else format(x, spec)


def print_table(results: list[dict[str, Any]]) -> None:
    header = (
        f"{'obs':>8} {'objective':>9} {'d':>2} {'steps':>6} {'train_s':>7} {'ms/step':>7} "
        f"{'ov4':>6} {'ov8':>6} {'>=.99 ov4 at':>14} {'>=.95 ov8 at':>14}  groups / cosines"
    )
    print(header)
    print("-" * len(header))
    for r in results:
        q, s, c = r["quality"], r["stats"], r["config"]
        hit4, hit8 = r["first_overlap_4_ge_0.99"], r["first_overlap_8_ge_0.95"]
        groups = " ".join(
            f"{k.removeprefix('group_overlap_')}:{v:.3f}"
            for k, v in q.items()
            if k.startswith("group_overlap_")
        )
        cosines = " ".join(f"{q[f'cosine_{i}']:.2f}" for i in range(1, c["d"] + 1))
        at4 = "-" if hit4["step"] is None else f"{hit4['step']:.0f} ({hit4['seconds']:.1f}s)"
        at8 = "-" if hit8["step"] is None else f"{hit8['step']:.0f} ({hit8['seconds']:.1f}s)"
        print(
            f"{r.get('obs', 'compact'):>8} {c['objective']:>9} {c['d']:>2} {c['steps']:>6} "
            f"{s['train_seconds']:>7.1f} "
            f"{1000 * s['seconds_per_step']:>7.2f} {fmt(q.get('overlap_4')):>6} "
            f"{fmt(q.get('overlap_8')):>6} {at4:>14} {at8:>14}  {groups} | cos {cosines}"
        )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--objectives", nargs="+", default=["ggdo", "allo"])
    parser.add_argument("--dims", nargs="+", type=int, default=[4, 8])
    parser.add_argument(
        "--obs", nargs="+", default=["compact"], help="env.obs values: compact grid pixels"
    )
    parser.add_argument("--torso", default="auto", choices=("auto", "mlp", "cnn"))
    parser.add_argument(
        "--no-centre", action="store_true", help="design study: grids and frames not centred"
    )
    parser.add_argument("--cell-scale", type=float, default=None, help="design study")
    parser.add_argument("--pixel-scale", type=float, default=None, help="design study")
    parser.add_argument("--seeds", nargs="+", type=int, default=[0])
    parser.add_argument("--transitions", type=int, default=200_000)
    parser.add_argument("--episode-length", type=int, default=100)
    parser.add_argument("--layout-seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=2, help="torch.set_num_threads")
    parser.add_argument("--eval-every", type=int, default=250, help="steps between curve points")
    for key in OVERRIDABLE:  # unset: conf/laplacian/<objective>.yaml's value, but steps
        kind = int if key in ("steps", "batch_size") else float
        default = 5000 if key == "steps" else None  # the near-degenerate vectors 5-8 need them
        parser.add_argument(f"--{key.replace('_', '-')}", type=kind, default=default)
    parser.add_argument(
        "--out", type=Path, default=Path("benchmarks/results/laplacian_quality.json")
    )
    args = parser.parse_args(argv)
    torch.set_num_threads(args.threads)
    networks.CENTRE = not args.no_centre
    if args.cell_scale is not None:
        networks.CELL_SCALE = args.cell_scale
    if args.pixel_scale is not None:
        networks.PIXEL_SCALE = args.pixel_scale

    env_cfgs = {
        obs: EnvConfig.of(
            "fourrooms",
            layout_seed=args.layout_seed,
            random_start=True,
            max_steps=args.episode_length,
            obs=obs,
        )
        for obs in args.obs
    }
    graph = enumerate_states(env_cfgs[args.obs[0]])
    assert graph is not None
    laplacian = graph.laplacian()
    eigvals, _ = exact_eigenvectors(laplacian, min(12, graph.n_states))
    print(f"FourRooms layout {args.layout_seed}: {graph.n_states} states")
    print("exact eigenvalues:", " ".join(f"{v:.4f}" for v in eigvals))
    print("eigenvalue groups (1-based):", [[i + 1 for i in g] for g in eigenvalue_groups(eigvals)])

    overrides = {k: getattr(args, k) for k in OVERRIDABLE if getattr(args, k) is not None}
    results = []
    data_seconds = 0.0
    for obs, env_cfg in env_cfgs.items():
        seen = enumerate_states(env_cfg)
        assert seen is not None and seen.states == graph.states  # one graph, other observations
        for seed in args.seeds:
            t0 = time.perf_counter()
            buffer = collect(env_cfg, args.transitions, seed)
            data_seconds = time.perf_counter() - t0
            print(f"{obs}, seed {seed}: {len(buffer)} states collected in {data_seconds:.1f}s")
            for objective in args.objectives:
                for d in args.dims:
                    cfg = LaplacianConfig.of(objective, d=d, **overrides)
                    result = run_one(
                        cfg, buffer, seen.obs, laplacian, seed, args.eval_every, args.torso
                    )
                    result["torso"] = args.torso
                    result["centre"] = networks.CENTRE
                    result["cell_scale"] = networks.CELL_SCALE
                    result["pixel_scale"] = networks.PIXEL_SCALE
                    result["seed"] = seed
                    result["obs"] = obs
                    results.append(result)
                    print_table([result])

    print()
    print_table(results)
    used = argv if argv is not None else sys.argv[1:]
    payload = {
        "command": " ".join(["python", sys.argv[0], *used]),
        "env": {
            "name": "fourrooms",
            "layout_seed": args.layout_seed,
            "n_states": graph.n_states,
            "random_start": True,
            "episode_length": args.episode_length,
            "obs": args.obs,
        },
        "transitions": args.transitions,
        "data_seconds": data_seconds,
        "exact_eigenvalues": [float(v) for v in eigvals],
        "eigenvalue_groups": eigenvalue_groups(eigvals),
        "torch_threads": torch.get_num_threads(),
        "machine": {"platform": platform.platform(), "cpus": os.cpu_count()},
        "torch": torch.__version__,
        "results": results,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(payload, indent=2, allow_nan=False) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
