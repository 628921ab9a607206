"""Exploration coverage: a discovered DAG's explorers vs the primitive random walk.

Loads the DAG of a `lash discover` run (e.g. DoorKey-16x16 with 100-step episodes) and walks the
same number of primitive steps over primitives alone (uniform random walk, novelty, frontier)
and over the whole DAG (the greedy explorer of Alg. 2, a uniform random choice, novelty,
frontier, latent), for several seeds.
Reports states covered and, on DoorKey, in how many episodes the key was picked up and the door
opened.

    python benchmarks/visitation.py --run outputs/discover/doorkey/<time> --steps 100000
"""

from __future__ import annotations

import argparse
import ast
import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table

from lash_cli.config.discover import ExplorerConfig
from lash_cli.config.env import EnvConfig
from lash_cli.core.decisions import chain
from lash_cli.envs import make_env
from lash_cli.skills.dag import SkillDAG
from lash_cli.skills.execute import Walker
from lash_cli.skills.explore import (
    Explorer,
    FrontierExplorer,
    GreedyExplorer,
    NoveltyExplorer,
    RandomExplorer,
    coverage,
    explore,
    explorer_hook,
    make_explorer,
)
from lash_cli.skills.model import OutcomeModel
from lash_cli.skills.storage import load_dag


def walk(
    dag: SkillDAG,
    env_cfg: EnvConfig,
    make: Callable[[OutcomeModel], Explorer],
    steps: int,
    seed: int,
) -> dict:
    """One walk; the explorer reads a fresh outcome model that hears every decision."""
    model = OutcomeModel(dag.spec)
    env = make_env(env_cfg, reward_free=True, seed=seed)
    explorer = make(model)
    hook = chain(model.record, explorer_hook(explorer))
    walker = Walker(env, dag, max_node_steps=1000, on_decision=hook)
    explore(walker, explorer, steps, np.random.default_rng(seed))
    return coverage(walker)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--run", type=Path, required=True, help="a lash discover run folder")
    p.add_argument("--steps", type=int, default=100_000, help="primitive steps per walk")
    p.add_argument("--seeds", type=int, default=5)
    p.add_argument("--out", type=Path, default=Path("benchmarks/results/visitation.json"))
    p.add_argument("--only", nargs="+", help="walkers whose name contains one of these words")
    p.add_argument(
        "--latent",
        nargs="+",
        default=[""],
        metavar="KEY=VALUE[,KEY=VALUE]",
        help="explorer=latent walkers, one per setting (default: its shipped settings)",
    )
    args = p.parse_args()

    dag = load_dag(args.run / "dag")
    spec = dag.env_spec
    env_cfg = EnvConfig.from_spec(spec)
    primitives = SkillDAG(dag.env_spec, dag.primitive_names, dag.state_fields, dag.spec)
    n = dag.n_levels
    latents = {}
    for setting in args.latent:
        pairs = (kv.split("=", 1) for kv in setting.split(",") if kv)
        changes = {k: ast.literal_eval(v) for k, v in pairs}
        latents[f" ({setting})" if setting else ""] = ExplorerConfig.of("latent", **changes)
    walkers: dict[str, tuple[SkillDAG, Callable[[OutcomeModel], Explorer]]] = {
        "random walk (primitives)": (primitives, lambda m: RandomExplorer()),
        "novelty (primitives)": (primitives, NoveltyExplorer),
        "frontier (primitives)": (primitives, FrontierExplorer),
        f"greedy, Alg. 2 ({n}-level DAG)": (dag, lambda m: GreedyExplorer(epsilon=0.1)),
        f"random over {n}-level DAG": (dag, lambda m: RandomExplorer()),
        f"novelty over {n}-level DAG": (dag, NoveltyExplorer),
        f"frontier over {n}-level DAG": (dag, FrontierExplorer),
    }
    for name, cfg in latents.items():
        walkers[f"latent (primitives){name}"] = (primitives, lambda m, c=cfg: make_explorer(c, m))
        walkers[f"latent over {n}-level DAG{name}"] = (dag, lambda m, c=cfg: make_explorer(c, m))
    if args.only:
        walkers = {k: v for k, v in walkers.items() if any(w in k for w in args.only)}
    results: dict[str, list[dict]] = {}
    for name, (d, make) in walkers.items():
        results[name] = [walk(d, env_cfg, make, args.steps, seed) for seed in range(args.seeds)]

    title = (
        f"{spec['name']} {spec['size']}x{spec['size']}, {spec['max_steps']}-step episodes, "
        f"{args.steps} steps, {args.seeds} seeds: mean [min, max]"
    )
    table = Table(title=title)
    keys = [
        k
        for k in ("states_covered", "episodes_has_key", "episodes_door_open", "episodes")
        if k in next(iter(results.values()))[0]
    ]
    table.add_column("walker")
    for k in keys:
        table.add_column(
            k.replace("episodes_", "episodes with ").replace("_", " "), justify="right"
        )
    for name, rows in results.items():
        cells = []
        for k in keys:
            v = np.array([r[k] for r in rows])
            cells.append(f"{v.mean():.1f} [{v.min()}, {v.max()}]")
        table.add_row(name, *cells)
    Console().print(table)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(
        json.dumps({"run": str(args.run), "steps": args.steps, "results": results}, indent=2)
    )


if __name__ == "__main__":
    main()
