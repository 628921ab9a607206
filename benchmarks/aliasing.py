"""How many states does each observation tell apart? Counts, over every reachable state of
worlds small enough to enumerate, the distinct observations of each kind and the share of
states whose observation another state shares. Every table lash keys by observation (the
outcome model, plans, explorer counts) merges such states.

    python benchmarks/aliasing.py --out benchmarks/results/aliasing.json
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from lash_cli.config import defaults  # noqa: E402
from lash_cli.config.env import EnvConfig  # noqa: E402
from lash_cli.core.spaces import state_key  # noqa: E402
from lash_cli.envs import enumerate_states  # noqa: E402

WORLDS = {
    "MiniGrid-FourRooms-v0": {},
    "MiniGrid-MultiRoom-N4-S5-v1": {},
    "MiniGrid-LavaCrossingS9N1-v0": {},
    "MiniGrid-DoorKey-16x16-v0 (doorkey16_grid)": {
        "id": "MiniGrid-DoorKey-16x16-v0",
        "max_steps": 100,
        "interactions": ["pickup", "toggle"],
    },
}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--obs", nargs="+", default=["compact", "grid", "egocentric", "pixels"])
    p.add_argument("--out", type=Path, default=None)
    args = p.parse_args(argv)
    rows = []
    for name, extra in WORLDS.items():
        for obs in args.obs:
            env_id = str(extra.get("id", name))
            cfg = EnvConfig.parse({**defaults("env/minigrid"), "id": env_id, **extra, "obs": obs})
            graph = enumerate_states(cfg, 50_000)
            assert graph is not None
            counts = Counter(state_key(o) for o in graph.obs)
            shared = sum(n for n in counts.values() if n > 1)
            row = {
                "world": name,
                "obs": obs,
                "states": graph.n_states,
                "distinct_observations": len(counts),
                "aliased_share": shared / graph.n_states,
            }
            rows.append(row)
            print(
                f"{name:44s} {obs:10s} {graph.n_states:>6} states  {len(counts):>6} views  "
                f"{100 * row['aliased_share']:5.1f} % of states share their view",
                flush=True,
            )
    if args.out:
        args.out.write_text(json.dumps({"rows": rows}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
